/* The rig model (Eq. 8-16), each test named after the law it checks: the limit where it must
 * reduce to the theoretical model, the energy balance with the actuators' and the frictions'
 * work, the wheel's spin-up and its friction work, the pre-spin that removes it, the gas law
 * that reduces to Eq. 10, the set-point of Eq. 16, a lift that acts before contact, and the
 * refusals of bad rig files. */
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

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"
#define PAPER_RIG  DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua"

/* The sanitizer build runs some 20 times slower: it sweeps every tenth condition (and the
 * drops named), the release build every one. */
#ifdef __SANITIZE_ADDRESS__
#define SWEEP_STRIDE 10
#else
#define SWEEP_STRIDE 1
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static void load(struct gear *g, struct rig *rig)
{
    char err[1024];
    if (fixture_paper_gear(g, err, sizeof err)) fail_msg("%s", err);
    if (rig && fixture_paper_rig(rig, err, sizeof err)) fail_msg("%s", err);
}

static void run_rig(const struct gear *g, const struct rig *rig, struct drop_condition c,
                    const struct drop_options *o, struct drop_result *r)
{
    if (drop_run_rig(g, rig, &c, o, r)) fail_msg("rig run failed: %s", r->message);
}

static struct drop_condition at(double sink_speed)
{
    return (struct drop_condition){.sink_speed = sink_speed, .lift_ratio = 1.0};
}

/* The rig of the limit case: a constant air force (Eq. 10), a piston of 20 g on a pad of
 * 1 GN/m, critically damped, no guide friction. */
static void ideal_rig(struct rig *r)
{
    memset(r, 0, sizeof *r);
    snprintf(r->name, sizeof r->name, "ideal");
    r->actuator.count = 4;
    r->actuator.radius = 0.1;
    r->actuator.rod_mass = 0.005;
    r->actuator.stroke = 1.0;
    r->actuator.stop_stiffness = 1e8;
    r->actuator.polytropic = 1.4;
    r->actuator.pad_stiffness = 2.5e8;
    r->actuator.pad_damping = 2.0 * sqrt(2.5e8 * 0.005);
    r->guide_velocity = 1e-3;
    r->platform_friction = 0.8;
    r->wheel_inertia = 1.5;
    char err[256];
    if (rig_check(r, err, sizeof err)) fail_msg("%s", err);
}

static void stiff_massless_rig_reduces_to_the_theoretical_model(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    load(&g, NULL);
    ideal_rig(&rig);
    drop_options_default(&o);
    o.keep_history = 0;
    static const enum metric figures[] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                          METRIC_MAX_TIRE_FORCE, METRIC_SYSTEM_ENERGY,
                                          METRIC_STRUT_ENERGY};
    for (double v = 4.0; v <= 7.0; v += 1.0) {
        struct drop_result a, b;
        struct drop_condition c = at(v);
        if (drop_run(&g, DROP_THEORETICAL, &c, &o, &a)) fail_msg("%s", a.message);
        run_rig(&g, &rig, c, &o, &b);
        /* the bound: the figures of Tables 3-4 within 0.5 % */
        for (size_t i = 0; i < sizeof figures / sizeof figures[0]; i++)
            assert_rel(b.metrics.v[figures[i]], a.metrics.v[figures[i]], 0.005);
        drop_result_free(&a);
        drop_result_free(&b);
    }
    gear_free(&g);
}

static void energy_balance_closes_with_actuator_and_friction_work(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    load(&g, &rig);
    drop_options_default(&o);
    o.keep_history = 0;
    /* the paper's rig with its gas law and guide friction, the wheel dragged at 30 m/s and
     * the strut pitched 5 degrees: every term of the balance is at work */
    struct drop_condition c = at(5.0);
    c.horizontal_speed = 30.0;
    c.attitude = 5.0 * M_PI / 180.0;
    run_rig(&g, &rig, c, &o, &r);
    double vc = r.metrics.v[METRIC_SINK_SPEED_CONTACT], d = r.metrics.v[METRIC_MAX_CG_DISPLACEMENT];
    double eref = 0.5 * 9400.0 * vc * vc + 9400.0 * DROP_G * d;
    /* the law: at every sample, kinetic + gravity + stored = dissipated + work done, to 0.1 % */
    assert_true(r.metrics.v[METRIC_ENERGY_RESIDUAL] < 1e-3);
    /* and the terms are large enough that leaving one out would break it */
    assert_true(r.metrics.v[METRIC_PLATFORM_FRICTION_WORK] > 1e-2 * eref);
    assert_true(r.metrics.v[METRIC_GUIDE_FRICTION_WORK] > 2e-3 * eref);
    assert_true(r.metrics.v[METRIC_ACTUATOR_TRAVEL] > 0.3);
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
}

