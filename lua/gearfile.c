#include "gearfile.h"

#include <lauxlib.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fields.h"
#include "outfile.h"
#include "sandbox.h"

static int read_air(struct fields *rd, int idx, struct strut *s)
{
    static const char *const known[] = {"area", "volume", "pressure", "polytropic", "curve", NULL};
    struct strut_air *a = &s->air;
    if (fields_check_keys(rd, idx, "strut.air", known)) return -1;
    int type = fields_get(rd, idx, "strut.air", "curve");
    if (type == FIELDS_FAILED) return -1;
    int has_curve = type != LUA_TNIL;
    lua_pop(rd->L, 1);
    if (has_curve) {
        a->model = STRUT_AIR_CURVE;
        return fields_points_field(rd, idx, "strut.air", "curve", "stroke (m)", "force (N)",
                                   TABLE_LINEAR, &a->curve);
    }
    a->model = STRUT_AIR_POLYTROPIC;
    if (fields_number(rd, idx, "strut.air", "area", "m2", 1, 0, &a->area) ||
        fields_number(rd, idx, "strut.air", "volume", "m3", 1, 0, &a->volume) ||
        fields_number(rd, idx, "strut.air", "pressure", "Pa absolute", 1, 0, &a->pressure) ||
        fields_number(rd, idx, "strut.air", "polytropic", "1", 1, 0, &a->polytropic))
        return -1;
    return 0;
}

static int read_oil(struct fields *rd, int idx, struct strut_oil *o)
{
    static const char *const known[] = {"density", "main", "rebound", NULL};
    static const char *const known_main[] = {"area", "orifice", "cd", NULL};
    static const char *const known_rebound[] = {"area", "cd", "orifice", "orifice_compression",
                                                NULL};
    lua_State *L = rd->L;
    o->present = 1;
    if (fields_check_keys(rd, idx, "strut.oil", known) ||
        fields_number(rd, idx, "strut.oil", "density", "kg/m3", 1, 0, &o->density))
        return -1;
    if (fields_subtable(rd, idx, "strut.oil", "main", 1) != 1) return -1;
    int m = lua_gettop(L);
    int rc = fields_check_keys(rd, m, "strut.oil.main", known_main) ||
             fields_number(rd, m, "strut.oil.main", "area", "m2", 1, 0, &o->main_area) ||
             fields_number(rd, m, "strut.oil.main", "cd", "1", 1, 0, &o->main_cd);
    if (!rc) {
        int type = fields_get(rd, m, "strut.oil.main", "orifice");
        if (type != FIELDS_FAILED) lua_pop(L, 1);
        if (type == FIELDS_FAILED)
            rc = -1;
        else if (type == LUA_TTABLE)
            rc = fields_points_field(rd, m, "strut.oil.main", "orifice", "stroke (m)", "area (m2)",
                                     TABLE_CLAMP, &o->main.pin);
        else
            rc = fields_number(rd, m, "strut.oil.main", "orifice", "m2, or a metering-pin table", 1,
                               0, &o->main.area);
    }
    lua_pop(L, 1);
    if (rc) return -1;

    int has = fields_subtable(rd, idx, "strut.oil", "rebound", 0);
    if (has < 0) return -1;
    if (has == 0) return 0;
    int r = lua_gettop(L);
    o->has_rebound = 1;
    rc = fields_check_keys(rd, r, "strut.oil.rebound", known_rebound) ||
         fields_number(rd, r, "strut.oil.rebound", "area", "m2", 1, 0, &o->rebound_area) ||
         fields_number(rd, r, "strut.oil.rebound", "cd", "1", 1, 0, &o->rebound_cd) ||
         fields_number(rd, r, "strut.oil.rebound", "orifice", "m2", 1, 0, &o->rebound_orifice) ||
         fields_number(rd, r, "strut.oil.rebound", "orifice_compression", "m2", 0, 0.0,
                       &o->rebound_orifice_compression);
    lua_pop(L, 1);
    return rc ? -1 : 0;
}

