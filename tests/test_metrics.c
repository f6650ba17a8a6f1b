/* The metrics (core/metrics.c) on synthetic histories whose figures are known in closed form:
 * a half-sine impact, F(t) = F0 sin(pi t / T) against the stroke s(t) = S0 (1 - cos(pi t / T)) / 2
 * over 0 <= t <= T, sampled on a grid that holds T/2 and T, where the peaks are exactly F0 (at
 * T/2) and S0 (at T). Its absorbed energy, the integral of F ds, is pi F0 S0 / 4 (with
 * theta = pi t / T: F0 S0 / 2 times the integral of sin^2 over 0..pi, which is pi/2), so its
 * efficiency E / (F_max s_max) is pi / 4; a rectangular diagram's is 1 and a linear spring's
 * 1/2. The peaks are sampled exactly and the efficiency is one division and one product of
 * them: the checks allow a few units in the last place. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"

#include <string.h>

#include "metrics.h"

#define PI   3.14159265358979323846
#define ULPS (4 * 2.220446049250313e-16) /* relative: a few roundings */
#define F0   250e3                       /* N */
#define S0   0.42                        /* m */
#define T    0.2                         /* s */
#define N    401                         /* samples: t = T k / (N - 1), T/2 at k = 200 */

static double time_at(int k)
{
    return T * k / (N - 1);
}

/* The half-sine impact fed sample by sample, as a model's sample hook feeds its metrics. */
static void half_sine(struct metrics *m)
{
    metrics_clear(m);
    for (int k = 0; k < N; k++) {
        double t = time_at(k), theta = PI * k / (N - 1);
        /* theta is pi/2 and pi exactly there (a halving), where sin is 1 and cos -1 exactly */
        double f = F0 * sin(theta), s = S0 * (1.0 - cos(theta)) / 2.0;
        metrics_peak(m, METRIC_MAX_STRUT_FORCE, METRIC_TIME_MAX_STRUT_FORCE, f, t);
        metrics_peak(m, METRIC_MAX_STROKE, METRIC_TIME_MAX_STROKE, s, t);
        /* the tire: the same pulse, 1.1 times the strut's; the CG: the stroke and 0.08 m */
        metrics_peak(m, METRIC_MAX_TIRE_FORCE, METRIC_TIME_MAX_TIRE_FORCE, 1.1 * f, t);
        metrics_peak(m, METRIC_MAX_CG_DISPLACEMENT, METRIC_TIME_MAX_CG_DISPLACEMENT, s + 0.08 * s,
                     t);
        /* a lift ratio 1 + 0.2 cos(2 theta): largest 1.2 at 0 and pi, smallest 0.8 at pi/2 */
        double lift = 1.0 + 0.2 * cos(2.0 * theta);
        metrics_max(m, METRIC_LIFT_MAX_RATIO, lift);
        metrics_min(m, METRIC_LIFT_MIN_RATIO, lift);
    }
}

/* The peaks of the half-sine are F0 at T/2 and S0 at T, the lift ratio's extremes 1.2 and 0.8;
 * the efficiency of its load-stroke diagram is pi/4, the load factor the peak over the weight. */
static void a_half_sine_impact_has_its_closed_form_figures(void **state)
{
    (void)state;
    struct metrics m;
    half_sine(&m);
    const double *v = m.v;
    assert_true(v[METRIC_MAX_STRUT_FORCE] == F0);
    assert_true(v[METRIC_TIME_MAX_STRUT_FORCE] == time_at((N - 1) / 2));
    assert_true(v[METRIC_MAX_STROKE] == S0);
    assert_true(v[METRIC_TIME_MAX_STROKE] == T);
    assert_rel(v[METRIC_MAX_TIRE_FORCE], 1.1 * F0, ULPS);
    assert_true(v[METRIC_TIME_MAX_TIRE_FORCE] == time_at((N - 1) / 2));
    assert_rel(v[METRIC_MAX_CG_DISPLACEMENT], 1.08 * S0, ULPS);
    assert_near(v[METRIC_LIFT_MAX_RATIO], 1.2, ULPS);
    assert_near(v[METRIC_LIFT_MIN_RATIO], 0.8, ULPS);

    /* the energies in closed form: pi F0 S0 / 4 for the strut, and for the system the tire's
     * 1.1 F0 over the CG's 1.08 S0 */
    m.v[METRIC_STRUT_ENERGY] = PI * F0 * S0 / 4.0;
    m.v[METRIC_SYSTEM_ENERGY] = PI * (1.1 * F0) * (1.08 * S0) / 4.0;
    const double weight = 9400.0 * 9.80665; /* N, the paper's drop mass */
    metrics_finish(&m, weight);
    assert_rel(v[METRIC_STRUT_EFFICIENCY], PI / 4.0, ULPS);
    assert_rel(v[METRIC_SYSTEM_EFFICIENCY], PI / 4.0, ULPS);
    assert_rel(v[METRIC_LOAD_FACTOR], 1.1 * F0 / weight, ULPS);
}

/* A rectangular load-stroke diagram (the ideal absorber: F0 over the whole stroke) has the
 * efficiency 1, a linear spring's triangle (energy F0 S0 / 2) 1/2. */
