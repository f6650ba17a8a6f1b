/* The one unit parser (core/units.c): quantities with units into SI by the exact NIST SP 811
 * factors, a unit of the wrong kind or an unknown one refused with what is known, the report's
 * display units; and names_nearest, the "did you mean" of every refusal of a name. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <string.h>

#include "names.h"
#include "units.h"

static double parsed(const char *text, const char *expect)
{
    double v = NAN;
    char err[1024];
    if (units_parse(text, expect, "x", &v, NULL, err, sizeof err)) fail_msg("%s", err);
    return v;
}

static void refused(const char *text, const char *expect, const char *message)
{
    double v = 0;
    char err[1024];
    if (units_parse(text, expect, "--sink", &v, NULL, err, sizeof err) == 0)
        fail_msg("'%s' taken as %g; expected a refusal with \"%s\"", text, v, message);
    if (strcmp(err, message) != 0) fail_msg("message\n  %s\nexpected\n  %s", err, message);
}

/* NIST SP 811 (2008) B.8: ft = 0.3048 m, in = 0.0254 m, lbf = 4.4482216152605 N, lb =
 * 0.45359237 kg, all exact; the derived units are their products. The value is the number
 * times the factor, one rounding: "10 ft/s" is the double 3.048 to the last bit. */
static void us_units_convert_by_the_exact_factors(void **state)
{
    (void)state;
    assert_true(parsed("10 ft/s", "m/s") == 3.048);
    assert_true(parsed("10ft/s", "m/s") == 3.048);
    assert_true(parsed("  12 in ", "m") == 12 * 0.0254);
    assert_true(parsed("1000 lbf", "N") == 1000 * 4.4482216152605);
    assert_true(parsed("20000 lb", "kg") == 20000 * 0.45359237);
    assert_true(parsed("150 psi", "Pa") == 150 * (4.4482216152605 / (0.0254 * 0.0254)));
    assert_true(parsed("1 ft-lbf", "J") == 0.3048 * 4.4482216152605);
    assert_rel(parsed("1 psi", "Pa"), 6894.757293168361, 1e-15);    /* SP 811 B.9: 6.894 757 E+03 */
    assert_rel(parsed("1 ft-lbf", "J"), 1.3558179483314004, 1e-15); /* B.9: 1.355 818 */
    /* SI multiples, and the value as it was (no unit: the field's own) */
    assert_true(parsed("320 mm", "m") == 320 * 1e-3);
    assert_true(parsed("45 kN", NULL) == 45e3);
    assert_true(parsed("3.05", "m/s") == 3.05);
    assert_true(parsed("80 %", "1") == 0.8);
    assert_rel(parsed("3 deg", "rad"), 3 * 3.14159265358979323846 / 180, 1e-15);
    const char *given = "x";
    double v;
    char err[256];
    assert_int_equal(units_parse("3.05", "m/s", "v", &v, &given, err, sizeof err), 0);
    assert_null(given);
    assert_int_equal(units_parse("3 ft", NULL, "v", &v, &given, err, sizeof err), 0);
    assert_string_equal(given, "m");
}

static void a_unit_of_another_kind_or_unknown_is_refused_with_what_is_known(void **state)
{
    (void)state;
    refused("12 mm", "m/s",
            "--sink = '12 mm': mm is a length (m), expected a speed (m/s: m/s, mm/s, ft/s, in/s)");
    refused("12 fps", "m/s",
            "--sink = '12 fps': unknown unit 'fps' (the units of this field: m/s, mm/s, ft/s, "
            "in/s)");
    refused("12 ft/sec", "m/s",
            "--sink = '12 ft/sec': unknown unit 'ft/sec' (the units of this field: m/s, mm/s, "
            "ft/s, in/s); did you mean 'ft/s'?");
    refused("fast", "m/s",
            "--sink = 'fast': expected a number, with a unit or not ('12 ft/s, "
            "320 mm')");
    refused("0x10", "m/s",
            "--sink = '0x10': expected a number, with a unit or not ('12 ft/s, "
            "320 mm')");
    refused("inf", "m/s",
            "--sink = 'inf': expected a number, with a unit or not ('12 ft/s, "
            "320 mm')");
    refused("1e999 m/s", "m/s",
            "--sink = '1e999 m/s': expected a number, with a unit or not "
            "('12 ft/s, 320 mm')");
    /* a unit too long for any name is cut, not overrun */
    char text[300] = "5 ";
    memset(text + 2, 'k', 250);
    text[252] = '\0';
    double v;
    char err[1024];
    assert_int_equal(units_parse(text, NULL, "v", &v, NULL, err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown unit 'kkkkkkkkkkkkkkkkkkkkkkkkkkkk...' (known units: m,"));
}

/* The report's units: SI as the paper prints (mm, kN), imperial as US reports (in, lbf). */
static void reports_print_si_or_us_units(void **state)
{
    (void)state;
    struct units_display d = units_display("m", UNITS_SI);
    assert_string_equal(d.unit, "mm");
    assert_true(d.scale == 1e3);
    d = units_display("m", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "in");
    assert_rel(0.0254 * d.scale, 1.0, 1e-15);
    d = units_display("N", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "lbf");
    assert_rel(4.4482216152605 * d.scale, 1.0, 1e-15);
    d = units_display("J", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "ft-lbf");
    d = units_display("m/s", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "ft/s");
    assert_rel(3.048 * d.scale, 10.0, 1e-15);
    d = units_display("kg", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "lb");
    d = units_display("Pa", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "psi");
    d = units_display("1", UNITS_IMPERIAL);
    assert_string_equal(d.unit, "");
    enum units_system sys;
    assert_int_equal(units_system_parse("imperial", &sys), 0);
    assert_int_equal(sys, UNITS_IMPERIAL);
    assert_int_equal(units_system_parse("metric", &sys), -1);
}

static void a_misspelt_name_gets_the_nearest_known_one(void **state)
{
    (void)state;
    static const char *const verbs[] = {"simulate", "run", "sql", "report", "plot", "diff", NULL};
    assert_string_equal(names_nearest("simualte", verbs), "simulate"); /* a swap: one edit */
    assert_string_equal(names_nearest("reprot", verbs), "report");
    assert_string_equal(names_nearest("rn", verbs), "run");
    assert_null(names_nearest("fly", verbs)); /* nothing near */
    assert_null(names_nearest("run", verbs)); /* itself */
    assert_null(names_nearest("", verbs));
    char hint[64];
    assert_string_equal(names_hint(hint, sizeof hint, "plto", verbs), "; did you mean 'plot'?");
    assert_string_equal(names_hint(hint, sizeof hint, "xyzzy", verbs), "");
    char longword[200];
    memset(longword, 'a', sizeof longword - 1);
    longword[sizeof longword - 1] = '\0';
    assert_null(names_nearest(longword, verbs));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(us_units_convert_by_the_exact_factors),
        cmocka_unit_test(a_unit_of_another_kind_or_unknown_is_refused_with_what_is_known),
        cmocka_unit_test(reports_print_si_or_us_units),
        cmocka_unit_test(a_misspelt_name_gets_the_nearest_known_one),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
