#include "merge.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drop.h"
#include "histcodec.h"
#include "store_raw.h"

/* Runs every statement of sql, binding ?1 index, ?2 the shard's campaign, ?3 the merged one
 * where a statement has them. Returns 0, or -1 with err naming file and what. */
static int run_sql(sqlite3 *db, const char *sql, int index, int64_t shard_campaign,
                   int64_t campaign_id, const char *file, const char *what, char *err,
                   size_t errlen)
{
    const char *tail = sql;
    while (tail && *tail) {
        sqlite3_stmt *st = NULL;
        if (sqlite3_prepare_v2(db, tail, -1, &st, &tail) != SQLITE_OK) goto fail;
        if (!st) break; /* only white space left */
        int n = sqlite3_bind_parameter_count(st);
        if (n >= 1) sqlite3_bind_int(st, 1, index);
        if (n >= 2) sqlite3_bind_int64(st, 2, shard_campaign);
        if (n >= 3) sqlite3_bind_int64(st, 3, campaign_id);
        int rc;
        while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        }
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE) goto fail;
    }
    return 0;
fail:
    snprintf(err, errlen, "%s: %s: %s", file, what, sqlite3_errmsg(db));
    return -1;
}

/* Runs one statement of sql to its end, ?1 bound to text and ?2 (where it has one) to id.
 * Returns SQLITE_DONE, or the error. */
static int step_text(sqlite3 *db, const char *sql, const char *text, int64_t id)
{
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db, sql, -1, &st, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_bind_text(st, 1, text, -1, SQLITE_TRANSIENT);
        if (sqlite3_bind_parameter_count(st) >= 2) sqlite3_bind_int64(st, 2, id);
        rc = sqlite3_step(st);
    }
    sqlite3_finalize(st);
    return rc;
}

/* Attaches the file at path as schema ("shard", or "shardK" for merge_copy's K-th). */
static int attach(sqlite3 *db, const char *path, const char *schema, char *err, size_t errlen)
{
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db, "ATTACH ?1 AS ?2", -1, &st, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_bind_text(st, 1, path, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 2, schema, -1, SQLITE_TRANSIENT);
        rc = sqlite3_step(st);
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE) return 0;
    snprintf(err, errlen, "%s: cannot attach: %s", path, sqlite3_errmsg(db));
    return -1;
}

static void detach(sqlite3 *db, const char *schema)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db, "DETACH ?1", -1, &st, NULL) == SQLITE_OK) {
        sqlite3_bind_text(st, 1, schema, -1, SQLITE_TRANSIENT);
        sqlite3_step(st);
    }
    sqlite3_finalize(st);
}

static char *copy_text(const unsigned char *text)
{
    if (!text) return NULL;
    size_t n = strlen((const char *)text) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, text, n);
    return c;
}

/* The latest campaign of schema's store named name whose --shard differs from spec (of the same
 * split /N only, when same_split), but campaign not_id; with any_name, also any campaign of
 * another name run with a --shard (any_name 2: only those). 1 and its id, spec and name into *id,
 * other (othlen bytes) and oname (onamelen bytes, when not NULL), 0 when there is none, -1 on an
 * error of the database. */
static int other_shard(sqlite3 *db, const char *schema, const char *name, const char *spec,
                       int same_split, int any_name, int64_t not_id, int64_t *id, char *other,
                       size_t othlen, char *oname, size_t onamelen)
{
    char sql[700];
    snprintf(
        sql, sizeof sql,
        "WITH s AS (SELECT campaign_id, name, json_extract(parameters, '$.\"--shard\"') AS spec"
        "  FROM %s.campaign WHERE name = ?1 OR ?5)"
        "SELECT campaign_id, spec, name FROM s WHERE spec IS NOT NULL"
        "   AND (spec <> ?2 OR name <> ?1) AND (?5 < 2 OR name <> ?1) AND campaign_id <> ?3"
        "   AND (?4 = 0 OR substr(spec, instr(spec, '/')) = substr(?2, instr(?2, '/')))"
        " ORDER BY campaign_id DESC LIMIT 1",
        schema);
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db, sql, -1, &st, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 2, spec, -1, SQLITE_TRANSIENT);
        sqlite3_bind_int64(st, 3, not_id);
        sqlite3_bind_int(st, 4, same_split);
        sqlite3_bind_int(st, 5, any_name);
        rc = sqlite3_step(st);
    }
    int found = rc == SQLITE_ROW;
    if (found) {
        *id = sqlite3_column_int64(st, 0);
        snprintf(other, othlen, "%s", (const char *)sqlite3_column_text(st, 1));
        if (oname) snprintf(oname, onamelen, "%s", (const char *)sqlite3_column_text(st, 2));
    }
    sqlite3_finalize(st);
    return found ? 1 : rc == SQLITE_DONE ? 0 : -1;
}

