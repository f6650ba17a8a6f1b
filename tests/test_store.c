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

#include "fixture.h"
#include "report.h"
#include "histcodec.h"
#include "store_raw.h"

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
    if (fixture_paper_gear(g, err, sizeof err)) fail_msg("%s", err);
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

/* What a test stored, run by run, for the answers the documented queries must give: kept
 * while `kept` points here (the_documented_queries_run_and_answer), by the helpers below. */
struct kept_run {
    int64_t id;
    const char *source, *kind, *label; /* the source's name, kind and label (001_initial.sql) */
    double sink;
    int ok;
    char message[512];
    struct metrics m;
    long steps, rhs_evals; /* -1: none stored (a run of given figures) */
    double wall_time;      /* NAN: none stored */
    size_t samples;        /* 0: no history */
    int channels;
    const char *channel_2; /* the third column's channel, NULL without one */
    double rate;
    size_t bytes; /* its history's compact form (histcodec), as the store keeps it */
};
struct kept {
    struct kept_run run[16];
    int nruns;
    int64_t tests[2]; /* the bench tests, in order */
    int ntests;
    /* the calibration: its evaluations, its parameter's bounds, start and end, and the
     * calibrated gear's figures and their derivatives by that parameter */
    int evaluations;
    struct calibrate_param param;
    double calibrated_volume, computed[METRIC_COUNT], derivative[METRIC_COUNT];
    double misfit, condition_number, stroke_sd; /* the calibration's uncertainty (schema 12) */
};
static struct kept *kept;

static void keep_run(int64_t id, const char *source, double v, const struct drop_result *r,
                     const struct store_run *sr)
{
    if (!kept) return;
    assert_true(kept->nruns < 16);
    static const char *const names[][3] = {{"theoretical", "model", "Theoretical simulation"},
                                           {"rig", "model", "Drop simulation"},
                                           {"measured", "measured", "Drop test"},
                                           {"bench", "bench", "Drop test (virtual rig)"}};
    struct kept_run *k = &kept->run[kept->nruns++];
    memset(k, 0, sizeof *k);
    k->id = id;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strcmp(names[i][0], source) == 0) {
            k->source = names[i][0];
            k->kind = names[i][1];
            k->label = names[i][2];
        }
    assert_non_null(k->source);
    k->sink = v;
    k->ok = !r->failed;
    snprintf(k->message, sizeof k->message, "%s", r->failed ? r->message : "");
    k->m = r->metrics;
    if (r->failed) metrics_clear(&k->m); /* a failed run is stored without figures */
    k->steps = sr->rtol > 0.0 ? r->stats.steps : -1;
    k->rhs_evals = sr->rtol > 0.0 ? r->stats.rhs_evals : -1;
    k->wall_time = sr->wall_time >= 0.0 ? sr->wall_time : NAN;
    k->samples = r->history.n;
    k->channels = r->history.nch;
    k->channel_2 =
        r->history.nch > 2 ? drop_channels[drop_history_channel(&r->history, 2)].name : NULL;
    k->rate = sr->rate;
    struct histcodec_buf b = {0};
    if (r->history.n) {
        assert_int_equal(histcodec_encode(r->history.data, r->history.n, r->history.nch,
                                          (size_t)r->history.nch, &b),
                         0);
        k->bytes = b.len;
        free(b.data);
    }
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
    if (drop_run(g, NULL, DROP_THEORETICAL, &c, &o, &r)) fail_msg("%s", r.message);
    struct store_run sr = {campaign, g,    PAPER_GEAR, NULL,   &c,   "theoretical",
                           NULL,     &r,   o.rate,     o.rtol, 0.01, NULL,
                           NULL,     NULL, 0,          NULL,   NULL};
    int64_t id;
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    keep_run(id, "theoretical", v, &r, &sr);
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
    if (fixture_paper_rig(&rig, err, sizeof err)) fail_msg("%s", err);
    drop_options_default(&o);
    o.duration = 0.6;
    if (drop_run(g, &rig, DROP_RIG, &c, &o, &r)) fail_msg("%s", r.message);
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
    int64_t id;
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    keep_run(id, "rig", v, &r, &sr);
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
    keep_run(run, "bench", v, &r, &sr);
    if (kept) kept->tests[kept->ntests++] = test;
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
    struct calibrate_param param = {.path = "strut.air.volume",
                                    .lower = 0.0080,
                                    .upper = 0.0100,
                                    .prior_sd = 0.0005,
                                    .prior_mean = NAN};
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
                                   .sensitivity = r.sensitivity,
                                   .noise = 0.01,
                                   .result = &r};
    if (store_put_calibration(s, &sc, NULL, NULL, err, sizeof err)) fail_msg("%s", err);
    if (kept) {
        kept->evaluations = r.evaluations;
        kept->param = param;
        kept->calibrated_volume = r.gear.strut.air.volume;
        kept->misfit = r.misfit;
        kept->condition_number = r.condition_number;
        kept->stroke_sd = r.computed_sd[METRIC_MAX_STROKE];
        for (int m = 0; m < METRIC_COUNT; m++) {
            kept->computed[m] = r.computed[m];
            kept->derivative[m] = r.sensitivity[m]; /* one target, one parameter */
        }
    }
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
    struct store_run sr = {campaign, g,    "paper", NULL, &c,   source, NULL, &r,  0.0,
                           0.0,      -1.0, NULL,    NULL, NULL, 0,      NULL, NULL};
    int64_t id;
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    keep_run(id, source, v, &r, &sr);
    return id;
}

static void file_bytes(const char *path, char *out, size_t n, size_t *len)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    *len = fread(out, 1, n, f);
    fclose(f);
}

/* A file of schema `version` as that droptest wrote it (migrations 1 to version), holding
 * what `rows` inserts (with foreign keys off, as the sqlite3 shell writes). */
static void old_file(const char *path, int version, const char *rows)
{
    sqlite3 *db;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    for (int v = 1; v <= version; v++)
        assert_int_equal(sqlite3_exec(db, store_migration_sql(v), NULL, NULL, NULL), SQLITE_OK);
    char sql[256];
    snprintf(sql, sizeof sql, "PRAGMA application_id = %d; PRAGMA user_version = %d",
             STORE_APPLICATION_ID, version);
    assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
    if (sqlite3_exec(db, rows, NULL, NULL, NULL) != SQLITE_OK) fail_msg("%s", sqlite3_errmsg(db));
    sqlite3_close(db);
}

/* old_file's store, opened by this droptest, which migrates it. */
static struct store *old_store(const char *path, int version, const char *rows)
{
    old_file(path, version, rows);
    struct store *s = open_ok(path);
    assert_int_equal(query_int(store_db(s), "PRAGMA user_version"), STORE_SCHEMA_VERSION);
    return s;
}

/* Migration 013: a version-12 store whose campaign dropped two gear variants at one condition
 * (theoretical runs of each, a measured drop of the first) gets a Tables 3-4 row per gear, and
 * error rows that pair each variant with the measured drop; before, the variant run last hid
 * the other. */
static void a_version_12_store_gets_a_table34_row_per_gear(void **state)
{
    (void)state;
    struct store *s = old_store(
        db_path("gears12.db"), 12,
        "INSERT INTO campaign (campaign_id, name, started_at, droptest_version, host) VALUES "
        "(1, 'c', 'now', 'x', 'h');"
        "INSERT INTO gear (gear_id, name, content_hash, parameters) VALUES "
        "(1, 'a', printf('%064d', 1), '{}'), (2, 'b', printf('%064d', 2), '{}');"
        "INSERT INTO condition VALUES (1, 3, 1, 0, 9400, 0, 0);"
        "INSERT INTO run (run_id, campaign_id, gear_id, condition_id, source_id, status, "
        "started_at) VALUES (1, 1, 1, 1, 1, 'ok', 'now'), (2, 1, 2, 1, 1, 'ok', 'now'), "
        "(3, 1, 1, 1, 4, 'ok', 'now');"
        "INSERT INTO metric VALUES (1, 'max_stroke', 0.40, 'm'), "
        "(2, 'max_stroke', 0.44, 'm'), (3, 'max_stroke', 0.42, 'm');");
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM table34 WHERE source = "
                                            "'theoretical'"),
                     2);
    assert_int_equal(query_int(store_db(s), "SELECT group_concat(gear || ':' || candidate_run_id) "
                                            "= 'a:1,b:2' FROM (SELECT candidate_gear AS gear, "
                                            "candidate_run_id FROM table34_error WHERE "
                                            "reference = 'measured' ORDER BY 1)"),
                     1);
    store_close(s);
}

