/* orifice: the shock absorber's orifices chosen by optimisation, as ALTLAS does: the main
 * orifice (a constant area, or a metering pin of a few points over the stroke, kept
 * monotonic) and optionally the rebound orifice, to maximise the strut efficiency or to
 * minimise the peak load over a set of conditions, subject to the stroke staying within a
 * limit at the highest sink speed, the load factor within its limit and the rebound within a
 * fraction. NLopt's COBYLA carries the constraints; the design reported is always a feasible
 * one seen during the search. */
#ifndef DROPTEST_ORIFICE_H
#define DROPTEST_ORIFICE_H

#include <stddef.h>

#include "batch.h"
#include "drop.h"
#include "rig.h"

enum orifice_goal { ORIFICE_EFFICIENCY, ORIFICE_PEAK_LOAD };

#define ORIFICE_MAX_PIN        8
#define ORIFICE_MAX_CONDITIONS 16

struct orifice_problem {
    const struct gear *gear; /* the starting gear */
    const struct rig *rig;   /* the rig model's rig, NULL for the others (the check says so) */
    enum drop_model model;
    enum orifice_goal goal;        /* maximise the mean strut efficiency, or minimise the largest
                                    * load factor */
    int pin_points;                /* 0: a constant main orifice; 2 to ORIFICE_MAX_PIN: a metering
                                    * pin, its area at that many strokes evenly from 0 to S_max,
                                    * never increasing with the stroke */
    double area_lower, area_upper; /* m2, the main orifice's area (each pin point's) */
    int rebound;                   /* the rebound orifice too (the gear must have one) */
    double rebound_lower, rebound_upper; /* m2 */
    const struct drop_condition *conditions;
    int nconditions;
    double max_stroke;      /* m, at the highest sink speed */
    double max_load_factor; /* at every condition; 0: no limit */
    double max_rebound;     /* the rebound metric's limit at every condition; 0: no limit */
    int max_evaluations;
    double xtol;
    struct drop_options options;
    const struct batch_runner *runner; /* where the conditions' runs go; NULL: in turn */
    int (*stop)(void *stop_user);      /* as calibrate_problem's: non-zero stops the search,
                                          CALIBRATE_STOP_TIME at the time limit */
    void *stop_user;
    /* called after each evaluation k (1, 2, ...) with the best feasible objective so far (NAN:
     * none yet), or NULL */
    void (*on_evaluation)(void *user, int k, double best_objective);
    void *user;
};

struct orifice_result {
    int feasible;  /* a design within the constraints was found */
    int converged; /* the search ended by its tolerance, not its budget */
    int stopped;   /* interrupted (stop) */
    char message[512];
    int evaluations;
    double start_objective, final_objective; /* the goal's figure: mean efficiency, or the
                                              * largest load factor */
    double start_margin[3], final_margin[3]; /* stroke (m), load factor, rebound: limit minus
                                              * value, >= 0 within the constraint; NAN: none */
    int start_feasible;
    struct gear gear; /* the optimum (free with gear_free) */
};

/* Refuses a problem that cannot work, before any run: a rig and a model that do not go together
 * (drop_model_check_rig), bounds not 0 < lower < upper, a pin of a bad size, a rebound orifice
 * the gear lacks, no condition. Returns 0, or -1 with err. */
int orifice_check(const struct orifice_problem *p, char *err, size_t errlen);

/* Runs the optimisation. Returns 0 with r filled (r->feasible says whether a design within the
 * constraints was found), or -1 with r->message. r owns its gear either way. */
int orifice_run(const struct orifice_problem *p, struct orifice_result *r);

void orifice_result_free(struct orifice_result *r);

#endif
