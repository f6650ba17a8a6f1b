#include "gear.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fieldtab.h"

static int check_table_values(const char *name, const struct table *t, const char *unit,
                              int positive, int nondecreasing, char *err, size_t errlen)
{
    for (size_t i = 0; i < t->n; i++) {
        if (!isfinite(t->x[i]) || !isfinite(t->y[i]) || (positive && !(t->y[i] > 0.0))) {
            snprintf(err, errlen, "%s point %zu = {%g, %g}: expected a %s %s", name, i + 1, t->x[i],
                     t->y[i], positive ? "positive" : "finite", unit);
            return -1;
        }
        if (nondecreasing && i > 0 && t->y[i] < t->y[i - 1]) {
            snprintf(err, errlen,
                     "%s point %zu = {%g, %g}: the force falls below the previous point's %g "
                     "N; a static curve must not decrease",
                     name, i + 1, t->x[i], t->y[i], t->y[i - 1]);
            return -1;
        }
    }
    return 0;
}

static int air_curve_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    (void)f;
    const struct gear *g = obj;
    return check_table_values("strut.air.curve", &g->strut.air.curve, "N", 0, 1, err, errlen);
}

static int air_volume_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    (void)f;
    const struct strut *s = &((const struct gear *)obj)->strut;
    double swept = s->air.area * s->stroke;
    if (!(isfinite(s->air.volume) && s->air.volume > swept)) {
        snprintf(err, errlen,
                 "strut.air.volume = %g m3: must be above strut.air.area * strut.stroke = "
                 "%g m3, or the stroke would compress the air to nothing",
                 s->air.volume, swept);
        return -1;
    }
    return 0;
}

static int pin_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    (void)f;
    const struct gear *g = obj;
    const struct table *pin = &g->strut.oil.main.pin;
    if (check_table_values("strut.oil.main.orifice", pin, "m2", 1, 0, err, errlen)) return -1;
    /* a pin's areas as the constant orifice's: (0, strut.oil.main.area] (Eq. 3: the orifice
     * cannot pass more than the piston pushes) */
    double piston = g->strut.oil.main_piston_area;
    for (size_t i = 0; i < pin->n; i++) {
        if (pin->y[i] > piston) {
            snprintf(err, errlen,
                     "strut.oil.main.orifice point %zu = {%g, %g}: the area is above "
                     "strut.oil.main.area = %g m2; expected an orifice area above 0 m2 and not "
                     "above it",
                     i + 1, pin->x[i], pin->y[i], piston);
            return -1;
        }
    }
    return 0;
}

static int tire_curve_check(const struct fieldtab *f, const void *obj, char *err, size_t errlen)
{
    (void)f;
    const struct tire *t = &((const struct gear *)obj)->tire;
    if (t->curve.n < 2) {
        snprintf(err, errlen, "tire.curve: expected at least 2 points {deflection, force}");
        return -1;
    }
    if (t->curve.x[0] != 0.0 || t->curve.y[0] != 0.0) {
        snprintf(err, errlen,
                 "tire.curve point 1 = {%g, %g}: expected {0, 0}, no force at no deflection",
                 t->curve.x[0], t->curve.y[0]);
        return -1;
    }
    return check_table_values("tire.curve", &t->curve, "N", 0, 1, err, errlen);
}

static int polytropic_air(const void *obj)
{
    return ((const struct gear *)obj)->strut.air.model == STRUT_AIR_POLYTROPIC;
}

static int curve_air(const void *obj)
{
    return ((const struct gear *)obj)->strut.air.model == STRUT_AIR_CURVE;
}

/* the air model is read and marked through an int */
_Static_assert(sizeof(enum strut_air_model) == sizeof(int), "an enum is an int here");

#define AT(member) offsetof(struct gear, member)
#define AREA       "expected an area above 0 m2"
#define CD         "expected a discharge coefficient in (0, 1]"