int merge_refuse_other_shard(struct store *s, const char *name, int k, int n, char *err,
                             size_t errlen)
{
    char spec[32], other[64], oname[256];
    int64_t id = 0;
    snprintf(spec, sizeof spec, "%d/%d", k, n);
    /* a shard of a campaign of another name too (the campaign renamed): merge reads one shard
     * campaign of a store, the last, and the other would be lost without a word */
    int rc = other_shard(store_db(s), "main", name, spec, 0, 1, 0, &id, other, sizeof other, oname,
                         sizeof oname);
    if (rc < 0)
        snprintf(err, errlen, "%s: reading its campaigns: %s", store_path(s),
                 sqlite3_errmsg(store_db(s)));
    else if (rc && strcmp(oname, name) == 0)
        snprintf(err, errlen,
                 "%s: holds shard %s of campaign '%s' (campaign %lld), not shard %s: a store is "
                 "one shard's (run each shard with its own --db)",
                 store_path(s), other, name, (long long)id, spec);
    else if (rc)
        snprintf(err, errlen,
                 "%s: holds shard %s of campaign '%s' (campaign %lld), not shard %s of '%s': a "
                 "store is one shard's (run each shard with its own --db)",
                 store_path(s), other, oname, (long long)id, spec, name);
    return rc ? -1 : 0;
}

int merge_read_shard(struct store *s, const char *path, struct merge_shard *sh, char *err,
                     size_t errlen)
{
    sqlite3 *db = store_db(s);
    memset(sh, 0, sizeof *sh);
    if (attach(db, path, "shard", err, errlen)) return -1;
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db,
                                "SELECT campaign_id, name, coalesce(script_sha256, ''), status, "
                                "script, parameters, json_extract(parameters, '$.\"--shard\"') "
                                "FROM shard.campaign "
                                "WHERE json_extract(parameters, '$.\"--shard\"') IS NOT NULL "
                                "ORDER BY campaign_id DESC LIMIT 1",
                                -1, &st, NULL);
    int found = 0;
    char spec[64] = "", other[64];
    if (rc == SQLITE_OK && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        sh->campaign_id = sqlite3_column_int64(st, 0);
        snprintf(sh->name, sizeof sh->name, "%s", (const char *)sqlite3_column_text(st, 1));
        snprintf(sh->sha256, sizeof sh->sha256, "%s", (const char *)sqlite3_column_text(st, 2));
        snprintf(sh->status, sizeof sh->status, "%s", (const char *)sqlite3_column_text(st, 3));
        sh->script = copy_text(sqlite3_column_text(st, 4));
        sh->parameters = copy_text(sqlite3_column_text(st, 5));
        snprintf(spec, sizeof spec, "%s", (const char *)sqlite3_column_text(st, 6));
        found = 1;
        rc = SQLITE_DONE;
    }
    if (rc != SQLITE_DONE)
        snprintf(err, errlen, "%s: reading its campaign: %s", path, sqlite3_errmsg(db));
    sqlite3_finalize(st);
    /* another shard of the same split in the same store (written by a droptest that did not
     * refuse it at run time): only the last would be merged, the other lost without a word */
    int64_t other_id = 0;
    int two = rc == SQLITE_DONE && found
                  ? other_shard(db, "shard", sh->name, spec, 1, 0, sh->campaign_id, &other_id,
                                other, sizeof other, NULL, 0)
                  : 0;
    char oname[256];
    if (two == 0 && rc == SQLITE_DONE && found) /* a shard of another campaign beside it */
        two = other_shard(db, "shard", sh->name, spec, 0, 2, sh->campaign_id, &other_id, other,
                          sizeof other, oname, sizeof oname);
    else
        snprintf(oname, sizeof oname, "%s", sh->name);
    if (two > 0 && strcmp(oname, sh->name) != 0)
        snprintf(err, errlen,
                 "%s: holds shard %s of campaign '%s' (campaign %lld) and shard %s of campaign "
                 "'%s' (campaign %lld): a store is one shard's (run each shard with its own --db)",
                 path, spec, sh->name, (long long)sh->campaign_id, other, oname,
                 (long long)other_id);
    else if (two > 0)
        snprintf(err, errlen,
                 "%s: holds shard %s of campaign '%s' (campaign %lld) and shard %s (campaign "
                 "%lld): a store is one shard's (run each shard with its own --db)",
                 path, spec, sh->name, (long long)sh->campaign_id, other, (long long)other_id);
    else if (two < 0)
        snprintf(err, errlen, "%s: reading its campaigns: %s", path, sqlite3_errmsg(db));
    if (two) rc = SQLITE_ERROR;
    detach(db, "shard");
    if (rc != SQLITE_DONE) {
        merge_shard_free(sh);
        return -1;
    }
    if (found && (!sh->script || !sh->parameters)) {
        snprintf(err, errlen, "%s: its campaign %lld keeps no script or parameters", path,
                 (long long)sh->campaign_id);
        merge_shard_free(sh);
        return -1;
    }
    return found;
}

void merge_shard_free(struct merge_shard *sh)
{
    free(sh->script);
    free(sh->parameters);
    sh->script = sh->parameters = NULL;
}

