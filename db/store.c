#include "store_raw.h"

#include "histcodec.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "outfile.h"

/* The migrations, embedded from db/migrations/ by cmake/embed.cmake; index i brings a file
 * from user_version i to i + 1. */
extern const char store_migration_001_initial[], store_migration_002_views[],
    store_migration_003_campaign_plans[], store_migration_004_metric_index[],
    store_migration_005_history_blob[], store_migration_006_rig[],
    store_migration_007_calibration[], store_migration_008_bench[],
    store_migration_009_history_encoding[], store_migration_010_report_indexes[],
    store_migration_011_verdict_margin[], store_migration_012_calibration_uncertainty[],
    store_migration_013_table34_gear[], store_migration_014_run_metric[];
static const char *const migrations[STORE_SCHEMA_VERSION] = {
    store_migration_001_initial,          store_migration_002_views,
    store_migration_003_campaign_plans,   store_migration_004_metric_index,
    store_migration_005_history_blob,     store_migration_006_rig,
    store_migration_007_calibration,      store_migration_008_bench,
    store_migration_009_history_encoding, store_migration_010_report_indexes,
    store_migration_011_verdict_margin,   store_migration_012_calibration_uncertainty,
    store_migration_013_table34_gear,     store_migration_014_run_metric};

enum stmt {
    S_BEGIN,
    S_COMMIT,
    S_ROLLBACK,
    S_SAVEPOINT,
    S_RELEASE,
    S_ROLLBACK_TO,
    S_GEAR_INSERT,
    S_GEAR_ID,
    S_RIG_INSERT,
    S_RIG_ID,
    S_CONDITION_INSERT,
    S_CONDITION_ID,
    S_SOURCE_ID,
    S_SOURCE_INSERT,
    S_RUN_INSERT,
    S_HISTORY_INSERT,
    S_HISTORY_GET,
    S_CAMPAIGN_INSERT,
    S_CAMPAIGN_LATEST,
    S_CAMPAIGN_END,
    S_COMPARE,
    S_CAMPAIGN_RESUMABLE,
    S_CAMPAIGN_REOPEN,
    S_RUN_DONE,
    S_RUN_METRIC,
    S_RUN_FAILED,
    S_CRITERION_INSERT,
    S_CRITERION_ID,
    S_VERDICT,
    S_COMPARE_CAMPAIGN,
    S_CAL_INSERT,
    S_CAL_PARAM,
    S_CAL_ITERATION,
    S_CAL_RESIDUAL,
    S_CAL_SENSITIVITY,
    S_DESIGN_INSERT,
    S_BENCH_INSERT,
    S_BENCH_ID,
    S_BENCH_TEST_INSERT,
    S_BENCH_TEST_END,
    S_BENCH_TEST_DONE,
    S_BENCH_STEP_INSERT,
    S_BENCH_LOG_INSERT,
    S_BENCH_LOG_SEQ,
    S_MEASURED_RUNS,
    S_RUN_SOURCES,
    S_KEPT_CALIBRATION,
    S_KEPT_DESIGN,
    S_VERDICTS,
    S_RESULTS,
    S_METRICS_INSERT,
    S_COUNT
};

static const char *const stmt_sql[S_COUNT] = {
    /* a campaign's own runs, verdicts and derived gears: the tables themselves, not the
     * views, which would group every run of the database first */
    [S_MEASURED_RUNS] = "SELECT r.run_id, cd.sink_speed, cd.lift_ratio, cd.attitude, "
                        "cd.horizontal_speed, cd.release_height, cd.drop_mass, @m.@ FROM run r "
                        "JOIN source s USING (source_id) JOIN condition cd USING (condition_id) "
                        "LEFT JOIN run_metric m ON m.run_id = r.run_id WHERE r.campaign_id = ?1 "
                        "AND s.name = ?2 AND r.status = 'ok' AND (?3 IS NULL OR r.tag = ?3) "
                        "ORDER BY cd.sink_speed, r.run_id",
    [S_RUN_SOURCES] = "SELECT DISTINCT s.name FROM run r JOIN source s USING (source_id) "
                      "WHERE r.campaign_id = ?1 AND r.status = 'ok' AND (?2 IS NULL OR r.tag = ?2) "
                      "ORDER BY s.kind = 'model', s.name",
    [S_KEPT_CALIBRATION] = "SELECT g.parameters FROM calibration k LEFT JOIN gear g "
                           "ON g.gear_id = k.calibrated_gear_id WHERE k.campaign_id = ?1 "
                           "AND k.name = ?2 AND k.status <> 'stopped' "
                           "ORDER BY k.calibration_id DESC LIMIT 1",
    [S_KEPT_DESIGN] = "SELECT g.parameters FROM orifice_design d LEFT JOIN gear g "
                      "ON g.gear_id = d.designed_gear_id WHERE d.campaign_id = ?1 "
                      "AND d.name = ?2 AND NOT d.stopped ORDER BY d.design_id DESC LIMIT 1",
    [S_VERDICTS] = "SELECT passed, criterion, source, sink_speed, value, unit, criterion_id, "
                   "run_id, operator, limit_value, margin, gear, label, tag, lift_ratio, "
                   "drop_mass, attitude, quantity FROM verdict_overview WHERE campaign_id = ?1 "
                   "ORDER BY passed, criterion_id, margin, run_id",
    /* a run's built-in metrics, then a row a user metric (or one, with NULL, when it has none) */
    [S_RESULTS] = "SELECT r.run_id, r.label, r.tag, s.name, cd.sink_speed, cd.lift_ratio, "
                  "r.status, r.message, u.name, u.value, @m.@ FROM run r "
                  "JOIN source s ON s.source_id = r.source_id "
                  "JOIN condition cd ON cd.condition_id = r.condition_id "
                  "LEFT JOIN run_metric m ON m.run_id = r.run_id "
                  "LEFT JOIN user_metric u ON u.run_id = r.run_id WHERE r.campaign_id = ?1 "
                  "ORDER BY r.run_id, u.name",
    [S_METRICS_INSERT] = "INSERT INTO run_metric (run_id, @@) VALUES (?1, @?@)",
    [S_CAL_INSERT] = "INSERT INTO calibration (campaign_id, name, model, method, gear_id, "
                     "calibrated_gear_id, status, message, evaluations, max_evaluations, "
                     "start_objective, final_objective, started_at, wall_time) "
                     "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)",
    [S_DESIGN_INSERT] = "INSERT INTO orifice_design (campaign_id, name, goal, gear_id, "
                        "designed_gear_id, feasible, converged, message, evaluations, "
                        "start_objective, final_objective, stroke_limit, load_factor_limit, "
                        "rebound_limit, start_stroke_margin, start_load_factor_margin, "
                        "start_rebound_margin, stroke_margin, load_factor_margin, "
                        "rebound_margin, started_at, wall_time, stopped) VALUES (?1, ?2, ?3, ?4, "
                        "?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, "
                        "?20, ?21, ?22, ?23)",
    [S_CAL_PARAM] = "INSERT INTO calibration_parameter (calibration_id, position, path, lower, "
                    "upper, start, final) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
    [S_CAL_ITERATION] = "INSERT INTO calibration_iteration (calibration_id, evaluation, "
                        "objective, parameters) VALUES (?1, ?2, ?3, ?4)",
    [S_CAL_RESIDUAL] = "INSERT INTO calibration_residual (calibration_id, condition_id, metric, "
                       "measured, computed, weight, relative_error) "
                       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
    [S_CAL_SENSITIVITY] = "INSERT INTO calibration_sensitivity (calibration_id, condition_id, "
                          "metric, parameter, derivative, elasticity) "
                          "VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
    [S_BENCH_INSERT] = "INSERT INTO bench (name, driver, content_hash, parameters) "
                       "VALUES (?1, ?4, ?2, ?3) ON CONFLICT (content_hash) DO NOTHING",
    [S_BENCH_ID] = "SELECT bench_id FROM bench WHERE content_hash = ?1",
    [S_BENCH_TEST_INSERT] = "INSERT INTO bench_test (campaign_id, bench_id, gear_id, "
                            "condition_id, label, plan_key, started_at) "
                            "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
    [S_BENCH_TEST_END] = "UPDATE bench_test SET status = ?2, message = ?3, run_id = ?4, "
                         "ended_at = ?5 WHERE test_id = ?1",
    [S_BENCH_TEST_DONE] = "SELECT status FROM bench_test WHERE campaign_id = ?1 AND "
                          "plan_key = ?2 AND status IN ('passed', 'failed') "
                          "ORDER BY test_id DESC LIMIT 1",
    [S_BENCH_STEP_INSERT] = "INSERT INTO bench_step (test_id, position, name, attempt, status, "
                            "message, value, limit_value, unit, run_id, ended_at) "
                            "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
    [S_BENCH_LOG_INSERT] = "INSERT INTO bench_log (test_id, seq, step_id, bench_time, kind, "
                           "operation, value, unit, status, message) "
                           "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
    [S_BENCH_LOG_SEQ] = "SELECT coalesce(max(seq), 0) FROM bench_log WHERE test_id = ?1",
    [S_BEGIN] = "BEGIN IMMEDIATE",
    [S_COMMIT] = "COMMIT",
    [S_ROLLBACK] = "ROLLBACK",
    [S_SAVEPOINT] = "SAVEPOINT one",
    [S_RELEASE] = "RELEASE one",
    [S_ROLLBACK_TO] = "ROLLBACK TO one",
    [S_GEAR_INSERT] = "INSERT INTO gear (name, content_hash, parameters, origin) "
                      "VALUES (?1, ?2, ?3, ?4) ON CONFLICT (content_hash) DO NOTHING",
    [S_GEAR_ID] = "SELECT gear_id FROM gear WHERE content_hash = ?1",
    [S_RIG_INSERT] = "INSERT INTO rig (name, content_hash, parameters, origin) "
                     "VALUES (?1, ?2, ?3, ?4) ON CONFLICT (content_hash) DO NOTHING",
    [S_RIG_ID] = "SELECT rig_id FROM rig WHERE content_hash = ?1",
    [S_CONDITION_INSERT] = "INSERT INTO condition (sink_speed, lift_ratio, release_height, "
                           "drop_mass, attitude, horizontal_speed) "
                           "VALUES (?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT DO NOTHING",
    [S_CONDITION_ID] = "SELECT condition_id FROM condition WHERE sink_speed = ?1 AND "
                       "lift_ratio = ?2 AND release_height = ?3 AND drop_mass = ?4 AND "
                       "attitude = ?5 AND horizontal_speed = ?6",
    [S_SOURCE_ID] = "SELECT source_id FROM source WHERE name = ?1",
    [S_SOURCE_INSERT] = "INSERT INTO source (name, kind, label) VALUES (?1, ?2, ?3) "
                        "ON CONFLICT (name) DO NOTHING",
    [S_RUN_INSERT] = "INSERT INTO run (campaign_id, gear_id, condition_id, source_id, label, "
                     "status, message, started_at, wall_time, rtol, steps, rhs_evals, "
                     "jac_evals, root_evals, restarts, error_test_fails, nonlin_fails, "
                     "plan_key, tag, rig_id) "
                     "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, "
                     "?15, ?16, ?17, ?18, ?19, ?20)",
    [S_HISTORY_INSERT] = "INSERT INTO history (run_id, samples, rate, channels, data, encoding) "
                         "VALUES (?1, ?2, ?3, ?4, ?5, 'q24')",
    [S_HISTORY_GET] = "SELECT samples, channels, data, encoding FROM history WHERE run_id = ?1",
    [S_CAMPAIGN_INSERT] = "INSERT INTO campaign (name, script, script_sha256, started_at, "
                          "status, droptest_version, host, parameters) "
                          "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
    [S_CAMPAIGN_LATEST] = "SELECT campaign_id FROM campaign WHERE name = ?1 "
                          "ORDER BY started_at DESC, campaign_id DESC LIMIT 1",
    [S_CAMPAIGN_END] = "UPDATE campaign SET ended_at = ?2, status = ?3, message = ?4 "
                       "WHERE campaign_id = ?1",
    [S_COMPARE] = "INSERT INTO comparison (reference_run_id, candidate_run_id, metric, "
                  "reference_value, candidate_value, relative_error) "
                  "SELECT r.run_id, c.run_id, r.name, r.value, c.value, "
                  "abs(c.value - r.value) / nullif(abs(r.value), 0) "
                  "FROM metric r JOIN metric c ON c.name = r.name "
                  "WHERE r.run_id = ?1 AND c.run_id = ?2 "
                  "ON CONFLICT (reference_run_id, candidate_run_id, metric) DO UPDATE SET "
                  "reference_value = excluded.reference_value, "
                  "candidate_value = excluded.candidate_value, "
                  "relative_error = excluded.relative_error",
    [S_CAMPAIGN_RESUMABLE] = "SELECT campaign_id, parameters FROM campaign WHERE name = ?1 "
                             "AND script_sha256 = ?2 AND status <> 'completed' "
                             "ORDER BY started_at DESC, campaign_id DESC",
    [S_CAMPAIGN_REOPEN] = "UPDATE campaign SET status = 'running', ended_at = NULL, "
                          "message = NULL WHERE campaign_id = ?1",
    [S_RUN_DONE] = "SELECT run_id FROM run WHERE campaign_id = ?1 AND plan_key = ?2",
    [S_RUN_METRIC] = "SELECT value FROM metric WHERE run_id = ?1 AND name = ?2",
    [S_RUN_FAILED] = "SELECT status = 'failed' FROM run WHERE run_id = ?1",
    [S_CRITERION_INSERT] = "INSERT INTO criterion (campaign_id, name, quantity, operator, "
                           "limit_value, unit) VALUES (?1, ?2, ?3, ?4, ?5, ?6) "
                           "ON CONFLICT (campaign_id, name) DO NOTHING",
    [S_CRITERION_ID] = "SELECT criterion_id FROM criterion WHERE campaign_id = ?1 AND name = ?2",
    [S_VERDICT] = "INSERT INTO verdict (criterion_id, run_id, value, passed) "
                  "VALUES (?1, ?2, ?3, ?4) ON CONFLICT (criterion_id, run_id) DO UPDATE SET "
                  "value = excluded.value, passed = excluded.passed",
    /* The latest successful run of each source and gear at each condition of the campaign,
     * straight from the tables, paired as table34_error pairs them (migration 013): the
     * reference's run of the candidate's gear where it has one, else each of its runs. */
    [S_COMPARE_CAMPAIGN] =
        "INSERT INTO comparison (reference_run_id, candidate_run_id, metric, reference_value, "
        "candidate_value, relative_error) "
        "SELECT ref.run_id, cand.run_id, mr.name, mr.value, mc.value, "
        "abs(mc.value - mr.value) / nullif(abs(mr.value), 0) "
        "FROM run ref JOIN source rs ON rs.source_id = ref.source_id "
        "JOIN run cand ON cand.campaign_id = ref.campaign_id "
        "AND cand.condition_id = ref.condition_id AND cand.source_id <> ref.source_id "
        "JOIN source cs ON cs.source_id = cand.source_id "
        "JOIN metric mr ON mr.run_id = ref.run_id "
        "JOIN metric mc ON mc.run_id = cand.run_id AND mc.name = mr.name "
        "WHERE ref.campaign_id = ?1 AND rs.name = ?2 AND (?3 IS NULL OR cs.name = ?3) "
        "AND ref.status = 'ok' AND cand.status = 'ok' "
        "AND ref.run_id = (SELECT max(run_id) FROM run WHERE campaign_id = ref.campaign_id "
        "AND condition_id = ref.condition_id AND source_id = ref.source_id "
        "AND gear_id = ref.gear_id AND status = 'ok') "
        "AND cand.run_id = (SELECT max(run_id) FROM run WHERE campaign_id = cand.campaign_id "
        "AND condition_id = cand.condition_id AND source_id = cand.source_id "
        "AND gear_id = cand.gear_id AND status = 'ok') "
        "AND (cand.gear_id = ref.gear_id OR NOT EXISTS (SELECT 1 FROM run r3 "
        "WHERE r3.campaign_id = ref.campaign_id AND r3.condition_id = ref.condition_id "
        "AND r3.source_id = ref.source_id AND r3.gear_id = cand.gear_id AND r3.status = 'ok')) "
        "ON CONFLICT (reference_run_id, candidate_run_id, metric) DO UPDATE SET "
        "reference_value = excluded.reference_value, candidate_value = excluded.candidate_value, "
        "relative_error = excluded.relative_error",
};

