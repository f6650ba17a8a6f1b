/* The results store: migrations, refusals that leave the file untouched, faults that leave
 * nothing half-written (a lock, a full disk, SIGKILL mid-series), a reader beside a writer,
 * histories read back exactly, the Tables 3-4 report reproducing Table 3's own error
 * percentages, and every example query of docs/database.md. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "gearfile.h"
#include "rigfile.h"
#include "report.h"
#include "histcodec.h"
#include "store.h"

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"
#define PAPER_RIG  DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua"

static void pause_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static char *db_path(const char *name)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", DROPTEST_BINARY_DIR, name);
    char side[1100];
    remove(path);
    snprintf(side, sizeof side, "%s-wal", path);
    remove(side);
    snprintf(side, sizeof side, "%s-shm", path);
    remove(side);
    return path;
}

static struct store *open_ok(const char *path)
{
    struct store *s;
    char err[1024];
    if (store_open(&s, path, STORE_READ_WRITE, 2000, err, sizeof err)) fail_msg("%s", err);
    return s;
}

static void load_paper(struct gear *g)
{
    char err[512];
    if (gearfile_load(PAPER_GEAR, g, err, sizeof err)) fail_msg("%s", err);
}

static long long query_int(sqlite3 *db, const char *sql)
{
    sqlite3_stmt *st;
    long long v = -1;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        fail_msg("%s: %s", sql, sqlite3_errmsg(db));
    if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return v;
}

/* A simulated run of the paper gear at sink speed v, stored. */
static int64_t put_simulated(struct store *s, const struct gear *g, double v, int64_t campaign)
{
    struct drop_condition c = {.sink_speed = v, .lift_ratio = 1.0, .release_height = 0.0};
    struct drop_options o;
    struct drop_result r;
    char err[1024];
    drop_options_default(&o);
    o.duration = 0.6;
    if (drop_run(g, DROP_THEORETICAL, &c, &o, &r)) fail_msg("%s", r.message);
    struct store_run sr = {campaign,      g,    PAPER_GEAR, NULL,   &c,     0.0,
                           "theoretical", NULL, &r,         o.rate, o.rtol, 0.01,
                           NULL,          NULL, NULL,       0,      NULL,   NULL};
    int64_t id;
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    drop_result_free(&r);
    return id;
}

/* A rig-model run of the paper gear on the paper rig at sink speed v, stored with its rig. */
static void put_rig_run(struct store *s, const struct gear *g, double v, int64_t campaign)
{
    struct drop_condition c = {.sink_speed = v, .lift_ratio = 1.0};
    struct drop_options o;
    struct drop_result r;
    struct rig rig;
    char err[1024];
    if (rigfile_load(PAPER_RIG, &rig, err, sizeof err)) fail_msg("%s", err);
    drop_options_default(&o);
    o.duration = 0.6;
    if (drop_run_rig(g, &rig, &c, &o, &r)) fail_msg("%s", r.message);
    struct store_run sr = {.campaign_id = campaign,
                           .gear = g,
                           .gear_origin = PAPER_GEAR,
                           .condition = &c,
                           .source = "rig",
                           .result = &r,
                           .rate = o.rate,
                           .rtol = o.rtol,
                           .wall_time = -1.0,
                           .rig = &rig,
                           .rig_origin = PAPER_RIG};
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);
    drop_result_free(&r);
    rig_free(&rig);
}

/* A drop test on a bench at sink speed v, as the procedure stores one: the test, a weighing
 * step with its log, a drop (a run of source "bench" with a mapped history of two channels)
 * and the end, passed or failed. Returns the drop's run id. */
