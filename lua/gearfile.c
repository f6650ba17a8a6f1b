#include "gearfile.h"

#include <lauxlib.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sandbox.h"

/* What every reader needs to say where a value came from. */
struct reader {
    lua_State *L;
    const char *source;
    char *err;
    size_t errlen;
};

static int failf(struct reader *rd, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(rd->err, rd->errlen, "%s: %s", rd->source, msg);
    return -1;
}

static void join(char *out, size_t n, const char *path, const char *key)
{
    snprintf(out, n, "%s%s%s", path, *path ? "." : "", key);
}

/* Refuses keys of the table at idx that are not in known: a typo must not pass silently. */
static int check_keys(struct reader *rd, int idx, const char *path, const char *const *known)
{
    lua_State *L = rd->L;
    idx = lua_absindex(L, idx);
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        lua_pop(L, 1);
        int ok = 0;
        if (lua_type(L, -1) == LUA_TSTRING)
            for (const char *const *k = known; *k; k++)
                if (strcmp(lua_tostring(L, -1), *k) == 0) ok = 1;
        if (!ok) {
            char list[256] = "";
            for (const char *const *k = known; *k; k++) {
                strncat(list, *k, sizeof list - strlen(list) - 1);
                if (k[1]) strncat(list, ", ", sizeof list - strlen(list) - 1);
            }
            char full[128];
            join(full, sizeof full, path,
                 lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "[non-string key]");
            lua_pop(L, 1);
            return failf(rd, "unknown field '%s' (expected one of: %s)", full, list);
        }
    }
    return 0;
}

/* Pushes field key of the table at idx. Returns its Lua type. */
static int get(struct reader *rd, int idx, const char *key)
{
    return lua_getfield(rd->L, idx, key);
}

/* A number field; required, or dflt when absent. */
static int number(struct reader *rd, int idx, const char *path, const char *key, const char *unit,
                  int required, double dflt, double *out)
{
    char full[128];
    join(full, sizeof full, path, key);
    int type = get(rd, idx, key);
    if (type == LUA_TNIL) {
        lua_pop(rd->L, 1);
        if (required) return failf(rd, "missing field '%s' (a number, %s)", full, unit);
        *out = dflt;
        return 0;
    }
    if (type != LUA_TNUMBER) {
        const char *tn = luaL_typename(rd->L, -1);
        lua_pop(rd->L, 1);
        return failf(rd, "%s: expected a number (%s), got a %s", full, unit, tn);
    }
    *out = lua_tonumber(rd->L, -1);
    lua_pop(rd->L, 1);
    return 0;
}

/* A sub-table field, pushed on success. Returns 1 pushed, 0 absent (nothing pushed), -1 bad. */
static int subtable(struct reader *rd, int idx, const char *path, const char *key, int required)
{
    char full[128];
    join(full, sizeof full, path, key);
    int type = get(rd, idx, key);
    if (type == LUA_TTABLE) return 1;
    const char *tn = luaL_typename(rd->L, -1);
    lua_pop(rd->L, 1);
    if (type == LUA_TNIL && !required) return 0;
    if (type == LUA_TNIL) return failf(rd, "missing field '%s' (a table)", full);
    return failf(rd, "%s: expected a table, got a %s", full, tn);
}

/* A table of {x, y} points at the top of the stack into t. */
static int points(struct reader *rd, const char *full, const char *xname, const char *yname,
                  enum table_extrapolation ex, struct table *t)
{
    lua_State *L = rd->L;
    size_t n = (size_t)lua_rawlen(L, -1);
    if (n < 2)
        return failf(rd, "%s: expected at least 2 points {%s, %s}, got %zu", full, xname, yname, n);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return failf(rd, "%s: out of memory for %zu points", full, n);
    }
    for (size_t i = 0; i < n; i++) {
        int ok = lua_rawgeti(L, -1, (lua_Integer)i + 1) == LUA_TTABLE && lua_rawlen(L, -1) == 2;
        if (ok) {
            ok = lua_rawgeti(L, -1, 1) == LUA_TNUMBER;
            x[i] = lua_tonumber(L, -1);
            ok = lua_rawgeti(L, -2, 2) == LUA_TNUMBER && ok;
            y[i] = lua_tonumber(L, -1);
            lua_pop(L, 2);
        }
        lua_pop(L, 1);
        if (!ok) {
            free(x);
            free(y);
            return failf(rd, "%s[%zu]: expected a point {%s, %s} of two numbers", full, i + 1,
                         xname, yname);
        }
    }
    char msg[200];
    int rc = table_init(t, n, x, y, ex, msg, sizeof msg);
    free(x);
    free(y);
    if (rc) return failf(rd, "%s: %s", full, msg);
    return 0;
}