/* The most user metrics one INSERT writes (a campaign has at most 64: lua/droptest). */
#define USER_ROWS 64

struct store {
    sqlite3 *db;
    sqlite3_stmt *st[S_COUNT];
    /* the JSON naming channels 0 to nch - 1 of drop_channels, as history.channels holds it,
     * made when a history of nch channels is first stored */
    char *channels[DROP_NCHANNELS + 1];
    struct histcodec_buf blob; /* the history being written, kept from run to run */
    int busy_ms;
    char denied[160]; /* what the query authorizer last refused, for store_query_prepare */
    char path[1024];
    int guarded;     /* its files are recorded as outputs may not replace them */
    char real[1100]; /* the file's name as SQLite opened it (links resolved), also guarded */
    /* a run's user metrics, k = 1..USER_ROWS a statement, prepared when first needed: their
     * names into metric_kind, their rows into user_metric */
    sqlite3_stmt *user_kinds[USER_ROWS + 1], *user_rows[USER_ROWS + 1];
    unsigned long long statements; /* started on the connection: store_statement_count */
    /* store_group_begin: each change a savepoint of one transaction, committed after
     * group_runs changes or group_seconds, whichever comes first; 0 when not grouping */
    int group_runs, group_done;
    double group_seconds, group_t0;
    int group_open; /* the group's transaction is open */
};

const char *store_migration_sql(int version)
{
    return version >= 1 && version <= STORE_SCHEMA_VERSION ? migrations[version - 1] : NULL;
}

sqlite3 *store_db(struct store *s)
{
    return s->db;
}

const char *store_path(const struct store *s)
{
    return s->path;
}

/* SQLite's statement trace: each statement counted as it starts; a trigger's program (its
 * text a "-- TRIGGER" comment) belongs to the statement that fired it. */
static int count_statement(unsigned mask, void *user, void *stmt, void *text)
{
    struct store *s = user;
    (void)mask;
    (void)stmt;
    if (strncmp(text, "--", 2) != 0) s->statements++;
    return 0;
}

unsigned long long store_statement_count(const struct store *s)
{
    return s->statements;
}

/* ---- the sql verb's statements: reads only ----------------------------------------------- */

/* Pragmas that only read: those that take a table or an index name (or a count) as their
 * argument, and those that report a setting when given none (with one they would set it). */
static const char *const pragma_query[] = {
    "table_info",      "table_xinfo", "table_list",       "index_list",
    "index_info",      "index_xinfo", "foreign_key_list", "foreign_key_check",
    "integrity_check", "quick_check", "collation_list",   "function_list",
    "module_list",     "pragma_list", "compile_options",  "database_list"};
static const char *const pragma_setting[] = {"user_version",   "application_id", "schema_version",
                                             "data_version",   "page_count",     "page_size",
                                             "freelist_count", "encoding",       "foreign_keys"};
/* Functions a query may not call though the statement only reads: loading code, or reaching
 * into SQLite's internals. */
static const char *const function_denied[] = {"load_extension", "fts3_tokenizer"};

static int in_list(const char *name, const char *const *list, size_t n)
{
    for (size_t i = 0; name && i < n; i++)
        if (sqlite3_stricmp(name, list[i]) == 0) return 1;
    return 0;
}

#define COUNT(a) (sizeof(a) / sizeof(a)[0])

/* The authorizer of the sql verb's statements: SELECT, reading tables and views, recursive
 * common table expressions, functions but the denied ones, and the pragmas that only read.
 * Everything else (ATTACH, transactions, temporary objects, any write) is denied and named in
 * s->denied. */
static int query_authorizer(void *data, int action, const char *a, const char *b,
                            const char *dbname, const char *trigger)
{
    struct store *s = data;
    (void)dbname;
    (void)trigger;
    switch (action) {
    case SQLITE_READ:
        /* a table-valued pragma (pragma_journal_mode) runs its PRAGMA only when the statement
         * steps, where a refusal would come after earlier statements printed: refused here,
         * at prepare, unless it only reads */
        if (a && sqlite3_strnicmp(a, "pragma_", 7) == 0 &&
            !in_list(a + 7, pragma_query, COUNT(pragma_query)) &&
            !in_list(a + 7, pragma_setting, COUNT(pragma_setting))) {
            snprintf(s->denied, sizeof s->denied, "PRAGMA %s (as the table %s)", a + 7, a);
            return SQLITE_DENY;
        }
        return SQLITE_OK;
    case SQLITE_SELECT:
    case SQLITE_RECURSIVE: return SQLITE_OK;
    case SQLITE_FUNCTION:
        if (!in_list(b, function_denied, COUNT(function_denied))) return SQLITE_OK;
        snprintf(s->denied, sizeof s->denied, "the function %s()", b);
        return SQLITE_DENY;
    case SQLITE_PRAGMA:
        if (in_list(a, pragma_query, COUNT(pragma_query)) ||
            (!b && in_list(a, pragma_setting, COUNT(pragma_setting))))
            return SQLITE_OK;
        snprintf(s->denied, sizeof s->denied, "PRAGMA %s%s%s", a ? a : "", b ? " = " : "",
                 b ? b : "");
        return SQLITE_DENY;
    case SQLITE_ATTACH: snprintf(s->denied, sizeof s->denied, "ATTACH"); return SQLITE_DENY;
    case SQLITE_DETACH: snprintf(s->denied, sizeof s->denied, "DETACH"); return SQLITE_DENY;
    case SQLITE_TRANSACTION:
    case SQLITE_SAVEPOINT:
        snprintf(s->denied, sizeof s->denied, "transaction control (%s)", a ? a : "");
        return SQLITE_DENY;
    case SQLITE_UPDATE:
        /* SQLite declares an eponymous virtual table (json_each, pragma_table_info) in the
         * in-memory schema at its first use, through this code; a statement that really
         * updates sqlite_master is refused by the sqlite3_stmt_readonly check after prepare,
         * and by defensive mode */
        if (a && sqlite3_stricmp(a, "sqlite_master") == 0 && dbname && strcmp(dbname, "main") == 0)
            return SQLITE_OK;
        /* fall through */
    case SQLITE_INSERT:
    case SQLITE_DELETE:
        if (a && sqlite3_strnicmp(a, "sqlite_", 7) != 0) {
            snprintf(s->denied, sizeof s->denied, "writing to the table %s", a);
            return SQLITE_DENY;
        }
        /* fall through */
    default:
        snprintf(s->denied, sizeof s->denied, "%s",
                 dbname && strcmp(dbname, "temp") == 0 ? "a temporary table, view, index or trigger"
                                                       : "a statement that changes the schema");
        return SQLITE_DENY;
    }
}

const char *store_query_refused(const struct store *s)
{
    return s->denied;
}

int store_query_prepare(struct store *s, const char *sql, sqlite3_stmt **st, const char **tail,
                        char *err, size_t errlen)
{
    *st = NULL;
    *tail = sql;
    if (!sql) return 0;
    s->denied[0] = '\0';
    sqlite3_set_authorizer(s->db, query_authorizer, s);
    if (sqlite3_prepare_v2(s->db, sql, -1, st, tail) != SQLITE_OK) {
        if (s->denied[0])
            snprintf(err, errlen, "refused: %s; droptest sql only reads the store", s->denied);
        else
            snprintf(err, errlen, "SQL error: %s", sqlite3_errmsg(s->db));
        sqlite3_finalize(*st);
        *st = NULL;
        return -1;
    }
    if (*st && !sqlite3_stmt_readonly(*st)) {
        const char *text = sqlite3_sql(*st);
        int n = (int)strcspn(text, "\n");
        snprintf(err, errlen,
                 "refused: the statement %.*s%s would write; droptest sql only reads the store",
                 n > 60 ? 60 : n, text, n > 60 || text[n] ? "..." : "");
        sqlite3_finalize(*st);
        *st = NULL;
        return -1;
    }
    return 0;
}

/* Whether the -wal or -shm file beside path exists and is not writable by this process: a
 * writer then cannot write. Its name goes to side. */
static int side_file_unwritable(const char *path, char *side, size_t n)
{
    static const char *const suffix[] = {"-wal", "-shm"};
    for (int i = 0; i < 2; i++) {
        snprintf(side, n, "%s%s", path, suffix[i]);
        if (access(side, F_OK) == 0 && access(side, W_OK) != 0) return 1;
    }
    return 0;
}