static int64_t put_bench_test(struct store *s, const struct gear *g, double v, int passed,
                              int64_t campaign)
{
    char err[1024];
    struct drop_condition c = {.sink_speed = v, .lift_ratio = 1.0};
    struct store_bench_test t = {.campaign_id = campaign,
                                 .bench_name = "virtual rig",
                                 .driver = "sim",
                                 .bench_parameters = "{\"seed\":1}",
                                 .gear = g,
                                 .gear_origin = PAPER_GEAR,
                                 .condition = &c,
                                 .label = "test",
                                 .plan_key = passed ? "bench#1" : "bench#2"};
    int64_t test, run;
    if (store_source(s, "bench", "bench", "Drop test (virtual rig)", err, sizeof err) ||
        store_bench_test_begin(s, &t, &test, err, sizeof err))
        fail_msg("%s", err);
    struct bench_log_entry log[2] = {
        {.time = 60.0, .kind = 'r', .operation = "weigh", .value = 2200.0, .unit = "kg"},
        {.time = 180.0, .kind = 'c', .operation = "ballast", .value = 7200.0, .unit = "kg"}};
    struct store_bench_step weigh = {.test_id = test,
                                     .position = 1,
                                     .name = "weigh",
                                     .status = "ok",
                                     .value = 1e-4,
                                     .limit = 0.005,
                                     .unit = "1",
                                     .log = log,
                                     .nlog = 2};
    if (store_put_bench_step(s, &weigh, err, sizeof err)) fail_msg("%s", err);
    static const int map[] = {DROP_CH_TIME, DROP_CH_TIRE_FORCE};
    double data[] = {0.0, 0.0, 0.001, 1e5};
    struct drop_result r;
    memset(&r, 0, sizeof r);
    metrics_clear(&r.metrics);
    r.metrics.v[METRIC_MAX_TIRE_FORCE] = 1e5;
    r.metrics.v[METRIC_MAX_CG_DISPLACEMENT] = 0.49;
    r.metrics.v[METRIC_FORCE_DEVIATION] = passed ? 0.01 : 0.05;
    r.history = (struct drop_history){.n = 2, .cap = 2, .nch = 2, .data = data, .map = map};
    struct store_run sr = {.campaign_id = campaign,
                           .gear = g,
                           .gear_origin = PAPER_GEAR,
                           .condition = &c,
                           .source = "bench",
                           .label = "drop 1",
                           .result = &r,
                           .rate = 1000.0,
                           .wall_time = -1.0};
    if (store_put_run(s, &sr, &run, err, sizeof err)) fail_msg("%s", err);
    struct store_bench_step drop = {.test_id = test,
                                    .position = 2,
                                    .name = "drop",
                                    .status = passed ? "ok" : "failed",
                                    .value = NAN,
                                    .limit = NAN,
                                    .run_id = run};
    if (store_put_bench_step(s, &drop, err, sizeof err) ||
        store_bench_test_end(s, test, passed ? "passed" : "failed",
                             passed ? NULL : "check_force: 5 % off", run, err, sizeof err))
        fail_msg("%s", err);
    return run;
}

/* A drop test's steps and log read back in order, its bench found again by its settings, its
 * drop's mapped channels back in their places by name; --resume finds the ended test. */
static void a_bench_test_is_stored_whole(void **state)
{
    (void)state;
    struct gear g;
    char err[1024], status[16];
    load_paper(&g);
    struct store *s = open_ok(db_path("bench.db"));
    sqlite3 *db = store_db(s);
    int64_t run = put_bench_test(s, &g, 5.0, 1, 0);
    put_bench_test(s, &g, 6.0, 0, 0);
    assert_int_equal(query_int(db, "SELECT count(*) FROM bench"), 1);
    assert_int_equal(query_int(db, "SELECT count(*) FROM bench_test WHERE status = 'passed'"), 1);
    assert_int_equal(query_int(db, "SELECT group_concat(seq) = '1,2' FROM bench_log "
                                   "WHERE test_id = 1 AND step_id = 1"),
                     1);
    assert_int_equal(query_int(db, "SELECT run_id FROM bench_test WHERE test_id = 1"), run);
    struct drop_history h;
    int got;
    if (store_get_history(s, run, &h, &got, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(got, 2);
    assert_true(h.data[1 * DROP_NCHANNELS + DROP_CH_TIRE_FORCE] == 1e5);
    assert_true(isnan(h.data[1 * DROP_NCHANNELS + DROP_CH_STROKE]));
    free(h.data);
    assert_int_equal(store_bench_test_done(s, 0, "bench#1", status, sizeof status, err, sizeof err),
                     0); /* no campaign 0: none */
    store_close(s);
    gear_free(&g);
}

/* A small calibration (the air volume on a 5 m/s stroke), stored. */
static void put_calibration(struct store *s, const struct gear *g, int64_t campaign)
{
    struct calibrate_param param = {.path = "strut.air.volume", .lower = 0.0080, .upper = 0.0100};
    struct calibrate_target target = {.condition = {.sink_speed = 5.0, .lift_ratio = 1.0}};
    for (int m = 0; m < METRIC_COUNT; m++)
        target.measured[m] = NAN;
    target.measured[METRIC_MAX_STROKE] = 0.44;
    struct calibrate_problem p = {.gear = g,
                                  .params = &param,
                                  .nparams = 1,
                                  .targets = &target,
                                  .ntargets = 1,
                                  .max_evaluations = 20};
    p.weight[METRIC_MAX_STROKE] = 1.0;
    drop_options_default(&p.options);
    char err[1024];
    if (calibrate_check(&p, err, sizeof err)) fail_msg("%s", err);
    struct calibrate_result r;
    if (calibrate_run(&p, &r)) fail_msg("%s", r.message);
    double it[2] = {r.final_objective, param.final};
    struct store_calibration sc = {.campaign_id = campaign,
                                   .name = "queries",
                                   .model = "theoretical",
                                   .method = "bobyqa",
                                   .gear = g,
                                   .gear_origin = PAPER_GEAR,
                                   .calibrated = &r.gear,
                                   .calibrated_origin = "calibration 'queries'",
                                   .status = "converged",
                                   .message = r.message,
                                   .evaluations = r.evaluations,
                                   .max_evaluations = 20,
                                   .start_objective = r.start_objective,
                                   .final_objective = r.final_objective,
                                   .params = &param,
                                   .nparams = 1,
                                   .iterations = it,
                                   .niterations = 1,
                                   .targets = &target,
                                   .ntargets = 1,
                                   .weight = p.weight,
                                   .computed = r.computed,
                                   .sensitivity = r.sensitivity};
    if (store_put_calibration(s, &sc, NULL, NULL, err, sizeof err)) fail_msg("%s", err);
    calibrate_result_free(&r);
}

/* A run of given figures only (measured data, or the paper's computed rows). */
static int64_t put_figures(struct store *s, const struct gear *g, int64_t campaign,
                           const char *source, double v, const double fig[5])
{
    static const enum metric m[5] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                     METRIC_MAX_TIRE_FORCE, METRIC_SYSTEM_ENERGY,
                                     METRIC_STRUT_ENERGY};
    struct drop_condition c = {.sink_speed = v, .lift_ratio = 1.0, .release_height = 0.0};
    struct drop_result r;
    char err[1024];
    memset(&r, 0, sizeof r);
    metrics_clear(&r.metrics);
    for (int i = 0; i < 5; i++)
        r.metrics.v[m[i]] = fig[i];
    struct store_run sr = {campaign, g,   "paper", NULL, &c,   0.0,  source, NULL, &r,
                           0.0,      0.0, -1.0,    NULL, NULL, NULL, 0,      NULL, NULL};
    int64_t id;
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    return id;
}

static void file_bytes(const char *path, char *out, size_t n, size_t *len)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    *len = fread(out, 1, n, f);
    fclose(f);
}

