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
    [METRIC_LIFT_WORK] = {"lift_work", "J", "work of the lift to the max CG displacement"},
    [METRIC_REBOUND] = {"rebound", "1", "rebound: CG rise to tire lift-off / max CG displacement"},
    [METRIC_HISTORY_RESIDUAL] = {"history_residual", "1",
                                 "time-history misfit against the measured history"},
    [METRIC_RELEASE_HEIGHT] = {"release_height", "m", "release height above contact"},
    [METRIC_LIFT_CONTACT] = {"lift_contact", "N", "lift at tire contact"},
    [METRIC_LIFT_RISE_TIME] = {"lift_rise_time", "s", "lift rise time, contact to set-point"},
    [METRIC_LIFT_MAX_RATIO] = {"lift_max_ratio", "1", "largest lift over the impact / set-point"},
    [METRIC_LIFT_MIN_RATIO] = {"lift_min_ratio", "1", "smallest lift over the impact / set-point"},
    [METRIC_LIFT_PRESSURE] = {"lift_pressure", "Pa",
                              "lift-actuator gauge pressure set-point (Eq. 16)"},
    [METRIC_LIFT_SETPOINT_RATIO] = {"lift_setpoint_ratio", "1",
                                    "lift set-point n p pi R^2 / weight (Eq. 16)"},
    [METRIC_ACTUATOR_TRAVEL] = {"actuator_travel", "m", "maximum lift-actuator piston travel"},
    [METRIC_MAX_DRAG_LOAD] = {"max_drag_load", "N", "maximum platform drag load"},
    [METRIC_TIME_MAX_DRAG_LOAD] = {"time_max_drag_load", "s", "time of maximum drag load"},
    [METRIC_SPIN_UP_TIME] = {"spin_up_time", "s", "wheel spin-up time from contact"},
    [METRIC_MAX_AFT_DEFLECTION] = {"max_aft_deflection", "m",
                                   "largest rearward axle deflection under drag"},
    [METRIC_MAX_SPRING_BACK] = {"max_spring_back", "m",
                                "largest forward axle deflection (spring-back)"},
    [METRIC_PLATFORM_FRICTION_WORK] = {"platform_friction_work", "J",
                                       "work of tire-platform friction (slip)"},
    [METRIC_GUIDE_FRICTION_WORK] = {"guide_friction_work", "J",
                                    "work of the basket's guide friction"},
    [METRIC_SINK_SPEED_DEVIATION] = {"sink_speed_deviation", "1",
                                     "sink speed at contact off the condition's, a fraction"},
    [METRIC_ATTITUDE_CHANGE] = {"attitude_change", "rad",
                                "largest change of the landing attitude over the impact"},
    [METRIC_FORCE_DEVIATION] = {"force_deviation", "1",
                                "platform force peak against the body's force balance"},
    [METRIC_ENERGY_DEVIATION] = {"energy_deviation", "1",
                                 "system energy against the condition's impact energy"},
    [METRIC_LIFT_FROM_ENERGY] = {"lift_from_energy", "N",
                                 "the lift that acted, from the energy balance"},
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

void metrics_max(struct metrics *m, enum metric which, double value)
{
    if (isnan(m->v[which]) || value > m->v[which]) m->v[which] = value;
}

void metrics_min(struct metrics *m, enum metric which, double value)
{
    if (isnan(m->v[which]) || value < m->v[which]) m->v[which] = value;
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

double metrics_rebound(double d, double cg)
{
    return d > 0.0 ? (d - cg) / d : NAN;
}

int metrics_find(const char *key)
{
    for (int i = 0; i < METRIC_COUNT; i++)
        if (strcmp(metric_info[i].key, key) == 0) return i;
    return -1;
}
