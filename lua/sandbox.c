#include "sandbox.h"

#include <ctype.h>
#include <errno.h>
#include <lauxlib.h>
#include <lualib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

static void count_hook(lua_State *L, lua_Debug *ar);

struct budget {
    size_t used, limit;
    long instructions, executed;
    double seconds;  /* wall-time limit of one outermost call; 0: none */
    double deadline; /* CLOCK_MONOTONIC time the current outermost call must end by */
    int depth;       /* nested sandbox_pcall calls: the budget is the outermost call's */
    int fixed;       /* limits droptest set itself: no option raises them */
    int paused;      /* nested sandbox_pause calls */
    int pause_timed; /* the outermost pause fell in a timed call: its time is given back */
    double pause_t0; /* CLOCK_MONOTONIC time it began */
    char first[512]; /* the limit error of this outermost call, where it was first raised */
    volatile sig_atomic_t interrupted;
};

static double monotonic(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define HOOK_EVERY 1000

static void *limited_alloc(void *ud, void *ptr, size_t osize, size_t nsize)
{
    struct budget *b = ud;
    size_t old = ptr ? osize : 0;
    if (nsize == 0) {
        free(ptr);
        b->used -= old;
        return NULL;
    }
    if (nsize > old && b->used - old + nsize > b->limit)
        return NULL; /* Lua raises "not enough memory" */
    void *p = realloc(ptr, nsize);
    if (p) b->used = b->used - old + nsize;
    return p;
}

static struct budget *budget_of(lua_State *L)
{
    void *ud = NULL;
    lua_getallocf(L, &ud);
    return ud;
}

/* What a limit's message says to do: the option that raises it, or that none does (a gear or
 * rig file read on its own has droptest's fixed limits). */
static const char *raise_hint(const struct budget *b, const char *option_hint)
{
    return b->fixed ? "a file read on its own gets no more" : option_hint;
}

/* Raises a limit error at the script's current line. */
static void limit_error(lua_State *L, lua_Debug *ar, const char *what)
{
    struct budget *b = budget_of(L);
    lua_sethook(L, count_hook, LUA_MASKCOUNT, 1); /* re-armed: pcall cannot swallow it */
    /* raised again as it was first: the file and line where the limit was hit (a gear file's
     * loop), not the library's line that the re-armed hook meets next */
    if (!b->first[0]) {
        /* the running Lua line: the hook's own, or the nearest caller's when a C function (a
         * string.find that backtracks) was running */
        lua_Debug d;
        int line = 0;
        if (ar && lua_getinfo(L, "Sl", ar) && ar->currentline > 0) {
            d = *ar;
            line = 1;
        }
        for (int level = 0; !line && lua_getstack(L, level, &d); level++)
            line = lua_getinfo(L, "Sl", &d) && d.currentline > 0;
        if (line)
            snprintf(b->first, sizeof b->first, "%s:%d: %s", d.short_src, d.currentline, what);
        else
            snprintf(b->first, sizeof b->first, "%s", what);
    }
    lua_pushstring(L, b->first);
    lua_error(L);
}

/* The count hook of Redis' script_lua.c: past the limit it raises, and re-arms itself to fire
 * at every instruction, so that a pcall in the script cannot swallow the limit. */
static void count_hook(lua_State *L, lua_Debug *ar)
{
    struct budget *b = budget_of(L);
    char what[160];
    b->executed += HOOK_EVERY;
    if (b->interrupted) limit_error(L, ar, "interrupted");
    /* the time limit is a script call's; the host's own work between calls has none. First:
     * when the watchdog asks, the hook runs at every instruction and counts each as many */
    if (b->seconds > 0 && b->depth > 0 && monotonic() > b->deadline) {
        snprintf(what, sizeof what, "time limit of %g s exceeded (%s)", b->seconds,
                 raise_hint(b, "raise it with --max-seconds"));
        limit_error(L, ar, what);
    }
    if (b->instructions > 0 && b->executed > b->instructions) {
        snprintf(what, sizeof what, "instruction limit of %ld exceeded (%s)", b->instructions,
                 raise_hint(b, "raise it with --max-instructions"));
        limit_error(L, ar, what);
    }
}

/* ---- the watchdog ------------------------------------------------------------------------
 * One POSIX timer (CLOCK_MONOTONIC, SIGALRM) for the process, armed for the outermost bounded
 * piece of work: a script call (sandbox_pcall), a calibration or a design. At the limit it asks
 * the count hook to stop the script (a hook at every instruction, as a SIGINT does); when the
 * work is still going SANDBOX_GRACE seconds later (a long C call: a backtracking pattern, a
 * slow model run), it writes its message and ends the process with _exit: what the
 * store committed stays, an open transaction is rolled back when the store is next opened. */
static timer_t watch_timer;
static int watch_ready;                    /* the timer and the handler are installed */
static int watch_depth;                    /* nested arms: only the outermost counts */
static volatile sig_atomic_t watch_stage;  /* 0 idle, 1 before the limit, 2 in the grace, 3 in
                                            * a bounded wait (sandbox_pause) */
static lua_State *volatile watch_L;        /* whose hook to ask, or NULL */
static volatile sig_atomic_t watch_signal; /* hurried by this signal, or 0 */
static char watch_msg[1024], watch_sigmsg[768], watch_waitmsg[1024];
static char watch_note[512]; /* what the user may do next (sandbox_watchdog_note), or "" */
static size_t watch_len, watch_siglen, watch_waitlen;
static double watch_grace_s; /* the grace of the work watched */
static double watch_left;    /* s the script call had left when a wait paused it */

static void watch_set(double seconds)
{
    struct itimerspec it;
    memset(&it, 0, sizeof it);
    if (seconds > 0) {
        it.it_value.tv_sec = (time_t)seconds;
        it.it_value.tv_nsec = (long)((seconds - (double)it.it_value.tv_sec) * 1e9);
        if (it.it_value.tv_sec == 0 && it.it_value.tv_nsec == 0) it.it_value.tv_nsec = 1;
    }
    timer_settime(watch_timer, 0, &it, NULL); /* async-signal-safe */
}

/* The limit reached: the hook is asked, and the grace begins. Async-signal-safe. */
static void watch_grace(void)
{
    watch_stage = 2;
    if (watch_L) lua_sethook(watch_L, count_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
    watch_set(watch_grace_s);
}

static struct sigaction watch_prior; /* SIGALRM's handler before the watchdog's */

static void on_alarm(int sig, siginfo_t *info, void *context)
{
    /* the watchdog's own timer only: a SIGALRM from kill(1), or a fuzzer's timeout alarm, is
     * not the limit (a handler that was there before, the fuzzer's, gets its own) */
    if (!info || info->si_code != SI_TIMER) {
        if (watch_prior.sa_flags & SA_SIGINFO) {
            if (watch_prior.sa_sigaction) watch_prior.sa_sigaction(sig, info, context);
        } else if (watch_prior.sa_handler != SIG_DFL && watch_prior.sa_handler != SIG_IGN) {
            watch_prior.sa_handler(sig);
        }
        return;
    }
    int saved = errno;
    if (watch_stage == 1) {
        watch_grace();
    } else if (watch_stage == 3) { /* a wait past its own bound and the grace */
        ssize_t n = write(STDERR_FILENO, watch_waitmsg, watch_waitlen);
        (void)n;
        _exit(SANDBOX_EXIT_WATCHDOG);
    } else if (watch_stage == 2) {
        int by_signal = watch_signal != 0;
        ssize_t n = by_signal ? write(STDERR_FILENO, watch_sigmsg, watch_siglen)
                              : write(STDERR_FILENO, watch_msg, watch_len);
        (void)n;
        _exit(by_signal ? 128 + watch_signal : SANDBOX_EXIT_WATCHDOG);
    }
    errno = saved;
}

static int watch_install(void)
{
    if (watch_ready) return 0;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = on_alarm;
    sa.sa_flags = SA_RESTART | SA_SIGINFO;
    sigemptyset(&sa.sa_mask);
    struct sigevent ev;
    memset(&ev, 0, sizeof ev);
    ev.sigev_notify = SIGEV_SIGNAL;
    ev.sigev_signo = SIGALRM;
    if (sigaction(SIGALRM, &sa, &watch_prior) || timer_create(CLOCK_MONOTONIC, &ev, &watch_timer))
        return -1;
    watch_ready = 1;
    return 0;
}

void sandbox_watchdog_note(const char *note)
{
    snprintf(watch_note, sizeof watch_note, "%s", note ? note : "");
}

/* The length snprintf left in a buffer of size bytes, given what it returned. */
static size_t written(int n, size_t size)
{
    return n < 0 ? 0 : (size_t)n >= size ? size - 1 : (size_t)n;
}

/* What the watchdog's messages start with: on a terminal, the progress line erased. */
static const char *erase_line(void)
{
    return isatty(STDERR_FILENO) ? "\r\033[K" : "";
}

void sandbox_watchdog_arm(lua_State *L, double seconds, double grace, const char *what)
{
    if (watch_depth++ > 0 || !(seconds > 0) || watch_install()) return;
    const char *erase = erase_line();
    int n = snprintf(watch_msg, sizeof watch_msg,
                     "%sdroptest: %s went on %g s past its time limit of %g s, in work that "
                     "cannot be stopped there; the watchdog ends droptest (exit %d)%s%s\n",
                     erase, what, grace, seconds, SANDBOX_EXIT_WATCHDOG, *watch_note ? "; " : "",
                     watch_note);
    watch_len = written(n, sizeof watch_msg);
    n = snprintf(watch_sigmsg, sizeof watch_sigmsg,
                 "%sdroptest: interrupted, and %s did not stop within %g s; ending droptest "
                 "now%s%s\n",
                 erase, what, grace, *watch_note ? "; " : "", watch_note);
    watch_siglen = written(n, sizeof watch_sigmsg);
    watch_signal = 0;
    watch_grace_s = grace;
    watch_L = L;
    watch_stage = 1;
    watch_set(seconds);
}

void sandbox_watchdog_disarm(void)
{
    if (watch_depth == 0 || --watch_depth > 0 || !watch_ready) return;
    watch_stage = 0;
    watch_set(0);
    watch_L = NULL;
}

void sandbox_watchdog_hurry(int sig)
{
    /* a script call only: the host's own work (a calibration) stops at its own checks */
    if (watch_stage == 0 || !watch_L) return;
    watch_signal = sig;
    if (watch_stage == 1 || watch_stage == 3) watch_grace();
}

/* SIGALRM held back, the mask before it in *old (sigprocmask(SIG_SETMASK, old) lets it
 * through again): the stage and the timer change together. */
static void watch_hold(sigset_t *old)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGALRM);
    sigprocmask(SIG_BLOCK, &set, old);
}

