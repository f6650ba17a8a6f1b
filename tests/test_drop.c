/* Drop runs of the theoretical and reduced-mass models, each test named after the law it
 * checks: free fall, the energy balance, static equilibrium, an undamped linear analytic case,
 * convergence with the solver tolerance, and the limit where the reduced-mass drop must reduce
 * to the theoretical one. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "drop.h"
#include "fixture.h"
#include "rig.h"

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"

/* The sanitizer build runs some 20 times slower: it sweeps every tenth condition (and the
 * drops named), the release build every one. */
#ifdef __SANITIZE_ADDRESS__
#define SWEEP_STRIDE 10
#else
#define SWEEP_STRIDE 1
#endif

static void load_paper(struct gear *g)
{
    char err[512];
    int rc = fixture_paper_gear(g, err, sizeof err);
    if (rc) fail_msg("%s", err);
}

static void run_ok(const struct gear *g, enum drop_model m, struct drop_condition c,
                   const struct drop_options *o, struct drop_result *r)
{
    if (drop_run(g, NULL, m, &c, o, r)) fail_msg("run failed: %s", r->message);
}

static double rel(double a, double b)
{
    return fabs(a - b) / fabs(b);
}

static void free_fall_reaches_sqrt_2gh_at_contact(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r;
    load_paper(&g);
    drop_options_default(&o);
    o.keep_history = 0;
    o.rtol = 1e-9;        /* the law is exact: what is left is the solver's tolerance */
    o.start_height = 0.5; /* the fall simulated */
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 0.0, .lift_ratio = 0.0, .release_height = 0.5}, &o,
           &r);
    /* v = sqrt(2 g h) after t = sqrt(2 h / g): free fall, no lift before touchdown */
    assert_rel(r.metrics.v[METRIC_SINK_SPEED_CONTACT], sqrt(2 * DROP_G * 0.5), 1e-6);
    assert_rel(r.metrics.v[METRIC_TIME_CONTACT], sqrt(2 * 0.5 / DROP_G), 1e-6);
    /* from a height with a start speed, the contact speed is the sink speed asked for */
    o.start_height = 0.3;
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.3}, &o,
           &r);
    assert_rel(r.metrics.v[METRIC_SINK_SPEED_CONTACT], 5.0, 1e-6);
    drop_result_free(&r);
    gear_free(&g);
}

static void lift_acts_from_touchdown_only(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r;
    load_paper(&g);
    drop_options_default(&o);
    o.duration = 0.5;
    o.start_height = 0.2;
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 0.0, .lift_ratio = 1.0, .release_height = 0.2}, &o,
           &r);
    double tc = r.metrics.v[METRIC_TIME_CONTACT], weight = 9400 * DROP_G;
    for (size_t i = 0; i < r.history.n; i++) {
        const double *row = r.history.data + i * (size_t)r.history.nch;
        double t = row[DROP_CH_TIME];
        if (t < tc) {
            assert_near(row[DROP_CH_LIFT], 0.0, 0.0);
            /* free fall: x1' = g t */
            assert_near(row[DROP_CH_CG_VELOCITY], DROP_G * t, 1e-6);
        } else if (t > tc) {
            assert_near(row[DROP_CH_LIFT], weight, 1e-9 * weight); /* Eq. 7, N = 1 */
        }
    }
    assert_near(r.metrics.v[METRIC_LIFT], weight, 1e-9 * weight);
    drop_result_free(&r);
    gear_free(&g);
}

static void energy_balance_closes_within_0_1_percent(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r;
    load_paper(&g);
    drop_options_default(&o);
    o.keep_history = 0;
    /* kinetic + gravity - lift work = stored + dissipated, at every output sample */
    for (double v = 3.0; v <= 7.0; v += 1.0) {
        run_ok(&g, DROP_THEORETICAL,
               (struct drop_condition){.sink_speed = v, .lift_ratio = 1.0, .release_height = 0.0},
               &o, &r);
        assert_true(r.metrics.v[METRIC_ENERGY_RESIDUAL] < 1e-3);
    }
    o.start_height = 0.8;
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 0.0, .lift_ratio = 0.6, .release_height = 0.8}, &o,
           &r);
    assert_true(r.metrics.v[METRIC_ENERGY_RESIDUAL] < 1e-3);
    o.start_height = 0.0;
    run_ok(&g, DROP_REDUCED_MASS,
           (struct drop_condition){.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.0}, &o,
           &r);
    assert_true(r.metrics.v[METRIC_ENERGY_RESIDUAL] < 1e-3);
    /* with N = 1 the system energy is close to the impact energy 1/2 (M1 + M2) V^2 (docs/model.md:
     * 117.5 kJ at 5 m/s): the ground does that work plus M2's share of the fall */
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.0}, &o,
           &r);
    assert_rel(r.metrics.v[METRIC_SYSTEM_ENERGY], 0.5 * 9400 * 25.0, 0.03);
    drop_result_free(&r);
    gear_free(&g);
}

