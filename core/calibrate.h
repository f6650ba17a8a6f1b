/* calibrate: the parameters of a gear that make a model match measured figures, found with
 * NLopt's derivative-free bounded methods; the sensitivities of every matched figure to every
 * parameter at the optimum. The objective is the weighted sum of squared relative errors,
 * sum over targets and metrics of w_m ((computed - measured) / measured)^2, plus, for a target
 * with a measured time history, w_h times its history_residual: the mean over the matched
 * channels of (RMS of model - measured at the measured samples / the measured range)^2. */
#ifndef DROPTEST_CALIBRATE_H
#define DROPTEST_CALIBRATE_H

/* What a search's stop callback returns for the time limit (any other non-zero: an
 * interrupt); orifice designs use it too. */
#define CALIBRATE_STOP_TIME 2

#include <stddef.h>

#include "batch.h"
#include "drop.h"
#include "rig.h"

struct calibrate_param {
    char path[64];       /* a free field of gear_fields, or "rig." and one of rig_fields */
    double lower, upper; /* bounds, in the parameter's SI unit */
    double start;        /* the gear's value (clamped into the bounds) */
    double final;        /* the calibrated value */
    /* The prior (a maximum a posteriori fit): its mean (NAN: the gear's value) and standard
     * deviation in the parameter's unit (0 or NAN: none, a flat prior within the bounds). */
    double prior_mean, prior_sd;
    /* At the optimum: the posterior standard deviation (INFINITY where the data and the prior
     * leave it free), and whether the data cannot identify it (docs/calibration.md's rule). */
    double sd;
    int unidentified;
};

#define CALIBRATE_MAX_CHANNELS 8

/* A misfit (the reduced chi-square) above this says the model family cannot fit the data within
 * its noise (a chance below 2 % with 4 degrees of freedom were the family right): its
 * predictions are not to be trusted. */
#define CALIBRATE_MISFIT_UNTRUSTED 3.0

/* The most parameters and targets a calibration takes; calibrate_check and calibrate_run
 * refuse more, saying so. */
#define CALIBRATE_MAX_PARAMS  32
#define CALIBRATE_MAX_TARGETS 64

struct calibrate_target {
    struct drop_condition condition;
    double measured[METRIC_COUNT]; /* NAN: not measured */
    /* Optionally a measured time history (from touchdown, as the models' are) matched on the
     * channels listed: the history_residual metric, weighted by history_weight. */
    const struct drop_history *history;
    int channels[CALIBRATE_MAX_CHANNELS];
    int nchannels;
    double history_weight;
};

enum calibrate_status {
    CALIBRATE_CONVERGED,
    CALIBRATE_BUDGET,
    CALIBRATE_FAILED,
    CALIBRATE_STOPPED
};

struct calibrate_problem {
    const struct gear *gear; /* the starting gear */
    const struct rig *rig;   /* the rig model's rig, NULL for the others (the check says so) */
    enum drop_model model;
    struct calibrate_param *params;
    int nparams;
    const struct calibrate_target *targets;
    int ntargets;
    double weight[METRIC_COUNT]; /* 0: not matched */
    const char *method;          /* "bobyqa" (default), "neldermead", "sbplx", "cobyla" */
    /* A global phase before the local one (NULL: none): "mlsl" (NLopt's MLSL with low-
     * discrepancy starts, each local search with method), "crs2", "isres"; with its own budget
     * of global_evaluations, taken out of max_evaluations. */
    const char *global;
    int global_evaluations;
    /* The measured figures' relative standard deviation (0: 0.01) for the prior terms and the
     * covariance: a figure of weight w has the relative sd noise / sqrt(w). */
    double noise;
    /* Conditions the calibrated gear predicts (may be 0): their figures and bands. */
    const struct drop_condition *predict;
    int npredict;
    int max_evaluations; /* the budget */
    double xtol;         /* relative change of the parameters that ends the search */
    struct drop_options options;
    const struct batch_runner *runner; /* where the independent runs go; NULL: in turn */
    /* May be NULL; when it returns non-zero the search stops after the evaluation under way:
     * status CALIBRATE_STOPPED, its best point kept; CALIBRATE_STOP_TIME (the time limit)
     * says so in the message, any other value is an interrupt. */
    int (*stop)(void *stop_user);
    void *stop_user;
    /* Called after each evaluation (may be NULL): its number from 1, the objective, the
     * parameters. */
    void (*on_evaluation)(void *user, int k, double objective, const double *x);
    void *user;
};

