/* droptest.core: the C half of the campaign library (docs/lua-api.md). One luaopen, its
 * functions in luaL_Reg tables; gears and results are userdata with one metatable each, made
 * valid-empty before they acquire anything, their __gc and __close safe twice. Misuse raises;
 * an expected failure (a run that fails, a dry run) returns nil and a message. */
#define _XOPEN_SOURCE 700 /* realpath */
#include "ldroptest.h"

#include <errno.h>
#include <lauxlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "calibrate.h"
#include "gearfile.h"
#include "rigfile.h"
#include "lbench.h"
#include "host.h"
#include "names.h"
#include "outfile.h"
#include "sandbox.h"
#include "store.h"
#include "units.h"

extern const char droptest_lua_init[];
extern const char droptest_lua_procedure[];

static const char host_key = 'h';

struct host *host_of(lua_State *L)
{
    lua_rawgetp(L, LUA_REGISTRYINDEX, &host_key);
    struct host *h = lua_touserdata(L, -1);
    lua_pop(L, 1);
    return h;
}

/* The real path of path, into out: realpath() of the file, or for one still to be made, of
 * its deepest existing folder with the rest of the path after it. Returns 0, or -1 when no
 * part of it can be resolved (a link that leads nowhere, a folder that cannot be read). */
static int real_path(const char *path, char *out, size_t outlen)
{
    size_t len = strlen(path);
    char *head = malloc(len + 2);
    if (!head) return -1;
    memcpy(head, path, len + 1);
    size_t cut = len; /* path[cut..] is what does not exist yet */
    int rc = -1;
    for (;;) {
        char *real = realpath(*head ? head : ".", NULL);
        if (real) {
            const char *rest = path + cut;
            while (*rest == '/')
                rest++;
            int sep = *rest && strcmp(real, "/") != 0;
            rc = (size_t)snprintf(out, outlen, "%s%s%s", real, sep ? "/" : "", rest) < outlen ? 0
                                                                                              : -1;
            free(real);
            break;
        }
        struct stat st;
        if (errno != ENOENT || lstat(*head ? head : ".", &st) == 0 || !*head)
            break; /* a link that leads nowhere, or a folder that cannot be read */
        char *slash = strrchr(head, '/');
        while (slash && slash > head && slash[-1] == '/')
            slash--;
        if (!slash) { /* a bare name: the current folder holds it */
            cut = 0;
            head[0] = '\0';
        } else if (slash == head) {
            cut = 1;
            head[1] = '\0';
        } else {
            cut = (size_t)(slash - head);
            *slash = '\0';
        }
    }
    free(head);
    return rc;
}

/* Whether the real path p is root or lies under it. */
static int real_under(const char *root, const char *p)
{
    size_t n = strlen(root);
    if (strcmp(root, "/") == 0) return 1;
    return strncmp(root, p, n) == 0 && (p[n] == '\0' || p[n] == '/');
}

int host_path_inside(const struct host *h, const char *path)
{
    char real[4096], root[4096];
    return real_path(path, real, sizeof real) == 0 && real_path(h->dir, root, sizeof root) == 0 &&
           real_under(root, real);
}

/* Whether path has a '..' component. */
static int has_dotdot(const char *path)
{
    size_t n = strlen(path);
    return strcmp(path, "..") == 0 || strncmp(path, "../", 3) == 0 ||
           strstr(path, "/../") != NULL || (n >= 3 && strcmp(path + n - 3, "/..") == 0);
}

/* Whether a --param value grants a path outside the campaign's folder: one that names a place
 * outside it at all (absolute, or with '..'), and not the root itself, which would grant
 * every path. A value such as "3" or "data" grants nothing: the script's relative paths stay
 * in its folder whatever the parameters are. */
static int grants(const char *v)
{
    if (v[0] != '/' && !has_dotdot(v)) return 0;
    return v[strspn(v, "/")] != '\0';
}

/* Whether the path, resolved, lies in the campaign's folder or under a file or folder the
 * command line gave, both resolved too: a symbolic link does not lead a script outside. */
static int real_allowed(const struct host *h, const char *path)
{
    char real[4096], root[4096];
    if (real_path(path, real, sizeof real)) return 0;
    if (real_path(h->dir, root, sizeof root) == 0 && real_under(root, real)) return 1;
    for (int i = 0; i < h->nparams; i++)
        if (grants(h->param_value[i]) && real_path(h->param_value[i], root, sizeof root) == 0 &&
            real_under(root, real))
            return 1;
    return 0;
}

static int refuse_path(const struct host *h, const char *path, const char *why, char *out,
                       size_t outlen)
{
    snprintf(out, outlen,
             "path '%s': a script's paths stay inside the campaign's folder (%s); an absolute "
             "path or '..' must come from the command line (--param), or lie in a folder that "
             "does%s",
             path, h->dir, why);
    return -1;
}

int host_path(const struct host *h, const char *path, char *out, size_t outlen)
{
    int dotdot = has_dotdot(path);
    for (int i = 0; (path[0] == '/' || dotdot) && i < h->nparams; i++) {
        const char *v = h->param_value[i];
        size_t n = strlen(v);
        if (!grants(v)) continue;
        /* given on the command line, as it is, or a file under a folder given there */
        if (strcmp(v, path) == 0 ||
            (n && !dotdot && strncmp(v, path, n) == 0 && (path[n] == '/' || v[n - 1] == '/'))) {
            if (strlen(path) >= outlen) break;
            if (strcmp(v, path) != 0 && !real_allowed(h, path))
                return refuse_path(h, path, " (it leads outside through a symbolic link)", out,
                                   outlen);
            snprintf(out, outlen, "%s", path);
            return 0;
        }
    }
    if (strlen(path) >= outlen) {
        snprintf(out, outlen, "path '%.60s...': longer than %zu characters", path, outlen - 1);
        return -1;
    }
    if (path[0] == '/' || dotdot || path[0] == '\0') return refuse_path(h, path, "", out, outlen);
    if (strlen(path) + strlen(h->dir) + 1 >= outlen) { /* never cut to another file's name */
        snprintf(out, outlen, "path '%.60s...': longer than %zu characters", path, outlen - 1);
        return -1;
    }
    snprintf(out, outlen, "%s/%s", h->dir, path);
    if (!real_allowed(h, out))
        return refuse_path(h, path, " (it leads outside through a symbolic link)", out, outlen);
    return 0;
}

/* Raises msg as it is: the Lua half re-raises it at the script's line (error(msg, 3)). */
static int raise_message(lua_State *L, const char *msg)
{
    lua_pushstring(L, msg);
    return lua_error(L);
}

