/* drop: one drop of a gear, run by a model, with its metrics and its time history.
 *
 * Models: `theoretical`, the two-mass model of Eq. 1-7 with a constant lift
 * L = N (M1 + M2) g on the sprung mass from touchdown; and `reduced-mass`, the free drop
 * without lift of an effective mass (14 CFR 23.725(b)), iterated on the CG travel d. A run
 * starts at touchdown with the sink speed (condition.h says what a condition means), or, for a
 * simulated fall, from drop_options.start_height above contact. */
#ifndef DROPTEST_DROP_H
#define DROPTEST_DROP_H

#include <stddef.h>

#include "condition.h"
#include "gear.h"
#include "metrics.h"
#include "solver.h"

enum drop_model { DROP_THEORETICAL, DROP_REDUCED_MASS, DROP_RIG, DROP_MODEL_COUNT };

/* "theoretical", "reduced-mass" or "rig". */
const char *drop_model_name(enum drop_model m);

/* Returns 0 and *m for a known name, -1 otherwise. */
int drop_model_parse(const char *name, enum drop_model *m);

enum drop_channel {
    DROP_CH_TIME,
    DROP_CH_CG_DISPLACEMENT,
    DROP_CH_STROKE,
    DROP_CH_TIRE_DEFLECTION,
    DROP_CH_CG_VELOCITY,
    DROP_CH_AXLE_VELOCITY,
    DROP_CH_AIR_FORCE,
    DROP_CH_OIL_FORCE,
    DROP_CH_FRICTION_FORCE,
    DROP_CH_LIMIT_FORCE,
    DROP_CH_STRUT_FORCE,
    DROP_CH_TIRE_FORCE,
    DROP_CH_LIFT,
    /* the rig model's own channels follow the two-mass ones */
    DROP_CH_PISTON_TRAVEL,
    DROP_CH_ACTUATOR_PRESSURE,
    DROP_CH_DRAG_FORCE,
    DROP_CH_WHEEL_SPEED,
    DROP_CH_SLIP,
    DROP_CH_FORE_AFT_DEFLECTION,
    DROP_CH_CG_ACCELERATION,
    DROP_CH_AXLE_ACCELERATION,
    /* measured on a bench only (core/bench/bench.h) */
    DROP_CH_ATTITUDE,
    DROP_NCHANNELS
};

/* The two-mass models record the channels before the rig's, the rig model those before the
 * bench's. */
#define DROP_NCH_TWOMASS (DROP_CH_LIFT + 1)
#define DROP_NCH_RIG     (DROP_CH_AXLE_ACCELERATION + 1)

struct drop_channel_info {
    const char *name;
    const char *unit;
    const char *description;
};

extern const struct drop_channel_info drop_channels[DROP_NCHANNELS];

/* Samples, row after row of nch values: channels 0 to nch - 1 of enum drop_channel, or, when
 * map is set, channels map[0] to map[nch - 1] (a bench's measured set). */
struct drop_history {
    size_t n, cap;
    int nch;
    double *data;
    const int *map;
};

/* The drop channel (enum drop_channel) of a history's column k. */
int drop_history_channel(const struct drop_history *h, int k);

/* The column of a history holding drop channel ch, or -1 when it did not record it. */
int drop_history_column(const struct drop_history *h, int ch);

/* Allocates room for every sample a run with options o records (nothing when it keeps no
 * history; drop_history_append grows it if need be). h->nch must be set, h empty. */
void drop_history_reserve(struct drop_history *h, const struct drop_options *o);

/* A new row at the end of h (nch values, growing the buffer), or NULL when memory is short. */
double *drop_history_append(struct drop_history *h);

struct drop_result {
    int failed; /* 0: the run completed; 1: it failed, message says why */
    char message[512];
    struct metrics metrics;
    struct drop_history history;
    struct solver_stats stats;
};

struct rig;

/* Runs one drop. Returns 0, or -1 with r->failed set and the reason in r->message (a bad
 * condition, a solver failure, no contact within the duration). r owns its history
 * afterwards in both cases: free it with drop_result_free. The gear must pass gear_check. */
int drop_run(const struct gear *g, enum drop_model model, const struct drop_condition *c,
             const struct drop_options *o, struct drop_result *r);

/* The rig model (Eq. 8-16): drop_run with the drop rig that performs it. The gear must pass
 * gear_check, the rig rig_check. Same contract as drop_run. */
int drop_run_rig(const struct gear *g, const struct rig *rig, const struct drop_condition *c,
                 const struct drop_options *o, struct drop_result *r);

/* ---- for the models: one loop that steps, samples and handles events ---------------------- */

#define DROP_MAX_STATES 16
#define DROP_MAX_QUADS  16
#define DROP_MAX_ROOTS  24

struct solver;

struct drop_stepper {
    void *model;
    int n, nq, nroot;
    /* A sample at t: 1 when the drop has settled, 0 to go on, -1 failed (message written). */
    int (*sample)(void *model, double t, const double *y, const double *q);
    /* An event at t (roots as solver_step gives them): 0, or -1 failed (message written). */
    int (*event)(void *model, struct solver *sv, double t, const double *y, const double *q,
                 const int *roots);
};

/* Samples the start (y, q at t = 0), then steps sv to o->duration, sampling at o->rate and
 * handing events to the model, until the model says it has settled. Returns 0 with the end
 * time in *t_end and *settled, or -1 with the reason in msg. */
int drop_integrate(struct solver *sv, const struct drop_options *o, const struct drop_stepper *m,
                   double *y, double *q, double *t_end, int *settled, char *msg, size_t msglen);

/* Frees the history; r may be NULL. */
void drop_result_free(struct drop_result *r);

#endif
