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

#include "calibrate.h"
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

/* How a series is drawn, by its source: the theoretical (two-mass) model dashed, the drop
 * simulation (the rig model) solid, other models dash-dotted, a measured or bench record solid
 * with markers and drawn last, over the models; a measured record without a history as its
 * peaks, points only. */
enum series_style { STYLE_SIMULATION, STYLE_OTHER, STYLE_THEORY, STYLE_MEASURED, STYLE_COUNT };

struct series {
    char label[256];
    char source[256];  /* its source's label and its own: "Drop simulation (planned)" */
    double sink, lift; /* its condition */
    enum series_style style;
    int64_t run;
    int peaks; /* a record without a history: its peak values, one point a panel */
    size_t n;
    double *x, *y;   /* first panel (or the only one), printed units */
    double *x2, *y2; /* load-stroke's second panel */
    double **ys;     /* time: one array per channel */
    /* a sweep of a calibrated source (docs/calibration.md): its band, value -+ 2 sd at each
     * point in printed units, NAN where none is stored or its sd is unbounded (a gap); NULL:
     * no band. name: its source's name, to find the band by. */
    double *blo, *bhi;
    int unbounded; /* points whose sd is unbounded */
    int banded;    /* points with a stored band row (the rest: beyond the first predicted) */
    char name[256];
};

/* A limit line: a criterion's limit or the gear's stroke, across one panel (0: the first or
 * only one, 1: load-stroke's second), at x = value (vertical) or y = value, printed units. */
#define PLOT_MAX_LIMITS 12
struct limit {
    int panel, vertical;
    double value;
    char label[96];
};

/* A point that failed a criterion of the panel's quantities, marked over its curve. */
#define PLOT_MAX_MARKS 64
struct mark {
    int panel;
    double x, y;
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
    struct limit lim[PLOT_MAX_LIMITS]; /* the lines that bound the panels */
    int nlim;
    struct mark mark[PLOT_MAX_MARKS]; /* the points of runs that failed a criterion drawn */
    int nmark;
    long nfailed; /* the failed points, marked or not (beyond PLOT_MAX_MARKS) */
};