static void resolve(lua_State *L, const char *path, char *out, size_t outlen)
{
    if (host_path(host_of(L), path, out, outlen)) raise_message(L, out);
}

const char *ldroptest_checkpath(lua_State *L, int arg)
{
    size_t len;
    const char *path = luaL_checklstring(L, arg, &len);
    if (strlen(path) != len) /* C would read a shorter path than the script gave */
        luaL_argerror(L, arg, "a path with a NUL character inside");
    return path;
}

/* A gear's or rig's origin (its file, or what it was derived from) into dst, or raised when it
 * does not fit: never cut. */
static void copy_origin(lua_State *L, char *dst, size_t n, const char *origin)
{
    if (strlen(origin) >= n) {
        char msg[200];
        snprintf(msg, sizeof msg, "origin '%.40s...': longer than %zu characters", origin, n - 1);
        raise_message(L, msg);
    }
    snprintf(dst, n, "%s", origin);
}

/* ---- gears ----------------------------------------------------------------------------- */

static unsigned long loads; /* gears and rigs loaded so far: the last one's serial */

struct lgear *ldroptest_checkgear(lua_State *L, int idx)
{
    struct lgear *g = luaL_checkudata(L, idx, LDROPTEST_GEAR);
    luaL_argcheck(L, g->loaded, idx, "a closed gear");
    return g;
}

static int gear_free_ud(lua_State *L)
{
    struct lgear *g = luaL_checkudata(L, 1, LDROPTEST_GEAR);
    if (g->loaded) gear_free(&g->g);
    g->loaded = 0;
    return 0;
}

/* Converts the table at idx into a new gear userdata, pushed; raises with the gear file's
 * message (file, parameter, value, unit) when it cannot work. */
static void push_gear(lua_State *L, int idx, const char *origin)
{
    idx = lua_absindex(L, idx);
    struct lgear *g = lua_newuserdatauv(L, sizeof *g, 1);
    memset(g, 0, sizeof *g); /* valid and empty before it owns anything */
    luaL_setmetatable(L, LDROPTEST_GEAR);
    char err[1024];
    if (gearfile_from_table(L, idx, origin, &g->g, err, sizeof err)) raise_message(L, err);
    g->loaded = 1;
    g->serial = ++loads;
    copy_origin(L, g->origin, sizeof g->origin, origin);
    char *json = store_gear_json(&g->g);
    if (!json) luaL_error(L, "out of memory for the gear's parameters");
    store_sha256(json, strlen(json), g->hash);
    free(json);
    lua_pushvalue(L, idx);
    lua_setiuservalue(L, -2, 1);
}

/* ---- rigs, as gears ------------------------------------------------------------------- */

static struct lrig *checkrig(lua_State *L, int idx)
{
    struct lrig *r = luaL_checkudata(L, idx, LDROPTEST_RIG);
    luaL_argcheck(L, r->loaded, idx, "a closed rig");
    return r;
}

struct lrig *ldroptest_field_rig(lua_State *L, int idx)
{
    ldroptest_rawfield(L, idx, "rig");
    struct lrig *r = lua_isnil(L, -1) ? NULL : checkrig(L, -1);
    lua_pop(L, 1); /* the table that holds the field keeps the rig alive */
    return r;
}

static int rig_free_ud(lua_State *L)
{
    struct lrig *r = luaL_checkudata(L, 1, LDROPTEST_RIG);
    if (r->loaded) rig_free(&r->r);
    r->loaded = 0;
    return 0;
}

static void push_rig(lua_State *L, int idx, const char *origin)
{
    idx = lua_absindex(L, idx);
    struct lrig *r = lua_newuserdatauv(L, sizeof *r, 1);
    memset(r, 0, sizeof *r); /* valid and empty before it owns anything */
    luaL_setmetatable(L, LDROPTEST_RIG);
    char err[1024];
    if (rigfile_from_table(L, idx, origin, &r->r, err, sizeof err)) raise_message(L, err);
    r->loaded = 1;
    r->serial = ++loads;
    copy_origin(L, r->origin, sizeof r->origin, origin);
    char *json = store_rig_json(&r->r);
    if (!json) luaL_error(L, "out of memory for the rig's parameters");
    store_sha256(json, strlen(json), r->hash);
    free(json);
    lua_pushvalue(L, idx);
    lua_setiuservalue(L, -2, 1);
}

/* core.load_rig(path): a rig file, relative to the campaign's folder. */
static int l_load_rig(lua_State *L)
{
    char path[2048], err[2048];
    resolve(L, ldroptest_checkpath(L, 1), path, sizeof path);
    if (sandbox_dofile(L, path, err, sizeof err)) return raise_message(L, err);
    outfile_protect(path, "the rig file");
    push_rig(L, -1, path);
    return 1;
}

/* core.rig_from_table(t, origin): a rig from a table in the rig file's layout. */
static int l_rig_from_table(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    push_rig(L, 1, luaL_optstring(L, 2, "(derived in the script)"));
    return 1;
}

static int l_rig_source(lua_State *L)
{
    checkrig(L, 1);
    lua_getiuservalue(L, 1, 1);
    return 1;
}

static int l_is_rig(lua_State *L)
{
    lua_pushboolean(L, luaL_testudata(L, 1, LDROPTEST_RIG) != NULL);
    return 1;
}

static int rig_index(lua_State *L)
{
    struct lrig *r = checkrig(L, 1);
    const char *k = luaL_checkstring(L, 2);
    if (strcmp(k, "name") == 0)
        lua_pushstring(L, r->r.name);
    else if (strcmp(k, "origin") == 0)
        lua_pushstring(L, r->origin);
    else if (strcmp(k, "hash") == 0)
        lua_pushstring(L, r->hash);
    else if (strcmp(k, "piston_area") == 0)
        lua_pushnumber(L, rig_piston_area(&r->r));
    else {
        luaL_getmetafield(L, 1, "methods");
        lua_getfield(L, -1, k);
    }
    return 1;
}

static int rig_tostring(lua_State *L)
{
    struct lrig *r = luaL_checkudata(L, 1, LDROPTEST_RIG);
    lua_pushfstring(L, "droptest.Rig(%s)", r->loaded ? r->r.name : "closed");
    return 1;
}

/* core.check_parameters(gear, {{path, lower, upper}, ...}, rig): true, or raises the reason a
 * calibration's bounds cannot work (calibrate_check_params), so that a plan is refused before
 * anything runs. */
