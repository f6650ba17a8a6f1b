#include "rig.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fieldtab.h"
#include "strut.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* The default slip curve: the shape of Pacejka's "magic formula", mu_p sin(C atan(B s)),
 * with B = 15 and C = 1.5: the peak mu_p at s = tan(pi / 3) / B = 0.115, 0.77 mu_p at full
 * slide (s = 1), a typical dry-surface curve (docs/rig-file.md). */
#define SLIP_B 15.0
#define SLIP_C 1.5

const char *const rig_radius_rules[RIG_RADIUS_RULE_COUNT + 1] = {
    [RIG_RADIUS_THIRD] = "R - delta/3",
    [RIG_RADIUS_FULL] = "R - delta",
    [RIG_RADIUS_UNLOADED] = "R",
};

static int polytropic_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    const struct rig *r = obj;
    const struct rig_actuator *a = &r->actuator;
    if (!(a->volume > 0.0)) return 0; /* Eq. 10's constant force: no gas law */
    if (fieldtab_check_bounds(rig_fields, f, obj, err, errlen)) return -1;
    double swept = a->count * M_PI * a->radius * a->radius * a->stroke;
    double total = a->count * a->volume + a->tank_volume;
    if (!(total > swept)) {
        snprintf(err, errlen,
                 "actuator.volume = %g m3: actuators and tank (%g m3) must hold more than "
                 "the pistons sweep over their stroke (%g m3)",
                 a->volume, total, swept);
        return -1;
    }
    return 0;
}

static int lift_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    (void)f;
    const struct rig *r = obj;
    if (r->lift_ratio > 0.0 && r->lift_pressure > 0.0) {
        snprintf(err, errlen,
                 "lift: give a ratio or a pressure, not both (ratio %g, pressure %g Pa)",
                 r->lift_ratio, r->lift_pressure);
        return -1;
    }
    return 0;
}

static int slip_curve_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    (void)f;
    const struct table *t = &((const struct rig *)obj)->slip_curve;
    if (!t->n) return 0; /* the default curve */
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
    return 0;
}

/* the rolling-radius rule is read as a choice through an int */
_Static_assert(sizeof(enum rig_radius_rule) == sizeof(int), "an enum is an int here");

#define AT(member) offsetof(struct rig, member)

