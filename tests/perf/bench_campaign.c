/* bench_campaign: a campaign's cost against the bare simulations it makes (make perf).
 * 1 000 theoretical drops of the paper gear (sink speed swept 3-8 m/s, 0.6 s, 1 kHz history
 * kept): first simulated bare in this process, then as `droptest run tests/lua/sweep.lua
 * --jobs 1` (metrics stored, histories kept, runs committed in groups). Then the peak resident
 * memory of the same campaign at 100 and at 10 000 runs; a full-history campaign's bytes a run
 * in the store; and the 100 000-run metrics-only sweep (--param history=none): its wall time,
 * runs a second, bytes a run and peak RSS. The last line is one JSON object.
 * usage: bench_campaign DROPTEST [WORKDIR] */
#define _DEFAULT_SOURCE /* wait4 */
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "perf.h"
#include "drop.h"
#include "gearfile.h"

/* Runs the campaign of n drops keeping history (full, none, a rate) in a child; its wall time
 * (s), peak RSS (KiB) and the store's bytes a run (bytes may be NULL). */
static int campaign_jobs(const char *bin, const char *dir, int n, const char *history,
                         const char *jobs, double *wall, long *rss, double *bytes)
{
    char db[1024], param[64], side[1100], keep[64];
    snprintf(db, sizeof db, "%s/bench_campaign.db", dir);
    remove(db);
    snprintf(side, sizeof side, "%s-wal", db);
    remove(side);
    snprintf(param, sizeof param, "n=%d", n);
    snprintf(keep, sizeof keep, "history=%s", history);
    sync(); /* the last campaign's dirty pages written out first: they are not this one's */
    double t0 = perf_now();
    pid_t pid = fork();
    if (pid == 0) {
        freopen("/dev/null", "w", stdout);
        execl(bin, bin, "run", DROPTEST_SOURCE_DIR "/tests/lua/sweep.lua", "--db", db, "--param",
              param, "--param", keep, "--jobs", jobs, (char *)NULL);
        _exit(127);
    }
    int status;
    struct rusage ru;
    if (wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "bench_campaign: the %d-run campaign failed (status %d)\n", n, status);
        return -1;
    }
    *wall = perf_now() - t0;
    *rss = ru.ru_maxrss;
    struct stat st; /* the last connection's close checkpointed the WAL into the file */
    if (bytes) *bytes = stat(db, &st) == 0 ? (double)st.st_size / n : -1.0;
    remove(db);
    return 0;
}

/* At --jobs 1: one process against the bare runs' one. */
static int campaign_kept(const char *bin, const char *dir, int n, const char *history, double *wall,
                         long *rss, double *bytes)
{
    return campaign_jobs(bin, dir, n, history, "1", wall, rss, bytes);
}

/* The campaign of n drops, histories kept whole. */
static int campaign(const char *bin, const char *dir, int n, double *wall, long *rss)
{
    return campaign_kept(bin, dir, n, "full", wall, rss, NULL);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bench_campaign DROPTEST [WORKDIR]\n");
        return 2;
    }
    const char *dir = argc > 2 ? argv[2] : ".";
    struct gear g;
    char err[1024];
    if (gearfile_load(DROPTEST_SOURCE_DIR "/tests/lua/gear.lua", &g, err, sizeof err)) {
        fprintf(stderr, "bench_campaign: %s\n", err);
        return 2;
    }
    const int n = 1000;
    struct drop_options o;
    drop_options_default(&o);
    o.duration = 0.6;
    sync();
    double t0 = perf_now();
    for (int i = 0; i < n; i++) { /* the campaign's sweep: 3 + 5 (i - 1) / n m/s */
        struct drop_condition c = {
            .sink_speed = 3.0 + 5.0 * i / n, .lift_ratio = 1.0, .release_height = 0.0};
        struct drop_result r;
        if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) return 1;
        drop_result_free(&r);
    }
    double bare = perf_now() - t0, wall, wall100, wall10k, wall_full, bytes_full, wall100k,
           bytes100k, wall100k2, bytes100k2;
    long rss, rss100, rss10k, rss_full, rss100k, rss100k2;
    if (campaign(argv[1], dir, n, &wall, &rss) || campaign(argv[1], dir, 100, &wall100, &rss100) ||
        campaign(argv[1], dir, 10000, &wall10k, &rss10k) ||
        campaign_kept(argv[1], dir, 1000, "full", &wall_full, &rss_full, &bytes_full) ||
        campaign_kept(argv[1], dir, 100000, "none", &wall100k, &rss100k, &bytes100k) ||
        campaign_jobs(argv[1], dir, 100000, "none", "2", &wall100k2, &rss100k2, &bytes100k2))
        return 1;
    printf("1000 bare simulations: %.3f s; the 1000-run campaign: %.3f s (%.2f x)\n", bare, wall,
           wall / bare);
    printf("peak RSS: 100 runs %ld KiB, 1000 runs %ld KiB, 10000 runs %ld KiB (%+.1f %% over 100; "
           "10000 runs took %.1f s)\n",
           rss100, rss, rss10k, 100.0 * (rss10k - rss100) / rss100, wall10k);
    printf("full histories: %.0f bytes a run (1000 runs)\n", bytes_full);
    printf("100000 metrics-only runs: %.1f s, %.0f runs/s, %.0f bytes a run, peak RSS %ld KiB\n",
           wall100k, 100000 / wall100k, bytes100k, rss100k);
    printf("the same at --jobs 2: %.1f s, %.0f runs/s (%.2f x), %.0f bytes a run, peak RSS %ld KiB "
           "(the largest process)\n",
           wall100k2, 100000 / wall100k2, wall100k / wall100k2, bytes100k2, rss100k2);
    printf("{\"bare_s\": %.3f, \"campaign_s\": %.3f, \"ratio\": %.3f, \"rss_100_kib\": %ld, "
           "\"rss_10000_kib\": %ld, \"full_bytes_run\": %.0f, \"none_100000_s\": %.1f, "
           "\"none_100000_runs_s\": %.0f, \"none_bytes_run\": %.0f, \"none_100000_rss_kib\": %ld, "
           "\"none_100000_jobs2_s\": %.1f}\n",
           bare, wall, wall / bare, rss100, rss10k, bytes_full, wall100k, 100000 / wall100k,
           bytes100k, rss100k, wall100k2);
    gear_free(&g);
    return 0;
}
