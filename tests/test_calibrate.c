/* Calibration and orifice design (NLopt over the models): a calibration recovers parameters
 * known beforehand from figures made with them, stops at its budget and says so, refuses
 * bounds that hold no valid gear before any run, and its sensitivities have the signs the
 * physics gives; an orifice design's optimum never violates its constraints, and limits no
 * design can meet are said. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "calibrate.h"
#include "orifice.h"
#include "fixture.h"

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"
#define PAPER_RIG  DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua"

static const enum metric tables34[] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                       METRIC_MAX_TIRE_FORCE, METRIC_SYSTEM_ENERGY,
                                       METRIC_STRUT_ENERGY};

/* Targets at 4 and 6 m/s made by the paper gear with V0 = 0.0085 m3 and C_d = 0.70. */
static void truth_targets(const struct gear *g, struct calibrate_target t[2])
{
    struct gear truth;
    assert_int_equal(gear_copy(&truth, g), 0);
    truth.strut.air.volume = 0.0085;
    truth.strut.oil.main_cd = 0.70;
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = 0;
    for (int i = 0; i < 2; i++) {
        struct drop_result r;
        t[i] = (struct calibrate_target){
            .condition = {.sink_speed = 4.0 + 2.0 * i, .lift_ratio = 1.0}};
        if (drop_run(&truth, NULL, DROP_THEORETICAL, &t[i].condition, &o, &r))
            fail_msg("%s", r.message);
        for (int m = 0; m < METRIC_COUNT; m++)
            t[i].measured[m] = NAN;
        for (size_t k = 0; k < 5; k++)
            t[i].measured[tables34[k]] = r.metrics.v[tables34[k]];
        drop_result_free(&r);
    }
    gear_free(&truth);
}

static void problem(struct calibrate_problem *p, const struct gear *g,
                    struct calibrate_param *params, const struct calibrate_target *t)
{
    memset(p, 0, sizeof *p);
    memset(params, 0, 2 * sizeof *params);
    p->gear = g;
    p->model = DROP_THEORETICAL;
    snprintf(params[0].path, sizeof params[0].path, "strut.air.volume");
    params[0].lower = 0.0079;
    params[0].upper = 0.0100;
    snprintf(params[1].path, sizeof params[1].path, "strut.oil.main.cd");
    params[1].lower = 0.5;
    params[1].upper = 0.9;
    p->params = params;
    p->nparams = 2;
    p->targets = t;
    p->ntargets = 2;
    for (size_t k = 0; k < 5; k++)
        p->weight[tables34[k]] = 1.0;
    p->max_evaluations = 300;
    p->xtol = 1e-7;
    drop_options_default(&p->options);
}

/* The paper gear, the truth's targets at 4 and 6 m/s, and the problem freeing V0 and C_d. */
struct fixture {
    struct gear g;
    struct calibrate_target t[2];
    struct calibrate_param params[2];
    struct calibrate_problem p;
};

static void fixture_open(struct fixture *f)
{
    char err[1024];
    if (fixture_paper_gear(&f->g, err, sizeof err)) fail_msg("%s", err);
    truth_targets(&f->g, f->t);
    problem(&f->p, &f->g, f->params, f->t);
}

static void calibration_recovers_known_parameters(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    struct calibrate_param *params = f.params;
    struct calibrate_problem *p = &f.p;
    if (calibrate_check(p, err, sizeof err)) fail_msg("%s", err);
    /* the start is the gear file's, away from the truth: 0.0079 m3 and 0.76 */
    assert_near(params[0].start, 0.0079, 1e-12);
    assert_near(params[1].start, 0.76, 1e-12);
    struct calibrate_result r;
    if (calibrate_run(p, &r)) fail_msg("%s", r.message);
    assert_int_equal(r.status, CALIBRATE_CONVERGED);
    /* Exact data: the objective's minimum is 0 at the truth, and the figures depend on both
     * parameters strongly enough that 0.2 % of either shows (the sensitivities below). */
    assert_rel(params[0].final, 0.0085, 0.002);
    assert_rel(params[1].final, 0.70, 0.002);
    assert_true(r.final_objective < 1e-8 && r.final_objective < r.start_objective);
    assert_near(r.gear.strut.air.volume, params[0].final, 1e-15);
    /* More air volume is a softer spring: more stroke (d S_max / d V0 > 0); a larger discharge
     * coefficient is less damping: more stroke too. */
    size_t max_stroke = ((size_t)0 * METRIC_COUNT + METRIC_MAX_STROKE) * 2;
    assert_true(r.sensitivity[max_stroke + 0] > 0.0);
    assert_true(r.sensitivity[max_stroke + 1] > 0.0);
    calibrate_result_free(&r);
    gear_free(&f.g);
}

