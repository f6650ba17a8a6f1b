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
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "drop.h"
#include "fixture.h"
#include "model.h"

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
    if (drop_run(g, rig, DROP_RIG, &c, o, r)) fail_msg("rig run failed: %s", r->message);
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
        if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &a)) fail_msg("%s", a.message);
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
    assert_int_equal(drop_run(&g, &rig, DROP_RIG, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "strut.fore_aft.stiffness"));
    drop_result_free(&r);
    /* and the vertical models refuse an attitude */
    c.horizontal_speed = 0.0;
    c.attitude = 0.1;
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "attitude"));
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
}

/* The rig model's analytic Jacobian against central differences of its right-hand side, at
 * every output sample of real drops. The difference quotient D(h) of column c errs by
 * O(h^2) (truncation) plus eps |f| / h (rounding); D(2h) - D(h) = 3 c h^2 + ... measures the
 * first, so an entry passes within 2 |D(2h) - D(h)| + 8 eps max|f| / h. Where a stencil
 * straddles a kink of the force laws (contact, a pad, a stop, a table's knot) D(2h) and D(h)
 * disagree and the entry is not judged; elsewhere the bound is far tighter than 1e-3 of the
 * entry, and a copy of the Jacobian with one entry 1e-3 off must fail. */
enum { JNS = 9 }; /* the rig model's states */
struct jac_probe {
    const struct drop_result *r;
    double scale[JNS]; /* the largest force, over each row's mass */
    double bottom;     /* m, the piston's bottom stop */
    int states, tight, caught, modes[7];
    double worst; /* the largest error over its bound */
};

static int jac_mismatch(const double *ja, const double *jd, const double *tol, int n)
{
    int bad = 0;
    for (int i = 0; i < n * n; i++)
        if (fabs(ja[i] - jd[i]) > tol[i]) bad++;
    return bad;
}

static void probe_jacobian(void *u, double t, const double *y, const struct solver_problem *p)
{
    struct jac_probe *pr = u;
    assert_int_equal(p->n, JNS);
    /* a drop from touchdown starts on the tire's kink (delta = 0), where the Jacobian takes
     * the side of the branch and a central difference the mean of both: not compared */
    if (t == 0.0) return;
    double ja[JNS * JNS], jd[JNS * JNS], tol[JNS * JNS], f[6][JNS], yp[JNS];
    assert_int_equal(p->jac(t, y, ja, p->user), 0);
    for (int c = 0; c < JNS; c++) {
        double h = 1e-7 * (1.0 + fabs(y[c])), x[6];
        static const double k[6] = {1.0, -1.0, 2.0, -2.0, 0.5, -0.5};
        for (int s = 0; s < 6; s++) {
            memcpy(yp, y, sizeof yp);
            yp[c] += k[s] * h;
            x[s] = yp[c]; /* the step as taken, rounded */
            assert_int_equal(p->rhs(t, yp, f[s], p->user), 0);
        }
        for (int r = 0; r < JNS; r++) {
            double d[3];
            for (int s = 0; s < 3; s++)
                d[s] = (f[2 * s][r] - f[2 * s + 1][r]) / (x[2 * s] - x[2 * s + 1]);
            /* rounding: of f and of the forces inside it, over h/2 */
            double big = pr->scale[r];
            for (int s = 0; s < 6; s++)
                big = fmax(big, fabs(f[s][r]));
            jd[c * JNS + r] = d[0];
            tol[c * JNS + r] = 2.0 * (fabs(d[1] - d[0]) + 4.0 / 3.0 * fabs(d[0] - d[2])) +
                               16.0 * DBL_EPSILON * big / h;
        }
    }
    for (int i = 0; i < JNS * JNS; i++) {
        double err = fabs(ja[i] - jd[i]) / tol[i];
        if (tol[i] > 0.0 && err > pr->worst) pr->worst = err;
    }
    if (jac_mismatch(ja, jd, tol, JNS)) {
        for (int i = 0; i < JNS * JNS; i++)
            if (fabs(ja[i] - jd[i]) > tol[i])
                print_error("t = %.6f s: J(%d, %d) = %.15g, differences %.15g +- %.3g\n", t,
                            i % JNS, i / JNS, ja[i], jd[i], tol[i]);
        fail_msg("the rig model's Jacobian disagrees with its right-hand side at t = %g s", t);
    }
    /* the stroke's stiffness entry d S'' / d S, 1e-3 off: the bound must catch it */
    int e = 2 * JNS + 3;
    if (tol[e] < 1e-3 * fabs(ja[e])) {
        pr->tight++;
        ja[e] *= 1.0 + 1e-3;
        if (jac_mismatch(ja, jd, tol, JNS)) pr->caught++;
    }
    pr->states++;
    /* the modes this state is in, from the sample's own history row */
    const struct drop_history *hs = &pr->r->history;
    const double *row = hs->data + (hs->n - 1) * (size_t)hs->nch;
    assert_true(row[DROP_CH_TIME] == t);
    pr->modes[0] += row[DROP_CH_TIRE_DEFLECTION] > 0.0;      /* on the ground */
    pr->modes[1] += row[DROP_CH_TIRE_DEFLECTION] == 0.0;     /* in the air */
    pr->modes[2] += row[DROP_CH_LIFT] > 0.0;                 /* the pads pressed */
    pr->modes[3] += row[DROP_CH_PISTON_TRAVEL] == 0.0;       /* the piston on its top stop */
    pr->modes[4] += row[DROP_CH_PISTON_TRAVEL] > 0.0;        /* the piston pushed down */
    pr->modes[5] += fabs(row[DROP_CH_SLIP]) > 1e-3;          /* the wheel spinning up */
    pr->modes[6] += row[DROP_CH_PISTON_TRAVEL] > pr->bottom; /* on its bottom stop */
}

