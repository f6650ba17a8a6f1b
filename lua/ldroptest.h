/* ldroptest: the droptest.core Lua module, the C half of the campaign library: gears and
 * results as userdata, conditions read from Lua tables, and the bridge that lets a Lua lift
 * law run inside the solver without a longjmp through it. */
#ifndef DROPTEST_LDROPTEST_H
#define DROPTEST_LDROPTEST_H

#include <lua.h>

#include "drop.h"
#include "rig.h"

#define LDROPTEST_GEAR   "droptest.Gear"
#define LDROPTEST_RIG    "droptest.Rig"
#define LDROPTEST_RESULT "droptest.Result"
#define LDROPTEST_PLAN   "droptest.plan"

/* A gear userdata: created empty, then loaded; its uservalue is the gear's source table. */
struct lgear {
    int loaded;
    struct gear g;
    char origin[1024];
    char hash[65];        /* SHA-256 of its canonical JSON, as the store keys it */
    unsigned long serial; /* its place among the gears and rigs loaded (ldroptest_serial) */
};

/* A rig userdata, as a gear's: created empty, then loaded; its uservalue is the rig's source
 * table. */
struct lrig {
    int loaded;
    struct rig r;
    char origin[1024];
    char hash[65];
    unsigned long serial;
};

/* The rig in field "rig" of the table at idx, or NULL when there is none (raises on a value
 * that is not a loaded rig). */
struct lrig *ldroptest_field_rig(lua_State *L, int idx);

/* A result userdata: created empty, then given a run's result (which it then owns). Its
 * uservalue is a table: source, label, tag, run_id, condition. */
struct lresult {
    int loaded;
    struct drop_result r;
    size_t charged; /* bytes of its history counted against --max-memory (sandbox_charge) */
    int let_go;     /* its history freed by the host after the hooks; the figures stay */
};

/* The gear at idx, or a raised argument error. */
struct lgear *ldroptest_checkgear(lua_State *L, int idx);

/* A condition table (from droptest.condition) at idx: the condition as core takes it, and the
 * script's tag for it. */
struct lcondition {
    struct drop_condition c;
    char tag[64];
};

/* Pushes field k of the table at idx, read raw (no metamethod of the script's runs in the
 * host's reads of its plan), or nil when idx is not a table. Returns the value's type. */
int ldroptest_rawfield(lua_State *L, int idx, const char *k);

/* The path at argument arg, refused (luaL_argerror) when it holds a NUL character, which
 * C would read as a shorter path. */
const char *ldroptest_checkpath(lua_State *L, int arg);

/* A number or string field of the table at idx, read raw: dflt, or "" into out, when it is
 * not one; a string longer than n - 1 raises. */
double ldroptest_field_number(lua_State *L, int idx, const char *k, double dflt);
const char *ldroptest_field_string(lua_State *L, int idx, const char *k, char *out, size_t n);

/* Reads a condition table and checks it (drop_condition_check); returns 0, or -1 with the
 * reason in err. */
int ldroptest_condition(lua_State *L, int idx, struct lcondition *c, char *err, size_t errlen);

/* Pushes a result userdata owning *r (r is emptied), with its context. cond_idx is the
 * condition table's index, or 0. */
void ldroptest_push_result(lua_State *L, struct drop_result *r, const char *source,
                           const char *label, const char *tag, long long run_id, int cond_idx);

/* A lift law in Lua: the function in the registry at ref, called as f(t) -> N under
 * sandbox_pcall. Pass ldroptest_lift_law and a struct lift_bridge to drop_options. */
struct lift_bridge {
    lua_State *L;
    int ref;
};
double ldroptest_lift_law(void *user, double t, int *failed, char *message);

/* Fills drop options from a run or simulate table's rtol, duration, rate and lift (whose
 * function, when present, is put in the registry: free bridge->ref with luaL_unref). */
int ldroptest_options(lua_State *L, int idx, struct drop_options *o, struct lift_bridge *b,
                      char *err, size_t errlen);

/* Loads the embedded Lua half into package.loaded.droptest. Returns 0, or -1 with err. */
int ldroptest_load_library(lua_State *L, char *err, size_t errlen);

/* The `require` a campaign script's environment gets: droptest modules only. */
int ldroptest_require(lua_State *L);

/* Runs the model a table {gear, rig, condition, model, rtol, duration, rate, lift} asks for into
 * *r (which the caller frees; a failed run has r->failed set), with the condition read into
 * *c. Returns 0, or -1 with err for a table that does not describe a run (nothing to free). */
int ldroptest_run_table(lua_State *L, int idx, int keep_history, struct drop_result *r,
                        struct lcondition *c, enum drop_model *model, char *err, size_t errlen);

/* A run as a worker process takes it: the gear and rig as pointers, valid in a process forked
 * after they were loaded (serial: the later's serial), the rest by value. */
struct ldroptest_job {
    const struct gear *g;
    const struct rig *rig;
    enum drop_model model;
    struct drop_condition c;
    struct drop_options o;
    unsigned long serial;
};

/* Reads the run table at idx as ldroptest_run_table does, into *j for a run in another process.
 * Returns 1, or 0 when it must run here (a lift function in Lua, a table that does not describe
 * a run: ldroptest_run_table says why). */
int ldroptest_run_job(lua_State *L, int idx, int keep_history, struct ldroptest_job *j);

/* Whether a history that options o keep (rig: the rig model's channels) fits in what
 * --max-memory leaves. Returns 0, or -1 with err. */
int ldroptest_history_fits(lua_State *L, const struct drop_options *o, int rig, char *err,
                           size_t errlen);

/* The serial of the last gear or rig loaded (0: none yet). */
unsigned long ldroptest_serial(void);

/* Pushes a table of the metrics that are defined (key -> SI value). */
void ldroptest_push_metrics(lua_State *L, const struct metrics *m);

/* The result a Result userdata at idx holds, or NULL (not a result, or closed). */
struct drop_result *ldroptest_result(lua_State *L, int idx);

/* Frees a Result userdata's history now, after the hooks that were given it: its figures
 * (ok, message, metrics) stay readable for a script that kept it; its channels are gone. */
void ldroptest_close_result(lua_State *L, int idx);

#endif