/* The text of the first column of sql's first row, into out (len bytes; "" when none). */
static void query_text(sqlite3 *db, const char *sql, char *out, size_t len)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        fail_msg("%s: %s", sql, sqlite3_errmsg(db));
    const unsigned char *t = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_text(st, 0) : NULL;
    snprintf(out, len, "%s", t ? (const char *)t : "");
    sqlite3_finalize(st);
}

/* Every metric row of the store, in long form and key order, one text. */
static const char all_metric_rows[] =
    "SELECT group_concat(run_id || ' ' || name || ' ' || printf('%.17g', value) || ' ' || unit, "
    "'; ') FROM (SELECT * FROM metric ORDER BY run_id, name)";

/* Migration 014, nothing lost: a version-13 store's metric rows (built-in ones of two runs, a
 * user metric of one of them, a run with only a user metric, a failed run with none) are the
 * same rows of the metric view after it, each run's built-in metrics one row of run_metric. */
static void a_version_13_store_keeps_every_metric_in_one_row_a_run(void **state)
{
    (void)state;
    static const char metrics[] =
        "(1, 'load_factor', 2.125, '1'), (1, 'max_stroke', 0.42, 'm'), (1, 'peak_g', 2.5, '1'), "
        "(2, 'late', 0.1, 's'), (4, 'max_stroke', 0.4375, 'm'), (4, 'time_contact', 0, 's')";
    static const char expected[] = "1 load_factor 2.125 1; 1 max_stroke 0.4199999999999999 m; "
                                   "1 peak_g 2.5 1; 2 late 0.1 s; "
                                   "4 max_stroke 0.4375 m; 4 time_contact 0 s";
    char rows[1024], sql[1024];
    snprintf(rows, sizeof rows,
             "INSERT INTO gear (gear_id, name, content_hash, parameters) VALUES "
             "(1, 'a', printf('%%064d', 1), '{}');"
             "INSERT INTO condition VALUES (1, 3, 1, 0, 9400, 0, 0);"
             "INSERT INTO run (run_id, gear_id, condition_id, source_id, status, message, "
             "started_at) VALUES (1, 1, 1, 1, 'ok', NULL, 'now'), (2, 1, 1, 1, 'ok', NULL, 'now'), "
             "(3, 1, 1, 1, 'failed', 'why', 'now'), (4, 1, 1, 1, 'ok', NULL, 'now');"
             "INSERT INTO metric VALUES %s;",
             metrics);
    struct store *s = old_store(db_path("metrics13.db"), 13, rows);
    sqlite3 *db = store_db(s);
    query_text(db, all_metric_rows, sql, sizeof sql);
    assert_string_equal(sql, expected);
    assert_int_equal(query_int(db, "SELECT count(*) FROM run_metric"), 3); /* runs 1, 2 and 4 */
    assert_int_equal(query_int(db, "SELECT max_stroke = 0.42 AND load_factor = 2.125 AND "
                                   "time_contact IS NULL FROM run_metric WHERE run_id = 1"),
                     1);
    assert_int_equal(query_int(db, "SELECT count(*) FROM user_metric"), 2);
    assert_int_equal(query_int(db, "SELECT max_stroke = 0.4375 FROM table34 WHERE run_id = 4"), 1);
    store_close(s);
}

/* Schema 14 says each built-in metric once: metric_kind holds metric_info's keys and units,
 * each at its index + 1, and run_metric's columns after run_id are those keys in that order (a
 * metric added to core/metrics.c without a migration fails here). */
static void the_metric_kinds_are_the_programs_metrics(void **state)
{
    (void)state;
    struct store *s = open_ok(db_path("kinds.db"));
    sqlite3 *db = store_db(s);
    assert_int_equal(query_int(db, "SELECT count(*) FROM metric_kind WHERE position IS NOT NULL"),
                     METRIC_COUNT);
    assert_int_equal(query_int(db, "SELECT count(*) FROM pragma_table_info('run_metric')"),
                     METRIC_COUNT + 1);
    for (int m = 0; m < METRIC_COUNT; m++) {
        char sql[256], got[128];
        snprintf(sql, sizeof sql, "SELECT name || ' ' || unit FROM metric_kind WHERE position = %d",
                 m + 1);
        query_text(db, sql, got, sizeof got);
        char want[128];
        snprintf(want, sizeof want, "%s %s", metric_info[m].key, metric_info[m].unit);
        assert_string_equal(got, want);
        snprintf(sql, sizeof sql, "SELECT name FROM pragma_table_info('run_metric') WHERE cid = %d",
                 m + 1);
        query_text(db, sql, got, sizeof got);
        assert_string_equal(got, metric_info[m].key);
    }
    store_close(s);
}

/* The metric view takes the writes its table took (migration 014's triggers): a built-in
 * metric into its column, in its SI unit only and once a run; another name a user metric; an
 * UPDATE of a value and a DELETE of a row as on a table. */
