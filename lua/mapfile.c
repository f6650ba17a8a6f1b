/* The register map file: Lua in the sandbox, its points made by holding{}, input{}, coil{}
 * and discrete{}, which note the line they are on (docs/bench.md, "Writing a register map"). */
#include "mapfile.h"

#include <ctype.h>
#include <errno.h>
#include <lauxlib.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fields.h"
#include "lbench.h"
#include "outfile.h"
#include "sandbox.h"

struct reader {
    lua_State *L;
    const char *path;
    char text[65536]; /* the file's start, for the lines of fields that are not points */
    struct bench_mb_map *m;
    struct mapfile_emulator *em;
    char *err;
    size_t errlen;
    int rc;
};

/* The first line that sets key (`key =`), or 0. */
static int line_of(const struct reader *r, const char *key)
{
    size_t n = strlen(key);
    int line = 1;
    for (const char *s = r->text; *s; s++) {
        if (*s == '\n') line++;
        if (strncmp(s, key, n) != 0 ||
            (s > r->text && (s[-1] == '_' || isalnum((unsigned char)s[-1]))))
            continue;
        const char *t = s + n;
        while (*t == ' ' || *t == '\t')
            t++;
        if (*t == '=' && t[1] != '=') return line;
    }
    return 0;
}

/* "path:line: field: message", the line the point's or else the first that sets the field's
 * last key. */
static int fail(struct reader *r, int line, const char *field, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* the field's own line, else its section's (a field missing is named where it belongs) */
    char part[96];
    snprintf(part, sizeof part, "%s", field);
    while (!line && *part) {
        char *last = strrchr(part, '.');
        line = line_of(r, last ? last + 1 : part);
        if (last)
            *last = '\0';
        else
            *part = '\0';
    }
    if (line)
        snprintf(r->err, r->errlen, "%s:%d: %s: %s", r->path, line, field, msg);
    else
        snprintf(r->err, r->errlen, "%s: %s: %s", r->path, field, msg);
    return -1;
}

/* Pushes t[key] of the table at idx, raw (a map's tables run no metamethods). */
static int raw(lua_State *L, int idx, const char *key)
{
    lua_pushstring(L, key);
    return lua_rawget(L, idx);
}

/* Refuses keys of the table at idx not in known (and, with points, the constructors' own). */
static int check_keys(struct reader *r, int idx, const char *field, int line,
                      const char *const *known, const char *const *more)
{
    lua_State *L = r->L;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        lua_pop(L, 1);
        int ok = 0;
        if (lua_type(L, -1) == LUA_TSTRING) {
            const char *k = lua_tostring(L, -1);
            for (const char *const *q = known; *q && !ok; q++)
                ok = strcmp(k, *q) == 0;
            for (const char *const *q = more; q && *q && !ok; q++)
                ok = strcmp(k, *q) == 0;
        } else if (lua_isinteger(L, -1)) {
            lua_Integer i = lua_tointeger(L, -1);
            ok = more && (i == 1 || i == 2);
        }
        if (!ok) {
            char key[64];
            snprintf(key, sizeof key, "%s",
                     lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "(not a name)");
            lua_pop(L, 1);
            char list[400] = "";
            for (const char *const *q = known; *q; q++)
                if (strncmp(*q, "__", 2) != 0)
                    snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s",
                             *list ? ", " : "", *q);
            return fail(r, line, field, "unknown field '%s' (expected one of: %s)", key, list);
        }
    }
    return 0;
}

/* A number field of the table at idx: required, or dflt. */
static int number(struct reader *r, int idx, const char *field, const char *key, int line,
                  const char *unit, int required, double dflt, double *out)
{
    char full[96];
    fields_join(full, sizeof full, field, key);
    int t = raw(r->L, idx, key);
    *out = lua_tonumber(r->L, -1);
    lua_pop(r->L, 1);
    if (t == LUA_TNIL) {
        *out = dflt;
        return required ? fail(r, line, full, "missing (a number, %s)", unit) : 0;
    }
    if (t != LUA_TNUMBER || !isfinite(*out))
        return fail(r, line, full, "expected a number (%s)", unit);
    return 0;
}