static void rig_jacobian_matches_central_differences_in_every_mode(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    load(&g, &rig);
    drop_options_default(&o);
    o.duration = 0.6;
    /* vertical from a start height (in the air, locked, then on the ground with the pads
     * pressed and the piston pushed down), vertical from touchdown, dragged: 60 m/s at
     * 6 degrees, the wheel spinning up, and (the last) with the actuators' stroke cut to
     * 0.3 m, the pistons landing on their bottom stops */
    struct drop_condition cs[] = {
        {.sink_speed = 3.0, .lift_ratio = 1.0}, /* from 0.2 m: o.start_height below */
        {.sink_speed = 2.0, .lift_ratio = 0.8},
        {.sink_speed = 3.0,
         .lift_ratio = 1.0,
         .horizontal_speed = 60.0,
         .attitude = 6.0 * M_PI / 180.0},
        {.sink_speed = 4.0, .lift_ratio = 1.0},
    };
    int total[7] = {0};
    size_t n = sizeof cs / sizeof cs[0];
    for (size_t i = 0; i < n; i++) {
        struct drop_result r;
        o.start_height = i == 0 ? 0.2 : 0.0;
        if (i == n - 1) rig.actuator.stroke = 0.3;
        /* ten drop weights: more than any force of these drops */
        double f = 10.0 * (g.sprung_mass + g.unsprung_mass) * DROP_G;
        struct jac_probe pr = {.r = &r,
                               .bottom = rig.actuator.stroke,
                               .scale = {[1] = f / g.sprung_mass,
                                         [3] = f / g.unsprung_mass,
                                         [5] = f / g.unsprung_mass,
                                         [7] = f / (rig.actuator.count * rig.actuator.rod_mass),
                                         [8] = f * g.tire.radius / rig.wheel_inertia}};
        struct drop_probe probe = {probe_jacobian, &pr};
        o.probe = &probe;
        run_rig(&g, &rig, cs[i], &o, &r);
        print_message("drop %zu: %d states, worst error %.3g of its bound, %d of %d with a "
                      "1e-3 error caught\n",
                      i, pr.states, pr.worst, pr.caught, pr.tight);
        assert_true(pr.states > 100);
        assert_true(pr.tight > pr.states * 9 / 10);
        assert_int_equal(pr.caught, pr.tight);
        for (int k = 0; k < 7; k++)
            total[k] += pr.modes[k];
        drop_result_free(&r);
    }
    for (int k = 0; k < 7; k++)
        if (total[k] < 10) fail_msg("mode %d seen at %d states only", k, total[k]);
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
        if (drop_run(&g, &rig, DROP_RIG, &c, &o, &r) && failed++ == 0)
            snprintf(first, sizeof first, "%.17g m/s: %s", c.sink_speed, r.message);
    }
    static const double sinks[] = {1.04, 1.16};
    for (int k = 0; k < 2; k++) {
        for (int i = 0; i <= 50; i += SWEEP_STRIDE) {
            struct drop_condition c = at(sinks[k]);
            c.lift_ratio = 0.5 + i * 0.01;
            runs++;
            if (drop_run(&g, &rig, DROP_RIG, &c, &o, &r) && failed++ == 0)
                snprintf(first, sizeof first, "%.17g m/s, N = %.17g: %s", c.sink_speed,
                         c.lift_ratio, r.message);
        }
    }
    if (failed) fail_msg("%d of %d runs failed, the first at %s", failed, runs, first);
    drop_result_free(&r);
    rig_free(&rig);
    gear_free(&g);
}

