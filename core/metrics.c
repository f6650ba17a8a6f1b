#include "metrics.h"

#include <math.h>
#include <string.h>

const struct metric_info metric_info[METRIC_COUNT] = {
    [METRIC_MAX_CG_DISPLACEMENT] = {"max_cg_displacement", "m",
                                    "maximum vertical displacement of centre of gravity"},
    [METRIC_TIME_MAX_CG_DISPLACEMENT] = {"time_max_cg_displacement", "s",
                                         "time of maximum CG displacement"},
    [METRIC_MAX_STROKE] = {"max_stroke", "m", "maximum shock-absorber stroke"},
    [METRIC_TIME_MAX_STROKE] = {"time_max_stroke", "s", "time of maximum stroke"},
    [METRIC_MAX_TIRE_FORCE] = {"max_tire_force", "N", "maximum tire vertical force"},
    [METRIC_TIME_MAX_TIRE_FORCE] = {"time_max_tire_force", "s", "time of maximum tire force"},
    [METRIC_MAX_STRUT_FORCE] = {"max_strut_force", "N", "maximum strut force"},
    [METRIC_TIME_MAX_STRUT_FORCE] = {"time_max_strut_force", "s", "time of maximum strut force"},
    [METRIC_MAX_TIRE_DEFLECTION] = {"max_tire_deflection", "m", "maximum tire deflection"},
    [METRIC_SYSTEM_ENERGY] = {"system_energy", "J", "shock-absorbing system energy"},
    [METRIC_STRUT_ENERGY] = {"strut_energy", "J", "shock absorber energy"},
    [METRIC_STRUT_EFFICIENCY] = {"strut_efficiency", "1", "shock absorber efficiency"},
    [METRIC_SYSTEM_EFFICIENCY] = {"system_efficiency", "1", "system efficiency"},
    [METRIC_LOAD_FACTOR] = {"load_factor", "1", "load factor, max tire force / weight"},
    [METRIC_ENERGY_RESIDUAL] = {"energy_residual", "1", "energy-balance residual"},
    [METRIC_SINK_SPEED_CONTACT] = {"sink_speed_contact", "m/s", "sink speed at contact"},
    [METRIC_TIME_CONTACT] = {"time_contact", "s", "time of first contact"},
    [METRIC_LIFT] = {"lift", "N", "lift on the sprung mass from touchdown"},
    [METRIC_DROP_MASS] = {"drop_mass", "kg", "dropped mass M1 + M2"},
    [METRIC_EFFECTIVE_MASS] = {"effective_mass", "kg", "effective drop mass, 14 CFR 23.725(b)"},
    [METRIC_EFFECTIVE_MASS_ITERATIONS] = {"effective_mass_iterations", "1",
                                          "iterations on d of the effective mass"},
    [METRIC_SETTLED] = {"settled", "1", "1 when the run ended settled"},
    [METRIC_END_TIME] = {"end_time", "s", "time the run ended"},
};

void metrics_clear(struct metrics *m)
{
    for (int i = 0; i < METRIC_COUNT; i++)
        m->v[i] = NAN;
}

int metrics_peak(struct metrics *m, enum metric which, enum metric at, double value, double t)
{
    if (!isnan(m->v[which]) && !(value > m->v[which])) return 0;
    m->v[which] = value;
    m->v[at] = t;
    return 1;
}

void metrics_finish(struct metrics *m, double weight)
{
    double *v = m->v;
    /* Efficiency = energy absorbed / (peak force x peak travel): 1 for a rectangular
     * load-stroke diagram. */
    v[METRIC_STRUT_EFFICIENCY] =
        v[METRIC_STRUT_ENERGY] / (v[METRIC_MAX_STRUT_FORCE] * v[METRIC_MAX_STROKE]);
    v[METRIC_SYSTEM_EFFICIENCY] =
        v[METRIC_SYSTEM_ENERGY] / (v[METRIC_MAX_TIRE_FORCE] * v[METRIC_MAX_CG_DISPLACEMENT]);
    v[METRIC_LOAD_FACTOR] = v[METRIC_MAX_TIRE_FORCE] / weight;
}

int metrics_find(const char *key)
{
    for (int i = 0; i < METRIC_COUNT; i++)
        if (strcmp(metric_info[i].key, key) == 0) return i;
    return -1;
}