static void at_rest_the_air_force_carries_the_weight(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r;
    load_paper(&g);
    /* Friction regularised over 0.05 m/s acts as a strong viscous damper on the body mode,
     * which the quadratic oil damping alone leaves ringing for minutes; at rest it is zero,
     * so the equilibrium it settles to is the frictionless one. */
    g.strut.friction.seal = 0.06;
    g.strut.friction.velocity = 0.05;
    drop_options_default(&o);
    o.duration = 30.0;
    o.rate = 100.0;
    o.settle_velocity = 1e-5;
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 0.0, .lift_ratio = 0.0, .release_height = 0.0}, &o,
           &r);
    assert_true(r.metrics.v[METRIC_SETTLED] == 1.0);
    const double *last = r.history.data + (r.history.n - 1) * (size_t)r.history.nch;
    /* static equilibrium: F_a = M1 g on the sprung mass, F_t = (M1 + M2) g on the ground */
    assert_rel(last[DROP_CH_AIR_FORCE], 9200 * DROP_G, 1e-3);
    assert_rel(last[DROP_CH_TIRE_FORCE], 9400 * DROP_G, 1e-3);
    drop_result_free(&r);
    gear_free(&g);
}

/* Two masses on two linear springs, no damping, N = 0, from contact at speed V: the modal
 * solution of M x'' + K x = M g. */
struct modal {
    double w[2], phi2[2], a[2], b[2], x1s, x2s;
};

static struct modal modal_solution(double m1, double m2, double ks, double kt, double v)
{
    struct modal s;
    s.x2s = (m1 + m2) * DROP_G / kt;
    s.x1s = s.x2s + m1 * DROP_G / ks;
    /* M1 M2 w^4 - (ks M2 + (ks + kt) M1) w^2 + ks kt = 0 */
    double A = m1 * m2, B = -(ks * m2 + (ks + kt) * m1), C = ks * kt;
    double disc = sqrt(B * B - 4 * A * C);
    double w2[2] = {(-B - disc) / (2 * A), (-B + disc) / (2 * A)};
    for (int i = 0; i < 2; i++) {
        s.w[i] = sqrt(w2[i]);
        s.phi2[i] = (ks - w2[i] * m1) / ks; /* mode shape {1, phi2} */
    }
    /* u(0) = -x_s and u'(0) = {V, V}, solved for the modal amplitudes */
    double det = s.phi2[1] - s.phi2[0];
    s.a[0] = (-s.x1s * s.phi2[1] + s.x2s) / det;
    s.a[1] = (s.x1s * s.phi2[0] - s.x2s) / det;
    double c0 = (v * s.phi2[1] - v) / det, c1 = (v - v * s.phi2[0]) / det;
    s.b[0] = c0 / s.w[0];
    s.b[1] = c1 / s.w[1];
    return s;
}

static void modal_state(const struct modal *s, double t, double *x1, double *v1, double *x2)
{
    *x1 = s->x1s, *v1 = 0.0, *x2 = s->x2s;
    for (int i = 0; i < 2; i++) {
        double c = cos(s->w[i] * t), sn = sin(s->w[i] * t);
        *x1 += s->a[i] * c + s->b[i] * sn;
        *x2 += s->phi2[i] * (s->a[i] * c + s->b[i] * sn);
        *v1 += s->w[i] * (-s->a[i] * sn + s->b[i] * c);
    }
}