static void the_metric_view_takes_writes_as_its_table_did(void **state)
{
    (void)state;
    struct store *s = old_store(db_path("metricwrites.db"), 13,
                                "INSERT INTO gear (gear_id, name, content_hash, parameters) VALUES "
                                "(1, 'a', printf('%064d', 1), '{}');"
                                "INSERT INTO condition VALUES (1, 3, 1, 0, 9400, 0, 0);"
                                "INSERT INTO run (run_id, gear_id, condition_id, source_id, "
                                "status, started_at) VALUES (1, 1, 1, 1, 'ok', 'now'), "
                                "(2, 1, 1, 1, 'ok', 'now');");
    sqlite3 *db = store_db(s);
    char got[512];
    assert_int_equal(sqlite3_exec(db,
                                  "INSERT INTO metric VALUES (1, 'max_stroke', 0.25, 'm'), "
                                  "(1, 'peak_g', 3, '1'), (1, 'strut_energy', 1000, 'J')",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.25 m; 1 peak_g 3 1; 1 strut_energy 1000 J");
    /* a built-in metric in another unit, twice, or without a value: refused, nothing written */
    assert_int_equal(sqlite3_exec(db, "INSERT INTO metric VALUES (1, 'max_tire_force', 9, 'kN')",
                                  NULL, NULL, NULL),
                     SQLITE_CONSTRAINT_TRIGGER);
    assert_non_null(strstr(sqlite3_errmsg(db), "SI unit"));
    assert_int_equal(
        sqlite3_exec(db, "INSERT INTO metric VALUES (1, 'max_stroke', 0.3, 'm')", NULL, NULL, NULL),
        SQLITE_CONSTRAINT_NOTNULL); /* metric_once: the statement's conflict policy decides */
    assert_non_null(strstr(sqlite3_errmsg(db), "stored once"));
    assert_int_equal(
        sqlite3_exec(db, "INSERT INTO metric VALUES (1, 'peak_g', 4, '1')", NULL, NULL, NULL),
        SQLITE_CONSTRAINT_NOTNULL);
    assert_non_null(strstr(sqlite3_errmsg(db), "stored once"));
    /* a user metric metric_kind knows already (from run 1) is taken for another run, in any
     * unit the script gives it */
    assert_int_equal(
        sqlite3_exec(db, "INSERT INTO metric VALUES (2, 'peak_g', 5, 'g')", NULL, NULL, NULL),
        SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, "DELETE FROM metric WHERE run_id = 2", NULL, NULL, NULL),
                     SQLITE_OK);
    assert_int_equal(
        sqlite3_exec(db, "INSERT INTO metric VALUES (1, 'rebound', NULL, '1')", NULL, NULL, NULL),
        SQLITE_CONSTRAINT_TRIGGER);
    assert_int_equal(sqlite3_exec(db,
                                  "UPDATE metric SET value = value * 2 WHERE name IN "
                                  "('max_stroke', 'peak_g'); DELETE FROM metric WHERE name = "
                                  "'strut_energy'",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.5 m; 1 peak_g 6 1");
    assert_int_equal(sqlite3_exec(db, "DELETE FROM metric", NULL, NULL, NULL), SQLITE_OK);
    assert_int_equal(query_int(db, "SELECT count(*) FROM metric"), 0);
    store_close(s);
}

/* One gear, one condition and runs 1 and 2 of a version-13 store. */
static const char two_runs13[] =
    "INSERT INTO gear (gear_id, name, content_hash, parameters) VALUES "
    "(1, 'a', printf('%064d', 1), '{}');"
    "INSERT INTO condition VALUES (1, 3, 1, 0, 9400, 0, 0);"
    "INSERT INTO run (run_id, gear_id, condition_id, source_id, status, started_at) VALUES "
    "(1, 1, 1, 1, 'ok', 'now'), (2, 1, 1, 1, 'ok', 'now');";

/* Migration 014 cannot keep a metric of a built-in metric's name in another unit (a user
 * metric named before the built-in one existed, or a row written with sqlite3): run_metric
 * holds SI values only, and it would have become 2.5 N from 2.5 kN. It is refused, naming the
 * row, and the file is left at version 13, every row as it was. */
static void a_built_in_metric_in_another_unit_stops_the_migration_untouched(void **state)
{
    (void)state;
    char rows[1024], err[1024], got[512];
    snprintf(rows, sizeof rows,
             "%sINSERT INTO metric VALUES (1, 'max_stroke', 0.42, 'm'), "
             "(2, 'lift_from_energy', 2.5, 'kN');",
             two_runs13);
    const char *path = db_path("unit13.db");
    old_file(path, 13, rows);
    struct store *s;
    assert_int_equal(store_open(&s, path, STORE_READ_WRITE, 2000, err, sizeof err), -1);
    assert_non_null(strstr(err, "run 2's metric lift_from_energy is in kN"));
    assert_non_null(strstr(err, "its SI unit N"));
    sqlite3 *db;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    assert_int_equal(query_int(db, "PRAGMA user_version"), 13);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.4199999999999999 m; 2 lift_from_energy 2.5 kN");
    sqlite3_close(db);
}

/* A metric row of a run that is gone (deleted with the sqlite3 shell, whose foreign keys are
 * off) stopped migration 014 with "FOREIGN KEY constraint failed": run_metric refers to the
 * run. Such rows belong to no run, no view showed them; the migration leaves them out and
 * keeps every other. */
static void metrics_of_a_deleted_run_do_not_stop_the_migration(void **state)
{
    (void)state;
    char rows[1024], got[512];
    snprintf(rows, sizeof rows,
             "%sINSERT INTO metric VALUES (1, 'max_stroke', 0.5, 'm'), (2, 'peak_g', 3, '1'), "
             "(9, 'max_stroke', 0.25, 'm'), (9, 'late', 1, 's');",
             two_runs13);
    struct store *s = old_store(db_path("orphans13.db"), 13, rows);
    sqlite3 *db = store_db(s);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.5 m; 2 peak_g 3 1");
    assert_int_equal(query_int(db, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
    store_close(s);
}

/* The view's writes as the table took them: a user metric another run has (its unit the
 * script's, checked against nothing) is stored, where the built-in metrics' unit check
 * refused it; a second of a run's is refused as a duplicate; an UPDATE of a row's name, unit
 * or run moves the row as on a table (through the checks an INSERT passes), where an UPDATE
 * of name, unit or run_id was ignored or refused and one of value and unit kept the old unit. */
static void the_metric_view_takes_user_metrics_of_two_runs_and_updates_of_any_column(void **state)
{
    (void)state;
    struct store *s = old_store(db_path("metricwrites2.db"), 13, two_runs13);
    sqlite3 *db = store_db(s);
    char got[512];
    assert_int_equal(sqlite3_exec(db,
                                  "INSERT INTO metric VALUES (1, 'max_stroke', 0.25, 'm'), "
                                  "(1, 'peak_g', 3, 'g'); INSERT INTO metric VALUES "
                                  "(2, 'peak_g', 4, 'g')",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.25 m; 1 peak_g 3 g; 2 peak_g 4 g");
    assert_int_equal(
        sqlite3_exec(db, "INSERT INTO metric VALUES (2, 'peak_g', 5, 'g')", NULL, NULL, NULL),
        SQLITE_CONSTRAINT_NOTNULL);
    assert_non_null(strstr(sqlite3_errmsg(db), "a run's metric is stored once"));
    /* a built-in metric's unit, alone or with its value, or its name to one of another unit */
    const char *refused[] = {
        "UPDATE metric SET unit = 'mm' WHERE run_id = 1 AND name = 'max_stroke'",
        "UPDATE metric SET value = 250, unit = 'mm' WHERE run_id = 1 AND name = 'max_stroke'",
        "UPDATE metric SET name = 'max_tire_force' WHERE run_id = 1 AND name = 'max_stroke'",
        "UPDATE metric SET run_id = 2 WHERE run_id = 1 AND name = 'peak_g'"}; /* 2 has one */
    for (size_t i = 0; i < sizeof refused / sizeof *refused; i++) {
        assert_int_equal(sqlite3_exec(db, refused[i], NULL, NULL, NULL),
                         i == 3 ? SQLITE_CONSTRAINT_NOTNULL : SQLITE_CONSTRAINT_TRIGGER);
        query_text(db, all_metric_rows, got, sizeof got);
        assert_string_equal(got, "1 max_stroke 0.25 m; 1 peak_g 3 g; 2 peak_g 4 g");
    }
    assert_int_equal(sqlite3_exec(db,
                                  "UPDATE metric SET name = 'stroke' WHERE run_id = 1 AND name = "
                                  "'max_stroke'; UPDATE metric SET unit = 'm/s2', value = value * "
                                  "9.80665 WHERE name = 'peak_g';"
                                  "UPDATE metric SET run_id = 2 WHERE name = 'stroke';"
                                  "UPDATE metric SET name = 'max_stroke', unit = 'm' WHERE "
                                  "name = 'stroke'",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 peak_g 29.41995 m/s2; 2 max_stroke 0.25 m; "
                             "2 peak_g 39.22659999999999 m/s2");
    assert_int_equal(query_int(db, "SELECT max_stroke IS NULL FROM run_metric WHERE run_id = 1"),
                     1);
    store_close(s);
}

/* INSERT OR IGNORE and INSERT OR REPLACE of a row a run has, built-in or user metric, act on
 * the view as on the table: the old value kept, or the new one in its place (both were refused
 * as duplicates, as a plain INSERT still is); the other rows of the statement are stored. */
static void insert_or_ignore_and_or_replace_act_on_the_view_as_on_the_table(void **state)
{
    (void)state;
    struct store *s = old_store(db_path("metricconflict.db"), 13, two_runs13);
    sqlite3 *db = store_db(s);
    char got[512];
    assert_int_equal(sqlite3_exec(db,
                                  "INSERT INTO metric VALUES (1, 'max_stroke', 0.25, 'm'), "
                                  "(1, 'peak_g', 3, 'g')",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    assert_int_equal(
        sqlite3_exec(db,
                     "INSERT OR IGNORE INTO metric VALUES (1, 'max_stroke', 0.5, 'm'), "
                     "(1, 'peak_g', 4, 'g'), (2, 'max_stroke', 0.125, 'm')",
                     NULL, NULL, NULL),
        SQLITE_OK);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.25 m; 1 peak_g 3 g; 2 max_stroke 0.125 m");
    assert_int_equal(sqlite3_exec(db,
                                  "INSERT OR REPLACE INTO metric VALUES (1, 'max_stroke', 0.5, "
                                  "'m'), (1, 'peak_g', 4, 'm/s2'), (2, 'peak_g', 5, 'g')",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    query_text(db, all_metric_rows, got, sizeof got);
    assert_string_equal(got, "1 max_stroke 0.5 m; 1 peak_g 4 m/s2; 2 max_stroke 0.125 m; "
                             "2 peak_g 5 g");
    assert_int_equal(
        sqlite3_exec(db, "INSERT INTO metric VALUES (2, 'max_stroke', 1, 'm')", NULL, NULL, NULL),
        SQLITE_CONSTRAINT_NOTNULL);
    assert_non_null(strstr(sqlite3_errmsg(db), "a run's metric is stored once"));
    assert_int_equal(query_int(db, "SELECT count(*) FROM metric_once"), 0);
    store_close(s);
}

static void an_old_file_is_migrated_and_keeps_its_runs(void **state)
{
    (void)state;
    /* a version-1 file as the first droptest wrote it: schema 1 and one run, no views */
    struct store *s =
        old_store(db_path("old.db"), 1,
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
                  "(1, 1, 'stroke', 'm', x'9a9999999999b93f9a9999999999c93f333333333333d33f');");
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
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), 0);
    struct store *s = open_ok(db_path("history.db"));
    struct store_run sr = {0, &g,   PAPER_GEAR, NULL, &c, "theoretical", NULL, &r, o.rate, o.rtol,
                           0, NULL, NULL,       NULL, 0,  NULL,          NULL};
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
    /* a sample count its bytes cannot hold is damage, said so (before: "out of memory", after
     * asking for 2e9 samples' memory), in either encoding */
    assert_int_equal(sqlite3_exec(store_db(s),
                                  "UPDATE history SET encoding = 'f64', samples = 2000000000", NULL,
                                  NULL, NULL),
                     SQLITE_OK);
    assert_int_equal(store_get_history(s, id, &h, &channels, err, sizeof err), -1);
    assert_non_null(strstr(err, "a damaged time history: "));
    assert_non_null(strstr(err, "cannot hold 2000000000 samples"));
    assert_int_equal(
        sqlite3_exec(store_db(s), "UPDATE history SET encoding = 'q24'", NULL, NULL, NULL),
        SQLITE_OK);
    assert_int_equal(store_get_history(s, id, &h, &channels, err, sizeof err), -1);
    assert_non_null(strstr(err, "cannot hold 2000000000 samples"));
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
    struct store_run sr = {0, &g,   PAPER_GEAR, NULL, &c, "theoretical", NULL, &r, 0, 0,
                           0, NULL, NULL,       NULL, 0,  NULL,          NULL};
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
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), 0);
    struct store_run sr = {0, &g,   PAPER_GEAR, NULL, &c, "theoretical", NULL, &r, o.rate, o.rtol,
                           0, NULL, NULL,       NULL, 0,  NULL,          NULL};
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

static long long runs_now(const char *path);

/* Runs grouped into one transaction (store_group_begin): another connection sees none of them
 * until the group commits, after its count of runs or at store_group_end. A full disk inside
 * the group undoes the group since its last commit (SQLite's automatic rollback of an I/O
 * error): never half a run, and the next run starts a new group. */
static void grouped_runs_commit_together_and_a_full_disk_undoes_only_the_open_group(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    const char *path = db_path("group.db");
    struct store *s = open_ok(path);
    put_simulated(s, &g, 4.0, 0); /* before the group: committed alone */
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0, .release_height = 0.0};
    struct drop_options o;
    struct drop_result r;
    drop_options_default(&o);
    assert_int_equal(drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r), 0);
    struct store_run sr = {0, &g,   PAPER_GEAR, NULL, &c, "theoretical", NULL, &r, o.rate, o.rtol,
                           0, NULL, NULL,       NULL, 0,  NULL,          NULL};
    store_group_begin(s, 3, 1e9);
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(runs_now(path), 1); /* the group is not committed yet */
    /* SQLite's page limit stands in for a full disk: the second run fails to be stored */
    char sql[128];
    snprintf(sql, sizeof sql, "PRAGMA max_page_count = %lld",
             query_int(store_db(s), "PRAGMA page_count") + 1);
    sqlite3_exec(store_db(s), sql, NULL, NULL, NULL);
    assert_int_equal(store_put_run(s, &sr, NULL, err, sizeof err), -1);
    assert_non_null(strstr(err, "the disk or the database is full"));
    sqlite3_exec(store_db(s), "PRAGMA max_page_count = 1073741823", NULL, NULL, NULL);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM run"), 1);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM history"), 1);
    assert_int_equal(runs_now(path), 1);
    for (int i = 0; i < 3; i++)
        if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(runs_now(path), 4); /* the third run of the new group committed it */
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(runs_now(path), 4);
    if (store_group_end(s, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(runs_now(path), 5);
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(runs_now(path), 6); /* no group: each run its own transaction again */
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
        if (fixture_paper_gear(&g, err, sizeof err) ||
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
            if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) _exit(3);
            struct store_run sr = {campaign, &g,   PAPER_GEAR, NULL,   &c,  "theoretical",
                                   NULL,     &r,   o.rate,     o.rtol, 0,   NULL,
                                   NULL,     NULL, 0,          NULL,   NULL};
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
        struct report_options o = {.campaign = "writer", .sink = NAN, .all_conditions = 1};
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
    struct report_options o = {.campaign = "table3", .sink = 5.0};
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
    o = (struct report_options){.campaign = "nope", .sink = NAN};
    out = open_memstream(&text, &len);
    assert_int_equal(report_write(s, &o, out, err, sizeof err), -1);
    assert_non_null(strstr(err, "no campaign named 'nope'"));
    o = (struct report_options){.campaign = "table3", .sink = NAN, .reference = "bench:sim"};
    assert_int_equal(report_write(s, &o, out, err, sizeof err), -1);
    assert_non_null(strstr(err, "reference source 'bench:sim' has no run"));
    fclose(out);
    free(text);
    store_close(s);
    gear_free(&g);
}

/* ---- the documented queries' answers ---------------------------------------------------------
 * Each query of docs/database.md has its answer here, worked out from what the test stored
 * (struct kept) as the query's words define it; a query's rows are compared cell by cell, in
 * order when it says ORDER BY (ties in run order, as SQLite gives them), as a set when not. A
 * number stored and read back is exact; one that SQL works out (x / 1000.0, d * p / f) is
 * IEEE arithmetic done the same way here, exact too; round(x, k) is within half a unit of
 * its last place of x. A query the test has no answer for fails: a new one needs its answer. */

enum { ANSWER_ROWS = 48, ANSWER_COLS = 10 };

struct cell {
    char kind; /* 'n' NULL, 'd' number within tol, 's' text, 'T' an ISO 8601 UTC time */
    double v, tol;
    char s[96];
};

struct answer {
    int rows, cols;
    struct cell c[ANSWER_ROWS][ANSWER_COLS];
};

/* Appends a row: per column of kinds, 'i' a long long (exact), 'd' a double and its tolerance
 * (NAN: NULL), 'r' a double to be rounded to k decimals and k (NAN: NULL), 's' a text (NULL:
 * NULL), 'T' a time stamp. */
static void row(struct answer *a, const char *kinds, ...)
{
    assert_true(a->rows < ANSWER_ROWS);
    va_list ap;
    va_start(ap, kinds);
    int n = 0;
    for (const char *k = kinds; *k; k++, n++) {
        struct cell *c = &a->c[a->rows][n];
        memset(c, 0, sizeof *c);
        if (*k == 'i') {
            c->kind = 'd';
            c->v = (double)va_arg(ap, long long);
        } else if (*k == 'd') {
            c->v = va_arg(ap, double);
            c->tol = va_arg(ap, double);
            c->kind = isnan(c->v) ? 'n' : 'd';
        } else if (*k == 'r') {
            double x = va_arg(ap, double);
            int places = va_arg(ap, int);
            c->kind = isnan(x) ? 'n' : 'd';
            c->v = x;
            c->tol = 0.5 * pow(10.0, -places) * (1.0 + 1e-9);
        } else if (*k == 's') {
            const char *t = va_arg(ap, const char *);
            c->kind = t ? 's' : 'n';
            snprintf(c->s, sizeof c->s, "%s", t ? t : "");
        } else {
            c->kind = 'T';
        }
    }
    va_end(ap);
    if (a->rows == 0) a->cols = n;
    assert_int_equal(n, a->cols);
    a->rows++;
}

/* "" when the statement's current row has cell c's value in column i, else what it has. */
static const char *cell_mismatch(sqlite3_stmt *st, int i, const struct cell *c)
{
    static char why[160];
    int type = sqlite3_column_type(st, i);
    const char *text = (const char *)sqlite3_column_text(st, i);
    snprintf(why, sizeof why, "column %d (%s) is %s", i + 1, sqlite3_column_name(st, i),
             text ? text : "NULL");
    switch (c->kind) {
    case 'n': return type == SQLITE_NULL ? "" : why;
    case 'd':
        return (type == SQLITE_INTEGER || type == SQLITE_FLOAT) &&
                       fabs(sqlite3_column_double(st, i) - c->v) <= c->tol
                   ? ""
                   : why;
    case 's': return type == SQLITE_TEXT && strcmp(text, c->s) == 0 ? "" : why;
    default: { /* 2026-01-01T00:00:00Z */
        int y, mo, d, h, mi, sec;
        char z = 0;
        return type == SQLITE_TEXT &&
                       sscanf(text, "%4d-%2d-%2dT%2d:%2d:%2d%c", &y, &mo, &d, &h, &mi, &sec, &z) ==
                           7 &&
                       z == 'Z'
                   ? ""
                   : why;
    }
    }
}

static const char *row_mismatch(sqlite3_stmt *st, const struct answer *a, int r)
{
    for (int i = 0; i < a->cols; i++) {
        const char *why = cell_mismatch(st, i, &a->c[r][i]);
        if (*why) return why;
    }
    return "";
}

/* The query's rows against its answer (see above). */
static void check_answer(sqlite3_stmt *st, const struct answer *a, int ordered, int q,
                         const char *query)
{
    if (sqlite3_column_count(st) != a->cols)
        fail_msg("query %d gives %d columns, its answer %d:\n%s", q, sqlite3_column_count(st),
                 a->cols, query);
    int used[ANSWER_ROWS] = {0}, n = 0, rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (n >= a->rows) fail_msg("query %d gives more than its %d rows:\n%s", q, a->rows, query);
        int found = -1;
        const char *why = "";
        if (ordered) {
            why = row_mismatch(st, a, n);
            if (!*why) found = n;
        } else {
            for (int r = 0; r < a->rows && found < 0; r++)
                if (!used[r] && !*row_mismatch(st, a, r)) found = r;
            if (found < 0) why = "it is no row of the answer";
        }
        if (found < 0) fail_msg("query %d, row %d: %s\n%s", q, n + 1, why, query);
        used[found] = 1;
        n++;
    }
    assert_int_equal(rc, SQLITE_DONE);
    if (n != a->rows) fail_msg("query %d gives %d rows, its answer %d:\n%s", q, n, a->rows, query);
}

static const struct kept_run *kept_id(int64_t id)
{
    for (int i = 0; i < kept->nruns; i++)
        if (kept->run[i].id == id) return &kept->run[i];
    fail_msg("no run %lld kept", (long long)id);
    return NULL;
}

/* The end of the runs kept, which are in run order (as stored). */
static const struct kept_run *runs_end(void)
{
    return kept->run + kept->nruns;
}

/* table34's row of a source at a sink speed: its latest successful run, or NULL. */
static const struct kept_run *latest(const char *source, double sink)
{
    const struct kept_run *found = NULL;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (k->ok && k->sink == sink && strcmp(k->source, source) == 0) found = k;
    return found;
}

/* |c - r| / |r| in percent, as table34_error and comparison work it out; NAN where either is
 * missing or r is 0. */
static double pct(double c, double r)
{
    return isnan(c) || isnan(r) || r == 0.0 ? NAN : 100 * (fabs(c - r) / fabs(r));
}

static int by_key(const void *a, const void *b)
{
    return strcmp(metric_info[*(const int *)a].key, metric_info[*(const int *)b].key);
}

/* The metrics in the order of their keys (ORDER BY metric). */
static const int *metrics_by_key(void)
{
    static int order[METRIC_COUNT];
    for (int m = 0; m < METRIC_COUNT; m++)
        order[m] = m;
    qsort(order, METRIC_COUNT, sizeof order[0], by_key);
    return order;
}

static const double sinks[] = {0.0, 4.0, 5.0, 6.0, 7.0};
#define NSINKS ((int)(sizeof sinks / sizeof sinks[0]))
static const char *const sources[] = {"bench", "measured", "rig", "theoretical"}; /* by name */
#define NSOURCES     ((int)(sizeof sources / sizeof sources[0]))
#define STROKE_LIMIT 0.432

/* What the answers need beyond struct kept: the rig and gear stored, the first simulated run
 * (the verdicts start there), the compared runs. */
struct stored {
    const struct gear *gear;
    const struct rig *rig;
    int64_t first, candidate, measured;
};

static void q_runs_of_a_gear(struct answer *a, const struct stored *w)
{
    (void)w;
    for (int i = kept->nruns - 1; i >= 0; i--) {
        const struct kept_run *k = &kept->run[i];
        row(a, "issddsd", (long long)k->id, "table3", k->source, k->sink, 0.0, 1.0, 0.0,
            k->ok ? "ok" : "failed", k->m.v[METRIC_MAX_STROKE], 0.0);
    }
}

static void q_rig_runs(struct answer *a, const struct stored *w)
{
    const struct rig *rig = w->rig;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (k->ok && strcmp(k->source, "rig") == 0 && k->rate > 0.0)
            row(a, "isddddd", (long long)k->id, rig->name, k->sink, 0.0,
                rig->actuator.pad_stiffness, 0.0, k->m.v[METRIC_LIFT_PRESSURE] / 1e6, 0.0,
                k->m.v[METRIC_LIFT_MIN_RATIO], 0.0, k->m.v[METRIC_LIFT_MAX_RATIO], 0.0);
}

static void q_calibration(struct answer *a, const struct stored *w)
{
    (void)w;
    const struct calibrate_param *p = &kept->param;
    row(a, "ssisdddd", "queries", "converged", (long long)kept->evaluations, p->path, p->lower, 0.0,
        p->upper, 0.0, p->start, 0.0, p->final, 0.0);
}

/* the posterior sd beside the prior's, the flag, the misfit and the condition number */
static void q_uncertainty(struct answer *a, const struct stored *w)
{
    (void)w;
    const struct calibrate_param *p = &kept->param;
    assert_true(isfinite(kept->misfit) && isfinite(kept->condition_number) && isfinite(p->sd));
    row(a, "sddsdddi", "queries", kept->misfit, 0.0, kept->condition_number, 0.0, p->path, p->final,
        0.0, p->sd, 0.0, p->prior_sd, 0.0, (long long)p->unidentified);
}

/* the stroke where calibrated, in mm, and its band of two standard deviations */
static void q_bands(struct answer *a, const struct stored *w)
{
    (void)w;
    assert_true(kept->stroke_sd > 0.0);
    row(a, "sdddd", "calibration", 5.0, 0.0, 1.0, 0.0, kept->computed[METRIC_MAX_STROKE] * 1000,
        0.0, 2 * kept->stroke_sd * 1000, 0.0);
}

/* elasticity = (d figure / figure) / (d parameter / parameter), NULL where the figure is 0 */
static void q_sensitivity(struct answer *a, const struct stored *w)
{
    (void)w;
    const int *order = metrics_by_key();
    for (int i = 0; i < METRIC_COUNT; i++) {
        int m = order[i];
        double d = kept->derivative[m], f = kept->computed[m];
        if (!isfinite(d) || !isfinite(f)) continue;
        row(a, "ssd", metric_info[m].key, kept->param.path,
            f != 0.0 ? fabs(d * kept->param.final / f) : NAN, 0.0);
    }
}

static void q_tire_force(struct answer *a, const struct stored *w)
{
    (void)w;
    for (int s = 0; s < NSOURCES; s++)
        for (int v = 0; v < NSINKS; v++)
            for (const struct kept_run *k = kept->run; k < runs_end(); k++)
                if (k->ok && k->sink == sinks[v] && strcmp(k->source, sources[s]) == 0 &&
                    !isnan(k->m.v[METRIC_MAX_TIRE_FORCE]))
                    row(a, "sdd", k->source, k->sink, 0.0, k->m.v[METRIC_MAX_TIRE_FORCE] / 1000.0,
                        0.0);
}

/* table34_error's rows at a sink speed whose reference is measured or a bench's */
static void error_rows(struct answer *a, double sink, int energy_over_3_pct)
{
    for (int r = 0; r < NSOURCES; r++) {
        const struct kept_run *ref = latest(sources[r], sink);
        if (!ref || (strcmp(ref->kind, "measured") && strcmp(ref->kind, "bench"))) continue;
        for (int c = 0; c < NSOURCES; c++) {
            const struct kept_run *cand = latest(sources[c], sink);
            if (!cand || cand == ref) continue;
            const double *x = cand->m.v, *y = ref->m.v;
            double energy = pct(x[METRIC_SYSTEM_ENERGY], y[METRIC_SYSTEM_ENERGY]);
            if (!energy_over_3_pct)
                row(a, "ssrrrr", cand->label, ref->label,
                    pct(x[METRIC_MAX_CG_DISPLACEMENT], y[METRIC_MAX_CG_DISPLACEMENT]), 2,
                    pct(x[METRIC_MAX_STROKE], y[METRIC_MAX_STROKE]), 2,
                    pct(x[METRIC_MAX_TIRE_FORCE], y[METRIC_MAX_TIRE_FORCE]), 2, energy, 2);
            else if (energy > 3.0)
                row(a, "sdsr", "table3", sink, 0.0, cand->source, energy, 2);
        }
    }
}

static void q_errors_at_5(struct answer *a, const struct stored *w)
{
    (void)w;
    error_rows(a, 5.0, 0);
}

static void q_energy_over_3_pct(struct answer *a, const struct stored *w)
{
    (void)w;
    for (int v = 0; v < NSINKS; v++)
        error_rows(a, sinks[v], 1);
}

static void q_stroke_over_limit(struct answer *a, const struct stored *w)
{
    (void)w;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (k->m.v[METRIC_MAX_STROKE] > STROKE_LIMIT)
            row(a, "isdr", (long long)k->id, k->source, k->sink, 0.0,
                k->m.v[METRIC_MAX_STROKE] * 1000, 1);
}

static void q_failed_runs(struct answer *a, const struct stored *w)
{
    (void)w;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (!k->ok)
            row(a, "issds", (long long)k->id, "table3", k->source, k->sink, 0.0, k->message);
}

/* The verdicts the test wrote: max_stroke <= 0.432 for every run from the first simulated
 * one that has a stroke. */
static int judged(const struct kept_run *k, int64_t first)
{
    return k->id >= first && !isnan(k->m.v[METRIC_MAX_STROKE]);
}

static void q_failed_verdicts(struct answer *a, const struct stored *w)
{
    int64_t first = w->first;
    for (int v = 0; v < NSINKS; v++)
        for (const struct kept_run *k = kept->run; k < runs_end(); k++)
            if (k->sink == sinks[v] && judged(k, first) &&
                !(k->m.v[METRIC_MAX_STROKE] <= STROKE_LIMIT))
                row(a, "sssdddds", "table3", "max_stroke <= 0.432", k->source, k->sink, 0.0,
                    k->m.v[METRIC_MAX_STROKE], 0.0, STROKE_LIMIT, 0.0,
                    STROKE_LIMIT - k->m.v[METRIC_MAX_STROKE], 0.0, "m");
}

static void q_verdict_counts(struct answer *a, const struct stored *w)
{
    int64_t first = w->first;
    long long passed = 0, all = 0;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (judged(k, first)) {
            all++;
            passed += k->m.v[METRIC_MAX_STROKE] <= STROKE_LIMIT;
        }
    row(a, "sii", "max_stroke <= 0.432", passed, all - passed);
}

static void q_solver_work(struct answer *a, const struct stored *w)
{
    (void)w;
    for (int v = 0; v < NSINKS; v++)
        for (const struct kept_run *k = kept->run; k < runs_end(); k++)
            if (k->ok && k->sink == sinks[v] && strcmp(k->source, "theoretical") == 0)
                row(a, "drddd", k->sink, 0.0, k->m.v[METRIC_STRUT_EFFICIENCY], 3,
                    k->steps < 0 ? NAN : (double)k->steps, 0.0,
                    k->rhs_evals < 0 ? NAN : (double)k->rhs_evals, 0.0, k->wall_time, 0.0);
}

static void q_comparison(struct answer *a, const struct stored *w)
{
    int64_t candidate = w->candidate, reference = w->measured;
    const struct kept_run *c = kept_id(candidate), *r = kept_id(reference);
    const int *order = metrics_by_key();
    for (int i = 0; i < METRIC_COUNT; i++) {
        int m = order[i];
        if (isnan(c->m.v[m]) || isnan(r->m.v[m])) continue;
        row(a, "isddr", (long long)candidate, metric_info[m].key, r->m.v[m], 0.0, c->m.v[m], 0.0,
            pct(c->m.v[m], r->m.v[m]), 2);
    }
}

static void q_gears(struct answer *a, const struct stored *w)
{
    const struct gear *g = w->gear;
    row(a, "isdi", 1LL, g->name, g->strut.air.volume, 0.0, (long long)kept->nruns);
    row(a, "isdi", 2LL, g->name, kept->calibrated_volume, 0.0, 0LL); /* the calibrated one */
}

static void q_campaigns(struct answer *a, const struct stored *w)
{
    (void)w;
    long long failed = 0;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        failed += !k->ok;
    row(a, "issTTii", 1LL, "table3", "completed", (long long)kept->nruns, failed);
}

static void q_histories(struct answer *a, const struct stored *w)
{
    (void)w;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (k->samples > 0)
            row(a, "iidissir", (long long)k->id, (long long)k->samples, k->rate, 0.0,
                (long long)k->channels, k->channel_2, "q24", (long long)k->bytes,
                (double)k->bytes / (8.0 * (double)k->samples * k->channels), 3);
}

static void q_bench_tests_not_passed(struct answer *a, const struct stored *w)
{
    (void)w;
    /* the second test failed, with the one drop it made */
    row(a, "isssdssi", (long long)kept->tests[1], "table3", "virtual rig", "sim", 6.0, 0.0,
        "failed", "check_force: 5 % off", 1LL);
}

/* each test's two steps: the weighing (1e-4 of 0.005) and the drop */
static void q_bench_steps(struct answer *a, const struct stored *w)
{
    (void)w;
    int r = 0;
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (strcmp(k->source, "bench") == 0) {
            long long t = (long long)kept->tests[r++];
            row(a, "iisisddsds", t, 1LL, "weigh", 1LL, "ok", 1e-4, 0.0, 0.005, 0.0, "1", NAN, 0.0,
                NULL);
            row(a, "iisisddsds", t, 2LL, "drop", 1LL, r == 1 ? "ok" : "failed", NAN, 0.0, NAN, 0.0,
                NULL, (double)k->id, 0.0, NULL);
        }
}

static void q_bench_log(struct answer *a, const struct stored *w)
{
    (void)w;
    /* the latest bench drop's test, whose weighing step logged a reading and a command */
    row(a, "idssdsss", 1LL, 60.0, 0.0, "reading", "weigh", 2200.0, 0.0, "kg", "ok", NULL);
    row(a, "idssdsss", 2LL, 180.0, 0.0, "command", "ballast", 7200.0, 0.0, "kg", "ok", NULL);
}

static void q_metrics_at_5(struct answer *a, const struct stored *w)
{
    (void)w;
    const int *order = metrics_by_key();
    for (const struct kept_run *k = kept->run; k < runs_end(); k++)
        if (k->sink == 5.0 && strcmp(k->source, "theoretical") == 0)
            for (int i = 0; i < METRIC_COUNT; i++)
                if (!isnan(k->m.v[order[i]]))
                    row(a, "isds", (long long)k->id, metric_info[order[i]].key, k->m.v[order[i]],
                        0.0, metric_info[order[i]].unit);
}

/* Every ```sql block of docs/database.md runs and gives its answer on a store that has
 * figures of the paper's Table 3, simulated and rig runs, a calibration, bench tests, a
 * comparison, criteria and verdicts and a failed run. */
static void the_documented_queries_run_and_answer(void **state)
{
    (void)state;
    struct gear g;
    struct rig rig;
    char err[1024];
    static struct kept stored;
    memset(&stored, 0, sizeof stored);
    kept = &stored;
    load_paper(&g);
    if (fixture_paper_rig(&rig, err, sizeof err)) fail_msg("%s", err);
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
    int64_t measured = kept->run[2].id;
    assert_string_equal(kept->run[2].source, "measured");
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
    struct store_run sr = {campaign, &g,   PAPER_GEAR, NULL, &c, "theoretical", NULL, &r, 0, 1e-6,
                           0,        NULL, NULL,       NULL, 0,  NULL,          NULL};
    int64_t failed;
    if (store_put_run(s, &sr, &failed, err, sizeof err)) fail_msg("%s", err);
    keep_run(failed, "theoretical", 0.0, &r, &sr);

    /* each query found by words of its own, and its answer */
    static const struct {
        const char *key;
        void (*answer)(struct answer *, const struct stored *);
    } answers[] = {
        {"WHERE gear = 'paper main gear'", q_runs_of_a_gear},
        {"'$.actuator.pad.stiffness'", q_rig_runs},
        {"FROM calibration c JOIN", q_calibration},
        {"FROM calibration_sensitivity", q_sensitivity},
        {"FROM calibration_parameter p JOIN calibration c", q_uncertainty},
        {"FROM calibration_band b", q_bands},
        {"max_tire_force / 1000.0", q_tire_force},
        {"WHERE sink_speed = 5 AND reference_kind", q_errors_at_5},
        {"system_energy_error > 0.03", q_energy_over_3_pct},
        {"WHERE max_stroke > 0.432", q_stroke_over_limit},
        {"FROM failed_runs", q_failed_runs},
        {"WHERE passed = 0", q_failed_verdicts},
        {"sum(passed) AS passed", q_verdict_counts},
        {"r.steps, r.rhs_evals", q_solver_work},
        {"FROM comparison", q_comparison},
        {"'$.strut.air.volume'", q_gears},
        {"FROM campaign c LEFT JOIN run", q_campaigns},
        {"FROM history h", q_histories},
        {"FROM bench_test_overview", q_bench_tests_not_passed},
        {"FROM bench_step s JOIN bench_test", q_bench_steps},
        {"FROM bench_log l", q_bench_log},
        {"FROM metric_overview", q_metrics_at_5},
    };
    const struct stored w = {&g, &rig, ids[0], ids[1], measured};
    enum { NKEYS = sizeof answers / sizeof answers[0] };
    int answered[NKEYS] = {0};
    FILE *f = fopen(DROPTEST_SOURCE_DIR "/docs/database.md", "r");
    assert_non_null(f);
    char line[1024], query[8192];
    int in = 0, queries = 0;
    size_t qlen = 0;
    static struct answer a;
    while (fgets(line, sizeof line, f)) {
        if (!in && strncmp(line, "```sql", 6) == 0) {
            in = 1;
            qlen = 0;
            query[0] = '\0';
        } else if (in && strncmp(line, "```", 3) == 0) {
            in = 0;
            queries++;
            int which = -1;
            for (int k = 0; k < NKEYS; k++)
                if (strstr(query, answers[k].key)) {
                    if (which >= 0) fail_msg("query %d matches two answers:\n%s", queries, query);
                    which = k;
                }
            if (which < 0) {
                fail_msg("query %d has no answer in this test:\n%s", queries, query);
                break;
            }
            answered[which]++;
            memset(&a, 0, sizeof a);
            answers[which].answer(&a, &w);
            assert_true(a.rows > 0); /* each answer has rows: the query is tried on some */
            sqlite3_stmt *st;
            const char *tail;
            /* as `droptest sql` prepares it: each documented query only reads */
            if (store_query_prepare(s, query, &st, &tail, err, sizeof err) || !st)
                fail_msg("query %d does not prepare: %s\n%s", queries, err, query);
            check_answer(st, &a, strstr(query, "ORDER BY") != NULL, queries, query);
            sqlite3_finalize(st);
        } else if (in) {
            size_t n = strlen(line);
            assert_true(qlen + n < sizeof query);
            memcpy(query + qlen, line, n + 1);
            qlen += n;
        }
    }
    fclose(f);
    for (int k = 0; k < NKEYS; k++)
        if (answered[k] != 1)
            fail_msg("'%s' answers %d queries, not one", answers[k].key, answered[k]);
    kept = NULL;
    store_close(s);
    rig_free(&rig);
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

/* ---- a campaign's own queries: a step error is an error, not the end of the rows ---------- */

/* SQLite's progress handler, called at every VM step: counts, and interrupts the statement
 * from step `stop` on (0: never). */
struct steps {
    long count, stop;
};

static int count_or_interrupt(void *user)
{
    struct steps *k = user;
    return ++k->count >= k->stop && k->stop > 0;
}

static int count_row(void *user, const struct store_verdict_row *v)
{
    (void)v;
    ++*(int *)user;
    return 0;
}

static int count_run(void *user, const struct store_result_run *r)
{
    (void)r;
    ++*(int *)user;
    return 0;
}

static int count_metric(void *user, const char *name, double value)
{
    (void)user;
    (void)name;
    (void)value;
    return 0;
}

/* Each walk of the campaign's rows once whole, counting its VM steps, then again interrupted
 * near its end: the interruption must come back as -1 with SQLite's reason, not as fewer rows
 * (the loops in lua/ that these walks replace stopped at any step that was not a row). */
static void a_step_error_in_a_campaign_query_is_reported(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    struct store *s = open_ok(db_path("steperror.db"));
    int64_t campaign, criterion;
    if (store_campaign_begin(s, "steps", NULL, NULL, &campaign, err, sizeof err) ||
        store_put_criterion(s, campaign, "stroke", "max_stroke", "<", 0.5, "m", &criterion, err,
                            sizeof err))
        fail_msg("%s", err);
    for (int i = 0; i < 4; i++) {
        int64_t run = put_simulated(s, &g, 3.0 + i, campaign);
        if (store_put_verdict(s, criterion, run, 0.4, 1, err, sizeof err)) fail_msg("%s", err);
    }
    sqlite3 *db = store_db(s);
    struct store_measured_run runs[8];
    for (int walk = 0; walk < 3; walk++) {
        int rows[2] = {0, 0}, rc[2];
        struct steps k = {0, 0};
        for (int pass = 0; pass < 2; pass++) {
            k.stop = pass ? k.count * 9 / 10 : 0; /* among the last rows */
            k.count = 0;
            sqlite3_progress_handler(db, 1, count_or_interrupt, &k);
            err[0] = '\0';
            if (walk == 0) {
                rc[pass] =
                    store_measured_runs(s, campaign, "theoretical", NULL, runs, 8, err, sizeof err);
                rows[pass] = rc[pass];
            } else if (walk == 1) {
                rc[pass] = store_each_verdict(s, campaign, count_row, &rows[pass], err, sizeof err);
            } else {
                struct store_results_walk w = {count_run, count_metric, &rows[pass]};
                rc[pass] = store_each_result(s, campaign, &w, err, sizeof err);
            }
            sqlite3_progress_handler(db, 0, NULL, NULL);
        }
        print_message("walk %d: %d rows whole; interrupted: %d, '%s'\n", walk, rows[0], rc[1], err);
        assert_int_equal(rows[0], 4);
        assert_int_equal(rc[0], walk == 0 ? 4 : 0);
        assert_int_equal(rc[1], -1);
        assert_non_null(strstr(err, "interrupted"));
        if (walk > 0) assert_true(rows[1] > 0);
    }
    /* and the statements work again afterwards */
    assert_int_equal(
        store_measured_runs(s, campaign, "theoretical", NULL, runs, 8, err, sizeof err), 4);
    assert_true(runs[0].condition.sink_speed == 3.0 && runs[3].condition.sink_speed == 6.0);
    assert_true(isfinite(runs[2].metrics[METRIC_MAX_STROKE]));
    store_close(s);
    gear_free(&g);
}

/* A run costs the store a fixed few statements, whatever its metrics: the transaction, the
 * gear (found by its known hash), the rig (stored, then found), the condition (stored, then
 * found), the source, the run, its metrics in one (its user metrics in another), its history.
 * Before, each metric was a statement of its own: 33 for this two-mass run (35 with its new
 * gear), 43 for the rig run. A statement writes at most 64 metrics: 70 take two. */
/* A model added since a store was made (its source not among the first migration's rows)
 * stores its runs: the source is made from the model registry's name and label. */
static void a_model_the_store_did_not_know_gets_its_source(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    struct store *s = open_ok(db_path("newmodel.db"));
    assert_int_equal(sqlite3_exec(store_db(s), "DELETE FROM source WHERE name = 'reduced-mass'",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0};
    struct drop_options o;
    struct drop_result r;
    drop_options_default(&o);
    o.duration = 0.6;
    o.keep_history = 0;
    if (drop_run(&g, NULL, DROP_REDUCED_MASS, &c, &o, &r)) fail_msg("%s", r.message);
    struct store_run sr = {.gear = &g,
                           .gear_origin = PAPER_GEAR,
                           .condition = &c,
                           .source = "reduced-mass",
                           .result = &r,
                           .wall_time = -1.0};
    if (store_put_run(s, &sr, NULL, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(query_int(store_db(s), "SELECT count(*) FROM source WHERE name = "
                                            "'reduced-mass' AND kind = 'model' AND label = "
                                            "'Reduced-mass drop'"),
                     1);
    /* a name that is no model stays refused */
    sr.source = "no such source";
    assert_int_equal(store_put_run(s, &sr, NULL, err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown source 'no such source'"));
    drop_result_free(&r);
    gear_free(&g);
    store_close(s);
}

static void a_run_costs_a_few_statements(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    load_paper(&g);
    char *json = store_gear_json(&g);
    char hash[65];
    store_sha256(json, strlen(json), hash);
    free(json);
    struct store *s = open_ok(db_path("statements.db"));
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0};
    struct drop_options o;
    struct drop_result r;
    drop_options_default(&o);
    o.duration = 0.6;
    if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) fail_msg("%s", r.message);
    struct store_metric user[] = {{"peak_g", 2.5, "1"}, {"late", 0.1, "s"}};
    struct store_run sr = {.gear = &g,
                           .gear_origin = PAPER_GEAR,
                           .gear_hash = hash,
                           .condition = &c,
                           .source = "theoretical",
                           .result = &r,
                           .rate = o.rate,
                           .rtol = o.rtol,
                           .wall_time = -1.0,
                           .extra = user,
                           .nextra = 2};
    int64_t id;
    for (int k = 0; k < 2; k++) { /* the first stores the gear: 2 more */
        unsigned long long before = store_statement_count(s);
        if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
        unsigned long long spent = store_statement_count(s) - before;
        print_message("a two-mass run with 2 user metrics: %llu statements\n", spent);
        /* schema 14: the built-in metrics one row, the user metrics' names one statement
         * and their rows one */
        assert_true(spent <= (k == 0 ? 13u : 11u));
    }
    drop_result_free(&r);
    /* every metric there, as given */
    sqlite3 *db = store_db(s);
    char sql[128];
    snprintf(sql, sizeof sql, "SELECT count(*) FROM metric WHERE run_id = %lld", (long long)id);
    int finite = 0;
    if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) fail_msg("%s", r.message);
    for (int m = 0; m < METRIC_COUNT; m++)
        finite += isfinite(r.metrics.v[m]) != 0;
    assert_int_equal(query_int(db, sql), finite + 2);
    double v;
    assert_int_equal(store_run_metric(s, id, "peak_g", &v, err, sizeof err), 1);
    assert_true(v == 2.5);
    assert_int_equal(store_run_metric(s, id, "max_stroke", &v, err, sizeof err), 1);
    assert_true(v == r.metrics.v[METRIC_MAX_STROKE]);
    drop_result_free(&r);

    struct rig rig;
    if (fixture_paper_rig(&rig, err, sizeof err)) fail_msg("%s", err);
    if (drop_run(&g, &rig, DROP_RIG, &c, &o, &r)) fail_msg("%s", r.message);
    if (store_source(s, "rig", "model", "Drop simulation", err, sizeof err)) fail_msg("%s", err);
    sr.source = "rig";
    sr.rig = &rig;
    sr.rig_origin = PAPER_RIG;
    sr.nextra = 0;
    unsigned long long before = store_statement_count(s);
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    unsigned long long spent = store_statement_count(s) - before;
    print_message("a rig run: %llu statements\n", spent);
    assert_true(spent <= 11);

    r.failed = 0;
    metrics_clear(&r.metrics); /* only the user metrics */
    struct store_metric many[70];
    char names[70][16];
    for (int i = 0; i < 70; i++) {
        snprintf(names[i], sizeof names[i], "user_%d", i);
        many[i] = (struct store_metric){names[i], i * 0.5, "1"};
    }
    sr.extra = many;
    sr.nextra = 70;
    before = store_statement_count(s);
    if (store_put_run(s, &sr, &id, err, sizeof err)) fail_msg("%s", err);
    assert_true(store_statement_count(s) - before <= 15); /* 64 + 6: 2 of names, 2 of rows */
    snprintf(sql, sizeof sql, "SELECT count(*), sum(value) FROM metric WHERE run_id = %lld",
             (long long)id);
    assert_int_equal(query_int(db, sql), 70);
    assert_int_equal(store_run_metric(s, id, "user_69", &v, err, sizeof err), 1);
    assert_true(v == 34.5);
    drop_result_free(&r);
    rig_free(&rig);
    store_close(s);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(an_old_file_is_migrated_and_keeps_its_runs),
        cmocka_unit_test(a_version_12_store_gets_a_table34_row_per_gear),
        cmocka_unit_test(a_version_13_store_keeps_every_metric_in_one_row_a_run),
        cmocka_unit_test(the_metric_kinds_are_the_programs_metrics),
        cmocka_unit_test(the_metric_view_takes_writes_as_its_table_did),
        cmocka_unit_test(a_built_in_metric_in_another_unit_stops_the_migration_untouched),
        cmocka_unit_test(metrics_of_a_deleted_run_do_not_stop_the_migration),
        cmocka_unit_test(the_metric_view_takes_user_metrics_of_two_runs_and_updates_of_any_column),
        cmocka_unit_test(insert_or_ignore_and_or_replace_act_on_the_view_as_on_the_table),
        cmocka_unit_test(a_newer_or_foreign_file_is_refused_untouched),
        cmocka_unit_test(histories_read_back_within_the_codecs_bound_and_old_ones_exactly),
        cmocka_unit_test(a_locked_database_is_said_and_nothing_is_written),
        cmocka_unit_test(a_full_disk_is_said_and_the_run_rolled_back),
        cmocka_unit_test(grouped_runs_commit_together_and_a_full_disk_undoes_only_the_open_group),
        cmocka_unit_test(sigkill_mid_series_leaves_every_finished_run_whole),
        cmocka_unit_test(a_reader_works_while_runs_are_written),
        cmocka_unit_test(the_report_gives_table3_its_own_error_percentages),
        cmocka_unit_test(a_bench_test_is_stored_whole),
        cmocka_unit_test(the_documented_queries_run_and_answer),
        cmocka_unit_test(the_sql_verb_prepares_only_reads),
        cmocka_unit_test(a_step_error_in_a_campaign_query_is_reported),
        cmocka_unit_test(a_run_costs_a_few_statements),
        cmocka_unit_test(a_model_the_store_did_not_know_gets_its_source),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