/* A field that is a number or a table of points (orifice area, air curve). */
static int points_field(struct reader *rd, int idx, const char *path, const char *key,
                        const char *xname, const char *yname, enum table_extrapolation ex,
                        struct table *t)
{
    char full[128];
    join(full, sizeof full, path, key);
    if (subtable(rd, idx, path, key, 1) != 1) return -1;
    int rc = points(rd, full, xname, yname, ex, t);
    lua_pop(rd->L, 1);
    return rc;
}

static int read_air(struct reader *rd, int idx, struct strut *s)
{
    static const char *const known[] = {"area", "volume", "pressure", "polytropic", "curve", NULL};
    struct strut_air *a = &s->air;
    if (check_keys(rd, idx, "strut.air", known)) return -1;
    lua_getfield(rd->L, idx, "curve");
    int has_curve = !lua_isnil(rd->L, -1);
    lua_pop(rd->L, 1);
    if (has_curve) {
        a->model = STRUT_AIR_CURVE;
        return points_field(rd, idx, "strut.air", "curve", "stroke (m)", "force (N)", TABLE_LINEAR,
                            &a->curve);
    }
    a->model = STRUT_AIR_POLYTROPIC;
    if (number(rd, idx, "strut.air", "area", "m2", 1, 0, &a->area) ||
        number(rd, idx, "strut.air", "volume", "m3", 1, 0, &a->volume) ||
        number(rd, idx, "strut.air", "pressure", "Pa absolute", 1, 0, &a->pressure) ||
        number(rd, idx, "strut.air", "polytropic", "1", 1, 0, &a->polytropic))
        return -1;
    return 0;
}

static int read_oil(struct reader *rd, int idx, struct strut_oil *o)
{
    static const char *const known[] = {"density", "main", "rebound", NULL};
    static const char *const known_main[] = {"area", "orifice", "cd", NULL};
    static const char *const known_rebound[] = {"area", "cd", "orifice", "orifice_compression",
                                                NULL};
    lua_State *L = rd->L;
    o->present = 1;
    if (check_keys(rd, idx, "strut.oil", known) ||
        number(rd, idx, "strut.oil", "density", "kg/m3", 1, 0, &o->density))
        return -1;
    if (subtable(rd, idx, "strut.oil", "main", 1) != 1) return -1;
    int m = lua_gettop(L);
    int rc = check_keys(rd, m, "strut.oil.main", known_main) ||
             number(rd, m, "strut.oil.main", "area", "m2", 1, 0, &o->main_area) ||
             number(rd, m, "strut.oil.main", "cd", "1", 1, 0, &o->main_cd);
    if (!rc) {
        int type = lua_getfield(L, m, "orifice");
        lua_pop(L, 1);
        if (type == LUA_TTABLE)
            rc = points_field(rd, m, "strut.oil.main", "orifice", "stroke (m)", "area (m2)",
                              TABLE_CLAMP, &o->main.pin);
        else
            rc = number(rd, m, "strut.oil.main", "orifice", "m2, or a metering-pin table", 1, 0,
                        &o->main.area);
    }
    lua_pop(L, 1);
    if (rc) return -1;

    int has = subtable(rd, idx, "strut.oil", "rebound", 0);
    if (has < 0) return -1;
    if (has == 0) return 0;
    int r = lua_gettop(L);
    o->has_rebound = 1;
    rc = check_keys(rd, r, "strut.oil.rebound", known_rebound) ||
         number(rd, r, "strut.oil.rebound", "area", "m2", 1, 0, &o->rebound_area) ||
         number(rd, r, "strut.oil.rebound", "cd", "1", 1, 0, &o->rebound_cd) ||
         number(rd, r, "strut.oil.rebound", "orifice", "m2", 1, 0, &o->rebound_orifice) ||
         number(rd, r, "strut.oil.rebound", "orifice_compression", "m2", 0, 0.0,
                &o->rebound_orifice_compression);
    lua_pop(L, 1);
    return rc ? -1 : 0;
}