int merge_each_merged(struct store *s, const char *name, const char *sha256,
                      int (*each)(void *user, int64_t id, const char *parameters), void *user,
                      char *err, size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db,
                                "SELECT campaign_id, parameters FROM campaign "
                                "WHERE name = ?1 AND script_sha256 = ?2 "
                                "AND json_extract(parameters, '$.\"--shards\"') IS NOT NULL "
                                "ORDER BY campaign_id DESC",
                                -1, &st, NULL);
    int got = 0;
    if (rc == SQLITE_OK) {
        sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 2, sha256, -1, SQLITE_TRANSIENT);
        while (got == 0 && (rc = sqlite3_step(st)) == SQLITE_ROW)
            got = each(user, sqlite3_column_int64(st, 0), (const char *)sqlite3_column_text(st, 1));
        if (rc == SQLITE_ROW) rc = SQLITE_DONE;
    }
    if (rc != SQLITE_DONE)
        snprintf(err, errlen, "%s: finding merged campaigns: %s", store_path(s),
                 sqlite3_errmsg(db));
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? got : -1;
}

/* The plan's order: a key's kind (measured data first, as run stores them, then the planned
 * runs, then the rest) and its place in the plan, the number after its '#'. */
static const char stage_sql[] =
    "CREATE TEMP TABLE IF NOT EXISTS merge_plan ("
    "  plan_key TEXT PRIMARY KEY, shard INTEGER NOT NULL, old_id INTEGER NOT NULL,"
    "  kind INTEGER NOT NULL, position INTEGER NOT NULL) WITHOUT ROWID;"
    "INSERT INTO temp.merge_plan (plan_key, shard, old_id, kind, position) "
    "SELECT r.plan_key, ?1, r.run_id,"
    "       CASE WHEN r.plan_key GLOB 'measured#*' THEN 0 WHEN r.plan_key GLOB 'run#*' THEN 1"
    "            ELSE 2 END,"
    "       CASE WHEN r.plan_key GLOB 'measured#*' OR r.plan_key GLOB 'run#*'"
    "            THEN CAST(substr(r.plan_key, instr(r.plan_key, '#') + 1) AS INTEGER) ELSE 0 END"
    "  FROM shard.run r"
    " WHERE r.campaign_id = ?2 AND r.plan_key IS NOT NULL"
    "   AND NOT EXISTS (SELECT 1 FROM main.run m WHERE m.campaign_id = ?3"
    "                                             AND m.plan_key = r.plan_key)"
    " ORDER BY r.run_id "
    "ON CONFLICT (plan_key) DO NOTHING;";

int merge_stage(struct store *s, int index, const char *path, int64_t shard_campaign,
                int64_t campaign_id, long long *staged, char *err, size_t errlen)
{
    sqlite3 *db = store_db(s);
    if (attach(db, path, "shard", err, errlen)) return -1;
    int rc = run_sql(db, stage_sql, index, shard_campaign, campaign_id, path,
                     "reading its runs' plan keys", err, errlen);
    *staged = sqlite3_changes64(db);
    detach(db, "shard");
    return rc;
}

int merge_prepare(struct store *s, char *err, size_t errlen)
{
    /* Every row a merge copies refers to rows the joins on its maps found in the store: the
     * foreign keys hold without a check of each row (a lookup a metric). The file is the
     * merge's own copy, renamed over OUT only when everything went: no journal on disk nor
     * sync is needed while it is written. A large cache keeps the pages being written in memory. */
    return run_sql(store_db(s),
                   "PRAGMA foreign_keys = OFF; PRAGMA journal_mode = MEMORY;"
                   "PRAGMA synchronous = OFF; PRAGMA cache_size = -262144;"
                   "PRAGMA temp_store = MEMORY; PRAGMA temp.cache_size = -262144",
                   0, 0, 0, store_path(s), "setting up the merge", err, errlen);
}

int merge_finish(struct store *s, char *err, size_t errlen)
{
    return run_sql(
        store_db(s),
        "PRAGMA foreign_keys = ON; PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL", 0, 0, 0,
        store_path(s), "ending the merge", err, errlen);
}

int merge_number(struct store *s, char *err, size_t errlen)
{
    static const char sql[] =
        "CREATE TEMP TABLE IF NOT EXISTS merge_plan ("
        "  plan_key TEXT PRIMARY KEY, shard INTEGER NOT NULL, old_id INTEGER NOT NULL,"
        "  kind INTEGER NOT NULL, position INTEGER NOT NULL) WITHOUT ROWID;"
        "DROP TABLE IF EXISTS temp.merge_id;"
        "CREATE TEMP TABLE merge_id (shard INTEGER, old_id INTEGER, new_id INTEGER NOT NULL,"
        "  PRIMARY KEY (shard, old_id)) WITHOUT ROWID;"
        "INSERT INTO temp.merge_id (shard, old_id, new_id) "
        "SELECT shard, old_id, (SELECT coalesce(max(run_id), 0) FROM main.run)"
        "       + row_number() OVER (ORDER BY kind, position, shard, old_id)"
        "  FROM temp.merge_plan;";
    return run_sql(store_db(s), sql, 0, 0, 0, store_path(s), "numbering the runs", err, errlen);
}