/* "FILE: what: SQLite's reason", with the faults users meet most said plainly. */
static int db_fail(struct store *s, const char *what, char *err, size_t errlen)
{
    char side[1100];
    int code = sqlite3_extended_errcode(s->db) & 0xff;
    const char *msg = sqlite3_errmsg(s->db);
    if (code == SQLITE_BUSY || code == SQLITE_LOCKED)
        snprintf(err, errlen, "%s: %s: the database is locked by another writer (waited %d ms)",
                 s->path, what, s->busy_ms);
    else if (code == SQLITE_FULL)
        snprintf(err, errlen, "%s: %s: the disk or the database is full (%s)", s->path, what, msg);
    else if (code == SQLITE_NOTADB)
        snprintf(err, errlen, "%s: not a droptest database (%s)", s->path, msg);
    else if (code == SQLITE_READONLY && side_file_unwritable(s->path, side, sizeof side))
        snprintf(err, errlen,
                 "%s: %s: %s: %s is not writable for you (left by another user, a reader "
                 "too); its owner can fold it into the store by any droptest verb that writes, "
                 "or remove it when it is empty and nobody has the store open",
                 s->path, what, msg, side);
    else
        snprintf(err, errlen, "%s: %s: %s", s->path, what, msg);
    return -1;
}

/* One statement run to completion, for pragmas and migrations. */
static int exec(struct store *s, const char *sql, const char *what, char *err, size_t errlen)
{
    if (sqlite3_exec(s->db, sql, NULL, NULL, NULL) != SQLITE_OK)
        return db_fail(s, what, err, errlen);
    return 0;
}

/* An integer pragma's value. */
static int pragma_int(struct store *s, const char *pragma, long long *out, char *err, size_t errlen)
{
    sqlite3_stmt *st = NULL;
    char sql[128];
    snprintf(sql, sizeof sql, "PRAGMA %s", pragma);
    if (sqlite3_prepare_v2(s->db, sql, -1, &st, NULL) != SQLITE_OK ||
        sqlite3_step(st) != SQLITE_ROW) {
        sqlite3_finalize(st);
        return db_fail(s, pragma, err, errlen);
    }
    *out = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return 0;
}

/* Reads the file's identity before anything writes to it: an SQLite file of another program
 * or of a newer droptest is refused untouched. *version receives the schema version. */
static int check_file(struct store *s, long long *version, char *err, size_t errlen)
{
    long long app, objects;
    if (pragma_int(s, "application_id", &app, err, errlen) ||
        pragma_int(s, "user_version", version, err, errlen))
        return -1;
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(s->db, "SELECT count(*) FROM sqlite_schema", -1, &st, NULL) !=
            SQLITE_OK ||
        sqlite3_step(st) != SQLITE_ROW) {
        sqlite3_finalize(st);
        return db_fail(s, "reading the schema", err, errlen);
    }
    objects = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);

    int fresh = app == 0 && *version == 0 && objects == 0;
    if (!fresh && app != STORE_APPLICATION_ID) {
        snprintf(err, errlen,
                 "%s: not a droptest database (an SQLite file of another program: "
                 "application_id %lld, user_version %lld); refusing to touch it",
                 s->path, app, *version);
        return -1;
    }
    if (*version > STORE_SCHEMA_VERSION) {
        snprintf(err, errlen,
                 "%s: schema version %lld is newer than this droptest's %d; refusing to touch "
                 "it (use a newer droptest)",
                 s->path, *version, STORE_SCHEMA_VERSION);
        return -1;
    }
    return 0;
}

/* droptest_migration_refuses(why): a migration's refusal of what it cannot keep (migration
 * 014: a built-in metric in another unit), why its error, which stops it. */
static void migration_refuses(sqlite3_context *ctx, int argc, sqlite3_value **argv)
{
    (void)argc;
    const char *why = (const char *)sqlite3_value_text(argv[0]);
    sqlite3_result_error(ctx, why ? why : "the migration refuses this store", -1);
}

static int migrate(struct store *s, enum store_mode mode, long long version, char *err,
                   size_t errlen)
{
    if (version == STORE_SCHEMA_VERSION) return 0;
    if (mode == STORE_READ_ONLY) {
        snprintf(err, errlen,
                 "%s: schema version %lld must be migrated to %d; open it once for writing "
                 "(droptest simulate --db or droptest run)",
                 s->path, version, STORE_SCHEMA_VERSION);
        return -1;
    }
    /* All migrations in one transaction; the version is read again inside it, in case
     * another process migrated the file meanwhile. */
    if (sqlite3_create_function(s->db, "droptest_migration_refuses", 1, SQLITE_UTF8, NULL,
                                migration_refuses, NULL, NULL) != SQLITE_OK) {
        db_fail(s, "starting the migration", err, errlen);
        return -1;
    }
    if (exec(s, "BEGIN IMMEDIATE", "starting the migration", err, errlen)) return -1;
    if (pragma_int(s, "user_version", &version, err, errlen)) goto fail;
    for (long long v = version; v < STORE_SCHEMA_VERSION; v++) {
        char what[64];
        snprintf(what, sizeof what, "migrating to schema version %lld", v + 1);
        if (exec(s, migrations[v], what, err, errlen)) goto fail;
    }
    char sql[128];
    snprintf(sql, sizeof sql, "PRAGMA application_id = %d; PRAGMA user_version = %d",
             STORE_APPLICATION_ID, STORE_SCHEMA_VERSION);
    if (exec(s, sql, "setting the schema version", err, errlen) ||
        exec(s, "COMMIT", "committing the migration", err, errlen))
        goto fail;
    return 0;
fail:
    sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
    return -1;
}

/* Opens s->db on path: read-only, or read-write and created when absent. immutable (read-only
 * only) reads the file as it is on disk, without locks nor -wal and -shm files. */
static int connect(struct store *s, const char *path, enum store_mode mode, int immutable,
                   char *err, size_t errlen)
{
    int flags =
        mode == STORE_READ_ONLY ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
    char *uri = NULL;
    if (immutable) {
        /* file:PATH?immutable=1, every byte of the path but the unreserved ones escaped */
        size_t n = strlen(path);
        uri = malloc(3 * n + 32);
        if (!uri) {
            snprintf(err, errlen, "%s: out of memory", path);
            return -1;
        }
        char *p = uri + sprintf(uri, "file:");
        for (const unsigned char *c = (const unsigned char *)path; *c; c++)
            if ((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
                strchr("/-._~", *c))
                *p++ = (char)*c;
            else
                p += sprintf(p, "%%%02X", *c);
        strcpy(p, "?immutable=1");
        flags |= SQLITE_OPEN_URI;
    }
    int rc = sqlite3_open_v2(uri ? uri : path, &s->db, flags, NULL);
    free(uri);
    if (rc != SQLITE_OK) {
        snprintf(err, errlen, "%s: cannot open: %s", path,
                 s->db ? sqlite3_errmsg(s->db) : "out of memory");
        return -1;
    }
    sqlite3_extended_result_codes(s->db, 1);
    sqlite3_busy_timeout(s->db, s->busy_ms);
    sqlite3_trace_v2(s->db, SQLITE_TRACE_STMT, count_statement, s);
    /* no extension is ever loaded, and SQL cannot corrupt the schema (writable_schema and the
     * like are refused), whatever a statement asks */
    sqlite3_db_config(s->db, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, 0, (int *)NULL);
    sqlite3_db_config(s->db, SQLITE_DBCONFIG_DEFENSIVE, 1, (int *)NULL);
    return 0;
}

/* The store's file and the files SQLite keeps beside it, recorded as outputs may not replace
 * them (on), or forgotten (off). */
static void protect(const char *path, int on)
{
    static const char *const side[][2] = {
        {"", "the results store"},
        {"-wal", "the results store's write-ahead log"},
        {"-shm", "the results store's shared-memory index"},
        {"-journal", "the results store's journal"},
    };
    for (size_t i = 0; i < sizeof side / sizeof side[0]; i++) {
        char name[1100];
        snprintf(name, sizeof name, "%s%s", path, side[i][0]);
        if (on)
            outfile_protect(name, side[i][1]);
        else
            outfile_forget(name);
    }
}

char *store_metric_sql(const char *sql)
{
    size_t cap = strlen(sql) + 1;
    for (const char *at = strchr(sql, '@'); at; at = strchr(at + 1, '@'))
        cap += (size_t)METRIC_COUNT * 48;
    char *out = malloc(cap), *w = out;
    if (!out) return NULL;
    for (const char *p = sql; *p;) {
        const char *end = *p == '@' ? strchr(p + 1, '@') : NULL;
        if (!end) {
            *w++ = *p++;
            continue;
        }
        int params = end - p == 2 && p[1] == '?';
        int plen = params ? 0 : (int)(end - p - 1); /* "X." before each column */
        for (int m = 0; m < METRIC_COUNT; m++) {
            const char *sep = m ? ", " : "";
            w += params ? sprintf(w, "%s?%d", sep, m + 2)
                        : sprintf(w, "%s%.*s%s", sep, plen, p + 1, metric_info[m].key);
        }
        p = end + 1;
    }
    *w = '\0';
    return out;
}

int store_open(struct store **out, const char *path, enum store_mode mode, int busy_ms, char *err,
               size_t errlen)
{
    *out = NULL;
    /* a name that begins with "file:" is a URI to SQLite (Debian's is built so): it would open
     * another file than every check here looks at. Read as the file of that name, in this
     * folder. */
    char literal[1024];
    if (strncmp(path, "file:", 5) == 0) {
        if ((size_t)snprintf(literal, sizeof literal, "./%s", path) >= sizeof literal) {
            snprintf(err, errlen, "%.60s...: a store's name of at most 1021 characters", path);
            return -1;
        }
        path = literal;
    }
    struct store *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    snprintf(s->path, sizeof s->path, "%s", path);
    s->busy_ms = busy_ms;
    /* a FIFO or a device would make SQLite wait for ever or read garbage */
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        snprintf(err, errlen, "%s: not a regular file: a results store is a SQLite file", path);
        goto fail;
    }
    long long version;
    if (connect(s, path, mode, 0, err, errlen)) goto fail;
    if (check_file(s, &version, err, errlen)) {
        /* A WAL file in a folder the reader may not write: SQLite cannot make the -shm file
         * it reads through. Without commits in a -wal file the file alone is the whole
         * store, read as immutable; with them there is no way to read them. */
        int code = sqlite3_extended_errcode(s->db);
        if (mode != STORE_READ_ONLY ||
            (code != SQLITE_READONLY_DIRECTORY && (code & 0xff) != SQLITE_CANTOPEN))
            goto fail;
        char wal[1040];
        snprintf(wal, sizeof wal, "%s-wal", path);
        if (stat(wal, &st) == 0 && st.st_size > 0) {
            snprintf(err, errlen,
                     "%s: cannot read it from a folder you may not write: its write-ahead log "
                     "%s holds commits not yet in the file, which SQLite reads only through a "
                     "%s-shm file beside it; let the store's owner run any droptest verb that "
                     "writes to it (that folds the log into the file), or copy the store with "
                     "its -wal file to a folder you may write",
                     path, wal, path);
            goto fail;
        }
        sqlite3_close(s->db);
        s->db = NULL;
        if (connect(s, path, mode, 1, err, errlen) || check_file(s, &version, err, errlen))
            goto fail;
    }
    if (mode == STORE_READ_WRITE) {
        /* WAL: readers work while runs are written, and a killed writer loses only its open
         * transaction. */
        sqlite3_stmt *st = NULL;
        if (sqlite3_prepare_v2(s->db, "PRAGMA journal_mode = WAL", -1, &st, NULL) != SQLITE_OK ||
            sqlite3_step(st) != SQLITE_ROW) {
            sqlite3_finalize(st);
            db_fail(s, "setting WAL mode", err, errlen);
            goto fail;
        }
        sqlite3_finalize(st);
        /* a run is a savepoint inside its group's transaction (store_group_begin): the pages
         * it changes are copied to a sub-journal, in a temporary file once past 64 KiB (22
         * writes a metrics-only run); kept in memory, they cost no system call */
        if (exec(s, "PRAGMA temp_store = MEMORY", "setting up", err, errlen)) goto fail;
    }
    /* synchronous = NORMAL, SQLite's advice for WAL: a commit survives the process being
     * killed; only an operating-system crash may lose the last commits, never the file. */
    if (exec(s, "PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL", "setting up", err,
             errlen) ||
        migrate(s, mode, version, err, errlen))
        goto fail;
    for (int i = 0; i < S_COUNT; i++) {
        char *sql = store_metric_sql(stmt_sql[i]);
        int rc =
            sql ? sqlite3_prepare_v3(s->db, sql, -1, SQLITE_PREPARE_PERSISTENT, &s->st[i], NULL)
                : SQLITE_NOMEM;
        free(sql);
        if (rc != SQLITE_OK) {
            db_fail(s, "preparing a statement", err, errlen);
            goto fail;
        }
    }
    protect(s->path, 1);
    /* and as SQLite named it: through a link, its -wal and -shm lie beside the link's target */
    const char *real = sqlite3_db_filename(s->db, "main");
    if (real && *real && strcmp(real, s->path) != 0) {
        snprintf(s->real, sizeof s->real, "%s", real);
        protect(s->real, 1);
    }
    s->guarded = 1;
    *out = s;
    return 0;
fail:
    store_close(s);
    return -1;
}

