#include "rigfile.h"

#include <lauxlib.h>
#include <stdio.h>
#include <string.h>

#include "fields.h"
#include "outfile.h"

static int read_actuator(struct fields *rd, int idx, struct rig_actuator *a)
{
    static const char *const known[] = {
        "count",      "radius", "rod_mass", "stroke", "stop_stiffness", "volume", "tank_volume",
        "polytropic", "pad",    "cap_gap",  NULL};
    static const char *const known_pad[] = {"stiffness", "damping", NULL};
    lua_State *L = rd->L;
    if (fields_check_keys(rd, idx, "actuator", known) ||
        fields_whole(rd, idx, "actuator", "count", "actuators", 1, 0, &a->count) ||
        fields_number(rd, idx, "actuator", "radius", "m", 1, 0, &a->radius) ||
        fields_number(rd, idx, "actuator", "rod_mass", "kg", 1, 0, &a->rod_mass) ||
        fields_number(rd, idx, "actuator", "stroke", "m", 1, 0, &a->stroke) ||
        fields_number(rd, idx, "actuator", "stop_stiffness", "N/m", 0, 1e8, &a->stop_stiffness) ||
        fields_number(rd, idx, "actuator", "volume", "m3", 0, 0.0, &a->volume) ||
        fields_number(rd, idx, "actuator", "tank_volume", "m3", 0, 0.0, &a->tank_volume) ||
        fields_number(rd, idx, "actuator", "polytropic", "1", 0, 1.4, &a->polytropic) ||
        fields_number(rd, idx, "actuator", "cap_gap", "m", 0, 0.0, &a->cap_gap))
        return -1;
    if (fields_subtable(rd, idx, "actuator", "pad", 1) != 1) return -1;
    int p = lua_gettop(L);
    int rc = fields_check_keys(rd, p, "actuator.pad", known_pad) ||
             fields_number(rd, p, "actuator.pad", "stiffness", "N/m", 1, 0, &a->pad_stiffness) ||
             fields_number(rd, p, "actuator.pad", "damping", "N s/m", 0, 0.0, &a->pad_damping);
    lua_pop(L, 1);
    return rc ? -1 : 0;
}

/* An optional sub-table read by fn; absent leaves the defaults. */
static int optional(struct fields *rd, int idx, const char *key, const char *const *known,
                    int (*fn)(struct fields *rd, int idx, struct rig *r), struct rig *r)
{
    int has = fields_subtable(rd, idx, "", key, 0);
    if (has <= 0) return has;
    int t = lua_gettop(rd->L);
    int rc = fields_check_keys(rd, t, key, known) || fn(rd, t, r);
    lua_pop(rd->L, 1);
    return rc ? -1 : 0;
}

static int read_lift(struct fields *rd, int idx, struct rig *r)
{
    return fields_number(rd, idx, "lift", "ratio", "1", 0, 0.0, &r->lift_ratio) ||
                   fields_number(rd, idx, "lift", "pressure", "Pa gauge", 0, 0.0, &r->lift_pressure)
               ? -1
               : 0;
}

static int read_guide(struct fields *rd, int idx, struct rig *r)
{
    return fields_number(rd, idx, "guide", "friction", "N", 0, 0.0, &r->guide_friction) ||
                   fields_number(rd, idx, "guide", "velocity", "m/s", 0, 1e-3, &r->guide_velocity)
               ? -1
               : 0;
}

static int read_platform(struct fields *rd, int idx, struct rig *r)
{
    if (fields_number(rd, idx, "platform", "friction", "1", 0, 0.8, &r->platform_friction))
        return -1;
    int type = fields_get(rd, idx, "platform", "slip_curve");
    if (type == FIELDS_FAILED) return -1;
    lua_pop(rd->L, 1);
    if (type == LUA_TNIL) return 0;
    return fields_points_field(rd, idx, "platform", "slip_curve", "slip ratio",
                               "friction / platform.friction", TABLE_CLAMP, &r->slip_curve);
}