static void a_calibration_that_cannot_converge_stops_at_its_budget(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    struct calibrate_problem *p = &f.p;
    p->max_evaluations = 4;
    if (calibrate_check(p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(p, &r)) fail_msg("%s", r.message);
    assert_int_equal(r.status, CALIBRATE_BUDGET);
    assert_int_equal(r.evaluations, 4);
    assert_non_null(strstr(r.message, "stopped at its budget of 4 evaluations"));
    calibrate_result_free(&r);
    gear_free(&f.g);
}

static int evaluations_seen, stop_at;
static double least_seen; /* the least objective evaluated */

static void count_evaluation(void *user, int k, double objective, const double *x)
{
    (void)user;
    (void)x;
    evaluations_seen = k;
    if (objective < least_seen) least_seen = objective;
}

/* an interrupt arriving during evaluation stop_at */
static int stop_after(void *user)
{
    (void)user;
    return evaluations_seen >= stop_at;
}

static void an_interrupt_stops_the_search_after_the_evaluation_under_way(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    struct calibrate_problem *p = &f.p;
    p->on_evaluation = count_evaluation;
    p->stop = stop_after;
    evaluations_seen = 0;
    stop_at = 5;
    if (calibrate_check(p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(p, &r)) fail_msg("%s", r.message);
    assert_int_equal(r.status, CALIBRATE_STOPPED);
    assert_int_equal(r.evaluations, 5);
    assert_non_null(strstr(r.message, "interrupted after 5 evaluations"));
    assert_true(r.final_objective <= r.start_objective); /* the best point so far is kept */
    calibrate_result_free(&r);
    gear_free(&f.g);
}

static void bounds_without_a_valid_gear_are_refused_before_any_run(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    struct calibrate_param *params = f.params;
    struct calibrate_problem *p = &f.p;
    /* below A_a S_max = 0.00782 m3 the stroke would compress the air to nothing */
    params[0].lower = 0.001;
    params[0].upper = 0.005;
    assert_int_equal(calibrate_check(p, err, sizeof err), -1);
    assert_non_null(strstr(err, "parameter 'strut.air.volume': bounds [0.001, 0.005] exclude"));
    params[0].lower = 0.009;
    params[0].upper = 0.008;
    assert_int_equal(calibrate_check(p, err, sizeof err), -1);
    assert_non_null(strstr(err, "expected lower < upper"));
    snprintf(params[0].path, sizeof params[0].path, "strut.air.colour");
    assert_int_equal(calibrate_check(p, err, sizeof err), -1);
    assert_non_null(strstr(err, "'strut.air.colour': not a parameter"));
    gear_free(&f.g);
}

/* A rig's parameter: the pads' stiffness recovered from the lift's rise and overshoot that a
 * rig with 0.8 MN/m pads gives at 5 and 7 m/s, from the rig file's 0.5 MN/m. */
static void calibration_recovers_a_rig_parameter(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig, truth;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err) || fixture_paper_rig(&rig, err, sizeof err))
        fail_msg("%s", err);
    assert_int_equal(rig_copy(&truth, &rig), 0);
    truth.actuator.pad_stiffness = 8e5;
    struct calibrate_target t[2];
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = 0;
    for (int i = 0; i < 2; i++) {
        struct drop_result r;
        t[i] = (struct calibrate_target){
            .condition = {.sink_speed = 5.0 + 2.0 * i, .lift_ratio = 1.0}};
        if (drop_run(&g, &truth, DROP_RIG, &t[i].condition, &o, &r)) fail_msg("%s", r.message);
        for (int m = 0; m < METRIC_COUNT; m++)
            t[i].measured[m] = NAN;
        t[i].measured[METRIC_LIFT_MAX_RATIO] = r.metrics.v[METRIC_LIFT_MAX_RATIO];
        t[i].measured[METRIC_LIFT_RISE_TIME] = r.metrics.v[METRIC_LIFT_RISE_TIME];
        drop_result_free(&r);
    }
    struct calibrate_param param = {
        .path = "rig.actuator.pad.stiffness", .lower = 2e5, .upper = 2e6};
    struct calibrate_problem p = {.gear = &g,
                                  .rig = &rig,
                                  .model = DROP_RIG,
                                  .params = &param,
                                  .nparams = 1,
                                  .targets = t,
                                  .ntargets = 2,
                                  .max_evaluations = 100,
                                  .xtol = 1e-7};
    p.weight[METRIC_LIFT_MAX_RATIO] = p.weight[METRIC_LIFT_RISE_TIME] = 1.0;
    p.options = o;
    if (calibrate_check(&p, err, sizeof err)) fail_msg("%s", err);
    assert_near(param.start, 5e5, 1e-6);
    struct calibrate_result r;
    if (calibrate_run(&p, &r)) fail_msg("%s", r.message);
    assert_rel(param.final, 8e5, 0.01);
    assert_true(r.has_rig);
    assert_rel(r.rig.actuator.pad_stiffness, param.final, 1e-12);
    /* a rig path without a rig is no parameter */
    p.rig = NULL;
    p.model = DROP_THEORETICAL;
    assert_int_equal(calibrate_check(&p, err, sizeof err), -1);
    assert_non_null(strstr(err, "not a parameter of gear"));
    calibrate_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
    rig_free(&truth);
}