static void an_old_file_is_migrated_and_keeps_its_runs(void **state)
{
    (void)state;
    const char *path = db_path("old.db");
    sqlite3 *db;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    /* a version-1 file as the first droptest wrote it: schema 1 and one run, no views */
    char sql[256];
    assert_int_equal(sqlite3_exec(db, store_migration_sql(1), NULL, NULL, NULL), SQLITE_OK);
    snprintf(sql, sizeof sql, "PRAGMA application_id = %d; PRAGMA user_version = 1",
             STORE_APPLICATION_ID);
    assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
    assert_int_equal(
        sqlite3_exec(db,
                     "INSERT INTO gear VALUES (1, 'g', printf('%064d', 0), '{}', NULL);"
                     "INSERT INTO condition VALUES (1, 5, 1, 0, 9400, 0, 0);"
                     "INSERT INTO run (gear_id, condition_id, source_id, status, started_at) "
                     "VALUES (1, 1, 1, 'ok', '2026-01-01T00:00:00Z');"
                     "INSERT INTO metric VALUES (1, 'max_stroke', 0.42, 'm');"
                     /* two channels of three samples, one row each, as version 1 kept them:
                      * time 0, 0.5, 1 s and stroke 0.1, 0.2, 0.3 m (binary64, little-endian) */
                     "INSERT INTO history VALUES (1, 3, 2);"
                     "INSERT INTO history_channel (run_id, position, name, unit, data) VALUES "
                     "(1, 0, 'time', 's', x'0000000000000000000000000000e03f000000000000f03f'),"
                     "(1, 1, 'stroke', 'm', x'9a9999999999b93f9a9999999999c93f333333333333d33f');",
                     NULL, NULL, NULL),
        SQLITE_OK);
    sqlite3_close(db);

    struct store *s = open_ok(path);
    assert_int_equal(query_int(store_db(s), "PRAGMA user_version"), STORE_SCHEMA_VERSION);
    /* the views of version 2 exist and see the old run */
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM run_overview "
                                            "WHERE max_stroke = 0.42"),
                     1);
    /* version 5 keeps the history in one BLOB: the old channels come back exactly */
    struct drop_history h;
    int channels;
    char err[512];
    if (store_get_history(s, 1, &h, &channels, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(channels, 2);
    assert_int_equal(h.n, 3);
    assert_true(h.data[2 * DROP_NCHANNELS + DROP_CH_TIME] == 1.0);
    assert_true(h.data[1 * DROP_NCHANNELS + DROP_CH_STROKE] == 0.2);
    assert_true(h.data[2 * DROP_NCHANNELS + DROP_CH_STROKE] == 0.3);
    free(h.data);
    store_close(s);
}

static void a_newer_or_foreign_file_is_refused_untouched(void **state)
{
    (void)state;
    char err[1024], before[65536], after[65536];
    size_t lb, la;
    struct store *s;
    const char *path = db_path("newer.db");
    store_close(open_ok(path));
    sqlite3 *db;
    sqlite3_open(path, &db);
    sqlite3_exec(db, "PRAGMA journal_mode = DELETE; PRAGMA user_version = 99", NULL, NULL, NULL);
    sqlite3_close(db);
    file_bytes(path, before, sizeof before, &lb);
    assert_int_equal(store_open(&s, path, STORE_READ_WRITE, 100, err, sizeof err), -1);
    assert_non_null(strstr(err, "schema version 99 is newer than this droptest's"));
    assert_non_null(strstr(err, path));
    file_bytes(path, after, sizeof after, &la);
    assert_true(la == lb && memcmp(before, after, lb) == 0);

    path = db_path("foreign.db");
    sqlite3_open(path, &db);
    sqlite3_exec(db, "CREATE TABLE accounts (id INTEGER)", NULL, NULL, NULL);
    sqlite3_close(db);
    file_bytes(path, before, sizeof before, &lb);
    assert_int_equal(store_open(&s, path, STORE_READ_WRITE, 100, err, sizeof err), -1);
    assert_non_null(strstr(err, "not a droptest database (an SQLite file of another program"));
    file_bytes(path, after, sizeof after, &la);
    assert_true(la == lb && memcmp(before, after, lb) == 0);

    path = db_path("text.db");
    FILE *f = fopen(path, "w");
    fputs("this is a text file, long enough to have a header the size of SQLite's own.\n", f);
    fclose(f);
    assert_int_equal(store_open(&s, path, STORE_READ_WRITE, 100, err, sizeof err), -1);
    assert_non_null(strstr(err, "not a droptest database"));

    assert_int_equal(store_open(&s, DROPTEST_BINARY_DIR "/no/such/dir/x.db", STORE_READ_WRITE, 100,
                                err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "/no/such/dir/x.db: cannot open"));
    assert_int_equal(store_open(&s, db_path("absent.db"), STORE_READ_ONLY, 100, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "cannot open"));
}

static void histories_read_back_within_the_codecs_bound_and_old_ones_exactly(void **state)
{
    (void)state;
    struct gear g;
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.0};
    struct drop_options o;
    struct drop_result r;
    char err[1024];
    load_paper(&g);
    drop_options_default(&o);
    o.duration = 0.6;
    assert_int_equal(drop_run(&g, DROP_THEORETICAL, &c, &o, &r), 0);
    struct store *s = open_ok(db_path("history.db"));
    struct store_run sr = {0,      &g, PAPER_GEAR, NULL, &c,   0.0, "theoretical", NULL, &r, o.rate,
                           o.rtol, 0,  NULL,       NULL, NULL, 0,   NULL,          NULL};
    int64_t id;
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    struct drop_history h;
    int channels;
    if (store_get_history(s, id, &h, &channels, err, sizeof err)) fail_msg("%s", err);
    /* a two-mass run records the two-mass channels; each sample comes back within 2^-24 of
     * its channel's peak (histcodec's quantisation), in a quarter of binary64's bytes */
    assert_int_equal(channels, DROP_NCH_TWOMASS);
    assert_int_equal(h.n, r.history.n);
    for (int k = 0; k < DROP_NCH_TWOMASS; k++) {
        double peak = 0.0;
        for (size_t i = 0; i < h.n; i++)
            peak = fmax(peak, fabs(r.history.data[i * DROP_NCH_TWOMASS + (size_t)k]));
        for (size_t i = 0; i < h.n; i++)
            assert_near(h.data[i * DROP_NCHANNELS + (size_t)k],
                        r.history.data[i * DROP_NCH_TWOMASS + (size_t)k],
                        HISTCODEC_BOUND * peak * (1.0 + 1e-9));
    }
    assert_true(query_int(store_db(s), "SELECT length(data) FROM history") <
                (long long)(h.n * DROP_NCH_TWOMASS * 8 / 4));
    free(h.data);
    /* a history an older droptest stored ('f64', schema 5 to 8) is read bit for bit */
    size_t bytes = r.history.n * DROP_NCH_TWOMASS * 8;
    unsigned char *raw = malloc(bytes);
    for (int k = 0; k < DROP_NCH_TWOMASS; k++)
        for (size_t i = 0; i < r.history.n; i++)
            memcpy(raw + 8 * ((size_t)k * r.history.n + i),
                   &r.history.data[i * DROP_NCH_TWOMASS + (size_t)k], 8); /* x86-64: LE */
    sqlite3_stmt *up;
    assert_int_equal(sqlite3_prepare_v2(store_db(s),
                                        "UPDATE history SET data = ?1, encoding = 'f64' "
                                        "WHERE run_id = ?2",
                                        -1, &up, NULL),
                     SQLITE_OK);
    sqlite3_bind_blob(up, 1, raw, (int)bytes, SQLITE_STATIC);
    sqlite3_bind_int64(up, 2, id);
    assert_int_equal(sqlite3_step(up), SQLITE_DONE);
    sqlite3_finalize(up);
    if (store_get_history(s, id, &h, &channels, err, sizeof err)) fail_msg("%s", err);
    for (size_t i = 0; i < h.n; i++)
        assert_memory_equal(h.data + i * DROP_NCHANNELS, r.history.data + i * DROP_NCH_TWOMASS,
                            DROP_NCH_TWOMASS * sizeof *h.data);
    /* a damaged one is said, with the run */
    assert_int_equal(
        sqlite3_exec(store_db(s), "UPDATE history SET encoding = 'q24'", NULL, NULL, NULL),
        SQLITE_OK);
    free(h.data);
    assert_int_equal(store_get_history(s, id, &h, &channels, err, sizeof err), -1);
    assert_non_null(strstr(err, "not a compact time history"));
    free(raw);
    /* the same gear and condition are found again, not stored twice */
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM gear"), 1);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM condition"), 1);
    /* a failed run is kept as failed, with its reason and nothing else */
    r.failed = 1;
    snprintf(r.message, sizeof r.message, "no contact within the duration of 0.2 s");
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM failed_runs WHERE message "
                                            "LIKE 'no contact%'"),
                     1);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM metric m JOIN run USING "
                                            "(run_id) WHERE status = 'failed'"),
                     0);
    drop_result_free(&r);
    gear_free(&g);
    store_close(s);
}

