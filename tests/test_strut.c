/* The strut (Eq. 2-4, 6) and the tire (Eq. 5): each term against its formula, each term acting
 * only where it should, stored energies as the integrals of their forces, and the analytic
 * partials against difference quotients. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <math.h>
#include <string.h>

#include "strut.h"
#include "tire.h"

static struct strut base_strut(void)
{
    struct strut s;
    memset(&s, 0, sizeof s);
    s.stroke = 0.48;
    s.limit_stiffness = 1e8;
    s.air.model = STRUT_AIR_POLYTROPIC;
    s.air.area = 0.01629;
    s.air.volume = 0.0085;
    s.air.pressure = 1.14e6;
    s.air.polytropic = 1.1;
    s.friction.velocity = 1e-3;
    s.oil.present = 1;
    s.oil.density = 850.0;
    s.oil.main_piston_area = 0.007;
    s.oil.main_cd = 0.8;
    s.oil.main.orifice_area = 1.2e-4;
    return s;
}

static double orifice_term(double rho, double a, double cd, double ao, double v)
{
    /* Eq. 3, one term: rho A^3 S'^2 / (2 C^2 A_o^2) sign(S') */
    return rho * a * a * a * v * fabs(v) / (2.0 * cd * cd * ao * ao);
}

static void air_force_follows_eq2(void **state)
{
    (void)state;
    struct strut s = base_strut();
    double S = 0.3;
    double expect = 0.01629 * (1.14e6 / pow(1.0 - 0.01629 * S / 0.0085, 1.1) - STRUT_P_ATM);
    assert_near(strut_air_force(&s, S, NULL), expect, 1e-9 * expect);
}

/* Stored energy must be the integral of the force: Simpson's rule on 2000 panels. */
static double simpson_air(const struct strut *s, double b)
{
    int n = 2000;
    double h = b / n, sum = strut_air_force(s, 0, NULL) + strut_air_force(s, b, NULL);
    for (int i = 1; i < n; i++)
        sum += (i % 2 ? 4.0 : 2.0) * strut_air_force(s, i * h, NULL);
    return sum * h / 3.0;
}

static void air_energy_is_the_integral_of_the_air_force(void **state)
{
    (void)state;
    struct strut s = base_strut();
    double e = strut_air_energy(&s, 0.4);
    assert_near(e, simpson_air(&s, 0.4), 1e-7 * e);
    s.air.polytropic = 1.0; /* isothermal: the logarithmic form */
    e = strut_air_energy(&s, 0.4);
    assert_near(e, simpson_air(&s, 0.4), 1e-7 * e);
}

static void metering_pin_sets_the_orifice_at_each_stroke(void **state)
{
    (void)state;
    struct strut s = base_strut();
    char err[128];
    double x[] = {0.0, 0.2, 0.4}, area[] = {2.0e-4, 1.0e-4, 0.5e-4};
    assert_int_equal(table_init(&s.oil.main.pin, 3, x, area, TABLE_CLAMP, err, sizeof err), 0);
    struct strut_forces f;
    double v = 3.0;
    /* at 0.1 m the pin leaves 1.5e-4 m2 open; at 0.3 m, 0.75e-4 m2 */
    strut_eval(&s, 0.1, v, &f);
    double expect = orifice_term(850, 0.007, 0.8, 1.5e-4, v);
    assert_near(f.oil, expect, 1e-9 * expect);
    strut_eval(&s, 0.3, v, &f);
    expect = orifice_term(850, 0.007, 0.8, 0.75e-4, v);
    assert_near(f.oil, expect, 1e-9 * expect);
    /* past the pin's end the last area holds */
    strut_eval(&s, 0.45, v, &f);
    expect = orifice_term(850, 0.007, 0.8, 0.5e-4, v);
    assert_near(f.oil, expect, 1e-9 * expect);
    strut_free(&s);
}

static void rebound_chamber_acts_in_rebound_only_unless_given_a_compression_orifice(void **state)
{
    (void)state;
    struct strut s = base_strut();
    s.oil.has_rebound = 1;
    s.oil.rebound_piston_area = 0.003;
    s.oil.rebound_cd = 0.7;
    s.oil.rebound_orifice_area = 1e-5;
    struct strut_forces f;
    double main_c = orifice_term(850, 0.007, 0.8, 1.2e-4, 2.0);
    /* compression, valve open: the main term alone */
    strut_eval(&s, 0.2, 2.0, &f);
    assert_near(f.oil, main_c, 1e-9 * main_c);
    /* rebound: main and return terms, both opposing the extension */
    strut_eval(&s, 0.2, -2.0, &f);
    double ret = orifice_term(850, 0.003, 0.7, 1e-5, -2.0);
    assert_near(f.oil, -main_c + ret, 1e-9 * fabs(ret));
    assert_true(f.oil < 0.0);
    /* a compression orifice brings the return term into compression too */
    s.oil.rebound_compression_orifice_area = 4e-5;
    strut_eval(&s, 0.2, 2.0, &f);
    double comp = orifice_term(850, 0.003, 0.7, 4e-5, 2.0);
    assert_near(f.oil, main_c + comp, 1e-9 * (main_c + comp));
}

