/* fields: reading a parameter table (a gear file's, a rig file's) from Lua, field by field,
 * with messages that name the file, the field's full name, its unit and what was expected. */
#ifndef DROPTEST_FIELDS_H
#define DROPTEST_FIELDS_H

#include <stddef.h>

#include <lua.h>

#include "fieldtab.h"
#include "table.h"

/* What every reader needs to say where a value came from. */
struct fields {
    lua_State *L;
    const char *source;
    char *err;
    size_t errlen;
};

/* Writes "source: message" into err and returns -1. */
int fields_fail(struct fields *rd, const char *fmt, ...);

/* path.key into out (key alone at the top level). */
void fields_join(char *out, size_t n, const char *path, const char *key);

/* Refuses keys of the table at idx that are not in known (NULL-terminated): a typo must not
 * pass silently. Returns 0 or -1. */
int fields_check_keys(struct fields *rd, int idx, const char *path, const char *const *known);

#define FIELDS_FAILED (-2)

/* Pushes field key of the table at idx (path names it), read under a protected call: a
 * metamethod's error (or a limit) fails with the file, the field and the reason. Returns the
 * value's Lua type, or FIELDS_FAILED with the message in rd->err and nothing pushed. */
int fields_get(struct fields *rd, int idx, const char *path, const char *key);

/* A number field into *out; required, or dflt when absent. Returns 0 or -1. */
int fields_number(struct fields *rd, int idx, const char *path, const char *key, const char *unit,
                  int required, double dflt, double *out);

/* A whole-number field (a count) into *out; required, or dflt when absent. It must be whole
 * and within +-1e6 before it is converted to an int (the caller checks the range it needs).
 * Returns 0 or -1. */
int fields_whole(struct fields *rd, int idx, const char *path, const char *key, const char *unit,
                 int required, int dflt, int *out);

/* A sub-table field, pushed on success. Returns 1 pushed, 0 absent (nothing pushed), -1 bad. */
int fields_subtable(struct fields *rd, int idx, const char *path, const char *key, int required);

/* The table of {x, y} points at the top of the stack into t. Returns 0 or -1. */
int fields_points(struct fields *rd, const char *full, const char *xname, const char *yname,
                  enum table_extrapolation ex, struct table *t);

/* A required field that is a table of points. Returns 0 or -1. */
int fields_points_field(struct fields *rd, int idx, const char *path, const char *key,
                        const char *xname, const char *yname, enum table_extrapolation ex,
                        struct table *t);

/* The table's `name` field into out, or the source's file name when it has none. Returns 0 or
 * -1. */
int fields_name(struct fields *rd, int idx, char *out, size_t n);

/* Every field of tab from the table at idx into obj: the defaults first, then each group's
 * keys checked and its fields read, as the table describes them. Returns 0 or -1; what obj
 * owns then (a curve read) is the caller's to free. */
int fields_read(struct fields *rd, int idx, const struct fieldtab *tab, void *obj);

/* Runs the Lua file at path in a fresh sandbox and converts the table it returns with
 * from_table(L, idx, path, out, err, errlen). Returns what from_table returns, or -1 with the
 * Lua error (file and line) in err. */
int fields_load(const char *path,
                int (*from_table)(lua_State *L, int idx, const char *source, void *out, char *err,
                                  size_t errlen),
                void *out, char *err, size_t errlen);

/* s for a terminal, into buf (n bytes, cut to fit): every control character (below 0x20,
 * and 0x7f) as '?', but newlines and tabs when lines is set (a message with its traceback),
 * so that an escape sequence in a script's name or message cannot clear the screen or
 * retitle the window. buf may be s itself; s NULL is "". Returns buf. */
char *fields_term(char *buf, size_t n, const char *s, int lines);

#endif
