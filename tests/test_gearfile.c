/* Gear and rig files: the paper gear loads as Tables 1-2 give it, and every refusal names the
 * file and the line, or the parameter, its value, its unit and what was expected. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"

#include <lauxlib.h>
#include <lualib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixture.h"
#include "gearfile.h"
#include "rigfile.h"
#include "store.h"

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"

/* A valid gear as text; the cases below replace one piece of it. */
static const char good[] =
    "return {\n"
    "  name = 'test gear',\n"
    "  sprung_mass = 9200, unsprung_mass = 200,\n"
    "  strut = { stroke = 0.48,\n"
    "    air = { area = 0.01629, volume = 0.0085, pressure = 1.14e6, polytropic = 1.1 },\n"
    "    oil = { density = 850, main = { area = 0.007, orifice = 1.2e-4, cd = 0.8 } } },\n"
    "  tire = { radius = 0.2, curve = { {0, 0}, {0.03, 90e3}, {0.08, 300e3} } },\n"
    "}\n";

static const char *write_gear(const char *name, const char *text)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", DROPTEST_BINARY_DIR, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

/* The text base with `from` replaced by `to`, written as the file name. */
static const char *replaced(const char *base, const char *name, const char *from, const char *to)
{
    static char text[4096];
    const char *at = strstr(base, from);
    assert_non_null(at);
    snprintf(text, sizeof text, "%.*s%s%s", (int)(at - base), base, to, at + strlen(from));
    return write_gear(name, text);
}

/* The good gear with `from` replaced by `to`. */
static const char *variant(const char *name, const char *from, const char *to)
{
    return replaced(good, name, from, to);
}

/* Whether the gear file (load_gear) or the rig file (load_rig) at path loads; err says why not. */
static int load_gear(const char *path, char *err, size_t errlen)
{
    struct gear g;
    int rc = gearfile_load(path, &g, err, errlen);
    if (rc == 0) gear_free(&g);
    return rc;
}

static int load_rig(const char *path, char *err, size_t errlen)
{
    struct rig r;
    int rc = rigfile_load(path, &r, err, errlen);
    if (rc == 0) rig_free(&r);
    return rc;
}

/* The file at path refused by load, the message naming the file and saying message. */
static void refused(int (*load)(const char *, char *, size_t), const char *path,
                    const char *message)
{
    char err[2048];
    if (load(path, err, sizeof err) == 0)
        fail_msg("%s loaded; expected a refusal with \"%s\"", path, message);
    if (!strstr(err, message)) fail_msg("message \"%s\" lacks \"%s\"", err, message);
    if (!strstr(err, path)) fail_msg("message \"%s\" does not name the file %s", err, path);
}

static void expect_refusal(const char *path, const char *message)
{
    refused(load_gear, path, message);
}

static void paper_gear_has_the_figures_of_tables_1_and_2(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (gearfile_load(PAPER_GEAR, &g, err, sizeof err)) fail_msg("%s", err);
    assert_string_equal(g.name, "paper main gear");
    assert_near(g.sprung_mass, 9200, 0);
    assert_near(g.unsprung_mass, 200, 0);
    assert_near(g.strut.stroke, 0.480, 1e-12);
    assert_near(g.strut.operating_stroke, 0.432, 1e-12);
    /* piston rod 144 mm: A_a = pi d^2 / 4; orifice 12.4 mm; 1.04 MPa gauge */
    assert_rel(g.strut.air.area, 3.14159265358979 * 0.144 * 0.144 / 4, 1e-12);
    assert_rel(g.strut.oil.main.orifice_area, 3.14159265358979 * 0.0124 * 0.0124 / 4, 1e-12);
    assert_near(g.strut.air.pressure, 1.04e6 + 101325, 1e-6);
    assert_near(g.tire.damping, 0.04, 1e-12);
    gear_free(&g);
}