static void undamped_linear_springs_match_the_modal_solution(void **state)
{
    (void)state;
    const double m1 = 1000, m2 = 100, ks = 2e5, kt = 1e6, v = 3.0;
    struct gear g;
    memset(&g, 0, sizeof g);
    char err[256];
    snprintf(g.name, sizeof g.name, "linear");
    g.sprung_mass = m1;
    g.unsprung_mass = m2;
    g.strut.stroke = 2.0;
    g.strut.limit_stiffness = 1e8;
    g.strut.friction.velocity = 1e-3;
    g.strut.air.model = STRUT_AIR_CURVE;
    double sx[] = {0.0, 1.0}, sy[] = {0.0, ks}, tx[] = {0.0, 1.0}, ty[] = {0.0, kt};
    assert_int_equal(table_init(&g.strut.air.curve, 2, sx, sy, TABLE_LINEAR, err, sizeof err), 0);
    assert_int_equal(table_init(&g.tire.curve, 2, tx, ty, TABLE_LINEAR, err, sizeof err), 0);
    g.tire.count = 1;
    g.tire.radius = 0.3;
    g.tire.damping = 0.0;
    if (gear_check(&g, err, sizeof err)) fail_msg("%s", err);

    struct modal s = modal_solution(m1, m2, ks, kt, v);
    /* first zero of x1' by scanning then bisection; the tire stays on the ground and the
     * strut in compression up to it, so the linear solution holds */
    double t0 = 0.0, t1 = 0.0, x1, v1, x2, xs1, vs1, xs2;
    for (double t = 1e-4;; t += 1e-4) {
        modal_state(&s, t, &x1, &v1, &x2);
        assert_true(x2 > 0.0 && x1 - x2 >= 0.0);
        if (v1 < 0.0) {
            t1 = t;
            break;
        }
        t0 = t;
    }
    for (int i = 0; i < 100; i++) {
        double tm = 0.5 * (t0 + t1);
        modal_state(&s, tm, &xs1, &vs1, &xs2);
        if (vs1 > 0.0)
            t0 = tm;
        else
            t1 = tm;
    }
    modal_state(&s, t0, &x1, &v1, &x2);

    struct drop_options o;
    struct drop_result r;
    drop_options_default(&o);
    o.rtol = 1e-10;
    o.duration = 0.3;
    o.keep_history = 0;
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = v, .lift_ratio = 0.0, .release_height = 0.0}, &o,
           &r);
    assert_rel(r.metrics.v[METRIC_MAX_CG_DISPLACEMENT], x1, 1e-6);
    assert_true(fabs(r.metrics.v[METRIC_TIME_MAX_CG_DISPLACEMENT] - t0) < 1e-6);
    /* no damping, no lift: nothing dissipated, all of it comes back */
    assert_true(r.metrics.v[METRIC_ENERGY_RESIDUAL] < 1e-6);
    drop_result_free(&r);
    gear_free(&g);
}

static void figures_agree_between_rtol_1e6_or_1e5_and_1e9(void **state)
{
    (void)state;
    static const enum metric figures[] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                          METRIC_MAX_TIRE_FORCE,      METRIC_MAX_STRUT_FORCE,
                                          METRIC_SYSTEM_ENERGY,       METRIC_STRUT_ENERGY,
                                          METRIC_STRUT_EFFICIENCY,    METRIC_LOAD_FACTOR};
    struct gear g;
    struct drop_options lo, hi;
    struct drop_result a, b;
    load_paper(&g);
    drop_options_default(&lo);
    lo.keep_history = 0;
    hi = lo;
    hi.rtol = 1e-9;
    /* rtol 1e-6 (the default) as the issue asks, and 1e-5, each against rtol 1e-9 */
    const double tolerances[] = {1e-6, 1e-5};
    for (int k = 0; k < 2; k++) {
        lo.rtol = tolerances[k];
        for (double v = 3.0; v <= 8.0; v += 1.0) {
            run_ok(
                &g, DROP_THEORETICAL,
                (struct drop_condition){.sink_speed = v, .lift_ratio = 1.0, .release_height = 0.0},
                &lo, &a);
            run_ok(
                &g, DROP_THEORETICAL,
                (struct drop_condition){.sink_speed = v, .lift_ratio = 1.0, .release_height = 0.0},
                &hi, &b);
            for (size_t i = 0; i < sizeof figures / sizeof figures[0]; i++) {
                double x = a.metrics.v[figures[i]], y = b.metrics.v[figures[i]];
                if (rel(x, y) >= 1e-3)
                    fail_msg("%s at %g m/s: %g (rtol %g) against %g (rtol 1e-9)",
                             metric_info[figures[i]].key, v, x, lo.rtol, y);
            }
        }
    }
    drop_result_free(&a);
    drop_result_free(&b);
    gear_free(&g);
}

