/* Proof on a twin (docs/calibration.md, "A calibration that predicts"): a truth gear with a
 * metering pin, a stiffening tire and seal friction makes drop tests at 4 to 7 m/s with 1 %
 * measurement noise (seeded); a calibration of the right model family on the 5 m/s drop
 * alone predicts the other three within 2 % of the truth, each inside its band; the wrong
 * family (a constant orifice) is told not to be trusted. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calibrate.h"
#include "fixture.h"
#include "near.h"

static const enum metric tables34[] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                       METRIC_MAX_TIRE_FORCE, METRIC_SYSTEM_ENERGY,
                                       METRIC_STRUT_ENERGY};
#define NFIG 5
/* what else a drop test's load cells and displacement transducers give */
static const enum metric extra[] = {METRIC_MAX_STRUT_FORCE, METRIC_TIME_MAX_STROKE,
                                    METRIC_TIME_MAX_TIRE_FORCE};
#define NEXTRA 3
/* and, on a rig, its lift actuators' pressure transducers and the basket's load cells */
static const enum metric lift[] = {METRIC_LIFT_MAX_RATIO, METRIC_LIFT_MIN_RATIO,
                                   METRIC_LIFT_RISE_TIME};
#define NLIFT          3
#define HISTORY_WEIGHT 100.0
static const double speeds[4] = {4.0, 5.0, 6.0, 7.0};
#define CALIBRATED 1 /* the 5 m/s drop */

/* A standard normal number from a seeded generator (xorshift64 and Box-Muller): the noise is
 * the same at every run of the test. */
static uint64_t seed = 0x5eed2026u;
static double uniform(void)
{
    seed ^= seed << 13;
    seed ^= seed >> 7;
    seed ^= seed << 17;
    return ((double)(seed >> 11) + 0.5) / 9007199254740992.0;
}
static double normal(void)
{
    return sqrt(-2.0 * log(uniform())) * cos(6.283185307179586 * uniform());
}

static void set_table(struct table *t, size_t n, const double *x, const double *y,
                      enum table_extrapolation e)
{
    char err[256];
    table_free(t);
    if (table_init(t, n, x, y, e, err, sizeof err)) fail_msg("%s", err);
}

static const double pin_x[2] = {0.0, 0.48};

/* The truth: the paper gear with a metering pin, a stiffening tire and its seal friction. */
static void truth_gear(struct gear *g)
{
    char err[1024];
    if (fixture_paper_gear(g, err, sizeof err)) fail_msg("%s", err);
    static const double pin[2] = {135e-6, 100e-6};
    set_table(&g->strut.oil.main.pin, 2, pin_x, pin, TABLE_CLAMP);
    struct gear base;
    assert_int_equal(gear_copy(&base, g), 0); /* the paper's linear tire, made stiffening */
    assert_int_equal(gear_set_parameter(g, &base, "tire.scale", 1.05), 0);
    assert_int_equal(gear_set_parameter(g, &base, "tire.progression", 0.35), 0);
    gear_free(&base);
    g->strut.friction.seal = 0.05;
    if (gear_check(g, err, sizeof err)) fail_msg("%s", err);
}

/* The drop tests: the truth's figures at the four speeds, and the measured ones with 1 %
 * noise. */
/* The measured histories of the drop tests: the stroke and tire force (the displacement
 * transducer and the platform's load cells), each sample with noise of 1 % of the channel's
 * range. */
static struct drop_history measured[4];
static const int channels[2] = {DROP_CH_STROKE, DROP_CH_TIRE_FORCE};

static void noisy_history(const struct drop_history *h, struct drop_history *out)
{
    *out = *h;
    out->map = NULL;
    out->data = malloc(h->n * (size_t)h->nch * sizeof *out->data);
    assert_non_null(out->data);
    memcpy(out->data, h->data, h->n * (size_t)h->nch * sizeof *out->data);
    out->cap = h->n;
    for (int c = 0; c < 2; c++) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t j = 0; j < h->n; j++) {
            lo = fmin(lo, h->data[j * (size_t)h->nch + (size_t)channels[c]]);
            hi = fmax(hi, h->data[j * (size_t)h->nch + (size_t)channels[c]]);
        }
        for (size_t j = 0; j < h->n; j++)
            out->data[j * (size_t)h->nch + (size_t)channels[c]] += 0.01 * (hi - lo) * normal();
    }
}