/* A parameter freed twice is refused before any run (before: the whole search ran, then its
 * sensitivities could not be stored twice and the calibration was lost). */
static void a_parameter_freed_twice_is_refused(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_param p[2] = {{.path = "strut.air.volume", .lower = 0.008, .upper = 0.012},
                                   {.path = "strut.air.volume", .lower = 0.009, .upper = 0.011}};
    assert_int_equal(calibrate_check_params(&g, NULL, p, 2, err, sizeof err), -1);
    assert_non_null(
        strstr(err, "parameter 'strut.air.volume' is freed twice (parameters 1 and 2)"));
    gear_free(&g);
}

/* A point of a curve or pin asked of what is no curve or pin, or past its last point, is
 * refused with what the gear has instead (before: only the generic list, and a user freeing
 * a constant orifice's "[2]" was not told that the gear must be given a pin first). */
static void a_point_the_gear_lacks_says_what_it_has(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_param p = {.path = "strut.oil.main.orifice[2]", .lower = 4e-5, .upper = 3e-4};
    assert_int_equal(calibrate_check_params(&g, NULL, &p, 1, err, sizeof err), -1);
    assert_non_null(strstr(err, "'strut.oil.main.orifice' is one value in this gear"));
    assert_non_null(strstr(err, "gear:with"));
    /* the tire curve of the fixture has points: past the last one */
    p = (struct calibrate_param){.path = "tire.curve[99]", .lower = 1, .upper = 1e6};
    assert_int_equal(calibrate_check_params(&g, NULL, &p, 1, err, sizeof err), -1);
    assert_non_null(strstr(err, "'tire.curve' has "));
    assert_non_null(strstr(err, " points: k from 1 to "));
    /* a curve freed whole */
    p = (struct calibrate_param){.path = "tire.curve", .lower = 1, .upper = 1e6};
    assert_int_equal(calibrate_check_params(&g, NULL, &p, 1, err, sizeof err), -1);
    assert_non_null(strstr(err, "free its points as 'tire.curve[k]'"));
    gear_free(&g);
}

/* More targets than a calibration takes are refused, by the check and by the run (before: the
 * check let 65 pass and the run left the 65th target's figures unset, silently). */
static void too_many_targets_are_refused(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    static struct calibrate_target t[CALIBRATE_MAX_TARGETS + 1];
    for (int i = 0; i <= CALIBRATE_MAX_TARGETS; i++) {
        t[i] = (struct calibrate_target){
            .condition = {.sink_speed = 3.0 + 0.01 * i, .lift_ratio = 1.0}};
        for (int m = 0; m < METRIC_COUNT; m++)
            t[i].measured[m] = NAN;
        t[i].measured[METRIC_MAX_STROKE] = 0.3;
    }
    struct calibrate_param param = {.path = "strut.air.volume", .lower = 0.0079, .upper = 0.0100};
    struct calibrate_problem p = {.gear = &g,
                                  .params = &param,
                                  .nparams = 1,
                                  .targets = t,
                                  .ntargets = CALIBRATE_MAX_TARGETS + 1,
                                  .max_evaluations = 1,
                                  .xtol = 1e-4};
    drop_options_default(&p.options);
    p.weight[METRIC_MAX_STROKE] = 1.0;
    assert_int_equal(calibrate_check(&p, err, sizeof err), -1);
    assert_string_equal(err, "65 targets: expected 1 to 64");
    struct calibrate_result r;
    assert_int_equal(calibrate_run(&p, &r), -1);
    assert_string_equal(r.message, "65 targets: expected 1 to 64");
    calibrate_result_free(&r);
    p.ntargets = CALIBRATE_MAX_TARGETS; /* 64 pass */
    assert_int_equal(calibrate_check(&p, err, sizeof err), 0);
    gear_free(&g);
}