/* The watchdog of L's script call set aside for a wait of `bound` s: it ends the process when
 * the wait goes on past bound and the grace, with a message naming what. */
static void watch_pause(lua_State *L, double bound, const char *what)
{
    if (!watch_ready) return;
    sigset_t old;
    watch_hold(&old);
    struct itimerspec cur;
    if (watch_stage == 1 && watch_L == L && timer_gettime(watch_timer, &cur) == 0 &&
        (cur.it_value.tv_sec || cur.it_value.tv_nsec)) { /* else the limit's signal is due */
        watch_left = (double)cur.it_value.tv_sec + 1e-9 * (double)cur.it_value.tv_nsec;
        bound = bound < 1e9 ? bound : 1e9;
        int n = snprintf(watch_waitmsg, sizeof watch_waitmsg,
                         "%sdroptest: %s went on %g s past its own timeout of %g s, waiting "
                         "on a driver that does not stop there; the watchdog ends droptest "
                         "(exit %d)%s%s\n",
                         erase_line(), what, SANDBOX_GRACE, bound, SANDBOX_EXIT_WATCHDOG,
                         *watch_note ? "; " : "", watch_note);
        watch_waitlen = written(n, sizeof watch_waitmsg);
        watch_stage = 3;
        watch_set(bound + SANDBOX_GRACE);
    }
    sigprocmask(SIG_SETMASK, &old, NULL);
}