static void a_locked_database_is_said_and_nothing_is_written(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    const char *path = db_path("locked.db");
    store_close(open_ok(path));
    sqlite3 *other;
    sqlite3_open(path, &other);
    assert_int_equal(sqlite3_exec(other, "BEGIN IMMEDIATE", NULL, NULL, NULL), SQLITE_OK);
    struct store *s;
    if (store_open(&s, path, STORE_READ_WRITE, 100, err, sizeof err)) fail_msg("%s", err);
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.0};
    struct drop_result r;
    memset(&r, 0, sizeof r);
    metrics_clear(&r.metrics);
    struct store_run sr = {0, &g, PAPER_GEAR, NULL, &c,   0.0, "theoretical", NULL, &r, 0,
                           0, 0,  NULL,       NULL, NULL, 0,   NULL,          NULL};
    assert_int_equal(store_put_run(s, &sr, NULL, err, sizeof err), -1);
    assert_non_null(strstr(err, "locked by another writer (waited 100 ms)"));
    assert_non_null(strstr(err, path));
    sqlite3_exec(other, "ROLLBACK", NULL, NULL, NULL);
    sqlite3_close(other);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM run"), 0);
    store_close(s);
    gear_free(&g);
}

static void a_full_disk_is_said_and_the_run_rolled_back(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    struct store *s = open_ok(db_path("full.db"));
    put_simulated(s, &g, 4.0, 0);
    /* SQLite's page limit stands in for a full disk: it fails the write the same way */
    char sql[128];
    snprintf(sql, sizeof sql, "PRAGMA max_page_count = %lld",
             query_int(store_db(s), "PRAGMA page_count") + 2);
    sqlite3_exec(store_db(s), sql, NULL, NULL, NULL);
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.0};
    struct drop_options o;
    struct drop_result r;
    drop_options_default(&o);
    assert_int_equal(drop_run(&g, DROP_THEORETICAL, &c, &o, &r), 0);
    struct store_run sr = {0,      &g, PAPER_GEAR, NULL, &c,   0.0, "theoretical", NULL, &r, o.rate,
                           o.rtol, 0,  NULL,       NULL, NULL, 0,   NULL,          NULL};
    assert_int_equal(store_put_run(s, &sr, NULL, err, sizeof err), -1);
    assert_non_null(strstr(err, "the disk or the database is full"));
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM run"), 1);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM history"), 1);
    sqlite3_exec(store_db(s), "PRAGMA max_page_count = 1073741823", NULL, NULL, NULL);
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("after space came back: %s", err);
    drop_result_free(&r);
    store_close(s);
    gear_free(&g);
}

