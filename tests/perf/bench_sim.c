/* bench_sim: the speed of one drop on the virtual rig (make perf): the paper gear on the
 * paper rig at 5 m/s through the bench layer as the procedure drives it (weigh, ballast,
 * pressure, zero point, raise, zero, arm, release, capture at 2 kHz with 8x oversampled truth)
 * and the metrics read off its channels, repeated; per-drop wall times by CLOCK_MONOTONIC.
 * The last line is one JSON object: median_ms_per_drop, samples.
 *   bench_sim [GEAR RIG [ROUNDS]] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "gearfile.h"
#include "perf.h"
#include "rigfile.h"

int main(int argc, char **argv)
{
    const char *gpath = argc > 2 ? argv[1] : DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua";
    const char *rpath = argc > 2 ? argv[2] : DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua";
    int rounds = argc > 3 ? atoi(argv[3]) : 50;
    struct gear g;
    struct rig rig;
    char err[1024];
    if (gearfile_load(gpath, &g, err, sizeof err) || rigfile_load(rpath, &rig, err, sizeof err)) {
        fprintf(stderr, "bench_sim: %s\n", err);
        return 2;
    }
    double mass = g.sprung_mass + g.unsprung_mass, h = 25.0 / (2.0 * DROP_G);
    double *ms = malloc((size_t)rounds * sizeof *ms);
    size_t samples = 0;
    for (int i = 0; i < rounds; i++) {
        struct bench_sim_params p;
        bench_sim_defaults(&p);
        p.seed = (uint64_t)i + 1;
        double t0 = perf_now();
        const struct bench_driver *d;
        void *self;
        struct bench *b;
        if (bench_sim_new(&g, &rig, &p, "perf", &d, &self, err, sizeof err) ||
            bench_open(&b, d, self, 600.0, NULL)) {
            fprintf(stderr, "bench_sim: %s\n", err);
            return 1;
        }
        double m, x;
        struct bench_setup plan = {.drop_mass = mass,
                                   .unsprung_mass = g.unsprung_mass,
                                   .piston_area = rig_piston_area(&rig),
                                   .sink_speed = 5.0,
                                   .lift_ratio = 1.0};
        struct bench_record rec;
        struct metrics mt;
        int rc = bench_weigh(b, &m, err, sizeof err) ||
                 bench_set_ballast(b, mass - m, err, sizeof err) ||
                 bench_set_pressure(b, mass * DROP_G / rig_piston_area(&rig), err, sizeof err) ||
                 bench_read_pressure(b, &x, err, sizeof err) ||
                 bench_zero_point(b, err, sizeof err) || bench_raise(b, h, err, sizeof err) ||
                 bench_read_height(b, &x, err, sizeof err) || bench_zero(b, err, sizeof err) ||
                 bench_arm(b, 2000.0, 1.3, err, sizeof err) || bench_release(b, err, sizeof err) ||
                 bench_capture(b, &plan, &rec, err, sizeof err) ||
                 bench_analyse(&rec, &mt, err, sizeof err);
        bench_close(b);
        ms[i] = 1e3 * (perf_now() - t0);
        if (rc) {
            fprintf(stderr, "bench_sim: %s\n", err);
            return 1;
        }
        samples = rec.h.n;
        bench_record_free(&rec);
    }
    qsort(ms, (size_t)rounds, sizeof *ms, perf_cmp);
    printf("virtual-rig drops: %d at 5 m/s from %.3f m, 1.3 s recorded at 2 kHz (%zu samples), "
           "truth at 16 kHz\n",
           rounds, h, samples);
    printf("per drop: min %.3f ms, median %.3f ms, p90 %.3f ms\n", ms[0], ms[rounds / 2],
           ms[(int)(0.9 * rounds)]);
    printf("{\"median_ms_per_drop\": %.4f, \"samples\": %zu, \"drops\": %d}\n", ms[rounds / 2],
           samples, rounds);
    free(ms);
    gear_free(&g);
    rig_free(&rig);
    return 0;
}