static int read_wheel(struct fields *rd, int idx, struct rig *r)
{
    if (fields_number(rd, idx, "wheel", "inertia", "kg m2", 1, 0, &r->wheel_inertia) ||
        fields_number(rd, idx, "wheel", "prespin", "1", 0, 0.0, &r->prespin))
        return -1;
    int type = fields_get(rd, idx, "wheel", "rolling_radius");
    if (type == FIELDS_FAILED) return -1;
    if (type == LUA_TNIL) {
        lua_pop(rd->L, 1);
        return 0;
    }
    const char *name = type == LUA_TSTRING ? lua_tostring(rd->L, -1) : "";
    char text[64];
    snprintf(text, sizeof text, "%s", type == LUA_TSTRING ? name : luaL_typename(rd->L, -1));
    int bad = type != LUA_TSTRING || rig_radius_rule_parse(name, &r->radius_rule);
    lua_pop(rd->L, 1);
    if (bad)
        return fields_fail(rd,
                           "wheel.rolling_radius = '%s': expected \"R - delta/3\" (Eq. 9), "
                           "\"R - delta\" (Eq. 13) or \"R\"",
                           text);
    return 0;
}

int rigfile_from_table(lua_State *L, int idx, const char *source, struct rig *r, char *err,
                       size_t errlen)
{
    static const char *const known[] = {"name",  "description", "basket_mass", "actuator", "lift",
                                        "guide", "platform",    "wheel",       NULL};
    static const char *const known_lift[] = {"ratio", "pressure", NULL};
    static const char *const known_guide[] = {"friction", "velocity", NULL};
    static const char *const known_platform[] = {"friction", "slip_curve", NULL};
    static const char *const known_wheel[] = {"inertia", "rolling_radius", "prespin", NULL};
    struct fields rd = {L, source, err, errlen};
    idx = lua_absindex(L, idx);
    memset(r, 0, sizeof *r);
    r->guide_velocity = 1e-3;
    r->platform_friction = 0.8;
    r->radius_rule = RIG_RADIUS_THIRD;
    if (lua_type(L, idx) != LUA_TTABLE)
        return fields_fail(&rd, "a rig file must return a table, not a %s", luaL_typename(L, idx));
    if (fields_check_keys(&rd, idx, "", known) || fields_name(&rd, idx, r->name, sizeof r->name) ||
        fields_number(&rd, idx, "", "basket_mass", "kg", 0, 0.0, &r->basket_mass))
        return -1;
    int rc = -1;
    if (fields_subtable(&rd, idx, "", "actuator", 1) != 1) goto out;
    rc = read_actuator(&rd, lua_gettop(L), &r->actuator);
    lua_pop(L, 1);
    if (rc || optional(&rd, idx, "lift", known_lift, read_lift, r) ||
        optional(&rd, idx, "guide", known_guide, read_guide, r) ||
        optional(&rd, idx, "platform", known_platform, read_platform, r)) {
        rc = -1;
        goto out;
    }
    rc = -1;
    if (fields_subtable(&rd, idx, "", "wheel", 1) != 1) goto out;
    rc = fields_check_keys(&rd, lua_gettop(L), "wheel", known_wheel) ||
         read_wheel(&rd, lua_gettop(L), r);
    lua_pop(L, 1);
    if (rc) goto out;
    char msg[400];
    if (rig_check(r, msg, sizeof msg)) {
        rc = fields_fail(&rd, "%s", msg);
        goto out;
    }
    rc = 0;
out:
    if (rc) rig_free(r);
    return rc ? -1 : 0;
}

static int from_table(lua_State *L, int idx, const char *source, void *out, char *err,
                      size_t errlen)
{
    return rigfile_from_table(L, idx, source, out, err, errlen);
}

int rigfile_load(const char *path, struct rig *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    outfile_protect(path, "the rig file"); /* no output of this run replaces it */
    return fields_load(path, from_table, r, err, errlen);
}