/* Whole time histories instead of figures: the stroke and tire force of a drop made with
 * V0 = 0.0085 m3 give V0 back from 0.0079 m3. */
static void calibration_on_time_histories_recovers_the_air_volume(void **state)
{
    (void)state;
    struct gear g, truth;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(gear_copy(&truth, &g), 0);
    truth.strut.air.volume = 0.0085;
    struct drop_options o;
    drop_options_default(&o);
    o.duration = 0.4;
    struct calibrate_target t = {.condition = {.sink_speed = 5.0, .lift_ratio = 1.0}};
    struct drop_result measured;
    if (drop_run(&truth, NULL, DROP_THEORETICAL, &t.condition, &o, &measured))
        fail_msg("%s", measured.message);
    for (int m = 0; m < METRIC_COUNT; m++)
        t.measured[m] = NAN;
    t.history = &measured.history;
    t.channels[0] = DROP_CH_STROKE;
    t.channels[1] = DROP_CH_TIRE_FORCE;
    t.nchannels = 2;
    t.history_weight = 1.0;
    struct calibrate_param param = {.path = "strut.air.volume", .lower = 0.0079, .upper = 0.0100};
    struct calibrate_problem p = {.gear = &g,
                                  .params = &param,
                                  .nparams = 1,
                                  .targets = &t,
                                  .ntargets = 1,
                                  .max_evaluations = 100,
                                  .xtol = 1e-7};
    p.options = o;
    if (calibrate_check(&p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&p, &r)) fail_msg("%s", r.message);
    assert_rel(param.final, 0.0085, 0.005);
    /* the misfit at the truth is that of the samples' interpolation: small */
    assert_true(r.computed[METRIC_HISTORY_RESIDUAL] < 1e-6);
    calibrate_result_free(&r);
    drop_result_free(&measured);
    gear_free(&truth);
    gear_free(&g);
}

static void orifice_problem(struct orifice_problem *p, const struct gear *g,
                            struct drop_condition c[4])
{
    for (int i = 0; i < 4; i++)
        c[i] = (struct drop_condition){.sink_speed = 4.0 + i, .lift_ratio = 1.0};
    *p = (struct orifice_problem){.gear = g,
                                  .model = DROP_THEORETICAL,
                                  .goal = ORIFICE_EFFICIENCY,
                                  .pin_points = 4,
                                  .area_lower = 3e-5,
                                  .area_upper = 3e-4,
                                  .conditions = c,
                                  .nconditions = 4,
                                  .max_stroke = 0.460,
                                  .max_load_factor = 6.0,
                                  .max_rebound = 0.5,
                                  .max_evaluations = 150,
                                  .xtol = 1e-4};
    drop_options_default(&p->options);
}

static void the_optimum_never_violates_its_constraints(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    struct drop_condition c[4];
    struct orifice_problem p;
    orifice_problem(&p, &g, c);
    if (orifice_check(&p, err, sizeof err)) fail_msg("%s", err);
    struct orifice_result r;
    if (orifice_run(&p, &r)) fail_msg("%s", r.message);
    assert_true(r.feasible);
    /* the starting gear (its 12.4 mm orifice) takes 458.7 mm at 7 m/s: within 460 mm */
    assert_true(r.start_feasible && r.final_objective >= r.start_objective);
    /* run the optimum again, condition by condition: every limit holds */
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = 0;
    for (int i = 0; i < 4; i++) {
        struct drop_result d;
        if (drop_run(&r.gear, NULL, DROP_THEORETICAL, &c[i], &o, &d)) fail_msg("%s", d.message);
        if (i == 3) assert_true(d.metrics.v[METRIC_MAX_STROKE] <= 0.460);
        assert_true(d.metrics.v[METRIC_LOAD_FACTOR] <= 6.0);
        assert_true(d.metrics.v[METRIC_REBOUND] <= 0.5);
        drop_result_free(&d);
    }
    /* the pin never opens up with the stroke */
    const struct table *pin = &r.gear.strut.oil.main.pin;
    assert_int_equal(pin->n, 4);
    for (size_t i = 1; i < pin->n; i++)
        assert_true(pin->y[i] <= pin->y[i - 1]);
    for (int i = 0; i < 3; i++)
        assert_true(r.final_margin[i] >= 0.0);
    orifice_result_free(&r);

    /* limits no orifice can meet: said, and no design is offered */
    p.max_stroke = 0.300;
    p.max_evaluations = 40;
    if (orifice_run(&p, &r)) fail_msg("%s", r.message);
    assert_false(r.feasible);
    assert_non_null(strstr(r.message, "no design within the constraints"));
    orifice_result_free(&r);
    /* and bounds that cannot be are refused before any run */
    p.area_lower = 3e-4;
    p.area_upper = 3e-5;
    assert_int_equal(orifice_check(&p, err, sizeof err), -1);
    assert_non_null(strstr(err, "expected 0 < lower < upper"));
    gear_free(&g);
}

