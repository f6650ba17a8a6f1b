/* Piecewise-linear tables: interpolation and its exact integral (analytic cases). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <string.h>

#include "table.h"

static void linear_interpolation_is_exact_for_a_straight_line(void **state)
{
    (void)state;
    struct table t;
    char err[128];
    double x[] = {0.0, 1.0, 2.0}, y[] = {0.0, 3.0, 6.0};
    assert_int_equal(table_init(&t, 3, x, y, TABLE_LINEAR, err, sizeof err), 0);
    double slope;
    assert_near(table_eval(&t, 1.5, &slope), 4.5, 1e-12);
    assert_near(slope, 3.0, 1e-12);
    /* linear extrapolation continues the last segment */
    assert_near(table_eval(&t, 3.0, NULL), 9.0, 1e-12);
    /* integral of 3x from 0 to 1.5 = 3/2 * 1.5^2 */
    assert_near(table_integral(&t, 1.5), 3.375, 1e-12);
    assert_near(table_integral(&t, 3.0), 13.5, 1e-12);
    table_free(&t);
    table_free(&t); /* safe twice */
}

static void clamped_table_holds_its_end_values(void **state)
{
    (void)state;
    struct table t;
    char err[128];
    double x[] = {0.1, 0.3}, y[] = {2.0, 1.0};
    assert_int_equal(table_init(&t, 2, x, y, TABLE_CLAMP, err, sizeof err), 0);
    double slope = 99.0;
    assert_near(table_eval(&t, 0.0, &slope), 2.0, 1e-12);
    assert_near(slope, 0.0, 0.0);
    assert_near(table_eval(&t, 0.5, NULL), 1.0, 1e-12);
    assert_near(table_eval(&t, 0.2, &slope), 1.5, 1e-12);
    assert_near(slope, -5.0, 1e-12);
    /* area under the clamp past the end: trapezoid 0.3 plus rectangle 1.0 * 0.2 */
    assert_near(table_integral(&t, 0.5), 0.3 + 0.2, 1e-12);
    table_free(&t);
}

static void first_column_must_increase(void **state)
{
    (void)state;
    struct table t;
    char err[128];
    double x[] = {0.0, 0.5, 0.5}, y[] = {0.0, 1.0, 2.0};
    assert_int_equal(table_init(&t, 3, x, y, TABLE_LINEAR, err, sizeof err), -1);
    assert_non_null(strstr(err, "point 3: first column 0.5 does not increase"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linear_interpolation_is_exact_for_a_straight_line),
        cmocka_unit_test(clamped_table_holds_its_end_values),
        cmocka_unit_test(first_column_must_increase),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
