/* The solver wrapper (core/solver.c) on problems whose solution is known in closed form:
 * exponential decay y' = -k y, y(0) = 1, whose solution is exp(-k t), with the quadrature
 * q' = y, q(t) = (1 - exp(-k t)) / k, and the event y = 1/2 at t = ln 2 / k.
 *
 * Tolerances: CVODE keeps each step's local error within rtol |y| + atol (by its estimate of
 * it). On y' = -k y a step's error is damped afterwards as y itself is, so after n steps the
 * error is at most the sum of the n local bounds, n (rtol |y| + atol); the checks allow twice
 * that (the local error is an estimate), and the tighter rtol must give the smaller error
 * (rtol reaches CVODE). The integral q carries the same relative error, over the 1/k of its
 * scale. An event's time is off by the state's error there over the slope |y'| = k/2. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"

#include <string.h>

#include "solver.h"

#define K    10.0 /* 1/s, the decay rate */
#define ATOL 1e-12

struct decay {
    int rhs_calls, fail_at; /* fail_at > 0: the rhs fails (fatal) from that call on */
    long jac_calls;
    int flat_event; /* a second event function, max(0, y - 1/2): zero from the event on */
};

static int rhs(double t, const double *y, double *ydot, void *user)
{
    (void)t;
    struct decay *d = user;
    if (d->fail_at > 0 && ++d->rhs_calls >= d->fail_at) return -1;
    ydot[0] = -K * y[0];
    return 0;
}

static int jac(double t, const double *y, double *j, void *user)
{
    (void)t, (void)y;
    ((struct decay *)user)->jac_calls++;
    j[0] = -K;
    return 0;
}

static int quad(double t, const double *y, double *qdot, void *user)
{
    (void)t, (void)user;
    qdot[0] = y[0];
    return 0;
}

static int roots(double t, const double *y, double *g, void *user)
{
    (void)t;
    struct decay *d = user;
    g[0] = y[0] - 0.5;
    if (d->flat_event) g[1] = y[0] > 0.5 ? y[0] - 0.5 : 0.0;
    return 0;
}

static struct solver *open_decay(struct decay *d, double rtol, int nroot, int with_jac)
{
    static const double atol[1] = {ATOL};
    struct solver_problem p = {.n = 1,
                               .nq = 1,
                               .nroot = nroot,
                               .user = d,
                               .rhs = rhs,
                               .jac = with_jac ? jac : NULL,
                               .quad = quad,
                               .roots = roots};
    struct solver_settings set = {.rtol = rtol, .atol = atol, .max_steps = 5000};
    const double y0[1] = {1.0}, q0[1] = {0.0};
    struct solver *s;
    char err[512];
    if (solver_open(&s, &p, &set, 0.0, y0, q0, err, sizeof err)) fail_msg("%s", err);
    return s;
}

/* The error allowed after n steps at a value of size v: twice the sum of n local bounds. */
static double bound(int n, double rtol, double v)
{
    return 2.0 * n * (rtol * fabs(v) + ATOL);
}

static double exact(double t)
{
    return exp(-K * t);
}

static double exact_q(double t)
{
    return (1.0 - exp(-K * t)) / K;
}

/* Steps from 0 to 1 s with no events, checking y at every step's end against exp(-k t) and
 * the integral at the end; returns the largest error, the counters in *st. */
static double decay_error(double rtol, int with_jac, struct solver_stats *st)
{
    struct decay d = {0};
    struct solver *s = open_decay(&d, rtol, 0, with_jac);
    double t = 0.0, y[1], q[1], worst = 0.0;
    int r[1], steps = 0;
    char err[512];
    while (t < 1.0) {
        int rc = solver_step(s, 1.0, &t, y, q, r, err, sizeof err);
        if (rc != SOLVER_REACHED) fail_msg("step %d at t = %g: %s", steps, t, err);
        steps++;
        assert_near(y[0], exact(t), bound(steps, rtol, exact(t)));
        if (fabs(y[0] - exact(t)) > worst) worst = fabs(y[0] - exact(t));
    }
    assert_true(t == 1.0); /* never past tstop, and stops on it */
    /* the quadrature at the end, read by interpolation: the integral of y */
    if (solver_interpolate(s, 1.0, y, q, err, sizeof err)) fail_msg("%s", err);
    assert_near(q[0], exact_q(1.0), bound(steps, rtol, 1.0 / K));
    memset(st, 0, sizeof *st);
    solver_add_stats(s, st);
    assert_int_equal(st->steps, steps);
    /* the model's Jacobian is called when it gives one, each time CVODE counts one */
    assert_int_equal(d.jac_calls, with_jac ? st->jac_evals : 0);
    solver_close(s);
    return worst;
}

