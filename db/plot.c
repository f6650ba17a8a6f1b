#include "plot.h"

#include "store_raw.h"

#include <sys/stat.h>
#include <sys/statvfs.h>

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "outfile.h"
#include "report_units.h"

static const char *const kind_names[PLOT_KIND_COUNT] = {
    [PLOT_LOAD_STROKE] = "load-stroke",
    [PLOT_TIME] = "time",
    [PLOT_SWEEP] = "sweep",
    [PLOT_CONTOUR] = "contour",
};

const char *plot_kind_name(enum plot_kind k)
{
    return k >= 0 && k < PLOT_KIND_COUNT ? kind_names[k] : "?";
}

int plot_kind_parse(const char *name, enum plot_kind *k)
{
    for (int i = 0; i < PLOT_KIND_COUNT; i++) {
        if (strcmp(name, kind_names[i]) == 0) {
            *k = (enum plot_kind)i;
            return 0;
        }
    }
    return -1;
}

/* ---- what is drawn: series of points, gathered from the store ------------------------- */

struct series {
    char label[256];
    char source[256];  /* its source's label and its own: "Drop simulation (planned)" */
    double sink, lift; /* its condition */
    size_t n;
    double *x, *y;   /* first panel (or the only one), printed units */
    double *x2, *y2; /* load-stroke's second panel */
    double **ys;     /* time: one array per channel */
};

struct figure {
    struct series s[PLOT_MAX_RUNS];
    int n;
    char title[320];
    char xlabel[128], ylabel[128], x2label[128], y2label[128];
    char xname[64], yname[96]; /* the sweep's quantities, for the title */
    char ylabels[PLOT_MAX_CHANNELS][128];
    int nchannels;
    int points;           /* draw a symbol at each point (sweeps) */
    int sweep;            /* a sweep or a contour: the window is the values' own range */
    double *gx, *gy, *gz; /* contour: the grid's axes and values gz[i * gny + j] (NAN: none) */
    int gnx, gny;
    char zlabel[128];
};

static void figure_free(struct figure *f)
{
    for (int i = 0; i < f->n; i++) {
        free(f->s[i].x);
        free(f->s[i].y);
        free(f->s[i].x2);
        free(f->s[i].y2);
        if (f->s[i].ys)
            for (int c = 0; c < f->nchannels; c++)
                free(f->s[i].ys[c]);
        free(f->s[i].ys);
    }
    free(f->gx);
    free(f->gy);
    free(f->gz);
    f->gx = f->gy = f->gz = NULL;
    f->n = 0;
}

static int db_fail(struct store *s, const char *what, char *err, size_t errlen)
{
    snprintf(err, errlen, "%s: %s: %s", store_path(s), what, sqlite3_errmsg(store_db(s)));
    return -1;
}

static const char sql_campaign_id[] =
    "SELECT campaign_id FROM campaign WHERE ?1 IS NULL OR "
    "name = ?1 ORDER BY started_at DESC, campaign_id DESC LIMIT 1";

/* The campaign's id: the latest execution of that name, or the latest campaign. */
static int campaign_id(struct store *s, const char *name, int64_t *id, char *err, size_t errlen)
{
    sqlite3_stmt *st;
    /* SELECT campaign_id FROM campaign WHERE ?1 IS NULL OR name = ?1 ... LIMIT 1 */
    if (sqlite3_prepare_v2(store_db(s), sql_campaign_id, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "finding the campaign", err, errlen);
    if (name) sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) *id = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW) return 0;
    if (rc != SQLITE_DONE) return db_fail(s, "finding the campaign", err, errlen);
    if (name)
        snprintf(err, errlen, "%s: no campaign named '%s'", store_path(s), name);
    else
        snprintf(err, errlen, "%s: no campaign", store_path(s));
    return -1;
}

/* The latest successful run of each source, label and condition of the campaign: what its
 * reports show. The paper's order: theoretical, rig, then the rest by name. */
#define LATEST_RUNS LATEST_RUNS_FROM LATEST_RUNS_WHERE
#define LATEST_RUNS_FROM                                                                           \
    "FROM run r JOIN condition c USING (condition_id) JOIN source s USING (source_id) "
#define LATEST_RUNS_WHERE                                                                          \
    "WHERE r.campaign_id = ?1 AND r.status = 'ok' "                                                \
    "AND (?2 IS NULL OR abs(c.sink_speed - ?2) < 1e-9) "                                           \
    "AND (?3 IS NULL OR abs(c.lift_ratio - ?3) < 1e-9) "                                           \
    "AND r.run_id = (SELECT max(r2.run_id) FROM run r2 WHERE r2.campaign_id = r.campaign_id "      \
    "AND r2.condition_id = r.condition_id AND r2.source_id = r.source_id "                         \
    "AND r2.label IS r.label AND r2.status = 'ok') "
#define SOURCE_ORDER                                                                               \
    "CASE s.kind WHEN 'model' THEN 0 WHEN 'bench' THEN 1 WHEN 'measured' THEN 2 ELSE 3 END, "      \
    "CASE s.name WHEN 'theoretical' THEN 0 WHEN 'rig' THEN 1 ELSE 2 END, s.name, r.label"

static const char sql_campaign_runs[] =
    "SELECT r.run_id " LATEST_RUNS "AND EXISTS (SELECT 1 FROM history h WHERE h.run_id = r.run_id) "
    "ORDER BY c.sink_speed, c.lift_ratio, " SOURCE_ORDER;