struct calibrate_result {
    enum calibrate_status status;
    char message[512];
    int evaluations; /* model evaluations of the search, each ntargets runs */
    double start_objective, final_objective;
    struct gear gear; /* the calibrated gear */
    struct rig rig;   /* and rig, when the problem has one (has_rig) */
    int has_rig;
    double *computed;    /* [target][metric], the calibrated gear's figures */
    double *sensitivity; /* [target][metric][param]: d figure / d parameter at the optimum,
                          * by central differences (SI per SI; NAN where not defined) */
    double *covariance;  /* [param][param] at the optimum, SI (INFINITY on a free direction) */
    double *correlation; /* [param][param] */
    /* The condition number of J^T W J, the parameters scaled by their bound ranges (INFINITY:
     * singular), and how many parameters are unidentified. */
    double condition_number;
    int unidentified;
    /* The reduced chi-square at the optimum: (sum w e^2 / noise^2 + the priors' sum of z^2)
     * over dof, the matched figures and priors less the parameters (NAN when dof < 1: the fit
     * cannot be judged); near 1 when the model family fits the data within its noise. */
    double misfit;
    int dof;
    /* Whether its predictions are not to be trusted: a misfit above CALIBRATE_MISFIT_UNTRUSTED
     * or none (dof < 1), or an unidentified parameter. */
    int untrusted;
    /* [predict][metric]: the calibrated gear's figures at the predicted conditions and their
     * standard deviations from the covariance (linearised, g^T C g) */
    double *predicted, *predicted_sd;
    double *computed_sd; /* [target][metric], the same at the calibration's conditions */
};

/* A global phase's name ("mlsl", "crs2", "isres") as its NLopt algorithm; 0 and *out, or -1. */
int calibrate_global_parse(const char *name, int *out);

/* "bobyqa", ... as their NLopt names; 0 and *out, or -1. */
int calibrate_method_parse(const char *name, int *out);

/* Refuses, before any run, a problem that cannot work: a rig with a model other than the rig
 * model, or the rig model without one (drop_model_check_rig), an unknown or inapplicable
 * parameter, bounds that are not lower < upper, bounds inside which no gear is valid
 * (gear_check fails at both ends), no target, no weighted metric with a measured value, a
 * method NLopt lacks.
 * Returns 0, or -1 with the parameter, its bounds and unit, and the reason in err. Clamps each
 * start into its bounds. */
int calibrate_check(struct calibrate_problem *p, char *err, size_t errlen);

/* The parameter part of calibrate_check, for a plan to refuse bad bounds before anything runs:
 * 1 to CALIBRATE_MAX_PARAMS of them (params is read no further), each path a parameter of g, lower
 * < upper, a valid gear at one end at least; each start set to g's value clamped into the bounds.
 * Returns 0, or -1 with err. */
int calibrate_check_params(const struct gear *g, const struct rig *rig,
                           struct calibrate_param *params, int n, char *err, size_t errlen);

/* Runs the calibration (calibrate_check first). Returns 0 with r filled (also when the budget was
 * reached: r->status says so), or -1 with r->status CALIBRATE_FAILED and r->message (a model run
 * that failed at the start, memory). r owns its gear and arrays either way. */
int calibrate_run(const struct calibrate_problem *p, struct calibrate_result *r);

/* Frees what r owns; r may be NULL. */
void calibrate_result_free(struct calibrate_result *r);

#endif
