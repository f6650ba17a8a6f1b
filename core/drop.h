/* drop: one drop of a gear, run by a model, with its metrics and its time history.
 *
 * Models: `theoretical`, the two-mass model of Eq. 1-7 with a constant lift
 * L = N (M1 + M2) g on the sprung mass from touchdown; and `reduced-mass`, the free drop
 * without lift of an effective mass (14 CFR 23.725(b)), iterated on the CG travel d (both in
 * core/drop.c); and `rig`, the drop rig carrying the gear (Eq. 8-16, core/rigmodel.h). A run
 * starts at touchdown with the sink speed (condition.h says what a condition means), or, for a
 * simulated fall, from drop_options.start_height above contact. The models are written
 * against core/model.h, which callers need not read. */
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

/* The models' names as a message lists them, "theoretical, reduced-mass or rig", into out
 * (n bytes; cut short when it does not fit). Returns out. */
const char *drop_model_list(char *out, size_t n);

/* The label a model's runs have in the reports: "Theoretical simulation", "Reduced-mass drop",
 * "Drop simulation" (the paper's row names); "?" for an unknown model. */
const char *drop_model_label(enum drop_model m);

/* 1 when the model takes a rig (the rig model: drop_run wants one for it and none for the
 * others), an attitude other than 0 (the others drop level), or a lift law (the theoretical
 * model: the others' lift is their own); 0 otherwise, or unknown. */
int drop_model_takes_rig(enum drop_model m);
int drop_model_takes_attitude(enum drop_model m);
int drop_model_takes_lift_law(enum drop_model m);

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

/* Runs one drop of gear g by the model at condition c. rig is the drop rig that performs it,
 * given exactly when model is DROP_RIG (NULL otherwise: a mismatch is refused with a message
 * naming the model). The gear must pass gear_check, a rig rig_check. Returns 0, or -1 with
 * r->failed set and the reason in r->message (a bad condition, a solver failure, no contact
 * within the duration). r owns its history afterwards in both cases: free it with
 * drop_result_free. */
int drop_run(const struct gear *g, const struct rig *rig, enum drop_model model,
             const struct drop_condition *c, const struct drop_options *o, struct drop_result *r);

/* Whether the model and the rig go together (drop_run's rule: a rig exactly for the rig
 * model). Returns 0, or -1 with the reason in err. */
int drop_model_check_rig(enum drop_model model, const struct rig *rig, char *err, size_t errlen);

/* Frees the history; r may be NULL. */
void drop_result_free(struct drop_result *r);

#endif