const struct fieldtab gear_fields[] = {
    {.path = "name",
     .kind = FIELDTAB_NAME,
     .offset = AT(name),
     .unit = "",
     .size = sizeof((struct gear *)0)->name},
    {.path = "description", .kind = FIELDTAB_TEXT, .unit = ""},
    {.path = "sprung_mass",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(sprung_mass),
     .unit = "kg",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 1e6,
     .expect = "expected a mass above 0 kg"},
    {.path = "unsprung_mass",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(unsprung_mass),
     .unit = "kg",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 1e5,
     .expect = "expected a mass above 0 kg"},
    {.path = "strut", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "strut.stroke",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.stroke),
     .unit = "m",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 5.0,
     .expect = "expected a structural stroke above 0 m"},
    {.path = "strut.operating_stroke",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.operating_stroke),
     .unit = "m",
     .flags = FIELDTAB_OPEN | FIELDTAB_ZERO_UNSET,
     .lo = 0.0,
     .hi_field = "strut.stroke",
     .expect = "expected above 0 m and not above strut.stroke"},
    {.path = "strut.limit_stiffness",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.limit_stiffness),
     .unit = "N/m",
     .flags = FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1e13,
     .dflt = 1e8,
     .expect = "expected a stop stiffness above 0 N/m"},
    {.path = "strut.air", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "strut.air.area",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.air.area),
     .unit = "m2",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 10.0,
     .expect = AREA,
     .applies = polytropic_air},
    {.path = "strut.air.volume",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.air.volume),
     .unit = "m3",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_FREE | FIELDTAB_UNBOUNDED,
     .range = "above area * stroke",
     .applies = polytropic_air,
     .check = air_volume_check},
    {.path = "strut.air.pressure",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.air.pressure),
     .unit = "Pa",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = STRUT_P_ATM,
     .hi = 1e9,
     .expect = "expected an ABSOLUTE pressure above the atmosphere's 101325 Pa",
     .applies = polytropic_air},
    {.path = "strut.air.polytropic",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.air.polytropic),
     .unit = "1",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_FREE,
     .lo = 1.0,
     .hi = 1.7,
     .expect = "expected a polytropic exponent from 1.0 (isothermal) to 1.7",
     .applies = polytropic_air},
    {.path = "strut.air.curve",
     .kind = FIELDTAB_POINTS,
     .offset = AT(strut.air.curve),
     .unit = "m, N",
     .flags = FIELDTAB_MARKS,
     .mark = AT(strut.air.model),
     .mark_value = STRUT_AIR_CURVE,
     .xname = "stroke (m)",
     .yname = "force (N)",
     .extrapolation = TABLE_LINEAR,
     .applies = curve_air,
     .check = air_curve_check},
    {.path = "strut.oil",
     .kind = FIELDTAB_GROUP,
     .flags = FIELDTAB_MARKS,
     .mark = AT(strut.oil.present),
     .mark_value = 1},
    {.path = "strut.oil.density",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.density),
     .unit = "kg/m3",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 2e4,
     .expect = "expected a density above 0 kg/m3"},
    {.path = "strut.oil.main", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "strut.oil.main.area",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.main_piston_area),
     .unit = "m2",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 10.0,
     .expect = AREA},
    {.path = "strut.oil.main.orifice",
     .kind = FIELDTAB_NUMBER_OR_POINTS,
     .offset = AT(strut.oil.main.orifice_area),
     .points = AT(strut.oil.main.pin),
     .unit = "m2",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi_field = "strut.oil.main.area",
     .expect = "expected an orifice area above 0 m2 and not above strut.oil.main.area",
     .xname = "stroke (m)",
     .yname = "area (m2)",
     .extrapolation = TABLE_CLAMP,
     .also = "or a metering-pin table",
     .check = pin_check},
    {.path = "strut.oil.main.cd",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.main_cd),
     .unit = "1",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1.0,
     .expect = CD},
    {.path = "strut.oil.rebound",
     .kind = FIELDTAB_GROUP,
     .flags = FIELDTAB_MARKS,
     .mark = AT(strut.oil.has_rebound),
     .mark_value = 1},
    {.path = "strut.oil.rebound.area",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.rebound_piston_area),
     .unit = "m2",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 10.0,
     .expect = AREA},
    {.path = "strut.oil.rebound.cd",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.rebound_cd),
     .unit = "1",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1.0,
     .expect = CD},
    {.path = "strut.oil.rebound.orifice",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.rebound_orifice_area),
     .unit = "m2",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN | FIELDTAB_FREE,
     .lo = 0.0,
     .hi_field = "strut.oil.rebound.area",
     .expect = "expected an orifice area above 0 m2, not above the area"},
    {.path = "strut.oil.rebound.orifice_compression",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.oil.rebound_compression_orifice_area),
     .unit = "m2",
     .lo = 0.0,
     .hi_field = "strut.oil.rebound.area",
     .expect = "expected 0 (valve open) or an orifice area not above the area"},
    {.path = "strut.friction", .kind = FIELDTAB_GROUP},
    {.path = "strut.friction.seal",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.friction.seal),
     .unit = "1",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1.0,
     .expect = "expected a coefficient from 0 to 1"},
    {.path = "strut.friction.bending",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.friction.bending),
     .unit = "1",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 1.0,
     .expect = "expected a coefficient from 0 to 1"},
    {.path = "strut.friction.velocity",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.friction.velocity),
     .unit = "m/s",
     .flags = FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 1.0,
     .dflt = 1e-3,
     .expect = "expected a regularisation velocity above 0 m/s"},
    /* left out of the canonical form without a stiffness: gears stored before schema 6 keep
     * their hash */
    {.path = "strut.fore_aft", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_ZERO_UNSET},
    {.path = "strut.fore_aft.stiffness",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.fore_aft.stiffness),
     .unit = "N/m",
     .flags = FIELDTAB_REQUIRED,
     .lo = 0.0,
     .hi = 1e12,
     .expect = "expected a fore-aft stiffness from 0 N/m (0: not given)"},
    {.path = "strut.fore_aft.damping",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(strut.fore_aft.damping),
     .unit = "N s/m",
     .lo = 0.0,
     .hi = 1e9,
     .expect = "expected a fore-aft damping from 0 N s/m"},
    {.path = "tire", .kind = FIELDTAB_GROUP, .flags = FIELDTAB_REQUIRED},
    {.path = "tire.count",
     .kind = FIELDTAB_COUNT,
     .offset = AT(tire.count),
     .unit = "tires",
     .lo = 1,
     .hi = 32,
     .dflt = 1,
     .expect = "expected 1 to 32 tires"},
    {.path = "tire.radius",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(tire.radius),
     .unit = "m",
     .flags = FIELDTAB_REQUIRED | FIELDTAB_OPEN,
     .lo = 0.0,
     .hi = 5.0,
     .expect = "expected an unloaded radius above 0 m"},
    {.path = "tire.damping",
     .kind = FIELDTAB_NUMBER,
     .offset = AT(tire.damping),
     .unit = "s/m",
     .flags = FIELDTAB_FREE,
     .lo = 0.0,
     .hi = 10.0,
     .dflt = 0.04,
     .expect = "expected a damping coefficient from 0 s/m"},
    {.path = "tire.curve",
     .kind = FIELDTAB_POINTS,
     .offset = AT(tire.curve),
     .unit = "m, N",
     .flags = FIELDTAB_REQUIRED,
     .xname = "deflection (m)",
     .yname = "force (N)",
     .extrapolation = TABLE_LINEAR,
     .check = tire_curve_check},
    {.path = "tire.scale",
     .kind = FIELDTAB_SCALE,
     .offset = AT(tire.curve),
     .unit = "1",
     .flags = FIELDTAB_FREE | FIELDTAB_UNBOUNDED},
    {.path = "tire.progression",
     .kind = FIELDTAB_SCALE,
     .offset = AT(tire.curve),
     .unit = "1",
     .flags = FIELDTAB_FREE | FIELDTAB_UNBOUNDED},
    {.path = NULL},
};