/* ---- what docs/model.md and docs/metrics.md say the rig model does, one test a rule ---- */

/* The paper's gear and rig with the caps at cap_gap, the default options. */
static void paper_setup(struct gear *g, struct rig *rig, struct drop_options *o, double cap_gap)
{
    load(g, rig);
    drop_options_default(o);
    rig->actuator.cap_gap = cap_gap;
}

static void paper_free(struct drop_result *r, struct gear *g, struct rig *rig)
{
    drop_result_free(r);
    gear_free(g);
    rig_free(rig);
}

static double hist(const struct drop_result *r, size_t k, int ch)
{
    return r->history.data[k * (size_t)r->history.nch + (size_t)ch];
}

/* A channel at time t, linear between the samples around it. */
static double hist_at(const struct drop_result *r, double t, int ch)
{
    size_t k = 1;
    while (k + 1 < r->history.n && hist(r, k, DROP_CH_TIME) < t)
        k++;
    double t0 = hist(r, k - 1, DROP_CH_TIME), t1 = hist(r, k, DROP_CH_TIME);
    double w = (t - t0) / (t1 - t0);
    return (1.0 - w) * hist(r, k - 1, ch) + w * hist(r, k, ch);
}

/* The trapezoidal integral of a(t) b'(t) dt, b' the channel db, over [t0, t1] of the samples. */
static double hist_work(const struct drop_result *r, int force, int velocity, double t0, double t1)
{
    double w = 0.0, tp = t0, fp = hist_at(r, t0, force) * hist_at(r, t0, velocity);
    for (size_t k = 0; k < r->history.n; k++) {
        double t = hist(r, k, DROP_CH_TIME);
        if (t <= t0) continue;
        if (t > t1) break;
        double f = hist(r, k, force) * hist(r, k, velocity);
        w += 0.5 * (f + fp) * (t - tp);
        tp = t;
        fp = f;
    }
    return w + 0.5 * (fp + hist_at(r, t1, force) * hist_at(r, t1, velocity)) * (t1 - tp);
}

/* docs/model.md, the start: with the caps below the basket's contact level and no release
 * height, the run starts 1 mm above the caps, -cap_gap + 1 mm above contact, at the speed of a
 * free fall that reaches V at contact; release_height reports that height. */