/* What a shard's campaign refers to, found again in the store by content (a gear, a rig by
 * its hash; a condition by its values; a source by its name), and the maps from the shard's
 * ids to the store's. */
static const char refs_sql[] =
    "DROP TABLE IF EXISTS temp.merge_gear; DROP TABLE IF EXISTS temp.merge_rig;"
    "DROP TABLE IF EXISTS temp.merge_condition; DROP TABLE IF EXISTS temp.merge_source;"
    "CREATE TEMP TABLE merge_gear (old_id INTEGER PRIMARY KEY, new_id INTEGER NOT NULL);"
    "CREATE TEMP TABLE merge_rig (old_id INTEGER PRIMARY KEY, new_id INTEGER NOT NULL);"
    "CREATE TEMP TABLE merge_condition (old_id INTEGER PRIMARY KEY, new_id INTEGER NOT NULL);"
    "CREATE TEMP TABLE merge_source (old_id INTEGER PRIMARY KEY, new_id INTEGER NOT NULL);"
    "INSERT INTO main.gear (name, content_hash, parameters, origin) "
    "SELECT name, content_hash, parameters, origin FROM shard.gear"
    " WHERE gear_id IN (SELECT gear_id FROM shard.run WHERE campaign_id = ?2"
    "                   UNION SELECT gear_id FROM shard.calibration WHERE campaign_id = ?2"
    "                   UNION SELECT calibrated_gear_id FROM shard.calibration"
    "                          WHERE campaign_id = ?2"
    "                   UNION SELECT gear_id FROM shard.orifice_design WHERE campaign_id = ?2"
    "                   UNION SELECT designed_gear_id FROM shard.orifice_design"
    "                          WHERE campaign_id = ?2)"
    " ORDER BY gear_id "
    "ON CONFLICT (content_hash) DO NOTHING;"
    "INSERT INTO temp.merge_gear SELECT sg.gear_id, mg.gear_id"
    "  FROM shard.gear sg JOIN main.gear mg ON mg.content_hash = sg.content_hash;"
    "INSERT INTO main.rig (name, content_hash, parameters, origin) "
    "SELECT name, content_hash, parameters, origin FROM shard.rig"
    " WHERE rig_id IN (SELECT rig_id FROM shard.run WHERE campaign_id = ?2) ORDER BY rig_id "
    "ON CONFLICT (content_hash) DO NOTHING;"
    "INSERT INTO temp.merge_rig SELECT sr.rig_id, mr.rig_id"
    "  FROM shard.rig sr JOIN main.rig mr ON mr.content_hash = sr.content_hash;"
    "INSERT INTO main.condition (sink_speed, lift_ratio, release_height, drop_mass, attitude,"
    "                            horizontal_speed) "
    "SELECT sink_speed, lift_ratio, release_height, drop_mass, attitude, horizontal_speed"
    "  FROM shard.condition"
    " WHERE condition_id IN (SELECT condition_id FROM shard.run WHERE campaign_id = ?2"
    "   UNION SELECT r.condition_id FROM shard.calibration_residual r"
    "          JOIN shard.calibration c USING (calibration_id) WHERE c.campaign_id = ?2"
    "   UNION SELECT x.condition_id FROM shard.calibration_sensitivity x"
    "          JOIN shard.calibration c USING (calibration_id) WHERE c.campaign_id = ?2)"
    " ORDER BY condition_id "
    "ON CONFLICT (sink_speed, lift_ratio, release_height, drop_mass, attitude,"
    "             horizontal_speed) DO NOTHING;"
    "INSERT INTO temp.merge_condition SELECT sc.condition_id, mc.condition_id"
    "  FROM shard.condition sc JOIN main.condition mc"
    "    ON mc.sink_speed = sc.sink_speed AND mc.lift_ratio = sc.lift_ratio"
    "   AND mc.release_height = sc.release_height AND mc.drop_mass = sc.drop_mass"
    "   AND mc.attitude = sc.attitude AND mc.horizontal_speed = sc.horizontal_speed;"
    "INSERT INTO main.source (name, kind, label) "
    "SELECT name, kind, label FROM shard.source"
    " WHERE source_id IN (SELECT source_id FROM shard.run WHERE campaign_id = ?2)"
    " ORDER BY source_id "
    "ON CONFLICT (name) DO NOTHING;"
    "INSERT INTO temp.merge_source SELECT ss.source_id, ms.source_id"
    "  FROM shard.source ss JOIN main.source ms ON ms.name = ss.name;"
    "INSERT INTO main.criterion (campaign_id, name, quantity, operator, limit_value, unit) "
    "SELECT ?3, name, quantity, operator, limit_value, unit FROM shard.criterion"
    " WHERE campaign_id = ?2 ORDER BY criterion_id "
    "ON CONFLICT (campaign_id, name) DO NOTHING;";

