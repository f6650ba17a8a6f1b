/* The register map and its encodings (core/bench/modbus.c, lua/mapfile.c), each test named
 * after the rule it checks: a 32-bit value's words in the map's order; a scale and a unit bring a
 * count to SI; a value past its type is refused, never wrapped; the shipped map reads; every map
 * error names the file, the line and the field. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mapfile.h"
#include "modbus.h"

#define SHIPPED DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig_modbus.lua"

static struct bench_mb_point reg(int type, int cdab, double scale)
{
    struct bench_mb_point p = {
        .table = BENCH_MB_HOLDING, .type = type, .cdab = cdab, .scale = scale};
    snprintf(p.name, sizeof p.name, "test.point");
    p.line = 7;
    return p;
}

/* f32 abcd is the high word first (the float's most significant byte first on the wire, as
 * Modbus sends a register), cdab the low word first: 123456.0f = 0x47F12000, the vector PLC
 * manuals give. Not checked against libmodbus's modbus_get_float_abcd and kin, which droptest
 * does not use: their byte orders changed between releases (libmodbus issues 358, 665, 807). */
static void f32_word_orders(void **state)
{
    (void)state;
    char err[200];
    uint16_t regs[2];
    struct bench_mb_point abcd = reg(BENCH_MB_F32, 0, 1.0), cdab = reg(BENCH_MB_F32, 1, 1.0);
    assert_int_equal(bench_mb_encode(&abcd, NULL, 123456.0, regs, err, sizeof err), 0);
    assert_int_equal(regs[0], 0x47f1);
    assert_int_equal(regs[1], 0x2000);
    assert_true(bench_mb_decode(&abcd, regs) == 123456.0);
    assert_int_equal(bench_mb_encode(&cdab, NULL, 123456.0, regs, err, sizeof err), 0);
    assert_int_equal(regs[0], 0x2000);
    assert_int_equal(regs[1], 0x47f1);
    assert_true(bench_mb_decode(&cdab, regs) == 123456.0);
    assert_int_equal(bench_mb_encode(&cdab, NULL, -734.125, regs, err, sizeof err), 0);
    assert_true(bench_mb_decode(&cdab, regs) == -734.125);
    /* a value in the map's unit: f32 kPa holds 734.125 for 734125 Pa */
    struct bench_mb_point kpa = reg(BENCH_MB_F32, 0, 1e3);
    assert_int_equal(bench_mb_encode(&kpa, NULL, 734125.0, regs, err, sizeof err), 0);
    uint32_t raw = (uint32_t)regs[0] << 16 | regs[1];
    float f;
    memcpy(&f, &raw, sizeof f);
    assert_true(f == 734.125f);
}

/* 32-bit integers: the same word orders; signed ones two's complement. */
static void integer_words_and_signs(void **state)
{
    (void)state;
    char err[200];
    uint16_t regs[2];
    struct bench_mb_point u32 = reg(BENCH_MB_U32, 0, 1.0), i32 = reg(BENCH_MB_I32, 1, 1.0),
                          i16 = reg(BENCH_MB_I16, 0, 1.0);
    assert_int_equal(bench_mb_encode(&u32, NULL, 0x12345678, regs, err, sizeof err), 0);
    assert_int_equal(regs[0], 0x1234);
    assert_int_equal(regs[1], 0x5678);
    assert_int_equal(bench_mb_encode(&i32, NULL, -2, regs, err, sizeof err), 0);
    assert_int_equal(regs[0], 0xfffe); /* cdab: the low word first */
    assert_int_equal(regs[1], 0xffff);
    assert_true(bench_mb_decode(&i32, regs) == -2.0);
    assert_int_equal(bench_mb_encode(&i16, NULL, -32768, regs, err, sizeof err), 0);
    assert_int_equal(regs[0], 0x8000);
    assert_true(bench_mb_decode(&i16, regs) == -32768.0);
}