static const char *const point_keys[] = {"__kind", "__line", "order",  "scale", "unit",
                                         "value",  "length", "period", NULL};

enum {
    HOLDING = 1 << BENCH_MB_HOLDING,
    INPUT = 1 << BENCH_MB_INPUT,
    COIL = 1 << BENCH_MB_COIL,
    DISCRETE = 1 << BENCH_MB_DISCRETE,
    REGISTERS = HOLDING | INPUT
};

/* The point at field key of the table at idx (absent: p->table 0 unless required). si is the
 * SI unit of its value (NULL: a count), kinds the tables it may live in, more the setpoints'
 * names it may carry (the command's). */
static int point(struct reader *r, int idx, const char *field, const char *key, const char *si,
                 int kinds, int required, const char *const *more, struct bench_mb_point *p)
{
    lua_State *L = r->L;
    char full[96];
    fields_join(full, sizeof full, field, key);
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "%s", full);
    int t = raw(L, idx, key);
    if (t == LUA_TNIL) {
        lua_pop(L, 1);
        return required ? fail(r, 0, full,
                               "missing: the map must name it (holding{ADDRESS, ...}"
                               ", input{...}, coil{...} or discrete{...})")
                        : 0;
    }
    int at = lua_gettop(L), rc = -1;
    static const char *const tables[] = {"", "holding", "input", "coil", "discrete"};
    const char *kind =
        t == LUA_TTABLE && raw(L, at, "__kind") == LUA_TSTRING ? lua_tostring(L, -1) : "";
    if (t == LUA_TTABLE) lua_pop(L, 1);
    for (int k = 1; k <= BENCH_MB_DISCRETE; k++)
        if (strcmp(kind, tables[k]) == 0) p->table = k;
    if (t == LUA_TTABLE && raw(L, at, "__line") == LUA_TNUMBER) p->line = (int)lua_tointeger(L, -1);
    if (t == LUA_TTABLE) lua_pop(L, 1);
    if (!p->table || !(kinds & 1 << p->table)) {
        char allowed[80] = "";
        for (int k = 1; k <= BENCH_MB_DISCRETE; k++)
            if (kinds & 1 << k)
                snprintf(allowed + strlen(allowed), sizeof allowed - strlen(allowed), "%s%s{...}",
                         *allowed ? " or " : "", tables[k]);
        fail(r, p->line, full, "expected %s%s%s", allowed, p->table ? ", not " : "",
             p->table ? tables[p->table] : "");
        goto out;
    }
    if (check_keys(r, at, full, p->line, point_keys, more ? more : (const char *const[]){NULL}))
        goto out;
    double address;
    lua_rawgeti(L, at, 1);
    int has = lua_type(L, -1) == LUA_TNUMBER;
    address = lua_tonumber(L, -1);
    lua_pop(L, 1);
    if (!has || address != floor(address) || address < 0 || address > 65535) {
        fail(r, p->line, full, "the address (its first value) must be a whole number 0 to 65535");
        goto out;
    }
    p->address = (int)address;
    int bit = p->table == BENCH_MB_COIL || p->table == BENCH_MB_DISCRETE;
    lua_rawgeti(L, at, 2);
    const char *type = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : NULL;
    int has_type = !lua_isnil(L, -1);
    static const char *const types[] = {"u16", "i16", "u32", "i32", "f32"};
    p->type = has_type ? -1 : BENCH_MB_U16;
    for (int k = 0; type && k < 5; k++)
        if (strcmp(type, types[k]) == 0) p->type = k;
    lua_pop(L, 1);
    if (p->type < 0 || (bit && has_type)) {
        fail(r, p->line, full,
             bit ? "a coil or discrete input takes no type"
                 : "the type (its second value) must be u16, i16, u32, i32 or f32");
        goto out;
    }
    int wide = p->type >= BENCH_MB_U32;
    t = raw(L, at, "order");
    const char *order = lua_tostring(L, -1);
    lua_pop(L, 1);
    if (t != LUA_TNIL && (!wide || !order || (strcmp(order, "abcd") && strcmp(order, "cdab")))) {
        fail(r, p->line, full,
             wide ? "order must be 'abcd' (the high word first) or 'cdab'"
                  : "order applies to 32-bit types only");
        goto out;
    }
    p->cdab = order && strcmp(order, "cdab") == 0;
    double scale;
    if (number(r, at, full, "scale", p->line, "the value per count", 0, 1.0, &scale)) goto out;
    if (scale == 0.0 || (bit && scale != 1.0)) {
        fail(r, p->line, full, bit ? "a coil takes no scale" : "scale = 0: expected a factor");
        goto out;
    }
    t = raw(L, at, "unit");
    const char *unit = lua_tostring(L, -1);
    lua_pop(L, 1);
    double factor = 1.0;
    if (t != LUA_TNIL) {
        factor = unit && si ? bench_unit_scale(unit, strlen(unit), si) : 0.0;
        if (factor == 0.0 && !(unit && !si && strcmp(unit, "1") == 0)) {
            fail(r, p->line, full, "unit '%s': expected %s%s", unit ? unit : "(not a string)",
                 si ? si : "none (a count)", si ? " or a unit of it (docs/bench.md)" : "");
            goto out;
        }
        if (!si) factor = 1.0;
    }
    p->scale = scale * factor;
    double value, length;
    if (number(r, at, full, "value", p->line, "the value that triggers the command", 0, 1.0,
               &value) ||
        number(r, at, full, "length", p->line, "registers", 0, 0.0, &length))
        goto out;
    if (value != floor(value) || value < 1 || value > 65535) {
        fail(r, p->line, full, "value = %g: expected a whole number 1 to 65535", value);
        goto out;
    }
    p->value = (int)value;
    if (length != floor(length) || length < 0 || length > 120) {
        fail(r, p->line, full, "length = %g: expected a whole number of registers, 1 to 120",
             length);
        goto out;
    }
    if (length > 0 && strcmp(full, "handshake.message") != 0) {
        /* the driver reads a point's one or two registers: only the message is a block */
        fail(r, p->line, full, "length applies to handshake.message only");
        goto out;
    }
    p->length = (int)length;
    rc = 0;
