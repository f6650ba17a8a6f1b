/* sandbox: a Lua 5.4 state for files users write (gear and rig files, campaigns).
 *
 * An allow-list of libraries and globals (no os, io, package, load of bytecode), opened outside
 * package.loaded and copied into each environment; reading an unknown global is an error that
 * names it; no finaliser of a script's. Memory is capped by the allocator (and C memory the
 * host charges to it) and work by a count hook that, once the limit is hit, re-arms itself so
 * that pcall cannot swallow it; a watchdog timer ends the process when a long C call outlives
 * the time limit and its grace (docs/security.md). Every chunk runs under lua_pcall with a
 * message handler that adds a traceback. */
#ifndef DROPTEST_SANDBOX_H
#define DROPTEST_SANDBOX_H

#include <stddef.h>

#include <lua.h>

struct sandbox_limits {
    size_t memory;     /* bytes the state may hold */
    long instructions; /* VM instructions one outermost call may run; 0: no limit */
    double seconds;    /* wall time one outermost call may take; 0: no limit */
    int fixed;         /* droptest's own limits, which no option raises (the messages say so) */
};

/* A new sandboxed state, or NULL with the reason in err. Close it with sandbox_close. */
lua_State *sandbox_new(const struct sandbox_limits *limits, char *err, size_t errlen);

/* Pushes a fresh environment table holding only the allowed globals. */
void sandbox_push_env(lua_State *L);

/* Loads the text file at path (never bytecode) with a fresh environment and runs it, leaving
 * its first result on the stack. Returns 0, or -1 with "file:line: message" and a traceback in
 * err and nothing pushed. */
int sandbox_dofile(lua_State *L, const char *path, char *err, size_t errlen);

/* Calls the function below nargs arguments on the stack under lua_pcall with the traceback
 * handler, keeping nresults. Returns 0, or -1 with the message in err (nothing pushed). */
int sandbox_pcall(lua_State *L, int nargs, int nresults, char *err, size_t errlen);

/* Runs the C function fn(ud, v) (ud a light userdata, v the value on top of the stack, which
 * is popped) as sandbox_pcall runs a script call, within its limits: for the host's reads of
 * a script's values, whose metamethods are the script's code. Returns 0, or -1 with err. */
int sandbox_call(lua_State *L, lua_CFunction fn, void *ud, char *err, size_t errlen);

/* Runs the C function fn(ud) (ud pushed as a light userdata) under lua_pcall with the
 * traceback handler, outside any script budget: the host's own work, whose Lua calls into the
 * script (sandbox_pcall) each get a budget of their own. Returns 0, or -1 with err. */
int sandbox_protect(lua_State *L, lua_CFunction fn, void *ud, char *err, size_t errlen);

/* Makes the running (or next) chunk stop with a limit error at its next instruction: what a
 * SIGINT handler calls (it only sets a hook, as lua.c does). */
void sandbox_interrupt(lua_State *L);

/* The watchdog's grace, s, and the exit code with which it ends the process. */
#define SANDBOX_GRACE         2.0
#define SANDBOX_EXIT_WATCHDOG 124

/* What the watchdog's message adds when it ends the process: what the user may do next
 * ("droptest run FILE --resume continues the campaign"); NULL or "" for nothing. */
void sandbox_watchdog_note(const char *note);

/* Arms the process's watchdog for `seconds` of bounded work (what: "a script call", "a
 * calibration"), unless an outer arm already watches: past the limit it asks L's hook to stop
 * (L may be NULL: work that stops at checks of its own), `grace` s later it ends the process
 * with SANDBOX_EXIT_WATCHDOG. sandbox_pcall arms it for each outermost call with
 * SANDBOX_GRACE; pair every arm with a disarm. */
void sandbox_watchdog_arm(lua_State *L, double seconds, double grace, const char *what);
void sandbox_watchdog_disarm(void);

/* Sets aside L's time limit for a wait outside the script (a bench's driver call) that is
 * bounded by `bound` s of its own: the time until sandbox_resume is not counted against the
 * outermost call's --max-seconds, and its watchdog ends the process (SANDBOX_EXIT_WATCHDOG,
 * a message naming `what`) only when the wait goes on SANDBOX_GRACE s past bound. Outside a
 * timed script call it does nothing; pairs nest, the outermost counts. */
void sandbox_pause(lua_State *L, double bound, const char *what);
void sandbox_resume(lua_State *L);

/* From the handler of signal sig (SIGINT, SIGTERM): when the watchdog watches a script call,
 * its grace starts now, and past it the process ends with 128 + sig. */
void sandbox_watchdog_hurry(int sig);

/* Counts bytes of C memory that a Lua object holds (a result's time history) against the
 * state's memory limit, after a full collection when they do not fit at first, and steps the
 * collector by as much. Returns 0, or -1 when they do not fit (nothing counted); force counts
 * them whatever. Pair with sandbox_uncharge when the object lets the memory go. */
int sandbox_charge(lua_State *L, size_t bytes, int force);
void sandbox_uncharge(lua_State *L, size_t bytes);

/* The state's memory limit, bytes. */
size_t sandbox_memory_limit(lua_State *L);

/* The wall-time limit of one outermost call, s (0: none). */
double sandbox_seconds(lua_State *L);

/* Closes L and frees its allocator; L may be NULL. */
void sandbox_close(lua_State *L);

#endif