/* The script call's watchdog back, with the time it had left (unless a signal hurried it). */
static void watch_resume(void)
{
    if (!watch_ready) return;
    sigset_t old;
    watch_hold(&old);
    if (watch_stage == 3) {
        watch_stage = 1;
        watch_set(watch_left);
    }
    sigprocmask(SIG_SETMASK, &old, NULL);
}

void sandbox_pause(lua_State *L, double bound, const char *what)
{
    struct budget *b = budget_of(L);
    if (b->paused++ > 0) return;
    b->pause_timed = b->depth > 0 && b->seconds > 0;
    if (!b->pause_timed) return;
    b->pause_t0 = monotonic();
    watch_pause(L, bound, what);
}

void sandbox_resume(lua_State *L)
{
    struct budget *b = budget_of(L);
    if (b->paused == 0 || --b->paused > 0 || !b->pause_timed) return;
    b->deadline += monotonic() - b->pause_t0; /* the wait is not the script's time */
    b->pause_timed = 0;
    watch_resume();
}

int sandbox_charge(lua_State *L, size_t bytes, int force)
{
    struct budget *b = budget_of(L);
    if (!force && (b->used > b->limit || bytes > b->limit - b->used)) {
        lua_gc(L, LUA_GCCOLLECT); /* results nobody holds give their memory back first */
        if (b->used > b->limit || bytes > b->limit - b->used) return -1;
    }
    b->used += bytes;
    if (bytes >= 1024)
        lua_gc(L, LUA_GCSTEP, (int)(bytes / 1024 > 1 << 20 ? 1 << 20 : bytes / 1024));
    return 0;
}