/* A rig goes with the rig model and with it only: a calibration or a design that pairs them
 * otherwise is refused before any run (it used to run the rig model under the other's name). */
static void a_rig_is_for_the_rig_model_only(void **state)
{
    (void)state;
    struct fixture f;
    struct rig rig;
    char err[1024];
    fixture_open(&f);
    if (fixture_paper_rig(&rig, err, sizeof err)) fail_msg("%s", err);
    f.p.rig = &rig;
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
    assert_non_null(strstr(err, "a rig given to the theoretical model"));
    f.p.rig = NULL;
    f.p.model = DROP_RIG;
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
    assert_non_null(strstr(err, "the rig model needs a rig"));
    struct drop_condition c[4];
    struct orifice_problem p;
    orifice_problem(&p, &f.g, c);
    p.rig = &rig;
    assert_int_equal(orifice_check(&p, err, sizeof err), -1);
    assert_non_null(strstr(err, "a rig given to the theoretical model"));
    gear_free(&f.g);
    rig_free(&rig);
}

/* The posterior of the exact-data fixture: C = (J^T W J / noise^2)^-1 from the stored
 * sensitivities (two parameters: the 2 x 2 inverse by hand), the condition number from the
 * scaled matrix's eigenvalues, both parameters identified. */
static void the_covariance_is_the_inverse_of_the_weighted_normal_matrix(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    f.p.noise = 0.01;
    if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    double a[4] = {0}, range[2] = {f.params[0].upper - f.params[0].lower,
                                   f.params[1].upper - f.params[1].lower};
    for (int t = 0; t < 2; t++)
        for (size_t k = 0; k < 5; k++) {
            int m = tables34[k];
            double meas = f.t[t].measured[m];
            const double *g = r.sensitivity + ((size_t)t * METRIC_COUNT + (size_t)m) * 2;
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++)
                    a[i * 2 + j] += (g[i] / meas) * (g[j] / meas) / 1e-4;
        }
    double det = a[0] * a[3] - a[1] * a[2];
    assert_rel(r.covariance[0], a[3] / det, 1e-6);
    assert_rel(r.covariance[3], a[0] / det, 1e-6);
    assert_rel(r.covariance[1], -a[1] / det, 1e-6);
    assert_rel(f.params[0].sd, sqrt(a[3] / det), 1e-6);
    assert_rel(r.correlation[1], -a[1] / det / sqrt(a[0] / det * a[3] / det), 1e-6);
    /* the scaled matrix D A D: its eigenvalues' ratio */
    double s0 = a[0] * range[0] * range[0], s3 = a[3] * range[1] * range[1];
    double s1 = a[1] * range[0] * range[1], tr = s0 + s3, dt = s0 * s3 - s1 * s1;
    double l1 = tr / 2 + sqrt(tr * tr / 4 - dt), l2 = tr / 2 - sqrt(tr * tr / 4 - dt);
    assert_rel(r.condition_number, l1 / l2, 1e-3);
    assert_int_equal(r.unidentified, 0);
    assert_true(r.misfit < 0.01); /* exact data */
    calibrate_result_free(&r);
    gear_free(&f.g);
}

/* Two parameters on one figure: the figure the data hold has the band of its noise, sd =
 * noise x measured, whatever the free direction along which the two trade; a figure that
 * direction moves is unbounded (before: every band was unbounded, or NaN from inf - inf). */