static void early_caps_start_the_run_1_mm_above_them(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, -0.05);
    o.duration = 0.02;
    run_rig(&g, &rig, at(5.0), &o, &r);
    assert_rel(r.metrics.v[METRIC_RELEASE_HEIGHT], 0.051, 1e-15);
    assert_rel(hist(&r, 0, DROP_CH_CG_DISPLACEMENT), -0.051, 1e-15);
    assert_rel(hist(&r, 0, DROP_CH_CG_VELOCITY), sqrt(25.0 - 2.0 * DROP_G * 0.051), 1e-15);
    assert_true(hist(&r, 0, DROP_CH_LIFT) == 0.0);
    paper_free(&r, &g, &rig);
}

/* docs/metrics.md: lift_work, system_energy and strut_energy are integrals from the first
 * contact to the maximum CG displacement, also when the caps are met first and the lift has
 * worked on the basket before contact (it was counted from the start of the run: 10 % more
 * here). */
static void the_energies_count_from_contact_when_the_caps_are_met_first(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, -0.05);
    o.rate = 20000.0;
    run_rig(&g, &rig, at(5.0), &o, &r);
    const double *v = r.metrics.v;
    double t0 = v[METRIC_TIME_CONTACT], t1 = v[METRIC_TIME_MAX_CG_DISPLACEMENT];
    assert_true(t0 > 0.0);
    assert_rel(v[METRIC_LIFT_WORK], hist_work(&r, DROP_CH_LIFT, DROP_CH_CG_VELOCITY, t0, t1), 1e-4);
    assert_rel(v[METRIC_SYSTEM_ENERGY],
               hist_work(&r, DROP_CH_TIRE_FORCE, DROP_CH_CG_VELOCITY, t0, t1), 1e-4);
    paper_free(&r, &g, &rig);
}

/* A release height below where the basket meets the caps would start the run on pads already
 * compressed (a force step of K_L z at the start that no rig can hold): refused, the field
 * named. At the caps' level it starts there. */
static void a_start_height_below_the_caps_is_refused(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, -0.05);
    o.keep_history = 0;
    struct drop_condition c = at(5.0);
    o.start_height = 0.01; /* a simulated fall, the virtual bench's */
    assert_int_equal(drop_run(&g, &rig, DROP_RIG, &c, &o, &r), -1);
    if (!strstr(r.message, "start height = 0.01 m") ||
        !strstr(r.message, "actuator.cap_gap = -0.05 m"))
        fail_msg("unexpected message: %s", r.message);
    drop_result_free(&r);
    o.start_height = 0.05;
    run_rig(&g, &rig, c, &o, &r);
    assert_true(r.metrics.v[METRIC_LIFT_CONTACT] > 0.0);
    paper_free(&r, &g, &rig);
}

/* docs/metrics.md: sink_speed_contact is the axle's vertical speed (the tire deflection's rate)
 * at the first contact. When the caps are met first the lift holds the basket back and the
 * unsprung mass, hanging on the top-out stop, arrives some 0.6 mm/s faster: the metric is its. */
static void the_sink_speed_at_contact_is_the_axles(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, -0.05);
    o.rate = 1e5;
    o.duration = 0.02;
    run_rig(&g, &rig, at(5.0), &o, &r);
    double tc = r.metrics.v[METRIC_TIME_CONTACT], vc = r.metrics.v[METRIC_SINK_SPEED_CONTACT];
    double axle = hist_at(&r, tc, DROP_CH_AXLE_VELOCITY),
           basket = hist_at(&r, tc, DROP_CH_CG_VELOCITY);
    assert_near(vc, axle, 5e-5);
    assert_true(fabs(axle - basket) > 4e-4);
    paper_free(&r, &g, &rig);
}

/* docs/model.md: the guides act over a simulated fall from a start height (the virtual bench's),
 * so the contact comes below the condition's V: (M_C + M_U) v_c^2 / 2 = (M_C + M_U) V^2 / 2 -
 * F_g H. Without guide friction it is V, to the integration's tolerance (rtol 1e-6 on a 1 m
 * fall). */