static int campaign_runs(struct store *s, const struct plot_request *rq, int64_t *runs, int *n,
                         char *err, size_t errlen)
{
    int64_t cid = rq->campaign_id;
    if (!cid && campaign_id(s, rq->campaign, &cid, err, errlen)) return -1;
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_campaign_runs, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "finding the runs", err, errlen);
    sqlite3_bind_int64(st, 1, cid);
    if (isfinite(rq->sink)) sqlite3_bind_double(st, 2, rq->sink);
    if (isfinite(rq->sink) && isfinite(rq->lift)) sqlite3_bind_double(st, 3, rq->lift);
    int rc;
    *n = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW && *n < PLOT_MAX_RUNS)
        runs[(*n)++] = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) return db_fail(s, "finding the runs", err, errlen);
    if (*n == 0) {
        char at[64] = "";
        if (isfinite(rq->sink)) snprintf(at, sizeof at, " at %g m/s", rq->sink);
        snprintf(err, errlen, "%s: campaign '%s' has no run with a stored time history%s",
                 store_path(s), rq->campaign ? rq->campaign : "(latest)", at);
        return PLOT_NOTHING;
    }
    return 0;
}

/* "Drop simulation (planned)": a source's label and a run's own, when it has one of its own. */
static void source_label(char *out, size_t n, const char *source, const char *own)
{
    if (own && *own && strcmp(own, source) != 0)
        snprintf(out, n, "%s (%s)", source, own);
    else
        snprintf(out, n, "%s", source);
}

static const char sql_run_label[] =
    "SELECT s.label, r.label, c.sink_speed, c.lift_ratio, "
    "(SELECT value FROM metric m WHERE m.run_id = r.run_id AND m.name = 'time_contact') "
    "FROM run r JOIN source s USING (source_id) JOIN condition c USING (condition_id) "
    "WHERE r.run_id = ?1";

/* A run's source label, condition and contact time, into the series. */
static int run_label(struct store *s, int64_t run, struct series *out, double *t_contact, char *err,
                     size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_run_label, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the run", err, errlen);
    sqlite3_bind_int64(st, 1, run);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        source_label(out->source, sizeof out->source, (const char *)sqlite3_column_text(st, 0),
                     (const char *)sqlite3_column_text(st, 1));
        out->sink = sqlite3_column_double(st, 2);
        out->lift = sqlite3_column_double(st, 3);
        *t_contact = sqlite3_column_type(st, 4) == SQLITE_NULL ? 0.0 : sqlite3_column_double(st, 4);
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW) return 0;
    if (rc != SQLITE_DONE) return db_fail(s, "reading the run", err, errlen);
    snprintf(err, errlen, "%s: no run %lld", store_path(s), (long long)run);
    return -1;
}

static int channel_index(const char *name)
{
    for (int c = 0; c < DROP_NCHANNELS; c++)
        if (strcmp(drop_channels[c].name, name) == 0) return c;
    return -1;
}

/* "Strut force / kN": a quantity and the unit it prints in. */
static void axis_label(char *out, size_t n, const char *quantity, const char *si_unit)
{
    struct display d = display_unit(si_unit);
    const char *unit = *d.unit ? d.unit : strcmp(si_unit, "1") == 0 ? "" : si_unit;
    snprintf(out, n, "%s%s%s", quantity, *unit ? " / " : "", unit);
}

/* A channel's samples after contact, scaled to its printed unit, into a new array. */
static double *channel_values(const struct drop_history *h, int ch, size_t first, size_t n)
{
    double *v = malloc((n ? n : 1) * sizeof *v);
    if (!v) return NULL;
    double scale = display_unit(drop_channels[ch].unit).scale;
    for (size_t i = 0; i < n; i++)
        v[i] = h->data[(first + i) * (size_t)h->nch + (size_t)ch] * scale;
    return v;
}