int gear_check(const struct gear *g, char *err, size_t errlen)
{
    return fieldtab_check(gear_fields, g, err, errlen);
}

int gear_get_parameter(const struct gear *g, const char *path, double *v)
{
    const struct fieldtab *f = fieldtab_find(gear_fields, path);
    if (f && f->kind == FIELDTAB_SCALE) { /* the curve as given: scale 1, progression 0 */
        *v = strcmp(f->path, "tire.progression") == 0 ? 0.0 : 1.0;
        return 0;
    }
    double *p = fieldtab_parameter(gear_fields, path, (struct gear *)g);
    if (!p) return -1;
    *v = *p;
    return 0;
}

int gear_set_parameter(struct gear *g, const struct gear *base, const char *path, double value)
{
    const struct fieldtab *f = fieldtab_find(gear_fields, path);
    if (f && f->kind == FIELDTAB_SCALE) { /* the curve at f->offset, base's shaped into g's */
        struct table *t = (struct table *)((char *)g + f->offset);
        const struct table *b = (const struct table *)((const char *)base + f->offset);
        if (strcmp(f->path, "tire.progression") == 0)
            g->tire.shape_progression = value;
        else
            g->tire.shape_scale = value;
        double scale = g->tire.shape_scale != 0.0 ? g->tire.shape_scale : 1.0;
        double progression = g->tire.shape_progression;
        /* f(delta) = scale f0(delta) (delta / delta_n)^progression, delta_n the last point's
         * deflection: a stiffening curve for a progression above 0, the same force there */
        double xn = t->n ? b->x[t->n - 1] : 0.0;
        for (size_t i = 0; i < t->n && i < b->n; i++)
            t->y[i] = progression == 0.0 || !(b->x[i] > 0.0 && xn > 0.0)
                          ? b->y[i] * scale
                          : b->y[i] * scale * pow(b->x[i] / xn, progression);
        return 0;
    }
    double *p = fieldtab_parameter(gear_fields, path, g);
    if (!p) return -1;
    *p = value;
    return 0;
}

int gear_copy(struct gear *dst, const struct gear *src)
{
    *dst = *src;
    memset(&dst->strut.air.curve, 0, sizeof dst->strut.air.curve);
    memset(&dst->strut.oil.main.pin, 0, sizeof dst->strut.oil.main.pin);
    memset(&dst->tire.curve, 0, sizeof dst->tire.curve);
    if (table_copy(&dst->strut.air.curve, &src->strut.air.curve) ||
        table_copy(&dst->strut.oil.main.pin, &src->strut.oil.main.pin) ||
        table_copy(&dst->tire.curve, &src->tire.curve)) {
        gear_free(dst);
        return -1;
    }
    return 0;
}

void gear_free(struct gear *g)
{
    if (!g) return;
    strut_free(&g->strut);
    tire_free(&g->tire);
}