out:
    lua_settop(L, at - 1);
    return rc;
}

/* A section: the sub-table at idx[key], pushed; required, or 0 when absent. */
static int section(struct reader *r, int idx, const char *key, int required)
{
    int t = raw(r->L, idx, key);
    if (t == LUA_TTABLE) return 1;
    lua_pop(r->L, 1);
    if (t == LUA_TNIL && !required) return 0;
    return fail(r, 0, key, t == LUA_TNIL ? "missing (a table)" : "expected a table");
}

static int read_commands(struct reader *r, int idx)
{
    const char *names[BENCH_MB_NCOMMANDS + 1];
    for (int c = 0; c < BENCH_MB_NCOMMANDS; c++)
        names[c] = bench_mb_commands[c].name;
    names[BENCH_MB_NCOMMANDS] = NULL;
    if (check_keys(r, idx, "commands", 0, names, NULL)) return -1;
    for (int c = 0; c < BENCH_MB_NCOMMANDS; c++) {
        const struct bench_mb_command_def *d = &bench_mb_commands[c];
        if (point(r, idx, "commands", d->name, NULL, HOLDING | COIL, d->required, d->setpoint,
                  &r->m->command[c]))
            return -1;
        if (!r->m->command[c].table) continue;
        raw(r->L, idx, d->name);
        int at = lua_gettop(r->L), rc = 0;
        for (int k = 0; k < BENCH_MB_NSETPOINTS && d->setpoint[k] && !rc; k++)
            rc = point(r, at, r->m->command[c].name, d->setpoint[k], d->unit[k], HOLDING, 1, NULL,
                       &r->m->setpoint[c][k]);
        lua_pop(r->L, 1);
        if (rc) return -1;
    }
    return 0;
}