static void reduced_mass_without_lift_is_the_theoretical_free_drop(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result a, b;
    load_paper(&g);
    drop_options_default(&o);
    o.keep_history = 0;
    /* N = 0: W_e = W, the reduced-mass drop is the theoretical drop without lift */
    run_ok(&g, DROP_REDUCED_MASS,
           (struct drop_condition){.sink_speed = 5.0, .lift_ratio = 0.0, .release_height = 0.0}, &o,
           &a);
    run_ok(&g, DROP_THEORETICAL,
           (struct drop_condition){.sink_speed = 5.0, .lift_ratio = 0.0, .release_height = 0.0}, &o,
           &b);
    assert_rel(a.metrics.v[METRIC_EFFECTIVE_MASS], 9400.0, 1e-12);
    for (int m = METRIC_MAX_CG_DISPLACEMENT; m <= METRIC_STRUT_ENERGY; m++)
        assert_rel(a.metrics.v[m], b.metrics.v[m], 1e-9);
    drop_result_free(&a);
    drop_result_free(&b);
    gear_free(&g);
}

static void reduced_mass_converges_on_the_cfr_23_725_formula(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r;
    load_paper(&g);
    drop_options_default(&o);
    o.keep_history = 0;
    const double v = 5.0, n = 1.0, w = 9400 * DROP_G, h = v * v / (2 * DROP_G);
    run_ok(&g, DROP_REDUCED_MASS,
           (struct drop_condition){.sink_speed = v, .lift_ratio = n, .release_height = 0.0}, &o,
           &r);
    double d = r.metrics.v[METRIC_MAX_CG_DISPLACEMENT];
    double we = w * (h + (1 - n) * d) / (h + d);
    /* the fixed point: the d the effective mass was computed with is the d it produces */
    assert_rel(r.metrics.v[METRIC_EFFECTIVE_MASS] * DROP_G, we, 1e-5);
    assert_true(r.metrics.v[METRIC_EFFECTIVE_MASS_ITERATIONS] > 1);
    /* energy absorbed to the maximum displacement equals the lifted aircraft's:
     * W_e (h + d) = W (h + (1 - N) d), i.e. the drop mass's kinetic and potential energy */
    double absorbed = r.metrics.v[METRIC_DROP_MASS] * (0.5 * v * v + DROP_G * d);
    assert_rel(absorbed, w * (h + (1 - n) * d), 1e-5);
    drop_result_free(&r);
    gear_free(&g);
}

static void bad_conditions_are_refused_with_the_parameter(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r;
    load_paper(&g);
    drop_options_default(&o);
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.2, .release_height = 0.0};
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "lift_ratio = 1.2: expected 0 to 1 (Eq. 10"));
    c = (struct drop_condition){.sink_speed = 3.0, .lift_ratio = 1.0, .release_height = 25.0};
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "release_height = 25 m: expected 0 to 20 m"));
    c = (struct drop_condition){.sink_speed = 3.0, .lift_ratio = 1.0, .drop_mass = 100.0};
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "drop_mass = 100 kg: not above the unsprung mass"));
    o.rtol = 1.0;
    c = (struct drop_condition){.sink_speed = 3.0, .lift_ratio = 1.0};
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "rtol = 1: expected 1e-12 to 1e-2"));
    drop_options_default(&o);
    /* a simulated fall from 5 m does not reach the platform in 0.2 s: a failed run, saying why */
    o.duration = 0.2;
    o.start_height = 5.0;
    c = (struct drop_condition){.sink_speed = 0.0, .lift_ratio = 1.0, .release_height = 5.0};
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_true(r.failed);
    assert_non_null(strstr(r.message, "no contact within the duration of 0.2 s"));
    drop_result_free(&r);
    gear_free(&g);
}

/* One entry point for every model: the registry names each model once (drop_model_name and
 * drop_model_parse agree on all of them), and drop_run takes a rig exactly for the rig model,
 * refusing any other pairing, or a model it does not know, with a message naming it. */
static double half_lift(void *user, double t, int *failed, char *message)
{
    (void)user, (void)t, (void)failed, (void)message;
    return 0.5;
}

