#include "fields.h"

#include <lauxlib.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "names.h"
#include "sandbox.h"
#include "units.h"

int fields_fail(struct fields *rd, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(rd->err, rd->errlen, "%s: %s", rd->source, msg);
    return -1;
}

void fields_join(char *out, size_t n, const char *path, const char *key)
{
    snprintf(out, n, "%s%s%s", path, *path ? "." : "", key);
}

/* Refuses keys of the table at idx that are not in known: a typo must not pass silently. */
int fields_check_keys(struct fields *rd, int idx, const char *path, const char *const *known)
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
            char full[128], hint[96] = "";
            int named = lua_type(L, -1) == LUA_TSTRING;
            fields_join(full, sizeof full, path, named ? lua_tostring(L, -1) : "[non-string key]");
            if (named) names_hint(hint, sizeof hint, lua_tostring(L, -1), known);
            lua_pop(L, 1);
            return fields_fail(rd, "unknown field '%s' (expected one of: %s)%s", full, list, hint);
        }
    }
    return 0;
}

static int get_field(lua_State *L)
{
    lua_gettable(L, 1);
    return 1;
}

int fields_get(struct fields *rd, int idx, const char *path, const char *key)
{
    lua_State *L = rd->L;
    idx = lua_absindex(L, idx);
    lua_pushcfunction(L, get_field);
    lua_pushvalue(L, idx);
    lua_pushstring(L, key);
    if (lua_pcall(L, 2, 1, 0) == LUA_OK) return lua_type(L, -1);
    char full[128], why[300];
    fields_join(full, sizeof full, path, key);
    snprintf(why, sizeof why, "%s", lua_tostring(L, -1) ? lua_tostring(L, -1) : "an error object");
    lua_pop(L, 1);
    fields_fail(rd, "%s: reading the field failed: %s", full, why);
    return FIELDS_FAILED;
}

/* A number field, or a string with a unit ("320 mm") of the kind the field's SI unit measures;
 * also (or NULL) says what else the field may be, for messages. */
static int number_field(struct fields *rd, int idx, const char *path, const char *key,
                        const char *unit, const char *also, int required, double dflt, double *out)
{
    char full[128], what[160];
    fields_join(full, sizeof full, path, key);
    snprintf(what, sizeof what, "%s%s%s", unit, also ? ", " : "", also ? also : "");
    int type = fields_get(rd, idx, path, key);
    if (type == FIELDS_FAILED) return -1;
    if (type == LUA_TNIL) {
        lua_pop(rd->L, 1);
        if (required) return fields_fail(rd, "missing field '%s' (a number, %s)", full, what);
        *out = dflt;
        return 0;
    }
    if (type == LUA_TSTRING && units_find(unit)) {
        char msg[1024];
        size_t len;
        const char *text = lua_tolstring(rd->L, -1, &len);
        /* the string whole (a long one is refused, its start shown), never cut to a number */
        int rc = len > 200 ? -1 : units_parse(text, unit, full, out, NULL, msg, sizeof msg);
        if (len > 200)
            snprintf(msg, sizeof msg, "%s = '%.40s...': %zu characters, not a number with a unit",
                     full, text, len);
        lua_pop(rd->L, 1);
        return rc ? fields_fail(rd, "%s", msg) : 0;
    }
    if (type != LUA_TNUMBER) {
        const char *tn = luaL_typename(rd->L, -1);
        lua_pop(rd->L, 1);
        return fields_fail(rd, "%s: expected a number (%s%s), got a %s", full, what,
                           units_find(unit) ? "; or a string with a unit" : "", tn);
    }
    *out = lua_tonumber(rd->L, -1);
    lua_pop(rd->L, 1);
    return 0;
}

int fields_number(struct fields *rd, int idx, const char *path, const char *key, const char *unit,
                  int required, double dflt, double *out)
{
    return number_field(rd, idx, path, key, unit, NULL, required, dflt, out);
}

/* A sub-table field, pushed on success. Returns 1 pushed, 0 absent (nothing pushed), -1 bad. */
int fields_whole(struct fields *rd, int idx, const char *path, const char *key, const char *unit,
                 int required, int dflt, int *out)
{
    double v;
    if (fields_number(rd, idx, path, key, unit, required, dflt, &v)) return -1;
    if (!(fabs(v) <= 1e6) || v != floor(v)) { /* never converted before it is known to fit */
        char full[128];
        fields_join(full, sizeof full, path, key);
        return fields_fail(rd, "%s = %g: expected a whole number of %s", full, v, unit);
    }
    *out = (int)v;
    return 0;
}

int fields_subtable(struct fields *rd, int idx, const char *path, const char *key, int required)
{
    char full[128];
    fields_join(full, sizeof full, path, key);
    int type = fields_get(rd, idx, path, key);
    if (type == FIELDS_FAILED) return -1;
    if (type == LUA_TTABLE) return 1;
    const char *tn = luaL_typename(rd->L, -1);
    lua_pop(rd->L, 1);
    if (type == LUA_TNIL && !required) return 0;
    if (type == LUA_TNIL) return fields_fail(rd, "missing field '%s' (a table)", full);
    return fields_fail(rd, "%s: expected a table, got a %s", full, tn);
}