/* y' = -k y follows exp(-k t) within its tolerance at every step, with CVODE's difference
 * quotients or the model's Jacobian; a tighter rtol gives a smaller error. */
static void decay_follows_the_exponential_within_rtol(void **state)
{
    (void)state;
    struct solver_stats loose, tight, with_jac;
    double e4 = decay_error(1e-4, 0, &loose);
    double e8 = decay_error(1e-8, 0, &tight);
    double e8j = decay_error(1e-8, 1, &with_jac);
    (void)e8j;
    /* the error follows rtol: four orders of magnitude asked, at least two given */
    if (!(e8 < 1e-2 * e4)) fail_msg("rtol 1e-8 error %g, rtol 1e-4 error %g", e8, e4);
    assert_true(tight.steps > loose.steps);
    assert_true(with_jac.jac_evals > 0);
    assert_int_equal(tight.restarts, 0);
}

/* Interpolation inside a step is the dense output of the step: exp(-k t) within tolerance
 * between the steps' ends too. */
static void interpolation_inside_a_step_follows_the_exponential(void **state)
{
    (void)state;
    const double rtol = 1e-8;
    struct decay d = {0};
    struct solver *s = open_decay(&d, rtol, 0, 1);
    double t = 0.0, prev = 0.0, y[1], q[1];
    int r[1], checked = 0, steps = 0;
    char err[512];
    while (t < 0.5) {
        prev = t;
        assert_int_equal(solver_step(s, 0.5, &t, y, q, r, err, sizeof err), SOLVER_REACHED);
        steps++;
        if (t - prev > 1e-3) {
            double mid = 0.5 * (prev + t);
            if (solver_interpolate(s, mid, y, q, err, sizeof err)) fail_msg("%s", err);
            assert_near(y[0], exact(mid), bound(steps, rtol, exact(mid)));
            assert_near(q[0], exact_q(mid), bound(steps, rtol, 1.0 / K));
            checked++;
        }
    }
    assert_true(checked > 3);
    /* outside the last step: refused, with CVODE's reason */
    assert_int_equal(solver_interpolate(s, 0.1 * prev, y, q, err, sizeof err), -1);
    assert_non_null(strstr(err, "CVodeGetDky failed (CV_BAD_T)"));
    solver_close(s);
}

/* Steps until an event, counting the steps into *steps; returns the event's time. */
static double to_event(struct solver *s, double tstop, double *y, double *q, int *r, int *steps)
{
    double t = 0.0;
    char err[512];
    for (int i = 0; i < 5000; i++) {
        int rc = solver_step(s, tstop, &t, y, q, r, err, sizeof err);
        ++*steps;
        if (rc == SOLVER_EVENT) return t;
        if (rc != SOLVER_REACHED) fail_msg("%s", err);
        if (t >= tstop) fail_msg("no event before %g", tstop);
    }
    fail_msg("no event in 5000 steps");
    return NAN;
}

/* The event y = 1/2 is found at ln 2 / k, falling, with the state and quadrature there; after
 * a restart with a jump (y back to 1, as at a bounce) the solution is exp(-k (t - t_event))
 * and the next event is ln 2 / k later. */
static void an_event_is_found_at_its_analytic_time_and_the_restart_goes_on_from_it(void **state)
{
    (void)state;
    const double rtol = 1e-8;
    struct decay d = {0};
    struct solver *s = open_decay(&d, rtol, 1, 1);
    double y[1], q[1];
    int r[1] = {0}, n = 0;
    char err[512];
    double t1 = to_event(s, 1.0, y, q, r, &n);
    /* at the event y is 1/2 to within the state's error (how the root is found), and the
     * time off by that error over the slope k/2 */
    assert_near(t1, log(2.0) / K, bound(n, rtol, 0.5) / (0.5 * K));
    assert_int_equal(r[0], -1); /* y - 1/2 falling */
    assert_near(y[0], exact(t1), bound(n, rtol, 0.5));
    assert_near(q[0], exact_q(t1), bound(n, rtol, 1.0 / K));

    /* the jump: y = 1 again, the integral kept */
    const double y1[1] = {1.0};
    if (solver_restart(s, t1, y1, q, err, sizeof err)) fail_msg("%s", err);
    double qe = q[0];
    int n1 = n;
    double t2 = to_event(s, 1.0, y, q, r, &n);
    assert_near(t2 - t1, log(2.0) / K,
                (bound(n1, rtol, 0.5) + bound(n - n1, rtol, 0.5)) / (0.5 * K));
    assert_int_equal(r[0], -1);
    assert_near(q[0], qe + exact_q(t2 - t1), bound(n, rtol, 1.0 / K));
    struct solver_stats st = {0};
    solver_add_stats(s, &st);
    assert_int_equal(st.restarts, 1);
    assert_true(st.root_evals > 0);
    solver_close(s);
}

