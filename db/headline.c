#include "headline.h"

#include "store_raw.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Every Tables 3-4 figure of every model row against the measured (bench) row at its
 * condition, largest first (the errors are table34_error's, the paper's |c - r| / |r|). */
static const char sql_largest[] =
    "WITH e AS MATERIALIZED (SELECT * FROM table34_error WHERE campaign_id = ?1 "
    "AND candidate_kind = 'model' AND reference_kind IN ('measured', 'bench')) "
    "SELECT metric, candidate_label, reference_label, sink_speed, lift_ratio, err FROM ("
    "SELECT 'max_cg_displacement' AS metric, candidate_label, reference_label, sink_speed, "
    "lift_ratio, max_cg_displacement_error AS err FROM e UNION ALL "
    "SELECT 'max_stroke', candidate_label, reference_label, sink_speed, lift_ratio, "
    "max_stroke_error FROM e UNION ALL "
    "SELECT 'max_tire_force', candidate_label, reference_label, sink_speed, lift_ratio, "
    "max_tire_force_error FROM e UNION ALL "
    "SELECT 'system_energy', candidate_label, reference_label, sink_speed, lift_ratio, "
    "system_energy_error FROM e UNION ALL "
    "SELECT 'strut_energy', candidate_label, reference_label, sink_speed, lift_ratio, "
    "strut_energy_error FROM e) WHERE err IS NOT NULL "
    "ORDER BY err DESC, sink_speed, lift_ratio, metric LIMIT 1";

static const char sql_verdicts[] =
    "SELECT coalesce(sum(v.passed), 0), coalesce(sum(1 - v.passed), 0) FROM verdict v "
    "JOIN run r USING (run_id) WHERE r.campaign_id = ?1";

static int query(struct store *s, const char *sql, int64_t campaign_id, sqlite3_stmt **st,
                 char *err, size_t errlen)
{
    if (sqlite3_prepare_v2(store_db(s), sql, -1, st, NULL) != SQLITE_OK) {
        snprintf(err, errlen, "%s: reading the largest disagreement: %s", store_path(s),
                 sqlite3_errmsg(store_db(s)));
        return -1;
    }
    sqlite3_bind_int64(*st, 1, campaign_id);
    return 0;
}

int headline_find(struct store *s, int64_t campaign_id, struct headline *h, char *err,
                  size_t errlen)
{
    memset(h, 0, sizeof *h);
    sqlite3_stmt *st;
    if (query(s, sql_largest, campaign_id, &st, err, errlen)) return -1;
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        h->found = 1;
        snprintf(h->metric, sizeof h->metric, "%s", (const char *)sqlite3_column_text(st, 0));
        snprintf(h->model, sizeof h->model, "%s", (const char *)sqlite3_column_text(st, 1));
        snprintf(h->measured, sizeof h->measured, "%s", (const char *)sqlite3_column_text(st, 2));
        h->sink = sqlite3_column_double(st, 3);
        h->lift = sqlite3_column_double(st, 4);
        h->error = sqlite3_column_double(st, 5);
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
        snprintf(err, errlen, "%s: reading the largest disagreement: %s", store_path(s),
                 sqlite3_errmsg(store_db(s)));
        return -1;
    }
    if (query(s, sql_verdicts, campaign_id, &st, err, errlen)) return -1;
    rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        h->passed = sqlite3_column_int64(st, 0);
        h->failed = sqlite3_column_int64(st, 1);
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW) {
        snprintf(err, errlen, "%s: counting the verdicts: %s", store_path(s),
                 sqlite3_errmsg(store_db(s)));
        return -1;
    }
    return 0;
}

char *headline_text(const struct headline *h, int counts, enum units_system sys, char *buf,
                    size_t n)
{
    struct units_display v = units_display("m/s", sys);
    int len =
        counts ? snprintf(buf, n, "criteria: %lld passed, %lld failed; ", h->passed, h->failed) : 0;
    if (len < 0 || (size_t)len >= n) return buf;
    if (!h->found)
        snprintf(buf + len, n - (size_t)len, "no model row shares a condition with a measured row");
    else
        snprintf(buf + len, n - (size_t)len,
                 "largest disagreement with the measured row: %s at V_s = %g %s, N = %g: %s "
                 "%.2f %% from %s",
                 h->metric, h->sink * v.scale, v.unit, h->lift, h->model, 100.0 * h->error,
                 h->measured);
    return buf;
}