/* SI = count x scale x the unit's factor: 1 um counts of a height in mm. */
static void scale_and_unit_bring_counts_to_si(void **state)
{
    (void)state;
    char err[200];
    uint16_t regs[2];
    struct bench_mb_point h = reg(BENCH_MB_I32, 0, 0.001 * 1e-3); /* scale 0.001, unit mm */
    assert_int_equal(bench_mb_encode(&h, NULL, 1.2746, regs, err, sizeof err), 0);
    assert_int_equal((uint32_t)regs[0] << 16 | regs[1], 1274600);
    assert_true(fabs(bench_mb_decode(&h, regs) - 1.2746) < 1e-12);
    /* rounded to the nearest count, never truncated */
    assert_int_equal(bench_mb_encode(&h, NULL, 1.27460049e0, regs, err, sizeof err), 0);
    assert_int_equal((uint32_t)regs[0] << 16 | regs[1], 1274600);
    assert_int_equal(bench_mb_encode(&h, NULL, 1.27460051e0, regs, err, sizeof err), 0);
    assert_int_equal((uint32_t)regs[0] << 16 | regs[1], 1274601);
}

/* Past the type's range, or not a number: refused, naming the point and its line. */
static void a_value_past_its_type_is_refused(void **state)
{
    (void)state;
    char err[200];
    uint16_t regs[2];
    struct bench_mb_point u16 = reg(BENCH_MB_U16, 0, 0.1);
    assert_int_equal(bench_mb_encode(&u16, NULL, 6553.5, regs, err, sizeof err), 0);
    assert_int_equal(regs[0], 65535);
    assert_int_equal(bench_mb_encode(&u16, NULL, 6553.6 + 0.1, regs, err, sizeof err), -1);
    assert_non_null(
        strstr(err, "the map:7: test.point: 6553.7 (SI) does not fit its register's type"));
    assert_int_equal(bench_mb_encode(&u16, NULL, -1, regs, err, sizeof err), -1);
    assert_int_equal(bench_mb_encode(&u16, NULL, NAN, regs, err, sizeof err), -1);
    struct bench_mb_point f = reg(BENCH_MB_F32, 0, 1.0);
    assert_int_equal(bench_mb_encode(&f, NULL, INFINITY, regs, err, sizeof err), -1);
    /* with the map's file, named once, as "file:line: field: ...", with the type: a ballast
     * taken off (negative) through an unsigned register */
    struct bench_mb_point u32 = reg(BENCH_MB_U32, 1, 0.1);
    assert_int_equal(bench_mb_encode(&u32, "rigs/lab.lua", -10, regs, err, sizeof err), -1);
    assert_string_equal(
        err, "rigs/lab.lua:7: test.point: -10 (SI) does not fit its register's type, u32 "
             "(unsigned)");
}

static struct bench_mb_map shipped;

/* The shipped map reads: its units brought to SI, its word orders, its emulator section. */
static void the_shipped_map_reads(void **state)
{
    (void)state;
    char err[1024] = "";
    static struct mapfile_emulator em;
    int rc = mapfile_load(SHIPPED, &shipped, &em, err, sizeof err);
    if (rc) fail_msg("%s", err);
    assert_string_equal(shipped.name, "paper lift-simulation drop rig (Modbus)");
    assert_true(shipped.watchdog == 1.0 && shipped.heartbeat_period == 0.2);
    const struct bench_mb_point *p = &shipped.setpoint[BENCH_MB_PRESSURISE][0];
    assert_int_equal(p->address, 20);
    assert_true(p->scale == 1e3); /* kPa */
    assert_int_equal(p->line, 29);
    assert_true(fabs(shipped.setpoint[BENCH_MB_RAISE][0].scale - 1e-6) < 1e-20); /* 0.001 mm */
    assert_true(shipped.reading[BENCH_MB_MASS].cdab);
    assert_int_equal(shipped.reading[BENCH_MB_LOCKED].table, BENCH_MB_DISCRETE);
    assert_int_equal(shipped.command[BENCH_MB_RELEASE].table, BENCH_MB_COIL);
    assert_int_equal(shipped.command[BENCH_MB_VENT].value, 2);
    assert_int_equal(shipped.capture.window, 100);
    assert_true(shipped.capture.channel[BENCH_FORCE].scale == 1e3); /* kN */
    assert_non_null(strstr(em.gear, "campaigns/rigs/../gears/paper_mlg.lua"));
    assert_true(em.sim.seed == 1);
    assert_true(em.sim.limits.max_release_height == 3.0);
}

/* A map written in a file, loaded: 0 or the message. */
static int load(const char *text, char *err, size_t errlen)
{
    char path[] = "/tmp/droptest_map_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs(text, f);
    fclose(f);
    static struct bench_mb_map m;
    int rc = mapfile_load(path, &m, NULL, err, errlen);
    remove(path);
    return rc;
}

