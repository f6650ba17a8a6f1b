#include "gear.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"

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

static int check_strut(const struct strut *s, char *err, size_t errlen)
{
    CHECK_RANGE("strut.stroke", s->stroke, "m", 0.0, 1, 5.0,
                "expected a structural stroke above 0 m");
    if (s->operating_stroke != 0.0)
        CHECK_RANGE("strut.operating_stroke", s->operating_stroke, "m", 0.0, 1, s->stroke,
                    "expected above 0 m and not above strut.stroke");
    CHECK_RANGE("strut.limit_stiffness", s->limit_stiffness, "N/m", 0.0, 1, 1e13,
                "expected a stop stiffness above 0 N/m");

    const struct strut_air *a = &s->air;
    if (a->model == STRUT_AIR_POLYTROPIC) {
        CHECK_RANGE("strut.air.area", a->area, "m2", 0.0, 1, 10.0, "expected an area above 0 m2");
        CHECK_RANGE("strut.air.pressure", a->pressure, "Pa", STRUT_P_ATM, 1, 1e9,
                    "expected an ABSOLUTE pressure above the atmosphere's 101325 Pa");
        CHECK_RANGE("strut.air.polytropic", a->polytropic, "", 1.0, 0, 1.7,
                    "expected a polytropic exponent from 1.0 (isothermal) to 1.7");
        double swept = a->area * s->stroke;
        if (!(isfinite(a->volume) && a->volume > swept)) {
            snprintf(err, errlen,
                     "strut.air.volume = %g m3: must be above strut.air.area * strut.stroke = "
                     "%g m3, or the stroke would compress the air to nothing",
                     a->volume, swept);
            return -1;
        }
    } else if (check_table_values("strut.air.curve", &a->curve, "N", 0, 1, err, errlen)) {
        return -1;
    }

    const struct strut_oil *o = &s->oil;
    if (o->present) {
        CHECK_RANGE("strut.oil.density", o->density, "kg/m3", 0.0, 1, 2e4,
                    "expected a density above 0 kg/m3");
        CHECK_RANGE("strut.oil.main.area", o->main_area, "m2", 0.0, 1, 10.0,
                    "expected an area above 0 m2");
        CHECK_RANGE("strut.oil.main.cd", o->main_cd, "", 0.0, 1, 1.0,
                    "expected a discharge coefficient in (0, 1]");
        if (o->main.pin.n) {
            if (check_table_values("strut.oil.main.orifice", &o->main.pin, "m2", 1, 0, err, errlen))
                return -1;
        } else {
            CHECK_RANGE("strut.oil.main.orifice", o->main.area, "m2", 0.0, 1, o->main_area,
                        "expected an orifice area above 0 m2 and not above strut.oil.main.area");
        }
        if (o->has_rebound) {
            CHECK_RANGE("strut.oil.rebound.area", o->rebound_area, "m2", 0.0, 1, 10.0,
                        "expected an area above 0 m2");
            CHECK_RANGE("strut.oil.rebound.cd", o->rebound_cd, "", 0.0, 1, 1.0,
                        "expected a discharge coefficient in (0, 1]");
            CHECK_RANGE("strut.oil.rebound.orifice", o->rebound_orifice, "m2", 0.0, 1,
                        o->rebound_area, "expected an orifice area above 0 m2, not above the area");
            CHECK_RANGE("strut.oil.rebound.orifice_compression", o->rebound_orifice_compression,
                        "m2", 0.0, 0, o->rebound_area,
                        "expected 0 (valve open) or an orifice area not above the area");
        }
    }
    CHECK_RANGE("strut.friction.seal", s->friction.seal, "", 0.0, 0, 1.0,
                "expected a coefficient from 0 to 1");
    CHECK_RANGE("strut.friction.bending", s->friction.bending, "", 0.0, 0, 1.0,
                "expected a coefficient from 0 to 1");
    CHECK_RANGE("strut.friction.velocity", s->friction.velocity, "m/s", 0.0, 1, 1.0,
                "expected a regularisation velocity above 0 m/s");
    CHECK_RANGE("strut.fore_aft.stiffness", s->fore_aft.stiffness, "N/m", 0.0, 0, 1e12,
                "expected a fore-aft stiffness from 0 N/m (0: not given)");
    CHECK_RANGE("strut.fore_aft.damping", s->fore_aft.damping, "N s/m", 0.0, 0, 1e9,
                "expected a fore-aft damping from 0 N s/m");
    return 0;
}