void store_close(struct store *s)
{
    if (!s) return;
    char err[256];
    if (store_group_end(s, err, sizeof err)) fprintf(stderr, "droptest: %s\n", err);
    if (s->guarded) protect(s->path, 0);
    if (s->guarded && s->real[0]) protect(s->real, 0);
    for (int i = 0; i < S_COUNT; i++)
        sqlite3_finalize(s->st[i]);
    for (int i = 0; i <= USER_ROWS; i++) {
        sqlite3_finalize(s->user_kinds[i]);
        sqlite3_finalize(s->user_rows[i]);
    }
    sqlite3_close(s->db);
    for (int i = 0; i <= DROP_NCHANNELS; i++)
        cJSON_free(s->channels[i]);
    free(s->blob.data);
    free(s);
}

/* ---- small helpers: each query is bind, step, read, reset ------------------------------- */

/* Steps st, which returns no row, and resets it. 0, or -1 with err. */
static int run_done(struct store *s, sqlite3_stmt *st, const char *what, char *err, size_t errlen)
{
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (rc != SQLITE_DONE) return db_fail(s, what, err, errlen);
    return 0;
}

static int step_done(struct store *s, enum stmt i, const char *what, char *err, size_t errlen)
{
    return run_done(s, s->st[i], what, err, errlen);
}

/* Steps a one-row, one-column query; *id gets the value. Returns 1 found, 0 none, -1 error. */
static int step_id(struct store *s, enum stmt i, int64_t *id, const char *what, char *err,
                   size_t errlen)
{
    int rc = sqlite3_step(s->st[i]);
    if (rc == SQLITE_ROW) *id = sqlite3_column_int64(s->st[i], 0);
    sqlite3_reset(s->st[i]);
    sqlite3_clear_bindings(s->st[i]);
    if (rc == SQLITE_ROW) return 1;
    if (rc == SQLITE_DONE) return 0;
    return db_fail(s, what, err, errlen);
}

static void bind_text(sqlite3_stmt *st, int i, const char *v)
{
    if (v)
        sqlite3_bind_text(st, i, v, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

static void bind_real(sqlite3_stmt *st, int i, double v)
{
    if (isfinite(v))
        sqlite3_bind_double(st, i, v);
    else
        sqlite3_bind_null(st, i);
}

static void now_iso(char out[32])
{
    time_t t = time(NULL);
    struct tm tm;
    gmtime_r(&t, &tm);
    strftime(out, 32, "%Y-%m-%dT%H:%M:%SZ", &tm);
}

void store_sha256(const void *data, size_t len, char hex[65])
{
    struct sha256_ctx ctx;
    uint8_t digest[SHA256_DIGEST_SIZE];
    sha256_init(&ctx);
    sha256_update(&ctx, len, data);
    sha256_digest(&ctx, sizeof digest, digest);
    for (int i = 0; i < SHA256_DIGEST_SIZE; i++)
        snprintf(hex + 2 * i, 3, "%02x", digest[i]);
}

static double monotonic(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A change's transaction: its own, or a savepoint of the group's (store_group_begin). */
static int begin(struct store *s, char *err, size_t errlen)
{
    if (!s->group_runs) return step_done(s, S_BEGIN, "starting a transaction", err, errlen);
    if (!s->group_open) {
        if (step_done(s, S_BEGIN, "starting a transaction", err, errlen)) return -1;
        s->group_open = 1;
        s->group_done = 0;
        s->group_t0 = monotonic();
    }
    return step_done(s, S_SAVEPOINT, "starting a transaction", err, errlen);
}

/* Commits the group's transaction (nothing when none is open); on failure it is rolled back:
 * the changes since the last commit are lost, never half stored. */
static int commit_group(struct store *s, char *err, size_t errlen)
{
    if (!s->group_open) return 0;
    s->group_open = 0;
    if (step_done(s, S_COMMIT, "committing", err, errlen) == 0) return 0;
    if (!sqlite3_get_autocommit(s->db)) {
        sqlite3_step(s->st[S_ROLLBACK]);
        sqlite3_reset(s->st[S_ROLLBACK]);
    }
    return -1;
}

static int commit(struct store *s, char *err, size_t errlen)
{
    if (!s->group_open) return step_done(s, S_COMMIT, "committing", err, errlen);
    if (step_done(s, S_RELEASE, "committing", err, errlen)) return -1;
    if (++s->group_done >= s->group_runs || monotonic() - s->group_t0 >= s->group_seconds)
        return commit_group(s, err, errlen);
    return 0;
}

static void rollback(struct store *s)
{
    if (s->group_open && sqlite3_get_autocommit(s->db)) {
        /* SQLite rolled the whole transaction back itself (a full disk, an I/O error: its
         * "automatic rollback"): the group's runs since its last commit went with it */
        s->group_open = 0;
    } else if (s->group_open) { /* the change alone: the group's earlier ones stay */
        sqlite3_step(s->st[S_ROLLBACK_TO]);
        sqlite3_reset(s->st[S_ROLLBACK_TO]);
        sqlite3_step(s->st[S_RELEASE]);
        sqlite3_reset(s->st[S_RELEASE]);
    } else if (!sqlite3_get_autocommit(s->db)) {
        sqlite3_step(s->st[S_ROLLBACK]);
        sqlite3_reset(s->st[S_ROLLBACK]);
    }
}

void store_group_begin(struct store *s, int runs, double seconds)
{
    s->group_runs = runs > 0 ? runs : 0;
    s->group_seconds = seconds;
}

int store_group_end(struct store *s, char *err, size_t errlen)
{
    s->group_runs = 0;
    return commit_group(s, err, errlen);
}

/* ---- campaigns and sources --------------------------------------------------------------- */

static int insert_campaign(struct store *s, const char *name, const char *script,
                           const char *parameters, const char *status, int64_t *id, char *err,
                           size_t errlen)
{
    char when[32], host[256] = "unknown", hash[65];
    now_iso(when);
    if (gethostname(host, sizeof host) != 0) snprintf(host, sizeof host, "unknown");
    host[sizeof host - 1] = '\0';
    sqlite3_stmt *st = s->st[S_CAMPAIGN_INSERT];
    bind_text(st, 1, name);
    bind_text(st, 2, script);
    if (script) {
        store_sha256(script, strlen(script), hash);
        bind_text(st, 3, hash);
    }
    bind_text(st, 4, when);
    bind_text(st, 5, status);
    bind_text(st, 6, DROPTEST_VERSION);
    bind_text(st, 7, host);
    bind_text(st, 8, parameters);
    if (step_done(s, S_CAMPAIGN_INSERT, "recording the campaign", err, errlen)) return -1;
    *id = sqlite3_last_insert_rowid(s->db);
    return 0;
}

int store_campaign_begin(struct store *s, const char *name, const char *script,
                         const char *parameters, int64_t *id, char *err, size_t errlen)
{
    return insert_campaign(s, name, script, parameters, "running", id, err, errlen);
}

/* Whether the stored parameters (a JSON object of strings, or NULL: a row made for a failure
 * before anything ran) are those given: 1; or 0 with the first difference in why. */
static int same_parameters(const char *stored, const char *given, char *why, size_t whylen)
{
    if (!stored) return 1;
    cJSON *a = cJSON_Parse(stored), *b = cJSON_Parse(given ? given : "{}");
    int same = 1;
    const cJSON *p;
    cJSON_ArrayForEach(p, a)
    {
        const cJSON *q = cJSON_GetObjectItemCaseSensitive(b, p->string);
        if (!q || !cJSON_IsString(p) || !cJSON_IsString(q) ||
            strcmp(p->valuestring, q->valuestring) != 0) {
            /* a key of its own is an option (--history), the others --param values */
            snprintf(why, whylen, p->string[0] == '-' ? "with %s %s" : "with --param %s=%s",
                     p->string, cJSON_IsString(p) ? p->valuestring : "?");
            same = 0;
            break;
        }
    }
    cJSON_ArrayForEach(p, b)
    {
        if (same && !cJSON_GetObjectItemCaseSensitive(a, p->string)) {
            snprintf(why, whylen, p->string[0] == '-' ? "without %s" : "without --param %s",
                     p->string);
            same = 0;
            break;
        }
    }
    if (same && (!a || !b)) {
        snprintf(why, whylen, "with parameters that do not read as JSON (%.60s)", stored);
        same = 0;
    }
    cJSON_Delete(a);
    cJSON_Delete(b);
    return same;
}

int store_campaign_resumable(struct store *s, const char *name, const char *script,
                             const char *parameters, int64_t *id, char *err, size_t errlen)
{
    char hash[65], why[600] = "", later[600];
    store_sha256(script, strlen(script), hash);
    sqlite3_stmt *st = s->st[S_CAMPAIGN_RESUMABLE];
    bind_text(st, 1, name);
    bind_text(st, 2, hash);
    int rc, found = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *stored = (const char *)sqlite3_column_text(st, 1);
        if (same_parameters(stored, parameters, found ? later : why, sizeof why)) {
            *id = sqlite3_column_int64(st, 0);
            found = 1;
            break;
        }
        found = 2; /* the latest one's difference is in why */
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return db_fail(s, "finding the campaign to resume", err, errlen);
    if (found == 2) {
        snprintf(err, errlen, "the campaign '%s' was run %s", name, why);
        return 2;
    }
    if (!found) return 0;
    sqlite3_bind_int64(s->st[S_CAMPAIGN_REOPEN], 1, *id);
    return step_done(s, S_CAMPAIGN_REOPEN, "reopening the campaign", err, errlen) ? -1 : 1;
}

int store_run_done(struct store *s, int64_t campaign_id, const char *plan_key, int64_t *run_id,
                   char *err, size_t errlen)
{
    sqlite3_bind_int64(s->st[S_RUN_DONE], 1, campaign_id);
    bind_text(s->st[S_RUN_DONE], 2, plan_key);
    return step_id(s, S_RUN_DONE, run_id, "finding a finished run", err, errlen);
}

int store_run_failed(struct store *s, int64_t run_id, char *err, size_t errlen)
{
    int64_t failed = 0;
    sqlite3_bind_int64(s->st[S_RUN_FAILED], 1, run_id);
    int rc = step_id(s, S_RUN_FAILED, &failed, "reading a run's status", err, errlen);
    if (rc == 0) snprintf(err, errlen, "%s: no run %lld", s->path, (long long)run_id);
    return rc <= 0 ? -1 : failed != 0;
}

int store_run_metric(struct store *s, int64_t run_id, const char *name, double *value, char *err,
                     size_t errlen)
{
    sqlite3_stmt *st = s->st[S_RUN_METRIC];
    sqlite3_bind_int64(st, 1, run_id);
    bind_text(st, 2, name);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) *value = sqlite3_column_double(st, 0);
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (rc == SQLITE_ROW) return 1;
    if (rc == SQLITE_DONE) return 0;
    return db_fail(s, "reading a metric", err, errlen);
}

int store_put_criterion(struct store *s, int64_t campaign_id, const char *name,
                        const char *quantity, const char *op, double limit, const char *unit,
                        int64_t *id, char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_CRITERION_INSERT];
    sqlite3_bind_int64(st, 1, campaign_id);
    bind_text(st, 2, name);
    bind_text(st, 3, quantity);
    bind_text(st, 4, op);
    sqlite3_bind_double(st, 5, limit);
    bind_text(st, 6, unit);
    if (step_done(s, S_CRITERION_INSERT, "storing a criterion", err, errlen)) return -1;
    sqlite3_bind_int64(s->st[S_CRITERION_ID], 1, campaign_id);
    bind_text(s->st[S_CRITERION_ID], 2, name);
    return step_id(s, S_CRITERION_ID, id, "finding a criterion", err, errlen) == 1 ? 0 : -1;
}

int store_put_verdict(struct store *s, int64_t criterion_id, int64_t run_id, double value,
                      int passed, char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_VERDICT];
    sqlite3_bind_int64(st, 1, criterion_id);
    sqlite3_bind_int64(st, 2, run_id);
    bind_real(st, 3, value);
    sqlite3_bind_int(st, 4, passed ? 1 : 0);
    return step_done(s, S_VERDICT, "storing a verdict", err, errlen);
}