/* A table of {x, y} points at the top of the stack into t. */
int fields_points(struct fields *rd, const char *full, const char *xname, const char *yname,
                  enum table_extrapolation ex, struct table *t)
{
    lua_State *L = rd->L;
    size_t n = (size_t)lua_rawlen(L, -1);
    if (n < 2)
        return fields_fail(rd, "%s: expected at least 2 points {%s, %s}, got %zu", full, xname,
                           yname, n);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return fields_fail(rd, "%s: out of memory for %zu points", full, n);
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
            return fields_fail(rd, "%s[%zu]: expected a point {%s, %s} of two numbers", full, i + 1,
                               xname, yname);
        }
    }
    char msg[200];
    int rc = table_init(t, n, x, y, ex, msg, sizeof msg);
    free(x);
    free(y);
    if (rc) return fields_fail(rd, "%s: %s", full, msg);
    return 0;
}

/* A field that is a number or a table of points (orifice area, air curve). */
int fields_points_field(struct fields *rd, int idx, const char *path, const char *key,
                        const char *xname, const char *yname, enum table_extrapolation ex,
                        struct table *t)
{
    char full[128];
    fields_join(full, sizeof full, path, key);
    if (fields_subtable(rd, idx, path, key, 1) != 1) return -1;
    int rc = fields_points(rd, full, xname, yname, ex, t);
    lua_pop(rd->L, 1);
    return rc;
}

int fields_name(struct fields *rd, int idx, char *out, size_t n)
{
    int type = fields_get(rd, idx, "", "name");
    if (type == FIELDS_FAILED) return -1;
    if (type == LUA_TSTRING) {
        if (lua_rawlen(rd->L, -1) >= n) {
            size_t len = lua_rawlen(rd->L, -1);
            lua_pop(rd->L, 1);
            return fields_fail(rd, "name: %zu characters, at most %zu", len, n - 1);
        }
        snprintf(out, n, "%s", lua_tostring(rd->L, -1));
    } else if (type == LUA_TNIL) {
        const char *base = strrchr(rd->source, '/');
        snprintf(out, n, "%s", base ? base + 1 : rd->source);
    } else {
        lua_pop(rd->L, 1);
        return fields_fail(rd, "name: expected a string, got a %s", lua_typename(rd->L, type));
    }
    lua_pop(rd->L, 1);
    return 0;
}

/* The value of f in obj. */
static void *field_at(void *obj, const struct fieldtab *f)
{
    return (char *)obj + f->offset;
}

static int read_group(struct fields *rd, int idx, const struct fieldtab *tab,
                      const struct fieldtab *group, void *obj);

/* A choice: the file's string, one of f->choices, into the int at f's offset. */
static int read_choice(struct fields *rd, int idx, const char *path, const struct fieldtab *f,
                       int *out)
{
    const char *key = fieldtab_key(f);
    int type = fields_get(rd, idx, path, key);
    if (type == FIELDS_FAILED) return -1;
    if (type == LUA_TNIL) {
        lua_pop(rd->L, 1);
        return 0;
    }
    const char *name = type == LUA_TSTRING ? lua_tostring(rd->L, -1) : "";
    char text[64];
    snprintf(text, sizeof text, "%s", type == LUA_TSTRING ? name : luaL_typename(rd->L, -1));
    int found = -1;
    for (int i = 0; type == LUA_TSTRING && f->choices[i]; i++)
        if (strcmp(name, f->choices[i]) == 0) found = i;
    lua_pop(rd->L, 1);
    if (found < 0) return fields_fail(rd, "%s = '%s': %s", f->path, text, f->expect);
    *out = found;
    return 0;
}

/* A number, or a table of points when the file gives one (a metering pin). */
static int read_number_or_points(struct fields *rd, int idx, const char *path,
                                 const struct fieldtab *f, void *obj)
{
    const char *key = fieldtab_key(f);
    int type = fields_get(rd, idx, path, key);
    if (type == FIELDS_FAILED) return -1;
    lua_pop(rd->L, 1);
    if (type == LUA_TTABLE)
        return fields_points_field(rd, idx, path, key, f->xname, f->yname, f->extrapolation,
                                   (struct table *)((char *)obj + f->points));
    return number_field(rd, idx, path, key, f->unit, f->also, (f->flags & FIELDTAB_REQUIRED) != 0,
                        f->dflt, field_at(obj, f));
}

static void mark(const struct fieldtab *f, void *obj)
{
    if (f->flags & FIELDTAB_MARKS) *(int *)((char *)obj + f->mark) = f->mark_value;
}