/* The shipped map's text with one line replaced. */
static char *edited(const char *from, const char *to)
{
    FILE *f = fopen(SHIPPED, "r");
    assert_non_null(f);
    static char text[16384], out[16384];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    char *at = strstr(text, from);
    assert_non_null(at);
    snprintf(out, sizeof out, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    return out;
}

/* Every error names the map file, the line and the field. */
static void map_errors_name_file_line_and_field(void **state)
{
    (void)state;
    char err[1024];
    static const struct {
        const char *from, *to, *expect;
    } cases[] = {
        {"value = 2 }", "value = 0 }",
         ":30: commands.vent: value = 0: expected a whole number 1 to 65535"},
        {"input { 100, \"f32\", order = \"cdab\"", "input { 100, \"u16\", order = \"cdab\"",
         ":44: readings.mass: order applies to 32-bit types only"},
        {"coil { 0 }", "input { 0 }",
         ":40: commands.release: expected holding{...} or coil{...}, not input"},
        {"holding { 0, period = 0.2 }", "holding { 70000, period = 0.2 }",
         ":18: heartbeat: the address (its first value) must be a whole number 0 to 65535"},
        {"unit = \"kN\" }", "unit = \"bar\" }",
         ":62: capture.channels.tire_force: unit 'bar': expected N or a unit of it"},
        {"max_rate = 50000 }", "max_rate = \"fast\" }",
         ":15: limits.max_rate: expected a number (Hz)"},
        {"window = 100,", "window = 5000,",
         ":58: capture.window: 5000: expected a whole number of samples, 1 to 4096"},
        {"stroke = input { 1200,", "stroke = input { 1300,",
         ":62: capture.channels.tire_force: address 1400 overlaps capture.channels.stroke (address "
         "1300, line 61)"},
        {"      attitude = input { 2800,", "      attitude = input { 65500,",
         ":69: capture.channels.attitude: address 65500: its 200 registers run past"},
        {"height = holding { 22, \"i32\"", "height = holding { 22, \"i32\", speed = 1",
         ":31: commands.raise.height: unknown field 'speed'"},
        {"holding { 0, period = 0.2 }", "holding { 0, period = 0.000001 }",
         ":18: heartbeat: period 1e-06 s with the controller's watchdog 1 s: expected a period of "
         "0.01 s or more"},
        /* a block on a reading overran the driver's two registers (a crash in a drop test) */
        {"height = input { 106, \"i32\",", "height = input { 106, \"i32\", length = 100,",
         ":47: readings.height: length applies to handshake.message only"},
        {"tire_force = input { 1400, \"f32\",", "tire_force = input { 1400, \"f32\", length = 2,",
         ":62: capture.channels.tire_force: length applies to handshake.message only"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        assert_int_equal(load(edited(cases[i].from, cases[i].to), err, sizeof err), -1);
        if (!strstr(err, cases[i].expect) || !strstr(err, "/tmp/droptest_map_"))
            fail_msg("case %zu: '%s' does not say '%s'", i, err, cases[i].expect);
    }
    assert_int_equal(load("return 5", err, sizeof err), -1);
    assert_non_null(strstr(err, "a register map must return a table, not a number"));
    assert_int_equal(load("return {\n  name = 'x',\n  oops(\n}", err, sizeof err), -1);
    assert_non_null(strstr(err, ":4:")); /* Lua's own syntax error, with its line */
    assert_int_equal(load("return { heartbeat = { 0 } }", err, sizeof err), -1);
    assert_non_null(strstr(err, "limits: missing (a table)"));
}

/* Two commands may share a register, each with a value of its own; not the same value. */
static void commands_share_a_register_by_value(void **state)
{
    (void)state;
    char err[1024];
    assert_int_equal(
        load(edited("vent = holding { 10, value = 2 }", "vent = holding { 10, value = 1 }"), err,
             sizeof err),
        -1);
    assert_non_null(strstr(err, ":30: commands.vent: address 10 overlaps commands.pressurise"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(f32_word_orders),
        cmocka_unit_test(integer_words_and_signs),
        cmocka_unit_test(scale_and_unit_bring_counts_to_si),
        cmocka_unit_test(a_value_past_its_type_is_refused),
        cmocka_unit_test(the_shipped_map_reads),
        cmocka_unit_test(map_errors_name_file_line_and_field),
        cmocka_unit_test(commands_share_a_register_by_value),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
