/* droptest.bench: the bench I/O layer in Lua (docs/lua-api.md, docs/bench.md). One luaopen;
 * a bench is a "droptest.Bench" userdata, created closed and then opened, whose __close and
 * __gc return the rig to its safe state (both safe twice); a captured drop is a
 * "droptest.Record". A bench command that fails as benches do (refused, a fault, a timeout)
 * returns nil, the message and its kind; misuse raises. */
#include "lbench.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fields.h"
#include "ldroptest.h"
#include "mapfile.h"
#include "outfile.h"
#include "progress.h"
#include "sandbox.h"

struct lbench {
    struct bench *b;      /* NULL: closed */
    int held;             /* the host's, for a drop test under way: not the script's to close */
    lua_State *L;         /* whose time limit its driver calls pause */
    struct progress *bar; /* the line its waits are shown on, or NULL (lbench_progress) */
    char prefix[64];      /* the line's start: "drop test 2 / 4" */
    char last[64];        /* the last reading, "height 1.273 m", or "" */
};

struct lrecord {
    int loaded;
    struct bench_record r;
    size_t charged; /* bytes of its samples counted against --max-memory (sandbox_charge) */
};

/* ---- the spec: what bench.open takes ----------------------------------------------------- */

static int channel_of(const char *name)
{
    for (int c = 1; c < BENCH_NMEASURED; c++)
        if (strcmp(drop_channels[bench_channel_map[c]].name, name) == 0) return c;
    return -1;
}