static void a_figure_the_data_hold_has_a_finite_band_along_a_free_direction(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    f.p.noise = 0.01;
    f.p.ntargets = 1;
    for (int m = 0; m < METRIC_COUNT; m++)
        f.p.weight[m] = 0.0;
    f.p.weight[METRIC_MAX_STROKE] = 1.0;
    if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    assert_int_equal(r.unidentified, 2);
    double sd = r.computed_sd[METRIC_MAX_STROKE];
    assert_true(isfinite(sd));
    assert_rel(sd, 0.01 * f.t[0].measured[METRIC_MAX_STROKE], 0.02);
    assert_true(isinf(r.computed_sd[METRIC_MAX_TIRE_FORCE]));
    assert_true(r.computed_sd[METRIC_DROP_MASS] == 0.0); /* moved by neither */
    calibrate_result_free(&r);
    /* one figure, two parameters: singular, whatever the rounding (the tire force alone gave a
     * condition number of 1.7e20) */
    f.p.weight[METRIC_MAX_STROKE] = 0.0;
    f.p.weight[METRIC_MAX_TIRE_FORCE] = 1.0;
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    assert_true(isinf(r.condition_number));
    calibrate_result_free(&r);
    gear_free(&f.g);
}

/* A parameter the figures do not see (the bending friction acts only when the rig model drags
 * the wheel): with a prior it stays at the prior's mean with the prior's sd and is flagged;
 * without one its sd is unbounded and it is flagged too; the air volume stays identified. */
static void a_parameter_the_data_cannot_see_is_flagged(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    snprintf(f.params[1].path, sizeof f.params[1].path, "strut.friction.bending");
    f.params[1].lower = 0.0;
    f.params[1].upper = 0.3;
    f.params[1].prior_sd = 0.05;
    f.params[1].prior_mean = 0.12;
    if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    assert_rel(f.params[1].final, 0.12, 1e-3);
    assert_rel(f.params[1].sd, 0.05, 1e-6);
    assert_int_equal(f.params[1].unidentified, 1);
    assert_int_equal(f.params[0].unidentified, 0);
    assert_int_equal(r.unidentified, 1);
    assert_true(isinf(r.condition_number));
    calibrate_result_free(&r);
    f.params[1].prior_sd = 0.0;
    if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    assert_true(isinf(f.params[1].sd));
    assert_int_equal(f.params[1].unidentified, 1);
    assert_int_equal(f.params[0].unidentified, 0);
    calibrate_result_free(&r);
    gear_free(&f.g);
}

/* Whether a parameter is unidentified is what the data say of it, whatever the bounds given to
 * another: one figure (the stroke) cannot tell the air volume from C_d, both with priors, and
 * both are flagged whether C_d's bounds are [0.69, 0.71] or [0.3, 1.5] (before: the null
 * direction of J^T W J scaled by the bounds lay along C_d alone with the narrow bounds, and
 * the air volume was flagged only with the wide ones). */
static void a_parameters_flag_does_not_depend_on_anothers_bounds(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    f.p.ntargets = 1;
    for (int m = 0; m < METRIC_COUNT; m++)
        f.p.weight[m] = 0.0;
    f.p.weight[METRIC_MAX_STROKE] = 1.0;
    f.params[0].prior_sd = 0.001;
    f.params[0].prior_mean = 0.0085;
    f.params[1].prior_sd = 0.01;
    f.params[1].prior_mean = 0.70;
    double lower[] = {0.69, 0.3}, upper[] = {0.71, 1.5}, sd[2];
    for (size_t k = 0; k < 2; k++) {
        f.params[1].lower = lower[k];
        f.params[1].upper = upper[k];
        if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
        struct calibrate_result r;
        if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
        assert_int_equal(f.params[0].unidentified, 1);
        assert_int_equal(f.params[1].unidentified, 1);
        sd[k] = f.params[0].sd; /* the posterior does not see the bounds either */
        calibrate_result_free(&r);
    }
    assert_rel(sd[0], sd[1], 0.01);
    gear_free(&f.g);
}

/* A global phase (CRS2, then BOBYQA from its best point) recovers the truth too, within the
 * budget; a global phase NLopt lacks, or one that leaves the local phase nothing, is refused
 * before any run. */
