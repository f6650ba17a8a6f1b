/* The field readers (lua/fields.c) that gear and rig files go through, on good and bad input:
 * fields_get reads a field under a protected call (a metamethod's error or a limit is a
 * message naming the file and the field, never a panic), fields_whole takes a whole number
 * within +-1e6 or says what it got, fields_check_keys refuses a typo, and fields_term keeps
 * control characters (an escape sequence) from the terminal. Each message names the file, the
 * field's full name, its unit and what was expected. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <stdio.h>
#include <string.h>

#include <lauxlib.h>

#include "fields.h"
#include "sandbox.h"

static lua_State *box(void)
{
    struct sandbox_limits lim = {.memory = 16 << 20, .instructions = 100000, .fixed = 1};
    char err[256];
    lua_State *L = sandbox_new(&lim, err, sizeof err);
    if (!L) fail_msg("%s", err);
    return L;
}

/* Runs src (a chunk returning a table) in the sandbox, the table left on the stack. */
static void push_table(lua_State *L, const char *src)
{
    char err[1024];
    if (luaL_loadbufferx(L, src, strlen(src), "=gear.lua", "t") != LUA_OK)
        fail_msg("%s", lua_tostring(L, -1));
    sandbox_push_env(L);
    lua_setupvalue(L, -2, 1);
    if (sandbox_pcall(L, 0, 1, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(lua_type(L, -1), LUA_TTABLE);
}

static void expect_msg(const char *err, const char *want)
{
    if (strcmp(err, want) != 0) fail_msg("message\n  %s\nexpected\n  %s", err, want);
}

/* fields_get pushes the field and gives its type; a metamethod that raises or loops is
 * FIELDS_FAILED with "file: path.key: reading the field failed: why", nothing pushed. */
static void a_field_is_read_under_a_protected_call(void **state)
{
    (void)state;
    lua_State *L = box();
    char err[512] = "";
    struct fields rd = {L, "gear.lua", err, sizeof err};
    push_table(L, "return setmetatable({ mass = 9400, name = 'g' }, { __index = function(t, k)\n"
                  "  if k == 'loop' then while true do end end\n"
                  "  error('no field ' .. k, 0)\n"
                  "end })\n");
    int top = lua_gettop(L);
    assert_int_equal(fields_get(&rd, -1, "", "mass"), LUA_TNUMBER);
    assert_true(lua_tonumber(L, -1) == 9400.0);
    lua_pop(L, 1);
    assert_int_equal(fields_get(&rd, top, "strut", "name"), LUA_TSTRING);
    lua_pop(L, 1);
    assert_int_equal(fields_get(&rd, top, "strut.air", "volume"), FIELDS_FAILED);
    expect_msg(err, "gear.lua: strut.air.volume: reading the field failed: no field volume");
    assert_int_equal(lua_gettop(L), top);
    assert_int_equal(fields_get(&rd, top, "", "loop"), FIELDS_FAILED);
    if (!strstr(err, "gear.lua: loop: reading the field failed: gear.lua:2: instruction limit of "
                     "100000 exceeded (a file read on its own gets no more)"))
        fail_msg("message: %s", err);
    assert_int_equal(lua_gettop(L), top);
    sandbox_close(L);
}

/* fields_whole: a whole number within +-1e6 is taken (the default when the field is absent and
 * not required); a fraction, a number out of range, not a number and a missing required field
 * are refused with the field, the value and the unit. */
static void a_whole_number_is_taken_or_refused_with_its_field_and_unit(void **state)
{
    (void)state;
    lua_State *L = box();
    char err[512] = "";
    struct fields rd = {L, "gear.lua", err, sizeof err};
    push_table(L, "return { n = 3, neg = -1000000, half = 2.5, big = 1000001, huge = 1e300,\n"
                  "  nan = 0/0, text = '3' }\n");
    int out = -7;
    assert_int_equal(fields_whole(&rd, -1, "tire", "n", "tires", 1, 0, &out), 0);
    assert_int_equal(out, 3);
    assert_int_equal(fields_whole(&rd, -1, "tire", "neg", "tires", 1, 0, &out), 0);
    assert_int_equal(out, -1000000);
    assert_int_equal(fields_whole(&rd, -1, "tire", "absent", "tires", 0, 2, &out), 0);
    assert_int_equal(out, 2);
    static const struct {
        const char *key, *msg;
    } bad[] = {
        {"half", "gear.lua: tire.half = 2.5: expected a whole number of tires"},
        {"big", "gear.lua: tire.big = 1e+06: expected a whole number of tires"},
        {"huge", "gear.lua: tire.huge = 1e+300: expected a whole number of tires"},
        {"text", "gear.lua: tire.text: expected a number (tires), got a string"},
        {"absent", "gear.lua: missing field 'tire.absent' (a number, tires)"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        out = -7;
        assert_int_equal(fields_whole(&rd, -1, "tire", bad[i].key, "tires", 1, 0, &out), -1);
        expect_msg(err, bad[i].msg);
        assert_int_equal(out, -7); /* nothing written */
    }
    assert_int_equal(fields_whole(&rd, -1, "tire", "nan", "tires", 1, 0, &out), -1);
    if (!strstr(err, "gear.lua: tire.nan = ") || !strstr(err, "nan: expected a whole number"))
        fail_msg("message: %s", err);
    assert_int_equal(lua_gettop(L), 1); /* the table alone: every read popped what it pushed */
    sandbox_close(L);
}

/* A key the reader does not know is refused with its full name and the keys expected. */
static void an_unknown_key_is_refused_with_the_keys_expected(void **state)
{
    (void)state;
    lua_State *L = box();
    char err[512] = "";
    struct fields rd = {L, "gear.lua", err, sizeof err};
    static const char *const known[] = {"area", "volume", NULL};
    push_table(L, "return { area = 1, volume = 2 }\n");
    assert_int_equal(fields_check_keys(&rd, -1, "strut.air", known), 0);
    lua_pop(L, 1);
    push_table(L, "return { area = 1, volum = 2 }\n");
    assert_int_equal(fields_check_keys(&rd, -1, "strut.air", known), -1);
    expect_msg(err, "gear.lua: unknown field 'strut.air.volum' (expected one of: area, volume); "
                    "did you mean 'volume'?");
    lua_pop(L, 1);
    sandbox_close(L);
}

/* fields_term: every control character (below 0x20, and 0x7f) becomes '?', newlines and tabs
 * too unless lines is set; other bytes (UTF-8) pass; the text is cut to fit n bytes with its
 * terminator; NULL is ""; the buffer may be the text itself. */
static void control_characters_do_not_reach_the_terminal(void **state)
{
    (void)state;
    char buf[64];
    assert_string_equal(fields_term(buf, sizeof buf, "a\x1b[2Jb\x07\x7f", 0), "a?[2Jb??");
    assert_string_equal(fields_term(buf, sizeof buf, "line\n\ttab\r", 0), "line??tab?");
    assert_string_equal(fields_term(buf, sizeof buf, "line\n\ttab\r", 1), "line\n\ttab?");
    assert_string_equal(fields_term(buf, sizeof buf, "Gro\xc3\x9f", 0), "Gro\xc3\x9f");
    assert_string_equal(fields_term(buf, 4, "abcdef", 0), "abc");
    assert_string_equal(fields_term(buf, 1, "abcdef", 0), "");
    assert_string_equal(fields_term(buf, sizeof buf, NULL, 0), "");
    char same[] = "in\x1bplace";
    assert_ptr_equal(fields_term(same, sizeof same, same, 0), same);
    assert_string_equal(same, "in?place");
    buf[0] = 'x';
    fields_term(buf, 0, "abc", 0); /* no room: nothing written */
    assert_int_equal(buf[0], 'x');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_field_is_read_under_a_protected_call),
        cmocka_unit_test(a_whole_number_is_taken_or_refused_with_its_field_and_unit),
        cmocka_unit_test(an_unknown_key_is_refused_with_the_keys_expected),
        cmocka_unit_test(control_characters_do_not_reach_the_terminal),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