static int read_readings(struct reader *r, int idx)
{
    const char *names[BENCH_MB_NREADINGS + 1];
    for (int k = 0; k < BENCH_MB_NREADINGS; k++)
        names[k] = bench_mb_readings[k].name;
    names[BENCH_MB_NREADINGS] = NULL;
    if (check_keys(r, idx, "readings", 0, names, NULL)) return -1;
    for (int k = 0; k < BENCH_MB_NREADINGS; k++) {
        const struct bench_mb_reading_def *d = &bench_mb_readings[k];
        int locked = k == BENCH_MB_LOCKED;
        if (point(r, idx, "readings", d->name, locked ? NULL : d->unit,
                  locked ? REGISTERS | COIL | DISCRETE : REGISTERS, d->required, NULL,
                  &r->m->reading[k]))
            return -1;
    }
    return 0;
}

static int read_capture(struct reader *r, int idx)
{
    static const char *const known[] = {"ready",  "samples",  "rate", "offset",
                                        "window", "channels", NULL};
    struct bench_mb_map *m = r->m;
    double window;
    if (check_keys(r, idx, "capture", 0, known, NULL) ||
        point(r, idx, "capture", "ready", NULL, REGISTERS, 1, NULL, &m->capture.ready) ||
        point(r, idx, "capture", "samples", NULL, REGISTERS, 1, NULL, &m->capture.samples) ||
        point(r, idx, "capture", "rate", "Hz", REGISTERS, 1, NULL, &m->capture.rate) ||
        point(r, idx, "capture", "offset", NULL, HOLDING, 1, NULL, &m->capture.offset) ||
        number(r, idx, "capture", "window", 0, "samples", 1, 0, &window))
        return -1;
    if (window != floor(window) || window < 1 || window > 4096)
        return fail(r, 0, "capture.window", "%g: expected a whole number of samples, 1 to 4096",
                    window);
    m->capture.window = (int)window;
    if (section(r, idx, "channels", 1) <= 0) return -1;
    int at = lua_gettop(r->L), rc = 0;
    const char *names[BENCH_NMEASURED];
    for (int c = 1; c < BENCH_NMEASURED; c++)
        names[c - 1] = drop_channels[bench_channel_map[c]].name;
    names[BENCH_NMEASURED - 1] = NULL;
    rc = check_keys(r, at, "capture.channels", 0, names, NULL);
    for (int c = 1; c < BENCH_NMEASURED && !rc; c++)
        rc =
            point(r, at, "capture.channels", names[c - 1], drop_channels[bench_channel_map[c]].unit,
                  REGISTERS, c == BENCH_FORCE, NULL, &m->capture.channel[c]);
    lua_pop(r->L, 1);
    return rc;
}

static int read_limits(struct reader *r, int idx)
{
    static const char *const known[] = {"max_release_height", "max_pressure", "min_mass",
                                        "max_mass",           "max_rate",     NULL};
    struct bench_limits *l = &r->m->limits;
    return check_keys(r, idx, "limits", 0, known, NULL) ||
                   number(r, idx, "limits", "max_release_height", 0, "m", 1, 0,
                          &l->max_release_height) ||
                   number(r, idx, "limits", "max_pressure", 0, "Pa gauge", 1, 0,
                          &l->max_pressure) ||
                   number(r, idx, "limits", "min_mass", 0, "kg", 1, 0, &l->min_mass) ||
                   number(r, idx, "limits", "max_mass", 0, "kg", 1, 0, &l->max_mass) ||
                   number(r, idx, "limits", "max_rate", 0, "Hz", 1, 0, &l->max_rate)
               ? -1
               : 0;
}