static void guide_friction_slows_a_simulated_fall(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, 0.0);
    o.keep_history = 0;
    struct drop_condition c = at(5.0);
    o.start_height = 1.0;
    run_rig(&g, &rig, c, &o, &r);
    double m = g.sprung_mass + g.unsprung_mass;
    assert_rel(r.metrics.v[METRIC_RELEASE_HEIGHT], 1.0, 1e-15);
    assert_rel(r.metrics.v[METRIC_SINK_SPEED_CONTACT],
               sqrt(25.0 - 2.0 * rig.guide_friction * 1.0 / m), 1e-5);
    assert_true(r.metrics.v[METRIC_SINK_SPEED_CONTACT] < 5.0 - 0.01);
    assert_true(r.metrics.v[METRIC_GUIDE_FRICTION_WORK] > rig.guide_friction * 1.0);
    drop_result_free(&r);
    rig.guide_friction = 0.0;
    run_rig(&g, &rig, c, &o, &r);
    assert_rel(r.metrics.v[METRIC_SINK_SPEED_CONTACT], 5.0, 1e-5); /* the solver's error */
    paper_free(&r, &g, &rig);
}

/* docs/model.md, Eq. 8: F_L = n (K_L z + C_L z') is the n pads' total, K_L and C_L each pad's;
 * z = 0 at the contact gives F_L = 0 there (lift_contact 0), and the damping term steps the
 * force to n C_L z' right after it. Checked at every sample while the pistons sit on their
 * top stop (y_L' = 0). */
static void the_pad_force_is_n_pads_and_steps_by_the_damping_at_contact(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, 0.0);
    o.rate = 1e4;
    o.duration = 0.01;
    run_rig(&g, &rig, at(5.0), &o, &r);
    int n = rig.actuator.count, checked = 0;
    double k = rig.actuator.pad_stiffness, cl = rig.actuator.pad_damping;
    assert_true(r.metrics.v[METRIC_LIFT_CONTACT] == 0.0);
    assert_true(hist(&r, 0, DROP_CH_LIFT) == 0.0);
    for (size_t i = 1; i < r.history.n && hist(&r, i, DROP_CH_PISTON_TRAVEL) == 0.0; i++) {
        double z = hist(&r, i, DROP_CH_CG_DISPLACEMENT), v = hist(&r, i, DROP_CH_CG_VELOCITY);
        assert_rel(hist(&r, i, DROP_CH_LIFT), n * (k * z + cl * v), 1e-12);
        checked++;
    }
    assert_true(checked >= 5);
    /* 0.1 ms after contact: the damping's step, n C_L V, and a little of the spring */
    assert_rel(hist(&r, 1, DROP_CH_LIFT), n * cl * 5.0, 0.05);
    paper_free(&r, &g, &rig);
}

/* docs/model.md, the actuators' top stop: a piston that comes back to its stop stays there
 * until the pads push harder than the air again, and then leaves it once more. With the caps
 * 50 mm early the basket bounces off them: the pistons leave at 5.6 ms, land at 0.61 s and leave
 * again at 0.91 s. */
static void a_piston_back_on_its_stop_leaves_it_again(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, -0.05);
    run_rig(&g, &rig, at(5.0), &o, &r);
    int on_stop = 1, leaves = 0, landings = 0;
    for (size_t i = 0; i < r.history.n; i++) {
        double y = hist(&r, i, DROP_CH_PISTON_TRAVEL);
        if (on_stop && y > 0.0) leaves++, on_stop = 0;
        if (!on_stop && y == 0.0) landings++, on_stop = 1;
    }
    assert_int_equal(leaves, 2);
    assert_int_equal(landings, 1);
    assert_true(r.metrics.v[METRIC_ENERGY_RESIDUAL] < 1e-4); /* the landing's loss is counted */
    paper_free(&r, &g, &rig);
}