static int gather_histories(struct store *s, const struct plot_request *rq, struct figure *f,
                            char *err, size_t errlen)
{
    int64_t runs[PLOT_MAX_RUNS];
    int nruns = rq->nruns;
    if (rq->runs) {
        if (nruns > PLOT_MAX_RUNS) {
            snprintf(err, errlen, "%d runs: at most %d in one plot", nruns, PLOT_MAX_RUNS);
            return -1;
        }
        memcpy(runs, rq->runs, (size_t)nruns * sizeof *runs);
    } else {
        int rc = campaign_runs(s, rq, runs, &nruns, err, errlen);
        if (rc) return rc;
    }
    int chans[PLOT_MAX_CHANNELS];
    static const char *const default_channels[] = {"strut_force", "tire_force", "lift"};
    const char *const *names = rq->channels ? rq->channels : default_channels;
    int nch = rq->channels ? rq->nchannels : 3;
    if (rq->kind == PLOT_TIME) {
        if (nch < 1 || nch > PLOT_MAX_CHANNELS) {
            snprintf(err, errlen, "%d channels: expected 1 to %d", nch, PLOT_MAX_CHANNELS);
            return -1;
        }
        for (int c = 0; c < nch; c++) {
            chans[c] = channel_index(names[c]);
            if (chans[c] < 0) {
                snprintf(err, errlen, "unknown channel '%s' (docs/cli.md lists them)", names[c]);
                return -1;
            }
            char q[96];
            snprintf(q, sizeof q, "%s", drop_channels[chans[c]].name);
            for (char *p = q; *p; p++)
                if (*p == '_') *p = ' ';
            q[0] = (char)(q[0] >= 'a' && q[0] <= 'z' ? q[0] - 32 : q[0]);
            axis_label(f->ylabels[c], sizeof f->ylabels[c], q, drop_channels[chans[c]].unit);
        }
        f->nchannels = nch;
    }
    const char *skipped = NULL;
    for (int i = 0; i < nruns; i++) {
        struct series *sr = &f->s[f->n];
        double t_contact;
        if (run_label(s, runs[i], sr, &t_contact, err, errlen)) return -1;
        struct drop_history h = {0};
        int got;
        if (store_get_history(s, runs[i], &h, &got, err, errlen)) return -1;
        /* from contact on: a drop from a release height falls first */
        size_t first = 0;
        while (first < h.n && h.data[first * (size_t)h.nch + DROP_CH_TIME] < t_contact - 1e-12)
            first++;
        size_t n = h.n - first;
        if (rq->kind == PLOT_LOAD_STROKE) {
            /* the impact: compression and rebound until the tire leaves the platform */
            size_t k = 0;
            int loaded = 0;
            for (; k < n; k++) {
                double ft = h.data[(first + k) * (size_t)h.nch + DROP_CH_TIRE_FORCE];
                if (ft > 0.0) loaded = 1;
                if (loaded && !(ft > 0.0)) {
                    k++;
                    break;
                }
            }
            n = k;
        }
        f->n++;
        sr->n = n;
        if (rq->kind == PLOT_LOAD_STROKE) {
            sr->x = channel_values(&h, DROP_CH_STROKE, first, n);
            sr->y = channel_values(&h, DROP_CH_STRUT_FORCE, first, n);
            sr->x2 = channel_values(&h, DROP_CH_CG_DISPLACEMENT, first, n);
            sr->y2 = channel_values(&h, DROP_CH_TIRE_FORCE, first, n);
        } else {
            /* from contact, so that a bench drop's record (from its release) and a model run
             * (from touchdown) share their time axis */
            sr->x = channel_values(&h, DROP_CH_TIME, first, n);
            for (size_t k = 0; sr->x && k < n; k++)
                sr->x[k] -= t_contact;
            sr->ys = calloc((size_t)nch, sizeof *sr->ys);
            for (int c = 0; sr->ys && c < nch; c++)
                sr->ys[c] = channel_values(&h, chans[c], first, n);
        }
        int missing = 0;
        if (rq->kind == PLOT_TIME)
            for (int c = 0; c < nch; c++)
                for (size_t k = 0; sr->ys && sr->ys[c] && k < n; k++)
                    if (isnan(sr->ys[c][k])) missing = c + 1;
        free(h.data);
        if (!sr->x || (rq->kind == PLOT_LOAD_STROKE ? !sr->y || !sr->x2 || !sr->y2 : !sr->ys)) {
            snprintf(err, errlen, "out of memory for run %lld's history", (long long)runs[i]);
            return -1;
        }
        if (missing && rq->runs) { /* a run asked for by its id: said */
            snprintf(err, errlen, "%s: run %lld did not record channel '%s' (a rig-model channel)",
                     store_path(s), (long long)runs[i], names[missing - 1]);
            return -1;
        }
        if (missing) { /* a campaign's run without the channel (a two-mass run): left out */
            free(sr->x);
            for (int c = 0; c < nch; c++)
                free(sr->ys[c]);
            free(sr->ys);
            memset(sr, 0, sizeof *sr);
            f->n--;
            skipped = names[missing - 1];
        }
    }
    if (f->n == 0) {
        snprintf(err, errlen, "%s: no run of campaign '%s' recorded channel '%s'", store_path(s),
                 rq->campaign ? rq->campaign : "(latest)", skipped ? skipped : "?");
        return PLOT_NOTHING;
    }
    if (rq->kind == PLOT_LOAD_STROKE) {
        axis_label(f->xlabel, sizeof f->xlabel, "Stroke", "m");
        axis_label(f->ylabel, sizeof f->ylabel, "Strut force", "N");
        axis_label(f->x2label, sizeof f->x2label, "CG displacement", "m");
        axis_label(f->y2label, sizeof f->y2label, "Tire vertical force", "N");
    } else {
        axis_label(f->xlabel, sizeof f->xlabel, "Time from contact", "s");
    }
    return 0;
}

/* The variables a campaign can sweep, and their units: the columns of sql_swept. */
const struct plot_var plot_vars[PLOT_NVARS] = {
    {"sink_speed", "m/s", "Sink speed"},
    {"lift_ratio", "1", "Lift ratio N"},
    {"attitude", "rad", "Attitude"},
    {"horizontal_speed", "m/s", "Horizontal speed"},
    {"drop_mass", "kg", "Drop mass"},
    {"gear", NULL, "Gear"},
    {"rig", NULL, "Rig"},
    {"source", NULL, "Source"},
};

static const char sql_swept[] =
    "SELECT count(DISTINCT c.sink_speed), count(DISTINCT c.lift_ratio), "
    "count(DISTINCT c.attitude), count(DISTINCT c.horizontal_speed), count(DISTINCT c.drop_mass), "
    "count(DISTINCT r.gear_id), count(DISTINCT r.rig_id), count(DISTINCT r.source_id), count(*) "
    "FROM run r JOIN condition c USING (condition_id) "
    "WHERE r.campaign_id = ?1 AND r.status = 'ok'";

int plot_swept(struct store *s, int64_t campaign_id, long long counts[PLOT_NVARS], long long *runs,
               char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_swept, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the swept variables", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    int rc = sqlite3_step(st);
    for (int i = 0; i < PLOT_NVARS; i++)
        counts[i] = rc == SQLITE_ROW ? sqlite3_column_int64(st, i) : 0;
    *runs = rc == SQLITE_ROW ? sqlite3_column_int64(st, PLOT_NVARS) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : db_fail(s, "reading the swept variables", err, errlen);
}

static int numeric_var(const char *name)
{
    for (int i = 0; name && i < PLOT_NUMERIC_VARS; i++)
        if (strcmp(name, plot_vars[i].name) == 0) return i;
    return -1;
}

/* The sweep's rows: the runs the reports show (every condition: ?2 and ?3 unbound) of the
 * campaign's first source, with the metric ?4; the column names come from plot_vars, never
 * from the caller. */
static void sweep_sql(char *sql, size_t n, int ax, int group)
{
    const char *g = group >= 0 ? plot_vars[group].name : "sink_speed";
    snprintf(sql, n,
             "SELECT s.label, r.label, c.%s, m.value, c.%s " LATEST_RUNS_FROM
             "JOIN metric m ON m.run_id = r.run_id AND m.name = ?4 " LATEST_RUNS_WHERE
             "%s ORDER BY " SOURCE_ORDER ", c.%s, c.%s",
             plot_vars[ax].name, g,
             group >= 0 ? "AND r.source_id = (SELECT r3.source_id FROM run r3 WHERE "
                          "r3.campaign_id = ?1 AND r3.status = 'ok' ORDER BY r3.run_id LIMIT 1)"
                        : "",
             g, plot_vars[ax].name);
}

