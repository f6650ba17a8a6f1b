/* metrics: the figures a drop run reports (Tables 3-4 and the usual shock-absorber figures of
 * merit), as one array indexed by enum metric, with each metric's key, unit and meaning.
 * Values are SI; NAN means "not defined for this run". docs/metrics.md defines each one. */
#ifndef DROPTEST_METRICS_H
#define DROPTEST_METRICS_H

enum metric {
    METRIC_MAX_CG_DISPLACEMENT,
    METRIC_TIME_MAX_CG_DISPLACEMENT,
    METRIC_MAX_STROKE,
    METRIC_TIME_MAX_STROKE,
    METRIC_MAX_TIRE_FORCE,
    METRIC_TIME_MAX_TIRE_FORCE,
    METRIC_MAX_STRUT_FORCE,
    METRIC_TIME_MAX_STRUT_FORCE,
    METRIC_MAX_TIRE_DEFLECTION,
    METRIC_SYSTEM_ENERGY,
    METRIC_STRUT_ENERGY,
    METRIC_STRUT_EFFICIENCY,
    METRIC_SYSTEM_EFFICIENCY,
    METRIC_LOAD_FACTOR,
    METRIC_ENERGY_RESIDUAL,
    METRIC_SINK_SPEED_CONTACT,
    METRIC_TIME_CONTACT,
    METRIC_LIFT,
    METRIC_DROP_MASS,
    METRIC_EFFECTIVE_MASS,
    METRIC_EFFECTIVE_MASS_ITERATIONS,
    METRIC_SETTLED,
    METRIC_END_TIME,
    METRIC_LIFT_WORK,
    METRIC_REBOUND,
    METRIC_HISTORY_RESIDUAL,
    /* the rig model's own (docs/metrics.md) */
    METRIC_RELEASE_HEIGHT,
    METRIC_LIFT_CONTACT,
    METRIC_LIFT_RISE_TIME,
    METRIC_LIFT_MAX_RATIO,
    METRIC_LIFT_MIN_RATIO,
    METRIC_LIFT_PRESSURE,
    METRIC_LIFT_SETPOINT_RATIO,
    METRIC_ACTUATOR_TRAVEL,
    METRIC_MAX_DRAG_LOAD,
    METRIC_TIME_MAX_DRAG_LOAD,
    METRIC_SPIN_UP_TIME,
    METRIC_MAX_AFT_DEFLECTION,
    METRIC_MAX_SPRING_BACK,
    METRIC_PLATFORM_FRICTION_WORK,
    METRIC_GUIDE_FRICTION_WORK,
    /* a bench drop's own (docs/bench.md) */
    METRIC_SINK_SPEED_DEVIATION,
    METRIC_ATTITUDE_CHANGE,
    METRIC_FORCE_DEVIATION,
    METRIC_ENERGY_DEVIATION,
    METRIC_LIFT_FROM_ENERGY,
    METRIC_COUNT
};

struct metric_info {
    const char *key;   /* the name in JSON, CSV and the database */
    const char *unit;  /* SI unit, "1" for a pure number */
    const char *label; /* what a report prints */
};

extern const struct metric_info metric_info[METRIC_COUNT];

struct metrics {
    double v[METRIC_COUNT];
};

/* Every value NAN. */
void metrics_clear(struct metrics *m);

/* Keeps value as metric `which` (and t as `at`) when it exceeds the one held or none is held.
 * Returns 1 when it was kept. */
int metrics_peak(struct metrics *m, enum metric which, enum metric at, double value, double t);

/* Keeps value as metric `which` when it is above (metrics_max) or below (metrics_min) the one
 * held, or none is held. */
void metrics_max(struct metrics *m, enum metric which, double value);
void metrics_min(struct metrics *m, enum metric which, double value);

/* Efficiencies and load factor from the peaks and energies; weight in N. */
void metrics_finish(struct metrics *m, double weight);

/* The rebound metric: the sprung mass's rise from its maximum displacement d (m) to cg (m, its
 * displacement when the tire leaves the platform, or at the run's end), over d; NAN without
 * a positive d. */
double metrics_rebound(double d, double cg);

/* The metric with that key, or -1. */
int metrics_find(const char *key);

#endif