/* The staged runs of shard ?1 with their metrics, histories and verdicts. */
static const char runs_sql[] =
    "INSERT INTO main.run (run_id, campaign_id, gear_id, condition_id, source_id, label,"
    "  status, message, started_at, wall_time, rtol, steps, rhs_evals, jac_evals, root_evals,"
    "  restarts, error_test_fails, nonlin_fails, plan_key, tag, rig_id) "
    "SELECT i.new_id, ?3, g.new_id, k.new_id, src.new_id, r.label, r.status, r.message,"
    "       r.started_at, r.wall_time, r.rtol, r.steps, r.rhs_evals, r.jac_evals, r.root_evals,"
    "       r.restarts, r.error_test_fails, r.nonlin_fails, r.plan_key, r.tag, rig.new_id"
    "  FROM temp.merge_id i JOIN shard.run r ON r.run_id = i.old_id"
    "  JOIN temp.merge_gear g ON g.old_id = r.gear_id"
    "  JOIN temp.merge_condition k ON k.old_id = r.condition_id"
    "  JOIN temp.merge_source src ON src.old_id = r.source_id"
    "  LEFT JOIN temp.merge_rig rig ON rig.old_id = r.rig_id"
    " WHERE i.shard = ?1;"
    "INSERT INTO main.run_metric (run_id, @@) SELECT i.new_id, @m.@"
    "  FROM temp.merge_id i JOIN shard.run_metric m ON m.run_id = i.old_id"
    " WHERE i.shard = ?1;"
    "INSERT INTO main.metric_kind (name) SELECT name FROM shard.metric_kind"
    " WHERE position IS NULL ORDER BY name ON CONFLICT (name) DO NOTHING;"
    "INSERT INTO main.user_metric (run_id, name, value, unit) "
    "SELECT i.new_id, u.name, u.value, u.unit"
    "  FROM temp.merge_id i JOIN shard.user_metric u ON u.run_id = i.old_id"
    " WHERE i.shard = ?1;"
    "INSERT INTO main.history (run_id, samples, rate, channels, data, encoding) "
    "SELECT i.new_id, h.samples, h.rate, h.channels, h.data, h.encoding"
    "  FROM temp.merge_id i JOIN shard.history h ON h.run_id = i.old_id"
    " WHERE i.shard = ?1;"
    "INSERT INTO main.verdict (criterion_id, run_id, value, passed) "
    "SELECT mc.criterion_id, i.new_id, v.value, v.passed"
    "  FROM temp.merge_id i JOIN shard.verdict v ON v.run_id = i.old_id"
    "  JOIN shard.criterion sc ON sc.criterion_id = v.criterion_id"
    "  JOIN main.criterion mc ON mc.campaign_id = ?3 AND mc.name = sc.name"
    " WHERE i.shard = ?1 AND sc.quantity NOT GLOB 'error:*';";

/* The shard's calibrations and designs of names the merged campaign does not hold, under new
 * ids after the store's last. */