static void a_global_phase_recovers_the_truth_within_its_budget(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    f.p.global = "crs2";
    f.p.global_evaluations = 60;
    if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    assert_rel(f.params[0].final, 0.0085, 0.002);
    assert_rel(f.params[1].final, 0.70, 0.002);
    assert_true(r.evaluations <= f.p.max_evaluations && r.evaluations > 60);
    calibrate_result_free(&r);
    f.p.global = "annealing";
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
    assert_non_null(strstr(err, "global = 'annealing': expected mlsl, crs2 or isres"));
    f.p.global = "mlsl";
    f.p.global_evaluations = f.p.max_evaluations;
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
    assert_non_null(strstr(err, "global_evaluations = 300: expected 1 to max_evaluations - 1"));
    f.p.global_evaluations = 10;
    f.params[0].prior_sd = -1.0;
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
    assert_non_null(strstr(err, "prior sd -1: expected a finite sd of at least 1e-6"));
    /* NaN was taken for no prior; a vanishing sd put 1 / sd^2 = inf in the posterior and
     * printed the held parameter "+- free, UNIDENTIFIED" */
    double bad_sd[] = {NAN, 1e-300, INFINITY};
    for (size_t k = 0; k < sizeof bad_sd / sizeof bad_sd[0]; k++) {
        f.params[0].prior_sd = bad_sd[k];
        assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
        assert_non_null(strstr(err, "expected a finite sd of at least 1e-6"));
        assert_int_equal(calibrate_check_params(&f.g, NULL, f.params, 2, err, sizeof err), -1);
    }
    /* a mean outside the bounds fought them, and its prior term was read as a misfit */
    f.params[0].prior_sd = 0.1 * (f.params[0].upper - f.params[0].lower);
    f.params[0].prior_mean = f.params[0].upper + f.params[0].prior_sd;
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), -1);
    assert_non_null(strstr(err, "outside the bounds"));
    f.params[0].prior_mean = f.params[0].lower;
    assert_int_equal(calibrate_check(&f.p, err, sizeof err), 0);
    gear_free(&f.g);
}

/* A point of a curve by its path: "tire.curve[3]" is the tire curve's third force, read and
 * set; a point the curve lacks, or a malformed index, is no parameter. */
