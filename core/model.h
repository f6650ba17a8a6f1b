/* model: what a drop model gives the run engine, and the run state and tail every model
 * shares. For the models only (the two-mass models of core/drop.c, the rig model of
 * core/rigmodel.c); callers run a drop with drop_run (drop.h).
 *
 * A model provides a const struct drop_model_ops (below): its name, its sizes, its equations
 * in the solver's form (solver.h), its energy balance, and its hooks: run (its checks and its
 * state, then drop_model_integrate), start (the state at t = 0 from the condition), sample,
 * event and finish. Its state is a struct whose FIRST member is a struct drop_run, so that
 * one pointer is both; the hooks get that pointer as `model`. drop_model_integrate does the
 * rest, the same for every model: the solver and its settings, the stepping, the energy
 * residual, the maxima, the two-mass channels, the settled test, rebound and lift-off, the
 * metrics that end a run.
 *
 * Adding a model (say, a free drop with a flexible airframe mode): one file core/NAME.c
 * defining `const struct drop_model_ops drop_model_NAME`, declared in its header core/NAME.h;
 * its constant in enum drop_model (drop.h), its line in drop_models[] (core/drop.c), its file
 * in CMakeLists.txt. Nothing else names the models. */
#ifndef DROPTEST_MODEL_H
#define DROPTEST_MODEL_H

#include "drop.h"
#include "metrics.h"
#include "solver.h"

/* The most states, quadratures and event functions a model may have. */
#define DROP_MAX_STATES 16
#define DROP_MAX_QUADS  16
#define DROP_MAX_ROOTS  24

/* Every model's first two quadratures: the work of the ground's force along the CG travel
 * (the system energy) and of the strut force along the stroke (the strut energy). */
enum { DROP_Q_GROUND_CG, DROP_Q_STRUT };

/* The run state every model embeds as its first member: set gear, o, r, ops, drop_mass and
 * weight in run; drop_model_integrate and the drop_run_* helpers keep the rest. */
struct drop_run {
    const struct drop_model_ops *ops;
    const struct gear *gear;
    const struct drop_options *o;
    struct drop_result *r;
    double drop_mass; /* kg, the mass that falls: METRIC_DROP_MASS, the residual's reference */
    double weight;    /* N, the gear's (M1 + M2) g: the load factor's and a lift law's */
    int contact;      /* the first contact has happened */
    double t_contact; /* s, its time */
    double q_contact[DROP_MAX_QUADS]; /* the quadratures then: the energies count from there */
    int lifted_off; /* the tire has left the platform after the maximum CG displacement */
    double cg_liftoff, cg_last; /* m: the CG displacement then, and at the last sample */
    double e0;                  /* J, the energy at the start */
    double max_error;           /* J, the largest energy-balance error over the samples */
};

/* What a model's sample hook reports at a sample: the two-mass channels (DROP_CH_TIME to
 * DROP_CH_LIFT), its energy and what the settled test reads. */
struct drop_sample {
    double energy;        /* J, the energy balance: constant along an exact solution */
    double cg;            /* m, CG displacement, down from its place at touchdown */
    double stroke;        /* m */
    double deflection;    /* m, the tire's, 0 off the ground */
    double cg_velocity;   /* m/s, down */
    double axle_velocity; /* m/s, down */
    double air, oil, friction, limit, strut, tire, lift; /* N */
    double cg_acceleration, axle_acceleration;           /* m/s2, down: the settled test */
    double still; /* m/s, one more speed the settled test holds below the settle velocity (the
                   * rig's piston); 0 when the model has none */
};

