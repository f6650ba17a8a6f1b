/* The sandbox (lua/sandbox.c): the memory limit (the allocator's, and C memory the host
 * charges), the instruction limit of one outermost call that no pcall swallows, an interrupt,
 * the allow-list, text chunks only, the watchdog's arm and disarm (seen through the hook
 * it asks for, never through time), and a bounded wait set aside from the time limit. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <lauxlib.h>

#include "sandbox.h"

static lua_State *open_box(size_t memory, long instructions, int fixed)
{
    struct sandbox_limits lim = {.memory = memory, .instructions = instructions, .fixed = fixed};
    char err[256];
    lua_State *L = sandbox_new(&lim, err, sizeof err);
    if (!L) fail_msg("%s", err);
    return L;
}

/* Writes src to a file named name in the build folder and runs it: sandbox_dofile's result
 * (its first value left on the stack when 0). */
static int run(lua_State *L, const char *name, const char *src, char *err, size_t errlen)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", DROPTEST_BINARY_DIR, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(src, f);
    fclose(f);
    err[0] = '\0';
    return sandbox_dofile(L, path, err, errlen);
}

static void expect_error(const char *err, const char *want)
{
    if (!strstr(err, want)) fail_msg("expected '%s' in:\n%s", want, err);
}

/* A chunk that asks for more than the state may hold fails with the memory limit, in MiB, and
 * what raises it; the state stays usable, and small work still fits. */
static void the_memory_limit_stops_a_chunk_and_says_how_to_raise_it(void **state)
{
    (void)state;
    char err[4096];
    lua_State *L = open_box(4 << 20, 0, 0);
    assert_true(sandbox_memory_limit(L) == 4u << 20);
    assert_int_equal(
        run(L, "sb_mem.lua", "local t = {}\nfor i = 1, 1e8 do t[i] = i end\n", err, sizeof err),
        -1);
    expect_error(err, "memory limit of 4 MiB exceeded (raise it with --max-memory)");
    /* a pcall does not catch it */
    assert_int_equal(run(L, "sb_mem_pcall.lua",
                         "local ok = pcall(function() return string.rep('x', 8 << 20) end)\n"
                         "return 'escaped'\n",
                         err, sizeof err),
                     -1);
    expect_error(err, "memory limit of 4 MiB exceeded");
    assert_int_equal(run(L, "sb_small.lua", "return #string.rep('x', 1000)\n", err, sizeof err), 0);
    assert_int_equal(lua_tointeger(L, -1), 1000);
    lua_pop(L, 1);
    sandbox_close(L);
    /* droptest's own limits: nothing raises them, and the message says so */
    L = open_box(4 << 20, 0, 1);
    assert_int_equal(
        run(L, "sb_mem.lua", "local t = {}\nfor i = 1, 1e8 do t[i] = i end\n", err, sizeof err),
        -1);
    expect_error(err, "memory limit of 4 MiB exceeded (a file read on its own gets no more)");
    sandbox_close(L);
}

/* Loads src as a text chunk with a fresh environment, pushed (the chunk is not run). */
static void load_chunk(lua_State *L, const char *src)
{
    if (luaL_loadbufferx(L, src, strlen(src), "=chunk", "t") != LUA_OK)
        fail_msg("%s", lua_tostring(L, -1));
    sandbox_push_env(L);
    assert_non_null(lua_setupvalue(L, -2, 1)); /* its _ENV */
}

/* C memory charged to the state counts against its limit: what does not fit is refused
 * (nothing counted), forced memory counts whatever, and Lua's own allocations then fail until
 * it is uncharged. */