static int l_check_parameters(lua_State *L)
{
    struct lgear *g = ldroptest_checkgear(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    struct calibrate_param params[CALIBRATE_MAX_PARAMS];
    int n = (int)lua_rawlen(L, 2); /* more than it takes: calibrate_check_params says */
    for (int i = 0; i < n && i < CALIBRATE_MAX_PARAMS; i++) {
        lua_rawgeti(L, 2, i + 1);
        lua_getfield(L, -1, "path");
        snprintf(params[i].path, sizeof params[i].path, "%s", luaL_optstring(L, -1, ""));
        lua_getfield(L, -2, "lower");
        params[i].lower = luaL_optnumber(L, -1, NAN);
        lua_getfield(L, -3, "upper");
        params[i].upper = luaL_optnumber(L, -1, NAN);
        lua_getfield(L, -4, "prior_sd"); /* checked too: refused before anything runs */
        params[i].prior_sd = luaL_optnumber(L, -1, 0.0);
        lua_getfield(L, -5, "prior_mean");
        params[i].prior_mean = luaL_optnumber(L, -1, NAN);
        lua_pop(L, 6);
    }
    char err[1024];
    struct lrig *rig = lua_isnoneornil(L, 3) ? NULL : checkrig(L, 3);
    if (calibrate_check_params(&g->g, rig ? &rig->r : NULL, params, n, err, sizeof err))
        return raise_message(L, err);
    lua_pushboolean(L, 1);
    return 1;
}

/* core.load_gear(path): a gear file, relative to the campaign's folder. */
static int l_load_gear(lua_State *L)
{
    char path[2048], err[2048];
    resolve(L, ldroptest_checkpath(L, 1), path, sizeof path);
    if (sandbox_dofile(L, path, err, sizeof err)) return raise_message(L, err);
    outfile_protect(path, "the gear file");
    push_gear(L, -1, path);
    return 1;
}

/* core.gear_from_table(t, origin): a gear from a table in the gear file's layout. */
static int l_gear_from_table(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    push_gear(L, 1, luaL_optstring(L, 2, "(derived in the script)"));
    return 1;
}

/* core.gear_source(g): the table the gear was made from (a copy is the caller's business). */
static int l_gear_source(lua_State *L)
{
    ldroptest_checkgear(L, 1);
    lua_getiuservalue(L, 1, 1);
    return 1;
}

static int gear_index(lua_State *L)
{
    struct lgear *g = ldroptest_checkgear(L, 1);
    const char *k = luaL_checkstring(L, 2);
    if (strcmp(k, "name") == 0)
        lua_pushstring(L, g->g.name);
    else if (strcmp(k, "sprung_mass") == 0)
        lua_pushnumber(L, g->g.sprung_mass);
    else if (strcmp(k, "unsprung_mass") == 0)
        lua_pushnumber(L, g->g.unsprung_mass);
    else if (strcmp(k, "stroke") == 0)
        lua_pushnumber(L, g->g.strut.stroke);
    else if (strcmp(k, "operating_stroke") == 0)
        lua_pushnumber(L, g->g.strut.operating_stroke > 0 ? g->g.strut.operating_stroke
                                                          : g->g.strut.stroke);
    else if (strcmp(k, "origin") == 0)
        lua_pushstring(L, g->origin);
    else if (strcmp(k, "hash") == 0)
        lua_pushstring(L, g->hash);
    else {
        luaL_getmetafield(L, 1, "methods");
        lua_getfield(L, -1, k);
    }
    return 1;
}

static int gear_tostring(lua_State *L)
{
    struct lgear *g = luaL_checkudata(L, 1, LDROPTEST_GEAR);
    lua_pushfstring(L, "droptest.Gear(%s)", g->loaded ? g->g.name : "closed");
    return 1;
}

/* ---- conditions and options ------------------------------------------------------------ */

int ldroptest_rawfield(lua_State *L, int idx, const char *k)
{
    idx = lua_absindex(L, idx);
    if (lua_type(L, idx) != LUA_TTABLE) {
        lua_pushnil(L);
        return LUA_TNIL;
    }
    lua_pushstring(L, k);
    return lua_rawget(L, idx);
}

double ldroptest_field_number(lua_State *L, int idx, const char *k, double dflt)
{
    ldroptest_rawfield(L, idx, k);
    double v = lua_isnumber(L, -1) ? lua_tonumber(L, -1) : dflt;
    lua_pop(L, 1);
    return v;
}

const char *ldroptest_field_string(lua_State *L, int idx, const char *k, char *out, size_t n)
{
    ldroptest_rawfield(L, idx, k);
    size_t len = 0;
    const char *v = lua_isstring(L, -1) ? lua_tolstring(L, -1, &len) : "";
    if (len >= n) { /* never cut without a word */
        char msg[200];
        snprintf(msg, sizeof msg, "%s = '%.40s...': %zu characters, at most %zu here", k, v, len,
                 n - 1);
        raise_message(L, msg);
    }
    if (strlen(v) != len) { /* nor at a NUL, where C would end it */
        char msg[200];
        snprintf(msg, sizeof msg, "%s = '%.40s\\0...': a NUL character inside the text", k, v);
        raise_message(L, msg);
    }
    snprintf(out, n, "%s", v);
    lua_pop(L, 1);
    return out;
}

/* The condition table's fields at idx (absolute), read raw, each field not given its
 * default: sink, N = 1, the rest 0. */
static struct drop_condition read_condition(lua_State *L, int idx, double sink)
{
    return (struct drop_condition){
        .sink_speed = ldroptest_field_number(L, idx, "sink_speed", sink),
        .lift_ratio = ldroptest_field_number(L, idx, "lift_ratio", 1.0),
        .release_height = ldroptest_field_number(L, idx, "release_height", 0.0),
        .drop_mass = ldroptest_field_number(L, idx, "drop_mass", 0.0),
        .attitude = ldroptest_field_number(L, idx, "attitude", 0.0),
        .horizontal_speed = ldroptest_field_number(L, idx, "horizontal_speed", 0.0)};
}

int ldroptest_condition(lua_State *L, int idx, struct lcondition *c, char *err, size_t errlen)
{
    idx = lua_absindex(L, idx);
    if (lua_type(L, idx) != LUA_TTABLE) {
        snprintf(err, errlen, "expected a droptest.condition, got a %s", luaL_typename(L, idx));
        return -1;
    }
    c->c = read_condition(L, idx, NAN);
    ldroptest_field_string(L, idx, "tag", c->tag, sizeof c->tag);
    if (!isfinite(c->c.sink_speed)) {
        snprintf(err, errlen, "condition without a sink_speed");
        return -1;
    }
    return drop_condition_check(&c->c, err, errlen);
}

double ldroptest_lift_law(void *user, double t, int *failed, char *message)
{
    struct lift_bridge *b = user;
    lua_rawgeti(b->L, LUA_REGISTRYINDEX, b->ref);
    lua_pushnumber(b->L, t);
    char err[1024];
    /* under pcall: a Lua error here is caught here, and reported to CVODE as a failed
     * right-hand side, never longjmp'd through the solver */
    if (sandbox_pcall(b->L, 1, 1, err, sizeof err)) {
        *failed = 1;
        snprintf(message, 400, "%.399s", err);
        return 0.0;
    }
    int isnum = 0;
    double n = lua_tonumberx(b->L, -1, &isnum);
    lua_pop(b->L, 1);
    if (!isnum || !(n >= 0.0 && n <= 1.0)) {
        *failed = 1;
        snprintf(message, 400,
                 "the lift function returned %s at t = %g s; expected a lift "
                 "ratio from 0 to 1",
                 isnum ? "a value out of range" : "no number", t);
        return 0.0;
    }
    return n;
}

int ldroptest_options(lua_State *L, int idx, struct drop_options *o, struct lift_bridge *b,
                      char *err, size_t errlen)
{
    idx = lua_absindex(L, idx);
    drop_options_default(o);
    o->rtol = ldroptest_field_number(L, idx, "rtol", o->rtol);
    o->duration = ldroptest_field_number(L, idx, "duration", o->duration);
    o->rate = ldroptest_field_number(L, idx, "rate", o->rate);
    if (drop_options_check(o, err, errlen)) return -1;
    b->L = L;
    b->ref = LUA_NOREF;
    ldroptest_rawfield(L, idx, "lift");
    if (lua_isfunction(L, -1)) {
        b->ref = luaL_ref(L, LUA_REGISTRYINDEX);
        o->lift_law = ldroptest_lift_law;
        o->lift_user = b;
    } else {
        lua_pop(L, 1);
    }
    return 0;
}

/* ---- results ------------------------------------------------------------------------- */

static struct lresult *checkresult(lua_State *L, int idx)
{
    return luaL_checkudata(L, idx, LDROPTEST_RESULT);
}

/* Frees a result's history and gives its memory back to the budget; safe twice. */
static void let_history_go(lua_State *L, struct lresult *r)
{
    drop_result_free(&r->r); /* the history only: the metrics are the struct's own */
    sandbox_uncharge(L, r->charged);
    r->charged = 0;
}

/* Closes a result: its history and its figures; safe twice. */
static void result_release(lua_State *L, struct lresult *r)
{
    let_history_go(L, r);
    r->loaded = 0;
}

static int result_free_ud(lua_State *L)
{
    result_release(L, checkresult(L, 1));
    return 0;
}

void ldroptest_push_result(lua_State *L, struct drop_result *dr, const char *source,
                           const char *label, const char *tag, long long run_id, int cond_idx)
{
    if (cond_idx) cond_idx = lua_absindex(L, cond_idx);
    struct lresult *r = lua_newuserdatauv(L, sizeof *r, 1);
    memset(r, 0, sizeof *r);
    luaL_setmetatable(L, LDROPTEST_RESULT);
    r->r = *dr; /* the history moves into the userdata */
    dr->history.data = NULL;
    dr->history.n = dr->history.cap = 0;
    r->loaded = 1;
    /* its history counts against --max-memory while the result lives (run_table refused
     * one that could not fit beforehand) */
    r->charged = r->r.history.cap * (size_t)r->r.history.nch * sizeof(double);
    sandbox_charge(L, r->charged, 1);
    lua_createtable(L, 0, 6);
    lua_pushstring(L, source);
    lua_setfield(L, -2, "source");
    if (label && *label) {
        lua_pushstring(L, label);
        lua_setfield(L, -2, "label");
    }
    if (tag && *tag) {
        lua_pushstring(L, tag);
        lua_setfield(L, -2, "tag");
    }
    if (run_id > 0) {
        lua_pushinteger(L, run_id);
        lua_setfield(L, -2, "run_id");
    }
    if (cond_idx) {
        lua_pushvalue(L, cond_idx);
        lua_setfield(L, -2, "condition");
    }
    lua_setiuservalue(L, -2, 1);
}

static int channel_index(const char *name)
{
    for (int c = 0; c < DROP_NCHANNELS; c++)
        if (strcmp(drop_channels[c].name, name) == 0) return c;
    return -1;
}

/* result:channel(name): the samples of a channel as a list (SI), or nil and a message. */
static int result_channel(lua_State *L)
{
    struct lresult *r = checkresult(L, 1);
    const char *name = luaL_checkstring(L, 2);
    int c = channel_index(name);
    if (c < 0) return luaL_argerror(L, 2, lua_pushfstring(L, "no channel '%s'", name));
    if (!r->loaded || r->r.history.n == 0) {
        luaL_pushfail(L);
        lua_pushstring(L, r->let_go ? "this result's time history was let go after its hooks "
                                      "(read what you need of it inside on_run)"
                                    : "this result has no time history");
        return 2;
    }
    const struct drop_history *h = &r->r.history;
    int k = drop_history_column(h, c);
    if (k < 0) {
        luaL_pushfail(L);
        if (c >= DROP_NCH_TWOMASS && c < DROP_NCH_RIG)
            lua_pushfstring(L, "channel '%s' is the rig model's; this run did not record it", name);
        else
            lua_pushfstring(L, "this run did not record channel '%s'", name);
        return 2;
    }
    lua_createtable(L, (int)h->n, 0);
    for (size_t i = 0; i < h->n; i++) {
        lua_pushnumber(L, h->data[i * (size_t)h->nch + (size_t)k]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 1;
}

/* result:channels(): the names of the channels this run recorded, with their units as a
 * second list. */
static int result_channels(lua_State *L)
{
    struct lresult *r = checkresult(L, 1);
    struct drop_history none = {.nch = DROP_NCH_TWOMASS};
    const struct drop_history *h = r->loaded && r->r.history.nch ? &r->r.history : &none;
    lua_createtable(L, h->nch, 0);
    lua_createtable(L, h->nch, 0);
    for (int k = 0; k < h->nch; k++) {
        int c = drop_history_channel(h, k);
        lua_pushstring(L, drop_channels[c].name);
        lua_rawseti(L, -3, k + 1);
        lua_pushstring(L, drop_channels[c].unit);
        lua_rawseti(L, -2, k + 1);
    }
    return 2;
}

void ldroptest_push_metrics(lua_State *L, const struct metrics *m)
{
    lua_createtable(L, 0, METRIC_COUNT);
    for (int i = 0; i < METRIC_COUNT; i++) {
        if (!isfinite(m->v[i])) continue;
        lua_pushnumber(L, m->v[i]);
        lua_setfield(L, -2, metric_info[i].key);
    }
}

static int result_index(lua_State *L)
{
    struct lresult *r = checkresult(L, 1);
    const char *k = luaL_checkstring(L, 2);
    if (strcmp(k, "ok") == 0) {
        lua_pushboolean(L, r->loaded && !r->r.failed);
    } else if (strcmp(k, "message") == 0) {
        if (r->loaded && r->r.failed)
            lua_pushstring(L, r->r.message);
        else
            lua_pushnil(L);
    } else if (strcmp(k, "metrics") == 0) {
        struct metrics none;
        metrics_clear(&none);
        ldroptest_push_metrics(L, r->loaded ? &r->r.metrics : &none);
        /* and the campaign's user metrics, once computed */
        lua_getiuservalue(L, 1, 1);
        if (lua_getfield(L, -1, "user_metrics") == LUA_TTABLE) {
            lua_pushnil(L);
            while (lua_next(L, -2)) {
                lua_pushvalue(L, -2);
                lua_insert(L, -2);
                lua_settable(L, -6);
            }
        }
        lua_pop(L, 2);
    } else {
        luaL_getmetafield(L, 1, "methods");
        if (lua_getfield(L, -1, k) == LUA_TNIL) {
            lua_getiuservalue(L, 1, 1);
            lua_getfield(L, -1, k);
        }
    }
    return 1;
}

static int result_tostring(lua_State *L)
{
    struct lresult *r = checkresult(L, 1);
    lua_getiuservalue(L, 1, 1);
    lua_getfield(L, -1, "source");
    lua_pushfstring(L, "droptest.Result(%s, %s)", lua_tostring(L, -1),
                    !r->loaded    ? "closed"
                    : r->r.failed ? "failed"
                                  : "ok");
    return 1;
}

/* ---- functions ------------------------------------------------------------------------ */

static int l_plan(lua_State *L)
{
    lua_getfield(L, LUA_REGISTRYINDEX, LDROPTEST_PLAN);
    return 1;
}

static int l_is_gear(lua_State *L)
{
    lua_pushboolean(L, luaL_testudata(L, 1, LDROPTEST_GEAR) != NULL);
    return 1;
}

static int l_is_channel(lua_State *L)
{
    lua_pushboolean(L, lua_type(L, 1) == LUA_TSTRING && channel_index(lua_tostring(L, 1)) >= 0);
    return 1;
}

static int l_is_model(lua_State *L)
{
    enum drop_model m;
    if (lua_type(L, 1) != LUA_TSTRING || drop_model_parse(lua_tostring(L, 1), &m) != 0) {
        lua_pushboolean(L, 0);
        return 1;
    }
    /* true, and what the model takes: a rig, an attitude, a lift law (the registry's,
     * core/model.h) */
    lua_pushboolean(L, 1);
    lua_pushboolean(L, drop_model_takes_rig(m));
    lua_pushboolean(L, drop_model_takes_attitude(m));
    lua_pushboolean(L, drop_model_takes_lift_law(m));
    return 4;
}

/* core.model_list(): the models' names as a message lists them. */
static int l_model_list(lua_State *L)
{
    char list[256];
    lua_pushstring(L, drop_model_list(list, sizeof list));
    return 1;
}

/* core.check_condition(t): nil, or why the condition's figures are out of range (the one
 * check, drop_condition_check; a field not given is read as its default: 0, N = 1). */
static int l_check_condition(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    struct drop_condition c = read_condition(L, 1, 0.0);
    char err[256];
    if (drop_condition_check(&c, err, sizeof err) == 0) return 0;
    lua_pushstring(L, err);
    return 1;
}

static int l_is_metric(lua_State *L)
{
    lua_pushboolean(L, lua_type(L, 1) == LUA_TSTRING && metrics_find(lua_tostring(L, 1)) >= 0);
    return 1;
}

/* core.metric_names(): every metric's key, a list. */
static int l_metric_names(lua_State *L)
{
    lua_createtable(L, METRIC_COUNT, 0);
    for (int i = 0; i < METRIC_COUNT; i++) {
        lua_pushstring(L, metric_info[i].key);
        lua_rawseti(L, -2, i + 1);
    }
    return 1;
}

static int l_metric_unit(lua_State *L)
{
    int m = metrics_find(luaL_checkstring(L, 1));
    if (m < 0) return 0;
    lua_pushstring(L, metric_info[m].unit);
    return 1;
}

/* core.units_parse(text, what, expect): the SI value of "12 ft/s" and the SI unit of the unit
 * given (nil without one), through the one parser (core/units.c); expect (nil: any) is the SI
 * unit the field takes. An error (a number it is not, an unknown unit or one of another kind)
 * is raised with the message alone: the Lua half adds the script's position. */
static int l_units_parse(lua_State *L)
{
    const char *text = luaL_checkstring(L, 1), *what = luaL_optstring(L, 2, "value");
    const char *expect = luaL_optstring(L, 3, NULL), *given;
    double v;
    char err[1024];
    if (units_parse(text, expect, what, &v, &given, err, sizeof err)) {
        lua_pushstring(L, err);
        return lua_error(L);
    }
    lua_pushnumber(L, v);
    if (given)
        lua_pushstring(L, given);
    else
        lua_pushnil(L);
    return 2;
}

/* core.field_unit(path, "gear" | "rig"): the SI unit of a gear's (or rig's) number field or
 * curve point ("tire.curve[3]": N), or nil when path is none. */
static int l_field_unit(lua_State *L)
{
    const struct fieldtab *tab =
        strcmp(luaL_optstring(L, 2, "gear"), "rig") == 0 ? rig_fields : gear_fields;
    const char *unit = fieldtab_parameter_unit(tab, luaL_checkstring(L, 1));
    if (!unit || !units_find(unit)) return 0;
    lua_pushstring(L, unit);
    return 1;
}

/* core.units_known(si): whether the parser knows SI unit si (and so checks a value's kind). */
static int l_units_known(lua_State *L)
{
    lua_pushboolean(L, units_find(luaL_checkstring(L, 1)) != NULL);
    return 1;
}

/* core.unit(name): the factor to SI and the SI unit of the unit called name, or nothing. */
static int l_unit(lua_State *L)
{
    const struct units_unit *u = units_find(luaL_checkstring(L, 1));
    if (!u) return 0;
    lua_pushnumber(L, u->factor);
    lua_pushstring(L, u->si);
    return 2;
}

/* core.units_kind(si): the kind SI unit si measures, in words ("a speed"). */
static int l_units_kind(lua_State *L)
{
    lua_pushstring(L, units_kind(luaL_checkstring(L, 1)));
    return 1;
}

/* core.units_list([si]): the units of SI unit si (every unit without it), comma-separated. */
static int l_units_list(lua_State *L)
{
    char list[1024];
    lua_pushstring(L, units_list(list, sizeof list, luaL_optstring(L, 1, NULL)));
    return 1;
}

/* core.unit_names(): every unit's name, a list. */
static int l_unit_names(lua_State *L)
{
    lua_newtable(L);
    const struct units_unit *u;
    for (int i = 0; (u = units_at(i)) != NULL; i++) {
        lua_pushstring(L, u->name);
        lua_rawseti(L, -2, i + 1);
    }
    return 1;
}

/* core.did_you_mean(word, {names...}): "; did you mean 'x'?" or "". */
static int l_did_you_mean(lua_State *L)
{
    const char *word = luaL_checkstring(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    lua_Integer n = luaL_len(L, 2);
    if (n > 4096) n = 4096;
    const char **known = lua_newuserdatauv(L, ((size_t)n + 1) * sizeof *known, 0);
    lua_Integer k = 0;
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, 2, i);
        if (lua_type(L, -1) == LUA_TSTRING) known[k++] = lua_tostring(L, -1);
        lua_pop(L, 1); /* the strings stay alive in the table */
    }
    known[k] = NULL;
    char hint[160];
    lua_pushstring(L, names_hint(hint, sizeof hint, word, known));
    return 1;
}

/* core.param(name, default): the --param value (a number when it reads as one and the default
 * is not a string), or the default. */
static int l_param(lua_State *L)
{
    struct host *h = host_of(L);
    const char *name = luaL_checkstring(L, 1);
    for (int i = 0; i < h->nparams; i++) {
        if (strcmp(h->param_name[i], name) != 0) continue;
        h->param_used[i] = 1;
        const char *v = h->param_value[i];
        if (lua_type(L, 2) != LUA_TSTRING && lua_stringtonumber(L, v)) return 1;
        if (lua_type(L, 2) == LUA_TNUMBER)
            return luaL_error(L, "--param %s=%s: expected a number (the default is %f)", name, v,
                              lua_tonumber(L, 2));
        lua_pushstring(L, v);
        return 1;
    }
    lua_settop(L, 2);
    return 1;
}

/* core.read_file(path): a data file's text, relative to the campaign's folder, and whether
 * it lies inside that folder (a message may then quote it). */
static int l_read_file(lua_State *L)
{
    char path[2048];
    resolve(L, ldroptest_checkpath(L, 1), path, sizeof path);
    FILE *f = fopen(path, "rb");
    if (!f) {
        char msg[2200];
        snprintf(msg, sizeof msg, "%s: cannot open: %s", path, strerror(errno));
        return raise_message(L, msg);
    }
    outfile_protect(path, "a data file");
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    char chunk[4096];
    size_t n, total = 0;
    while ((n = fread(chunk, 1, sizeof chunk, f)) > 0) {
        total += n;
        if (total > (16u << 20)) {
            fclose(f);
            return luaL_error(L, "%s: larger than 16 MiB", path);
        }
        luaL_addlstring(&b, chunk, n);
    }
    fclose(f);
    luaL_pushresult(&b);
    lua_pushboolean(L, host_path_inside(host_of(L), path));
    return 2;
}

static int l_check_path(lua_State *L)
{
    char path[2048];
    resolve(L, ldroptest_checkpath(L, 1), path, sizeof path);
    lua_pushstring(L, path);
    return 1;
}

/* Reads and checks the run the table at idx describes, as ldroptest_run_table takes it; a lift
 * function goes into the registry (bridge->ref). Returns 0, or -1 with err (nothing to free). */
static int read_run(lua_State *L, int idx, struct ldroptest_job *j, struct lift_bridge *bridge,
                    struct lcondition *c, char *err, size_t errlen)
{
    idx = lua_absindex(L, idx);
    ldroptest_rawfield(L, idx, "gear");
    struct lgear *g = ldroptest_checkgear(L, -1);
    lua_pop(L, 1);
    ldroptest_rawfield(L, idx, "condition");
    int rc = ldroptest_condition(L, -1, c, err, errlen);
    lua_pop(L, 1);
    if (rc) return -1;
    j->model = DROP_THEORETICAL;
    ldroptest_rawfield(L, idx, "model");
    if (lua_isstring(L, -1) && drop_model_parse(lua_tostring(L, -1), &j->model)) {
        char list[256];
        snprintf(err, errlen, "model '%s': expected %s", lua_tostring(L, -1),
                 drop_model_list(list, sizeof list));
        lua_pop(L, 1);
        return -1;
    }
    lua_pop(L, 1);
    struct lrig *rig = ldroptest_field_rig(L, idx);
    if (drop_model_takes_rig(j->model) != (rig != NULL)) {
        snprintf(err, errlen, "%s",
                 rig ? "a rig is for the rig model (model = 'rig')"
                     : "the rig model needs rig = droptest.rig(file)");
        return -1;
    }
    if (c->c.attitude != 0.0 && !drop_model_takes_attitude(j->model)) {
        snprintf(err, errlen, "attitude = %g rad: the %s model drops vertically (level only)",
                 c->c.attitude, drop_model_name(j->model));
        return -1;
    }
    /* a drop mass the gear cannot take fails the run (drop_run says why): stored as failed,
     * the campaign goes on */
    if (ldroptest_options(L, idx, &j->o, bridge, err, errlen)) return -1;
    j->g = &g->g;
    j->rig = rig ? &rig->r : NULL;
    j->c = c->c;
    j->serial = rig && rig->serial > g->serial ? rig->serial : g->serial;
    return 0;
}

int ldroptest_history_fits(lua_State *L, const struct drop_options *o, int rig, char *err,
                           size_t errlen)
{
    if (!o->keep_history) return 0;
    double rows = floor(o->duration * o->rate + 1e-9) + 1;
    double bytes = rows * (rig ? DROP_NCH_RIG : DROP_NCH_TWOMASS) * sizeof(double);
    if (sandbox_charge(L, (size_t)bytes, 0)) {
        snprintf(err, errlen,
                 "duration = %g s at rate = %g Hz: a time history of %.1f MiB, more than the "
                 "memory limit of %.0f MiB leaves (--max-memory)",
                 o->duration, o->rate, bytes / 1048576.0,
                 (double)sandbox_memory_limit(L) / 1048576.0);
        return -1;
    }
    sandbox_uncharge(L, (size_t)bytes); /* counted again, exactly, by the result */
    return 0;
}

int ldroptest_run_table(lua_State *L, int idx, int keep_history, struct drop_result *r,
                        struct lcondition *c, enum drop_model *model, char *err, size_t errlen)
{
    struct ldroptest_job j;
    struct lift_bridge bridge;
    if (read_run(L, idx, &j, &bridge, c, err, errlen)) return -1;
    *model = j.model;
    j.o.keep_history = keep_history;
    /* the history is C memory: it must fit in what --max-memory leaves */
    if (ldroptest_history_fits(L, &j.o, j.rig != NULL, err, errlen)) {
        luaL_unref(L, LUA_REGISTRYINDEX, bridge.ref);
        return -1;
    }
    /* The condition as it is: the models start at touchdown with its sink speed (Eq. 12),
     * at its drop mass; its release height is the plan's (condition.h). */
    drop_run(j.g, j.rig, j.model, &j.c, &j.o, r);
    luaL_unref(L, LUA_REGISTRYINDEX, bridge.ref);
    return 0;
}

int ldroptest_run_job(lua_State *L, int idx, int keep_history, struct ldroptest_job *j)
{
    struct lift_bridge bridge;
    struct lcondition c;
    char err[1024];
    if (read_run(L, idx, j, &bridge, &c, err, sizeof err)) return 0;
    luaL_unref(L, LUA_REGISTRYINDEX, bridge.ref);
    j->o.keep_history = keep_history;
    j->o.lift_user = NULL; /* the bridge is gone */
    return j->o.lift_law == NULL;
}

unsigned long ldroptest_serial(void)
{
    return loads;
}

/* core.simulate{...}: a result, or nil and why (a failed run; a dry run simulates nothing). */
static int l_simulate(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    if (host_of(L)->dry_run) {
        luaL_pushfail(L);
        lua_pushliteral(L, "dry run: nothing is simulated");
        return 2;
    }
    struct drop_result r;
    struct lcondition c;
    enum drop_model model;
    char err[1024];
    if (ldroptest_run_table(L, 1, 1, &r, &c, &model, err, sizeof err)) return raise_message(L, err);
    if (r.failed) {
        luaL_pushfail(L);
        lua_pushstring(L, r.message);
        drop_result_free(&r);
        return 2;
    }
    lua_getfield(L, 1, "condition");
    ldroptest_push_result(L, &r, drop_model_name(model), NULL, c.tag, 0, -1);
    return 1;
}

/* core.results()'s walk: the runs appended to the list table, each with its metrics table
 * above it on the stack while its metrics come. */
struct results_walk {
    lua_State *L;
    int n;    /* runs appended */
    int open; /* a run and its metrics table are on the stack */
};

/* The run on the stack (with its metrics table above it) appended to the list. */
static void append_result(struct results_walk *w)
{
    if (!w->open) return;
    lua_pop(w->L, 1); /* its metrics table */
    lua_rawseti(w->L, -2, ++w->n);
    w->open = 0;
}

static int result_run(void *user, const struct store_result_run *r)
{
    struct results_walk *w = user;
    lua_State *L = w->L;
    append_result(w);
    lua_createtable(L, 0, 9);
    lua_pushinteger(L, r->run_id);
    lua_setfield(L, -2, "run_id");
    /* the fields in the order the rows' columns come */
    const char *const text[] = {r->label, r->tag, r->source, NULL, NULL, r->status, r->message};
    static const char *const cols[] = {"label",      "tag",    "source", "sink_speed",
                                       "lift_ratio", "status", "message"};
    for (int c = 0; c < 7; c++) {
        if (c == 3 || c == 4)
            lua_pushnumber(L, c == 3 ? r->sink_speed : r->lift_ratio);
        else if (text[c])
            lua_pushstring(L, text[c]);
        else
            continue;
        lua_setfield(L, -2, cols[c]);
    }
    lua_newtable(L);
    lua_pushvalue(L, -1);
    lua_setfield(L, -3, "metrics");
    w->open = 1;
    return 0;
}

static int result_metric(void *user, const char *name, double value)
{
    struct results_walk *w = user;
    lua_pushnumber(w->L, value);
    lua_setfield(w->L, -2, name);
    return 0;
}

/* core.results(): this campaign's runs from the database, with their metrics. */
static int l_results(lua_State *L)
{
    struct host *h = host_of(L);
    lua_newtable(L);
    if (!h->store || h->campaign_id <= 0) return 1;
    struct results_walk w = {L, 0, 0};
    struct store_results_walk walk = {result_run, result_metric, &w};
    char err[1024];
    if (store_each_result(h->store, h->campaign_id, &walk, err, sizeof err))
        return luaL_error(L, "%s", err);
    append_result(&w);
    return 1;
}

/* `require` in the Lua half: the modules loaded before it (droptest.core, droptest.bench,
 * droptest.procedure). */
static int l_require_internal(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    lua_getfield(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
    if (strncmp(name, "droptest", 8) == 0 && lua_getfield(L, -1, name) != LUA_TNIL) return 1;
    return luaL_error(L, "module '%s' not found", name);
}

/* `require` in a script: the droptest module alone, never another entry of the registry's
 * _LOADED (the host's own modules, whatever it may hold). */
static int l_require(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    if (strcmp(name, "droptest") == 0) {
        lua_getfield(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
        if (lua_getfield(L, -1, name) != LUA_TNIL) return 1;
    }
    return luaL_error(L, "module '%s' not found (a campaign can require only 'droptest')", name);
}

static const luaL_Reg core_functions[] = {
    {"plan", l_plan},
    {"load_gear", l_load_gear},
    {"gear_from_table", l_gear_from_table},
    {"gear_source", l_gear_source},
    {"is_gear", l_is_gear},
    {"check_parameters", l_check_parameters},
    {"load_rig", l_load_rig},
    {"rig_from_table", l_rig_from_table},
    {"rig_source", l_rig_source},
    {"is_rig", l_is_rig},
    {"is_model", l_is_model},
    {"model_list", l_model_list},
    {"check_condition", l_check_condition},
    {"is_channel", l_is_channel},
    {"is_metric", l_is_metric},
    {"metric_unit", l_metric_unit},
    {"metric_names", l_metric_names},
    {"param", l_param},
    {"units_parse", l_units_parse},
    {"field_unit", l_field_unit},
    {"units_known", l_units_known},
    {"unit", l_unit},
    {"units_kind", l_units_kind},
    {"units_list", l_units_list},
    {"unit_names", l_unit_names},
    {"did_you_mean", l_did_you_mean},
    {"read_file", l_read_file},
    {"check_path", l_check_path},
    {"simulate", l_simulate},
    {"results", l_results},
    {NULL, NULL},
};

static const luaL_Reg gear_meta[] = {
    {"__index", gear_index},       {"__gc", gear_free_ud}, {"__close", gear_free_ud},
    {"__tostring", gear_tostring}, {NULL, NULL},
};

static const luaL_Reg rig_meta[] = {
    {"__index", rig_index},       {"__gc", rig_free_ud}, {"__close", rig_free_ud},
    {"__tostring", rig_tostring}, {NULL, NULL},
};

static const luaL_Reg result_methods[] = {
    {"channel", result_channel},
    {"channels", result_channels},
    {"close", result_free_ud},
    {NULL, NULL},
};

static const luaL_Reg result_meta[] = {
    {"__index", result_index},
    {"__gc", result_free_ud},
    {"__close", result_free_ud},
    {"__tostring", result_tostring},
    {NULL, NULL},
};

static int luaopen_droptest_core(lua_State *L)
{
    luaL_newmetatable(L, LDROPTEST_GEAR);
    luaL_setfuncs(L, gear_meta, 0);
    lua_pushliteral(L, LDROPTEST_GEAR); /* getmetatable gives the name, never the shared table */
    lua_setfield(L, -2, "__metatable");
    lua_newtable(L); /* methods, which the Lua half fills (gear:with) */
    lua_setfield(L, -2, "methods");
    lua_pop(L, 1);
    luaL_newmetatable(L, LDROPTEST_RIG);
    luaL_setfuncs(L, rig_meta, 0);
    lua_pushliteral(L, LDROPTEST_RIG); /* getmetatable gives the name, never the shared table */
    lua_setfield(L, -2, "__metatable");
    lua_newtable(L); /* methods, which the Lua half fills (rig:with) */
    lua_setfield(L, -2, "methods");
    lua_pop(L, 1);
    luaL_newmetatable(L, LDROPTEST_RESULT);
    luaL_setfuncs(L, result_meta, 0);
    lua_pushliteral(L, LDROPTEST_RESULT); /* getmetatable gives the name, never the shared table */
    lua_setfield(L, -2, "__metatable");
    luaL_newlib(L, result_methods);
    lua_setfield(L, -2, "methods");
    lua_pop(L, 1);

    luaL_newlib(L, core_functions);
    lua_pushnumber(L, DROP_G);
    lua_setfield(L, -2, "g");
    lua_pushstring(L, DROPTEST_VERSION);
    lua_setfield(L, -2, "version");
    luaL_getmetatable(L, LDROPTEST_GEAR);
    lua_getfield(L, -1, "methods");
    lua_setfield(L, -3, "gear_methods");
    lua_pop(L, 1);
    luaL_getmetatable(L, LDROPTEST_RIG);
    lua_getfield(L, -1, "methods");
    lua_setfield(L, -3, "rig_methods");
    lua_pop(L, 1);
    return 1;
}

void host_open(lua_State *L, struct host *h)
{
    lua_pushlightuserdata(L, h);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &host_key);
    /* the plan the Lua half fills */
    lua_newtable(L);
    static const char *const lists[] = {
        "runs",         "measured", "criteria",     "compare",     "reports", "plots",
        "calibrations", "metrics",  "metric_names", "bench_tests", NULL};
    for (const char *const *k = lists; *k; k++) {
        lua_newtable(L);
        lua_setfield(L, -2, *k);
    }
    lua_setfield(L, LUA_REGISTRYINDEX, LDROPTEST_PLAN);
    /* droptest.core in package.loaded; droptest from the embedded Lua half */
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
    luaopen_droptest_core(L);
    lua_setfield(L, -2, "droptest.core");
    luaopen_droptest_bench(L);
    lua_setfield(L, -2, "droptest.bench");
    lua_pop(L, 1);
}

/* Runs one embedded module of the Lua half with a sandbox environment whose require finds
 * the modules loaded before it, and puts what it returns in package.loaded[name]. */
static int load_module(lua_State *L, const char *text, const char *name, char *err, size_t errlen)
{
    char chunk[64];
    snprintf(chunk, sizeof chunk, "=%s", name);
    if (luaL_loadbufferx(L, text, strlen(text), chunk, "t") != LUA_OK) {
        snprintf(err, errlen, "%s", lua_tostring(L, -1));
        lua_pop(L, 1);
        return -1;
    }
    sandbox_push_env(L);
    lua_pushcfunction(L, l_require_internal);
    lua_setfield(L, -2, "require");
    lua_setupvalue(L, -2, 1);
    if (sandbox_pcall(L, 0, 1, err, errlen)) return -1;
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
    lua_pushvalue(L, -2);
    lua_setfield(L, -2, name);
    lua_pop(L, 2);
    return 0;
}

/* Loads the Lua half (lua/droptest/procedure.lua, then init.lua, embedded); leaves
 * package.loaded.droptest set. Returns 0 or -1. */
int ldroptest_load_library(lua_State *L, char *err, size_t errlen)
{
    return load_module(L, droptest_lua_procedure, "droptest.procedure", err, errlen) ||
                   load_module(L, droptest_lua_init, "droptest", err, errlen)
               ? -1
               : 0;
}

/* The require function scripts get. */
int ldroptest_require(lua_State *L)
{
    return l_require(L);
}

struct drop_result *ldroptest_result(lua_State *L, int idx)
{
    struct lresult *r = luaL_testudata(L, idx, LDROPTEST_RESULT);
    return r && r->loaded ? &r->r : NULL;
}

void ldroptest_close_result(lua_State *L, int idx)
{
    struct lresult *r = luaL_testudata(L, idx, LDROPTEST_RESULT);
    if (!r || !r->loaded) return;
    let_history_go(L, r);
    r->let_go = 1;
}