/* The distinct values of a variable among the campaign's successful runs, ascending. */
static void values_sql(char *sql, size_t n, int v)
{
    snprintf(sql, n,
             "SELECT DISTINCT c.%s FROM run r JOIN condition c USING (condition_id) "
             "WHERE r.campaign_id = ?1 AND r.status = 'ok' ORDER BY 1",
             plot_vars[v].name);
}

/* Up to `most` of the values of variable v, evenly chosen from the first to the last. */
static int chosen_values(struct store *s, int64_t cid, int v, int most, double *out, int *n,
                         char *err, size_t errlen)
{
    char sql[512];
    values_sql(sql, sizeof sql, v);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading a swept variable", err, errlen);
    sqlite3_bind_int64(st, 1, cid);
    double *all = NULL;
    size_t cnt = 0, cap = 0;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (cnt == cap) {
            cap = cap ? 2 * cap : 64;
            double *p = realloc(all, cap * sizeof *p);
            if (!p) break;
            all = p;
        }
        all[cnt++] = sqlite3_column_double(st, 0);
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        free(all);
        return rc == SQLITE_ROW ? (snprintf(err, errlen, "out of memory for a sweep"), -1)
                                : db_fail(s, "reading a swept variable", err, errlen);
    }
    *n = 0;
    for (int i = 0; i < most && cnt; i++) {
        size_t k = cnt <= (size_t)most ? (size_t)i : (size_t)i * (cnt - 1) / (size_t)(most - 1);
        if (k >= cnt) break;
        if (*n == 0 || out[*n - 1] != all[k]) out[(*n)++] = all[k];
    }
    free(all);
    return 0;
}

static int find_value(const double *v, int n, double x)
{
    for (int i = 0; i < n; i++)
        if (v[i] == x) return i;
    return -1;
}

static int gather_sweep(struct store *s, const struct plot_request *rq, struct figure *f, char *err,
                        size_t errlen)
{
    const char *metric = rq->metric ? rq->metric : "max_tire_force";
    const char *x = rq->x ? rq->x : "sink_speed";
    int m = metrics_find(metric), ax = numeric_var(x), group = numeric_var(rq->group);
    if (m < 0) {
        snprintf(err, errlen, "unknown metric '%s' (docs/metrics.md lists them)", metric);
        return -1;
    }
    if (ax < 0 || (rq->group && group < 0)) {
        snprintf(err, errlen,
                 "unknown condition variable '%s': expected sink_speed, lift_ratio, attitude, "
                 "horizontal_speed or drop_mass",
                 ax < 0 ? x : rq->group);
        return -1;
    }
    int64_t cid = rq->campaign_id;
    if (!cid && campaign_id(s, rq->campaign, &cid, err, errlen)) return -1;
    long long counts[PLOT_NVARS], runs;
    if (plot_swept(s, cid, counts, &runs, err, errlen)) return -1;
    if (!rq->group) /* the campaign's other swept condition variable */
        for (int i = 0; i < PLOT_NUMERIC_VARS && group < 0; i++)
            if (i != ax && counts[i] > 1) group = i;
    /* a third swept condition variable would be joined into the lines (a saw-tooth of its
     * values) or hidden in the contour: no figure rather than a wrong one */
    for (int i = 0; i < PLOT_NUMERIC_VARS; i++) {
        if (i == ax || i == group || counts[i] <= 1) continue;
        snprintf(err, errlen,
                 "%s: the campaign sweeps %s as well as %s%s%s: a figure over two of them would "
                 "join the third's values into its lines; the report's summary table lists every "
                 "condition",
                 store_path(s), plot_vars[i].name, plot_vars[ax].name, group >= 0 ? " and " : "",
                 group >= 0 ? plot_vars[group].name : "");
        return PLOT_NOTHING;
    }
    int contour = rq->kind == PLOT_CONTOUR;
    if (contour && group < 0) {
        snprintf(err, errlen, "%s: a contour needs a second swept condition variable",
                 store_path(s));
        return PLOT_NOTHING;
    }
    double gv[PLOT_MAX_GRID], xv[PLOT_MAX_GRID];
    int ngv = 0, nxv = 0;
    if (group >= 0 && chosen_values(s, cid, group, contour ? PLOT_MAX_GRID : PLOT_MAX_LINES, gv,
                                    &ngv, err, errlen))
        return -1;
    if (contour && chosen_values(s, cid, ax, PLOT_MAX_GRID, xv, &nxv, err, errlen)) return -1;
    char sql[2048];
    sweep_sql(sql, sizeof sql, ax, group);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the sweep", err, errlen);
    sqlite3_bind_int64(st, 1, cid);
    sqlite3_bind_text(st, 4, metric, -1, SQLITE_STATIC);
    double xs = display_unit(plot_vars[ax].unit).scale;
    double ys = display_unit(metric_info[m].unit).scale;
    double gs = group >= 0 ? display_unit(plot_vars[group].unit).scale : 1.0;
    if (contour) {
        f->gnx = nxv;
        f->gny = ngv;
        f->gz = malloc((size_t)(nxv * ngv) * sizeof *f->gz);
        f->gx = malloc((size_t)nxv * sizeof *f->gx);
        f->gy = malloc((size_t)ngv * sizeof *f->gy);
        if (!f->gz || !f->gx || !f->gy) {
            sqlite3_finalize(st);
            snprintf(err, errlen, "out of memory for the contour");
            return -1;
        }
        for (int i = 0; i < nxv * ngv; i++)
            f->gz[i] = NAN;
        for (int i = 0; i < nxv; i++)
            f->gx[i] = xv[i] * xs;
        for (int j = 0; j < ngv; j++)
            f->gy[j] = gv[j] * gs;
    }
    int rc, rows = 0;
    struct series *cur = NULL;
    double cur_g = NAN;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        double g = sqlite3_column_double(st, 4);
        int gi = group >= 0 ? find_value(gv, ngv, g) : 0;
        if (gi < 0) continue; /* a value of the second variable not drawn */
        if (contour) {
            int xi = find_value(xv, nxv, sqlite3_column_double(st, 2));
            if (xi >= 0) f->gz[xi * ngv + gi] = sqlite3_column_double(st, 3) * ys, rows++;
            continue;
        }
        char label[256];
        source_label(label, sizeof label, (const char *)sqlite3_column_text(st, 0),
                     group >= 0 ? NULL : (const char *)sqlite3_column_text(st, 1));
        if (group >= 0) {
            char with[300];
            snprintf(with, sizeof with, "%s = %g", plot_vars[group].label, g * gs);
            if (strcmp(plot_vars[group].unit, "1") != 0)
                snprintf(with + strlen(with), sizeof with - strlen(with), " %s",
                         display_unit(plot_vars[group].unit).unit);
            snprintf(label, sizeof label, "%.255s", with);
        }
        if (!cur || strcmp(cur->source, label) != 0 || (group >= 0 && g != cur_g)) {
            if (f->n == PLOT_MAX_RUNS) break;
            cur = &f->s[f->n++];
            snprintf(cur->label, sizeof cur->label, "%s", label);
            snprintf(cur->source, sizeof cur->source, "%s", label);
            cur_g = g;
        }
        double *nx = realloc(cur->x, (cur->n + 1) * sizeof *nx);
        if (nx) cur->x = nx;
        double *ny = realloc(cur->y, (cur->n + 1) * sizeof *ny);
        if (ny) cur->y = ny;
        if (!nx || !ny) {
            sqlite3_finalize(st);
            snprintf(err, errlen, "out of memory for the sweep");
            return -1;
        }
        cur->x[cur->n] = sqlite3_column_double(st, 2) * xs;
        cur->y[cur->n] = sqlite3_column_double(st, 3) * ys;
        cur->n++;
        rows++;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) return db_fail(s, "reading the sweep", err, errlen);
    if (rows == 0) {
        snprintf(err, errlen, "%s: campaign '%s' has no run with metric '%s'", store_path(s),
                 rq->campaign ? rq->campaign : "(latest)", metric);
        return PLOT_NOTHING;
    }
    axis_label(f->xlabel, sizeof f->xlabel, plot_vars[ax].label, plot_vars[ax].unit);
    char q[96];
    snprintf(q, sizeof q, "%s", metric_info[m].label);
    q[0] = (char)(q[0] >= 'a' && q[0] <= 'z' ? q[0] - 32 : q[0]);
    axis_label(contour ? f->zlabel : f->ylabel, sizeof f->ylabel, q, metric_info[m].unit);
    if (contour)
        axis_label(f->ylabel, sizeof f->ylabel, plot_vars[group].label, plot_vars[group].unit);
    snprintf(f->yname, sizeof f->yname, "%s", q);
    snprintf(f->xname, sizeof f->xname, "%s", plot_vars[ax].label);
    if (contour)
        snprintf(f->xname + strlen(f->xname), sizeof f->xname - strlen(f->xname), " and %s",
                 plot_vars[group].label);
    for (char *p = f->xname; *p; p++)
        if (*p >= 'A' && *p <= 'Z' && p[1] >= 'a' && p[1] <= 'z') /* a word, not a symbol */
            *p = (char)(*p + 32);
    f->points = 1;
    for (int i = 0; i < f->n; i++)
        if (f->s[i].n > 40) f->points = 0; /* a dense sweep: its lines, no symbols */
    f->sweep = 1;                          /* its window is its own range, not from 0 */
    return 0;
}