static const char calibrations_sql[] =
    "DROP TABLE IF EXISTS temp.merge_calibration;"
    "CREATE TEMP TABLE merge_calibration (old_id INTEGER PRIMARY KEY, new_id INTEGER NOT NULL);"
    "INSERT INTO temp.merge_calibration "
    "SELECT c.calibration_id, (SELECT coalesce(max(calibration_id), 0) FROM main.calibration)"
    "       + row_number() OVER (ORDER BY c.calibration_id)"
    "  FROM shard.calibration c"
    " WHERE c.campaign_id = ?2 AND NOT EXISTS (SELECT 1 FROM main.calibration x"
    "                                          WHERE x.campaign_id = ?3 AND x.name = c.name);"
    "INSERT INTO main.calibration (calibration_id, campaign_id, name, model, method, gear_id,"
    "  calibrated_gear_id, status, message, evaluations, max_evaluations, start_objective,"
    "  final_objective, started_at, wall_time, global_method, global_evaluations, noise,"
    "  condition_number, misfit, unidentified) "
    "SELECT m.new_id, ?3, c.name, c.model, c.method, g.new_id, cg.new_id, c.status, c.message,"
    "       c.evaluations, c.max_evaluations, c.start_objective, c.final_objective,"
    "       c.started_at, c.wall_time, c.global_method, c.global_evaluations, c.noise,"
    "       c.condition_number, c.misfit, c.unidentified"
    "  FROM temp.merge_calibration m JOIN shard.calibration c ON c.calibration_id = m.old_id"
    "  JOIN temp.merge_gear g ON g.old_id = c.gear_id"
    "  LEFT JOIN temp.merge_gear cg ON cg.old_id = c.calibrated_gear_id"
    " ORDER BY m.new_id;"
    "INSERT INTO main.calibration_parameter SELECT m.new_id, p.position, p.path, p.lower,"
    "       p.upper, p.start, p.final, p.prior_mean, p.prior_sd, p.sd, p.unidentified"
    "  FROM temp.merge_calibration m JOIN shard.calibration_parameter p"
    "    ON p.calibration_id = m.old_id;"
    "INSERT INTO main.calibration_correlation SELECT m.new_id, x.a, x.b, x.correlation"
    "  FROM temp.merge_calibration m JOIN shard.calibration_correlation x"
    "    ON x.calibration_id = m.old_id;"
    "INSERT INTO main.calibration_band SELECT m.new_id, k.new_id, x.role, x.metric, x.value,"
    "       x.sd"
    "  FROM temp.merge_calibration m JOIN shard.calibration_band x"
    "    ON x.calibration_id = m.old_id JOIN temp.merge_condition k ON k.old_id = x.condition_id;"
    "INSERT INTO main.calibration_iteration SELECT m.new_id, x.evaluation, x.objective,"
    "       x.parameters"
    "  FROM temp.merge_calibration m JOIN shard.calibration_iteration x"
    "    ON x.calibration_id = m.old_id;"
    "INSERT INTO main.calibration_residual SELECT m.new_id, k.new_id, x.metric, x.measured,"
    "       x.computed, x.weight, x.relative_error"
    "  FROM temp.merge_calibration m JOIN shard.calibration_residual x"
    "    ON x.calibration_id = m.old_id JOIN temp.merge_condition k ON k.old_id = x.condition_id;"
    "INSERT INTO main.calibration_sensitivity SELECT m.new_id, k.new_id, x.metric, x.parameter,"
    "       x.derivative, x.elasticity"
    "  FROM temp.merge_calibration m JOIN shard.calibration_sensitivity x"
    "    ON x.calibration_id = m.old_id JOIN temp.merge_condition k ON k.old_id = x.condition_id;"
    "INSERT INTO main.orifice_design (campaign_id, name, goal, gear_id, designed_gear_id,"
    "  feasible, converged, stopped, message, evaluations, start_objective, final_objective,"
    "  stroke_limit, load_factor_limit, rebound_limit, start_stroke_margin,"
    "  start_load_factor_margin, start_rebound_margin, stroke_margin, load_factor_margin,"
    "  rebound_margin, started_at, wall_time) "
    "SELECT ?3, d.name, d.goal, g.new_id, dg.new_id, d.feasible, d.converged, d.stopped,"
    "       d.message, d.evaluations, d.start_objective, d.final_objective, d.stroke_limit,"
    "       d.load_factor_limit, d.rebound_limit, d.start_stroke_margin,"
    "       d.start_load_factor_margin, d.start_rebound_margin, d.stroke_margin,"
    "       d.load_factor_margin, d.rebound_margin, d.started_at, d.wall_time"
    "  FROM shard.orifice_design d JOIN temp.merge_gear g ON g.old_id = d.gear_id"
    "  LEFT JOIN temp.merge_gear dg ON dg.old_id = d.designed_gear_id"
    " WHERE d.campaign_id = ?2 AND NOT EXISTS (SELECT 1 FROM main.orifice_design x"
    "                                          WHERE x.campaign_id = ?3 AND x.name = d.name)"
    " ORDER BY d.design_id;";

/* Steps sql (?1 bound to the shard's index, ?2 where it has one to DROP_NCHANNELS), which
 * finds the first damaged row of shard index: said into err by say, or an error of the
 * database naming what was checked. Returns 0 when it finds none, or -1. */
static int check_shard(sqlite3 *db, const char *sql, int index, const char *path, const char *what,
                       void (*say)(sqlite3_stmt *st, const char *path, char *err, size_t errlen),
                       char *err, size_t errlen)
{
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db, sql, -1, &st, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_bind_int(st, 1, index);
        if (sqlite3_bind_parameter_count(st) >= 2) sqlite3_bind_int(st, 2, DROP_NCHANNELS);
        rc = sqlite3_step(st);
    }
    if (rc == SQLITE_ROW)
        say(st, path, err, errlen);
    else if (rc != SQLITE_DONE)
        snprintf(err, errlen, "%s: checking %s: %s", path, what, sqlite3_errmsg(db));
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : -1;
}

/* A staged run of shard ?1 the copy left out (it refers to a gear, condition or source the
 * shard does not hold: a store edited by hand). */
static const char left_out_sql[] =
    "SELECT r.run_id, r.plan_key, r.gear_id, r.condition_id, r.source_id"
    "  FROM temp.merge_id i JOIN shard.run r ON r.run_id = i.old_id"
    " WHERE i.shard = ?1 AND NOT EXISTS (SELECT 1 FROM main.run m WHERE m.run_id = i.new_id)"
    " ORDER BY r.run_id LIMIT 1";

static void say_left_out(sqlite3_stmt *st, const char *path, char *err, size_t errlen)
{
    snprintf(err, errlen,
             "%s: run %lld (%.60s...) refers to a gear, condition or source it does not hold "
             "(gear %lld, condition %lld, source %lld): the store is damaged",
             path, (long long)sqlite3_column_int64(st, 0), (const char *)sqlite3_column_text(st, 1),
             (long long)sqlite3_column_int64(st, 2), (long long)sqlite3_column_int64(st, 3),
             (long long)sqlite3_column_int64(st, 4));
}