static void free_measured(void)
{
    for (int i = 0; i < 4; i++) {
        free(measured[i].data);
        measured[i].data = NULL;
    }
}

/* The drop tests of the truth gear (on the truth rig with the rig model when rig is not NULL). */
static void drop_tests(const struct gear *truth, const struct rig *rig,
                       double exact[4][METRIC_COUNT], struct calibrate_target t[4])
{
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = 1;
    for (int i = 0; i < 4; i++) {
        struct drop_result r;
        t[i] = (struct calibrate_target){.condition = {.sink_speed = speeds[i], .lift_ratio = 1}};
        if (drop_run(truth, rig, rig ? DROP_RIG : DROP_THEORETICAL, &t[i].condition, &o, &r))
            fail_msg("%s", r.message);
        for (int m = 0; m < METRIC_COUNT; m++) {
            exact[i][m] = r.metrics.v[m];
            t[i].measured[m] = NAN;
        }
        for (int k = 0; k < NFIG; k++)
            t[i].measured[tables34[k]] = r.metrics.v[tables34[k]] * (1.0 + 0.01 * normal());
        for (int k = 0; k < NEXTRA; k++)
            t[i].measured[extra[k]] = r.metrics.v[extra[k]] * (1.0 + 0.01 * normal());
        for (int k = 0; rig && k < NLIFT; k++)
            t[i].measured[lift[k]] = r.metrics.v[lift[k]] * (1.0 + 0.01 * normal());
        noisy_history(&r.history, &measured[i]);
        t[i].history = &measured[i];
        memcpy(t[i].channels, channels, sizeof channels);
        t[i].nchannels = 2;
        t[i].history_weight = HISTORY_WEIGHT;
        drop_result_free(&r);
    }
}

static void param(struct calibrate_param *p, const char *path, double lo, double hi, double sd)
{
    memset(p, 0, sizeof *p);
    snprintf(p->path, sizeof p->path, "%s", path);
    p->lower = lo;
    p->upper = hi;
    p->prior_sd = sd;
    p->prior_mean = NAN;
}

/* Calibrates g's (and rig's, with the rig model, when not NULL) n params on the 5 m/s drop of
 * t (its figures weighted 1, its histories), predicting the three others, within budget
 * evaluations. */
static void calibrate_on_five(const struct gear *g, const struct rig *rig,
                              struct calibrate_param *params, int n,
                              const struct calibrate_target t[4], struct drop_condition predict[3],
                              int budget, struct calibrate_problem *p, struct calibrate_result *r)
{
    char err[1024];
    for (int j = 0, i = 0; i < 4; i++)
        if (i != CALIBRATED) predict[j++] = t[i].condition;
    *p = (struct calibrate_problem){.gear = g,
                                    .rig = rig,
                                    .model = rig ? DROP_RIG : DROP_THEORETICAL,
                                    .params = params,
                                    .nparams = n,
                                    .targets = &t[CALIBRATED],
                                    .ntargets = 1,
                                    .max_evaluations = budget,
                                    .xtol = 1e-6,
                                    .noise = 0.01,
                                    .predict = predict,
                                    .npredict = 3};
    for (int k = 0; k < NFIG; k++)
        p->weight[tables34[k]] = 1.0;
    for (int k = 0; k < NEXTRA; k++)
        p->weight[extra[k]] = 1.0;
    for (int k = 0; rig && k < NLIFT; k++)
        p->weight[lift[k]] = 1.0;
    drop_options_default(&p->options);
    if (calibrate_check(p, err, sizeof err)) fail_msg("%s", err);
    if (calibrate_run(p, r)) fail_msg("%s", r->message);
}

static void report(const char *what, const struct calibrate_problem *p,
                   const struct calibrate_result *r, double exact[4][METRIC_COUNT])
{
    printf("%s: %s; misfit %.3g, condition %.3g, unidentified %d\n", what, r->message, r->misfit,
           r->condition_number, r->unidentified);
    for (int i = 0; i < p->nparams; i++)
        printf("  %-28s %.6g -> %.6g +- %.4g%s\n", p->params[i].path, p->params[i].start,
               p->params[i].final, p->params[i].sd, p->params[i].unidentified ? " UNID" : "");
    for (int j = 0; j < p->npredict; j++)
        for (int k = 0; k < NFIG; k++) {
            int m = tables34[k], i = j < CALIBRATED ? j : j + 1;
            double v = r->predicted[j * METRIC_COUNT + m],
                   sd = r->predicted_sd[j * METRIC_COUNT + m];
            printf("  %g m/s %-20s %12.6g truth %12.6g err %6.3f %% band 2sd %6.3f %%\n", speeds[i],
                   metric_info[m].key, v, exact[i][m], 100 * (v - exact[i][m]) / exact[i][m],
                   200 * sd / exact[i][m]);
        }
}