static void seal_friction_opposes_the_stroke_velocity(void **state)
{
    (void)state;
    struct strut s = base_strut();
    s.oil.present = 0;
    s.friction.seal = 0.05;
    struct strut_forces f;
    strut_eval(&s, 0.2, 0.5, &f);
    assert_near(f.friction, 0.05 * f.air, 1e-9 * f.air);
    strut_eval(&s, 0.2, -0.5, &f);
    assert_near(f.friction, -0.05 * f.air, 1e-9 * f.air);
    strut_eval(&s, 0.2, 0.0, &f);
    assert_near(f.friction, 0.0, 0.0);
}

static void limit_stops_act_only_past_the_stroke_ends(void **state)
{
    (void)state;
    struct strut s = base_strut();
    struct strut_forces f;
    strut_eval(&s, 0.3, 0.0, &f);
    assert_near(f.limit, 0.0, 0.0);
    strut_eval(&s, 0.481, 0.0, &f);
    assert_near(f.limit, 1e8 * 0.001, 1e-3);
    strut_eval(&s, -0.001, 0.0, &f);
    assert_near(f.limit, -1e8 * 0.001, 1e-3);
    assert_near(strut_limit_energy(&s, 0.482), 0.5 * 1e8 * 0.002 * 0.002, 1e-6);
}

static void topout_stroke_balances_the_air_preload(void **state)
{
    (void)state;
    struct strut s = base_strut();
    double x = strut_topout_stroke(&s);
    /* static equilibrium at full extension: F_a(S) + K_l S = 0 */
    assert_true(x < 0.0);
    assert_near(strut_air_force(&s, x, NULL) + 1e8 * x, 0.0, 1e-6);
}

static void analytic_partials_match_difference_quotients(void **state)
{
    (void)state;
    struct strut s = base_strut();
    s.friction.seal = 0.05;
    s.oil.has_rebound = 1;
    s.oil.rebound_piston_area = 0.003;
    s.oil.rebound_cd = 0.7;
    s.oil.rebound_orifice_area = 1e-5;
    const double pts[][2] = {{0.1, 2.0}, {0.3, -0.7}, {0.2, 2e-4}, {0.49, 1.0}};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        double S = pts[i][0], v = pts[i][1], hs = 1e-7, hv = 1e-8;
        struct strut_forces f, a, b;
        strut_eval(&s, S, v, &f);
        strut_eval(&s, S + hs, v, &a);
        strut_eval(&s, S - hs, v, &b);
        double ds = (a.total - b.total) / (2 * hs);
        assert_near(f.d_stroke, ds, 1e-5 * fabs(ds) + 1.0);
        strut_eval(&s, S, v + hv, &a);
        strut_eval(&s, S, v - hv, &b);
        double dv = (a.total - b.total) / (2 * hv);
        assert_near(f.d_velocity, dv, 1e-5 * fabs(dv) + 1.0);
    }
}

static struct tire base_tire(void)
{
    struct tire t;
    char err[128];
    double x[] = {0.0, 0.05, 0.1}, y[] = {0.0, 150e3, 400e3};
    t.count = 2;
    t.radius = 0.3;
    t.damping = 0.04;
    table_init(&t.curve, 3, x, y, TABLE_LINEAR, err, sizeof err);
    return t;
}

static void tire_force_follows_eq5_and_never_pulls(void **state)
{
    (void)state;
    struct tire t = base_tire();
    struct tire_forces f;
    tire_eval(&t, 0.075, 1.5, &f);
    /* Eq. 5: n_t (1 + C_T delta') f(delta), f(0.075) = 275 kN */
    assert_near(f.force, 2 * (1 + 0.04 * 1.5) * 275e3, 1e-6);
    tire_eval(&t, -0.01, 1.5, &f);
    assert_near(f.force, 0.0, 0.0);
    tire_eval(&t, 0.02, -30.0, &f); /* 1 + C_T delta' < 0: lifting off faster than it recovers */
    assert_near(f.force, 0.0, 0.0);
    /* elastic energy: n_t times the area under f, 2 * (0.5*0.05*150e3 + 0.5*0.05*(150e3+400e3)) */
    assert_near(tire_energy(&t, 0.1), 2 * (3750.0 + 13750.0), 1e-6);
    tire_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(air_force_follows_eq2),
        cmocka_unit_test(air_energy_is_the_integral_of_the_air_force),
        cmocka_unit_test(metering_pin_sets_the_orifice_at_each_stroke),
        cmocka_unit_test(rebound_chamber_acts_in_rebound_only_unless_given_a_compression_orifice),
        cmocka_unit_test(seal_friction_opposes_the_stroke_velocity),
        cmocka_unit_test(limit_stops_act_only_past_the_stroke_ends),
        cmocka_unit_test(topout_stroke_balances_the_air_preload),
        cmocka_unit_test(analytic_partials_match_difference_quotients),
        cmocka_unit_test(tire_force_follows_eq5_and_never_pulls),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