const char *plot_statement(int i, char *buf, size_t n)
{
    static const char *const fixed[] = {sql_swept, sql_campaign_runs, sql_run_label,
                                        sql_campaign_id};
    if (i < 4) return fixed[i];
    if (i == 4) return sweep_sql(buf, n, 0, 1), buf;
    if (i == 5) return sweep_sql(buf, n, 0, -1), buf;
    if (i == 6) return values_sql(buf, n, 1), buf;
    return NULL;
}

/* ---- drawing ---------------------------------------------------------------------------- */

/* Set1 of ColorBrewer: told apart in colour, and by line style in grey print. */
static const int palette[8][3] = {{228, 26, 28}, {55, 126, 184}, {77, 175, 74},   {152, 78, 163},
                                  {255, 127, 0}, {166, 86, 40},  {247, 129, 191}, {153, 153, 153}};

/* PLplot reads '#' as its escape character. */
static void plain(char *out, size_t n, const char *in)
{
    size_t k = 0;
    for (; *in && k + 2 < n; in++) {
        if (*in == '#') out[k++] = '#';
        out[k++] = *in;
    }
    out[k] = '\0';
}

static void range(const double *v, size_t n, double *lo, double *hi)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(v[i])) continue;
        if (v[i] < *lo) *lo = v[i];
        if (v[i] > *hi) *hi = v[i];
    }
}

/* The window of one panel: every series' values, 0 included, 5 % margins. */
static void window_of(const struct figure *f, int which, int ch, double w[4])
{
    double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
    for (int i = 0; i < f->n; i++) {
        const struct series *s = &f->s[i];
        range(which ? s->x2 : s->x, s->n, &xlo, &xhi);
        range(ch >= 0 ? s->ys[ch] : which ? s->y2 : s->y, s->n, &ylo, &yhi);
    }
    if (f->sweep && f->n) { /* a sweep: its own range, not from 0 */
        xlo = xhi = f->s[0].x[0];
        ylo = yhi = f->s[0].y[0];
        for (int i = 0; i < f->n; i++) {
            range(f->s[i].x, f->s[i].n, &xlo, &xhi);
            range(f->s[i].y, f->s[i].n, &ylo, &yhi);
        }
    }
    double dx = xhi - xlo, dy = yhi - ylo;
    if (!(dx > 0)) dx = fabs(xhi) > 0 ? fabs(xhi) : 1.0;
    if (!(dy > 0)) dy = fabs(yhi) > 0 ? fabs(yhi) : 1.0;
    w[0] = xlo - 0.05 * dx;
    w[1] = xhi + 0.05 * dx;
    w[2] = ylo - 0.05 * dy;
    w[3] = yhi + 0.05 * dy;
}

