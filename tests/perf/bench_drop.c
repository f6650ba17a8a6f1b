/* bench_drop: the speed of one drop (make perf): theoretical, or with --rig FILE the rig
 * model on that rig. The paper gear over sink speeds 3-8 m/s, 0.6 s each with 1 kHz output
 * kept, repeated; per-drop wall times by CLOCK_MONOTONIC. The last line is one JSON object:
 * median_ms_per_drop, rhs_per_drop.
 *   bench_drop [--rig RIG] [GEAR [ROUNDS]] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "perf.h"
#include "drop.h"
#include "gearfile.h"
#include "rigfile.h"

int main(int argc, char **argv)
{
    const char *rig_path = NULL;
    if (argc > 2 && strcmp(argv[1], "--rig") == 0) {
        rig_path = argv[2];
        argc -= 2;
        argv += 2;
    }
    const char *path = argc > 1 ? argv[1] : DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua";
    int rounds = argc > 2 ? atoi(argv[2]) : 100;
    struct gear g;
    struct rig rig;
    char err[1024];
    if (gearfile_load(path, &g, err, sizeof err) ||
        (rig_path && rigfile_load(rig_path, &rig, err, sizeof err))) {
        fprintf(stderr, "bench_drop: %s\n", err);
        return 2;
    }
    struct drop_options o;
    drop_options_default(&o);
    o.duration = 0.6;
    o.rate = 1000.0;
    const double speeds[] = {3, 4, 5, 6, 7, 8};
    const int nspeed = sizeof speeds / sizeof speeds[0], n = rounds * nspeed;
    double *ms = malloc((size_t)n * sizeof *ms);
    long rhs = 0, steps = 0;
    struct drop_result r;
    for (int i = 0; i < n; i++) {
        struct drop_condition c = {
            .sink_speed = speeds[i % nspeed], .lift_ratio = 1.0, .release_height = 0.0};
        double t0 = perf_now();
        int rc = drop_run(&g, rig_path ? &rig : NULL, rig_path ? DROP_RIG : DROP_THEORETICAL, &c,
                          &o, &r);
        ms[i] = 1e3 * (perf_now() - t0);
        if (rc) {
            fprintf(stderr, "bench_drop: %g m/s: %s\n", c.sink_speed, r.message);
            return 1;
        }
        rhs += r.stats.rhs_evals;
        steps += r.stats.steps;
        drop_result_free(&r);
    }
    qsort(ms, (size_t)n, sizeof *ms, perf_cmp);
    printf("%s drops: %d (%d rounds of 3-8 m/s), 0.6 s each, 1 kHz history\n",
           rig_path ? "rig-model" : "theoretical", n, rounds);
    printf("per drop: min %.3f ms, median %.3f ms, p90 %.3f ms; %ld steps, %ld rhs\n", ms[0],
           ms[n / 2], ms[(int)(0.9 * n)], steps / n, rhs / n);
    printf("{\"median_ms_per_drop\": %.4f, \"rhs_per_drop\": %ld, \"steps_per_drop\": %ld, "
           "\"drops\": %d}\n",
           ms[n / 2], rhs / n, steps / n, n);
    free(ms);
    gear_free(&g);
    if (rig_path) rig_free(&rig);
    return 0;
}