/* A child that stores simulated runs until it is killed, or limit runs (0: no limit) and then
 * idles until it is killed. */
static pid_t spawn_writer(const char *path, int limit)
{
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        struct gear g;
        char err[1024];
        struct store *s;
        int64_t campaign;
        if (gearfile_load(PAPER_GEAR, &g, err, sizeof err) ||
            store_open(&s, path, STORE_READ_WRITE, 5000, err, sizeof err) ||
            store_campaign_for(s, "writer", &campaign, err, sizeof err))
            _exit(2);
        for (int i = 0;; i++) {
            if (limit && i >= limit) { /* done: idle until killed */
                pause_ms(10);
                continue;
            }
            struct drop_condition c = {
                .sink_speed = 3.0 + (i % 50) * 0.1, .lift_ratio = 1.0, .release_height = 0.0};
            struct drop_options o;
            struct drop_result r;
            drop_options_default(&o);
            o.duration = 0.6;
            if (drop_run(&g, DROP_THEORETICAL, &c, &o, &r)) _exit(3);
            struct store_run sr = {campaign,      &g,   PAPER_GEAR, NULL,   &c,     0.0,
                                   "theoretical", NULL, &r,         o.rate, o.rtol, 0,
                                   NULL,          NULL, NULL,       0,      NULL,   NULL};
            if (store_put_run(s, &sr, NULL, err, sizeof err)) _exit(4);
            drop_result_free(&r);
        }
    }
    return pid;
}