void sandbox_uncharge(lua_State *L, size_t bytes)
{
    struct budget *b = budget_of(L);
    b->used -= bytes < b->used ? bytes : b->used;
}

size_t sandbox_memory_limit(lua_State *L)
{
    return budget_of(L)->limit;
}

double sandbox_seconds(lua_State *L)
{
    return budget_of(L)->seconds;
}

static int unknown_global(lua_State *L)
{
    const char *name = lua_tostring(L, 2);
    return luaL_error(L, "unknown global '%s'", name ? name : "?");
}

/* The allow-list: the base functions a script sees, and the libraries it gets a copy of. */
static const char *const allowed_globals[] = {
    "assert",   "error",  "ipairs",       "next",         "pairs",
    "pcall",    "print",  "rawequal",     "rawget",       "rawlen",
    "rawset",   "select", "setmetatable", "getmetatable", "tonumber",
    "tostring", "type",   "xpcall",       "_VERSION",     NULL};

static const struct {
    const char *name;
    lua_CFunction open;
} allowed_libs[] = {{LUA_MATHLIBNAME, luaopen_math},
                    {LUA_STRLIBNAME, luaopen_string},
                    {LUA_TABLIBNAME, luaopen_table},
                    {LUA_UTF8LIBNAME, luaopen_utf8},
                    {NULL, NULL}};

/* print as the base library's (its arguments through tostring, tabs between, a newline), but to
 * stderr: stdout is what the user asked for (a report, JSON, CSV), stderr the talk around it. */
static int sandbox_print(lua_State *L)
{
    int n = lua_gettop(L);
    for (int i = 1; i <= n; i++) {
        size_t len;
        const char *s = luaL_tolstring(L, i, &len);
        if (i > 1) fputc('\t', stderr);
        fwrite(s, 1, len, stderr);
        lua_pop(L, 1);
    }
    fputc('\n', stderr);
    return 0;
}

/* setmetatable as the base library's, except that a metatable with a __gc field is refused:
 * Lua runs no hook inside a finaliser, so that one that loops could never be stopped. Lua
 * marks a table for finalisation only when its metatable has __gc as setmetatable sets it
 * (a __gc added later is never called), and a script makes no userdata: with this, a
 * script's code never runs as a finaliser. */
static int sandbox_setmetatable(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    int t = lua_type(L, 2);
    luaL_argexpected(L, t == LUA_TNIL || t == LUA_TTABLE, 2, "nil or table");
    if (t == LUA_TTABLE) {
        lua_pushliteral(L, "__gc");
        if (lua_rawget(L, 2) != LUA_TNIL)
            return luaL_error(L, "setmetatable: a metatable with __gc (finalisers are not allowed "
                                 "in the sandbox: nothing could stop one that loops)");
        lua_pop(L, 1);
    }
    if (luaL_getmetafield(L, 1, "__metatable") != LUA_TNIL)
        return luaL_error(L, "cannot change a protected metatable");
    lua_settop(L, 2);
    lua_setmetatable(L, 1);
    return 1;
}