static int read_strut(struct reader *rd, int idx, struct strut *s)
{
    static const char *const known[] = {
        "stroke", "operating_stroke", "limit_stiffness", "air", "oil", "friction", NULL};
    static const char *const known_friction[] = {"seal", "bending", "velocity", NULL};
    lua_State *L = rd->L;
    if (check_keys(rd, idx, "strut", known) ||
        number(rd, idx, "strut", "stroke", "m", 1, 0, &s->stroke) ||
        number(rd, idx, "strut", "operating_stroke", "m", 0, 0.0, &s->operating_stroke) ||
        number(rd, idx, "strut", "limit_stiffness", "N/m", 0, 1e8, &s->limit_stiffness))
        return -1;
    if (subtable(rd, idx, "strut", "air", 1) != 1) return -1;
    int rc = read_air(rd, lua_gettop(L), s);
    lua_pop(L, 1);
    if (rc) return -1;

    int has = subtable(rd, idx, "strut", "oil", 0);
    if (has < 0) return -1;
    if (has) {
        rc = read_oil(rd, lua_gettop(L), &s->oil);
        lua_pop(L, 1);
        if (rc) return -1;
    }

    s->friction.velocity = 1e-3;
    has = subtable(rd, idx, "strut", "friction", 0);
    if (has < 0) return -1;
    if (has) {
        int f = lua_gettop(L);
        rc = check_keys(rd, f, "strut.friction", known_friction) ||
             number(rd, f, "strut.friction", "seal", "1", 0, 0.0, &s->friction.seal) ||
             number(rd, f, "strut.friction", "bending", "1", 0, 0.0, &s->friction.bending) ||
             number(rd, f, "strut.friction", "velocity", "m/s", 0, 1e-3, &s->friction.velocity);
        lua_pop(L, 1);
        if (rc) return -1;
    }
    return 0;
}

static int read_tire(struct reader *rd, int idx, struct tire *t)
{
    static const char *const known[] = {"count", "radius", "damping", "curve", NULL};
    double count;
    if (check_keys(rd, idx, "tire", known) ||
        number(rd, idx, "tire", "count", "tires", 0, 1.0, &count) ||
        number(rd, idx, "tire", "radius", "m", 1, 0, &t->radius) ||
        number(rd, idx, "tire", "damping", "s/m", 0, 0.04, &t->damping))
        return -1;
    if (count != (int)count) return failf(rd, "tire.count = %g: expected a whole number", count);
    t->count = (int)count;
    return points_field(rd, idx, "tire", "curve", "deflection (m)", "force (N)", TABLE_LINEAR,
                        &t->curve);
}

int gearfile_from_table(lua_State *L, int idx, const char *source, struct gear *g, char *err,
                        size_t errlen)
{
    static const char *const known[] = {"name",  "description", "sprung_mass", "unsprung_mass",
                                        "strut", "tire",        NULL};
    struct reader rd = {L, source, err, errlen};
    idx = lua_absindex(L, idx);
    memset(g, 0, sizeof *g);
    if (lua_type(L, idx) != LUA_TTABLE) {
        failf(&rd, "a gear file must return a table, not a %s", luaL_typename(L, idx));
        return -1;
    }
    if (check_keys(&rd, idx, "", known)) return -1;

    int type = lua_getfield(L, idx, "name");
    if (type == LUA_TSTRING) {
        snprintf(g->name, sizeof g->name, "%s", lua_tostring(L, -1));
    } else if (type == LUA_TNIL) {
        const char *base = strrchr(source, '/');
        snprintf(g->name, sizeof g->name, "%s", base ? base + 1 : source);
    } else {
        lua_pop(L, 1);
        return failf(&rd, "name: expected a string, got a %s", lua_typename(L, type));
    }
    lua_pop(L, 1);

    int rc = -1;
    if (number(&rd, idx, "", "sprung_mass", "kg", 1, 0, &g->sprung_mass) ||
        number(&rd, idx, "", "unsprung_mass", "kg", 1, 0, &g->unsprung_mass))
        goto out;
    if (subtable(&rd, idx, "", "strut", 1) != 1) goto out;
    rc = read_strut(&rd, lua_gettop(L), &g->strut);
    lua_pop(L, 1);
    if (rc) goto out;
    rc = -1;
    if (subtable(&rd, idx, "", "tire", 1) != 1) goto out;
    rc = read_tire(&rd, lua_gettop(L), &g->tire);
    lua_pop(L, 1);
    if (rc) goto out;

    char msg[400];
    if (gear_check(g, msg, sizeof msg)) {
        rc = failf(&rd, "%s", msg);
        goto out;
    }
    rc = 0;
out:
    if (rc) gear_free(g);
    return rc;
}

int gearfile_load(const char *path, struct gear *g, char *err, size_t errlen)
{
    struct sandbox_limits lim = {64u << 20, 10000000, 10.0};
    memset(g, 0, sizeof *g);
    lua_State *L = sandbox_new(&lim, err, errlen);
    if (!L) return -1;
    int rc = sandbox_dofile(L, path, err, errlen);
    if (rc == 0) {
        rc = gearfile_from_table(L, -1, path, g, err, errlen);
        lua_pop(L, 1);
    }
    sandbox_close(L);
    return rc;
}
