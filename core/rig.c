#include "rig.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "strut.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* The default slip curve: the shape of Pacejka's "magic formula", mu_p sin(C atan(B s)),
 * with B = 15 and C = 1.5: the peak mu_p at s = tan(pi / 3) / B = 0.115, 0.77 mu_p at full
 * slide (s = 1), a typical dry-surface curve (docs/rig-file.md). */
#define SLIP_B 15.0
#define SLIP_C 1.5

static const char *const radius_rule_names[RIG_RADIUS_RULE_COUNT] = {
    [RIG_RADIUS_THIRD] = "R - delta/3",
    [RIG_RADIUS_FULL] = "R - delta",
    [RIG_RADIUS_UNLOADED] = "R",
};

const char *rig_radius_rule_name(enum rig_radius_rule rule)
{
    return rule >= 0 && rule < RIG_RADIUS_RULE_COUNT ? radius_rule_names[rule] : "?";
}

int rig_radius_rule_parse(const char *name, enum rig_radius_rule *rule)
{
    for (int i = 0; i < RIG_RADIUS_RULE_COUNT; i++) {
        if (strcmp(name, radius_rule_names[i]) == 0) {
            *rule = (enum rig_radius_rule)i;
            return 0;
        }
    }
    return -1;
}

int rig_check(const struct rig *r, char *err, size_t errlen)
{
    const struct rig_actuator *a = &r->actuator;
    CHECK_RANGE("basket_mass", r->basket_mass, "kg", 0.0, 0, 1e6, "expected a mass from 0 kg");
    if (a->count < 1 || a->count > 64) {
        snprintf(err, errlen, "actuator.count = %d: expected 1 to 64 actuators (n of Eq. 16)",
                 a->count);
        return -1;
    }
    CHECK_RANGE("actuator.radius", a->radius, "m", 0.0, 1, 2.0,
                "expected a piston radius above 0 m (R of Eq. 16)");
    CHECK_RANGE(
        "actuator.rod_mass", a->rod_mass, "kg", 0.0, 1, 1e4,
        "expected a piston-rod mass above 0 kg (M_L of Eq. 9); a tiny one models a massless "
        "piston");
    CHECK_RANGE("actuator.stroke", a->stroke, "m", 0.0, 1, 10.0,
                "expected a piston travel above 0 m");
    CHECK_RANGE("actuator.stop_stiffness", a->stop_stiffness, "N/m", 0.0, 1, 1e13,
                "expected a stop stiffness above 0 N/m");
    CHECK_RANGE("actuator.volume", a->volume, "m3", 0.0, 0, 1e6,
                "expected 0 (constant air force, Eq. 10) or an air volume above 0 m3");
    CHECK_RANGE("actuator.tank_volume", a->tank_volume, "m3", 0.0, 0, 1e9,
                "expected a tank volume from 0 m3");
    if (a->volume > 0.0) {
        CHECK_RANGE("actuator.polytropic", a->polytropic, "", 1.0, 0, 1.7,
                    "expected a polytropic exponent from 1.0 (isothermal) to 1.7");
        double swept = a->count * M_PI * a->radius * a->radius * a->stroke;
        double total = a->count * a->volume + a->tank_volume;
        if (!(total > swept)) {
            snprintf(err, errlen,
                     "actuator.volume = %g m3: actuators and tank (%g m3) must hold more than "
                     "the pistons sweep over their stroke (%g m3)",
                     a->volume, total, swept);
            return -1;
        }
    }
    CHECK_RANGE("actuator.pad_stiffness", a->pad_stiffness, "N/m", 0.0, 1, 1e13,
                "expected a pad stiffness above 0 N/m (K_L of Eq. 8)");
    CHECK_RANGE("actuator.pad_damping", a->pad_damping, "N s/m", 0.0, 0, 1e9,
                "expected a pad damping from 0 N s/m (C_L of Eq. 8)");
    CHECK_RANGE("actuator.cap_gap", a->cap_gap, "m", -1.0, 0, 1.0,
                "expected a gap from -1 to 1 m (0: the basket meets the caps as the tire touches)");
    if (r->lift_pressure != 0.0)
        CHECK_RANGE("lift.pressure", r->lift_pressure, "Pa", 0.0, 1, 1e8,
                    "expected a GAUGE set-point above 0 Pa, or no pressure (from the lift ratio)");
    CHECK_RANGE("lift.ratio", r->lift_ratio, "", 0.0, 0, 1.0,
                "expected a lift ratio from 0 to 1 (Eq. 10: N <= 1.0), or none (the condition's)");
    if (r->lift_ratio > 0.0 && r->lift_pressure > 0.0) {
        snprintf(err, errlen,
                 "lift: give a ratio or a pressure, not both (ratio %g, pressure %g Pa)",
                 r->lift_ratio, r->lift_pressure);
        return -1;
    }
    CHECK_RANGE("guide.friction", r->guide_friction, "N", 0.0, 0, 1e7,
                "expected a friction force from 0 N");
    CHECK_RANGE("guide.velocity", r->guide_velocity, "m/s", 0.0, 1, 1.0,
                "expected a regularisation velocity above 0 m/s");
    CHECK_RANGE("platform.friction", r->platform_friction, "", 0.0, 0, 2.0,
                "expected a friction coefficient from 0 to 2");
    if (r->slip_curve.n) {
        const struct table *t = &r->slip_curve;
        if (t->x[0] != 0.0 || t->y[0] != 0.0) {
            snprintf(err, errlen,
                     "platform.slip_curve point 1 = {%g, %g}: expected {0, 0}, no friction "
                     "without slip",
                     t->x[0], t->y[0]);
            return -1;
        }
        for (size_t i = 0; i < t->n; i++) {
            if (!(isfinite(t->y[i]) && t->y[i] >= 0.0 && t->y[i] <= 2.0)) {
                snprintf(err, errlen,
                         "platform.slip_curve point %zu = {%g, %g}: expected a fraction of "
                         "platform.friction from 0 to 2",
                         i + 1, t->x[i], t->y[i]);
                return -1;
            }
        }
    }
    CHECK_RANGE("wheel.inertia", r->wheel_inertia, "kg m2", 0.0, 1, 1e4,
                "expected a wheel inertia above 0 kg m2 (I_U of Eq. 9)");
    CHECK_RANGE("wheel.prespin", r->prespin, "", -2.0, 0, 2.0,
                "expected a fraction of the rolling speed from -2 to 2 (0: none, 1: rolling)");
    return 0;
}