struct drop_model_ops {
    const char *name;   /* as drop_model_name gives it */
    const char *label;  /* as drop_model_label gives it */
    int takes_rig;      /* 1: drop_run must give a rig, 0: it must give none */
    int takes_attitude; /* 1: the condition's attitude may be other than 0 */
    int takes_lift_law; /* 1: drop_options.lift_law may replace the condition's lift ratio */
    int n, nq, nroot;   /* states, quadratures (DROP_Q_* first), event functions */
    int nch;            /* history channels: enum drop_channel 0 to nch - 1 */
    int q_lift;         /* the quadrature of the lift's work on the sprung mass */
    /* Checks what only this model refuses, sets up its state and calls drop_model_integrate;
     * drop_run has checked the condition, the rig's presence and the attitude. */
    int (*run)(const struct gear *g, const struct rig *rig, const struct drop_condition *c,
               const struct drop_options *o, struct drop_result *r);
    /* The state y at t = 0 and its absolute tolerances; a start at touchdown records it
     * (drop_run_touchdown). Returns 0 with the release height it starts from in *height, or -1
     * with the reason in the result's message. */
    int (*start)(void *model, const struct drop_condition *c, double *y, double *atol,
                 double *height);
    /* The equations, as solver_problem takes them; jac NULL: difference quotients. */
    int (*rhs)(double t, const double *y, double *ydot, void *model);
    int (*jac)(double t, const double *y, double *jac, void *model);
    int (*quad)(double t, const double *y, double *qdot, void *model);
    int (*roots)(double t, const double *y, double *g, void *model);
    /* The energy balance at the start (the residual's reference point). */
    double (*energy)(void *model, const double *y, const double *q);
    /* A sample at t: fills *s, keeps the model's own maxima and, when row is not NULL, writes
     * its own channels (DROP_NCH_TWOMASS to nch - 1) into row. q NULL (a DROP_HISTORY_ONLY
     * run): no quadratures, so no energy (0) and no maxima, the channels only. 0, or -1
     * (message written). */
    int (*sample)(void *model, double t, const double *y, const double *q, struct drop_sample *s,
                  double *row);
    /* An event at t (roots as solver_step gives them): the peaks it marks, the modes, the
     * restart where the right-hand side jumps. 0, or -1 (message written). */
    int (*event)(void *model, struct solver *sv, double t, const double *y, const double *q,
                 const int *roots);
    /* The model's own metrics at the end of a run that made contact. */
    void (*finish)(void *model, struct metrics *mt);
};

/* A look inside a run, for the models' tests (drop_options.probe): visit gets, at every
 * output sample, the time, the state y and the problem the solver integrates there (the
 * model's rhs and jac with its user pointer, in the modes that hold at that sample, to be
 * called at other states too). */
struct drop_probe {
    void (*visit)(void *user, double t, const double *y, const struct solver_problem *p);
    void *user;
};

/* Runs the model whose state run heads: clears the result, asks the model for its start, opens
 * the solver, steps it to the duration sampling at the rate (until settled), and writes the
 * shared metrics. Returns 0, or -1 with r->failed set and the reason in r->message. */
int drop_model_integrate(struct drop_run *run, const struct drop_condition *c);

/* The speed (m/s) at a start h (m) above contact: free fall from h adds 2 g h to its square
 * at contact, so it is sqrt(v^2 - 2 g h) for the condition's sink speed v (0 at the least). */
double drop_start_speed(const struct drop_condition *c, double h);

/* The first contact at t with the axle's sink speed (m/s, down) and the quadratures q then
 * (NULL: all 0, a start at touchdown), from which the energies are counted. */
void drop_run_touchdown(struct drop_run *run, double t, double sink_speed, const double *q);

/* The tire leaves the platform with the CG at cg (m): the first time after the maximum CG
 * displacement, the rebound's end. */
void drop_run_liftoff(struct drop_run *run, double cg);

/* A candidate for the maximum CG displacement at t; the energies (system, strut, lift) are
 * kept with the maximum from the quadratures q. */
void drop_run_max_cg(struct drop_run *run, double cg, double t, const double *q);

/* Candidates at t for the maxima every model records: stroke (m), tire force (N), strut
 * force (N) with their times, tire deflection (m). */
void drop_run_peaks(struct drop_run *run, double t, double stroke, double tire, double strut,
                    double deflection);

#endif