/* An event function that is zero at the event and stays zero after it, which CVODE refuses
 * when it resumes the search, is set aside by one restart at the event: the integration goes
 * on to the end along exp(-k t) and its integral, and the restart is counted. */
static void an_event_function_flat_at_zero_is_set_aside_by_a_restart(void **state)
{
    (void)state;
    const double rtol = 1e-8;
    struct decay d = {.flat_event = 1};
    struct solver *s = open_decay(&d, rtol, 2, 1);
    double y[1], q[1], t = 0.0;
    int r[2] = {0, 0}, events = 0, n = 0;
    char err[512];
    for (; n < 5000 && t < 1.0; n++) {
        int rc = solver_step(s, 1.0, &t, y, q, r, err, sizeof err);
        if (rc == SOLVER_FAILED) fail_msg("at t = %g: %s", t, err);
        if (rc == SOLVER_EVENT) {
            events++;
            assert_near(t, log(2.0) / K, bound(n + 1, rtol, 0.5) / (0.5 * K));
        }
    }
    assert_true(t == 1.0);
    assert_int_equal(events, 1);
    assert_near(y[0], exact(1.0), bound(n, rtol, exact(1.0)));
    /* the restart went on from the event's state and integral */
    if (solver_interpolate(s, 1.0, y, q, err, sizeof err)) fail_msg("%s", err);
    assert_near(q[0], exact_q(1.0), bound(n, rtol, 1.0 / K));
    struct solver_stats st = {0};
    solver_add_stats(s, &st);
    assert_int_equal(st.restarts, 1);
    solver_close(s);
}

/* A right-hand side that fails (fatal, < 0) ends the step with SOLVER_FAILED and CVODE's reason
 * in the message. */
static void a_failing_rhs_is_reported_with_cvodes_reason(void **state)
{
    (void)state;
    struct decay d = {.fail_at = 20};
    struct solver *s = open_decay(&d, 1e-8, 0, 1);
    double y[1], q[1], t = 0.0;
    int r[1], rc = SOLVER_REACHED;
    char err[512] = "";
    for (int i = 0; i < 100 && rc == SOLVER_REACHED; i++)
        rc = solver_step(s, 1.0, &t, y, q, r, err, sizeof err);
    assert_int_equal(rc, SOLVER_FAILED);
    if (!strstr(err, "CVode failed (CV_RHSFUNC_FAIL)")) fail_msg("message: %s", err);
    solver_close(s);
}

/* A bad setting is refused at solver_open with CVODE's reason, and nothing is left open. */
static void a_bad_setting_is_refused_at_open(void **state)
{
    (void)state;
    struct decay d = {0};
    static const double atol[1] = {-1.0};
    struct solver_problem p = {.n = 1, .nq = 1, .user = &d, .rhs = rhs, .quad = quad};
    struct solver_settings set = {.rtol = 1e-6, .atol = atol};
    const double y0[1] = {1.0}, q0[1] = {0.0};
    struct solver *s = (struct solver *)&d;
    char err[512];
    assert_int_equal(solver_open(&s, &p, &set, 0.0, y0, q0, err, sizeof err), -1);
    assert_null(s);
    if (!strstr(err, "CVodeSVtolerances") || !strstr(err, "CV_ILL_INPUT"))
        fail_msg("message: %s", err);
    solver_close(NULL); /* NULL is allowed */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(decay_follows_the_exponential_within_rtol),
        cmocka_unit_test(interpolation_inside_a_step_follows_the_exponential),
        cmocka_unit_test(an_event_is_found_at_its_analytic_time_and_the_restart_goes_on_from_it),
        cmocka_unit_test(an_event_function_flat_at_zero_is_set_aside_by_a_restart),
        cmocka_unit_test(a_failing_rhs_is_reported_with_cvodes_reason),
        cmocka_unit_test(a_bad_setting_is_refused_at_open),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
