#include "condition.h"

#include <math.h>
#include <stdio.h>

int drop_condition_check(const struct drop_condition *c, char *err, size_t errlen)
{
    if (!(isfinite(c->sink_speed) && c->sink_speed >= 0.0 && c->sink_speed <= 20.0)) {
        snprintf(err, errlen, "sink_speed = %g m/s: expected 0 to 20 m/s", c->sink_speed);
        return -1;
    }
    if (!(isfinite(c->lift_ratio) && c->lift_ratio >= 0.0 && c->lift_ratio <= 1.0)) {
        snprintf(err, errlen, "lift_ratio = %g: expected 0 to 1 (Eq. 10: N <= 1)", c->lift_ratio);
        return -1;
    }
    if (!(isfinite(c->release_height) && c->release_height >= 0.0 && c->release_height <= 20.0)) {
        snprintf(err, errlen, "release_height = %g m: expected 0 to 20 m", c->release_height);
        return -1;
    }
    if (!(isfinite(c->drop_mass) && c->drop_mass >= 0.0)) {
        snprintf(err, errlen, "drop_mass = %g kg: expected above 0 kg (or 0: the gear's)",
                 c->drop_mass);
        return -1;
    }
    if (!(isfinite(c->attitude) && fabs(c->attitude) <= 0.5236)) {
        snprintf(err, errlen, "attitude = %g rad: expected -0.5236 to 0.5236 rad (30 degrees)",
                 c->attitude);
        return -1;
    }
    if (!(isfinite(c->horizontal_speed) && c->horizontal_speed >= 0.0 &&
          c->horizontal_speed <= 150.0)) {
        snprintf(err, errlen, "horizontal_speed = %g m/s: expected 0 to 150 m/s",
                 c->horizontal_speed);
        return -1;
    }
    return 0;
}

double drop_condition_fall_speed(double h, double mu)
{
    return sqrt(2.0 * DROP_G * h * (1.0 - mu));
}

double drop_condition_fall_height(double v, double mu)
{
    return v * v / (2.0 * DROP_G * (1.0 - mu));
}

double drop_condition_mass(const struct drop_condition *c, const struct gear *g)
{
    return c->drop_mass > 0.0 ? c->drop_mass : g->sprung_mass + g->unsprung_mass;
}

int drop_condition_gear(const struct gear *g, const struct drop_condition *c, struct gear *out,
                        char *err, size_t errlen)
{
    *out = *g;
    if (!(c->drop_mass > 0.0)) return 0;
    out->sprung_mass = c->drop_mass - g->unsprung_mass;
    if (!(out->sprung_mass > 0.0)) {
        snprintf(err, errlen, "drop_mass = %g kg: not above the unsprung mass %g kg", c->drop_mass,
                 g->unsprung_mass);
        return -1;
    }
    return 0;
}

void drop_options_default(struct drop_options *o)
{
    o->duration = 1.0;
    o->rate = 1000.0;
    o->rtol = 1e-6;
    o->max_step = 5e-3;
    o->settle_velocity = 1e-3;
    o->start_height = 0.0;
    o->keep_history = 1;
    o->lift_law = NULL;
    o->lift_user = NULL;
    o->probe = NULL;
}

int drop_options_check(const struct drop_options *o, char *err, size_t errlen)
{
    if (!(o->rtol >= 1e-12 && o->rtol <= 1e-2)) {
        snprintf(err, errlen, "rtol = %g: expected 1e-12 to 1e-2", o->rtol);
        return -1;
    }
    if (!(o->duration > 0.0 && o->duration <= 60.0)) {
        snprintf(err, errlen, "duration = %g s: expected above 0 s, at most 60 s", o->duration);
        return -1;
    }
    if (!(o->rate >= 1.0 && o->rate <= 1e6)) {
        snprintf(err, errlen, "rate = %g Hz: expected 1 Hz to 1 MHz", o->rate);
        return -1;
    }
    if (!(o->max_step > 0.0 && o->max_step <= 1.0)) {
        snprintf(err, errlen, "max_step = %g s: expected above 0 s, at most 1 s", o->max_step);
        return -1;
    }
    if (!(isfinite(o->start_height) && o->start_height >= 0.0 && o->start_height <= 20.0)) {
        snprintf(err, errlen, "start_height = %g m: expected 0 to 20 m", o->start_height);
        return -1;
    }
    return 0;
}