/* SQL droptest_compact_decodes(data, samples, channels): 0 when a compact history's blob is
 * not samples samples of channels channels (cut short, trailing bytes, a value out of range:
 * what the store's reader refuses in histcodec_decode), else 1 (also for arguments the header
 * checks refuse). It walks the blob; nothing is decoded into memory. */
static void compact_decodes(sqlite3_context *ctx, int argc, sqlite3_value **argv)
{
    (void)argc;
    const unsigned char *b = sqlite3_value_blob(argv[0]);
    size_t len = (size_t)sqlite3_value_bytes(argv[0]);
    sqlite3_int64 n = sqlite3_value_int64(argv[1]);
    int nch = sqlite3_value_int(argv[2]);
    char why[160];
    if (n < 0 || nch < 1 || nch > DROP_NCHANNELS) {
        sqlite3_result_int(ctx, 1);
        return;
    }
    sqlite3_result_int(ctx, histcodec_check(b, len, (size_t)n, nch, why, sizeof why) == 0);
}

/* A staged run of shard ?1 whose time history its bytes cannot hold (what store_get_history
 * refuses: its channels not a list of 1 to ?2 names, binary64 shorter than 8 bytes a sample a
 * channel, a compact one that does not decode to its samples: cut by a byte, or longer). */
static const char damaged_history_sql[] =
    "WITH h AS (SELECT i.old_id, h.samples, length(h.data) AS bytes, h.encoding, h.data,"
    "  CASE WHEN json_valid(h.channels) AND json_type(h.channels) = 'array'"
    "       THEN json_array_length(h.channels) ELSE 0 END AS channels"
    "  FROM temp.merge_id i JOIN shard.history h ON h.run_id = i.old_id WHERE i.shard = ?1)"
    "SELECT h.old_id, r.plan_key, h.samples, h.channels, h.bytes, h.encoding"
    "  FROM h JOIN shard.run r ON r.run_id = h.old_id"
    " WHERE h.channels NOT BETWEEN 1 AND ?2 OR h.samples < 0"
    "    OR CASE h.encoding WHEN 'f64' THEN h.bytes / 8 / h.channels < h.samples"
    "                       ELSE NOT droptest_compact_decodes(h.data, h.samples, h.channels) END"
    " ORDER BY h.old_id LIMIT 1";

static void say_damaged_history(sqlite3_stmt *st, const char *path, char *err, size_t errlen)
{
    snprintf(err, errlen,
             "%s: run %lld (%.60s...): a damaged time history: %lld bytes (%s) cannot hold %lld "
             "samples of %d channels: the store is damaged",
             path, (long long)sqlite3_column_int64(st, 0), (const char *)sqlite3_column_text(st, 1),
             (long long)sqlite3_column_int64(st, 4), (const char *)sqlite3_column_text(st, 5),
             (long long)sqlite3_column_int64(st, 2), sqlite3_column_int(st, 3));
}

/* sql with each "shard." (the attached shard's schema) made schema's, malloc'd; NULL: out of
 * memory. */
static char *in_schema(const char *sql, const char *schema)
{
    static const char name[] = "shard.";
    size_t n = 0, len = strlen(schema);
    for (const char *p = strstr(sql, name); p; p = strstr(p + 1, name))
        n++;
    char *out = malloc(strlen(sql) + n * (len + 1) + 1), *w = out;
    if (!out) return NULL;
    for (const char *p = sql;;) {
        const char *at = strstr(p, name);
        if (!at) {
            strcpy(w, p);
            return out;
        }
        memcpy(w, p, (size_t)(at - p));
        w += at - p;
        w += sprintf(w, "%s.", schema);
        p = at + sizeof name - 1;
    }
}

/* Shard index's copy (merge_copy), its file attached as schema. */
static int copy_one(sqlite3 *db, const char *schema, int index, const char *path,
                    int64_t shard_campaign, int64_t campaign_id, char *err, size_t errlen)
{
    const char *const sql[] = {damaged_history_sql, refs_sql, runs_sql, left_out_sql,
                               calibrations_sql};
    char *own[5] = {NULL};
    int rc = 0;
    for (int i = 0; i < 5 && rc == 0; i++)
        if (!(own[i] = in_schema(sql[i], schema))) rc = -1;
    char *runs = own[2] ? store_metric_sql(own[2]) : NULL;
    if (rc || !runs) {
        snprintf(err, errlen, "%s: out of memory", path);
        rc = -1;
    }
    if (rc == 0)
        rc = check_shard(db, own[0], index, path, "its time histories", say_damaged_history, err,
                         errlen) ||
             run_sql(db, own[1], index, shard_campaign, campaign_id, path,
                     "copying its gears, rigs, conditions, sources and criteria", err, errlen) ||
             run_sql(db, runs, index, shard_campaign, campaign_id, path,
                     "copying its runs, metrics, histories and verdicts", err, errlen) ||
             check_shard(db, own[3], index, path, "its runs", say_left_out, err, errlen) ||
             run_sql(db, own[4], index, shard_campaign, campaign_id, path,
                     "copying its calibrations and designs", err, errlen);
    for (int i = 0; i < 5; i++)
        free(own[i]);
    free(runs);
    return rc ? -1 : 0;
}