static void a_curve_point_is_a_parameter(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    double v;
    assert_int_equal(gear_get_parameter(&g, "tire.curve[3]", &v), 0);
    assert_near(v, 390e3, 1e-9);
    assert_int_equal(gear_set_parameter(&g, &g, "tire.curve[3]", 400e3), 0);
    assert_near(g.tire.curve.y[2], 400e3, 1e-9);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[5]", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[0]", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[2", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[x]", &v), -1);
    /* one spelling of a point: another would free it twice past the duplicate check */
    assert_int_equal(gear_get_parameter(&g, "tire.curve[02]", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[+2]", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[ 2]", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[-1]", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "tire.curve[1.5]", &v), -1);
    struct calibrate_param twice[2] = {{.path = "tire.curve[2]", .lower = 1e5, .upper = 3e5},
                                       {.path = "tire.curve[02]", .lower = 1e5, .upper = 3e5}};
    assert_int_equal(calibrate_check_params(&g, NULL, twice, 2, err, sizeof err), -1);
    assert_int_equal(gear_get_parameter(&g, "strut.oil.main.orifice[1]", &v), -1); /* no pin */
    struct calibrate_param both[2] = {{.path = "tire.curve[2]", .lower = 1e5, .upper = 3e5},
                                      {.path = "tire.progression", .lower = 0, .upper = 1}};
    assert_int_equal(calibrate_check_params(&g, NULL, both, 2, err, sizeof err), -1);
    assert_non_null(strstr(err, "free one or the other"));
    gear_free(&g);
}

/* Stopped in MLSL's global phase, the calibration keeps the best point it evaluated (NLopt gave
 * back the stopped local search's start: the start's objective). */
static void a_stopped_global_phase_keeps_its_best_point(void **state)
{
    (void)state;
    struct fixture f;
    char err[1024];
    fixture_open(&f);
    f.p.global = "mlsl";
    f.p.global_evaluations = 100;
    f.p.on_evaluation = count_evaluation;
    f.p.stop = stop_after;
    evaluations_seen = 0;
    stop_at = 30;
    least_seen = INFINITY;
    if (calibrate_check(&f.p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&f.p, &r)) fail_msg("%s", r.message);
    assert_int_equal(r.status, CALIBRATE_STOPPED);
    assert_true(least_seen < r.start_objective);
    assert_rel(r.final_objective, least_seen, 1e-9);
    calibrate_result_free(&r);
    gear_free(&f.g);
}

/* A drop test's actual sink speed is a parameter too: figures made at 5.1 m/s by a gear of
 * V0 = 0.0085 m3, stored as a drop at 5 m/s, give back both the volume and the 2 % deviation;
 * the deviation is the targets', the predictions run at their own speed. */
static void a_drop_tests_sink_speed_deviation_is_recovered(void **state)
{
    (void)state;
    struct gear g, truth;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(gear_copy(&truth, &g), 0);
    truth.strut.air.volume = 0.0085;
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = 0;
    struct calibrate_target t = {.condition = {.sink_speed = 5.1, .lift_ratio = 1.0}};
    struct drop_result dr;
    if (drop_run(&truth, NULL, DROP_THEORETICAL, &t.condition, &o, &dr)) fail_msg("%s", dr.message);
    for (int m = 0; m < METRIC_COUNT; m++)
        t.measured[m] = NAN;
    for (size_t k = 0; k < 4; k++)
        t.measured[tables34[k]] = dr.metrics.v[tables34[k]];
    drop_result_free(&dr);
    t.condition.sink_speed = 5.0; /* as the rig's plan says */
    struct calibrate_param params[2] = {
        {.path = "strut.air.volume", .lower = 0.0079, .upper = 0.0100, .prior_mean = NAN},
        {.path = "drop.sink_speed",
         .lower = -0.05,
         .upper = 0.05,
         .prior_sd = 0.03,
         .prior_mean = NAN}};
    struct drop_condition predict = {.sink_speed = 6.0, .lift_ratio = 1.0};
    struct calibrate_problem p = {.gear = &g,
                                  .model = DROP_THEORETICAL,
                                  .params = params,
                                  .nparams = 2,
                                  .targets = &t,
                                  .ntargets = 1,
                                  .max_evaluations = 300,
                                  .xtol = 1e-8,
                                  .noise = 1e-4,
                                  .predict = &predict,
                                  .npredict = 1};
    for (size_t k = 0; k < 4; k++)
        p.weight[tables34[k]] = 1.0;
    drop_options_default(&p.options);
    if (calibrate_check(&p, err, sizeof err)) fail_msg("%s", err);
    assert_near(params[1].start, 0.0, 0.0);
    struct calibrate_result r;
    if (calibrate_run(&p, &r)) fail_msg("%s", r.message);
    assert_rel(params[0].final, 0.0085, 0.003);
    assert_near(params[1].final, 0.02, 0.001);
    /* the prediction at 6 m/s is the truth's at 6 m/s, not at 6.12 */
    if (drop_run(&truth, NULL, DROP_THEORETICAL, &predict, &o, &dr)) fail_msg("%s", dr.message);
    assert_rel(r.predicted[METRIC_MAX_STROKE], dr.metrics.v[METRIC_MAX_STROKE], 0.002);
    drop_result_free(&dr);
    calibrate_result_free(&r);
    gear_free(&truth);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(calibration_recovers_known_parameters),
        cmocka_unit_test(a_point_the_gear_lacks_says_what_it_has),
        cmocka_unit_test(a_calibration_that_cannot_converge_stops_at_its_budget),
        cmocka_unit_test(an_interrupt_stops_the_search_after_the_evaluation_under_way),
        cmocka_unit_test(bounds_without_a_valid_gear_are_refused_before_any_run),
        cmocka_unit_test(the_optimum_never_violates_its_constraints),
        cmocka_unit_test(calibration_recovers_a_rig_parameter),
        cmocka_unit_test(calibration_on_time_histories_recovers_the_air_volume),
        cmocka_unit_test(a_rig_is_for_the_rig_model_only),
        cmocka_unit_test(too_many_targets_are_refused),
        cmocka_unit_test(a_parameter_freed_twice_is_refused),
        cmocka_unit_test(the_covariance_is_the_inverse_of_the_weighted_normal_matrix),
        cmocka_unit_test(a_parameter_the_data_cannot_see_is_flagged),
        cmocka_unit_test(a_figure_the_data_hold_has_a_finite_band_along_a_free_direction),
        cmocka_unit_test(a_parameters_flag_does_not_depend_on_anothers_bounds),
        cmocka_unit_test(a_global_phase_recovers_the_truth_within_its_budget),
        cmocka_unit_test(a_curve_point_is_a_parameter),
        cmocka_unit_test(a_stopped_global_phase_keeps_its_best_point),
        cmocka_unit_test(a_drop_tests_sink_speed_deviation_is_recovered),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