/* A rigid axle (stiff fore-aft), a constant rolling radius: the textbook spin-up. */
static void spin_up_rig(struct rig *rig, struct gear *g)
{
    rig->radius_rule = RIG_RADIUS_UNLOADED;
    g->strut.fore_aft.stiffness = 1e9;
    g->strut.fore_aft.damping = 2.0 * sqrt(1e9 * g->unsprung_mass);
}

static void wheel_spins_up_to_rolling_and_friction_takes_half_i_omega_squared(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    load(&g, &rig);
    spin_up_rig(&rig, &g);
    drop_options_default(&o);
    o.duration = 0.3;
    struct drop_condition c = at(5.0);
    c.horizontal_speed = 20.0;
    run_rig(&g, &rig, c, &o, &r);
    const struct drop_history *h = &r.history;
    const double *last = h->data + (h->n - 1) * (size_t)h->nch;
    double omega = 20.0 / g.tire.radius;
    /* rolling at the end: omega R = V_L (the axle barely moves fore and aft) */
    assert_rel(last[DROP_CH_WHEEL_SPEED], omega, 0.005);
    assert_true(r.metrics.v[METRIC_SPIN_UP_TIME] > 0.0 && r.metrics.v[METRIC_SPIN_UP_TIME] < 0.1);
    /* A wheel brought from rest to omega by sliding friction on a ground moving at V = omega R
     * loses to friction exactly the kinetic energy it gains: 1/2 I omega^2. */
    assert_rel(r.metrics.v[METRIC_PLATFORM_FRICTION_WORK], 0.5 * rig.wheel_inertia * omega * omega,
               0.02);
    /* the drag load: at most the peak friction coefficient times the tire force */
    assert_true(r.metrics.v[METRIC_MAX_DRAG_LOAD] <=
                rig.platform_friction * r.metrics.v[METRIC_MAX_TIRE_FORCE] * 1.0001);
    /* the spin-up's angular impulse I omega = integral of D R dt needs a drag of at least
     * I omega / (R t_spin) on average, and the peak is above the mean */
    assert_true(r.metrics.v[METRIC_MAX_DRAG_LOAD] >=
                rig.wheel_inertia * omega / (g.tire.radius * r.metrics.v[METRIC_SPIN_UP_TIME]));
    double drag = r.metrics.v[METRIC_MAX_DRAG_LOAD];
    drop_result_free(&r);

    /* pre-spun to the rolling speed: no slip, no spin-up, no drag */
    rig.prespin = 1.0;
    run_rig(&g, &rig, c, &o, &r);
    assert_true(isnan(r.metrics.v[METRIC_SPIN_UP_TIME]));
    assert_true(r.metrics.v[METRIC_MAX_DRAG_LOAD] < 1e-6 * drag);
    assert_true(r.metrics.v[METRIC_PLATFORM_FRICTION_WORK] < 1e-6);
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
}

static void gas_law_with_a_large_tank_reduces_to_eq_10(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig, constant;
    struct drop_options o;
    struct drop_result a, b;
    load(&g, &rig);
    rig_copy(&constant, &rig);
    constant.actuator.volume = 0.0; /* Eq. 10 */
    drop_options_default(&o);
    run_rig(&g, &constant, at(5.0), &o, &a);
    rig.actuator.tank_volume = 1e5; /* m3: the piston's 0.06 m3 sweep changes p by 1e-6 */
    run_rig(&g, &rig, at(5.0), &o, &b);
    assert_rel(b.metrics.v[METRIC_MAX_TIRE_FORCE], a.metrics.v[METRIC_MAX_TIRE_FORCE], 1e-4);
    assert_rel(b.metrics.v[METRIC_MAX_CG_DISPLACEMENT], a.metrics.v[METRIC_MAX_CG_DISPLACEMENT],
               1e-4);
    drop_result_free(&b);

    /* the paper's tank: p (V0 - A y)^n = p0 V0^n at every sample, in absolute pressure */
    rig.actuator.tank_volume = 4.0;
    run_rig(&g, &rig, at(5.0), &o, &b);
    double area = 4 * M_PI * 0.01, v0 = 4 * rig.actuator.volume + 4.0;
    double p0 = b.metrics.v[METRIC_LIFT_PRESSURE] + 101325.0;
    for (size_t i = 0; i < b.history.n; i += 50) {
        const double *row = b.history.data + i * (size_t)b.history.nch;
        double y = row[DROP_CH_PISTON_TRAVEL];
        double expect = p0 * pow(v0 / (v0 - area * y), rig.actuator.polytropic) - 101325.0;
        assert_rel(row[DROP_CH_ACTUATOR_PRESSURE], expect, 1e-12);
    }
    drop_result_free(&a);
    drop_result_free(&b);
    gear_free(&g);
    rig_free(&rig);
    rig_free(&constant);
}