static void charged_memory_counts_against_the_limit(void **state)
{
    (void)state;
    char err[4096];
    size_t limit = 4u << 20;
    const char *fill = "local t = {}\nfor i = 1, 1e5 do t[i] = i end\nreturn #t\n";
    lua_State *L = open_box(limit, 0, 0);
    assert_int_equal(sandbox_charge(L, limit, 0), -1); /* the libraries already hold some */
    assert_int_equal(sandbox_charge(L, 1 << 20, 0), 0);
    sandbox_uncharge(L, 1 << 20);
    load_chunk(L, fill);
    assert_int_equal(sandbox_charge(L, limit, 1), 0); /* forced */
    assert_int_equal(sandbox_charge(L, 1, 0), -1);    /* nothing left */
    assert_int_equal(sandbox_pcall(L, 0, 1, err, sizeof err), -1);
    expect_error(err, "memory limit of 4 MiB exceeded");
    sandbox_uncharge(L, limit);
    load_chunk(L, fill);
    if (sandbox_pcall(L, 0, 1, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(lua_tointeger(L, -1), 100000);
    lua_pop(L, 1);
    sandbox_close(L);
}

/* The instruction limit bounds one outermost call: a loop that runs past it stops at its line
 * with the limit and the option that raises it, a pcall in the script does not swallow it, and
 * the next call has a budget of its own (two calls of some 40% each both finish). */
static void the_instruction_limit_bounds_each_outermost_call(void **state)
{
    (void)state;
    char err[4096];
    lua_State *L = open_box(16 << 20, 1000000, 0);
    assert_int_equal(
        run(L, "sb_loop.lua", "local n = 0\nwhile true do n = n + 1 end\n", err, sizeof err), -1);
    expect_error(err, "sb_loop.lua:2: instruction limit of 1000000 exceeded (raise it with "
                      "--max-instructions)");
    assert_int_equal(run(L, "sb_loop_pcall.lua",
                         "for i = 1, 100 do pcall(function() while true do end end) end\n"
                         "return 'escaped'\n",
                         err, sizeof err),
                     -1);
    expect_error(err, "instruction limit of 1000000 exceeded");
    /* a numeric for loop with an addition: a few instructions an iteration, 1e5 of them well
     * within 1e6 each time */
    const char *part = "local n = 0\nfor i = 1, 1e5 do n = n + i end\nreturn n\n";
    for (int k = 0; k < 2; k++) {
        if (run(L, "sb_part.lua", part, err, sizeof err)) fail_msg("call %d: %s", k + 1, err);
        assert_int_equal(lua_tointeger(L, -1), 5000050000LL);
        lua_pop(L, 1);
    }
    sandbox_close(L);
}

/* An interrupt stops the next chunk at its first instructions, with "interrupted". */
static void an_interrupt_stops_the_next_chunk(void **state)
{
    (void)state;
    char err[4096];
    lua_State *L = open_box(16 << 20, 0, 0);
    sandbox_interrupt(L);
    assert_int_equal(
        run(L, "sb_int.lua", "local n = 0\nwhile true do n = n + 1 end\n", err, sizeof err), -1);
    expect_error(err, "sb_int.lua:");
    expect_error(err, ": interrupted");
    sandbox_close(L);
}

/* Only the allowed globals: a missing one is an error that names it, the libraries a script
 * gets are its own copies, and no precompiled chunk loads. */
static void only_the_allowed_globals_and_text_chunks(void **state)
{
    (void)state;
    char err[4096];
    lua_State *L = open_box(16 << 20, 0, 0);
    static const char *const refused[] = {"os",      "io",    "package",        "load",    "dofile",
                                          "require", "debug", "collectgarbage", "loadfile"};
    for (size_t i = 0; i < sizeof refused / sizeof refused[0]; i++) {
        char src[128], want[128];
        snprintf(src, sizeof src, "return %s\n", refused[i]);
        assert_int_equal(run(L, "sb_global.lua", src, err, sizeof err), -1);
        snprintf(want, sizeof want, "sb_global.lua:1: unknown global '%s'", refused[i]);
        expect_error(err, want);
    }
    /* a chunk's changes to its libraries stay its own */
    assert_int_equal(
        run(L, "sb_change.lua", "string.rep = nil\nmath.pi = 3\nreturn 1\n", err, sizeof err), 0);
    lua_pop(L, 1);
    assert_int_equal(run(L, "sb_after.lua", "return string.rep('ab', 2) .. math.floor(math.pi)\n",
                         err, sizeof err),
                     0);
    assert_string_equal(lua_tostring(L, -1), "abab3");
    lua_pop(L, 1);
    /* bytecode (the signature ESC "Lua") is refused: text chunks only */
    assert_int_equal(run(L, "sb_binary.lua", "\x1bLua\x54\x00", err, sizeof err), -1);
    expect_error(err, "attempt to load a binary chunk (mode is 't')");
    sandbox_close(L);
}

/* The watchdog arms for the outermost work only and asks L's hook (at every call, return and
 * instruction) when hurried while it watches; once disarmed it asks nothing. Seen through the
 * hook mask, with a limit far beyond the test's run, so that no timer ever fires. */
static void the_watchdog_watches_between_arm_and_disarm(void **state)
{
    (void)state;
    const int asked = LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT;
    lua_State *L = open_box(16 << 20, 0, 0);
    lua_sethook(L, NULL, 0, 0);
    /* armed and disarmed: a hurry after it asks nothing */
    sandbox_watchdog_arm(L, 3600.0, 3600.0, "a test");
    sandbox_watchdog_disarm();
    sandbox_watchdog_hurry(SIGINT);
    assert_int_equal(lua_gethookmask(L), 0);
    /* nested: the outer arm watches until its own disarm */
    sandbox_watchdog_arm(L, 3600.0, 3600.0, "a test");
    sandbox_watchdog_arm(NULL, 3600.0, 3600.0, "an inner arm"); /* an outer arm watches */
    sandbox_watchdog_disarm();                                  /* the inner one */
    sandbox_watchdog_hurry(SIGINT);
    assert_int_equal(lua_gethookmask(L), asked);
    sandbox_watchdog_disarm();
    lua_sethook(L, NULL, 0, 0);
    sandbox_watchdog_hurry(SIGINT); /* disarmed: nothing watches */
    assert_int_equal(lua_gethookmask(L), 0);
    sandbox_watchdog_disarm(); /* one too many: nothing */
    /* work that stops at its own checks (L NULL): a hurry asks no hook */
    sandbox_watchdog_arm(NULL, 3600.0, 3600.0, "a calibration");
    sandbox_watchdog_hurry(SIGINT);
    assert_int_equal(lua_gethookmask(L), 0);
    sandbox_watchdog_disarm();
    /* no limit: not armed at all */
    sandbox_watchdog_arm(L, 0.0, 3600.0, "unbounded work");
    sandbox_watchdog_hurry(SIGINT);
    assert_int_equal(lua_gethookmask(L), 0);
    sandbox_watchdog_disarm();
    sandbox_close(L);
}

/* waiter(seconds, paused, f): sleeps (set aside from the time limit when paused, as a bench's
 * driver call is), then calls the Lua function f. */
static int waiter(lua_State *L)
{
    double t = luaL_checknumber(L, 1);
    int paused = lua_toboolean(L, 2);
    if (paused) sandbox_pause(L, 10.0, "a test's wait");
    struct timespec ts = {(time_t)t, (long)((t - (double)(time_t)t) * 1e9)};
    while (nanosleep(&ts, &ts) == -1 && errno == EINTR) /* the watchdog's signal */
        ;
    if (paused) sandbox_resume(L);
    lua_pushvalue(L, 3);
    lua_call(L, 0, 0);
    return 0;
}

/* One outermost call of waiter under a time limit of 0.3 s; its error in err. */
static int wait_then(lua_State *L, double t, int paused, const char *src, char *err, size_t n)
{
    lua_pushcfunction(L, waiter);
    lua_pushnumber(L, t);
    lua_pushboolean(L, paused);
    assert_int_equal(luaL_loadstring(L, src), LUA_OK);
    err[0] = '\0';
    return sandbox_pcall(L, 3, 0, err, n);
}

/* A wait set aside (sandbox_pause .. sandbox_resume) is not the call's time: a call that waits
 * 0.6 s of a limit of 0.3 s and then works a little finishes, where the same wait not set
 * aside is stopped at the limit; and a loop after a wait is still stopped at it. */
static void a_bounded_wait_is_not_the_scripts_time(void **state)
{
    (void)state;
    char err[4096];
    struct sandbox_limits lim = {.memory = 16 << 20, .seconds = 0.3};
    lua_State *L = sandbox_new(&lim, err, sizeof err);
    if (!L) fail_msg("%s", err);
    const char *work = "local n = 0 for i = 1, 1e5 do n = n + i end";
    if (wait_then(L, 0.6, 1, work, err, sizeof err)) fail_msg("paused: %s", err);
    assert_int_equal(wait_then(L, 0.6, 0, work, err, sizeof err), -1);
    expect_error(err, "time limit of 0.3 s exceeded (raise it with --max-seconds)");
    assert_int_equal(wait_then(L, 0.1, 1, "while true do end", err, sizeof err), -1);
    expect_error(err, "time limit of 0.3 s exceeded");
    /* outside a call, and unpaired resumes: nothing */
    sandbox_pause(L, 10.0, "a test's wait");
    sandbox_resume(L);
    sandbox_resume(L);
    if (wait_then(L, 0.6, 1, work, err, sizeof err)) fail_msg("paused again: %s", err);
    sandbox_close(L);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_memory_limit_stops_a_chunk_and_says_how_to_raise_it),
        cmocka_unit_test(charged_memory_counts_against_the_limit),
        cmocka_unit_test(the_instruction_limit_bounds_each_outermost_call),
        cmocka_unit_test(an_interrupt_stops_the_next_chunk),
        cmocka_unit_test(only_the_allowed_globals_and_text_chunks),
        cmocka_unit_test(the_watchdog_watches_between_arm_and_disarm),
        cmocka_unit_test(a_bounded_wait_is_not_the_scripts_time),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