static int read_imperfections(struct fields *rd, int idx, struct bench_sim_params *p)
{
    static const char *const known[] = {
        "height_error", "lock_delay",       "lock_jitter",  "guide_friction",
        "gain_error",   "offset",           "noise",        "filter_cutoff",
        "oversample",   "pressure_drift",   "weigh_error",  "raise_speed",
        "imbalance",    "pitch_compliance", "actuator_arm", NULL};
    const char *path = "imperfections";
    if (fields_check_keys(rd, idx, path, known) ||
        fields_number(rd, idx, path, "height_error", "m", 0, p->height_error, &p->height_error) ||
        fields_number(rd, idx, path, "lock_delay", "s", 0, p->lock_delay, &p->lock_delay) ||
        fields_number(rd, idx, path, "lock_jitter", "s", 0, p->lock_jitter, &p->lock_jitter) ||
        fields_number(rd, idx, path, "guide_friction", "N", 0, p->guide_friction,
                      &p->guide_friction) ||
        fields_number(rd, idx, path, "gain_error", "1", 0, p->gain_error, &p->gain_error) ||
        fields_number(rd, idx, path, "offset", "1", 0, p->offset, &p->offset) ||
        fields_number(rd, idx, path, "filter_cutoff", "Hz", 0, p->filter_cutoff,
                      &p->filter_cutoff) ||
        fields_number(rd, idx, path, "oversample", "1", 0, p->oversample, &p->oversample) ||
        fields_number(rd, idx, path, "pressure_drift", "Pa/s", 0, p->pressure_drift,
                      &p->pressure_drift) ||
        fields_number(rd, idx, path, "weigh_error", "kg", 0, p->weigh_error, &p->weigh_error) ||
        fields_number(rd, idx, path, "raise_speed", "m/s", 0, p->raise_speed, &p->raise_speed) ||
        fields_number(rd, idx, path, "imbalance", "1", 0, p->imbalance, &p->imbalance) ||
        fields_number(rd, idx, path, "pitch_compliance", "rad/(N m)", 0, p->pitch_compliance,
                      &p->pitch_compliance) ||
        fields_number(rd, idx, path, "actuator_arm", "m", 0, p->actuator_arm, &p->actuator_arm))
        return -1;
    int has = fields_subtable(rd, idx, path, "noise", 0);
    if (has < 0) return -1;
    if (has) { /* noise = {tire_force = 150, ...}: a channel's std dev in its unit */
        lua_State *L = rd->L;
        int t = lua_gettop(L);
        lua_pushnil(L);
        while (lua_next(L, t)) {
            const char *name = lua_type(L, -2) == LUA_TSTRING ? lua_tostring(L, -2) : "?";
            int c = channel_of(name);
            if (c < 0 || !lua_isnumber(L, -1) || !(lua_tonumber(L, -1) >= 0.0)) {
                lua_pop(L, 3);
                return fields_fail(
                    rd,
                    "imperfections.noise.%s: expected a bench channel (docs/bench.md) "
                    "and a standard deviation >= 0 in its unit",
                    name);
            }
            p->noise[c] = lua_tonumber(L, -1);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    return 0;
}

static int read_faults(struct fields *rd, int idx, struct bench_sim_params *p)
{
    static const char *const known[] = {
        "dropout", "leak", "lock_stuck", "force_gain", "pressure_gain", "filling_error", NULL};
    const char *path = "faults";
    double stuck = p->lock_stuck;
    if (fields_check_keys(rd, idx, path, known) ||
        fields_number(rd, idx, path, "leak", "Pa/s", 0, 0.0, &p->leak_rate) ||
        fields_number(rd, idx, path, "lock_stuck", "releases (-1: every one)", 0, 0.0, &stuck) ||
        fields_number(rd, idx, path, "force_gain", "1", 0, 0.0, &p->force_gain) ||
        fields_number(rd, idx, path, "pressure_gain", "1", 0, 0.0, &p->pressure_gain) ||
        fields_number(rd, idx, path, "filling_error", "1", 0, 0.0, &p->filling_error))
        return -1;
    if (stuck != (int)stuck || stuck < -1)
        return fields_fail(rd, "faults.lock_stuck = %g: expected a whole number, -1 for always",
                           stuck);
    p->lock_stuck = (int)stuck;
    int has = fields_subtable(rd, idx, path, "dropout", 0);
    if (has <= 0) return has;
    lua_State *L = rd->L;
    int t = lua_gettop(L);
    static const char *const known_dropout[] = {"channel", "at", "drops", NULL};
    double drops = 1.0;
    lua_getfield(L, t, "channel");
    const char *name = lua_tostring(L, -1);
    p->dropout_channel = name ? channel_of(name) : -1;
    lua_pop(L, 1);
    int rc = fields_check_keys(rd, t, "faults.dropout", known_dropout) ||
             fields_number(rd, t, "faults.dropout", "at", "s", 0, 0.0, &p->dropout_time) ||
             fields_number(rd, t, "faults.dropout", "drops", "drops (0: until repaired)", 0, 1.0,
                           &drops);
    lua_pop(L, 1);
    if (rc) return -1;
    if (p->dropout_channel < 0)
        return fields_fail(rd,
                           "faults.dropout.channel = %s: expected a bench sensor's channel "
                           "(docs/bench.md)",
                           name ? name : "nil");
    if (drops != (int)drops || drops < 0)
        return fields_fail(rd, "faults.dropout.drops = %g: expected a whole number >= 0", drops);
    p->dropout_drops = (int)drops;
    return 0;
}

static int read_limits(struct fields *rd, int idx, struct bench_limits *l)
{
    static const char *const known[] = {"max_release_height", "max_pressure", "min_mass",
                                        "max_mass",           "max_rate",     NULL};
    const char *path = "limits";
    return fields_check_keys(rd, idx, path, known) ||
                   fields_number(rd, idx, path, "max_release_height", "m", 0, l->max_release_height,
                                 &l->max_release_height) ||
                   fields_number(rd, idx, path, "max_pressure", "Pa gauge", 0, l->max_pressure,
                                 &l->max_pressure) ||
                   fields_number(rd, idx, path, "min_mass", "kg", 0, l->min_mass, &l->min_mass) ||
                   fields_number(rd, idx, path, "max_mass", "kg", 0, l->max_mass, &l->max_mass) ||
                   fields_number(rd, idx, path, "max_rate", "Hz", 0, l->max_rate, &l->max_rate)
               ? -1
               : 0;
}

/* An optional sub-table read by fn. */
static int optional(struct fields *rd, int idx, const char *key,
                    int (*fn)(struct fields *, int, void *), void *out)
{
    int has = fields_subtable(rd, idx, "", key, 0);
    if (has <= 0) return has;
    int rc = fn(rd, lua_gettop(rd->L), out);
    lua_pop(rd->L, 1);
    return rc;
}

static int imperfections_fn(struct fields *rd, int idx, void *p)
{
    return read_imperfections(rd, idx, p);
}

static int faults_fn(struct fields *rd, int idx, void *p)
{
    return read_faults(rd, idx, p);
}

static int limits_fn(struct fields *rd, int idx, void *l)
{
    return read_limits(rd, idx, l);
}

/* The modbus driver's: host, port, unit, map (its file read now), retries. */
static int modbus_spec(lua_State *L, int idx, struct fields *rd, struct lbench_spec *s)
{
    if (!*ldroptest_field_string(L, idx, "host", s->host, sizeof s->host))
        snprintf(s->host, sizeof s->host, "127.0.0.1");
    if (fields_whole(rd, idx, "", "port", "a TCP port", 1, 0, &s->port) ||
        fields_whole(rd, idx, "", "unit", "the unit id", 0, 1, &s->unit) ||
        fields_whole(rd, idx, "", "retries", "reconnects", 0, 3, &s->retries))
        return -1;
    if (s->port < 1 || s->port > 65535)
        return fields_fail(rd, "port = %d: expected a TCP port, 1 to 65535", s->port);
    if (s->unit < 0 || s->unit > 255)
        return fields_fail(rd, "unit = %d: expected a Modbus unit id, 0 to 255", s->unit);
    if (s->retries < 0 || s->retries > 100)
        return fields_fail(rd, "retries = %d: expected 0 to 100 reconnects", s->retries);
    lua_getfield(L, idx, "map");
    size_t len = 0;
    const char *file = lua_tolstring(L, -1, &len);
    if (!file || strlen(file) != len) {
        lua_pop(L, 1);
        return fields_fail(rd, "map: the modbus driver needs its register map's file "
                               "(docs/bench.md)");
    }
    char path[1100];
    int rc = host_path(host_of(L), file, path, sizeof path);
    lua_pop(L, 1);
    if (rc) return fields_fail(rd, "%s", path);
    return mapfile_load(path, &s->map, NULL, rd->err, rd->errlen);
}

int lbench_sim_options(struct fields *rd, int idx, struct bench_sim_params *p)
{
    double seed;
    if (fields_number(rd, idx, "", "seed", "1", 0, (double)p->seed, &seed) ||
        fields_number(rd, idx, "", "attitude", "rad", 0, p->attitude, &p->attitude) ||
        fields_number(rd, idx, "", "horizontal_speed", "m/s", 0, p->horizontal_speed,
                      &p->horizontal_speed) ||
        fields_number(rd, idx, "", "wait_scale", "s of wall clock per s of the bench's", 0,
                      p->wait_scale, &p->wait_scale) ||
        optional(rd, idx, "limits", limits_fn, &p->limits) ||
        optional(rd, idx, "imperfections", imperfections_fn, p) ||
        optional(rd, idx, "faults", faults_fn, p))
        return -1;
    if (seed != floor(seed) || seed < 0 || seed > 9007199254740992.0)
        return fields_fail(rd, "seed = %g: expected a whole number >= 0", seed);
    p->seed = (uint64_t)seed;
    return 0;
}

int lbench_spec(lua_State *L, int idx, struct lbench_spec *s, char *err, size_t errlen)
{
    static const char *const known[] = {"driver",  "name",       "timeout",  "gear",
                                        "rig",     "seed",       "limits",   "imperfections",
                                        "faults",  "file",       "attitude", "horizontal_speed",
                                        "host",    "port",       "unit",     "map",
                                        "retries", "wait_scale", NULL};
    idx = lua_absindex(L, idx);
    memset(s, 0, sizeof *s);
    struct fields rd = {L, "droptest.bench", err, errlen};
    if (!lua_istable(L, idx))
        return fields_fail(&rd, "expected a table {driver = 'sim' | 'replay', ...}");
    if (fields_check_keys(&rd, idx, "", known)) return -1;
    ldroptest_field_string(L, idx, "driver", s->driver, sizeof s->driver);
    ldroptest_field_string(L, idx, "name", s->name, sizeof s->name);
    if (fields_number(&rd, idx, "", "timeout", "s", 0, 60.0, &s->timeout)) return -1;
    if (!(s->timeout > 0.0) || !isfinite(s->timeout))
        return fields_fail(&rd, "timeout = %g s: expected a wait above 0 s, finite", s->timeout);
    bench_sim_defaults(&s->sim);
    if (strcmp(s->driver, "sim") == 0) {
        lua_getfield(L, idx, "gear");
        s->gear = luaL_testudata(L, -1, LDROPTEST_GEAR);
        lua_pop(L, 1);
        if (!s->gear || !s->gear->loaded)
            return fields_fail(&rd, "gear: the sim driver needs the gear it drops (dt.gear)");
        lua_getfield(L, idx, "rig");
        s->rig = luaL_testudata(L, -1, LDROPTEST_RIG);
        lua_pop(L, 1);
        if (!s->rig || !s->rig->loaded)
            return fields_fail(&rd, "rig: the sim driver needs the rig it stands for (dt.rig)");
        return lbench_sim_options(&rd, idx, &s->sim);
    }
    if (strcmp(s->driver, "replay") == 0) {
        lua_getfield(L, idx, "file");
        size_t len = 0;
        const char *file = lua_tolstring(L, -1, &len);
        if (!file) {
            lua_pop(L, 1);
            return fields_fail(&rd, "file: the replay driver needs the recorded drop's CSV file");
        }
        if (strlen(file) != len) {
            lua_pop(L, 1);
            return fields_fail(&rd, "file: a path with a NUL character inside");
        }
        int rc = host_path(host_of(L), file, s->file, sizeof s->file);
        lua_pop(L, 1);
        if (rc) return fields_fail(&rd, "%s", s->file);
        return 0;
    }
    if (strcmp(s->driver, "modbus") == 0) return modbus_spec(L, idx, &rd, s);
    return fields_fail(&rd,
                       "driver = '%s': expected 'sim' (the virtual rig), 'replay' (a "
                       "recorded drop) or 'modbus' (a rig controller over Modbus TCP)",
                       s->driver);
}

/* ---- Bench ---------------------------------------------------------------------------------- */

static struct lbench *checkbench(lua_State *L, int idx)
{
    return luaL_checkudata(L, idx, LBENCH_BENCH);
}

struct bench *lbench_check(lua_State *L, int idx)
{
    struct lbench *b = checkbench(L, idx);
    if (!b->b) luaL_argerror(L, idx, "the bench is closed");
    return b->b;
}

/* ---- the driver calls: out of the script's time, on the progress line --------------------- */

/* A figure in its unit, SI in: pressures in kPa. */
static void figure(char *out, size_t n, double v, const char *unit)
{
    if (strcmp(unit, "Pa") == 0)
        snprintf(out, n, "%.1f kPa", v * 1e-3);
    else if (strcmp(unit, "m") == 0)
        snprintf(out, n, "%.3f m", v);
    else if (strcmp(unit, "kg") == 0)
        snprintf(out, n, "%.1f kg", v);
    else
        snprintf(out, n, "%g %s", v, unit);
}

/* The progress line of a driver call: "drop test 2 / 4: raise, waiting for height 1.273 m, now
 * 0.412 m, 16 s, timeout 60 s; last reading pressure 736.7 kPa" (the bench's clock). */
static void show_wait(struct lbench *ud, const struct bench_wait *w)
{
    if (!ud->bar) return;
    char line[256], target[48] = "", now[48] = "";
    if (!isnan(w->target)) {
        target[0] = ' ';
        figure(target + 1, sizeof target - 1, w->target, w->unit);
    }
    if (!isnan(w->now) && w->kind == 'c' && *w->unit) {
        memcpy(now, ", now ", 7);
        figure(now + 6, sizeof now - 6, w->now, w->unit);
    }
    const char *op = strcmp(w->operation, "set_pressure") == 0 ? "pressurise" : w->operation;
    /* a line longer than the terminal's is cut there anyway: cut here, it still says the step */
    if (snprintf(line, sizeof line, "%s: %s, %s %s%s%s, %.0f s, timeout %g s%s%s", ud->prefix, op,
                 w->kind == 'r' ? "reading" : "waiting for", w->what, target, now, w->elapsed,
                 w->timeout, *ud->last ? "; last reading " : "", ud->last) < 0)
        return;
    progress_text(ud->bar, line);
}

static void on_begin(void *user, const struct bench_wait *w)
{
    struct lbench *ud = user;
    char what[64];
    snprintf(what, sizeof what, "a bench call (%s)", w->operation);
    sandbox_pause(ud->L, w->timeout, what); /* bounded by its timeout: not the script's time */
    show_wait(ud, w);
}

static void on_update(void *user, const struct bench_wait *w)
{
    show_wait(user, w);
}

static void on_end(void *user, const struct bench_wait *w, int status)
{
    struct lbench *ud = user;
    sandbox_resume(ud->L);
    if (ud->bar) progress_clear(ud->bar); /* on the terminal only while the rig is waited on */
    if (w->kind == 'r' && status == 0 && !isnan(w->now)) {
        size_t n = (size_t)snprintf(ud->last, sizeof ud->last, "%s ",
                                    strcmp(w->operation, "weigh") == 0 ? "mass" : w->operation);
        if (n < sizeof ud->last) figure(ud->last + n, sizeof ud->last - n, w->now, w->unit);
    }
}

void lbench_progress(lua_State *L, int idx, struct progress *bar, const char *prefix)
{
    struct lbench *ud = luaL_testudata(L, idx, LBENCH_BENCH);
    if (!ud) return;
    ud->bar = bar;
    snprintf(ud->prefix, sizeof ud->prefix, "%s", prefix ? prefix : "");
    ud->last[0] = '\0';
}

int lbench_open(lua_State *L, const struct lbench_spec *s, char *err, size_t errlen)
{
    struct lbench *ud = lua_newuserdatauv(L, sizeof *ud, 0); /* closed until opened */
    memset(ud, 0, sizeof *ud);
    ud->L = L;
    luaL_setmetatable(L, LBENCH_BENCH);
    const struct bench_driver *d;
    void *self;
    int rc = strcmp(s->driver, "sim") == 0
                 ? bench_sim_new(&s->gear->g, &s->rig->r, &s->sim, s->name, &d, &self, err, errlen)
             : strcmp(s->driver, "modbus") == 0
                 ? bench_modbus_new(&s->map, s->host, s->port, s->unit, s->timeout, s->retries,
                                    s->name, host_of(L)->interrupted, &d, &self, err, errlen)
                 : bench_replay_new(s->file, &d, &self, err, errlen);
    if (!rc && strcmp(s->driver, "replay") == 0) outfile_protect(s->file, "the bench record");
    if (rc || bench_open(&ud->b, d, self, s->timeout, host_of(L)->interrupted)) {
        if (!rc) snprintf(err, errlen, "out of memory for the bench");
        lua_pop(L, 1);
        return -1;
    }
    bench_observe(ud->b, &(struct bench_observer){on_begin, on_update, on_end, ud});
    return 0;
}

/* bench.open{driver = ..., ...}: a Bench, or nil and why (a dry run opens none). */
static int l_open(lua_State *L)
{
    char err[1024];
    struct lbench_spec s;
    if (lbench_spec(L, 1, &s, err, sizeof err)) return luaL_argerror(L, 1, err);
    if (host_of(L)->dry_run) {
        luaL_pushfail(L);
        lua_pushliteral(L, "dry run: no bench is opened");
        return 2;
    }
    if (lbench_open(L, &s, err, sizeof err)) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    return 1;
}

/* bench.check{...}: true and, for a modbus bench, the name it opens under (the spec's, else
 * its map's, else "rig controller", as bench_modbus_new names it); or raises what is wrong with
 * the spec. */
static int l_check(lua_State *L)
{
    char err[1024];
    struct lbench_spec s;
    if (lbench_spec(L, 1, &s, err, sizeof err)) return luaL_error(L, "%s", err);
    lua_pushboolean(L, 1);
    if (strcmp(s.driver, "modbus") != 0) return 1;
    lua_pushstring(L, *s.name ? s.name : *s.map.name ? s.map.name : "rig controller");
    return 2;
}

static const char *code_name(int rc)
{
    switch (rc) {
    case BENCH_REFUSED: return "refused";
    case BENCH_FAULT: return "fault";
    case BENCH_TIMEOUT: return "timeout";
    default: return "stopped";
    }
}

/* The outcome of a command: value (or true) on success, else nil, message, kind. */
static int outcome(lua_State *L, int rc, const char *err, int has_value, double value)
{
    if (rc == 0) {
        if (has_value && !isnan(value))
            lua_pushnumber(L, value);
        else if (has_value)
            luaL_pushfail(L);
        else
            lua_pushboolean(L, 1);
        return 1;
    }
    luaL_pushfail(L);
    lua_pushstring(L, err);
    lua_pushstring(L, code_name(rc));
    return 3;
}

#define READING(fn, call)                                                                          \
    static int fn(lua_State *L)                                                                    \
    {                                                                                              \
        struct bench *b = lbench_check(L, 1);                                                      \
        char err[512] = "";                                                                        \
        double v = NAN;                                                                            \
        int rc = call(b, &v, err, sizeof err);                                                     \
        return outcome(L, rc, err, 1, v);                                                          \
    }
READING(b_read_filling, bench_read_filling)
READING(b_weigh, bench_weigh)
READING(b_pressure, bench_read_pressure)
READING(b_height, bench_read_height)

#define COMMAND1(fn, call)                                                                         \
    static int fn(lua_State *L)                                                                    \
    {                                                                                              \
        struct bench *b = lbench_check(L, 1);                                                      \
        double x = luaL_checknumber(L, 2);                                                         \
        char err[512] = "";                                                                        \
        return outcome(L, call(b, x, err, sizeof err), err, 0, 0);                                 \
    }
COMMAND1(b_set_ballast, bench_set_ballast)
COMMAND1(b_set_pressure, bench_set_pressure)
COMMAND1(b_raise, bench_raise)
COMMAND1(b_hold, bench_hold)

#define COMMAND0(fn, call)                                                                         \
    static int fn(lua_State *L)                                                                    \
    {                                                                                              \
        struct bench *b = lbench_check(L, 1);                                                      \
        char err[512] = "";                                                                        \
        return outcome(L, call(b, err, sizeof err), err, 0, 0);                                    \
    }
COMMAND0(b_zero_point, bench_zero_point)
COMMAND0(b_zero, bench_zero)
COMMAND0(b_check_sensors, bench_check_sensors)
COMMAND0(b_release, bench_release)
COMMAND0(b_safe, bench_safe)
COMMAND0(b_abort, bench_abort)

/* bench:arm{rate = Hz, duration = s} */
static int b_arm(lua_State *L)
{
    struct bench *b = lbench_check(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    lua_getfield(L, 2, "rate");
    lua_getfield(L, 2, "duration");
    int r_ok, d_ok;
    double rate = lua_tonumberx(L, -2, &r_ok), duration = lua_tonumberx(L, -1, &d_ok);
    if (!r_ok || !d_ok) return luaL_argerror(L, 2, "expected {rate = Hz, duration = s}");
    /* the record it makes is C memory: it must fit in what --max-memory leaves */
    double bytes = (floor(rate * duration) + 2.0) * BENCH_NCH * sizeof(double);
    if (rate > 0.0 && duration > 0.0 && bytes < 1e18 && sandbox_charge(L, (size_t)bytes, 0) == 0)
        sandbox_uncharge(L, (size_t)bytes);
    else if (rate > 0.0 && duration > 0.0) {
        char msg[256];
        snprintf(msg, sizeof msg,
                 "bench:arm: rate = %g Hz for duration = %g s: a record of %.1f MiB, more than "
                 "the memory limit of %.0f MiB leaves (--max-memory)",
                 rate, duration, bytes / 1048576.0, (double)sandbox_memory_limit(L) / 1048576.0);
        return luaL_error(L, "%s", msg);
    }
    char err[512] = "";
    return outcome(L, bench_arm(b, rate, duration, err, sizeof err), err, 0, 0);
}

void lbench_push_record(lua_State *L, struct bench_record *r)
{
    struct lrecord *ud = lua_newuserdatauv(L, sizeof *ud, 0);
    ud->loaded = 0;
    ud->charged = 0;
    luaL_setmetatable(L, LBENCH_RECORD);
    ud->r = *r;
    ud->loaded = 1;
    memset(r, 0, sizeof *r);
    /* its samples are C memory: counted against --max-memory while the record lives */
    ud->charged = ud->r.h.cap * (size_t)ud->r.h.nch * sizeof(double);
    sandbox_charge(L, ud->charged, 1);
}

/* bench:capture{drop_mass, unsprung_mass, piston_area, sink_speed, lift_ratio, attitude,
 * horizontal_speed, tire_radius}: the drop released, as a Record. */
static int b_capture(lua_State *L)
{
    struct bench *b = lbench_check(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    struct bench_setup plan = {
        .drop_mass = ldroptest_field_number(L, 2, "drop_mass", 0.0),
        .unsprung_mass = ldroptest_field_number(L, 2, "unsprung_mass", 0.0),
        .piston_area = ldroptest_field_number(L, 2, "piston_area", 0.0),
        .sink_speed = ldroptest_field_number(L, 2, "sink_speed", 0.0),
        .lift_ratio = ldroptest_field_number(L, 2, "lift_ratio", 0.0),
        .attitude = ldroptest_field_number(L, 2, "attitude", 0.0),
        .horizontal_speed = ldroptest_field_number(L, 2, "horizontal_speed", 0.0),
        .tire_radius = ldroptest_field_number(L, 2, "tire_radius", 0.0),
    };
    struct bench_record r;
    char err[512] = "";
    int rc = bench_capture(b, &plan, &r, err, sizeof err);
    if (rc) return outcome(L, rc, err, 0, 0);
    size_t bytes = r.h.cap * (size_t)r.h.nch * sizeof(double);
    if (sandbox_charge(L, bytes, 0)) { /* what the records a script keeps may hold */
        char msg[256];
        snprintf(msg, sizeof msg,
                 "bench:capture: a record of %.1f MiB (%zu samples of %d channels), more than "
                 "the memory limit of %.0f MiB leaves (--max-memory)",
                 (double)bytes / 1048576.0, r.h.n, r.h.nch,
                 (double)sandbox_memory_limit(L) / 1048576.0);
        bench_record_free(&r);
        return luaL_error(L, "%s", msg);
    }
    sandbox_uncharge(L, bytes); /* counted again, by the record */
    lbench_push_record(L, &r);
    return 1;
}

static int b_info(lua_State *L)
{
    const struct bench_info *i = bench_info(lbench_check(L, 1));
    lua_createtable(L, 0, 8);
    lua_pushstring(L, i->name);
    lua_setfield(L, -2, "name");
    lua_pushstring(L, i->driver);
    lua_setfield(L, -2, "driver");
    lua_pushboolean(L, i->repeatable);
    lua_setfield(L, -2, "repeatable");
    lua_pushnumber(L, i->limits.max_release_height);
    lua_setfield(L, -2, "max_release_height");
    lua_pushnumber(L, i->limits.max_pressure);
    lua_setfield(L, -2, "max_pressure");
    lua_pushnumber(L, i->limits.min_mass);
    lua_setfield(L, -2, "min_mass");
    lua_pushnumber(L, i->limits.max_mass);
    lua_setfield(L, -2, "max_mass");
    lua_pushnumber(L, i->limits.max_rate);
    lua_setfield(L, -2, "max_rate");
    return 1;
}

/* bench:state(): {open, pressurised, raised, armed}; a closed bench is safe. */
static int b_state(lua_State *L)
{
    struct lbench *ud = checkbench(L, 1);
    lua_createtable(L, 0, 4);
    lua_pushboolean(L, ud->b != NULL);
    lua_setfield(L, -2, "open");
    lua_pushboolean(L, ud->b && bench_pressurised(ud->b));
    lua_setfield(L, -2, "pressurised");
    lua_pushboolean(L, ud->b && bench_raised(ud->b));
    lua_setfield(L, -2, "raised");
    lua_pushboolean(L, ud->b && bench_armed(ud->b));
    lua_setfield(L, -2, "armed");
    return 1;
}

void lbench_close(lua_State *L, int idx)
{
    struct lbench *ud = luaL_testudata(L, idx, LBENCH_BENCH);
    if (!ud || !ud->b) return;
    bench_close(ud->b);
    ud->b = NULL;
    ud->held = 0;
    ud->bar = NULL;
}

void lbench_hold(lua_State *L, int idx, int held)
{
    struct lbench *ud = luaL_testudata(L, idx, LBENCH_BENCH);
    if (ud) ud->held = held;
}

/* __close and bench:close(): the safe state, then the driver closed; safe twice. A bench the
 * host holds for a drop test is the host's to close (it stores what closing logs). */
static int b_close(lua_State *L)
{
    struct lbench *ud = checkbench(L, 1);
    if (ud->held)
        return luaL_error(L, "this bench belongs to the drop test under way: the host returns it "
                             "to its safe state when the procedure ends (bench:safe() makes it "
                             "safe now)");
    lbench_close(L, 1);
    return 0;
}

/* __gc: the safe state whatever holds it (at the state's close the host's test is over). */
static int b_gc(lua_State *L)
{
    lbench_close(L, 1);
    return 0;
}

static int b_tostring(lua_State *L)
{
    struct lbench *ud = checkbench(L, 1);
    if (ud->b)
        lua_pushfstring(L, "droptest.Bench (%s, %s)", bench_info(ud->b)->name,
                        bench_info(ud->b)->driver);
    else
        lua_pushliteral(L, "droptest.Bench (closed)");
    return 1;
}

struct bench *lbench_get(lua_State *L, int idx)
{
    struct lbench *ud = luaL_testudata(L, idx, LBENCH_BENCH);
    return ud ? ud->b : NULL;
}

/* ---- Record ------------------------------------------------------------------------------- */

static struct lrecord *checkrecord(lua_State *L, int idx)
{
    struct lrecord *r = luaL_checkudata(L, idx, LBENCH_RECORD);
    if (!r->loaded) luaL_argerror(L, idx, "the record is closed");
    return r;
}

struct bench_record *lbench_record(lua_State *L, int idx)
{
    struct lrecord *r = luaL_testudata(L, idx, LBENCH_RECORD);
    return r && r->loaded ? &r->r : NULL;
}

/* record:metrics(): the drop's metrics from its channels, or nil and why. */
static int r_metrics(lua_State *L)
{
    struct lrecord *r = checkrecord(L, 1);
    struct metrics m;
    char err[512];
    if (bench_analyse(&r->r, &m, err, sizeof err)) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    ldroptest_push_metrics(L, &m);
    return 1;
}

/* record:channel(name): its samples, SI. */
static int r_channel(lua_State *L)
{
    struct lrecord *r = checkrecord(L, 1);
    const char *name = luaL_checkstring(L, 2);
    int k = -1;
    for (int c = 0; c < BENCH_NCH; c++)
        if (strcmp(drop_channels[bench_channel_map[c]].name, name) == 0) k = c;
    if (k < 0) return luaL_argerror(L, 2, lua_pushfstring(L, "a bench records no '%s'", name));
    lua_createtable(L, (int)r->r.h.n, 0);
    for (size_t i = 0; i < r->r.h.n; i++) {
        lua_pushnumber(L, r->r.h.data[i * BENCH_NCH + (size_t)k]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 1;
}

/* record:write(path): the record as replay's CSV file (a path as the campaign's others). */
static int r_write(lua_State *L)
{
    struct lrecord *r = checkrecord(L, 1);
    char path[1100], err[1300];
    if (host_path(host_of(L), ldroptest_checkpath(L, 2), path, sizeof path))
        return luaL_argerror(L, 2, path);
    outfile_make_parents(path);
    struct outfile out;
    int rc = outfile_open(&out, path, err, sizeof err);
    if (rc == 0) {
        bench_record_print(&r->r, out.f);
        rc = outfile_close(&out, 1, err, sizeof err); /* a write error fails the close */
    }
    if (rc) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    lua_pushboolean(L, 1);
    return 1;
}

static int r_index(lua_State *L)
{
    struct lrecord *r = checkrecord(L, 1);
    const char *k = luaL_checkstring(L, 2);
    if (strcmp(k, "samples") == 0) {
        lua_pushinteger(L, (lua_Integer)r->r.h.n);
        return 1;
    }
    if (strcmp(k, "rate") == 0) {
        lua_pushnumber(L, r->r.rate);
        return 1;
    }
    luaL_getmetatable(L, LBENCH_RECORD);
    lua_getfield(L, -1, "methods");
    lua_getfield(L, -1, k);
    return 1;
}

static int r_close(lua_State *L)
{
    struct lrecord *r = luaL_checkudata(L, 1, LBENCH_RECORD);
    if (r->loaded) bench_record_free(&r->r);
    r->loaded = 0;
    sandbox_uncharge(L, r->charged);
    r->charged = 0;
    return 0;
}

static const luaL_Reg bench_functions[] = {
    {"open", l_open},
    {"check", l_check},
    {NULL, NULL},
};

static const luaL_Reg bench_methods[] = {
    {"info", b_info},
    {"state", b_state},
    {"read_filling", b_read_filling},
    {"weigh", b_weigh},
    {"set_ballast", b_set_ballast},
    {"pressure", b_pressure},
    {"set_pressure", b_set_pressure},
    {"zero_point", b_zero_point},
    {"raise", b_raise},
    {"height", b_height},
    {"zero", b_zero},
    {"hold", b_hold},
    {"check_sensors", b_check_sensors},
    {"arm", b_arm},
    {"release", b_release},
    {"capture", b_capture},
    {"safe", b_safe},
    {"abort", b_abort},
    {"close", b_close},
    {NULL, NULL},
};

static const luaL_Reg bench_meta[] = {
    {"__gc", b_gc},
    {"__close", b_close},
    {"__tostring", b_tostring},
    {NULL, NULL},
};

static const luaL_Reg record_methods[] = {
    {"metrics", r_metrics}, {"channel", r_channel}, {"write", r_write},
    {"close", r_close},     {NULL, NULL},
};

static const luaL_Reg record_meta[] = {
    {"__index", r_index},
    {"__gc", r_close},
    {"__close", r_close},
    {NULL, NULL},
};

int luaopen_droptest_bench(lua_State *L)
{
    /* __metatable: getmetatable gives the type's name, never the shared table whose __gc and
     * methods a script could replace */
    luaL_newmetatable(L, LBENCH_BENCH);
    luaL_setfuncs(L, bench_meta, 0);
    lua_pushliteral(L, LBENCH_BENCH);
    lua_setfield(L, -2, "__metatable");
    luaL_newlib(L, bench_methods);
    lua_setfield(L, -2, "__index");
    lua_pop(L, 1);
    luaL_newmetatable(L, LBENCH_RECORD);
    luaL_setfuncs(L, record_meta, 0);
    lua_pushliteral(L, LBENCH_RECORD);
    lua_setfield(L, -2, "__metatable");
    luaL_newlib(L, record_methods);
    lua_setfield(L, -2, "methods");
    lua_pop(L, 1);
    luaL_newlib(L, bench_functions);
    return 1;
}