/* A file of the emulator's section, resolved against the map's folder. */
static int emulator_file(struct reader *r, int idx, const char *key, char *out, size_t n)
{
    int t = raw(r->L, idx, key);
    const char *file = lua_tostring(r->L, -1);
    char full[40];
    snprintf(full, sizeof full, "emulator.%s", key);
    if (t != LUA_TSTRING) {
        lua_pop(r->L, 1);
        return fail(r, 0, full, "expected the %s file's path, from the map's folder", key);
    }
    const char *slash = strrchr(r->path, '/');
    int dir = file[0] == '/' || !slash ? 0 : (int)(slash - r->path + 1);
    int len = snprintf(out, n, "%.*s%s", dir, r->path, file);
    lua_pop(r->L, 1);
    return len < 0 || (size_t)len >= n ? fail(r, 0, full, "the path is too long") : 0;
}

static int read_emulator(struct reader *r, int idx)
{
    static const char *const known[] = {
        "gear", "rig", "seed", "attitude", "horizontal_speed", "imperfections", "faults", NULL};
    struct mapfile_emulator *em = r->em;
    if (check_keys(r, idx, "emulator", 0, known, NULL) ||
        emulator_file(r, idx, "gear", em->gear, sizeof em->gear) ||
        emulator_file(r, idx, "rig", em->rig, sizeof em->rig))
        return -1;
    char source[1100];
    snprintf(source, sizeof source, "%s:%d: emulator", r->path, line_of(r, "emulator"));
    struct fields rd = {r->L, source, r->err, r->errlen};
    bench_sim_defaults(&em->sim);
    return lbench_sim_options(&rd, idx, &em->sim);
}

static int read_map(lua_State *L)
{
    struct reader *r = lua_touserdata(L, 1);
    struct bench_mb_map *m = r->m;
    int idx = 2;
    static const char *const known[] = {"name",      "limits",   "heartbeat", "watchdog",
                                        "handshake", "commands", "readings",  "capture",
                                        "emulator",  NULL};
    if (!lua_istable(L, idx)) {
        snprintf(r->err, r->errlen, "%s: a register map must return a table, not a %s", r->path,
                 luaL_typename(L, idx));
        return 0;
    }
    int rc = check_keys(r, idx, "", 0, known, NULL);
    if (!rc && raw(L, idx, "name") == LUA_TSTRING)
        snprintf(m->name, sizeof m->name, "%s", lua_tostring(L, -1));
    lua_settop(L, 2);
    if (!rc && section(r, idx, "limits", 1) > 0) {
        rc = read_limits(r, lua_gettop(L));
        lua_pop(L, 1);
    } else if (!rc) {
        rc = -1;
    }
    if (!rc) rc = point(r, idx, "", "heartbeat", NULL, HOLDING, 1, NULL, &m->heartbeat);
    if (!rc) {
        raw(L, idx, "heartbeat");
        rc = number(r, lua_gettop(L), "heartbeat", "period", m->heartbeat.line, "s", 1, 0,
                    &m->heartbeat_period);
        lua_pop(L, 1);
    }
    if (!rc) rc = number(r, idx, "", "watchdog", 0, "s, the controller's", 1, 0, &m->watchdog);
    if (!rc && section(r, idx, "handshake", 1) > 0) {
        int at = lua_gettop(L);
        static const char *const hk[] = {"done", "result", "message", NULL};
        rc = check_keys(r, at, "handshake", 0, hk, NULL) ||
             point(r, at, "handshake", "done", NULL, REGISTERS, 1, NULL, &m->done) ||
             point(r, at, "handshake", "result", NULL, REGISTERS, 1, NULL, &m->result) ||
             point(r, at, "handshake", "message", NULL, REGISTERS, 0, NULL, &m->message);
        if (!rc && m->message.table && m->message.length < 1)
            rc = fail(r, m->message.line, "handshake.message",
                      "length: expected the registers of its text, 1 to 120");
        lua_pop(L, 1);
    } else if (!rc) {
        rc = -1;
    }
    if (!rc && section(r, idx, "commands", 1) > 0) {
        rc = read_commands(r, lua_gettop(L));
        lua_pop(L, 1);
    } else if (!rc) {
        rc = -1;
    }
    if (!rc && section(r, idx, "readings", 1) > 0) {
        rc = read_readings(r, lua_gettop(L));
        lua_pop(L, 1);
    } else if (!rc) {
        rc = -1;
    }
    if (!rc && section(r, idx, "capture", 1) > 0) {
        rc = read_capture(r, lua_gettop(L));
        lua_pop(L, 1);
    } else if (!rc) {
        rc = -1;
    }
    if (!rc && r->em) {
        int has = section(r, idx, "emulator", 1);
        if (has > 0) {
            rc = read_emulator(r, lua_gettop(L));
            lua_pop(L, 1);
            r->em->sim.limits = m->limits;
        } else {
            rc = -1;
        }
    }
    if (!rc) rc = bench_mb_check(m, r->err, r->errlen);
    r->rc = rc ? -1 : 0;
    return 0;
}