static int check_tire(const struct tire *t, char *err, size_t errlen)
{
    if (t->count < 1 || t->count > 32) {
        snprintf(err, errlen, "tire.count = %d: expected 1 to 32 tires", t->count);
        return -1;
    }
    CHECK_RANGE("tire.radius", t->radius, "m", 0.0, 1, 5.0,
                "expected an unloaded radius above 0 m");
    CHECK_RANGE("tire.damping", t->damping, "s/m", 0.0, 0, 10.0,
                "expected a damping coefficient from 0 s/m");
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

int gear_check(const struct gear *g, char *err, size_t errlen)
{
    CHECK_RANGE("sprung_mass", g->sprung_mass, "kg", 0.0, 1, 1e6, "expected a mass above 0 kg");
    CHECK_RANGE("unsprung_mass", g->unsprung_mass, "kg", 0.0, 1, 1e5, "expected a mass above 0 kg");
    if (check_strut(&g->strut, err, errlen)) return -1;
    return check_tire(&g->tire, err, errlen);
}

const char *const gear_parameters[] = {"strut.air.volume",
                                       "strut.air.pressure",
                                       "strut.air.polytropic",
                                       "strut.limit_stiffness",
                                       "strut.oil.main.area",
                                       "strut.oil.main.cd",
                                       "strut.oil.main.orifice",
                                       "strut.oil.rebound.area",
                                       "strut.oil.rebound.cd",
                                       "strut.oil.rebound.orifice",
                                       "strut.friction.seal",
                                       "strut.friction.bending",
                                       "tire.damping",
                                       "tire.scale",
                                       NULL};

/* The field behind a path, or NULL (tire.scale has none: it acts on the curve). */
static double *parameter_field(struct gear *g, const char *path)
{
    struct strut *s = &g->strut;
    int poly = s->air.model == STRUT_AIR_POLYTROPIC, oil = s->oil.present;
    int reb = oil && s->oil.has_rebound;
    const struct {
        const char *path;
        double *field;
        int applies;
    } map[] = {
        {"strut.air.volume", &s->air.volume, poly},
        {"strut.air.pressure", &s->air.pressure, poly},
        {"strut.air.polytropic", &s->air.polytropic, poly},
        {"strut.limit_stiffness", &s->limit_stiffness, 1},
        {"strut.oil.main.area", &s->oil.main_area, oil},
        {"strut.oil.main.cd", &s->oil.main_cd, oil},
        {"strut.oil.main.orifice", &s->oil.main.area, oil && s->oil.main.pin.n == 0},
        {"strut.oil.rebound.area", &s->oil.rebound_area, reb},
        {"strut.oil.rebound.cd", &s->oil.rebound_cd, reb},
        {"strut.oil.rebound.orifice", &s->oil.rebound_orifice, reb},
        {"strut.friction.seal", &s->friction.seal, 1},
        {"strut.friction.bending", &s->friction.bending, 1},
        {"tire.damping", &g->tire.damping, 1},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        if (strcmp(path, map[i].path) == 0) return map[i].applies ? map[i].field : NULL;
    return NULL;
}

int gear_get_parameter(const struct gear *g, const char *path, double *v)
{
    if (strcmp(path, "tire.scale") == 0) {
        *v = 1.0;
        return 0;
    }
    double *f = parameter_field((struct gear *)g, path);
    if (!f) return -1;
    *v = *f;
    return 0;
}

int gear_set_parameter(struct gear *g, const struct gear *base, const char *path, double value)
{
    if (strcmp(path, "tire.scale") == 0) {
        for (size_t i = 0; i < g->tire.curve.n && i < base->tire.curve.n; i++)
            g->tire.curve.y[i] = base->tire.curve.y[i] * value;
        return 0;
    }
    double *f = parameter_field(g, path);
    if (!f) return -1;
    *f = value;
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