/* docs/metrics.md: the maxima run from the first contact to the end of the run, not to the
 * maximum CG displacement: the stroke peaks after it, in both models (the axle is already
 * rising when the CG turns). */
static void the_maxima_run_over_the_whole_run(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    struct drop_options o;
    struct drop_result r;
    paper_setup(&g, &rig, &o, 0.0);
    o.keep_history = 0;
    run_rig(&g, &rig, at(5.0), &o, &r);
    assert_true(r.metrics.v[METRIC_TIME_MAX_STROKE] >
                r.metrics.v[METRIC_TIME_MAX_CG_DISPLACEMENT] + 0.005);
    drop_result_free(&r);
    struct drop_condition c = at(5.0);
    if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) fail_msg("%s", r.message);
    assert_true(r.metrics.v[METRIC_TIME_MAX_STROKE] >
                r.metrics.v[METRIC_TIME_MAX_CG_DISPLACEMENT] + 0.005);
    paper_free(&r, &g, &rig);
}

/* A run kept for its history only (the virtual rig's truth) records the same history, bit for
 * bit, as the full run, in the same steps, and no metric: the rig model and a two-mass one
 * (the model layer's samples serve both). */
static void a_history_only_run_records_the_full_runs_history(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    load(&g, &rig);
    static const enum drop_model models[] = {DROP_RIG, DROP_THEORETICAL};
    for (size_t i = 0; i < sizeof models / sizeof models[0]; i++) {
        const struct rig *rg = models[i] == DROP_RIG ? &rig : NULL;
        struct drop_options o;
        drop_options_default(&o);
        o.duration = 0.6;
        o.rate = 4000.0;
        struct drop_result full, only;
        struct drop_condition c = at(3.0);
        if (drop_run(&g, rg, models[i], &c, &o, &full)) fail_msg("%s", full.message);
        o.keep_history = DROP_HISTORY_ONLY;
        if (drop_run(&g, rg, models[i], &c, &o, &only)) fail_msg("%s", only.message);
        assert_true(full.history.n > 2000);
        assert_int_equal(only.history.n, full.history.n);
        assert_int_equal(only.history.nch, full.history.nch);
        assert_memory_equal(only.history.data, full.history.data,
                            full.history.n * (size_t)full.history.nch * sizeof *full.history.data);
        assert_int_equal(only.stats.steps, full.stats.steps);
        assert_int_equal(only.stats.rhs_evals, full.stats.rhs_evals);
        for (int k = 0; k < METRIC_COUNT; k++)
            assert_true(isnan(only.metrics.v[k]));
        drop_result_free(&full);
        drop_result_free(&only);
    }
    /* the reduced-mass drop iterates on a metric: refused, not run on NaN */
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = DROP_HISTORY_ONLY;
    struct drop_result r;
    struct drop_condition c = at(3.0);
    assert_int_equal(drop_run(&g, NULL, DROP_REDUCED_MASS, &c, &o, &r), -1);
    assert_non_null(strstr(r.message, "DROP_HISTORY_ONLY"));
    drop_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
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
        cmocka_unit_test(rig_jacobian_matches_central_differences_in_every_mode),
        cmocka_unit_test(every_rig_drop_of_a_fine_sweep_completes),
        cmocka_unit_test(a_history_only_run_records_the_full_runs_history),
        cmocka_unit_test(early_caps_start_the_run_1_mm_above_them),
        cmocka_unit_test(the_energies_count_from_contact_when_the_caps_are_met_first),
        cmocka_unit_test(a_start_height_below_the_caps_is_refused),
        cmocka_unit_test(the_sink_speed_at_contact_is_the_axles),
        cmocka_unit_test(guide_friction_slows_a_simulated_fall),
        cmocka_unit_test(the_pad_force_is_n_pads_and_steps_by_the_damping_at_contact),
        cmocka_unit_test(a_piston_back_on_its_stop_leaves_it_again),
        cmocka_unit_test(the_maxima_run_over_the_whole_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