static void the_efficiency_of_a_rectangle_is_one_and_of_a_triangle_one_half(void **state)
{
    (void)state;
    struct metrics m;
    metrics_clear(&m);
    m.v[METRIC_MAX_STRUT_FORCE] = F0;
    m.v[METRIC_MAX_STROKE] = S0;
    m.v[METRIC_MAX_TIRE_FORCE] = F0;
    m.v[METRIC_MAX_CG_DISPLACEMENT] = S0;
    m.v[METRIC_STRUT_ENERGY] = F0 * S0;
    m.v[METRIC_SYSTEM_ENERGY] = F0 * S0 / 2.0;
    metrics_finish(&m, F0 / 4.0);
    assert_rel(m.v[METRIC_STRUT_EFFICIENCY], 1.0, ULPS);
    assert_rel(m.v[METRIC_SYSTEM_EFFICIENCY], 0.5, ULPS);
    assert_rel(m.v[METRIC_LOAD_FACTOR], 4.0, ULPS);
    /* no energy (a figure not defined for the run): no efficiency */
    m.v[METRIC_STRUT_ENERGY] = NAN;
    metrics_finish(&m, F0);
    assert_true(isnan(m.v[METRIC_STRUT_EFFICIENCY]));
}

/* A peak is kept only when it exceeds the one held: on a plateau the first time is the peak's;
 * the first value is kept whatever it is; metrics_peak says when it kept one. */
static void a_peak_keeps_the_first_time_of_a_plateau(void **state)
{
    (void)state;
    struct metrics m;
    metrics_clear(&m);
    static const double f[] = {-3.0, 1.0, 2.0, 2.0, 1.0, 2.0};
    static const int kept[] = {1, 1, 1, 0, 0, 0};
    for (int k = 0; k < 6; k++)
        assert_int_equal(
            metrics_peak(&m, METRIC_MAX_TIRE_FORCE, METRIC_TIME_MAX_TIRE_FORCE, f[k], 0.1 * k),
            kept[k]);
    assert_true(m.v[METRIC_MAX_TIRE_FORCE] == 2.0);
    assert_true(m.v[METRIC_TIME_MAX_TIRE_FORCE] == 0.1 * 2);
    /* max and min keep their extremes, the first value whatever it is */
    metrics_max(&m, METRIC_ACTUATOR_TRAVEL, -1.0);
    metrics_min(&m, METRIC_LIFT_MIN_RATIO, 5.0);
    assert_true(m.v[METRIC_ACTUATOR_TRAVEL] == -1.0 && m.v[METRIC_LIFT_MIN_RATIO] == 5.0);
    metrics_max(&m, METRIC_ACTUATOR_TRAVEL, -2.0);
    metrics_min(&m, METRIC_LIFT_MIN_RATIO, 6.0);
    assert_true(m.v[METRIC_ACTUATOR_TRAVEL] == -1.0 && m.v[METRIC_LIFT_MIN_RATIO] == 5.0);
}

/* rebound = (d - cg) / d: the CG's rise from its maximum d back to cg, over d (docs/metrics.md);
 * not defined without a positive d. */
static void the_rebound_is_the_rise_over_the_maximum(void **state)
{
    (void)state;
    assert_rel(metrics_rebound(0.5, 0.4), 0.2, ULPS);
    assert_rel(metrics_rebound(0.5, -0.1), 1.2, ULPS); /* above the start */
    assert_true(metrics_rebound(0.5, 0.5) == 0.0);
    assert_true(isnan(metrics_rebound(0.0, 0.0)));
    assert_true(isnan(metrics_rebound(0.0, -0.1))); /* not a division by zero */
    assert_true(isnan(metrics_rebound(-0.1, 0.0)));
    assert_true(isnan(metrics_rebound(NAN, 0.0)));
}

/* metrics_clear leaves every figure undefined (NAN), and every metric has a key, a unit and
 * a label, the keys all different, each found again by metrics_find; an unknown key is -1. */
static void every_metric_has_its_key_unit_and_label(void **state)
{
    (void)state;
    struct metrics m;
    memset(&m, 0, sizeof m);
    metrics_clear(&m);
    for (int i = 0; i < METRIC_COUNT; i++) {
        assert_true(isnan(m.v[i]));
        const struct metric_info *k = &metric_info[i];
        if (!k->key || !k->unit || !k->label || !*k->key || !*k->unit || !*k->label)
            fail_msg("metric %d lacks its key, unit or label", i);
        assert_int_equal(metrics_find(k->key), i);
        for (int j = 0; j < i; j++)
            if (strcmp(metric_info[j].key, k->key) == 0) fail_msg("two metrics '%s'", k->key);
    }
    assert_int_equal(metrics_find("peak"), -1);
    assert_int_equal(metrics_find(""), -1);
    assert_int_equal(metrics_find("max_stroke"), METRIC_MAX_STROKE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_half_sine_impact_has_its_closed_form_figures),
        cmocka_unit_test(the_efficiency_of_a_rectangle_is_one_and_of_a_triangle_one_half),
        cmocka_unit_test(a_peak_keeps_the_first_time_of_a_plateau),
        cmocka_unit_test(the_rebound_is_the_rise_over_the_maximum),
        cmocka_unit_test(every_metric_has_its_key_unit_and_label),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
