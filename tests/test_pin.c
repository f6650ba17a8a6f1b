/* The figures of the paper gear pinned: what SUNDIALS built from Debian's source package with -O2
 * (the default build) and Debian's own libsundials (-DDROPTEST_SYSTEM_SUNDIALS=ON) must both give,
 * because they are the same algorithm compiled differently. Pinned from the release of
 * 2026-12-16: the theoretical model at 4-7 m/s (the paper's Table 3 conditions, lift equal to
 * weight), the reduced-mass free drop and the rig model on the paper's rig at 5 m/s, with
 * drop_options_default (1 s, 1 kHz, rtol 1e-6). A change of algorithm (a new tolerance, a new
 * event, a changed equation) moves them and must re-pin them in the same commit, saying why.
 *
 * The bound: 1e-7 relative. Integrated at rtol 1e-6, a figure of the same algorithm may move by
 * rounding alone (a kernel summing in another order, a fused multiply-add) only far below the
 * solver's own error; 1e-7 is ten times under rtol and far above the 1e-15 of rounding. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <math.h>
#include <stdio.h>

#include "drop.h"
#include "gearfile.h"
#include "rigfile.h"

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"
#define PAPER_RIG  DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua"

static const enum metric pinned_metrics[] = {METRIC_MAX_CG_DISPLACEMENT,
                                             METRIC_MAX_STROKE,
                                             METRIC_MAX_TIRE_FORCE,
                                             METRIC_MAX_STRUT_FORCE,
                                             METRIC_MAX_TIRE_DEFLECTION,
                                             METRIC_SYSTEM_ENERGY,
                                             METRIC_STRUT_ENERGY,
                                             METRIC_STRUT_EFFICIENCY,
                                             METRIC_SYSTEM_EFFICIENCY,
                                             METRIC_LIFT_WORK,
                                             METRIC_REBOUND};
#define NPINNED (sizeof pinned_metrics / sizeof pinned_metrics[0])

static const struct pin {
    enum drop_model model;
    double sink_speed; /* m/s, lift ratio 1 */
    double value[NPINNED];
} pins[] = {
    {DROP_THEORETICAL,
     4.0,
     {0.44592169560322836, 0.4075142053419349, 231587.1114809246, 224970.43484834567,
      0.0593159709297857, 76761.47497798434, 71043.26219563815, 0.7749161201535227,
      0.7433105937270992, 41106.181164161535, 0.13925216740203605}},
    {DROP_THEORETICAL,
     5.0,
     {0.49523089178604013, 0.43414258297428127, 317511.9788124454, 309146.5564392713,
      0.08124683265622346, 119869.476963445, 108217.97503875954, 0.8063110361481025,
      0.7623260633165174, 45651.62663437556, 0.17405066628896038}},
    {DROP_THEORETICAL,
     6.0,
     {0.5400550599955483, 0.44949563405565846, 409820.969545912, 399582.041256638,
      0.10472859448324978, 172477.82486845192, 149961.446373591, 0.8349263771702343,
      0.7792934942980132, 49783.6308021222, 0.21631053984908313}},
    {DROP_THEORETICAL,
     7.0,
     {0.5845228298072803, 0.45873755564354385, 507051.82426435046, 494848.0114239678,
      0.12935255534329873, 234540.50539124705, 194233.62749118535, 0.8556345160810707,
      0.7913416586917786, 53882.783263536454, 0.2613349749304548}},
    {DROP_REDUCED_MASS,
     5.0,
     {0.4955427241645297, 0.43425603727144835, 322738.83161268244, 313532.78914186626,
      0.08255929893962033, 119937.0707677922, 108085.55051751278, 0.79385065609014,
      0.7499306632309504, 0.0, 0.1837656487804413}},
    /* re-pinned for the rig model's analytic Jacobian (it was CVODE's difference quotients):
     * Newton's other iterates and steps move these by up to 6.9e-6 (the strut efficiency; the
     * maximum displacement 2.7e-7), less than each one's own error at rtol 1e-6 against a run
     * at rtol 1e-11 (1.4e-5 and 7.3e-7), where the two Jacobians agree to 2e-10 */
    {DROP_RIG,
     5.0,
     {0.49432589898468166, 0.4337532338394619, 317820.58926297619, 309439.36578259122,
      0.081325252219305727, 119704.55255884335, 108161.31969549276, 0.80584903384583295,
      0.76193035189884017, 45496.91796614862, 0.17312166660377462}},
};

static void the_paper_gears_figures_are_those_pinned(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    char err[1024];
    if (gearfile_load(PAPER_GEAR, &g, err, sizeof err)) fail_msg("%s", err);
    if (rigfile_load(PAPER_RIG, &rig, err, sizeof err)) fail_msg("%s", err);
    struct drop_options o;
    drop_options_default(&o);
    o.keep_history = 0;
    for (size_t i = 0; i < sizeof pins / sizeof pins[0]; i++) {
        const struct pin *p = &pins[i];
        struct drop_condition c = {.sink_speed = p->sink_speed, .lift_ratio = 1.0};
        struct drop_result r;
        int rc = drop_run(&g, p->model == DROP_RIG ? &rig : NULL, p->model, &c, &o, &r);
        if (rc) fail_msg("%s at %g m/s: %s", drop_model_name(p->model), p->sink_speed, r.message);
        for (size_t k = 0; k < NPINNED; k++) {
            double got = r.metrics.v[pinned_metrics[k]], want = p->value[k];
            if (!(fabs(got - want) <= 1e-7 * fabs(want)))
                fail_msg("%s at %g m/s: %s = %.17g, pinned %.17g (1e-7 relative)",
                         drop_model_name(p->model), p->sink_speed,
                         metric_info[pinned_metrics[k]].key, got, want);
        }
        drop_result_free(&r);
    }
    rig_free(&rig);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_paper_gears_figures_are_those_pinned),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