/* "memory limit of N MiB exceeded (...)", with where (a script's "file:line: ") before it. */
static const char *memory_message(const struct budget *b, const char *where)
{
    static char msg[256];
    snprintf(msg, sizeof msg, "%smemory limit of %.0f MiB exceeded (%s)", where ? where : "",
             (double)b->limit / 1048576.0, raise_hint(b, "raise it with --max-memory"));
    return msg;
}

/* pcall and xpcall as the base library's, except that a memory error is not caught: it goes
 * on up as the memory limit, so that no pcall in a script swallows --max-memory (the count
 * hook does the same for the instruction and time limits). No coroutine library: nothing
 * yields across them. */
static int pass_memory_error(lua_State *L, int status)
{
    if (status != LUA_ERRMEM) return 0;
    luaL_where(L, 1);
    lua_pushstring(L, memory_message(budget_of(L), lua_tostring(L, -1)));
    return lua_error(L); /* a new message needs memory: if it fails, ERRMEM goes on anyway */
}

static int sandbox_pcall_fn(lua_State *L)
{
    luaL_checkany(L, 1);
    int status = lua_pcall(L, lua_gettop(L) - 1, LUA_MULTRET, 0);
    pass_memory_error(L, status);
    lua_pushboolean(L, status == LUA_OK);
    lua_insert(L, 1);
    return status == LUA_OK ? lua_gettop(L) : 2;
}

/* xpcall's message handler around the script's (its upvalue): a limit error goes on as it
 * is, without the script's handler. Lua raises a limit inside the count hook, where it runs
 * no hook, and calls the handler there: a handler that looped would be stopped by nothing. */
static int xpcall_handler(lua_State *L)
{
    struct budget *b = budget_of(L);
    if (b->first[0] || b->interrupted) return 1;
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 1);
    lua_call(L, lua_gettop(L) - 1, 1);
    return 1;
}

static int sandbox_xpcall_fn(lua_State *L)
{
    int n = lua_gettop(L);
    luaL_checktype(L, 2, LUA_TFUNCTION);
    lua_pushvalue(L, 1); /* the function, above the handler */
    lua_pushvalue(L, 2);
    lua_pushcclosure(L, xpcall_handler, 1);
    lua_replace(L, 1); /* the handler first */
    lua_replace(L, 2);
    int status = lua_pcall(L, n - 2, LUA_MULTRET, 1);
    pass_memory_error(L, status);
    lua_pushboolean(L, status == LUA_OK);
    lua_replace(L, 1); /* the handler's slot */
    return status == LUA_OK ? lua_gettop(L) : 2;
}

/* The registry key of the sandbox's own table: the allowed globals and libraries, which only
 * the host reaches; every environment gets copies. */
static const char allowed_key = 'a';

/* Opens the libraries as Redis' script_lua.c does (lua_pushcfunction and lua_call, never
 * luaL_requiref): nothing lands in the registry's _LOADED, where `require` would hand the real
 * tables out. What a script may use goes into the sandbox's own table; the real global table
 * is emptied, and string.dump is removed from the string library itself, which the string
 * metatable's __index is. */
static int open_allowed(lua_State *L)
{
    lua_newtable(L); /* the sandbox's own table */
    int own = lua_gettop(L);
    lua_pushcfunction(L, luaopen_base);
    lua_call(L, 0, 1); /* the real global table, filled */
    int g = lua_gettop(L);
    for (const char *const *name = allowed_globals; *name; name++) {
        lua_getfield(L, g, *name);
        lua_setfield(L, own, *name);
    }
    /* nothing stays in the real globals: dofile, load, loadfile, collectgarbage, _G */
    lua_pushnil(L);
    while (lua_next(L, g)) {
        lua_pop(L, 1);
        lua_pushvalue(L, -1);
        lua_pushnil(L);
        lua_rawset(L, g);
    }
    lua_pop(L, 1);
    lua_pushcfunction(L, sandbox_setmetatable);
    lua_setfield(L, own, "setmetatable");
    lua_pushcfunction(L, sandbox_print);
    lua_setfield(L, own, "print");
    lua_pushcfunction(L, sandbox_pcall_fn);
    lua_setfield(L, own, "pcall");
    lua_pushcfunction(L, sandbox_xpcall_fn);
    lua_setfield(L, own, "xpcall");
    for (int i = 0; allowed_libs[i].name; i++) {
        lua_pushcfunction(L, allowed_libs[i].open);
        lua_call(L, 0, 1);
        if (strcmp(allowed_libs[i].name, LUA_STRLIBNAME) == 0) {
            lua_pushnil(L);
            lua_setfield(L, -2, "dump"); /* not through ("").dump either */
        }
        lua_setfield(L, own, allowed_libs[i].name);
    }
    /* The string metatable hidden: getmetatable("") is false, so that nobody reaches the
     * shared string library through it. */
    lua_pushliteral(L, "");
    if (lua_getmetatable(L, -1)) {
        lua_pushboolean(L, 0);
        lua_setfield(L, -2, "__metatable");
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &allowed_key);
    return 0;
}