int store_compare_campaign(struct store *s, int64_t campaign_id, const char *reference,
                           const char *candidate, char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_COMPARE_CAMPAIGN];
    sqlite3_bind_int64(st, 1, campaign_id);
    bind_text(st, 2, reference);
    bind_text(st, 3, candidate);
    if (step_done(s, S_COMPARE_CAMPAIGN, "storing the comparisons", err, errlen)) return -1;
    return sqlite3_changes(s->db);
}

int store_error_verdicts(struct store *s, int64_t campaign_id, int64_t criterion_id,
                         const char *metric, const char *op, double limit, const char *source,
                         const char *tag, char *err, size_t errlen)
{
    /* The operator comes from a fixed list, never from the caller's text. */
    static const char *const ops[] = {"<", "<=", ">", ">="};
    const char *sql_op = NULL;
    for (int i = 0; i < 4; i++)
        if (strcmp(op, ops[i]) == 0) sql_op = ops[i];
    if (!sql_op) {
        snprintf(err, errlen, "%s: criterion operator '%s': expected <, <=, > or >=", s->path, op);
        return -1;
    }
    char sql[1024];
    snprintf(sql, sizeof sql,
             "INSERT INTO verdict (criterion_id, run_id, value, passed) "
             "SELECT ?1, c.candidate_run_id, c.relative_error, "
             "coalesce(c.relative_error %s ?2, 0) "
             "FROM comparison c JOIN run r ON r.run_id = c.candidate_run_id "
             "JOIN source src ON src.source_id = r.source_id "
             "WHERE r.campaign_id = ?3 AND c.metric = ?4 AND (?5 IS NULL OR src.name = ?5) "
             "AND (?6 IS NULL OR r.tag = ?6) "
             "ON CONFLICT (criterion_id, run_id) DO UPDATE SET value = excluded.value, "
             "passed = excluded.passed",
             sql_op);
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(s->db, sql, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "preparing the error verdicts", err, errlen);
    sqlite3_bind_int64(st, 1, criterion_id);
    sqlite3_bind_double(st, 2, limit);
    sqlite3_bind_int64(st, 3, campaign_id);
    bind_text(st, 4, metric);
    bind_text(st, 5, source);
    bind_text(st, 6, tag);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) return db_fail(s, "storing the error verdicts", err, errlen);
    return sqlite3_changes(s->db);
}

int store_campaign_for(struct store *s, const char *name, int64_t *id, char *err, size_t errlen)
{
    if (begin(s, err, errlen)) return -1;
    bind_text(s->st[S_CAMPAIGN_LATEST], 1, name);
    int found = step_id(s, S_CAMPAIGN_LATEST, id, "finding the campaign", err, errlen);
    if (found < 0 ||
        (found == 0 && insert_campaign(s, name, NULL, NULL, "completed", id, err, errlen)) ||
        commit(s, err, errlen)) {
        rollback(s);
        return -1;
    }
    return 0;
}

int store_campaign_end(struct store *s, int64_t id, const char *status, const char *message,
                       char *err, size_t errlen)
{
    char when[32];
    now_iso(when);
    sqlite3_stmt *st = s->st[S_CAMPAIGN_END];
    sqlite3_bind_int64(st, 1, id);
    bind_text(st, 2, when);
    bind_text(st, 3, status);
    bind_text(st, 4, message);
    if (step_done(s, S_CAMPAIGN_END, "ending the campaign", err, errlen)) return -1;
    return store_group_end(s, err, errlen);
}

int store_source(struct store *s, const char *name, const char *kind, const char *label, char *err,
                 size_t errlen)
{
    sqlite3_stmt *st = s->st[S_SOURCE_INSERT];
    bind_text(st, 1, name);
    bind_text(st, 2, kind);
    bind_text(st, 3, label);
    return step_done(s, S_SOURCE_INSERT, "adding the source", err, errlen);
}

/* ---- gears as canonical JSON --------------------------------------------------------------- */

static cJSON *points_json(const struct table *t)
{
    cJSON *a = cJSON_CreateArray();
    for (size_t i = 0; i < t->n; i++) {
        cJSON *p = cJSON_CreateArray();
        cJSON_AddItemToArray(p, cJSON_CreateNumber(t->x[i]));
        cJSON_AddItemToArray(p, cJSON_CreateNumber(t->y[i]));
        cJSON_AddItemToArray(a, p);
    }
    return a;
}

/* The fields of group (NULL: the top level) that apply to obj, in the table's order. */
static void fields_json(cJSON *into, const struct fieldtab *tab, const struct fieldtab *group,
                        const void *obj)
{
    for (const struct fieldtab *f = tab; f->path; f++) {
        if (fieldtab_parent(tab, f) != group || !fieldtab_applies(tab, f, obj)) continue;
        const char *key = fieldtab_key(f);
        const void *at = (const char *)obj + f->offset;
        int unset = (f->flags & FIELDTAB_ZERO_UNSET) != 0;
        switch (f->kind) {
        case FIELDTAB_GROUP:
            /* a group that is "not given" without its first field: f + 1 */
            if (unset && fieldtab_number(f + 1, obj) == 0.0) break;
            fields_json(cJSON_AddObjectToObject(into, key), tab, f, obj);
            break;
        case FIELDTAB_NUMBER:
        case FIELDTAB_COUNT:
            /* "not given" is exactly 0: any other value, a negative one too, is in the form */
            if (!unset || fieldtab_number(f, obj) != 0.0)
                cJSON_AddNumberToObject(into, key, fieldtab_number(f, obj));
            break;
        case FIELDTAB_POINTS:
            if (((const struct table *)at)->n) cJSON_AddItemToObject(into, key, points_json(at));
            break;
        case FIELDTAB_NUMBER_OR_POINTS: {
            const struct table *t = (const void *)((const char *)obj + f->points);
            if (t->n)
                cJSON_AddItemToObject(into, key, points_json(t));
            else
                cJSON_AddNumberToObject(into, key, fieldtab_number(f, obj));
            break;
        }
        case FIELDTAB_CHOICE: {
            int i = *(const int *)at, n = 0;
            while (f->choices[n])
                n++;
            cJSON_AddStringToObject(into, key, i >= 0 && i < n ? f->choices[i] : "?");
            break;
        }
        case FIELDTAB_NAME: cJSON_AddStringToObject(into, key, at); break;
        default: /* free text, and what is not a file's field */ break;
        }
    }
}

/* The fields in the file's layout and the table's fixed order, so that equal parameter sets
 * give equal text; cJSON prints each number with the digits that read back to the same
 * double. */
static char *canonical_json(const struct fieldtab *tab, const void *obj)
{
    cJSON *root = cJSON_CreateObject();
    fields_json(root, tab, NULL, obj);
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return text;
}

char *store_gear_json(const struct gear *g)
{
    return canonical_json(gear_fields, g);
}

char *store_rig_json(const struct rig *r)
{
    return canonical_json(rig_fields, r);
}

/* ---- runs ----------------------------------------------------------------------------------- */

/* The row of a parameter set (a gear's, a rig's) by the SHA-256 of its canonical JSON: found
 * again by a hash known beforehand, or made from the JSON json_of gives. */
static int parameters_id(struct store *s, enum stmt insert, enum stmt find, const char *what,
                         const char *name, char *(*json_of)(const void *), const void *params,
                         const char *known_hash, const char *origin, int64_t *id, char *err,
                         size_t errlen)
{
    char hash[65], doing[64];
    snprintf(doing, sizeof doing, "finding the %s", what);
    if (known_hash && strlen(known_hash) == 64) {
        snprintf(hash, sizeof hash, "%s", known_hash);
        bind_text(s->st[find], 1, hash);
        int found = step_id(s, find, id, doing, err, errlen);
        if (found != 0) return found == 1 ? 0 : -1; /* seen before: no JSON needed */
    }
    char *json = json_of(params);
    if (!json) {
        snprintf(err, errlen, "%s: out of memory for the %s's parameters", s->path, what);
        return -1;
    }
    store_sha256(json, strlen(json), hash);
    sqlite3_stmt *st = s->st[insert];
    bind_text(st, 1, name);
    bind_text(st, 2, hash);
    bind_text(st, 3, json);
    bind_text(st, 4, origin);
    free(json);
    char storing[64];
    snprintf(storing, sizeof storing, "storing the %s", what);
    if (step_done(s, insert, storing, err, errlen)) return -1;
    bind_text(s->st[find], 1, hash);
    return step_id(s, find, id, doing, err, errlen) == 1 ? 0 : -1;
}

static char *gear_json(const void *g)
{
    return store_gear_json(g);
}

static char *rig_json(const void *r)
{
    return store_rig_json(r);
}

static int condition_id(struct store *s, const struct drop_condition *c, double mass, int64_t *id,
                        char *err, size_t errlen)
{
    for (int pass = 0; pass < 2; pass++) {
        enum stmt i = pass == 0 ? S_CONDITION_INSERT : S_CONDITION_ID;
        sqlite3_stmt *st = s->st[i];
        sqlite3_bind_double(st, 1, c->sink_speed);
        sqlite3_bind_double(st, 2, c->lift_ratio);
        sqlite3_bind_double(st, 3, c->release_height);
        sqlite3_bind_double(st, 4, mass);
        sqlite3_bind_double(st, 5, c->attitude);
        sqlite3_bind_double(st, 6, c->horizontal_speed);
        if (pass == 0 && step_done(s, i, "storing the condition", err, errlen)) return -1;
        if (pass == 1 && step_id(s, i, id, "finding the condition", err, errlen) != 1) return -1;
    }
    return 0;
}

/* The channels' JSON of a history (malloc'd), or NULL when memory is short. */
static char *history_channels_json(const struct drop_history *h)
{
    cJSON *list = cJSON_CreateArray();
    for (int k = 0; k < h->nch; k++) {
        cJSON *o = cJSON_CreateObject();
        const struct drop_channel_info *ch = &drop_channels[drop_history_channel(h, k)];
        cJSON_AddStringToObject(o, "name", ch->name);
        cJSON_AddStringToObject(o, "unit", ch->unit);
        cJSON_AddItemToArray(list, o);
    }
    char *json = cJSON_PrintUnformatted(list);
    cJSON_Delete(list);
    return json;
}

/* The channels' JSON for a history of channels 0 to nch - 1, made once; the JSON of a mapped
 * history (a bench's) is made each time into *owned. NULL when memory is short. */
static const char *channels_json(struct store *s, const struct drop_history *h, char **owned)
{
    *owned = NULL;
    if (h->nch <= 0 || h->nch > DROP_NCHANNELS) return NULL;
    for (int k = 0; k < h->nch; k++)
        if (drop_history_channel(h, k) < 0 || drop_history_channel(h, k) >= DROP_NCHANNELS)
            return NULL;
    if (h->map) return *owned = history_channels_json(h);
    if (!s->channels[h->nch]) s->channels[h->nch] = history_channels_json(h);
    return s->channels[h->nch];
}

static int put_history(struct store *s, int64_t run, const struct drop_history *h, double rate,
                       char *err, size_t errlen)
{
    /* the store's buffer, reused from run to run: a campaign does not allocate and give back
     * a history's bytes at every run */
    int coded = histcodec_encode(h->data, h->n, h->nch, (size_t)h->nch, &s->blob);
    char *owned;
    const char *channels = channels_json(s, h, &owned);
    if (coded || !channels) {
        snprintf(err, errlen, "%s: out of memory for a history of %zu samples", s->path, h->n);
        return -1;
    }
    sqlite3_stmt *st = s->st[S_HISTORY_INSERT];
    sqlite3_bind_int64(st, 1, run);
    sqlite3_bind_int64(st, 2, (sqlite3_int64)h->n);
    bind_real(st, 3, rate > 0.0 ? rate : NAN);
    sqlite3_bind_text(st, 4, channels, -1, SQLITE_STATIC);
    /* static: the buffer outlives the step, and the bindings are cleared after it */
    sqlite3_bind_blob64(st, 5, s->blob.data, s->blob.len, SQLITE_STATIC);
    int rc = step_done(s, S_HISTORY_INSERT, "storing the time history", err, errlen);
    free(owned);
    return rc;
}

/* ---- calibrations --------------------------------------------------------------------------- */