double rig_piston_area(const struct rig *r)
{
    return r->actuator.count * M_PI * r->actuator.radius * r->actuator.radius;
}

double rig_setpoint_pressure(const struct rig *r, double lift_ratio, double weight)
{
    if (r->lift_pressure > 0.0) return r->lift_pressure;
    if (r->lift_ratio > 0.0) lift_ratio = r->lift_ratio;
    /* Eq. 10 and 16: T = n p pi R^2 = F_a = N (M_C + M_U) g */
    return lift_ratio * weight / rig_piston_area(r);
}

/* The total air volume at the top stop, and its ratio V / V0 at travel y. */
static double air_volume(const struct rig *r)
{
    return r->actuator.count * r->actuator.volume + r->actuator.tank_volume;
}

static double volume_ratio(const struct rig *r, double travel)
{
    double v = 1.0 - rig_piston_area(r) * travel / air_volume(r);
    return v > 1e-6 ? v : 1e-6;
}

double rig_air_pressure(const struct rig *r, double p0, double travel)
{
    if (!(r->actuator.volume > 0.0)) return p0;
    /* polytropic p V^n constant, in absolute pressure */
    double pa = (p0 + STRUT_P_ATM) * pow(volume_ratio(r, travel), -r->actuator.polytropic);
    return pa - STRUT_P_ATM;
}