lua_State *sandbox_new(const struct sandbox_limits *limits, char *err, size_t errlen)
{
    struct budget *b = calloc(1, sizeof *b);
    if (!b) {
        snprintf(err, errlen, "out of memory for the Lua state");
        return NULL;
    }
    b->limit = limits->memory;
    b->instructions = limits->instructions;
    b->seconds = limits->seconds;
    b->fixed = limits->fixed;
    lua_State *L = lua_newstate(limited_alloc, b);
    if (!L) {
        free(b);
        snprintf(err, errlen, "cannot create a Lua state within %zu bytes", limits->memory);
        return NULL;
    }
    lua_pushcfunction(L, open_allowed);
    if (lua_pcall(L, 0, 0, 0) != LUA_OK) {
        snprintf(err, errlen, "cannot open the Lua libraries within %zu bytes: %s", limits->memory,
                 lua_tostring(L, -1) ? lua_tostring(L, -1) : "error");
        lua_close(L);
        free(b);
        return NULL;
    }
    lua_sethook(L, count_hook, LUA_MASKCOUNT, HOOK_EVERY);
    return L;
}

/* A copy of the sandbox's library `name`, so that a chunk that changes one changes only its
 * own; pushed. */
static void copy_table(lua_State *L, int own, const char *name)
{
    lua_getfield(L, own, name);
    lua_newtable(L);
    lua_pushnil(L);
    while (lua_next(L, -3)) {
        lua_pushvalue(L, -2);
        lua_insert(L, -2);
        lua_rawset(L, -4);
    }
    lua_remove(L, -2);
}

void sandbox_push_env(lua_State *L)
{
    lua_rawgetp(L, LUA_REGISTRYINDEX, &allowed_key);
    int own = lua_gettop(L);
    lua_newtable(L);
    for (const char *const *g = allowed_globals; *g; g++) {
        lua_getfield(L, own, *g);
        lua_setfield(L, -2, *g);
    }
    for (int i = 0; allowed_libs[i].name; i++) {
        copy_table(L, own, allowed_libs[i].name);
        lua_setfield(L, -2, allowed_libs[i].name);
    }
    lua_pushvalue(L, -1);
    lua_setfield(L, -2, "_G");
    lua_newtable(L);
    lua_pushcfunction(L, unknown_global);
    lua_setfield(L, -2, "__index");
    lua_setmetatable(L, -2);
    lua_remove(L, own);
}

/* msg with its position moved to the user's line: a message raised inside the host's own
 * chunks (embedded, their names start with '=': "droptest:163: ...") names instead the first
 * line of a file ('@') on the stack outside them, the script's line that called the library
 * wrongly. Other messages stay as they are. Returns the message (pushed when moved). */
static const char *user_position(lua_State *L, const char *msg)
{
    lua_Debug ar;
    size_t host = 0; /* the length of the host chunk's name msg starts with */
    for (int level = 1; lua_getstack(L, level, &ar); level++) {
        if (!lua_getinfo(L, "Sl", &ar)) break;
        size_t n = strlen(ar.short_src);
        if (ar.source[0] == '=' && !host && strncmp(msg, ar.short_src, n) == 0 && msg[n] == ':' &&
            isdigit((unsigned char)msg[n + 1]))
            host = n;
        else if (ar.source[0] == '@' && host && ar.currentline > 0) {
            const char *rest = strchr(msg + host + 1, ':');
            return lua_pushfstring(L, "%s:%d:%s", ar.short_src, ar.currentline, rest + 1);
        }
    }
    return msg;
}