static int read_entry(struct fields *rd, int idx, const char *path, const struct fieldtab *tab,
                      const struct fieldtab *f, void *obj)
{
    const char *key = fieldtab_key(f);
    int required = (f->flags & FIELDTAB_REQUIRED) != 0;
    switch (f->kind) {
    case FIELDTAB_GROUP: {
        int has = fields_subtable(rd, idx, path, key, required);
        if (has <= 0) return has;
        mark(f, obj);
        int rc = read_group(rd, lua_gettop(rd->L), tab, f, obj);
        lua_pop(rd->L, 1);
        return rc;
    }
    case FIELDTAB_NUMBER:
        return fields_number(rd, idx, path, key, f->unit, required, f->dflt, field_at(obj, f));
    case FIELDTAB_COUNT:
        return fields_whole(rd, idx, path, key, f->unit, required, (int)f->dflt, field_at(obj, f));
    case FIELDTAB_POINTS:
        if (!required) {
            int type = fields_get(rd, idx, path, key);
            if (type == FIELDS_FAILED) return -1;
            lua_pop(rd->L, 1);
            if (type == LUA_TNIL) return 0;
        }
        mark(f, obj);
        return fields_points_field(rd, idx, path, key, f->xname, f->yname, f->extrapolation,
                                   field_at(obj, f));
    case FIELDTAB_NUMBER_OR_POINTS: return read_number_or_points(rd, idx, path, f, obj);
    case FIELDTAB_CHOICE: return read_choice(rd, idx, path, f, field_at(obj, f));
    case FIELDTAB_NAME: return fields_name(rd, idx, field_at(obj, f), f->size);
    default: /* free text, and what is not a file's field */ return 0;
    }
}

/* The fields of group (NULL: the top level) from the table at idx: the keys first, then the
 * entries that decide which of their siblings apply (an air curve), then the others. */
static int read_group(struct fields *rd, int idx, const struct fieldtab *tab,
                      const struct fieldtab *group, void *obj)
{
    const char *path = group ? group->path : "", *known[64];
    size_t n = 0;
    for (const struct fieldtab *f = tab; f->path; f++)
        if (fieldtab_parent(tab, f) == group && f->kind != FIELDTAB_SCALE &&
            n + 1 < sizeof known / sizeof known[0])
            known[n++] = fieldtab_key(f);
    known[n] = NULL;
    if (fields_check_keys(rd, idx, path, known)) return -1;
    for (int marking = 1; marking >= 0; marking--) {
        for (const struct fieldtab *f = tab; f->path; f++) {
            int marks = f->kind != FIELDTAB_GROUP && (f->flags & FIELDTAB_MARKS);
            if (fieldtab_parent(tab, f) != group || marks != marking) continue;
            if (!marks && f->applies && !f->applies(obj)) continue;
            if (read_entry(rd, idx, path, tab, f, obj)) return -1;
        }
    }
    return 0;
}

int fields_read(struct fields *rd, int idx, const struct fieldtab *tab, void *obj)
{
    for (const struct fieldtab *f = tab; f->path; f++) {
        if (f->flags & FIELDTAB_REQUIRED) continue;
        if (f->kind == FIELDTAB_NUMBER) *(double *)field_at(obj, f) = f->dflt;
        if (f->kind == FIELDTAB_COUNT || f->kind == FIELDTAB_CHOICE)
            *(int *)field_at(obj, f) = (int)f->dflt;
    }
    return read_group(rd, lua_absindex(rd->L, idx), tab, NULL, obj);
}

struct load_call {
    const char *path;
    int (*from_table)(lua_State *L, int idx, const char *source, void *out, char *err,
                      size_t errlen);
    void *out;
    char *err;
    size_t errlen;
    int rc;
};

static int load_call(lua_State *L)
{
    struct load_call *lc = lua_touserdata(L, 1);
    lc->rc = lc->from_table(L, 2, lc->path, lc->out, lc->err, lc->errlen);
    return 0;
}

int fields_load(const char *path,
                int (*from_table)(lua_State *L, int idx, const char *source, void *out, char *err,
                                  size_t errlen),
                void *out, char *err, size_t errlen)
{
    struct sandbox_limits lim = {64u << 20, 10000000, 10.0, 1};
    lua_State *L = sandbox_new(&lim, err, errlen);
    if (!L) return -1;
    int rc = sandbox_dofile(L, path, err, errlen);
    if (rc == 0) {
        /* the table read as a script call: a metamethod that raises, loops or eats memory is
         * stopped by the limits and reported, never a panic */
        struct load_call lc = {path, from_table, out, err, errlen, -1};
        char msg[1024];
        lua_pushvalue(L, -1);
        if (sandbox_call(L, load_call, &lc, msg, sizeof msg)) {
            snprintf(err, errlen, "%s: %s", path, msg);
            rc = -1;
        } else {
            rc = lc.rc;
        }
        lua_pop(L, 1);
    }
    sandbox_close(L);
    return rc;
}

char *fields_term(char *buf, size_t n, const char *s, int lines)
{
    size_t i = 0;
    for (; s && n && i + 1 < n && s[i]; i++) {
        unsigned char c = (unsigned char)s[i];
        int kept = lines && (c == '\n' || c == '\t');
        buf[i] = (c < 0x20 || c == 0x7f) && !kept ? '?' : (char)c;
    }
    if (n) buf[i] = '\0';
    return buf;
}