static void figure_free(struct figure *f)
{
    for (int i = 0; i < f->n; i++) {
        free(f->s[i].x);
        free(f->s[i].y);
        free(f->s[i].x2);
        free(f->s[i].y2);
        free(f->s[i].blo);
        free(f->s[i].bhi);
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

/* The latest successful run of each source, label, gear and condition of the campaign: what its
 * reports show (two gear variants at one condition, a curve or a line each). The paper's order:
 * theoretical, rig, then the rest by name. */
#define LATEST_RUNS LATEST_RUNS_FROM LATEST_RUNS_WHERE
#define LATEST_RUNS_FROM                                                                           \
    "FROM run r JOIN condition c USING (condition_id) JOIN source s USING (source_id) "
#define LATEST_RUNS_WHERE                                                                          \
    "WHERE r.campaign_id = ?1 AND r.status = 'ok' "                                                \
    "AND (?2 IS NULL OR abs(c.sink_speed - ?2) < 1e-9) "                                           \
    "AND (?3 IS NULL OR abs(c.lift_ratio - ?3) < 1e-9) "                                           \
    "AND r.run_id = (SELECT max(r2.run_id) FROM run r2 WHERE r2.campaign_id = r.campaign_id "      \
    "AND r2.condition_id = r.condition_id AND r2.source_id = r.source_id "                         \
    "AND r2.label IS r.label AND r2.gear_id IS r.gear_id AND r2.status = 'ok') "
#define SOURCE_ORDER                                                                               \
    "CASE s.kind WHEN 'model' THEN 0 WHEN 'bench' THEN 1 WHEN 'measured' THEN 2 ELSE 3 END, "      \
    "CASE s.name WHEN 'theoretical' THEN 0 WHEN 'rig' THEN 1 ELSE 2 END, s.name, r.label"

static const char sql_campaign_runs[] =
    "SELECT r.run_id " LATEST_RUNS "AND EXISTS (SELECT 1 FROM history h WHERE h.run_id = r.run_id) "
    "ORDER BY c.sink_speed, c.lift_ratio, " SOURCE_ORDER;

/* A statement over LATEST_RUNS prepared in *st, its campaign and condition bound (?1-?3). */
static int prepare_latest(struct store *s, const char *sql, const struct plot_request *rq,
                          int64_t cid, sqlite3_stmt **st, const char *what, char *err,
                          size_t errlen)
{
    if (sqlite3_prepare_v2(store_db(s), sql, -1, st, NULL) != SQLITE_OK)
        return db_fail(s, what, err, errlen);
    sqlite3_bind_int64(*st, 1, cid);
    if (isfinite(rq->sink)) sqlite3_bind_double(*st, 2, rq->sink);
    if (isfinite(rq->sink) && isfinite(rq->lift)) sqlite3_bind_double(*st, 3, rq->lift);
    return 0;
}

static int campaign_runs(struct store *s, const struct plot_request *rq, int64_t *runs, int *n,
                         char *err, size_t errlen)
{
    int64_t cid = rq->campaign_id;
    if (!cid && campaign_id(s, rq->campaign, &cid, err, errlen)) return -1;
    sqlite3_stmt *st;
    if (prepare_latest(s, sql_campaign_runs, rq, cid, &st, "finding the runs", err, errlen))
        return -1;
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

static double column_or_nan(sqlite3_stmt *st, int i)
{
    return sqlite3_column_type(st, i) == SQLITE_NULL ? NAN : sqlite3_column_double(st, i);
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
    "(SELECT time_contact FROM run_metric m WHERE m.run_id = r.run_id), "
    "s.kind, s.name, r.campaign_id, json_extract(g.parameters, '$.strut.stroke'), "
    "json_extract(g.parameters, '$.strut.operating_stroke'), g.name "
    "FROM run r JOIN source s USING (source_id) JOIN condition c USING (condition_id) "
    "LEFT JOIN gear g ON g.gear_id = r.gear_id WHERE r.run_id = ?1";

/* The style of a source's series: by its kind and name (the house's source names). */
static enum series_style style_of(const char *kind, const char *name)
{
    if (kind && (strcmp(kind, "measured") == 0 || strcmp(kind, "bench") == 0))
        return STYLE_MEASURED;
    if (name && strcmp(name, "theoretical") == 0) return STYLE_THEORY;
    if (name && strcmp(name, "rig") == 0) return STYLE_SIMULATION;
    return STYLE_OTHER;
}

/* What bounds a run's load-stroke panels besides the criteria: its gear's strokes, m. */
struct run_gear {
    int64_t campaign;
    double stroke, operating_stroke; /* NAN: not known */
    char name[256];                  /* the gear's name, to tell variants' curves apart */
};

/* A run's source label, condition and contact time, into the series. */
static int run_label(struct store *s, int64_t run, struct series *out, double *t_contact,
                     struct run_gear *gear, char *err, size_t errlen)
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
        out->style = style_of((const char *)sqlite3_column_text(st, 5),
                              (const char *)sqlite3_column_text(st, 6));
        gear->campaign = sqlite3_column_int64(st, 7);
        gear->stroke = column_or_nan(st, 8);
        gear->operating_stroke = column_or_nan(st, 9);
        snprintf(gear->name, sizeof gear->name, "%s",
                 sqlite3_column_text(st, 10) ? (const char *)sqlite3_column_text(st, 10) : "");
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

/* The system the figure being drawn prints in (render sets it; one figure at a time). */
static enum units_system plot_system = UNITS_SI;

/* The unit a figure's axis prints a quantity in: the reports' (report_units.h), but energies
 * in SI in kJ, whose axes would otherwise need a "(x10^5)" exponent. */
static struct display plot_unit(const char *si_unit)
{
    if (plot_system == UNITS_SI && strcmp(si_unit, "J") == 0)
        return (struct display){"kJ", 1e-3, 2};
    return display_in(si_unit, plot_system);
}

/* "Strut force / kN": a quantity and the unit it prints in. */
static void axis_label(char *out, size_t n, const char *quantity, const char *si_unit)
{
    struct display d = plot_unit(si_unit);
    const char *unit = *d.unit ? d.unit : strcmp(si_unit, "1") == 0 ? "" : si_unit;
    snprintf(out, n, "%s%s%s", quantity, *unit ? " / " : "", unit);
}

/* A channel's samples after contact, scaled to its printed unit, into a new array. */
static double *channel_values(const struct drop_history *h, int ch, size_t first, size_t n)
{
    double *v = malloc((n ? n : 1) * sizeof *v);
    if (!v) return NULL;
    double scale = plot_unit(drop_channels[ch].unit).scale;
    for (size_t i = 0; i < n; i++)
        v[i] = h->data[(first + i) * (size_t)h->nch + (size_t)ch] * scale;
    return v;
}

#define PEAK(name) "(SELECT " name " FROM run_metric m WHERE m.run_id = r.run_id)"
static const char sql_peaks[] =
    "SELECT r.run_id, s.label, r.label, c.sink_speed, c.lift_ratio, " PEAK("max_stroke") ", " PEAK(
        "max_strut_force") ", " PEAK("max_cg_displacement") ", " PEAK("max_tire_force") " " LATEST_RUNS
                                                                                        "AND "
                                                                                        "s.kind IN "
                                                                                        "('"
                                                                                        "measured',"
                                                                                        " 'bench') "
                                                                                        "AND NOT "
                                                                                        "EXISTS "
                                                                                        "(SELECT 1 "
                                                                                        "FROM "
                                                                                        "history h "
                                                                                        "WHERE "
                                                                                        "h.run_id "
                                                                                        "= "
                                                                                        "r.run_id) "
                                                                                        "ORDER BY "
                                                                                        "c.sink_"
                                                                                        "speed, "
                                                                                        "c.lift_"
                                                                                        "ratio,"
                                                                                        " " SOURCE_ORDER;

/* One value into a new array of one, scaled from SI unit si to its printed unit. */
static double *one_value(sqlite3_stmt *st, int col, const char *si)
{
    double *v = malloc(sizeof *v);
    if (v) *v = column_or_nan(st, col) * plot_unit(si).scale;
    return v;
}

/* The campaign's measured (or bench) records without a time history at the figure's
 * conditions: their peaks, a point a panel (max stroke against max strut force, max CG
 * displacement against max tire force), drawn over the models' curves. */
static int gather_peaks(struct store *s, const struct plot_request *rq, int64_t cid,
                        struct figure *f, char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (prepare_latest(s, sql_peaks, rq, cid, &st, "finding the measured peaks", err, errlen))
        return -1;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW && f->n < PLOT_MAX_RUNS) {
        struct series *sr = &f->s[f->n++];
        sr->run = sqlite3_column_int64(st, 0);
        source_label(sr->source, sizeof sr->source, (const char *)sqlite3_column_text(st, 1),
                     (const char *)sqlite3_column_text(st, 2));
        snprintf(sr->source + strlen(sr->source), sizeof sr->source - strlen(sr->source),
                 ", peaks");
        sr->sink = sqlite3_column_double(st, 3);
        sr->lift = sqlite3_column_double(st, 4);
        sr->style = STYLE_MEASURED;
        sr->peaks = 1;
        sr->n = 1;
        sr->x = one_value(st, 5, "m");
        sr->y = one_value(st, 6, "N");
        sr->x2 = one_value(st, 7, "m");
        sr->y2 = one_value(st, 8, "N");
        if (!sr->x || !sr->y || !sr->x2 || !sr->y2) {
            sqlite3_finalize(st);
            snprintf(err, errlen, "out of memory for the measured peaks");
            return -1;
        }
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return db_fail(s, "finding the measured peaks", err, errlen);
    return 0;
}

static void add_limit(struct figure *f, int panel, int vertical, double value, const char *label)
{
    if (!isfinite(value) || f->nlim == PLOT_MAX_LIMITS) return;
    for (int i = 0; i < f->nlim; i++)
        if (f->lim[i].panel == panel && f->lim[i].vertical == vertical &&
            fabs(f->lim[i].value - value) <= 1e-9 * fabs(value)) { /* drawn once, both named */
            size_t k = strlen(f->lim[i].label);
            if (!strstr(f->lim[i].label, label))
                snprintf(f->lim[i].label + k, sizeof f->lim[i].label - k, ", %s", label);
            return;
        }
    struct limit *l = &f->lim[f->nlim++];
    l->panel = panel;
    l->vertical = vertical;
    l->value = value;
    snprintf(l->label, sizeof l->label, "%s", label);
}

/* The criteria's quantities a load-stroke diagram bounds: its panel, its axis, its unit. */
static const struct bound {
    const char *quantity;
    int panel, vertical;
    const char *unit;
} bounds[] = {
    {"max_stroke", 0, 1, "m"},          {"max_strut_force", 0, 0, "N"},
    {"max_cg_displacement", 1, 1, "m"}, {"max_tire_force", 1, 0, "N"},
    {"load_factor", 1, 0, "1"}, /* as a tire force: the limit times the weight */
};
#define NBOUNDS (sizeof bounds / sizeof bounds[0])

static const struct bound *bound_of(const char *quantity)
{
    for (size_t i = 0; quantity && i < NBOUNDS; i++)
        if (strcmp(bounds[i].quantity, quantity) == 0) return &bounds[i];
    return NULL;
}

static const char sql_limits[] =
    "SELECT name, quantity, limit_value, operator, criterion_id FROM criterion "
    "WHERE campaign_id = ?1 "
    "AND quantity IN ('max_stroke', 'max_strut_force', 'max_cg_displacement', "
    "'max_tire_force', 'load_factor') ORDER BY criterion_id";
static const char sql_failed[] =
    "SELECT k.quantity FROM verdict v JOIN criterion k USING (criterion_id) "
    "WHERE v.run_id = ?1 AND v.passed = 0 ORDER BY k.criterion_id";
/* whether a criterion judged a run: a criterion of the runs tagged "reserve" (a 25.723
 * reserve-energy drop) bounds their figures, not the limit drop's */
static const char sql_judged[] = "SELECT 1 FROM verdict WHERE run_id = ?1 AND criterion_id = ?2";
/* the weight a load factor divides by: max tire force / load factor (core/metrics.c) */
static const char sql_weight[] =
    "SELECT max_tire_force / load_factor FROM run_metric WHERE run_id = ?1";

/* The index of the largest finite value of v, or -1. */
static long peak_index(const double *v, size_t n)
{
    long k = -1;
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i]) && (k < 0 || v[i] > v[k])) k = (long)i;
    return k;
}

/* A series' point that a failed criterion on this bound judged: where the curve reaches
 * the bounded quantity's peak. */
static void mark_failure(struct figure *f, const struct series *sr, const struct bound *b)
{
    const double *x = b->panel ? sr->x2 : sr->x, *y = b->panel ? sr->y2 : sr->y;
    long k = peak_index(b->vertical ? x : y, sr->n);
    if (k >= 0) f->nfailed++;
    if (k < 0 || f->nmark == PLOT_MAX_MARKS) return;
    struct mark *m = &f->mark[f->nmark++];
    m->panel = b->panel;
    m->x = x[k];
    m->y = isfinite(y[k]) ? y[k] : NAN;
}

static int judged(sqlite3_stmt *jt, int64_t run, int64_t criterion)
{
    sqlite3_reset(jt);
    sqlite3_bind_int64(jt, 1, run);
    sqlite3_bind_int64(jt, 2, criterion);
    return sqlite3_step(jt) == SQLITE_ROW;
}

/* The lines that bound a load-stroke diagram: each gear's structural and operating stroke,
 * the campaign's criteria on its quantities that judged one of its runs (a load factor as
 * the tire force it allows each run it judged), and a mark on each run's curve where it
 * failed one of them. */
static int load_stroke_limits(struct store *s, struct figure *f, int64_t cid,
                              const struct run_gear *gears, char *err, size_t errlen)
{
    double mm = plot_unit("m").scale, kn = plot_unit("N").scale;
    const char *lu = plot_unit("m").unit;
    char text[96];
    for (int i = 0; i < f->n; i++) {
        if (f->s[i].peaks) continue;
        snprintf(text, sizeof text, "operating stroke %.5g %s", gears[i].operating_stroke * mm, lu);
        if (gears[i].operating_stroke > 0) add_limit(f, 0, 1, gears[i].operating_stroke * mm, text);
        snprintf(text, sizeof text, "structural stroke %.5g %s", gears[i].stroke * mm, lu);
        add_limit(f, 0, 1, gears[i].stroke * mm, text);
    }
    sqlite3_stmt *st = NULL, *wt = NULL, *jt = NULL;
    if (sqlite3_prepare_v2(store_db(s), sql_limits, -1, &st, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(store_db(s), sql_weight, -1, &wt, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(store_db(s), sql_judged, -1, &jt, NULL) != SQLITE_OK) {
        sqlite3_finalize(st);
        sqlite3_finalize(wt);
        return db_fail(s, "reading the criteria", err, errlen);
    }
    sqlite3_bind_int64(st, 1, cid);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const struct bound *b = bound_of((const char *)sqlite3_column_text(st, 1));
        if (!b) continue;
        int64_t criterion = sqlite3_column_int64(st, 4);
        int any = 0; /* drawn on the figures of the runs it judged only */
        for (int i = 0; i < f->n && !any; i++)
            any = judged(jt, f->s[i].run, criterion);
        if (!any) continue;
        double limit = sqlite3_column_double(st, 2);
        struct display d = plot_unit(b->unit);
        snprintf(text, sizeof text, "%.40s %.2s %.5g%s%s", b->quantity,
                 (const char *)sqlite3_column_text(st, 3), limit * d.scale, *d.unit ? " " : "",
                 d.unit);
        if (strcmp(b->unit, "1") != 0) {
            add_limit(f, b->panel, b->vertical, limit * d.scale, text);
            continue;
        }
        for (int i = 0; i < f->n; i++) { /* a load factor: at each judged run's weight */
            if (!judged(jt, f->s[i].run, criterion)) continue;
            sqlite3_reset(wt);
            sqlite3_bind_int64(wt, 1, f->s[i].run);
            if (sqlite3_step(wt) != SQLITE_ROW) continue;
            double force = limit * sqlite3_column_double(wt, 0) * kn;
            char at[128]; /* the tire force it allows this run: the line's value, named */
            snprintf(at, sizeof at, "%.60s (%.*f %s)", text, plot_unit("N").decimals, force,
                     plot_unit("N").unit);
            add_limit(f, b->panel, 0, force, at);
        }
    }
    sqlite3_finalize(st);
    sqlite3_finalize(wt);
    sqlite3_finalize(jt);
    if (rc != SQLITE_DONE) return db_fail(s, "reading the criteria", err, errlen);
    if (sqlite3_prepare_v2(store_db(s), sql_failed, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the verdicts", err, errlen);
    for (int i = 0; i < f->n; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, f->s[i].run);
        while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
            const struct bound *b = bound_of((const char *)sqlite3_column_text(st, 0));
            if (b) mark_failure(f, &f->s[i], b);
        }
        if (rc != SQLITE_DONE) break;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) return db_fail(s, "reading the verdicts", err, errlen);
    return 0;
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
            if (strcmp(drop_channels[chans[c]].unit, "Pa") == 0) /* the rig's: gauge (Eq. 16) */
                snprintf(q, sizeof q, "Pressure, gauge");
            axis_label(f->ylabels[c], sizeof f->ylabels[c], q, drop_channels[chans[c]].unit);
        }
        f->nchannels = nch;
    }
    const char *skipped = NULL;
    struct run_gear gears[PLOT_MAX_RUNS];
    for (int i = 0; i < nruns; i++) {
        struct series *sr = &f->s[f->n];
        double t_contact;
        if (run_label(s, runs[i], sr, &t_contact, &gears[f->n], err, errlen)) return -1;
        sr->run = runs[i];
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
    int variants = 0; /* runs of several gears: each curve named by its gear as well */
    for (int i = 1; i < f->n; i++)
        if (strcmp(gears[i].name, gears[0].name) != 0) variants = 1;
    for (int i = 0; variants && i < f->n; i++) {
        size_t k = strlen(f->s[i].source);
        snprintf(f->s[i].source + k, sizeof f->s[i].source - k, ", %s", gears[i].name);
    }
    if (rq->kind == PLOT_LOAD_STROKE) {
        int64_t cid = gears[0].campaign;
        if (!rq->runs && gather_peaks(s, rq, cid, f, err, errlen)) return -1;
        if (load_stroke_limits(s, f, cid, gears, err, errlen)) return -1;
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
 * campaign's first model source (its first source when it has no model run: the measured data,
 * stored first, are a point or two, not the sweep), with the metric ?4; the column names come
 * from plot_vars, never from the caller. */
static void sweep_sql(char *sql, size_t n, int ax, int group)
{
    const char *g = group >= 0 ? plot_vars[group].name : "sink_speed";
    snprintf(sql, n,
             "SELECT s.label, r.label, c.%s, m.value, c.%s, s.kind, s.name, "
             "EXISTS (SELECT 1 FROM verdict v JOIN criterion k USING (criterion_id) "
             "WHERE v.run_id = r.run_id AND v.passed = 0 AND k.quantity = ?4), "
             "(SELECT g.name FROM gear g WHERE g.gear_id = r.gear_id) " LATEST_RUNS_FROM
             "JOIN metric m ON m.run_id = r.run_id AND m.name = ?4 " LATEST_RUNS_WHERE
             "%s ORDER BY " SOURCE_ORDER ", r.gear_id, c.%s, c.%s",
             plot_vars[ax].name, g,
             group >= 0 ? "AND r.source_id = (SELECT r3.source_id FROM run r3 JOIN source s3 "
                          "USING (source_id) WHERE r3.campaign_id = ?1 AND r3.status = 'ok' "
                          "ORDER BY s3.kind <> 'model', r3.run_id LIMIT 1)"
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

static const char sql_metric_limits[] =
    "SELECT operator, limit_value FROM criterion WHERE campaign_id = ?1 AND quantity = ?2 "
    "ORDER BY criterion_id";

/* The campaign's criteria on a sweep's metric: a limit line across it. */
static int sweep_limits(struct store *s, struct figure *f, int64_t cid, const char *metric,
                        double scale, char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_metric_limits, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the criteria", err, errlen);
    sqlite3_bind_int64(st, 1, cid);
    sqlite3_bind_text(st, 2, metric, -1, SQLITE_STATIC);
    int m = metrics_find(metric), rc;
    struct display d = plot_unit(metric_info[m].unit);
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        char text[96];
        double v = sqlite3_column_double(st, 1) * scale;
        snprintf(text, sizeof text, "%.40s %.2s %.5g%s%s", metric,
                 (const char *)sqlite3_column_text(st, 0), v, *d.unit ? " " : "", d.unit);
        add_limit(f, 0, 0, v, text);
    }
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : db_fail(s, "reading the criteria", err, errlen);
}

/* The bands of a campaign's calibrated sources for one metric (schema 12): the source, the
 * condition variable ?3's value, the sd (NULL: unbounded), from each calibration's latest
 * execution in the campaign, by source and value. */
static void bands_sql(char *sql, size_t n, int ax)
{
    snprintf(sql, n,
             "SELECT 'calibrated:' || k.name, c.%s, b.sd FROM calibration k "
             "JOIN calibration_band b USING (calibration_id) JOIN condition c USING "
             "(condition_id) WHERE k.campaign_id = ?1 AND b.metric = ?2 AND k.calibration_id = "
             "(SELECT max(k2.calibration_id) FROM calibration k2 WHERE k2.campaign_id = ?1 AND "
             "k2.name = k.name) ORDER BY 1, 2",
             plot_vars[ax].name);
}

/* Calls row(user, source, value, sd) for each band of metric against condition variable ax in
 * campaign cid (sd NAN: unbounded). Returns 0, or -1 with err. */
static int each_band(struct store *s, int64_t cid, const char *metric, int ax,
                     void (*row)(void *user, const char *source, double x, double sd), void *user,
                     char *err, size_t errlen)
{
    char sql[1024];
    bands_sql(sql, sizeof sql, ax);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the calibration's bands", err, errlen);
    sqlite3_bind_int64(st, 1, cid);
    sqlite3_bind_text(st, 2, metric, -1, SQLITE_STATIC);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW)
        row(user, (const char *)sqlite3_column_text(st, 0), sqlite3_column_double(st, 1),
            column_or_nan(st, 2));
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : db_fail(s, "reading the calibration's bands", err, errlen);
}

struct band_fill {
    struct figure *f;
    double xs, ys; /* the printed units' scales */
    int nomem;
};

/* A band's row onto its series' point at that value: value -+ 2 sd (the coverage of about
 * 95 % of a Gaussian, as the report's +- beside the figure). */
static void band_onto(void *user, const char *source, double x, double sd)
{
    struct band_fill *b = user;
    for (int i = 0; i < b->f->n; i++) {
        struct series *sr = &b->f->s[i];
        if (strcmp(sr->name, source) != 0 || sr->n == 0) continue;
        if (!sr->blo) {
            sr->blo = malloc(sr->n * sizeof *sr->blo);
            sr->bhi = malloc(sr->n * sizeof *sr->bhi);
            if (!sr->blo || !sr->bhi) {
                b->nomem = 1;
                return;
            }
            for (size_t k = 0; k < sr->n; k++)
                sr->blo[k] = sr->bhi[k] = NAN;
        }
        for (size_t k = 0; k < sr->n; k++)
            if (sr->x[k] == x * b->xs) {
                sr->blo[k] = sr->y[k] - 2.0 * sd * b->ys;
                sr->bhi[k] = sr->y[k] + 2.0 * sd * b->ys;
                sr->unbounded += !isfinite(sd);
                sr->banded++;
            }
    }
}

struct band_note {
    char *out;
    size_t n;
    int bands, unbounded, unlisted; /* unlisted: unbounded values past what out holds */
    struct display d;
};

static void band_noted(void *user, const char *source, double x, double sd)
{
    (void)source;
    struct band_note *b = user;
    b->bands++;
    if (isfinite(sd)) return;
    char v[48];
    snprintf(v, sizeof v, "%s%g", b->unbounded++ ? ", " : "", x * b->d.scale);
    size_t k = strlen(b->out);
    if (b->unlisted || k + strlen(v) + 1 > b->n) /* a whole value or none: "and N more" */
        b->unlisted++;
    else
        memcpy(b->out + k, v, strlen(v) + 1);
}

/* How many conditions of the campaign's calibrated sources have metric but no band row (a
 * calibration bands only its first 64 predicted conditions, docs/calibration.md). */
static const char sql_unbanded[] =
    "SELECT count(*) FROM run r JOIN source s USING (source_id) JOIN calibration k ON s.name = "
    "'calibrated:' || k.name AND k.campaign_id = ?1 AND k.calibration_id = (SELECT "
    "max(k2.calibration_id) FROM calibration k2 WHERE k2.campaign_id = ?1 AND k2.name = k.name) "
    "JOIN metric m ON m.run_id = r.run_id AND m.name = ?2 WHERE r.campaign_id = ?1 AND r.status "
    "= 'ok' AND r.run_id = (SELECT max(r2.run_id) FROM run r2 WHERE r2.campaign_id = ?1 AND "
    "r2.condition_id = r.condition_id AND r2.source_id = r.source_id AND r2.status = 'ok') AND "
    "NOT EXISTS (SELECT 1 FROM calibration_band b WHERE b.calibration_id = k.calibration_id AND "
    "b.condition_id = r.condition_id AND b.metric = ?2)";

static int unbanded(struct store *s, int64_t cid, const char *metric, long long *n, char *err,
                    size_t errlen)
{
    sqlite3_stmt *st;
    *n = 0;
    if (sqlite3_prepare_v2(store_db(s), sql_unbanded, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the calibration's bands", err, errlen);
    sqlite3_bind_int64(st, 1, cid);
    sqlite3_bind_text(st, 2, metric, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) *n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : db_fail(s, "reading the calibration's bands", err, errlen);
}

int plot_band_note(struct store *s, int64_t campaign_id, const char *metric, const char *x,
                   enum units_system units, char *out, size_t n, char *err, size_t errlen)
{
    int ax = numeric_var(x ? x : "sink_speed");
    char at[256] = "";
    struct band_note b = {at, sizeof at, 0,
                          0,  0,         display_in(ax >= 0 ? plot_vars[ax].unit : "1", units)};
    if (n) *out = '\0';
    if (ax < 0 || metrics_find(metric) < 0) return 0;
    if (each_band(s, campaign_id, metric, ax, band_noted, &b, err, errlen)) return -1;
    if (!b.bands) return 0;
    /* nothing shaded when every band is unbounded: no "shaded" then */
    int k = snprintf(out, n, "%s",
                     b.unbounded == b.bands
                         ? "; not shaded: the calibrated model's figures have no band"
                         : "; shaded: the calibrated model's figures +- 2 sd (linearised, from "
                           "its parameters' covariance)");
    char more[48] = "";
    if (b.unlisted) snprintf(more, sizeof more, " and %d more", b.unlisted);
    if (b.unbounded && k >= 0 && (size_t)k < n)
        snprintf(out + k, n - (size_t)k,
                 "; no band (a gap) at %s = %s%s%s%s, where the sd is unbounded",
                 plot_vars[ax].label, at, *b.d.unit ? " " : "", b.d.unit, more);
    long long none;
    if (unbanded(s, campaign_id, metric, &none, err, errlen)) return -1;
    k = (int)strlen(out);
    if (none && (size_t)k < n)
        snprintf(out + k, n - (size_t)k,
                 "; no band at %lld of its conditions, past the first %d predicted ones, which "
                 "alone are banded",
                 none, CALIBRATE_MAX_TARGETS);
    return 0;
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
    double xs = plot_unit(plot_vars[ax].unit).scale;
    double ys = plot_unit(metric_info[m].unit).scale;
    double gs = group >= 0 ? plot_unit(plot_vars[group].unit).scale : 1.0;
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
                         plot_unit(plot_vars[group].unit).unit);
            snprintf(label, sizeof label, "%.255s", with);
        }
        if (counts[5] > 1 /* plot_vars[5]: gear */ &&
            sqlite3_column_text(st, 8)) { /* a line a variant */
            size_t k = strlen(label);
            snprintf(label + k, sizeof label - k, ", %s", (const char *)sqlite3_column_text(st, 8));
        }
        if (!cur || strcmp(cur->source, label) != 0 || (group >= 0 && g != cur_g)) {
            if (f->n == PLOT_MAX_RUNS) break;
            cur = &f->s[f->n++];
            if (group < 0)
                cur->style = style_of((const char *)sqlite3_column_text(st, 5),
                                      (const char *)sqlite3_column_text(st, 6));
            snprintf(cur->label, sizeof cur->label, "%s", label);
            snprintf(cur->source, sizeof cur->source, "%s", label);
            if (group < 0)
                snprintf(cur->name, sizeof cur->name, "%s",
                         (const char *)sqlite3_column_text(st, 6));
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
        f->nfailed += sqlite3_column_int(st, 7);
        if (sqlite3_column_int(st, 7) && f->nmark < PLOT_MAX_MARKS)
            f->mark[f->nmark++] = (struct mark){0, cur->x[cur->n], cur->y[cur->n]};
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
    if (!contour && sweep_limits(s, f, cid, metric, ys, err, errlen)) return -1;
    if (!contour && group < 0) { /* one line per source: a calibrated one's band */
        struct band_fill b = {f, xs, ys, 0};
        if (each_band(s, cid, metric, ax, band_onto, &b, err, errlen)) return -1;
        if (b.nomem) {
            snprintf(err, errlen, "out of memory for a band");
            return -1;
        }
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
    static const char *const fixed[] = {
        sql_swept,  sql_campaign_runs, sql_run_label, sql_campaign_id,   sql_peaks,
        sql_limits, sql_failed,        sql_weight,    sql_metric_limits, sql_judged};
    enum { NFIXED = sizeof fixed / sizeof fixed[0] };
    if (i < NFIXED) return fixed[i];
    if (i == NFIXED) return sweep_sql(buf, n, 0, 1), buf;
    if (i == NFIXED + 1) return sweep_sql(buf, n, 0, -1), buf;
    if (i == NFIXED + 2) return values_sql(buf, n, 1), buf;
    if (i == NFIXED + 3) return bands_sql(buf, n, 0), buf;
    if (i == NFIXED + 4) return sql_unbanded;
    return NULL;
}

/* ---- drawing ---------------------------------------------------------------------------- */

/* The most points of one band's polygon side (a sweep's points of a source beyond it are
 * drawn without their band's remainder). */
#define PLOT_BAND_MAX 512

/* Set1 of ColorBrewer: told apart in colour, and by line style in grey print. */
static const int palette[8][3] = {{228, 26, 28}, {55, 126, 184}, {77, 175, 74},   {152, 78, 163},
                                  {255, 127, 0}, {166, 86, 40},  {247, 129, 191}, {153, 153, 153}};

/* PLplot reads '#' as its escape character; a control character prints as a space (PLplot
 * broke a legend entry at a label's newline, its lines printed over the next entries'). */
static void plain(char *out, size_t n, const char *in)
{
    size_t k = 0;
    for (; *in && k + 2 < n; in++) {
        unsigned char c = (unsigned char)*in;
        if (c == '#') out[k++] = '#';
        out[k++] = c < 0x20 || c == 0x7f ? ' ' : *in;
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

/* How far a sweep's window reaches for its bands, in spans of its values. */
#define BAND_REACH 2.0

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
        double blo = INFINITY, bhi = -INFINITY;
        for (int i = 0; i < f->n; i++) {
            range(f->s[i].x, f->s[i].n, &xlo, &xhi);
            range(f->s[i].y, f->s[i].n, &ylo, &yhi);
            if (f->s[i].blo) {
                range(f->s[i].blo, f->s[i].n, &blo, &bhi);
                range(f->s[i].bhi, f->s[i].n, &blo, &bhi);
            }
        }
        /* the bands as far as BAND_REACH times the values' span beyond them, cut at the frame
         * past it: a band many times its figure (a time of a peak's, docs/calibration.md)
         * would flatten every line */
        double span = yhi - ylo > 0 ? yhi - ylo : fabs(yhi) > 0 ? fabs(yhi) : 1.0;
        ylo = fmin(ylo, fmax(blo, ylo - BAND_REACH * span));
        yhi = fmax(yhi, fmin(bhi, yhi + BAND_REACH * span));
    }
    for (int i = 0; ch < 0 && i < f->nlim; i++) /* the limits in sight */
        if (f->lim[i].panel == which) {
            if (f->lim[i].vertical)
                range(&f->lim[i].value, 1, &xlo, &xhi);
            else
                range(&f->lim[i].value, 1, &ylo, &yhi);
        }
    double dx = xhi - xlo, dy = yhi - ylo;
    if (!(dx > 0)) dx = fabs(xhi) > 0 ? fabs(xhi) : 1.0;
    if (!(dy > 0)) dy = fabs(yhi) > 0 ? fabs(yhi) : 1.0;
    w[0] = xlo - 0.05 * dx;
    w[1] = xhi + 0.05 * dx;
    w[2] = ylo - 0.05 * dy;
    w[3] = yhi + 0.05 * dy;
}

/* The symbols drawn with plstring (UTF-8, as the cairo drivers write text): a sweep's points,
 * a measured record's markers and peaks, a failed run's mark. */
#define SYM_POINT  "\u25cf"
#define SYM_RECORD "\u25cb"
#define SYM_PEAK   "\u25c6"
#define SYM_FAILED "\u2716"

/* A series' pen: its colour, and the line style and width of its source's style. PLplot's
 * line styles (pllsty): 1 solid, 4 long dashes with short gaps, 5 dash-dot. */
static const struct pen {
    int lsty;
    double width;
} pens[STYLE_COUNT] = {
    [STYLE_SIMULATION] = {1, 1.5},
    [STYLE_OTHER] = {5, 1.5},
    [STYLE_THEORY] = {4, 3.0}, /* wider: it shows around the thin line drawn over it */
    [STYLE_MEASURED] = {1, 2.0},
};

static void series_draw(const struct figure *f, const struct series *s, int i, const double *x,
                        const double *y, const double w[4])
{
    plcol0(2 + i % 8);
    pllsty(pens[s->style].lsty);
    plwidth(pens[s->style].width);
    if (s->peaks) { /* a record's peak: a point, or at its stroke on the axis when no force */
        plschr(0.0, 1.3);
        if (isfinite(x[0]) && isfinite(y[0])) plstring(1, x, y, SYM_PEAK);
        if (isfinite(x[0]) && !isfinite(y[0])) {
            PLFLT xl[2] = {x[0], x[0]}, yl[2] = {w[2], w[2] + 0.25 * (w[3] - w[2])};
            plwidth(1.0);
            plline(2, xl, yl);
            plstring(1, xl, yl, SYM_PEAK);
        }
        plschr(0.0, 0.85);
        return;
    }
    if (s->n > 1) plline((PLINT)s->n, x, y);
    plschr(0.0, 0.7);
    /* a lone point among dense lines: its symbol, or it would not be drawn at all */
    if (f->points || s->n == 1) plstring((PLINT)s->n, x, y, SYM_POINT);
    if (s->style == STYLE_MEASURED && !f->points && s->n > 1) { /* a marker every 1/12th */
        size_t step = s->n / 12 ? s->n / 12 : 1;
        for (size_t k = 0; k < s->n; k += step)
            plstring(1, x + k, y + k, SYM_RECORD);
    }
    plschr(0.0, 0.85);
}

/* A banded series' band colour: an entry of the colour map's own past the line colours (11
 * on, one a banded series: the legend's boxes, drawn after every band, read them all at once),
 * set to the series' colour at a quarter opacity when its band is drawn. */
static int band_colour(const struct figure *f, int i)
{
    int j = 0;
    for (int k = 0; k < i; k++)
        j += f->s[k].blo != NULL;
    return 11 + j;
}

/* A series' band, shaded under the lines in its colour: a polygon over each run of points
 * with a band, an error bar where a point's neighbours have none; nothing (a gap) where the
 * sd is unbounded or not stored. */
static void band_draw(const struct figure *f, int i)
{
    const struct series *s = &f->s[i];
    int col = band_colour(f, i);
    plscol0a(col, palette[i % 8][0], palette[i % 8][1], palette[i % 8][2], 0.25);
    plcol0(col);
    pllsty(1);
    plwidth(1.5);
    for (size_t k = 0; k < s->n;) {
        if (!isfinite(s->blo[k]) || !isfinite(s->bhi[k])) {
            k++;
            continue;
        }
        size_t e = k;
        while (e + 1 < s->n && isfinite(s->blo[e + 1]) && isfinite(s->bhi[e + 1]))
            e++;
        if (e == k) { /* a bar, darker than a shade to be seen */
            PLFLT x = s->x[k], lo = s->blo[k], hi = s->bhi[k];
            plscol0a(col, palette[i % 8][0], palette[i % 8][1], palette[i % 8][2], 0.6);
            plcol0(col);
            plerry(1, &x, &lo, &hi);
            plscol0a(col, palette[i % 8][0], palette[i % 8][1], palette[i % 8][2], 0.25);
            plcol0(col);
        } else {
            PLFLT px[2 * PLOT_BAND_MAX], py[2 * PLOT_BAND_MAX];
            size_t m = 0;
            for (size_t q = k; q <= e && m < PLOT_BAND_MAX; q++, m++) {
                px[m] = s->x[q];
                py[m] = s->bhi[q];
            }
            for (size_t q = k + m; q-- > k;) {
                px[m] = s->x[q];
                py[m++] = s->blo[q];
            }
            plfill((PLINT)m, px, py);
        }
        k = e + 1;
    }
}

/* A limit line's pen: black, each of a figure's limits in a dash pattern of its own (PLplot's
 * pllsty 2 to 8: short dashes, long dashes, and dash-dot patterns), wider past the seventh, so
 * that its legend entry names it. */
static const int limit_styles[] = {2, 3, 6, 7, 8, 4, 5};
#define NLIMIT_STYLES (int)(sizeof limit_styles / sizeof limit_styles[0])
static int limit_style(int i)
{
    return limit_styles[i % NLIMIT_STYLES];
}
static double limit_width(int i)
{
    return i < NLIMIT_STYLES ? 1.2 : 2.4;
}

/* Whether a tag centred at (x, y) of size w x h (mm) would touch one of the n placed. */
static int tag_collides(double (*placed)[2], int n, double x, double y, double w, double h)
{
    for (int i = 0; i < n; i++)
        if (fabs(placed[i][0] - x) < w && fabs(placed[i][1] - y) < h) return 1;
    return 0;
}

/* Each limit line of a panel tagged with its number, which its legend entry begins with: a
 * vertical line's right of it (left at the frame) just below the panel's top, a horizontal
 * line's above it at the panel's right; a tag that would touch one already placed goes a row
 * lower (a column further left). Sizes in mm: plgchr's character height, plgvpd and plgspa's
 * viewport and page. */
static void limit_tags(const struct figure *f, int which, const double w[4])
{
    PLFLT def, ht, vx0, vx1, vy0, vy1, sx0, sx1, sy0, sy1;
    plschr(0.0, 0.7);
    plgchr(&def, &ht);
    plgvpd(&vx0, &vx1, &vy0, &vy1);
    plgspa(&sx0, &sx1, &sy0, &sy1);
    double pw = (vx1 - vx0) * (sx1 - sx0), ph = (vy1 - vy0) * (sy1 - sy0);
    double mx = pw / (w[1] - w[0]), my = ph / (w[3] - w[2]); /* mm a unit of each axis */
    double placed[PLOT_MAX_LIMITS][2];
    int n = 0;
    for (int i = 0; i < f->nlim; i++) {
        const struct limit *l = &f->lim[i];
        if (l->panel != which) continue;
        char tag[16]; /* i is below PLOT_MAX_LIMITS */
        snprintf(tag, sizeof tag, "%d", i + 1);
        double tw = ht * (0.65 * (double)strlen(tag) + 0.5), th = ht * 1.5, x, y;
        if (l->vertical) {
            double at = (l->value - w[0]) * mx;
            x = at + 0.6 * tw <= pw - 0.5 * tw ? at + 0.6 * tw : at - 0.6 * tw;
            y = ph - 0.6 * th;
            for (int k = 0; k <= n && tag_collides(placed, n, x, y, tw, th); k++)
                y -= th;
        } else {
            x = pw - 0.6 * tw;
            y = (l->value - w[2]) * my + 0.6 * th;
            if (y + 0.5 * th > ph) y -= 1.2 * th; /* at the top: below the line */
            for (int k = 0; k <= n && tag_collides(placed, n, x, y, tw, th); k++)
                x -= tw;
        }
        placed[n][0] = x;
        placed[n][1] = y;
        n++;
        plptex(w[0] + x / mx, w[2] + y / my, 1.0, 0.0, 0.5, tag);
    }
    plschr(0.0, 0.85);
}

/* The limit lines of a panel, dashed black and numbered, and the failed runs' marks. Their
 * names go in the legend after their numbers, not beside the lines: two close lines' names
 * printed there overlapped each other and the curves (docs/cli.md, plot). */
static void limits_draw(const struct figure *f, int which, const double w[4])
{
    plcol0(1);
    for (int i = 0; i < f->nlim; i++) {
        const struct limit *l = &f->lim[i];
        if (l->panel != which) continue;
        pllsty(limit_style(i));
        plwidth(limit_width(i));
        PLFLT x[2] = {w[0], w[1]}, y[2] = {l->value, l->value};
        if (l->vertical) {
            x[0] = x[1] = l->value;
            y[0] = w[2];
            y[1] = w[3];
        }
        plline(2, x, y);
    }
    pllsty(1);
    plwidth(1.0);
    limit_tags(f, which, w);
    plschr(0.0, 1.4);
    for (int i = 0; i < f->nmark; i++) {
        const struct mark *m = &f->mark[i];
        if (m->panel != which) continue;
        PLFLT x = m->x, y = isfinite(m->y) ? m->y : w[2] + 0.5 * (w[3] - w[2]);
        plstring(1, &x, &y, SYM_FAILED);
    }
    plschr(0.0, 0.85);
}

/* The y axis's label, in two lines (split at the space nearest its middle) when it would be
 * longer than the panel is high: its length taken as 0.6 character heights a character, as
 * the sans-serif glyphs are on average (plgchr: the height in mm; plgspa: the page's size). */
/* How many character heights further out than their usual 5 a y axis's label goes for the
 * axis's ticks, plain numbers (52000 lbf): past four digits, one more a digit. */
static double tick_reach(double lo, double hi)
{
    double m = fmax(fabs(lo), fabs(hi));
    return m >= 1e4 ? floor(log10(m)) - 3.0 : 0.0;
}

static void y_label(char *label, double height, double lo, double hi)
{
    double out = tick_reach(lo, hi);
    PLFLT xmin, xmax, ymin, ymax, def, ht;
    plgspa(&xmin, &xmax, &ymin, &ymax);
    plgchr(&def, &ht);
    char *cut = NULL;
    size_t n = strlen(label);
    if ((double)n * 0.6 * ht > 0.95 * height * (ymax - ymin))
        for (char *p = label; *p; p++)
            if (*p == ' ' && (!cut || labs((long)(p - label) - (long)n / 2) <
                                          labs((long)(cut - label) - (long)n / 2)))
                cut = p;
    if (!cut) {
        plmtex("l", 5.0 + out, 0.5, 0.5, label);
        return;
    }
    *cut = '\0';
    plmtex("l", 5.6 + out, 0.5, 0.5, label);
    plmtex("l", 4.4 + out, 0.5, 0.5, cut + 1);
    *cut = ' ';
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
    plsxax(8, 0); /* plain numbers on the axes, never a "(x10^5)" exponent */
    plsyax(8, 0);
    plcol0(10); /* a light grid under black axes */
    plwidth(0.5);
    plbox("g", 0.0, 0, "g", 0.0, 0);
    plcol0(1);
    plwidth(1.0);
    plbox(with_xlabel ? "bcnst" : "bcst", 0.0, 0, "bcnstv", 0.0, 0);
    plain(xl, sizeof xl, xlabel);
    plain(yl, sizeof yl, ylabel);
    if (with_xlabel) plmtex("b", 3.0, 0.5, 0.5, xl);
    y_label(yl, y1 - y0, w[2], w[3]);
    /* the models first, the theory's wide dashes under the simulation's thin line (both show
     * where they agree), the records over them */
    static const enum series_style order[] = {STYLE_THEORY, STYLE_OTHER, STYLE_SIMULATION,
                                              STYLE_MEASURED};
    for (int i = 0; ch < 0 && !which && i < f->n; i++) /* the bands under every line */
        if (f->s[i].blo) band_draw(f, i);
    for (int o = 0; o < STYLE_COUNT; o++)
        for (int i = 0; i < f->n; i++) {
            const struct series *s = &f->s[i];
            if (s->style != order[o]) continue;
            const double *x = which ? s->x2 : s->x;
            const double *y = ch >= 0 ? s->ys[ch] : which ? s->y2 : s->y;
            series_draw(f, s, i, x, y, w);
        }
    if (ch < 0) limits_draw(f, which, w);
    pllsty(1);
    plwidth(1.0);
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

/* The legend's entries (the series, the limit lines, the failed marks) and its columns: two
 * unless one entry is long. */
static int legend_entries(const struct figure *f)
{
    int bands = 0;
    for (int i = 0; i < f->n; i++)
        bands += f->s[i].blo != NULL;
    return f->n + bands + f->nlim + (f->nmark > 0);
}

/* Whether a series' band runs past its panel's frame (window_of's BAND_REACH). */
static int band_cut(const struct figure *f, const struct series *s)
{
    double w[4];
    window_of(f, 0, -1, w);
    for (size_t k = 0; k < s->n; k++)
        if (s->blo[k] < w[2] || s->bhi[k] > w[3]) return 1;
    return 0;
}

/* A band's legend entry: [unbounded somewhere][cut at the frame]. */
static const char *const band_text[2][2] = {
    {"+- 2 sd (linearised)", "+- 2 sd (linearised), cut at the frame"},
    {"+- 2 sd (linearised); gap: unbounded", "+- 2 sd (linearised), cut; gap: unbounded"}};

/* A band's legend entry into out, with "none past the first 64 predicted" when points of its
 * series have no band stored. */
static const char *band_entry(const struct figure *f, const struct series *s, char *out, size_t n)
{
    if (s->unbounded >= s->banded) return "no band: its sd is unbounded"; /* nothing shaded */
    const char *t = band_text[s->unbounded > 0][band_cut(f, s)];
    if ((size_t)s->banded >= s->n) return t;
    snprintf(out, n, "%s; none past the first %d predicted", t, CALIBRATE_MAX_TARGETS);
    return out;
}

static int legend_columns(const struct figure *f)
{
    size_t longest = 0;
    for (int i = 0; i < f->n; i++)
        if (strlen(f->s[i].label) > longest) longest = strlen(f->s[i].label);
    for (int i = 0; i < f->nlim; i++)
        if (strlen(f->lim[i].label) > longest) longest = strlen(f->lim[i].label);
    for (int i = 0; i < f->n; i++) /* a band's entry: "+- 2 sd (linearised), cut; ..." */
        if (f->s[i].blo) {
            char t[96];
            size_t l = strlen(band_entry(f, &f->s[i], t, sizeof t));
            if (l > longest) longest = l;
        }
    return legend_entries(f) < 2 || longest > 34 ? 1 : 2;
}

/* The characters of a legend entry that fit the page's width at the legend's usual type size
 * (a one-column legend, its line sample before the text; some 88 of them on either page) */
#define LEGEND_FITS 76

/* The legend: a sample of each series' line and symbol (and its band's shade), then each
 * limit line's with its name, and the failed marks' when the figure has them. */
static void legend(const struct figure *f, double y0, double y1)
{
    enum { N = 2 * PLOT_MAX_RUNS + PLOT_MAX_LIMITS + 1 };
    PLINT opt[N], tcol[N], lcol[N], lsty[N], scol[N], snum[N], bcol[N], bpat[N];
    PLFLT lw[N], ss[N], bscale[N], bwidth[N];
    char texts[N][280], bandtexts[PLOT_MAX_RUNS][96];
    const char *text[N], *sym[N];
    /* an entry each: its options, colour, line style and width, symbol's size and glyph */
    struct entry {
        PLINT opt, col, lsty, nsym;
        PLFLT width, size;
        const char *sym, *text;
    } e[N];
    int n = 0;
    for (int i = 0; i < f->n; i++) {
        const struct series *s = &f->s[i];
        int lone = s->n == 1 && !s->peaks; /* drawn as its symbol (series_draw) */
        int marked = f->points || lone || s->style == STYLE_MEASURED;
        e[n++] = (struct entry){(s->peaks ? 0 : PL_LEGEND_LINE) | (marked ? PL_LEGEND_SYMBOL : 0),
                                2 + i % 8,
                                pens[s->style].lsty,
                                1,
                                pens[s->style].width,
                                s->peaks ? 1.3 : 0.8,
                                s->peaks            ? SYM_PEAK
                                : f->points || lone ? SYM_POINT
                                                    : SYM_RECORD,
                                s->label};
        if (s->blo) /* its band, a box of its shade */
            e[n++] = (struct entry){PL_LEGEND_COLOR_BOX,
                                    band_colour(f, i),
                                    1,
                                    0,
                                    1.0,
                                    1.0,
                                    "",
                                    band_entry(f, s, bandtexts[i], sizeof bandtexts[i])};
    }
    char named[PLOT_MAX_LIMITS][sizeof f->lim[0].label + 16]; /* "2: structural stroke ..." */
    for (int i = 0; i < f->nlim; i++) {
        snprintf(named[i], sizeof named[i], "%d: %s", i + 1, f->lim[i].label);
        e[n++] =
            (struct entry){PL_LEGEND_LINE, 1, limit_style(i), 0, limit_width(i), 1.0, "", named[i]};
    }
    char failed[96] = "failed the limit"; /* and how many are marked, when not all */
    if (f->nfailed > f->nmark)
        snprintf(failed, sizeof failed, "failed (%d of %ld marked)", f->nmark, f->nfailed);
    if (f->nmark) e[n++] = (struct entry){PL_LEGEND_SYMBOL, 1, 1, 1, 1.0, 1.4, SYM_FAILED, failed};
    for (int i = 0; i < n; i++) {
        opt[i] = e[i].opt;
        tcol[i] = 1;
        lcol[i] = scol[i] = bcol[i] = e[i].col;
        bpat[i] = 0;
        bscale[i] = 0.8;
        bwidth[i] = 1.0;
        lsty[i] = e[i].lsty;
        lw[i] = e[i].width;
        ss[i] = e[i].size;
        snum[i] = e[i].nsym;
        plain(texts[i], sizeof texts[i], e[i].text);
        text[i] = texts[i];
        sym[i] = e[i].sym;
    }
    /* an entry too long for the page's width (a gear variant's name, with the field it
     * changed) in smaller type, so that it ends inside the page rather than cut at its edge */
    size_t longest = 0;
    for (int i = 0; i < n; i++)
        if (strlen(text[i]) > longest) longest = strlen(text[i]);
    PLFLT ts = longest > LEGEND_FITS ? 0.8 * LEGEND_FITS / (PLFLT)longest : 0.8;
    if (ts < 0.4) ts = 0.4;
    PLFLT wl, hl;
    int cols = legend_columns(f);
    plvpor(0.08, 0.97, y0, y1);
    plwind(0.0, 1.0, 0.0, 1.0);
    pllegend(&wl, &hl, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_VIEWPORT | PL_POSITION_INSIDE | PL_POSITION_TOP | PL_POSITION_LEFT, 0.0,
             0.0, 0.08, 0, 1, 1, (n + cols - 1) / cols, cols, n, opt, 0.8, ts, 1.7, 0.0, tcol, text,
             bcol, bpat, bscale, bwidth, lcol, lsty, lw, scol, ss, snum, sym);
}

static int draw(const struct figure *f, enum plot_kind kind, const char *device, const char *path)
{
    /* a page of print size: 720 x 480 pt (10 x 6.7 in), or taller for stacked channels and for
     * a legend of more than four rows (two in a load-stroke diagram, whose limit lines take a
     * row each; 22 pt a row), so that the panels keep their height; a
     * sweep's smaller (540 x 400 pt), for its text to stay readable where the report sets
     * its figures two abreast. Margins in points: 38 above for the title, 58 below the
     * panels for the ticks and the axis label. */
    int entries = legend_entries(f), cols = legend_columns(f);
    int rows = (entries + cols - 1) / cols;
    int wpt = kind == PLOT_SWEEP ? 540 : 720;
    int kept = kind == PLOT_LOAD_STROKE ? 2 : 4; /* its limits named in a row each below */
    int grown = 22 * (rows > kept ? rows - kept : 0);
    int h = (kind == PLOT_TIME ? 120 + 160 * f->nchannels : kind == PLOT_SWEEP ? 400 : 480) + grown;
    plsdev(device);
    plsfnam(path);
    plspage(0.0, 0.0, wpt, h, 0, 0);
    plscolbg(255, 255, 255);
    plscmap0n(11 + PLOT_MAX_RUNS); /* the line colours, then a band colour a series */
    plscol0(0, 255, 255, 255);
    plscol0(1, 0, 0, 0);
    for (int i = 0; i < 8; i++)
        plscol0(2 + i, palette[i][0], palette[i][1], palette[i][2]);
    plscol0(10, 210, 210, 210);
    plinit();
    pladv(0);
    /* PLplot's characters grow with the page, as the square root of its area (plgchr's
     * default height, mm): a page grown for its legend keeps the type of the page it grew
     * from, or its legend's rows, taller than the 17 pt a row reserved below, ran over the
     * axes' labels and off the page, and its ticks and labels over one another */
    PLFLT def, ht;
    plgchr(&def, &ht);
    plschr(grown ? def * sqrt((double)(h - grown) / h) : 0.0, kind == PLOT_SWEEP ? 1.0 : 0.85);
    double legend_h = f->n ? ((kind == PLOT_SWEEP ? 21.0 : 17.0) * rows + 12.0) / h : 0.0;
    double top = 1.0 - 38.0 / h, bottom = legend_h + 58.0 / h;
    double left = (kind == PLOT_SWEEP ? 64.0 : 80.0) / wpt, right = 0.97;
    if (kind == PLOT_SWEEP) { /* wide ticks (160000 ft-lbf): the panel further right */
        PLFLT w[4];
        plgchr(&def, &ht);
        window_of(f, 0, -1, w);
        left += tick_reach(w[2], w[3]) * ht * 72.0 / 25.4 / wpt;
    }
    if (kind == PLOT_LOAD_STROKE) {
        panel(f, 0.1, 0.5, bottom, top, 0, -1, f->xlabel, f->ylabel, 1);
        panel(f, 0.6, 0.97, bottom, top, 1, -1, f->x2label, f->y2label, 1);
    } else if (kind == PLOT_TIME) {
        double step = (top - bottom) / f->nchannels;
        for (int c = 0; c < f->nchannels; c++) {
            double y1 = top - c * step, y0 = y1 - step + 16.0 / h;
            panel(f, 0.12, 0.97, y0, y1, 0, c, f->xlabel, f->ylabels[c], c == f->nchannels - 1);
        }
    } else if (kind == PLOT_CONTOUR) {
        contour_panel(f, 0.12, 0.84, bottom, top - 0.05);
    } else {
        panel(f, left, right, bottom, top, 0, -1, f->xlabel, f->ylabel, 1);
    }
    char title[700];
    plain(title, sizeof title, f->title);
    plcol0(1);
    plvpor(0.0, 1.0, 0.0, 1.0);
    plwind(0.0, 1.0, 0.0, 1.0);
    plschr(0.0, 1.0);
    plptex(0.5, 1.0 - 22.0 / h, 1.0, 0.0, 0.5, title);
    plschr(0.0, kind == PLOT_SWEEP ? 1.05 : 0.8);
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
    struct display v = plot_unit("m/s"); /* the sink speed in the axes' units */
    if (!sweep && same)
        snprintf(cond, sizeof cond, ", V_s = %g %s, N = %g", f->s[0].sink * v.scale, v.unit,
                 f->s[0].lift);
    for (int i = 0; !sweep && i < f->n; i++) {
        struct series *sr = &f->s[i];
        char label[sizeof sr->label + 64];
        if (same)
            snprintf(label, sizeof label, "%s", sr->source);
        else
            snprintf(label, sizeof label, "%s, %g %s, N = %g", sr->source, sr->sink * v.scale,
                     v.unit, sr->lift);
        snprintf(sr->label, sizeof sr->label, "%.255s", label);
    }
    if (rq->title)
        snprintf(f->title, sizeof f->title, "%s", rq->title);
    else if (rq->kind == PLOT_LOAD_STROKE)
        snprintf(f->title, sizeof f->title, "Load-stroke diagram%s", cond);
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
    plot_system = rq->units;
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