static long long runs_now(const char *path)
{
    sqlite3 *db;
    long long n = 0;
    if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK) {
        sqlite3_busy_timeout(db, 1000);
        n = query_int(db, "SELECT count(*) FROM run");
    }
    sqlite3_close(db);
    return n;
}

/* Waits until the writer has committed n runs; fails if it died or 60 s pass. */
static void wait_runs(const char *path, long long n, pid_t writer)
{
    for (int i = 0; runs_now(path) < n; i++) {
        int status;
        if (waitpid(writer, &status, WNOHANG) == writer)
            fail_msg("the writer exited early (status %d)", status);
        if (i > 30000) {
            kill(writer, SIGKILL);
            fail_msg("the writer committed fewer than %lld runs in 60 s", n);
        }
        pause_ms(2);
    }
}

static void sigkill_mid_series_leaves_every_finished_run_whole(void **state)
{
    (void)state;
    const char *path = db_path("killed.db");
    store_close(open_ok(path));
    pid_t pid = spawn_writer(path, 0);
    wait_runs(path, 8, pid);
    kill(pid, SIGKILL);
    int status;
    waitpid(pid, &status, 0);
    assert_true(WIFSIGNALED(status));

    struct store *s = open_ok(path);
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st;
    sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, NULL);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_string_equal((const char *)sqlite3_column_text(st, 0), "ok");
    sqlite3_finalize(st);
    long long runs = query_int(db, "SELECT count(*) FROM run");
    assert_true(runs >= 8);
    /* all or nothing: every run has its metrics and its 13 full channels */
    assert_int_equal(query_int(db,
                               "SELECT count(*) FROM run r WHERE "
                               "(SELECT count(*) FROM metric m WHERE m.run_id = r.run_id) < 15"),
                     0);
    assert_int_equal(query_int(db, "SELECT count(*) FROM run r LEFT JOIN history h USING (run_id) "
                                   "WHERE h.samples IS NULL OR json_array_length(h.channels) <> 13 "
                                   "OR h.encoding <> 'q24' OR length(h.data) < 4 + 13"),
                     0);
    store_close(s);
}

static void a_reader_works_while_runs_are_written(void **state)
{
    (void)state;
    const char *path = db_path("busy.db");
    store_close(open_ok(path));
    /* 300 runs, then idle: the reports overlap the writing, and a report's cost, which grows
     * with the runs of the campaign, stays bounded */
    pid_t pid = spawn_writer(path, 300);
    wait_runs(path, 2, pid);
    char err[1024];
    for (int i = 0; i < 20; i++) {
        struct store *s;
        if (store_open(&s, path, STORE_READ_ONLY, 50, err, sizeof err)) fail_msg("%s", err);
        char *text = NULL;
        size_t len = 0;
        FILE *out = open_memstream(&text, &len);
        struct report_options o = {"writer", NAN, NULL, REPORT_MD};
        int rc = report_write(s, &o, out, err, sizeof err);
        fclose(out);
        store_close(s);
        /* WAL: the reader sees the committed runs, never a lock */
        if (rc) fail_msg("report while writing: %s", err);
        assert_non_null(strstr(text, "| Theoretical simulation |"));
        free(text);
        assert_true(runs_now(path) >= 2);
        pause_ms(5);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
}

/* Table 3 of the paper, as stored data: theoretical simulation, drop simulation, drop test. */
static const double table3[3][5] = {
    {0.48824, 0.42336, 247.28e3, 119859.44, 107519.28},
    {0.49592, 0.42784, 236.48e3, 116721.68, 103828.96},
    {0.48936, 0.42360, 240.88e3, 116029.52, NAN},
};

static struct store *table3_store(const char *name, struct gear *g)
{
    char err[1024];
    struct store *s = open_ok(db_path(name));
    int64_t campaign;
    if (store_campaign_begin(s, "table3", "-- the paper's Table 3", NULL, &campaign, err,
                             sizeof err))
        fail_msg("%s", err);
    put_figures(s, g, campaign, "theoretical", 5.0, table3[0]);
    put_figures(s, g, campaign, "rig", 5.0, table3[1]);
    put_figures(s, g, campaign, "measured", 5.0, table3[2]);
    if (store_campaign_end(s, campaign, "completed", NULL, err, sizeof err)) fail_msg("%s", err);
    return s;
}

static void the_report_gives_table3_its_own_error_percentages(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    struct store *s = table3_store("table3.db", &g);
    char *text = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&text, &len);
    struct report_options o = {"table3", 5.0, NULL, REPORT_MD};
    if (report_write(s, &o, out, err, sizeof err)) fail_msg("%s", err);
    fclose(out);
    static const char *const expect[] = {
        "| Theoretical simulation | 488.24 | 423.36 | 247.28 | 119859.44 | 107519.28 |",
        "| Drop simulation | 495.92 | 427.84 | 236.48 | 116721.68 | 103828.96 |",
        "| Drop test | 489.36 | 423.60 | 240.88 | 116029.52 | - |",
        "| \\|Theoretical simulation - Drop test\\| / Drop test x 100% | 0.22% | 0.05% | 2.65% | "
        "3.30% | - |",
        "| \\|Drop simulation - Drop test\\| / Drop test x 100% | 1.34% | 1.00% | 1.82% | 0.59% | "
        "- |",
    };
    for (size_t i = 0; i < sizeof expect / sizeof expect[0]; i++)
        if (!strstr(text, expect[i])) fail_msg("report lacks\n%s\nin\n%s", expect[i], text);
    free(text);

    /* the other formats carry the same numbers */
    for (enum report_format f = REPORT_CSV; f <= REPORT_HTML; f++) {
        out = open_memstream(&text, &len);
        o.format = f;
        if (report_write(s, &o, out, err, sizeof err)) fail_msg("%s", err);
        fclose(out);
        assert_non_null(strstr(text, f == REPORT_CSV ? "0.22887" : "0.22"));
        assert_non_null(strstr(text, "116029.52"));
        free(text);
    }
    /* an unknown campaign, a reference no row has */
    o = (struct report_options){"nope", NAN, NULL, REPORT_MD};
    out = open_memstream(&text, &len);
    assert_int_equal(report_write(s, &o, out, err, sizeof err), -1);
    assert_non_null(strstr(err, "no campaign named 'nope'"));
    o = (struct report_options){"table3", NAN, "bench:sim", REPORT_MD};
    assert_int_equal(report_write(s, &o, out, err, sizeof err), -1);
    assert_non_null(strstr(err, "reference source 'bench:sim' has no run"));
    fclose(out);
    free(text);
    store_close(s);
    gear_free(&g);
}