static void every_model_is_named_and_takes_a_rig_only_if_it_is_the_rig_model(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig = {0}; /* never read: each pairing below is refused before a run */
    struct drop_options o;
    struct drop_result r;
    for (int m = 0; m < DROP_MODEL_COUNT; m++) {
        enum drop_model back = DROP_MODEL_COUNT;
        assert_int_equal(drop_model_parse(drop_model_name((enum drop_model)m), &back), 0);
        assert_int_equal(back, m);
    }
    assert_string_equal(drop_model_name(DROP_MODEL_COUNT), "?");
    assert_string_equal(drop_model_label(DROP_THEORETICAL), "Theoretical simulation");
    assert_string_equal(drop_model_label(DROP_RIG), "Drop simulation");
    assert_true(drop_model_takes_rig(DROP_RIG) && drop_model_takes_attitude(DROP_RIG));
    assert_false(drop_model_takes_rig(DROP_REDUCED_MASS) ||
                 drop_model_takes_attitude(DROP_REDUCED_MASS));
    assert_false(drop_model_takes_rig(DROP_MODEL_COUNT));
    load_paper(&g);
    drop_options_default(&o);
    struct drop_condition c = {.sink_speed = 3.0, .lift_ratio = 1.0};
    assert_int_equal(drop_run(&g, &rig, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "a rig given to the theoretical model"));
    assert_int_equal(drop_run(&g, &rig, DROP_REDUCED_MASS, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "a rig given to the reduced-mass model"));
    assert_int_equal(drop_run(&g, NULL, DROP_RIG, &c, &o, &r), -1);
    assert_true(r.failed);
    assert_non_null(strstr(r.message, "the rig model needs a rig"));
    assert_int_equal(drop_run(&g, NULL, DROP_MODEL_COUNT, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "model = 3: expected one of enum drop_model, 0 to 2"));
    char list[256];
    assert_string_equal(drop_model_list(list, sizeof list), "theoretical, reduced-mass or rig");
    /* a lift law is the theoretical model's alone: the reduced-mass drop took one and counted
     * the lift twice (its effective mass already stands for it) */
    assert_true(drop_model_takes_lift_law(DROP_THEORETICAL));
    assert_false(drop_model_takes_lift_law(DROP_REDUCED_MASS) ||
                 drop_model_takes_lift_law(DROP_RIG));
    o.lift_law = half_lift;
    assert_int_equal(drop_run(&g, NULL, DROP_REDUCED_MASS, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "a lift law is for the theoretical model"));
    drop_result_free(&r);
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), 0);
    drop_result_free(&r);
    gear_free(&g);
}

/* The drop at 1.6600000000000006 m/s, a fine sweep as a campaign's dt.range(1, 7, 0.003) makes
 * it, then lift ratios 0.5 to 1 at a few sink speeds: no valid drop fails. An event function
 * exactly zero at an event and just after it (the axle velocity, a difference of two states,
 * at t = 0.3128 s of the 1.6600000000000006 m/s drop) stopped such runs. */
static void every_drop_of_a_fine_sweep_completes(void **state)
{
    (void)state;
    struct gear g;
    struct drop_options o;
    struct drop_result r = {0};
    load_paper(&g);
    drop_options_default(&o);
    o.keep_history = 0;
    struct drop_condition c = {.sink_speed = 1.6600000000000006, .lift_ratio = 1.0};
    run_ok(&g, DROP_THEORETICAL, c, &o, &r);
    int failed = 0, runs = 0;
    char first[600] = "";
    for (int i = 0; i <= 2000; i += SWEEP_STRIDE) {
        c = (struct drop_condition){.sink_speed = 1.0 + i * 0.003, .lift_ratio = 1.0};
        runs++;
        if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r) && failed++ == 0)
            snprintf(first, sizeof first, "%.17g m/s: %s", c.sink_speed, r.message);
    }
    static const double sinks[] = {1.05, 1.11, 1.19};
    for (int k = 0; k < 3; k++) {
        for (int i = 0; i <= 250; i += SWEEP_STRIDE) {
            c = (struct drop_condition){.sink_speed = sinks[k], .lift_ratio = 0.5 + i * 0.002};
            runs++;
            if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r) && failed++ == 0)
                snprintf(first, sizeof first, "%.17g m/s, N = %.17g: %s", c.sink_speed,
                         c.lift_ratio, r.message);
        }
    }
    if (failed) fail_msg("%d of %d runs failed, the first at %s", failed, runs, first);
    drop_result_free(&r);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(free_fall_reaches_sqrt_2gh_at_contact),
        cmocka_unit_test(lift_acts_from_touchdown_only),
        cmocka_unit_test(energy_balance_closes_within_0_1_percent),
        cmocka_unit_test(at_rest_the_air_force_carries_the_weight),
        cmocka_unit_test(undamped_linear_springs_match_the_modal_solution),
        cmocka_unit_test(figures_agree_between_rtol_1e6_or_1e5_and_1e9),
        cmocka_unit_test(reduced_mass_without_lift_is_the_theoretical_free_drop),
        cmocka_unit_test(reduced_mass_converges_on_the_cfr_23_725_formula),
        cmocka_unit_test(bad_conditions_are_refused_with_the_parameter),
        cmocka_unit_test(every_model_is_named_and_takes_a_rig_only_if_it_is_the_rig_model),
        cmocka_unit_test(every_drop_of_a_fine_sweep_completes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