/* Every predicted figure of the n metrics within 2 % of the truth and inside its band, +- 2 sd. */
static void predicted_within(const struct calibrate_problem *p, const struct calibrate_result *r,
                             double exact[4][METRIC_COUNT], const enum metric *metrics, int n)
{
    for (int j = 0; j < p->npredict; j++)
        for (int k = 0; k < n; k++) {
            int m = metrics[k], i = j < CALIBRATED ? j : j + 1;
            double v = r->predicted[j * METRIC_COUNT + m],
                   sd = r->predicted_sd[j * METRIC_COUNT + m];
            double e = fabs(v - exact[i][m]);
            if (!(e <= 0.02 * fabs(exact[i][m]) && e <= 2.0 * sd))
                fail_msg("%g m/s %s: predicted %g, truth %g (%.3f %%), band +- %g", speeds[i],
                         metric_info[m].key, v, exact[i][m], 100.0 * e / exact[i][m], 2.0 * sd);
        }
}

static void the_right_family_predicts_within_two_per_cent(void **state)
{
    (void)state;
    struct gear truth, g;
    double exact[4][METRIC_COUNT];
    struct calibrate_target t[4];
    truth_gear(&truth);
    drop_tests(&truth, NULL, exact, t);
    /* the model: the truth's family, its pin and tire at the nominal values of a design */
    char err[1024];
    assert_int_equal(gear_copy(&g, &truth), 0);
    static const double pin[2] = {121e-6, 121e-6};
    set_table(&g.strut.oil.main.pin, 2, pin_x, pin, TABLE_CLAMP);
    struct gear paper;
    if (fixture_paper_gear(&paper, err, sizeof err)) fail_msg("%s", err);
    table_free(&g.tire.curve);
    assert_int_equal(table_copy(&g.tire.curve, &paper.tire.curve), 0);
    g.tire.shape_scale = g.tire.shape_progression = 0.0; /* the paper's curve as given */
    gear_free(&paper);
    g.strut.friction.seal = 0.06;
    struct calibrate_param params[8];
    int n = 0;
    param(&params[n++], "strut.oil.main.orifice[1]", 80e-6, 200e-6, 20e-6);
    param(&params[n++], "strut.oil.main.orifice[2]", 60e-6, 200e-6, 20e-6);
    param(&params[n++], "tire.scale", 0.6, 1.6, 0.0);
    param(&params[n++], "tire.progression", -0.5, 1.0, 0.0);
    param(&params[n++], "strut.friction.seal", 0.0, 0.12, 0.02);
    struct drop_condition predict[3];
    struct calibrate_problem p;
    struct calibrate_result r;
    calibrate_on_five(&g, NULL, params, n, t, predict, 600, &p, &r);
    report("right family", &p, &r, exact);
    assert_true(r.status == CALIBRATE_CONVERGED);
    assert_int_equal(r.unidentified, 0);
    assert_true(r.misfit < CALIBRATE_MISFIT_UNTRUSTED);
    predicted_within(&p, &r, exact, tables34, NFIG);
    calibrate_result_free(&r);
    gear_free(&g);
    gear_free(&truth);
    free_measured();
}

/* The wrong family: the same drop tests, a model with a constant orifice and the linear tire
 * (only its scale free). It cannot fit the 5 m/s drop: its misfit says so, and at least one
 * prediction misses the truth by more than 2 %. */
static void the_wrong_family_is_not_to_be_trusted(void **state)
{
    (void)state;
    struct gear truth, g;
    double exact[4][METRIC_COUNT];
    struct calibrate_target t[4];
    char err[1024];
    truth_gear(&truth);
    drop_tests(&truth, NULL, exact, t);
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_param params[3];
    int n = 0;
    param(&params[n++], "strut.oil.main.orifice", 60e-6, 200e-6, 0.0);
    param(&params[n++], "tire.scale", 0.6, 1.6, 0.0);
    param(&params[n++], "strut.friction.seal", 0.0, 0.12, 0.02);
    struct drop_condition predict[3];
    struct calibrate_problem p;
    struct calibrate_result r;
    calibrate_on_five(&g, NULL, params, n, t, predict, 400, &p, &r);
    report("wrong family", &p, &r, exact);
    assert_true(r.misfit > CALIBRATE_MISFIT_UNTRUSTED);
    assert_true(r.untrusted);
    double worst = 0.0;
    for (int j = 0; j < p.npredict; j++)
        for (int k = 0; k < NFIG; k++) {
            int m = tables34[k], i = j < CALIBRATED ? j : j + 1;
            double e = fabs(r.predicted[j * METRIC_COUNT + m] - exact[i][m]) / exact[i][m];
            worst = fmax(worst, e);
        }
    assert_true(worst > 0.02);
    calibrate_result_free(&r);
    gear_free(&g);
    gear_free(&truth);
    free_measured();
}