static void panel(const struct figure *f, double x0, double x1, double y0, double y1, int which,
                  int ch, const char *xlabel, const char *ylabel, int with_xlabel)
{
    double w[4];
    char xl[160], yl[160];
    window_of(f, which, ch, w);
    plcol0(1);
    plvpor(x0, x1, y0, y1);
    plwind(w[0], w[1], w[2], w[3]);
    plcol0(10); /* a light grid under black axes */
    plwidth(0.5);
    plbox("g", 0.0, 0, "g", 0.0, 0);
    plcol0(1);
    plwidth(1.0);
    plbox(with_xlabel ? "bcnst" : "bcst", 0.0, 0, "bcnstv", 0.0, 0);
    plain(xl, sizeof xl, xlabel);
    plain(yl, sizeof yl, ylabel);
    if (with_xlabel) plmtex("b", 3.0, 0.5, 0.5, xl);
    plmtex("l", 5.0, 0.5, 0.5, yl);
    for (int i = 0; i < f->n; i++) {
        const struct series *s = &f->s[i];
        const double *x = which ? s->x2 : s->x;
        const double *y = ch >= 0 ? s->ys[ch] : which ? s->y2 : s->y;
        plcol0(2 + i % 8);
        pllsty(1 + (i / 8) % 8);
        plwidth(2.0);
        if (s->n > 1) plline((PLINT)s->n, x, y);
        if (f->points) plpoin((PLINT)s->n, x, y, 17);
    }
    pllsty(1);
}

/* A metric over two swept variables: shaded bands between ten levels (plshades) and the
 * lines between them (plcont), on the grid as swept (pltr1), and a key of the bands' values.
 * A cell without a value takes the lowest level's. */
static void contour_panel(const struct figure *f, double x0, double x1, double y0, double y1)
{
    int nx = f->gnx, ny = f->gny;
    double lo = INFINITY, hi = -INFINITY;
    range(f->gz, (size_t)(nx * ny), &lo, &hi);
    PLFLT **z = NULL;
    plAlloc2dGrid(&z, nx, ny);
    for (int i = 0; i < nx; i++)
        for (int j = 0; j < ny; j++)
            z[i][j] = isfinite(f->gz[i * ny + j]) ? f->gz[i * ny + j] : lo;
    if (!(hi > lo)) hi = lo + 1.0;
    enum { NLEV = 10 };
    PLFLT shade[NLEV + 1], level[NLEV];
    for (int k = 0; k <= NLEV; k++)
        shade[k] = lo + (hi - lo) * k / NLEV;
    for (int k = 0; k < NLEV; k++)
        level[k] = lo + (hi - lo) * (k + 0.5) / NLEV;
    PLcGrid grid = {f->gx, f->gy, NULL, nx, ny, 0};
    double w[4] = {f->gx[0], f->gx[nx - 1], f->gy[0], f->gy[ny - 1]};
    if (!(w[1] > w[0])) w[1] = w[0] + 1.0;
    if (!(w[3] > w[2])) w[3] = w[2] + 1.0;
    char xl[160], yl[160], title[200];
    plcol0(1);
    plvpor(x0, x1, y0, y1);
    plwind(w[0], w[1], w[2], w[3]);
    PLFLT pos[2] = {0.0, 1.0}, r[2] = {0.85, 0.15}, g[2] = {0.92, 0.25}, b[2] = {1.0, 0.6};
    plscmap1n(NLEV);
    plscmap1l(1, 2, pos, r, g, b, NULL); /* light to dark blue: the larger, the darker */
    plshades((PLFLT_MATRIX)z, nx, ny, NULL, w[0], w[1], w[2], w[3], shade, NLEV + 1, 0.0, 0, 0.0,
             plfill, 0, pltr1, &grid);
    plcol0(1);
    plwidth(1.0);
    plcont((PLFLT_MATRIX)z, nx, ny, 1, nx, 1, ny, level, NLEV, pltr1, &grid);
    plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
    plain(xl, sizeof xl, f->xlabel);
    plain(yl, sizeof yl, f->ylabel);
    plmtex("b", 3.0, 0.5, 0.5, xl);
    plmtex("l", 5.0, 0.5, 0.5, yl);
    plain(title, sizeof title, f->zlabel);
    plFree2dGrid(z, nx, ny);
    /* the key: the bands' colours against the metric's values, at the right (labels drawn
     * once here, not along every level line, which would write each in glyphs many times) */
    PLFLT **key = NULL;
    plAlloc2dGrid(&key, 2, NLEV + 1);
    for (int k = 0; k <= NLEV; k++)
        key[0][k] = key[1][k] = shade[k];
    plvpor(x1 + 0.015, x1 + 0.04, y0, y1);
    plwind(0.0, 1.0, lo, hi);
    plshades((PLFLT_MATRIX)key, 2, NLEV + 1, NULL, 0.0, 1.0, lo, hi, shade, NLEV + 1, 0.0, 0, 0.0,
             plfill, 1, NULL, NULL);
    plcol0(1);
    plbox("bc", 0.0, 0, "bcmstv", 0.0, 0);
    plFree2dGrid(key, 2, NLEV + 1);
    plvpor(x0, x1, y0, y1);
    plmtex("t", 1.0, 0.5, 0.5, title);
}