static void the_good_gear_loads_with_its_defaults(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (gearfile_load(write_gear("good.lua", good), &g, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(g.tire.count, 1);
    assert_near(g.tire.damping, 0.04, 0);
    assert_near(g.strut.limit_stiffness, 1e8, 0);
    assert_near(g.strut.friction.seal, 0.0, 0);
    assert_int_equal(g.strut.oil.has_rebound, 0);
    gear_free(&g);
}

/* A gear file's numbers may carry units (docs/gear-file.md): the same gear in US units loads
 * as the SI one, each value converted by the exact NIST SP 811 factor. */
static void a_gear_in_us_units_is_the_si_gear(void **state)
{
    (void)state;
    static const char us[] =
        "return {\n"
        "  name = 'test gear',\n"
        "  sprung_mass = '20282.64 lb', unsprung_mass = '200 kg',\n"
        "  strut = { stroke = '18.9 in',\n"
        "    air = { area = '25.25 in2', volume = '8.5 L', pressure = '165.3 psi', polytropic = "
        "1.1 },\n"
        "    oil = { density = 850, main = { area = '70 cm2', orifice = '120 mm2', cd = '80 %' } } "
        "},\n"
        "  tire = { radius = '200 mm', curve = { {0, 0}, {0.03, 90e3}, {0.08, 300e3} } },\n"
        "}\n";
    struct gear g;
    char err[1024];
    if (gearfile_load(write_gear("us.lua", us), &g, err, sizeof err)) fail_msg("%s", err);
    /* NIST SP 811 B.8: lb = 0.45359237 kg, in = 0.0254 m, lbf = 4.4482216152605 N */
    assert_rel(g.sprung_mass, 20282.64 * 0.45359237, 1e-15);
    assert_rel(g.strut.stroke, 18.9 * 0.0254, 1e-15);
    assert_rel(g.strut.air.area, 25.25 * 0.0254 * 0.0254, 1e-15);
    assert_rel(g.strut.air.volume, 8.5e-3, 1e-15);
    assert_rel(g.strut.air.pressure, 165.3 * 4.4482216152605 / (0.0254 * 0.0254), 1e-15);
    assert_rel(g.strut.oil.main_piston_area, 70e-4, 1e-15);
    assert_rel(g.strut.oil.main.orifice_area, 120e-6, 1e-15);
    assert_rel(g.strut.oil.main_cd, 0.8, 1e-15);
    assert_rel(g.tire.radius, 0.2, 1e-15);
    gear_free(&g);
}

static void every_refusal_names_the_parameter_value_and_unit(void **state)
{
    (void)state;
    expect_refusal(variant("neg_mass.lua", "sprung_mass = 9200", "sprung_mass = -5"),
                   "sprung_mass = -5 kg: expected a mass above 0 kg");
    expect_refusal(variant("missing.lua", "volume = 0.0085, ", ""),
                   "missing field 'strut.air.volume' (a number, m3)");
    expect_refusal(variant("small_volume.lua", "volume = 0.0085", "volume = 0.005"),
                   "strut.air.volume = 0.005 m3: must be above strut.air.area * strut.stroke");
    expect_refusal(variant("curve.lua", "{0.08, 300e3}", "{0.02, 300e3}"),
                   "tire.curve: point 3: first column 0.02 does not increase");
    expect_refusal(variant("typo.lua", "pressure = 1.14e6", "presure = 1.14e6"),
                   "unknown field 'strut.air.presure'");
    expect_refusal(variant("type.lua", "stroke = 0.48", "stroke = {}"),
                   "strut.stroke: expected a number (m; or a string with a unit), got a table");
    /* a string with a unit of another kind, or one the parser does not know */
    expect_refusal(variant("kind.lua", "stroke = 0.48", "stroke = '480 kg'"),
                   "strut.stroke = '480 kg': kg is a mass (kg), expected a length (m: m, mm, cm");
    expect_refusal(variant("unit.lua", "pressure = 1.14e6", "pressure = '165 psig'"),
                   "strut.air.pressure = '165 psig': unknown unit 'psig' (the units of this "
                   "field: Pa, kPa, MPa, bar, psi); did you mean 'psi'?");
    expect_refusal(variant("count.lua", "radius = 0.2", "radius = 0.2, count = '2 tires'"),
                   "tire.count: expected a number (tires), got a string");
    expect_refusal(variant("gauge.lua", "pressure = 1.14e6", "pressure = 1.04e4"),
                   "strut.air.pressure = 10400 Pa: expected an ABSOLUTE pressure");
    expect_refusal(variant("point.lua", "{0.03, 90e3}", "{0.03}"),
                   "tire.curve[2]: expected a point {deflection (m), force (N)}");
    expect_refusal(variant("origin.lua", "{0, 0}, ", "{0, 1000}, "),
                   "tire.curve point 1 = {0, 1000}: expected {0, 0}");
    expect_refusal(variant("cd.lua", "cd = 0.8", "cd = 1.5"),
                   "strut.oil.main.cd = 1.5: expected a discharge coefficient in (0, 1]");
    expect_refusal(variant("count.lua", "radius = 0.2", "radius = 0.2, count = 1.5"),
                   "tire.count = 1.5: expected a whole number");
    /* a metering pin's areas as the constant orifice's: not above the piston's (before, a pin
     * point of 1 m2 on a 0.007 m2 piston ran) */
    expect_refusal(variant("pin_big.lua", "orifice = 1.2e-4", "orifice = {{0, 1.2e-4}, {0.3, 1}}"),
                   "strut.oil.main.orifice point 2 = {0.3, 1}: the area is above "
                   "strut.oil.main.area = 0.007 m2");
    /* the range from the table's own bounds, beside its words */
    expect_refusal(variant("big_mass.lua", "sprung_mass = 9200", "sprung_mass = 2e6"),
                   "sprung_mass = 2e+06 kg: expected a mass above 0 kg (the range is (0, 1e6] kg)");
    expect_refusal(write_gear("number.lua", "return 42\n"),
                   "a gear file must return a table, not a number");
}

static void lua_errors_give_the_file_and_line(void **state)
{
    (void)state;
    expect_refusal(write_gear("syntax.lua", "return {\n  sprung_mass = 9200\n  unsprung = }\n"),
                   "syntax.lua:3:");
    expect_refusal(write_gear("runtime.lua", "local x = nil\n\nreturn { m = x.y }\n"),
                   "runtime.lua:3: attempt to index a nil value");
    expect_refusal(DROPTEST_BINARY_DIR "/no-such-gear.lua", "cannot open");
}

static int write_chunk(lua_State *L, const void *p, size_t size, void *ud)
{
    (void)L;
    return fwrite(p, 1, size, ud) != size;
}

static void the_sandbox_refuses_each_escape(void **state)
{
    (void)state;
    expect_refusal(write_gear("os.lua", "os.execute('true')\nreturn {}\n"),
                   "os.lua:1: unknown global 'os'");
    expect_refusal(write_gear("io.lua", "local f = io.open('/etc/passwd')\nreturn {}\n"),
                   "io.lua:1: unknown global 'io'");
    expect_refusal(write_gear("require.lua", "require('os')\nreturn {}\n"),
                   "unknown global 'require'");
    expect_refusal(write_gear("load.lua", "load('return 1')\nreturn {}\n"),
                   "unknown global 'load'");
    expect_refusal(write_gear("dump.lua", "string.dump(print)\nreturn {}\n"),
                   "attempt to call a nil value (field 'dump')");
    expect_refusal(write_gear("loop.lua", "while true do end\n"), "instruction limit of");
    /* a limit hit inside pcall is not swallowed */
    expect_refusal(write_gear("pcall.lua", "pcall(function() while true do end end)\nreturn {}\n"),
                   "instruction limit of");
    expect_refusal(
        write_gear("memory.lua",
                   "local t = {}\nfor i = 1, 1e9 do t[i] = string.rep('x', 1e6) .. i end\n"),
        "memory limit of 64 MiB exceeded");

    /* precompiled bytecode is refused: only text chunks load */
    lua_State *L = luaL_newstate();
    assert_int_equal(luaL_loadstring(L, "return {}"), LUA_OK);
    char path[1024];
    snprintf(path, sizeof path, "%s/bytecode.lua", DROPTEST_BINARY_DIR);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(lua_dump(L, write_chunk, f, 0), 0);
    lua_close(L);
    fclose(f);
    expect_refusal(path, "attempt to load a binary chunk");
}

/* ---- rig files ------------------------------------------------------------------------- */

static const char good_rig[] =
    "return {\n"
    "  name = 'test rig', basket_mass = 2000,\n"
    "  actuator = { count = 4, radius = 0.1, rod_mass = 10, stroke = 0.9, volume = 0.03,\n"
    "               tank_volume = 4, pad = { stiffness = 1e6, damping = 1500 } },\n"
    "  platform = { friction = 0.8 },\n"
    "  wheel = { inertia = 1.5 },\n"
    "}\n";

static const char *rig_variant(const char *name, const char *from, const char *to)
{
    return replaced(good_rig, name, from, to);
}

static void expect_rig_refusal(const char *path, const char *message)
{
    refused(load_rig, path, message);
}

static void bad_rig_files_are_refused_with_the_parameter_named(void **state)
{
    (void)state;
    struct rig r;
    char err[1024];
    if (rigfile_load(rig_variant("rig_good.lua", "", ""), &r, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(r.actuator.count, 4);
    assert_int_equal(r.radius_rule, RIG_RADIUS_THIRD); /* Eq. 9's, the default */
    rig_free(&r);
    expect_rig_refusal(rig_variant("rig_unknown.lua", "basket_mass", "basket_mas"),
                       "unknown field 'basket_mas'");
    expect_rig_refusal(rig_variant("rig_noact.lua", "actuator", "actuators"),
                       "unknown field 'actuators'");
    expect_rig_refusal(rig_variant("rig_pad.lua", "stiffness = 1e6", "stiffness = -1"),
                       "actuator.pad.stiffness = -1 N/m");
    expect_rig_refusal(rig_variant("rig_count.lua", "count = 4", "count = 2.5"),
                       "actuator.count = 2.5: expected a whole number");
    expect_rig_refusal(rig_variant("rig_radius.lua", "radius = 0.1", "radius = '0.1 N'"),
                       "actuator.radius = '0.1 N': N is a force (N), expected a length (m");
    expect_rig_refusal(rig_variant("rig_volume.lua",
                                   "volume = 0.03,\n               tank_volume = 4",
                                   "volume = 0.02, tank_volume = 0"),
                       "must hold more than the pistons sweep");
    expect_rig_refusal(
        rig_variant("rig_rule.lua", "inertia = 1.5", "inertia = 1.5, rolling_radius = 'R/2'"),
        "wheel.rolling_radius = 'R/2'");
    expect_rig_refusal(
        rig_variant("rig_lift.lua", "platform", "lift = { ratio = 1, pressure = 7e5 }, platform"),
        "give a ratio or a pressure, not both");
    expect_rig_refusal(rig_variant("rig_slip.lua", "friction = 0.8",
                                   "friction = 0.8, slip_curve = {{0.1, 0.5}, {1, 1}}"),
                       "platform.slip_curve point 1");
    expect_rig_refusal(rig_variant("rig_wheel.lua", "wheel = { inertia = 1.5 },", ""),
                       "missing field 'wheel'");
    expect_rig_refusal(rig_variant("rig_syntax.lua", "name = 'test rig',", "name = 'test rig'"),
                       ":2:"); /* a Lua error names the line */
}

/* The core tests' paper gear and rig (fixture.h, an image the build made with these readers)
 * are the files' gear and rig, to the last bit of every field and table point. */
static void the_core_tests_fixture_is_the_paper_gear_and_rig(void **state)
{
    (void)state;
    struct gear g, f;
    struct rig r, fr;
    char err[1024];
    if (gearfile_load(PAPER_GEAR, &g, err, sizeof err) ||
        rigfile_load(DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua", &r, err, sizeof err) ||
        fixture_paper_gear(&f, err, sizeof err) || fixture_paper_rig(&fr, err, sizeof err))
        fail_msg("%s", err);
    char *a = store_gear_json(&g), *b = store_gear_json(&f);
    assert_string_equal(a, b);
    assert_non_null(strstr(a, "\"curve\":[[0,0],[0.05,195000]")); /* its tables too */
    free(a);
    free(b);
    a = store_rig_json(&r);
    b = store_rig_json(&fr);
    assert_string_equal(a, b);
    free(a);
    free(b);
    gear_free(&g);
    gear_free(&f);
    rig_free(&r);
    rig_free(&fr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(paper_gear_has_the_figures_of_tables_1_and_2),
        cmocka_unit_test(the_good_gear_loads_with_its_defaults),
        cmocka_unit_test(a_gear_in_us_units_is_the_si_gear),
        cmocka_unit_test(every_refusal_names_the_parameter_value_and_unit),
        cmocka_unit_test(lua_errors_give_the_file_and_line),
        cmocka_unit_test(the_sandbox_refuses_each_escape),
        cmocka_unit_test(bad_rig_files_are_refused_with_the_parameter_named),
        cmocka_unit_test(the_core_tests_fixture_is_the_paper_gear_and_rig),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