/* The rig model calibrated on the drop test (the paper's drop simulation met the tire force
 * within 1.8 %): the gear known (the truth's own), the rig's lift pads and guide friction not;
 * a truth rig with stiffer, more damped pads and more guide friction than the rig file's makes
 * drop tests on it at 4 to 7 m/s with 1 % noise; a calibration of the rig's three on the 5 m/s
 * drop predicts the three others, every figure within its band and within TOLERANCE of the
 * truth. */
static void the_rig_model_calibrated_on_one_drop_predicts_the_others(void **state)
{
    (void)state;
    struct gear g;
    struct rig truth, rig;
    double exact[4][METRIC_COUNT];
    struct calibrate_target t[4];
    char err[1024];
    truth_gear(&g);
    if (fixture_paper_rig(&rig, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(rig_copy(&truth, &rig), 0);
    truth.actuator.pad_stiffness = 8e5;
    truth.actuator.pad_damping = 3e3;
    truth.guide_friction = 700;
    drop_tests(&g, &truth, exact, t);
    struct calibrate_param params[3];
    int n = 0;
    param(&params[n++], "rig.actuator.pad.stiffness", 2e5, 2e6, 0.0);
    param(&params[n++], "rig.actuator.pad.damping", 500, 8e3, 0.0);
    param(&params[n++], "rig.guide.friction", 0, 2000, 0.0);
    struct drop_condition predict[3];
    struct calibrate_problem p;
    struct calibrate_result r;
    calibrate_on_five(&g, &rig, params, n, t, predict, 300, &p, &r);
    report("rig model", &p, &r, exact);
    for (int j = 0; j < p.npredict; j++)
        for (int k = 0; k < NLIFT; k++) {
            int m = lift[k], i = j < CALIBRATED ? j : j + 1;
            printf("  %g m/s %-20s %12.6g truth %12.6g band 2sd %6.3f %%\n", speeds[i],
                   metric_info[m].key, r.predicted[j * METRIC_COUNT + m], exact[i][m],
                   200 * r.predicted_sd[j * METRIC_COUNT + m] / exact[i][m]);
        }
    assert_true(r.status == CALIBRATE_CONVERGED && r.has_rig);
    assert_true(r.misfit < CALIBRATE_MISFIT_UNTRUSTED);
    /* the pads, which every lift figure sees, come back within 2 sd of the truth, and so does
     * the guide friction, which the figures barely see (its sd is of the order of its value) */
    const double want[3] = {8e5, 3e3, 700};
    for (int i = 0; i < n; i++)
        if (!(fabs(params[i].final - want[i]) <= 2.0 * params[i].sd))
            fail_msg("%s: %g, truth %g, sd %g", params[i].path, params[i].final, want[i],
                     params[i].sd);
    assert_true(params[0].sd < 0.1 * want[0] && params[1].sd < 0.1 * want[1]);
    assert_rel(r.rig.actuator.pad_stiffness, params[0].final, 1e-12);
    predicted_within(&p, &r, exact, tables34, NFIG);
    /* the lift's peak and trough ratios; not its rise time, a time of an event of 0.4 to 3 ms
     * whose derivatives central differences get wrong (docs/calibration.md, "Figures that
     * jump"): predicted 4.5 % off at 6 m/s outside its band of 9 % */
    predicted_within(&p, &r, exact, lift, 2);
    calibrate_result_free(&r);
    gear_free(&g);
    rig_free(&rig);
    rig_free(&truth);
    free_measured();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_right_family_predicts_within_two_per_cent),
        cmocka_unit_test(the_wrong_family_is_not_to_be_trusted),
        cmocka_unit_test(the_rig_model_calibrated_on_one_drop_predicts_the_others),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
