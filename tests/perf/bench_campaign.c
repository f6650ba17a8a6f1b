/* bench_campaign: a campaign's cost against the bare simulations it makes (make perf).
 * 1 000 theoretical drops of the paper gear (sink speed swept 3-8 m/s, 0.6 s, 1 kHz history
 * kept): first simulated bare in this process, then as `droptest run tests/lua/sweep.lua
 * --jobs 1` (metrics stored, histories kept, one transaction a run). Then the peak resident
 * memory of the same campaign at 100 and at 10 000 runs. The last line is one JSON object.
 * usage: bench_campaign DROPTEST [WORKDIR] */
#define _DEFAULT_SOURCE /* wait4 */
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "perf.h"
#include "drop.h"
#include "gearfile.h"

/* Runs the campaign of n drops in a child; its wall time (s) and peak RSS (KiB). */
static int campaign(const char *bin, const char *dir, int n, double *wall, long *rss)
{
    char db[1024], param[64], side[1100];
    snprintf(db, sizeof db, "%s/bench_campaign.db", dir);
    remove(db);
    snprintf(side, sizeof side, "%s-wal", db);
    remove(side);
    snprintf(param, sizeof param, "n=%d", n);
    sync(); /* the last campaign's dirty pages written out first: they are not this one's */
    double t0 = perf_now();
    pid_t pid = fork();
    if (pid == 0) {
        freopen("/dev/null", "w", stdout);
        execl(bin, bin, "run", DROPTEST_SOURCE_DIR "/tests/lua/sweep.lua", "--db", db, "--param",
              param, "--jobs", "1", (char *)NULL); /* the bare runs' one process against one */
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
    remove(db);
    return 0;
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
    double bare = perf_now() - t0, wall, wall100, wall10k;
    long rss, rss100, rss10k;
    if (campaign(argv[1], dir, n, &wall, &rss) || campaign(argv[1], dir, 100, &wall100, &rss100) ||
        campaign(argv[1], dir, 10000, &wall10k, &rss10k))
        return 1;
    printf("1000 bare simulations: %.3f s; the 1000-run campaign: %.3f s (%.2f x)\n", bare, wall,
           wall / bare);
    printf("peak RSS: 100 runs %ld KiB, 1000 runs %ld KiB, 10000 runs %ld KiB (%+.1f %% over 100; "
           "10000 runs took %.1f s)\n",
           rss100, rss, rss10k, 100.0 * (rss10k - rss100) / rss100, wall10k);
    printf("{\"bare_s\": %.3f, \"campaign_s\": %.3f, \"ratio\": %.3f, \"rss_100_kib\": %ld, "
           "\"rss_10000_kib\": %ld}\n",
           bare, wall, wall / bare, rss100, rss10k);
    gear_free(&g);
    return 0;
}