/* One row of calibration_residual or calibration_sensitivity per figure of a target. */
static int put_target_figures(struct store *s, const struct store_calibration *c, int64_t cal,
                              int t, char *err, size_t errlen)
{
    int64_t cid;
    const struct drop_condition *k = &c->targets[t].condition;
    if (condition_id(s, k, drop_condition_mass(k, c->gear), &cid, err, errlen)) return -1;
    for (int m = 0; m < METRIC_COUNT; m++) {
        double meas = c->targets[t].measured[m], comp = c->computed[t * METRIC_COUNT + m];
        double w = c->weight[m];
        sqlite3_stmt *st;
        if (m == METRIC_HISTORY_RESIDUAL && c->targets[t].history) {
            meas = 0.0; /* a misfit: 0 is the match */
            w = c->targets[t].history_weight;
        }
        if (isfinite(meas) && w > 0.0) {
            st = s->st[S_CAL_RESIDUAL];
            sqlite3_bind_int64(st, 1, cal);
            sqlite3_bind_int64(st, 2, cid);
            bind_text(st, 3, metric_info[m].key);
            sqlite3_bind_double(st, 4, meas);
            bind_real(st, 5, comp);
            sqlite3_bind_double(st, 6, w);
            bind_real(st, 7, meas != 0.0 ? fabs(comp - meas) / fabs(meas) : NAN);
            if (step_done(s, S_CAL_RESIDUAL, "storing a residual", err, errlen)) return -1;
        }
        for (int i = 0; c->sensitivity && i < c->nparams; i++) {
            size_t k = ((size_t)t * METRIC_COUNT + (size_t)m) * (size_t)c->nparams + (size_t)i;
            double d = c->sensitivity[k];
            if (!isfinite(d) || !isfinite(comp)) continue;
            st = s->st[S_CAL_SENSITIVITY];
            sqlite3_bind_int64(st, 1, cal);
            sqlite3_bind_int64(st, 2, cid);
            bind_text(st, 3, metric_info[m].key);
            bind_text(st, 4, c->params[i].path);
            sqlite3_bind_double(st, 5, d);
            bind_real(st, 6, comp != 0.0 ? d * c->params[i].final / comp : NAN);
            if (step_done(s, S_CAL_SENSITIVITY, "storing a sensitivity", err, errlen)) return -1;
        }
    }
    return 0;
}

/* A statement of the calibration's uncertainty, prepared for this one calibration. */
static sqlite3_stmt *prepare_once(struct store *s, const char *sql, char *err, size_t errlen)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(s->db, sql, -1, &st, NULL) != SQLITE_OK)
        snprintf(err, errlen, "%s: storing the calibration's uncertainty: %s", s->path,
                 sqlite3_errmsg(s->db));
    return st;
}

static int step_once(struct store *s, sqlite3_stmt *st, char *err, size_t errlen)
{
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (rc == SQLITE_DONE) return 0;
    snprintf(err, errlen, "%s: storing the calibration's uncertainty: %s", s->path,
             sqlite3_errmsg(s->db));
    return -1;
}

/* The bands of nc conditions' figures (role calibration or prediction). */
static int put_bands(struct store *s, sqlite3_stmt *st, const struct store_calibration *c,
                     int64_t cal, const char *role, const struct drop_condition *conds,
                     size_t stride, int nc, const double *value, const double *sd, char *err,
                     size_t errlen)
{
    for (int t = 0; t < nc; t++) {
        const struct drop_condition *k =
            (const struct drop_condition *)((const char *)conds + (size_t)t * stride);
        int64_t cid;
        if (condition_id(s, k, drop_condition_mass(k, c->gear), &cid, err, errlen)) return -1;
        for (int m = 0; m < METRIC_COUNT; m++) {
            double v = value[t * METRIC_COUNT + m];
            if (!isfinite(v) || m == METRIC_HISTORY_RESIDUAL) continue;
            sqlite3_bind_int64(st, 1, cal);
            sqlite3_bind_int64(st, 2, cid);
            bind_text(st, 3, role);
            bind_text(st, 4, metric_info[m].key);
            sqlite3_bind_double(st, 5, v);
            bind_real(st, 6, sd[t * METRIC_COUNT + m]);
            if (step_once(s, st, err, errlen)) return -1;
        }
    }
    return 0;
}

/* Schema 12: the priors, the global phase, the posterior and the bands. */
static int put_uncertainty(struct store *s, const struct store_calibration *c, int64_t cal,
                           char *err, size_t errlen)
{
    const struct calibrate_result *r = c->result;
    sqlite3_stmt *st = prepare_once(
        s,
        "UPDATE calibration SET global_method = ?2, global_evaluations = ?3, noise = ?4, "
        "condition_number = ?5, misfit = ?6, unidentified = ?7 WHERE calibration_id = ?1",
        err, errlen);
    if (!st) return -1;
    sqlite3_bind_int64(st, 1, cal);
    if (c->global) bind_text(st, 2, c->global);
    if (c->global) sqlite3_bind_int(st, 3, c->global_evaluations);
    sqlite3_bind_double(st, 4, c->noise);
    if (r) bind_real(st, 5, r->condition_number);
    if (r) bind_real(st, 6, r->misfit);
    if (r) sqlite3_bind_int(st, 7, r->unidentified);
    int rc = step_once(s, st, err, errlen);
    sqlite3_finalize(st);
    if (rc || !(st = prepare_once(s,
                                  "UPDATE calibration_parameter SET prior_mean = ?3, prior_sd = "
                                  "?4, sd = ?5, unidentified = ?6 WHERE calibration_id = ?1 AND "
                                  "position = ?2",
                                  err, errlen)))
        return -1;
    for (int i = 0; i < c->nparams && !rc; i++) {
        const struct calibrate_param *p = &c->params[i];
        sqlite3_bind_int64(st, 1, cal);
        sqlite3_bind_int(st, 2, i);
        if (p->prior_sd > 0.0) {
            sqlite3_bind_double(st, 3, isfinite(p->prior_mean) ? p->prior_mean : p->start);
            sqlite3_bind_double(st, 4, p->prior_sd);
        }
        if (r) bind_real(st, 5, p->sd);
        if (r) sqlite3_bind_int(st, 6, p->unidentified);
        rc = step_once(s, st, err, errlen);
    }
    sqlite3_finalize(st);
    if (rc || !r) return rc;
    if (!(st = prepare_once(s,
                            "INSERT INTO calibration_correlation (calibration_id, a, b, "
                            "correlation) VALUES (?1, ?2, ?3, ?4)",
                            err, errlen)))
        return -1;
    for (int i = 0; i < c->nparams && !rc; i++)
        for (int j = 0; j < c->nparams && !rc; j++) {
            double v = r->correlation[i * c->nparams + j];
            if (!isfinite(v)) continue;
            sqlite3_bind_int64(st, 1, cal);
            sqlite3_bind_int(st, 2, i);
            sqlite3_bind_int(st, 3, j);
            sqlite3_bind_double(st, 4, fmax(-1.0, fmin(1.0, v)));
            rc = step_once(s, st, err, errlen);
        }
    sqlite3_finalize(st);
    if (rc || !(st = prepare_once(s,
                                  "INSERT OR REPLACE INTO calibration_band (calibration_id, "
                                  "condition_id, role, metric, value, sd) VALUES (?1, ?2, ?3, "
                                  "?4, ?5, ?6)",
                                  err, errlen)))
        return -1;
    rc = put_bands(s, st, c, cal, "calibration", &c->targets[0].condition, sizeof *c->targets,
                   c->ntargets, r->computed, r->computed_sd, err, errlen) ||
         (c->npredict > 0 && put_bands(s, st, c, cal, "prediction", c->predict, sizeof *c->predict,
                                       c->npredict, r->predicted, r->predicted_sd, err, errlen));
    sqlite3_finalize(st);
    return rc ? -1 : 0;
}

int store_put_calibration(struct store *s, const struct store_calibration *c, int64_t *id,
                          int64_t *calibrated_gear_id, char *err, size_t errlen)
{
    int64_t gid, cgid = 0, cal;
    char when[32];
    now_iso(when);
    if (begin(s, err, errlen)) return -1;
    if (parameters_id(s, S_GEAR_INSERT, S_GEAR_ID, "gear", c->gear->name, gear_json, c->gear,
                      c->gear_hash, c->gear_origin, &gid, err, errlen) ||
        (c->calibrated &&
         parameters_id(s, S_GEAR_INSERT, S_GEAR_ID, "gear", c->calibrated->name, gear_json,
                       c->calibrated, NULL, c->calibrated_origin, &cgid, err, errlen)))
        goto fail;
    sqlite3_stmt *st = s->st[S_CAL_INSERT];
    if (c->campaign_id) sqlite3_bind_int64(st, 1, c->campaign_id);
    bind_text(st, 2, c->name);
    bind_text(st, 3, c->model);
    bind_text(st, 4, c->method);
    sqlite3_bind_int64(st, 5, gid);
    if (cgid) sqlite3_bind_int64(st, 6, cgid);
    bind_text(st, 7, c->status);
    bind_text(st, 8, c->message);
    sqlite3_bind_int(st, 9, c->evaluations);
    sqlite3_bind_int(st, 10, c->max_evaluations);
    bind_real(st, 11, c->start_objective);
    bind_real(st, 12, c->final_objective);
    bind_text(st, 13, when);
    bind_real(st, 14, c->wall_time);
    if (step_done(s, S_CAL_INSERT, "storing the calibration", err, errlen)) goto fail;
    cal = sqlite3_last_insert_rowid(s->db);
    for (int i = 0; i < c->nparams; i++) {
        st = s->st[S_CAL_PARAM];
        sqlite3_bind_int64(st, 1, cal);
        sqlite3_bind_int(st, 2, i);
        bind_text(st, 3, c->params[i].path);
        sqlite3_bind_double(st, 4, c->params[i].lower);
        sqlite3_bind_double(st, 5, c->params[i].upper);
        sqlite3_bind_double(st, 6, c->params[i].start);
        bind_real(st, 7, c->calibrated ? c->params[i].final : NAN);
        if (step_done(s, S_CAL_PARAM, "storing a calibration parameter", err, errlen)) goto fail;
    }
    for (int k = 0; k < c->niterations; k++) {
        const double *row = c->iterations + (size_t)k * (size_t)(1 + c->nparams);
        cJSON *a = cJSON_CreateDoubleArray(row + 1, c->nparams);
        char *text = a ? cJSON_PrintUnformatted(a) : NULL;
        cJSON_Delete(a);
        st = s->st[S_CAL_ITERATION];
        sqlite3_bind_int64(st, 1, cal);
        sqlite3_bind_int(st, 2, k + 1);
        sqlite3_bind_double(st, 3, row[0]);
        bind_text(st, 4, text ? text : "[]");
        cJSON_free(text);
        if (step_done(s, S_CAL_ITERATION, "storing a calibration step", err, errlen)) goto fail;
    }
    for (int t = 0; c->computed && t < c->ntargets; t++)
        if (put_target_figures(s, c, cal, t, err, errlen)) goto fail;
    if (put_uncertainty(s, c, cal, err, errlen)) goto fail;
    if (commit(s, err, errlen)) goto fail;
    if (id) *id = cal;
    if (calibrated_gear_id) *calibrated_gear_id = cgid;
    return 0;
fail:
    rollback(s);
    return -1;
}

int store_put_design(struct store *s, const struct store_design *d, int64_t *id, char *err,
                     size_t errlen)
{
    int64_t gid, dgid = 0;
    char when[32];
    now_iso(when);
    const struct orifice_result *r = d->result;
    if (begin(s, err, errlen)) return -1;
    if (parameters_id(s, S_GEAR_INSERT, S_GEAR_ID, "gear", d->gear->name, gear_json, d->gear,
                      d->gear_hash, d->gear_origin, &gid, err, errlen) ||
        (d->designed &&
         parameters_id(s, S_GEAR_INSERT, S_GEAR_ID, "gear", d->designed->name, gear_json,
                       d->designed, NULL, d->designed_origin, &dgid, err, errlen)))
        goto fail;
    sqlite3_stmt *st = s->st[S_DESIGN_INSERT];
    if (d->campaign_id) sqlite3_bind_int64(st, 1, d->campaign_id);
    bind_text(st, 2, d->name);
    bind_text(st, 3, d->goal);
    sqlite3_bind_int64(st, 4, gid);
    if (dgid) sqlite3_bind_int64(st, 5, dgid);
    sqlite3_bind_int(st, 6, r->feasible);
    sqlite3_bind_int(st, 7, r->converged);
    bind_text(st, 8, r->message);
    sqlite3_bind_int(st, 9, r->evaluations);
    bind_real(st, 10, r->start_objective);
    bind_real(st, 11, r->feasible ? r->final_objective : NAN);
    sqlite3_bind_double(st, 12, d->stroke_limit);
    bind_real(st, 13, d->load_factor_limit > 0.0 ? d->load_factor_limit : NAN);
    bind_real(st, 14, d->rebound_limit > 0.0 ? d->rebound_limit : NAN);
    for (int i = 0; i < 3; i++) {
        bind_real(st, 15 + i, r->start_margin[i]);
        bind_real(st, 18 + i, r->feasible ? r->final_margin[i] : NAN);
    }
    bind_text(st, 21, when);
    bind_real(st, 22, d->wall_time);
    sqlite3_bind_int(st, 23, r->stopped);
    if (step_done(s, S_DESIGN_INSERT, "storing the orifice design", err, errlen)) goto fail;
    int64_t did = sqlite3_last_insert_rowid(s->db);
    if (commit(s, err, errlen)) goto fail;
    if (id) *id = did;
    return 0;
fail:
    rollback(s);
    return -1;
}