const struct fieldtab rig_fields[] = {
    {.path = "name",
     .kind = FIELDTAB_NAME,
     .offset = AT(name),
     .unit = "",
     .size = sizeof((struct rig *)0)->name},
    {.path = "description", .kind = FIELDTAB_TEXT, .unit = ""},
    {.path = "basket_mass",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(basket_mass),
     .unit = "kg",
     .lo = 0.0,
     .hi = 1e6,
     .expect = "expected a mass from 0 kg"},
    {.path = "actuator", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "actuator.count",
     .kind = FIELDTAB_COUNT,
     .offset = AT(actuator.count),
     .unit = "actuators",
     .flags = FIELDTAB_REQUIRED,
     .lo = 1,
     .hi = 64,
     .expect = "expected 1 to 64 actuators (n of Eq. 16)"},
    {.path = "actuator.radius",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.radius),
     .unit = "m",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 2.0,
     .expect = "expected a piston radius above 0 m (R of Eq. 16)"},
    {.path = "actuator.rod_mass",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.rod_mass),
     .unit = "kg",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e4,
     .expect = "expected a piston-rod mass above 0 kg (M_L of Eq. 9); a tiny one models a "
               "massless piston"},
    {.path = "actuator.stroke",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.stroke),
     .unit = "m",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 10.0,
     .expect = "expected a piston travel above 0 m"},
    {.path = "actuator.stop_stiffness",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.stop_stiffness),
     .unit = "N/m",
     .flags = FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 1e13,
     .dflt = 1e8,
     .expect = "expected a stop stiffness above 0 N/m"},
    {.path = "actuator.volume",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.volume),
     .unit = "m3",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e6,
     .expect = "expected 0 (constant air force, Eq. 10) or an air volume above 0 m3"},
    {.path = "actuator.tank_volume",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.tank_volume),
     .unit = "m3",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e9,
     .expect = "expected a tank volume from 0 m3"},
    /* checked with the gas law, when there is an air volume */
    {.path = "actuator.polytropic",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.polytropic),
     .unit = "1",
     .flags = FIELDTAB_FREE | FIELDTAB_BOUNDS_BY_CHECK,
     .lo = 1.0,
     .hi = 1.7,
     .dflt = 1.4,
     .expect = "expected a polytropic exponent from 1.0 (isothermal) to 1.7",
     .check = polytropic_check},
    {.path = "actuator.pad", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "actuator.pad.stiffness",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.pad_stiffness),
     .unit = "N/m",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e13,
     .expect = "expected a pad stiffness above 0 N/m (K_L of Eq. 8)"},
    {.path = "actuator.pad.damping",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.pad_damping),
     .unit = "N s/m",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e9,
     .expect = "expected a pad damping from 0 N s/m (C_L of Eq. 8)"},
    {.path = "actuator.cap_gap",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(actuator.cap_gap),
     .unit = "m",
     .flags = FIELDTAB_FREE,
     .lo = -1.0,
     .hi = 1.0,
     .expect = "expected a gap from -1 to 1 m (0: the basket meets the caps as the tire touches)"},
    {.path = "lift", .kind = FIELDTAB_GROUP},
    {.path = "lift.ratio",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(lift_ratio),
     .unit = "1",
     .flags = FIELDTAB_ZERO_UNSET,
     .lo = 0.0,
     .hi = 1.0,
     .expect = "expected a lift ratio from 0 to 1 (Eq. 10: N <= 1.0), or none (the condition's)"},
    {.path = "lift.pressure",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(lift_pressure),
     .unit = "Pa",
     .flags = FIELDTAB_OPEN | FIELDTAB_ZERO_UNSET,
     .lo = 0.0,
     .hi = 1e8,
     .expect = "expected a GAUGE set-point above 0 Pa, or no pressure (from the lift ratio)",
     .check = lift_check},
    {.path = "guide", .kind = FIELDTAB_GROUP},
    {.path = "guide.friction",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(guide_friction),
     .unit = "N",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e7,
     .expect = "expected a friction force from 0 N"},
    {.path = "guide.velocity",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(guide_velocity),
     .unit = "m/s",
     .flags = FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 1.0,
     .dflt = 1e-3,
     .expect = "expected a regularisation velocity above 0 m/s"},
    {.path = "platform", .kind = FIELDTAB_GROUP},
    {.path = "platform.friction",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(platform_friction),
     .unit = "1",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 2.0,
     .dflt = 0.8,
     .expect = "expected a friction coefficient from 0 to 2"},
    {.path = "platform.slip_curve",
     .kind = FIELDTAB_POINTS,
     .offset = AT(slip_curve),
     .unit = "1, 1",
     .xname = "slip ratio",
     .yname = "friction / platform.friction",
     .extrapolation = TABLE_CLAMP,
     .check = slip_curve_check},
    {.path = "wheel", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "wheel.inertia",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(wheel_inertia),
     .unit = "kg m2",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e4,
     .expect = "expected a wheel inertia above 0 kg m2 (I_U of Eq. 9)"},
    {.path = "wheel.rolling_radius",
     .kind = FIELDTAB_CHOICE,
     .offset = AT(radius_rule),
     .unit = "",
     .flags = FIELDTAB_UNBOUNDED,
     .dflt = RIG_RADIUS_THIRD,
     .choices = rig_radius_rules,
     .expect = "expected \"R - delta/3\" (Eq. 9), \"R - delta\" (Eq. 13) or \"R\""},
    {.path = "wheel.prespin",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(prespin),
     .unit = "1",
     .lo = -2.0,
     .hi = 2.0,
     .expect = "expected a fraction of the rolling speed from -2 to 2 (0: none, 1: rolling)"},
    {.path = NULL},
};

int rig_check(const struct rig *r, char *err, size_t errlen)
{
    return fieldtab_check(rig_fields, r, err, errlen);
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
    } else if (s == 0.0) { /* no slip (a vertical drop): the values below at u = 0, exactly */
        f = 0.0;
        df = SLIP_C * SLIP_B;
    } else {
        double u = SLIP_B * s, a = SLIP_C * atan(u);
        f = sin(a);
        df = cos(a) * SLIP_C * SLIP_B / (1.0 + u * u);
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

int rig_get_parameter(const struct rig *r, const char *path, double *v)
{
    double *f = fieldtab_parameter(rig_fields, path, (struct rig *)r);
    if (!f) return -1;
    *v = *f;
    return 0;
}

int rig_set_parameter(struct rig *r, const char *path, double v)
{
    double *f = fieldtab_parameter(rig_fields, path, r);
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