/* Every ```sql block of docs/database.md runs and returns rows on a store that has runs,
 * comparisons, criteria and verdicts. */
static void the_documented_queries_run_and_answer(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    struct store *s = table3_store("queries.db", &g);
    sqlite3 *db = store_db(s);
    int64_t campaign = query_int(db, "SELECT campaign_id FROM campaign");
    int64_t ids[4];
    for (int i = 0; i < 4; i++)
        ids[i] = put_simulated(s, &g, 4.0 + i, campaign);
    put_rig_run(s, &g, 5.0, campaign);
    put_calibration(s, &g, campaign);
    put_bench_test(s, &g, 5.0, 1, campaign);
    put_bench_test(s, &g, 6.0, 0, campaign);
    int64_t measured = query_int(db, "SELECT run_id FROM run_overview WHERE source = 'measured'");
    if (store_put_comparison(s, measured, ids[1], err, sizeof err)) fail_msg("%s", err);
    char sql[512];
    snprintf(sql, sizeof sql,
             "INSERT INTO criterion (campaign_id, name, quantity, operator, limit_value, unit) "
             "VALUES (%lld, 'max_stroke <= 0.432', 'max_stroke', '<=', 0.432, 'm');"
             "INSERT INTO verdict (criterion_id, run_id, value, passed) SELECT 1, run_id, "
             "value, value <= 0.432 FROM metric WHERE name = 'max_stroke' AND run_id >= %lld",
             (long long)campaign, (long long)ids[0]);
    if (sqlite3_exec(db, sql, NULL, NULL, NULL) != SQLITE_OK) fail_msg("%s", sqlite3_errmsg(db));
    struct drop_condition c = {.sink_speed = 0.0, .lift_ratio = 1.0, .release_height = 5.0};
    struct drop_result r;
    memset(&r, 0, sizeof r);
    r.failed = 1;
    snprintf(r.message, sizeof r.message, "no contact within the duration of 0.2 s");
    struct store_run sr = {campaign, &g, PAPER_GEAR, NULL, &c,   0.0, "theoretical", NULL, &r, 0,
                           1e-6,     0,  NULL,       NULL, NULL, 0,   NULL,          NULL};
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);

    FILE *f = fopen(DROPTEST_SOURCE_DIR "/docs/database.md", "r");
    assert_non_null(f);
    char line[1024], query[8192];
    int in = 0, queries = 0;
    size_t qlen = 0;
    while (fgets(line, sizeof line, f)) {
        if (!in && strncmp(line, "```sql", 6) == 0) {
            in = 1;
            qlen = 0;
            query[0] = '\0';
        } else if (in && strncmp(line, "```", 3) == 0) {
            in = 0;
            queries++;
            sqlite3_stmt *st;
            const char *tail;
            /* as `droptest sql` prepares it: each documented query only reads */
            if (store_query_prepare(s, query, &st, &tail, err, sizeof err) || !st)
                fail_msg("query %d does not prepare: %s\n%s", queries, err, query);
            int rc = sqlite3_step(st);
            sqlite3_finalize(st);
            if (rc != SQLITE_ROW) fail_msg("query %d returns no row:\n%s", queries, query);
        } else if (in) {
            size_t n = strlen(line);
            assert_true(qlen + n < sizeof query);
            memcpy(query + qlen, line, n + 1);
            qlen += n;
        }
    }
    fclose(f);
    assert_true(queries >= 12);
    store_close(s);
    gear_free(&g);
}