static int read_strut(struct fields *rd, int idx, struct strut *s)
{
    static const char *const known[] = {"stroke", "operating_stroke", "limit_stiffness", "air",
                                        "oil",    "friction",         "fore_aft",        NULL};
    static const char *const known_fore_aft[] = {"stiffness", "damping", NULL};
    static const char *const known_friction[] = {"seal", "bending", "velocity", NULL};
    lua_State *L = rd->L;
    if (fields_check_keys(rd, idx, "strut", known) ||
        fields_number(rd, idx, "strut", "stroke", "m", 1, 0, &s->stroke) ||
        fields_number(rd, idx, "strut", "operating_stroke", "m", 0, 0.0, &s->operating_stroke) ||
        fields_number(rd, idx, "strut", "limit_stiffness", "N/m", 0, 1e8, &s->limit_stiffness))
        return -1;
    if (fields_subtable(rd, idx, "strut", "air", 1) != 1) return -1;
    int rc = read_air(rd, lua_gettop(L), s);
    lua_pop(L, 1);
    if (rc) return -1;

    int has = fields_subtable(rd, idx, "strut", "oil", 0);
    if (has < 0) return -1;
    if (has) {
        rc = read_oil(rd, lua_gettop(L), &s->oil);
        lua_pop(L, 1);
        if (rc) return -1;
    }

    s->friction.velocity = 1e-3;
    has = fields_subtable(rd, idx, "strut", "friction", 0);
    if (has < 0) return -1;
    if (has) {
        int f = lua_gettop(L);
        rc = fields_check_keys(rd, f, "strut.friction", known_friction) ||
             fields_number(rd, f, "strut.friction", "seal", "1", 0, 0.0, &s->friction.seal) ||
             fields_number(rd, f, "strut.friction", "bending", "1", 0, 0.0, &s->friction.bending) ||
             fields_number(rd, f, "strut.friction", "velocity", "m/s", 0, 1e-3,
                           &s->friction.velocity);
        lua_pop(L, 1);
        if (rc) return -1;
    }

    has = fields_subtable(rd, idx, "strut", "fore_aft", 0);
    if (has < 0) return -1;
    if (has) {
        int f = lua_gettop(L);
        rc = fields_check_keys(rd, f, "strut.fore_aft", known_fore_aft) ||
             fields_number(rd, f, "strut.fore_aft", "stiffness", "N/m", 1, 0.0,
                           &s->fore_aft.stiffness) ||
             fields_number(rd, f, "strut.fore_aft", "damping", "N s/m", 0, 0.0,
                           &s->fore_aft.damping);
        lua_pop(L, 1);
        if (rc) return -1;
    }
    return 0;
}

static int read_tire(struct fields *rd, int idx, struct tire *t)
{
    static const char *const known[] = {"count", "radius", "damping", "curve", NULL};
    if (fields_check_keys(rd, idx, "tire", known) ||
        fields_whole(rd, idx, "tire", "count", "tires", 0, 1, &t->count) ||
        fields_number(rd, idx, "tire", "radius", "m", 1, 0, &t->radius) ||
        fields_number(rd, idx, "tire", "damping", "s/m", 0, 0.04, &t->damping))
        return -1;
    return fields_points_field(rd, idx, "tire", "curve", "deflection (m)", "force (N)",
                               TABLE_LINEAR, &t->curve);
}

int gearfile_from_table(lua_State *L, int idx, const char *source, struct gear *g, char *err,
                        size_t errlen)
{
    static const char *const known[] = {"name",  "description", "sprung_mass", "unsprung_mass",
                                        "strut", "tire",        NULL};
    struct fields rd = {L, source, err, errlen};
    idx = lua_absindex(L, idx);
    memset(g, 0, sizeof *g);
    if (lua_type(L, idx) != LUA_TTABLE) {
        fields_fail(&rd, "a gear file must return a table, not a %s", luaL_typename(L, idx));
        return -1;
    }
    if (fields_check_keys(&rd, idx, "", known)) return -1;

    if (fields_name(&rd, idx, g->name, sizeof g->name)) return -1;

    int rc = -1;
    if (fields_number(&rd, idx, "", "sprung_mass", "kg", 1, 0, &g->sprung_mass) ||
        fields_number(&rd, idx, "", "unsprung_mass", "kg", 1, 0, &g->unsprung_mass))
        goto out;
    if (fields_subtable(&rd, idx, "", "strut", 1) != 1) goto out;
    rc = read_strut(&rd, lua_gettop(L), &g->strut);
    lua_pop(L, 1);
    if (rc) goto out;
    rc = -1;
    if (fields_subtable(&rd, idx, "", "tire", 1) != 1) goto out;
    rc = read_tire(&rd, lua_gettop(L), &g->tire);
    lua_pop(L, 1);
    if (rc) goto out;

    char msg[400];
    if (gear_check(g, msg, sizeof msg)) {
        rc = fields_fail(&rd, "%s", msg);
        goto out;
    }
    rc = 0;
out:
    if (rc) gear_free(g);
    return rc;
}

static int from_table(lua_State *L, int idx, const char *source, void *out, char *err,
                      size_t errlen)
{
    return gearfile_from_table(L, idx, source, out, err, errlen);
}

int gearfile_load(const char *path, struct gear *g, char *err, size_t errlen)
{
    memset(g, 0, sizeof *g);
    outfile_protect(path, "the gear file"); /* no output of this run replaces it */
    return fields_load(path, from_table, g, err, errlen);
}