static void legend(const struct figure *f, double y0, double y1)
{
    PLINT opt[PLOT_MAX_RUNS], tcol[PLOT_MAX_RUNS], lcol[PLOT_MAX_RUNS], lsty[PLOT_MAX_RUNS];
    PLINT scol[PLOT_MAX_RUNS], snum[PLOT_MAX_RUNS];
    PLFLT lw[PLOT_MAX_RUNS], ss[PLOT_MAX_RUNS];
    char texts[PLOT_MAX_RUNS][280];
    const char *text[PLOT_MAX_RUNS], *sym[PLOT_MAX_RUNS];
    for (int i = 0; i < f->n; i++) {
        opt[i] = PL_LEGEND_LINE | (f->points ? PL_LEGEND_SYMBOL : 0);
        tcol[i] = 1;
        lcol[i] = scol[i] = 2 + i % 8;
        lsty[i] = 1 + (i / 8) % 8;
        lw[i] = 2.0;
        ss[i] = 1.0;
        snum[i] = 1;
        plain(texts[i], sizeof texts[i], f->s[i].label);
        text[i] = texts[i];
        sym[i] = "#(728)";
    }
    PLFLT wl, hl;
    size_t longest = 0;
    for (int i = 0; i < f->n; i++)
        if (strlen(texts[i]) > longest) longest = strlen(texts[i]);
    int cols = f->n < 2 || longest > 34 ? 1 : 2;
    plvpor(0.08, 0.97, y0, y1);
    plwind(0.0, 1.0, 0.0, 1.0);
    pllegend(&wl, &hl, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_VIEWPORT | PL_POSITION_INSIDE | PL_POSITION_TOP | PL_POSITION_LEFT, 0.0,
             0.0, 0.08, 0, 1, 1, (f->n + cols - 1) / cols, cols, f->n, opt, 0.8, 0.8, 1.7, 0.0,
             tcol, text, NULL, NULL, NULL, NULL, lcol, lsty, lw, scol, ss, snum, sym);
}

static int draw(const struct figure *f, enum plot_kind kind, const char *device, const char *path)
{
    /* a page of print size: 720 x 480 pt (10 x 6.7 in), or taller for stacked channels and for
     * a legend of more than four rows (22 pt a row), so that the panels keep their height */
    size_t longest = 0;
    for (int i = 0; i < f->n; i++)
        if (strlen(f->s[i].label) > longest) longest = strlen(f->s[i].label);
    int rows = f->n < 2 || longest > 34 ? f->n : (f->n + 1) / 2;
    int h = (kind == PLOT_TIME ? 240 + 160 * f->nchannels : 480) + 22 * (rows > 4 ? rows - 4 : 0);
    plsdev(device);
    plsfnam(path);
    plspage(0.0, 0.0, 720, h, 0, 0);
    plscolbg(255, 255, 255);
    plscmap0n(16);
    plscol0(0, 255, 255, 255);
    plscol0(1, 0, 0, 0);
    for (int i = 0; i < 8; i++)
        plscol0(2 + i, palette[i][0], palette[i][1], palette[i][2]);
    plscol0(10, 210, 210, 210);
    plinit();
    pladv(0);
    plschr(0.0, 0.85);
    double legend_h = (0.045 * rows + 0.03) * 480.0 / h;
    double top = 0.92, bottom = legend_h + 0.13;
    if (kind == PLOT_LOAD_STROKE) {
        panel(f, 0.1, 0.5, bottom, top, 0, -1, f->xlabel, f->ylabel, 1);
        panel(f, 0.6, 0.97, bottom, top, 1, -1, f->x2label, f->y2label, 1);
    } else if (kind == PLOT_TIME) {
        double step = (top - bottom) / f->nchannels;
        for (int c = 0; c < f->nchannels; c++) {
            double y1 = top - c * step, y0 = y1 - step + 0.03;
            panel(f, 0.12, 0.97, y0, y1, 0, c, f->xlabel, f->ylabels[c], c == f->nchannels - 1);
        }
    } else if (kind == PLOT_CONTOUR) {
        contour_panel(f, 0.12, 0.84, bottom, top - 0.05);
    } else {
        panel(f, 0.12, 0.97, bottom, top, 0, -1, f->xlabel, f->ylabel, 1);
    }
    char title[700];
    plain(title, sizeof title, f->title);
    plcol0(1);
    plvpor(0.0, 1.0, 0.0, 1.0);
    plwind(0.0, 1.0, 0.0, 1.0);
    plschr(0.0, 1.0);
    plptex(0.5, 0.965, 1.0, 0.0, 0.5, title);
    plschr(0.0, 0.8);
    if (f->n) legend(f, 0.01, legend_h + 0.01);
    plend();
    return 0;
}

static const char *device_for(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (!dot || strchr(dot, '/')) return NULL;
    if (strcmp(dot, ".svg") == 0) return "svgcairo";
    if (strcmp(dot, ".png") == 0) return "pngcairo";
    if (strcmp(dot, ".pdf") == 0) return "pdfcairo";
    return NULL;
}

static int gather(struct store *s, const struct plot_request *rq, struct figure *f, char *err,
                  size_t errlen)
{
    memset(f, 0, sizeof *f);
    int sweep = rq->kind == PLOT_SWEEP || rq->kind == PLOT_CONTOUR;
    int rc = sweep ? gather_sweep(s, rq, f, err, errlen) : gather_histories(s, rq, f, err, errlen);
    if (rc) return rc;
    /* the condition goes in the title when all curves share it, in each legend otherwise */
    int same = 1;
    for (int i = 1; i < f->n; i++)
        if (f->s[i].sink != f->s[0].sink || f->s[i].lift != f->s[0].lift) same = 0;
    char cond[96] = "";
    if (!sweep && same)
        snprintf(cond, sizeof cond, ", V_s = %g m/s, N = %g", f->s[0].sink, f->s[0].lift);
    for (int i = 0; !sweep && i < f->n; i++) {
        struct series *sr = &f->s[i];
        char label[sizeof sr->label + 64];
        if (same)
            snprintf(label, sizeof label, "%s", sr->source);
        else
            snprintf(label, sizeof label, "%s, %g m/s, N = %g", sr->source, sr->sink, sr->lift);
        snprintf(sr->label, sizeof sr->label, "%.255s", label);
    }
    if (rq->title)
        snprintf(f->title, sizeof f->title, "%s", rq->title);
    else if (rq->kind == PLOT_LOAD_STROKE)
        snprintf(f->title, sizeof f->title, "Buffer system power diagram%s", cond);
    else if (rq->kind == PLOT_TIME)
        snprintf(f->title, sizeof f->title, "Time histories%s", cond);
    else
        snprintf(f->title, sizeof f->title, "%s against %s", f->yname, f->xname);
    return 0;
}