/* The INSERT of k user metrics (1..USER_ROWS) into metric_kind (kinds: their names, ?1 to
 * ?k) or user_metric (?1 the run, then name, value and unit of each). Prepared once, kept.
 * NULL with err when it cannot be prepared. */
static sqlite3_stmt *user_insert(struct store *s, int kinds, int k, char *err, size_t errlen)
{
    sqlite3_stmt **st = kinds ? &s->user_kinds[k] : &s->user_rows[k];
    if (*st) return *st;
    char sql[96 + 32 * USER_ROWS];
    int at = snprintf(sql, sizeof sql, "%s",
                      kinds ? "INSERT INTO metric_kind (name) VALUES "
                            : "INSERT INTO user_metric (run_id, name, value, unit) VALUES ");
    for (int j = 0; j < k; j++)
        at += kinds ? snprintf(sql + at, sizeof sql - (size_t)at, "%s(?%d)", j ? ", " : "", 1 + j)
                    : snprintf(sql + at, sizeof sql - (size_t)at, "%s(?1, ?%d, ?%d, ?%d)",
                               j ? ", " : "", 2 + 3 * j, 3 + 3 * j, 4 + 3 * j);
    if (kinds) snprintf(sql + at, sizeof sql - (size_t)at, " ON CONFLICT (name) DO NOTHING");
    if (sqlite3_prepare_v3(s->db, sql, -1, SQLITE_PREPARE_PERSISTENT, st, NULL) != SQLITE_OK) {
        db_fail(s, "preparing the user metrics' statement", err, errlen);
        return NULL;
    }
    return *st;
}

/* A run's metrics (schema 14): its built-in ones (NAN: not defined for it, NULL) as one row of
 * run_metric, when it has any metric at all; its n user metrics as rows of user_metric, their
 * names in metric_kind. 0, or -1 with err. */
static int put_metrics(struct store *s, int64_t run, const struct metrics *own,
                       const struct store_metric *user, int n, char *err, size_t errlen)
{
    int any = n > 0;
    for (int m = 0; m < METRIC_COUNT && !any; m++)
        any = isfinite(own->v[m]);
    if (!any) return 0;
    sqlite3_stmt *st = s->st[S_METRICS_INSERT];
    sqlite3_bind_int64(st, 1, run);
    for (int m = 0; m < METRIC_COUNT; m++)
        bind_real(st, 2 + m, own->v[m]);
    if (step_done(s, S_METRICS_INSERT, "storing the metrics", err, errlen)) return -1;
    for (int done = 0; done < n;) { /* USER_ROWS a statement */
        int k = n - done < USER_ROWS ? n - done : USER_ROWS;
        sqlite3_stmt *kinds = user_insert(s, 1, k, err, errlen);
        if (!kinds) return -1;
        for (int j = 0; j < k; j++)
            bind_text(kinds, 1 + j, user[done + j].name);
        if (run_done(s, kinds, "storing a user metric's name", err, errlen)) return -1;
        st = user_insert(s, 0, k, err, errlen);
        if (!st) return -1;
        sqlite3_bind_int64(st, 1, run);
        for (int j = 0; j < k; j++) {
            bind_text(st, 2 + 3 * j, user[done + j].name);
            bind_real(st, 3 + 3 * j, user[done + j].value);
            bind_text(st, 4 + 3 * j, user[done + j].unit);
        }
        if (run_done(s, st, "storing a user metric", err, errlen)) return -1;
        done += k;
    }
    return 0;
}

int store_put_run(struct store *s, const struct store_run *run, int64_t *run_id, char *err,
                  size_t errlen)
{
    const struct drop_result *r = run->result;
    int64_t gid, cid, sid, rid, rigid = 0;
    double mass = drop_condition_mass(run->condition, run->gear);
    char when[32];
    now_iso(when);
    if (begin(s, err, errlen)) return -1;
    if (parameters_id(s, S_GEAR_INSERT, S_GEAR_ID, "gear", run->gear->name, gear_json, run->gear,
                      run->gear_hash, run->gear_origin, &gid, err, errlen) ||
        condition_id(s, run->condition, mass, &cid, err, errlen))
        goto fail;
    if (run->rig && parameters_id(s, S_RIG_INSERT, S_RIG_ID, "rig", run->rig->name, rig_json,
                                  run->rig, NULL, run->rig_origin, &rigid, err, errlen))
        goto fail;
    bind_text(s->st[S_SOURCE_ID], 1, run->source);
    int found = step_id(s, S_SOURCE_ID, &sid, "finding the source", err, errlen);
    enum drop_model model;
    if (found == 0 && drop_model_parse(run->source, &model) == 0) {
        /* a model the store's first migration did not know (one added since): its source
         * as the registry names it, in this run's transaction */
        if (store_source(s, run->source, "model", drop_model_label(model), err, errlen)) goto fail;
        bind_text(s->st[S_SOURCE_ID], 1, run->source);
        found = step_id(s, S_SOURCE_ID, &sid, "finding the source", err, errlen);
    }
    if (found < 0) goto fail;
    if (found == 0) {
        snprintf(err, errlen, "%s: unknown source '%s' (add it with store_source first)", s->path,
                 run->source);
        goto fail;
    }

    sqlite3_stmt *st = s->st[S_RUN_INSERT];
    if (run->campaign_id > 0) sqlite3_bind_int64(st, 1, run->campaign_id);
    sqlite3_bind_int64(st, 2, gid);
    sqlite3_bind_int64(st, 3, cid);
    sqlite3_bind_int64(st, 4, sid);
    bind_text(st, 5, run->label);
    bind_text(st, 6, r->failed ? "failed" : "ok");
    bind_text(st, 7, r->failed ? r->message : NULL);
    bind_text(st, 8, when);
    bind_real(st, 9, run->wall_time >= 0.0 ? run->wall_time : NAN);
    bind_real(st, 10, run->rtol > 0.0 ? run->rtol : NAN);
    if (run->rtol > 0.0) { /* computed here: the solver's statistics */
        const struct solver_stats *x = &r->stats;
        const long v[] = {x->steps,    x->rhs_evals,        x->jac_evals,   x->root_evals,
                          x->restarts, x->error_test_fails, x->nonlin_fails};
        for (int i = 0; i < 7; i++)
            sqlite3_bind_int64(st, 11 + i, v[i]);
    }
    bind_text(st, 18, run->plan_key);
    bind_text(st, 19, run->tag);
    if (run->rig) sqlite3_bind_int64(st, 20, rigid);
    if (step_done(s, S_RUN_INSERT, "storing the run", err, errlen)) goto fail;
    rid = sqlite3_last_insert_rowid(s->db);

    if (!r->failed) {
        if (put_metrics(s, rid, &r->metrics, run->extra, run->nextra, err, errlen)) goto fail;
        if (r->history.n && put_history(s, rid, &r->history, run->rate, err, errlen)) goto fail;
    }
    if (commit(s, err, errlen)) goto fail;
    if (run_id) *run_id = rid;
    return 0;
fail:
    rollback(s);
    return -1;
}

/* A malloc'd copy of a NUL-terminated text, or NULL. */
static char *json_copy(const void *json)
{
    size_t n = strlen(json) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, json, n);
    return c;
}

/* ---- what a campaign asks of its own rows ------------------------------------------------- */

/* The end of a walk over a statement's rows: the statement reset, and stop (what the caller's
 * function returned) when it ended the walk; else 0 when the rows ran out (rc SQLITE_DONE),
 * -1 with err when a step failed (rc anything else: never taken for the end of the rows). */
static int walk_end(struct store *s, sqlite3_stmt *st, int rc, int stop, const char *what,
                    char *err, size_t errlen)
{
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (!stop && rc != SQLITE_DONE) return db_fail(s, what, err, errlen);
    return stop;
}

int store_measured_runs(struct store *s, int64_t campaign_id, const char *source, const char *tag,
                        struct store_measured_run *out, int max, char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_MEASURED_RUNS];
    sqlite3_bind_int64(st, 1, campaign_id);
    bind_text(st, 2, source);
    if (tag && *tag) bind_text(st, 3, tag);
    int n = 0, rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) { /* a row a run, its metrics its columns */
        if (n == max) {
            rc = SQLITE_DONE; /* the rest not read */
            break;
        }
        struct store_measured_run *x = &out[n++];
        x->run_id = sqlite3_column_int64(st, 0);
        x->condition = (struct drop_condition){.sink_speed = sqlite3_column_double(st, 1),
                                               .lift_ratio = sqlite3_column_double(st, 2),
                                               .attitude = sqlite3_column_double(st, 3),
                                               .horizontal_speed = sqlite3_column_double(st, 4),
                                               .release_height = sqlite3_column_double(st, 5),
                                               .drop_mass = sqlite3_column_double(st, 6)};
        for (int m = 0; m < METRIC_COUNT; m++)
            x->metrics[m] = sqlite3_column_type(st, 7 + m) == SQLITE_NULL
                                ? NAN
                                : sqlite3_column_double(st, 7 + m);
    }
    return walk_end(s, st, rc, 0, "reading the measured runs", err, errlen) ? -1 : n;
}

int store_run_sources(struct store *s, int64_t campaign_id, const char *tag, char *out, size_t len,
                      char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_RUN_SOURCES];
    sqlite3_bind_int64(st, 1, campaign_id);
    if (tag && *tag) bind_text(st, 2, tag);
    int n = 0, rc;
    size_t used = 0;
    if (len) out[0] = '\0';
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *name = (const char *)sqlite3_column_text(st, 0);
        int w = snprintf(out + used, len - used, "%s'%s'", n ? ", " : "", name ? name : "");
        n++;
        if (w < 0 || (size_t)w >= len - used) { /* cut: end it with an ellipsis */
            if (len >= 4) memcpy(out + len - 4, "...", 4);
            rc = SQLITE_DONE;
            break;
        }
        used += (size_t)w;
    }
    return walk_end(s, st, rc, 0, "reading the campaign's sources", err, errlen) ? -1 : n;
}

/* The derived gear's parameters of the latest kept calibration or design (statement i). */
static int kept_gear(struct store *s, enum stmt i, int64_t campaign_id, const char *name,
                     char **gear_json, char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[i];
    *gear_json = NULL;
    sqlite3_bind_int64(st, 1, campaign_id);
    bind_text(st, 2, name);
    int rc = sqlite3_step(st), found = 0;
    if (rc == SQLITE_ROW) {
        found = 1;
        const char *json = (const char *)sqlite3_column_text(st, 0);
        if (json && !(*gear_json = json_copy(json))) {
            snprintf(err, errlen, "%s: out of memory for a kept gear", s->path);
            found = -1;
        }
    } else if (rc != SQLITE_DONE) {
        found = db_fail(
            s, i == S_KEPT_DESIGN ? "finding a kept orifice design" : "finding a kept calibration",
            err, errlen);
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    return found;
}

int store_kept_calibration(struct store *s, int64_t campaign_id, const char *name, char **gear_json,
                           char *err, size_t errlen)
{
    return kept_gear(s, S_KEPT_CALIBRATION, campaign_id, name, gear_json, err, errlen);
}

int store_kept_design(struct store *s, int64_t campaign_id, const char *name, char **gear_json,
                      char *err, size_t errlen)
{
    return kept_gear(s, S_KEPT_DESIGN, campaign_id, name, gear_json, err, errlen);
}

const char *store_verdicts_sql(void)
{
    return stmt_sql[S_VERDICTS];
}

int store_each_verdict(struct store *s, int64_t campaign_id,
                       int (*each)(void *user, const struct store_verdict_row *v), void *user,
                       char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_VERDICTS];
    sqlite3_reset(st); /* a walk an error left unfinished */
    sqlite3_bind_int64(st, 1, campaign_id);
    int stop = 0, rc;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        struct store_verdict_row v = {
            .passed = sqlite3_column_int(st, 0),
            .criterion = (const char *)sqlite3_column_text(st, 1),
            .source = (const char *)sqlite3_column_text(st, 2),
            .sink_speed = sqlite3_column_double(st, 3),
            .value = sqlite3_column_type(st, 4) == SQLITE_NULL ? NAN : sqlite3_column_double(st, 4),
            .unit = (const char *)sqlite3_column_text(st, 5),
            .criterion_id = sqlite3_column_int64(st, 6),
            .run_id = sqlite3_column_int64(st, 7),
            .op = (const char *)sqlite3_column_text(st, 8),
            .limit = sqlite3_column_double(st, 9),
            .margin =
                sqlite3_column_type(st, 10) == SQLITE_NULL ? NAN : sqlite3_column_double(st, 10),
            .gear = (const char *)sqlite3_column_text(st, 11),
            .label = (const char *)sqlite3_column_text(st, 12),
            .tag = (const char *)sqlite3_column_text(st, 13),
            .lift_ratio = sqlite3_column_double(st, 14),
            .drop_mass = sqlite3_column_double(st, 15),
            .attitude = sqlite3_column_double(st, 16),
            .quantity = (const char *)sqlite3_column_text(st, 17)};
        stop = each(user, &v);
    }
    return walk_end(s, st, rc, stop, "reading the verdicts", err, errlen);
}