double rig_air_force(const struct rig *r, double p0, double travel, double *slope)
{
    double area = rig_piston_area(r);
    if (!(r->actuator.volume > 0.0)) {
        if (slope) *slope = 0.0;
        return area * p0; /* Eq. 10: constant */
    }
    /* Eq. 16 with p from the gas law: the piston's travel y sweeps the area n pi R^2 out of the
     * shared volume of the actuators and the tank. */
    double ratio = volume_ratio(r, travel);
    double pa = (p0 + STRUT_P_ATM) * pow(ratio, -r->actuator.polytropic);
    if (slope) *slope = area * r->actuator.polytropic * pa / ratio * (area / air_volume(r));
    return area * (pa - STRUT_P_ATM);
}

double rig_air_energy(const struct rig *r, double p0, double travel)
{
    double area = rig_piston_area(r);
    if (!(r->actuator.volume > 0.0)) return area * p0 * travel;
    /* The integral of the polytropic force, as for the strut's air spring (Eq. 2):
     * p0a V0 / (n - 1) [(V/V0)^(1-n) - 1] - p_atm A y, and -p0a V0 ln(V/V0) - p_atm A y at
     * n = 1. */
    double v0 = air_volume(r), n = r->actuator.polytropic, pa0 = p0 + STRUT_P_ATM;
    double ratio = volume_ratio(r, travel);
    double gas = fabs(n - 1.0) < 1e-12 ? -pa0 * v0 * log(ratio)
                                       : pa0 * v0 / (n - 1.0) * (pow(ratio, 1.0 - n) - 1.0);
    return gas - STRUT_P_ATM * area * travel;
}

double rig_friction(const struct rig *r, double slip, double *slope)
{
    double sign = slip < 0.0 ? -1.0 : 1.0, s = fabs(slip), f, df;
    if (r->slip_curve.n) {
        f = table_eval(&r->slip_curve, s, &df);
    } else {
        double u = SLIP_B * s;
        f = sin(SLIP_C * atan(u));
        df = cos(SLIP_C * atan(u)) * SLIP_C * SLIP_B / (1.0 + u * u);
    }
    if (slope) *slope = r->platform_friction * df; /* odd function: even derivative */
    return sign * r->platform_friction * f;
}

double rig_rolling_radius(const struct rig *r, double radius, double deflection, double *slope)
{
    double d = deflection > 0.0 ? deflection : 0.0;
    double k = r->radius_rule == RIG_RADIUS_THIRD  ? 1.0 / 3.0
               : r->radius_rule == RIG_RADIUS_FULL ? 1.0
                                                   : 0.0;
    if (slope) *slope = deflection > 0.0 ? -k : 0.0;
    return radius - k * d; /* Eq. 9 (R - delta/3) or Eq. 13 (R - delta), erratum 5 */
}

const char *const rig_parameters[] = {"actuator.pad.stiffness",
                                      "actuator.pad.damping",
                                      "actuator.rod_mass",
                                      "actuator.volume",
                                      "actuator.tank_volume",
                                      "actuator.polytropic",
                                      "actuator.cap_gap",
                                      "guide.friction",
                                      "platform.friction",
                                      "wheel.inertia",
                                      NULL};

static double *rig_field(struct rig *r, const char *path)
{
    struct rig_actuator *a = &r->actuator;
    double *fields[] = {&a->pad_stiffness,     &a->pad_damping,  &a->rod_mass, &a->volume,
                        &a->tank_volume,       &a->polytropic,   &a->cap_gap,  &r->guide_friction,
                        &r->platform_friction, &r->wheel_inertia};
    for (int i = 0; rig_parameters[i]; i++)
        if (strcmp(path, rig_parameters[i]) == 0) return fields[i];
    return NULL;
}

int rig_get_parameter(const struct rig *r, const char *path, double *v)
{
    double *f = rig_field((struct rig *)r, path);
    if (!f) return -1;
    *v = *f;
    return 0;
}

int rig_set_parameter(struct rig *r, const char *path, double v)
{
    double *f = rig_field(r, path);
    if (!f) return -1;
    *f = v;
    return 0;
}

int rig_copy(struct rig *dst, const struct rig *src)
{
    *dst = *src;
    memset(&dst->slip_curve, 0, sizeof dst->slip_curve);
    return table_copy(&dst->slip_curve, &src->slip_curve);
}

void rig_free(struct rig *r)
{
    if (!r) return;
    table_free(&r->slip_curve);
}