/* The sql verb's statement check: reads pass, every statement that writes (a file, the
 * schema, the connection's state) is refused before it runs, whatever route it takes. */
static void the_sql_verb_prepares_only_reads(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    const char *path = db_path("query.db");
    struct store *s = open_ok(path);
    put_simulated(s, &g, 5.0, 0);
    store_close(s);
    if (store_open(&s, path, STORE_READ_ONLY, 100, err, sizeof err)) fail_msg("%s", err);
    sqlite3_stmt *st;
    const char *tail;
    static const char *const reads[] = {
        "SELECT count(*) FROM run_overview",
        "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c WHERE x < 3) "
        "SELECT sum(x) FROM c",
        "SELECT json_extract(channels, '$[0]') FROM history",
        "SELECT count(*) FROM json_each('[1, 2]')",
        "SELECT name FROM pragma_table_info('run')",
        "PRAGMA table_info(run)",
        "PRAGMA user_version",
        "PRAGMA integrity_check",
    };
    for (size_t i = 0; i < sizeof reads / sizeof reads[0]; i++) {
        if (store_query_prepare(s, reads[i], &st, &tail, err, sizeof err))
            fail_msg("%s: %s", reads[i], err);
        assert_non_null(st);
        assert_int_equal(sqlite3_step(st), SQLITE_ROW);
        sqlite3_finalize(st);
    }
    char copy[1100];
    snprintf(copy, sizeof copy, "%s.copy", path);
    remove(copy);
    char vacuum[1200];
    snprintf(vacuum, sizeof vacuum, "VACUUM INTO '%s'", copy);
    const char *const writes[] = {
        "DELETE FROM run",
        "INSERT INTO source (name, kind, label) VALUES ('x', 'model', 'x')",
        "UPDATE run SET status = 'ok'",
        "DROP VIEW run_overview",
        "CREATE TABLE t (x)",
        "CREATE TEMP TABLE t (x)",
        "CREATE TEMP VIEW v AS SELECT 1",
        "PRAGMA writable_schema = 1",
        "PRAGMA user_version = 3",
        "PRAGMA journal_mode = DELETE",
        "PRAGMA wal_checkpoint",
        "PRAGMA wal_checkpoint(TRUNCATE)",
        "PRAGMA optimize",
        "ATTACH 'other.db' AS other",
        "DETACH main",
        "BEGIN",
        "SAVEPOINT a",
        "ANALYZE",
        "REINDEX",
        "VACUUM",
        vacuum,
        "SELECT load_extension('libm')",
        "SELECT fts3_tokenizer('simple')",
    };
    for (size_t i = 0; i < sizeof writes / sizeof writes[0]; i++) {
        err[0] = '\0';
        st = (sqlite3_stmt *)&st; /* set to NULL by the call */
        if (store_query_prepare(s, writes[i], &st, &tail, err, sizeof err) != -1)
            fail_msg("%s: not refused", writes[i]);
        assert_null(st);
        if (!strstr(err, "refused: ") && !strstr(err, "SQL error: "))
            fail_msg("%s: %s", writes[i], err);
    }
    assert_int_equal(access(copy, F_OK), -1);
    assert_non_null(strstr(err, "refused: the function fts3_tokenizer()"));

    /* statements one after the other; the end of the text is a NULL statement */
    const char *sql = "SELECT 1; -- a comment\n SELECT 2; /* the end */ ";
    assert_int_equal(store_query_prepare(s, sql, &st, &tail, err, sizeof err), 0);
    assert_non_null(st);
    sqlite3_finalize(st);
    assert_int_equal(store_query_prepare(s, tail, &st, &tail, err, sizeof err), 0);
    assert_non_null(st);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_int_equal(sqlite3_column_int(st, 0), 2);
    sqlite3_finalize(st);
    assert_int_equal(store_query_prepare(s, tail, &st, &tail, err, sizeof err), 0);
    assert_null(st);
    assert_int_equal(store_query_prepare(s, "SELEC 1", &st, &tail, err, sizeof err), -1);
    assert_non_null(strstr(err, "SQL error: near \"SELEC\": syntax error"));
    store_close(s);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(an_old_file_is_migrated_and_keeps_its_runs),
        cmocka_unit_test(a_newer_or_foreign_file_is_refused_untouched),
        cmocka_unit_test(histories_read_back_within_the_codecs_bound_and_old_ones_exactly),
        cmocka_unit_test(a_locked_database_is_said_and_nothing_is_written),
        cmocka_unit_test(a_full_disk_is_said_and_the_run_rolled_back),
        cmocka_unit_test(sigkill_mid_series_leaves_every_finished_run_whole),
        cmocka_unit_test(a_reader_works_while_runs_are_written),
        cmocka_unit_test(the_report_gives_table3_its_own_error_percentages),
        cmocka_unit_test(a_bench_test_is_stored_whole),
        cmocka_unit_test(the_documented_queries_run_and_answer),
        cmocka_unit_test(the_sql_verb_prepares_only_reads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