int store_each_result(struct store *s, int64_t campaign_id, const struct store_results_walk *w,
                      char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_RESULTS];
    sqlite3_reset(st); /* a walk an error left unfinished */
    sqlite3_bind_int64(st, 1, campaign_id);
    int64_t last = -1;
    int stop = 0, rc;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        int64_t id = sqlite3_column_int64(st, 0);
        if (id != last) {
            last = id;
            struct store_result_run r = {.run_id = id,
                                         .label = (const char *)sqlite3_column_text(st, 1),
                                         .tag = (const char *)sqlite3_column_text(st, 2),
                                         .source = (const char *)sqlite3_column_text(st, 3),
                                         .sink_speed = sqlite3_column_double(st, 4),
                                         .lift_ratio = sqlite3_column_double(st, 5),
                                         .status = (const char *)sqlite3_column_text(st, 6),
                                         .message = (const char *)sqlite3_column_text(st, 7)};
            stop = w->run(w->user, &r);
            for (int m = 0; m < METRIC_COUNT && !stop; m++)
                if (sqlite3_column_type(st, 10 + m) != SQLITE_NULL)
                    stop =
                        w->metric(w->user, metric_info[m].key, sqlite3_column_double(st, 10 + m));
        }
        if (!stop && sqlite3_column_type(st, 8) != SQLITE_NULL)
            stop = w->metric(w->user, (const char *)sqlite3_column_text(st, 8),
                             sqlite3_column_double(st, 9));
    }
    return walk_end(s, st, rc, stop, "reading the campaign's runs", err, errlen);
}

/* ---- the bench ------------------------------------------------------------------------------ */

int store_bench_test_begin(struct store *s, const struct store_bench_test *t, int64_t *test_id,
                           char *err, size_t errlen)
{
    int64_t bid, gid, cid;
    char when[32];
    now_iso(when);
    double mass = drop_condition_mass(t->condition, t->gear);
    if (begin(s, err, errlen)) return -1;
    /* the bench's row takes its driver where a gear's takes its origin */
    if (parameters_id(s, S_BENCH_INSERT, S_BENCH_ID, "bench", t->bench_name, json_copy,
                      t->bench_parameters, NULL, t->driver, &bid, err, errlen) ||
        parameters_id(s, S_GEAR_INSERT, S_GEAR_ID, "gear", t->gear->name, gear_json, t->gear,
                      t->gear_hash, t->gear_origin, &gid, err, errlen) ||
        condition_id(s, t->condition, mass, &cid, err, errlen))
        goto fail;
    sqlite3_stmt *st = s->st[S_BENCH_TEST_INSERT];
    if (t->campaign_id > 0) sqlite3_bind_int64(st, 1, t->campaign_id);
    sqlite3_bind_int64(st, 2, bid);
    sqlite3_bind_int64(st, 3, gid);
    sqlite3_bind_int64(st, 4, cid);
    bind_text(st, 5, t->label);
    bind_text(st, 6, t->plan_key);
    bind_text(st, 7, when);
    if (step_done(s, S_BENCH_TEST_INSERT, "storing the bench test", err, errlen)) goto fail;
    *test_id = sqlite3_last_insert_rowid(s->db);
    if (commit(s, err, errlen)) goto fail;
    return 0;
fail:
    rollback(s);
    return -1;
}

static const char *log_status(int status)
{
    switch (status) {
    case 0: return "ok";
    case BENCH_REFUSED: return "refused";
    case BENCH_FAULT: return "fault";
    case BENCH_TIMEOUT: return "timeout";
    default: return "stopped";
    }
}

int store_put_bench_step(struct store *s, const struct store_bench_step *b, char *err,
                         size_t errlen)
{
    char when[32];
    now_iso(when);
    if (begin(s, err, errlen)) return -1;
    sqlite3_stmt *st = s->st[S_BENCH_STEP_INSERT];
    sqlite3_bind_int64(st, 1, b->test_id);
    sqlite3_bind_int(st, 2, b->position);
    bind_text(st, 3, b->name);
    sqlite3_bind_int(st, 4, b->attempt > 0 ? b->attempt : 1);
    bind_text(st, 5, b->status);
    bind_text(st, 6, b->message && *b->message ? b->message : NULL);
    bind_real(st, 7, b->value);
    bind_real(st, 8, b->limit);
    bind_text(st, 9, b->unit && *b->unit ? b->unit : NULL);
    if (b->run_id > 0) sqlite3_bind_int64(st, 10, b->run_id);
    bind_text(st, 11, when);
    if (step_done(s, S_BENCH_STEP_INSERT, "storing a bench step", err, errlen)) goto fail;
    int64_t step = sqlite3_last_insert_rowid(s->db), seq;
    sqlite3_bind_int64(s->st[S_BENCH_LOG_SEQ], 1, b->test_id);
    if (step_id(s, S_BENCH_LOG_SEQ, &seq, "numbering the bench log", err, errlen) != 1) goto fail;
    for (size_t i = 0; i < b->nlog; i++) {
        const struct bench_log_entry *e = &b->log[i];
        st = s->st[S_BENCH_LOG_INSERT];
        sqlite3_bind_int64(st, 1, b->test_id);
        sqlite3_bind_int64(st, 2, seq + 1 + (int64_t)i);
        sqlite3_bind_int64(st, 3, step);
        sqlite3_bind_double(st, 4, e->time);
        bind_text(st, 5, e->kind == 'c' ? "command" : "reading");
        bind_text(st, 6, e->operation);
        bind_real(st, 7, e->value);
        bind_text(st, 8, e->unit);
        bind_text(st, 9, log_status(e->status));
        bind_text(st, 10, e->status ? e->message : NULL);
        if (step_done(s, S_BENCH_LOG_INSERT, "storing the bench log", err, errlen)) goto fail;
    }
    if (commit(s, err, errlen)) goto fail;
    return 0;
fail:
    rollback(s);
    return -1;
}

int store_bench_test_end(struct store *s, int64_t test_id, const char *status, const char *message,
                         int64_t run_id, char *err, size_t errlen)
{
    char when[32];
    now_iso(when);
    sqlite3_stmt *st = s->st[S_BENCH_TEST_END];
    sqlite3_bind_int64(st, 1, test_id);
    bind_text(st, 2, status);
    bind_text(st, 3, message && *message ? message : NULL);
    if (run_id > 0) sqlite3_bind_int64(st, 4, run_id);
    bind_text(st, 5, when);
    return step_done(s, S_BENCH_TEST_END, "ending the bench test", err, errlen);
}

int store_bench_test_done(struct store *s, int64_t campaign_id, const char *plan_key, char *status,
                          size_t n, char *err, size_t errlen)
{
    sqlite3_stmt *st = s->st[S_BENCH_TEST_DONE];
    sqlite3_bind_int64(st, 1, campaign_id);
    bind_text(st, 2, plan_key);
    int rc = sqlite3_step(st), found = 0;
    if (rc == SQLITE_ROW) {
        snprintf(status, n, "%s", (const char *)sqlite3_column_text(st, 0));
        found = 1;
    } else if (rc != SQLITE_DONE) {
        found = db_fail(s, "finding a finished bench test", err, errlen);
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    return found;
}

/* The stored channels of a history into rows (sample i of stored channel k at
 * rows[i * stored + k]): binary64 as written, or decoded. Returns 0, or -1 with why. */
static int history_rows(const unsigned char *b, size_t len, size_t n, int stored, int f64,
                        double *rows, char *why, size_t whylen)
{
    if (!f64) return histcodec_decode(b, len, n, stored, rows, (size_t)stored, why, whylen);
    /* binary64: the caller checked that the bytes hold n samples of the stored channels */
    for (size_t k = 0; k < (size_t)stored; k++) {
        for (size_t i = 0; i < n; i++) {
            const unsigned char *p = b + 8 * (k * n + i);
            uint64_t u = 0;
            for (int q = 0; q < 8; q++)
                u |= (uint64_t)p[q] << (8 * q);
            memcpy(&rows[i * (size_t)stored + k], &u, 8);
        }
    }
    return 0;
}

int store_get_history(struct store *s, int64_t run_id, struct drop_history *h, int *channels,
                      char *err, size_t errlen)
{
    memset(h, 0, sizeof *h);
    *channels = 0;
    sqlite3_stmt *st = s->st[S_HISTORY_GET];
    sqlite3_bind_int64(st, 1, run_id);
    int rc = sqlite3_step(st), result = -1;
    cJSON *names = NULL;
    double *rows = NULL;
    if (rc != SQLITE_ROW) {
        if (rc == SQLITE_DONE)
            snprintf(err, errlen, "%s: run %lld has no stored time history", s->path,
                     (long long)run_id);
        else
            db_fail(s, "reading the time history", err, errlen);
        goto out;
    }
    size_t n = (size_t)sqlite3_column_int64(st, 0);
    names = cJSON_Parse((const char *)sqlite3_column_text(st, 1));
    const unsigned char *b = sqlite3_column_blob(st, 2);
    size_t len = (size_t)sqlite3_column_bytes(st, 2);
    const char *encoding = (const char *)sqlite3_column_text(st, 3);
    int stored = cJSON_GetArraySize(names), f64 = encoding && strcmp(encoding, "f64") == 0;
    char why[200];
    if (!names || stored <= 0 || stored > DROP_NCHANNELS) {
        snprintf(err, errlen, "%s: run %lld: a damaged time history (its channels)", s->path,
                 (long long)run_id);
        goto out;
    }
    /* a compact history holds at least a byte a sample (its time channel is not all zero):
     * a count its bytes cannot hold is damage, not a reason to ask for gigabytes */
    if (f64 ? len / 8 / (size_t)stored < n : n > 1 && len < n) {
        snprintf(err, errlen,
                 "%s: run %lld: a damaged time history: %zu bytes cannot hold %zu samples of %d "
                 "channels",
                 s->path, (long long)run_id, len, n, stored);
        goto out;
    }
    h->data = malloc((n * DROP_NCHANNELS + 1) * sizeof *h->data);
    rows = malloc((n * (size_t)stored + 1) * sizeof *rows);
    if (!h->data || !rows) {
        snprintf(err, errlen, "%s: out of memory for %zu samples", s->path, n);
        goto out;
    }
    if (history_rows(b, len, n, stored, f64, rows, why, sizeof why)) {
        snprintf(err, errlen, "%s: run %lld: %s", s->path, (long long)run_id, why);
        goto out;
    }
    for (size_t i = 0; i < n * DROP_NCHANNELS; i++)
        h->data[i] = NAN; /* a channel this run did not record */
    h->n = h->cap = n;
    h->nch = DROP_NCHANNELS;
    /* each stored channel into the place of the channel of that name */
    for (int k = 0; k < stored; k++) {
        const char *name = cJSON_GetStringValue(
            cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(names, k), "name"));
        for (int c = 0; name && c < DROP_NCHANNELS; c++) {
            if (strcmp(name, drop_channels[c].name) != 0) continue;
            for (size_t i = 0; i < n; i++)
                h->data[i * DROP_NCHANNELS + (size_t)c] = rows[i * (size_t)stored + (size_t)k];
            (*channels)++;
        }
    }
    result = 0;
out:
    if (result) {
        free(h->data);
        memset(h, 0, sizeof *h);
    }
    free(rows);
    cJSON_Delete(names);
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    return result;
}

int store_put_comparison(struct store *s, int64_t reference_run, int64_t candidate_run, char *err,
                         size_t errlen)
{
    sqlite3_stmt *st = s->st[S_COMPARE];
    sqlite3_bind_int64(st, 1, reference_run);
    sqlite3_bind_int64(st, 2, candidate_run);
    return step_done(s, S_COMPARE, "storing the comparison", err, errlen);
}