/* Whether the file ends as a whole figure of the device's format: PNG its IEND chunk last,
 * SVG "</svg>" and then only white space, PDF "%%EOF" near the end. cairo does not tell PLplot
 * of a failed write (a full disk), so a cut file shows only here. */
static int figure_whole(int fd, off_t size, const char *device)
{
    unsigned char tail[1024];
    size_t n = size < (off_t)sizeof tail ? (size_t)size : sizeof tail;
    if (pread(fd, tail, n, size - (off_t)n) != (ssize_t)n) return 0;
    if (strcmp(device, "pngcairo") == 0) {
        static const unsigned char iend[12] = {0,   0,   0,    0,    'I',  'E',
                                               'N', 'D', 0xae, 0x42, 0x60, 0x82};
        return n >= sizeof iend && memcmp(tail + n - sizeof iend, iend, sizeof iend) == 0;
    }
    if (strcmp(device, "svgcairo") == 0) {
        while (n > 0 && strchr(" \t\r\n", tail[n - 1]) && tail[n - 1])
            n--;
        return n >= 6 && memcmp(tail + n - 6, "</svg>", 6) == 0;
    }
    for (size_t i = 0; i + 5 <= n; i++) /* pdfcairo */
        if (memcmp(tail + i, "%%EOF", 5) == 0) return 1;
    return 0;
}

/* Whether the file system fd is on has no room left. */
static int disk_full(int fd)
{
    struct statvfs v;
    return fstatvfs(fd, &v) == 0 && (v.f_bavail == 0 || v.f_bfree == 0);
}

/* Draws into the file called name, which PLplot opens by name itself; fd is that file, made
 * and held open here (so that a name PLplot could not open, which it would answer by exiting,
 * never reaches it), to check what was written: the same file, and a whole figure. */
static int render(struct store *s, const struct plot_request *rq, const char *device,
                  const char *name, int fd, const char *shown, char *err, size_t errlen)
{
    struct figure f;
    int rc = gather(s, rq, &f, err, errlen);
    if (rc) {
        figure_free(&f);
        return rc;
    }
    draw(&f, rq->kind, device, name);
    figure_free(&f);
    struct stat a, b;
    if (fstat(fd, &a) != 0 || !S_ISREG(a.st_mode)) return 0; /* a device or a FIFO */
    /* read back by name (fd may be open for writing only), and only the file written */
    int rd = open(name, O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (rd < 0 || fstat(rd, &b) != 0 || a.st_dev != b.st_dev || a.st_ino != b.st_ino) {
        if (rd >= 0) close(rd);
        snprintf(err, errlen, "%s: the file being written was replaced", shown);
        return -1;
    }
    rc = 0;
    if (b.st_size <= 0 && disk_full(rd)) {
        snprintf(err, errlen, "%s: write failed: no space left on the device", shown);
        rc = -1;
    } else if (b.st_size <= 0) {
        snprintf(err, errlen, "%s: the %s driver wrote nothing", shown, device);
        rc = -1;
    } else if (!figure_whole(rd, b.st_size, device)) {
        snprintf(err, errlen,
                 "%s: write failed: the figure is incomplete (no space left on the device?)",
                 shown);
        rc = -1;
    }
    close(rd);
    return rc;
}

int plot_write(struct store *s, const struct plot_request *rq, const char *path, char *err,
               size_t errlen)
{
    const char *device = device_for(path);
    if (!device) {
        snprintf(err, errlen, "%s: expected a file ending in .svg, .png or .pdf", path);
        return -1;
    }
    struct outfile out;
    if (outfile_open(&out, path, err, errlen)) return -1;
    fflush(out.f); /* nothing is written through it: PLplot writes the file by name */
    int rc = render(s, rq, device, outfile_name(&out), fileno(out.f), path, err, errlen);
    if (outfile_close(&out, rc == 0, err, errlen)) rc = -1;
    return rc;
}

int plot_svg(struct store *s, const struct plot_request *rq, char **svg, size_t *len, char *err,
             size_t errlen)
{
    const char *dir = getenv("TMPDIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/droptest-plot-XXXXXX", dir && *dir ? dir : "/tmp");
    int fd = mkstemp(path); /* O_CREAT | O_EXCL: a fresh file, never through a link */
    if (fd < 0) {
        snprintf(err, errlen, "%s: cannot make a temporary file: %s", path, strerror(errno));
        return -1;
    }
    *svg = NULL;
    *len = 0;
    char shown[1100];
    snprintf(shown, sizeof shown, "%s (a figure of the report, drawn there)", path);
    int rc = render(s, rq, "svgcairo", path, fd, shown, err, errlen);
    /* read back through the file made here, not by name */
    struct stat st;
    if (rc == 0 && (fstat(fd, &st) != 0 || lseek(fd, 0, SEEK_SET) != 0)) {
        snprintf(err, errlen, "reading the report's figure back failed: %s", strerror(errno));
        rc = -1;
    }
    if (rc == 0) {
        *svg = malloc((size_t)st.st_size + 1);
        size_t got = 0;
        while (*svg && got < (size_t)st.st_size) {
            ssize_t n = read(fd, *svg + got, (size_t)st.st_size - got);
            if (n <= 0) break;
            got += (size_t)n;
        }
        if (*svg && got == (size_t)st.st_size) {
            (*svg)[got] = '\0';
            *len = got;
        } else {
            free(*svg);
            *svg = NULL;
            snprintf(err, errlen, "reading the report's figure back failed");
            rc = -1;
        }
    }
    close(fd);
    unlink(path);
    return rc;
}