/* holding{ADDRESS, TYPE, ...} and the others: the table, its kind and line noted. */
static int make_point(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    lua_settop(L, 1);
    lua_Debug ar;
    int line = lua_getstack(L, 1, &ar) && lua_getinfo(L, "l", &ar) ? ar.currentline : 0;
    lua_pushliteral(L, "__kind");
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_rawset(L, 1);
    lua_pushliteral(L, "__line");
    lua_pushinteger(L, line);
    lua_rawset(L, 1);
    return 1;
}

int mapfile_load(const char *path, struct bench_mb_map *m, struct mapfile_emulator *em, char *err,
                 size_t errlen)
{
    static struct reader r; /* the text buffer is large; one load at a time */
    memset(m, 0, sizeof *m);
    if (em) memset(em, 0, sizeof *em);
    snprintf(m->path, sizeof m->path, "%s", path);
    r = (struct reader){.path = path, .m = m, .em = em, .err = err, .errlen = errlen};
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open the register map: %s", path, strerror(errno));
        return -1;
    }
    size_t got = fread(r.text, 1, sizeof r.text - 1, f);
    r.text[got] = '\0';
    fclose(f);
    outfile_protect(path, "the register map");
    struct sandbox_limits lim = {64u << 20, 10000000, 10.0, 1};
    lua_State *L = sandbox_new(&lim, err, errlen);
    if (!L) return -1;
    r.L = L;
    int rc = -1;
    char msg[2048];
    if (luaL_loadfilex(L, path, "t") != LUA_OK) {
        snprintf(err, errlen, "%s", lua_tostring(L, -1));
        goto out;
    }
    sandbox_push_env(L);
    static const char *const kinds[] = {"holding", "input", "coil", "discrete"};
    for (int k = 0; k < 4; k++) {
        lua_pushstring(L, kinds[k]);
        lua_pushcclosure(L, make_point, 1);
        lua_setfield(L, -2, kinds[k]);
    }
    lua_setupvalue(L, -2, 1);
    if (sandbox_pcall(L, 0, 1, msg, sizeof msg)) {
        snprintf(err, errlen, "%s", msg);
        goto out;
    }
    /* read as a script call: the emulator's section's tables may have metamethods */
    r.rc = -1;
    if (sandbox_call(L, read_map, &r, msg, sizeof msg)) {
        snprintf(err, errlen, "%s: %s", path, msg);
        goto out;
    }
    rc = r.rc;
out:
    sandbox_close(L);
    return rc;
}