int merge_copy(struct store *s, int first, int n, const char *const *paths,
               const int64_t *shard_campaigns, int64_t campaign_id, char *err, size_t errlen)
{
    sqlite3 *db = store_db(s);
    char schema[MERGE_GROUP][16];
    int attached = 0, rc = 0;
    if (n < 1 || n > MERGE_GROUP) {
        snprintf(err, errlen, "merge_copy: %d shards at once, 1 to %d", n, MERGE_GROUP);
        return -1;
    }
    for (; attached < n && rc == 0; attached++) {
        snprintf(schema[attached], sizeof schema[attached], "shard%d", attached + 1);
        if ((rc = attach(db, paths[attached], schema[attached], err, errlen))) break;
    }
    if (rc == 0)
        /* deferred: the store (the merge's own file) is locked for writing as it is first
         * written, the shards only for reading (BEGIN IMMEDIATE would lock each attached file
         * for writing, and one shard named twice against itself) */
        rc = run_sql(db, "BEGIN", 0, 0, 0, paths[0], "starting the merge", err, errlen);
    if (rc == 0 && sqlite3_create_function(db, "droptest_compact_decodes", 3,
                                           SQLITE_UTF8 | SQLITE_DETERMINISTIC, NULL,
                                           compact_decodes, NULL, NULL) != SQLITE_OK) {
        snprintf(err, errlen, "%s: checking its time histories: %s", paths[0], sqlite3_errmsg(db));
        rc = -1;
    }
    for (int i = 0; i < n && rc == 0; i++)
        rc = copy_one(db, schema[i], first + i, paths[i], shard_campaigns[i], campaign_id, err,
                      errlen);
    if (rc == 0)
        rc = run_sql(db, "COMMIT", 0, 0, 0, paths[n - 1], "committing the merge", err, errlen);
    if (rc) sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    for (int i = 0; i < attached; i++)
        detach(db, schema[i]);
    return rc ? -1 : 0;
}

int merge_unjudge(struct store *s, int64_t campaign_id, char *err, size_t errlen)
{
    static const char sql[] =
        "DELETE FROM main.verdict WHERE criterion_id IN (SELECT criterion_id FROM main.criterion"
        "  WHERE campaign_id = ?3 AND quantity GLOB 'error:*');"
        "DELETE FROM main.comparison WHERE candidate_run_id IN (SELECT run_id FROM main.run"
        "  WHERE campaign_id = ?3);";
    return run_sql(store_db(s), sql, 0, 0, campaign_id, store_path(s), "clearing the comparisons",
                   err, errlen);
}

int merge_count(struct store *s, int64_t campaign_id, struct merge_counts *c, char *err,
                size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db,
                                "SELECT count(*) FILTER (WHERE plan_key GLOB 'run#*'),"
                                "       count(*) FILTER (WHERE plan_key GLOB 'measured#*'),"
                                "       count(*) FILTER (WHERE status = 'failed')"
                                "  FROM run WHERE campaign_id = ?1",
                                -1, &st, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_bind_int64(st, 1, campaign_id);
        rc = sqlite3_step(st);
    }
    if (rc == SQLITE_ROW) {
        c->planned = sqlite3_column_int64(st, 0);
        c->measured = sqlite3_column_int64(st, 1);
        c->failed = sqlite3_column_int64(st, 2);
    } else
        snprintf(err, errlen, "%s: counting the runs: %s", store_path(s), sqlite3_errmsg(db));
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : -1;
}

int merge_set_parameters(struct store *s, int64_t campaign_id, const char *parameters, char *err,
                         size_t errlen)
{
    sqlite3 *db = store_db(s);
    if (step_text(db, "UPDATE campaign SET parameters = ?1 WHERE campaign_id = ?2", parameters,
                  campaign_id) == SQLITE_DONE)
        return 0;
    snprintf(err, errlen, "%s: setting the campaign's parameters: %s", store_path(s),
             sqlite3_errmsg(db));
    return -1;
}

int merge_snapshot(struct store *s, const char *to, char *err, size_t errlen)
{
    sqlite3 *db = store_db(s);
    if (step_text(db, "VACUUM INTO ?1", to, 0) == SQLITE_DONE) return 0;
    snprintf(err, errlen, "%s: copying it to %s: %s", store_path(s), to, sqlite3_errmsg(db));
    return -1;
}

int merge_new_file(const char *path, char *err, size_t errlen)
{
    sqlite3 *db = NULL;
    int rc = sqlite3_open_v2(path, &db, SQLITE_OPEN_READWRITE, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_exec(db, "PRAGMA page_size = 16384; VACUUM", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        snprintf(err, errlen, "%s: setting its page size: %s", path,
                 db ? sqlite3_errmsg(db) : "out of memory");
    sqlite3_close(db);
    return rc == SQLITE_OK ? 0 : -1;
}