/* The message handler of lua.c: the error message with a traceback, its position the user's
 * line (user_position). */
static int msghandler(lua_State *L)
{
    const char *msg = lua_tostring(L, 1);
    if (!msg) {
        if (luaL_callmeta(L, 1, "__tostring") && lua_type(L, -1) == LUA_TSTRING) return 1;
        msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    }
    luaL_traceback(L, L, user_position(L, msg), 1);
    return 1;
}

int sandbox_pcall(lua_State *L, int nargs, int nresults, char *err, size_t errlen)
{
    struct budget *b = budget_of(L);
    if (b->depth++ == 0) { /* an outermost call: a fresh budget */
        b->executed = 0;
        b->first[0] = '\0';
        b->deadline = monotonic() + b->seconds;
        lua_sethook(L, count_hook, LUA_MASKCOUNT, HOOK_EVERY);
    }
    sandbox_watchdog_arm(L, b->seconds, SANDBOX_GRACE, "a script call");
    int base = lua_gettop(L) - nargs;
    lua_pushcfunction(L, msghandler);
    lua_insert(L, base);
    int rc = lua_pcall(L, nargs, nresults, base);
    lua_remove(L, base);
    sandbox_watchdog_disarm();
    b->depth--;
    if (rc != LUA_OK) {
        const char *msg = lua_tostring(L, -1) ? lua_tostring(L, -1) : "error";
        if (rc == LUA_ERRMEM)
            snprintf(err, errlen, "%s", memory_message(b, NULL));
        else
            snprintf(err, errlen, "%s", msg);
        lua_pop(L, 1);
        return -1;
    }
    return 0;
}

int sandbox_call(lua_State *L, lua_CFunction fn, void *ud, char *err, size_t errlen)
{
    lua_pushcfunction(L, fn);
    lua_pushlightuserdata(L, ud);
    lua_rotate(L, -3, -1); /* fn, ud, value */
    return sandbox_pcall(L, 2, 0, err, errlen);
}

int sandbox_protect(lua_State *L, lua_CFunction fn, void *ud, char *err, size_t errlen)
{
    struct budget *b = budget_of(L);
    if (b->depth == 0) b->first[0] = '\0'; /* a limit error of its own, if any */
    int base = lua_gettop(L);
    lua_pushcfunction(L, msghandler);
    lua_pushcfunction(L, fn);
    lua_pushlightuserdata(L, ud);
    int rc = lua_pcall(L, 1, 0, base + 1);
    if (rc != LUA_OK) {
        snprintf(err, errlen, "%s", lua_tostring(L, -1) ? lua_tostring(L, -1) : "error");
    }
    lua_settop(L, base);
    return rc == LUA_OK ? 0 : -1;
}

void sandbox_interrupt(lua_State *L)
{
    struct budget *b = budget_of(L);
    b->interrupted = 1; /* the next hook raises, and keeps raising */
    lua_sethook(L, count_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
}

int sandbox_dofile(lua_State *L, const char *path, char *err, size_t errlen)
{
    /* Mode "t": text only, never precompiled bytecode. */
    char msg[2048];
    if (luaL_loadfilex(L, path, "t") != LUA_OK) {
        snprintf(msg, sizeof msg, "%s", lua_tostring(L, -1));
        lua_pop(L, 1);
    } else {
        sandbox_push_env(L);
        lua_setupvalue(L, -2, 1); /* the chunk's _ENV */
        if (sandbox_pcall(L, 0, 1, msg, sizeof msg) == 0) return 0;
    }
    /* Lua's own messages start with "file:line:"; the others (memory, bytecode, an error
     * object that is not a string, whose traceback alone names the file) get it here. */
    size_t first = strcspn(msg, "\n"), plen = strlen(path);
    const char *at = strstr(msg, path);
    if (at && (size_t)(at - msg) + plen <= first)
        snprintf(err, errlen, "%s", msg);
    else
        snprintf(err, errlen, "%s: %s", path, msg);
    return -1;
}

void sandbox_close(lua_State *L)
{
    if (!L) return;
    struct budget *b = budget_of(L);
    lua_close(L);
    free(b);
}
