/* bench_store: the cost of storing a run (make perf). The paper gear over 3-8 m/s, 0.6 s
 * with the 1 kHz history kept; each run simulated, then stored in its own transaction in a
 * fresh database. Prints the median simulation and store times per run and the database
 * bytes per run; the last line is one JSON object. */
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <time.h>

#include "perf.h"
#include "gearfile.h"
#include "store.h"

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "bench_store.db";
    int n = argc > 2 ? atoi(argv[2]) : 300;
    char err[1024], side[1100];
    remove(path);
    snprintf(side, sizeof side, "%s-wal", path);
    remove(side);
    struct gear g;
    struct store *s;
    if (gearfile_load(DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua", &g, err, sizeof err) ||
        store_open(&s, path, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "bench_store: %s\n", err);
        return 2;
    }
    struct drop_options o;
    drop_options_default(&o);
    o.duration = 0.6;
    double *sim = malloc((size_t)n * sizeof *sim), *put = malloc((size_t)n * sizeof *put);
    for (int i = 0; i < n; i++) {
        struct drop_condition c = {
            .sink_speed = 3.0 + (i % 6), .lift_ratio = 1.0, .release_height = 0.0};
        struct drop_result r;
        double t0 = perf_now();
        if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) return 1;
        double t1 = perf_now();
        struct store_run sr = {
            0,      &g,     "paper_mlg.lua", NULL, &c,   "theoretical", NULL, &r,
            o.rate, o.rtol, t1 - t0,         NULL, NULL, NULL,          0,    NULL,
            NULL};
        if (store_put_run(s, &sr, NULL, err, sizeof err)) {
            fprintf(stderr, "bench_store: %s\n", err);
            return 1;
        }
        double t2 = perf_now();
        sim[i] = 1e3 * (t1 - t0);
        put[i] = 1e3 * (t2 - t1);
        drop_result_free(&r);
    }
    store_close(s); /* checkpoints the WAL into the file */
    struct stat st;
    stat(path, &st);
    qsort(sim, (size_t)n, sizeof *sim, perf_cmp);
    qsort(put, (size_t)n, sizeof *put, perf_cmp);
    printf("runs: %d, 0.6 s at 1 kHz (601 samples x 13 channels), one transaction each\n", n);
    printf("per run: simulate median %.3f ms, store median %.3f ms (p90 %.3f ms); %.0f bytes\n",
           sim[n / 2], put[n / 2], put[(int)(0.9 * n)], (double)st.st_size / n);
    printf("{\"median_ms_simulate\": %.4f, \"median_ms_store\": %.4f, \"bytes_per_run\": %.0f}\n",
           sim[n / 2], put[n / 2], (double)st.st_size / n);
    remove(path);
    free(sim);
    free(put);
    gear_free(&g);
    return 0;
}