static void eq_16_gives_the_set_point_pressure(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    load(&g, &rig);
    drop_options_default(&o);
    o.keep_history = 0;
    run_rig(&g, &rig, at(5.0), &o, &r);
    /* T = n p pi R^2 = N (M_C + M_U) g with n = 4, R = 0.1 m, N = 1, 9400 kg */
    double p = 9400.0 * DROP_G / (4.0 * M_PI * 0.1 * 0.1);
    assert_rel(r.metrics.v[METRIC_LIFT_PRESSURE], p, 1e-12);
    assert_rel(r.metrics.v[METRIC_LIFT_SETPOINT_RATIO], 1.0, 1e-12);
    drop_result_free(&r);
    /* a pressure set on the rig is kept, and the ratio it makes is reported */
    rig.lift_pressure = 0.5e6;
    run_rig(&g, &rig, at(5.0), &o, &r);
    assert_rel(r.metrics.v[METRIC_LIFT_PRESSURE], 0.5e6, 1e-12);
    assert_rel(r.metrics.v[METRIC_LIFT_SETPOINT_RATIO], 0.5e6 / p, 1e-12);
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
}

static void caps_met_before_contact_slow_the_sink_speed(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    load(&g, &rig);
    drop_options_default(&o);
    o.keep_history = 0;
    rig.actuator.cap_gap = -0.05;
    rig.guide_friction = 0.0;
    run_rig(&g, &rig, at(5.0), &o, &r);
    /* With N = 1 the lift carries the weight once the caps are met: over the last 50 mm the
     * body stops gaining the 2 g h of its free fall, v^2 = V^2 - 2 g 0.05 (the pads' rise and
     * the pistons' pick-up move it by a few tenths of a per cent). */
    double expect = sqrt(25.0 - 2.0 * DROP_G * 0.05);
    assert_rel(r.metrics.v[METRIC_SINK_SPEED_CONTACT], expect, 0.01);
    assert_true(r.metrics.v[METRIC_LIFT_CONTACT] > 0.5 * 9400.0 * DROP_G);
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
}

static void a_dragged_wheel_needs_the_fore_aft_stiffness(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    load(&g, &rig);
    g.strut.fore_aft.stiffness = 0.0;
    drop_options_default(&o);
    struct drop_condition c = at(5.0);
    c.horizontal_speed = 10.0;
    assert_int_equal(drop_run_rig(&g, &rig, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "strut.fore_aft.stiffness"));
    drop_result_free(&r);
    /* and the vertical models refuse an attitude */
    c.horizontal_speed = 0.0;
    c.attitude = 0.1;
    assert_int_equal(drop_run(&g, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "attitude"));
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
}

/* The rig model over a sweep of sink speeds and lift ratios, and the drops at 1.627 m/s (found
 * by a sweep in 0.003 m/s steps) and 1.6600000000000006 m/s: no valid drop fails (an event
 * function exactly zero at an event and just after it stopped such runs). */
static void every_rig_drop_of_a_fine_sweep_completes(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r = {0};
    load(&g, &rig);
    drop_options_default(&o);
    o.keep_history = 0;
    run_rig(&g, &rig, at(1.627), &o, &r);
    run_rig(&g, &rig, at(1.6600000000000006), &o, &r);
    int failed = 0, runs = 0;
    char first[600] = "";
    for (int i = 0; i <= 1000; i += SWEEP_STRIDE) {
        struct drop_condition c = at(1.0 + i * 0.006);
        runs++;
        if (drop_run_rig(&g, &rig, &c, &o, &r) && failed++ == 0)
            snprintf(first, sizeof first, "%.17g m/s: %s", c.sink_speed, r.message);
    }
    static const double sinks[] = {1.04, 1.16};
    for (int k = 0; k < 2; k++) {
        for (int i = 0; i <= 50; i += SWEEP_STRIDE) {
            struct drop_condition c = at(sinks[k]);
            c.lift_ratio = 0.5 + i * 0.01;
            runs++;
            if (drop_run_rig(&g, &rig, &c, &o, &r) && failed++ == 0)
                snprintf(first, sizeof first, "%.17g m/s, N = %.17g: %s", c.sink_speed,
                         c.lift_ratio, r.message);
        }
    }
    if (failed) fail_msg("%d of %d runs failed, the first at %s", failed, runs, first);
    drop_result_free(&r);
    rig_free(&rig);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(stiff_massless_rig_reduces_to_the_theoretical_model),
        cmocka_unit_test(energy_balance_closes_with_actuator_and_friction_work),
        cmocka_unit_test(wheel_spins_up_to_rolling_and_friction_takes_half_i_omega_squared),
        cmocka_unit_test(gas_law_with_a_large_tank_reduces_to_eq_10),
        cmocka_unit_test(eq_16_gives_the_set_point_pressure),
        cmocka_unit_test(caps_met_before_contact_slow_the_sink_speed),
        cmocka_unit_test(a_dragged_wheel_needs_the_fore_aft_stiffness),
        cmocka_unit_test(every_rig_drop_of_a_fine_sweep_completes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
