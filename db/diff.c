#include "diff.h"

#include "store_raw.h"

#include <cjson/cJSON.h>
#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "metrics.h"
#include "names.h"
#include "report.h"
#include "report_units.h"

/* A campaign by id, or the latest of that name. */
static const char sql_campaign[] =
    "SELECT campaign_id, name FROM campaign WHERE campaign_id = ?1 OR name = ?2 "
    "ORDER BY campaign_id = ?1 DESC, started_at DESC, campaign_id DESC LIMIT 1";
/* The names a store has, for the message when none is the one asked for. */
static const char sql_campaign_names[] =
    "SELECT name FROM campaign GROUP BY name ORDER BY max(started_at) DESC LIMIT 200";
/* A side's runs: the latest successful one of each source, gear and condition (of one gear
 * when ?2 names one), in the order the match walks them: by gear too unless ?3 is 0 (both
 * sides name their gear, so that two variants compare). SQLite takes the bare columns from
 * the row max() picks. */
#define SIDE_COLUMNS                                                                               \
    "s.name, c.sink_speed, c.lift_ratio, c.drop_mass, c.attitude, c.horizontal_speed, g.name "     \
    "FROM run r JOIN source s USING (source_id) JOIN condition c USING (condition_id) "            \
    "JOIN gear g USING (gear_id) "
static const char sql_side[] =
    "SELECT max(r.run_id), " SIDE_COLUMNS
    "WHERE r.campaign_id = ?1 AND r.status = 'ok' AND (?2 IS NULL OR g.name = ?2) "
    "GROUP BY r.source_id, r.condition_id, r.gear_id "
    "ORDER BY s.name, CASE WHEN ?3 THEN g.name END, c.sink_speed, c.lift_ratio, c.drop_mass, "
    "c.attitude, c.horizontal_speed";
/* How many gears a side ran (successfully), for whether the match is by gear too. */
static const char sql_gear_count[] =
    "SELECT count(DISTINCT r.gear_id) FROM run r JOIN gear g USING (gear_id) "
    "WHERE r.campaign_id = ?1 AND r.status = 'ok' AND (?2 IS NULL OR g.name = ?2)";
/* One run's key, for the conditions only one side has (listed after the matched ones). */
static const char sql_key[] = "SELECT r.run_id, " SIDE_COLUMNS "WHERE r.run_id = ?1";
/* A run's built-in metrics, its row of run_metric: column m + 1 is metric_info[m] (schema 14;
 * tests/test_store.c holds the columns to metric_info's order). */
static const char sql_metrics[] = "SELECT * FROM run_metric WHERE run_id = ?1";
static const char sql_verdicts[] =
    "SELECT k.name, v.passed FROM verdict v JOIN criterion k USING (criterion_id) "
    "WHERE v.run_id = ?1 ORDER BY k.name";

#define NKEY 5 /* sink speed, lift ratio, drop mass, attitude, horizontal speed */
static const char *const key_name[NKEY] = {"sink_speed", "lift_ratio", "drop_mass", "attitude",
                                           "horizontal_speed"};

struct key {
    int64_t run;
    char source[256], gear[128]; /* as long as a source's and a gear's names may be */
    double k[NKEY];
};

/* A side: its campaign, and a cursor over its runs in sql_side's order (one row at a time,
 * so that a diff of 100 000 runs holds two keys, not 100 000), and the run ids of those the
 * other side did not match, listed after the matched ones. */
struct side {
    int64_t id;
    char name[256];
    struct store *store;
    sqlite3_stmt *runs;
    struct key k; /* the current run, when has */
    int has;
    int gears;     /* how many it ran */
    int64_t *only; /* the unmatched runs, in order */
    size_t nonly, caponly;
};

struct verdicts {
    char (*name)[256];
    int *passed;
    int n;
};

int diff_format_parse(const char *name, enum diff_format *f)
{
    static const char *const names[] = {"md", "csv", "json"};
    for (int i = 0; i < 3; i++)
        if (strcmp(name, names[i]) == 0) {
            *f = (enum diff_format)i;
            return 0;
        }
    return -1;
}

static int db_fail(struct store *s, const char *what, char *err, size_t errlen)
{
    snprintf(err, errlen, "%s: %s: %s", store_path(s), what, sqlite3_errmsg(store_db(s)));
    return -1;
}

/* The names a statement's first column gives (at most 200): each for names_hint, and a list
 * "'a', 'b', ..." cut to fit, for a message. */
struct name_list {
    char list[1024], names[200][128];
    const char *known[201];
    int n;
};

/* Steps st to its end into l; found is set when `name` is among the names. Returns the last
 * sqlite3_step code (SQLITE_DONE, or the error). */
static int collect_names(sqlite3_stmt *st, struct name_list *l, const char *name, int *found)
{
    size_t used = 0;
    int rc;
    l->list[0] = '\0';
    l->n = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW && l->n < 200) {
        char *nm = l->names[l->n];
        snprintf(nm, sizeof l->names[0], "%s", (const char *)sqlite3_column_text(st, 0));
        if (found && strcmp(nm, name) == 0) *found = 1;
        l->known[l->n] = nm;
        size_t k = strlen(nm);
        if (used + k + 8 < sizeof l->list) { /* , 'name' */
            if (l->n) memcpy(l->list + used, ", ", 2), used += 2;
            l->list[used++] = '\'';
            memcpy(l->list + used, nm, k);
            used += k;
            l->list[used++] = '\'';
            l->list[used] = '\0';
        }
        l->n++;
    }
    l->known[l->n] = NULL;
    return rc == SQLITE_ROW ? SQLITE_DONE : rc; /* past the 200 listed: the rest left unread */
}

/* "no campaign 'x' (its campaigns: a, b, ...); did you mean 'y'?" into err. */
static int no_campaign(struct store *s, const char *asked, char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_campaign_names, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the campaigns", err, errlen);
    static struct name_list l; /* 26 kB: not on the stack */
    collect_names(st, &l, asked, NULL);
    sqlite3_finalize(st);
    char hint[128];
    snprintf(err, errlen, "%s: no campaign '%s' (by id or name; the store has %s)%s", store_path(s),
             asked, l.n ? l.list : "none", names_hint(hint, sizeof hint, asked, l.known));
    return -1;
}

/* The gears a campaign ran, for --gear-a and --gear-b: 0 when `gear` is one of them, else -1
 * with "campaign 'C' ran no gear 'x' (its gears: 'a', 'b'); did you mean 'a'?" in err. */
static const char sql_gear_names[] =
    "SELECT DISTINCT g.name FROM run r JOIN gear g USING (gear_id) WHERE r.campaign_id = ?1 "
    "ORDER BY 1 LIMIT 200";

static int gear_known(struct store *s, int64_t campaign_id, const char *campaign, const char *gear,
                      char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_gear_names, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s, "reading the gears", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    static struct name_list l;
    int found = 0, rc = collect_names(st, &l, gear, &found);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) return db_fail(s, "reading the gears", err, errlen);
    if (found) return 0;
    char hint[192];
    snprintf(err, errlen, "%s: campaign '%s' ran no gear '%s' (its gears: %s)%s", store_path(s),
             campaign, gear, l.n ? l.list : "none", names_hint(hint, sizeof hint, gear, l.known));
    return -1;
}

static int load_side(const struct diff_side *d, struct side *out, char *err, size_t errlen)
{
    sqlite3 *db = store_db(d->store);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql_campaign, -1, &st, NULL) != SQLITE_OK)
        return db_fail(d->store, "reading the campaign", err, errlen);
    char *end;
    long long id = strtoll(d->campaign, &end, 10);
    sqlite3_bind_int64(st, 1, *end || end == d->campaign ? -1 : id);
    sqlite3_bind_text(st, 2, d->campaign, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        out->id = sqlite3_column_int64(st, 0);
        snprintf(out->name, sizeof out->name, "%s", (const char *)sqlite3_column_text(st, 1));
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE) return no_campaign(d->store, d->campaign, err, errlen);
    if (rc != SQLITE_ROW) return db_fail(d->store, "reading the campaign", err, errlen);
    /* a misspelt gear matched no run: every run "only in" the other side, and exit 0 */
    if (d->gear && gear_known(d->store, out->id, out->name, d->gear, err, errlen)) return -1;

    out->store = d->store;
    for (int q = 0; q < 2; q++) { /* its gears' count, then its runs (?3 bound by diff_write) */
        sqlite3_stmt **p = q ? &out->runs : &st;
        if (sqlite3_prepare_v2(db, q ? sql_side : sql_gear_count, -1, p, NULL) != SQLITE_OK)
            return db_fail(d->store, "reading the runs", err, errlen);
        sqlite3_bind_int64(*p, 1, out->id);
        if (d->gear) sqlite3_bind_text(*p, 2, d->gear, -1, SQLITE_STATIC);
    }
    rc = sqlite3_step(st);
    out->gears = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : db_fail(d->store, "reading the gears", err, errlen);
}

/* A key from a row of sql_side or sql_key. */
static void read_key(sqlite3_stmt *st, struct key *k)
{
    k->run = sqlite3_column_int64(st, 0);
    snprintf(k->source, sizeof k->source, "%s", (const char *)sqlite3_column_text(st, 1));
    for (int i = 0; i < NKEY; i++)
        k->k[i] = sqlite3_column_double(st, 2 + i);
    snprintf(k->gear, sizeof k->gear, "%s", (const char *)sqlite3_column_text(st, 7));
}

/* Steps the side to its next run (has 0 past the last). Returns 0, or -1 with err. */
static int side_next(struct side *s, char *err, size_t errlen)
{
    int rc = sqlite3_step(s->runs);
    s->has = rc == SQLITE_ROW;
    if (s->has) read_key(s->runs, &s->k);
    return rc == SQLITE_ROW || rc == SQLITE_DONE
               ? 0
               : db_fail(s->store, "reading the runs", err, errlen);
}

/* Notes the side's current run as unmatched and steps on. */
static int side_skip(struct side *s, char *err, size_t errlen)
{
    if (s->nonly == s->caponly) {
        size_t cap = s->caponly ? 2 * s->caponly : 256;
        int64_t *o = realloc(s->only, cap * sizeof *o);
        if (!o) {
            snprintf(err, errlen, "out of memory for %zu unmatched runs", cap);
            return -1;
        }
        s->only = o, s->caponly = cap;
    }
    s->only[s->nonly++] = s->k.run;
    return side_next(s, err, errlen);
}

/* The order sql_side sorts in, equal within DIFF_MATCH_TOLERANCE; by gear too when by_gear. */
static int key_cmp(const struct key *a, const struct key *b, int by_gear)
{
    int c = strcmp(a->source, b->source);
    if (!c && by_gear) c = strcmp(a->gear, b->gear);
    if (c) return c < 0 ? -1 : 1;
    for (int i = 0; i < NKEY; i++) {
        double x = a->k[i], y = b->k[i];
        if (fabs(x - y) <= DIFF_MATCH_TOLERANCE * fmax(fabs(x), fabs(y))) continue;
        return x < y ? -1 : 1;
    }
    return 0;
}

/* The metrics asked for into m (indices into metric_info). Returns their count, or -1. */
static int chosen_metrics(const char *list, int *m, char *err, size_t errlen)
{
    static const char *const tables34[] = {"max_cg_displacement", "max_stroke", "max_tire_force",
                                           "system_energy", "strut_energy"};
    int n = 0;
    if (list && strcmp(list, "all") == 0) {
        for (int i = 0; i < METRIC_COUNT; i++)
            m[n++] = i;
        return n;
    }
    if (!list) {
        for (int i = 0; i < 5; i++)
            m[n++] = metrics_find(tables34[i]);
        return n;
    }
    const char *known[METRIC_COUNT + 1];
    for (int i = 0; i < METRIC_COUNT; i++)
        known[i] = metric_info[i].key;
    known[METRIC_COUNT] = NULL;
    for (const char *p = list; *p;) {
        size_t len = strcspn(p, ",");
        char name[64];
        snprintf(name, sizeof name, "%.*s", (int)(len < 63 ? len : 63), p);
        int i = metrics_find(name);
        if (i < 0) {
            char hint[128];
            snprintf(err, errlen,
                     "--metrics: unknown metric '%s' (docs/metrics.md lists them, or 'all')%s",
                     name, names_hint(hint, sizeof hint, name, known));
            return -1;
        }
        if (n < METRIC_COUNT) m[n++] = i;
        p += len;
        if (*p) p++;
    }
    return n;
}

/* run's metrics into v (NAN where it has none). */
static int run_metrics(struct store *s, sqlite3_stmt *st, int64_t run, double *v, char *err,
                       size_t errlen)
{
    for (int i = 0; i < METRIC_COUNT; i++)
        v[i] = NAN;
    sqlite3_bind_int64(st, 1, run);
    int rc = sqlite3_step(st);
    for (int m = 0; rc == SQLITE_ROW && m < METRIC_COUNT; m++)
        if (sqlite3_column_type(st, 1 + m) != SQLITE_NULL) v[m] = sqlite3_column_double(st, 1 + m);
    sqlite3_reset(st);
    return rc == SQLITE_DONE || rc == SQLITE_ROW ? 0
                                                 : db_fail(s, "reading the metrics", err, errlen);
}

static int run_verdicts(struct store *s, sqlite3_stmt *st, int64_t run, struct verdicts *v,
                        char *err, size_t errlen)
{
    v->n = 0;
    sqlite3_bind_int64(st, 1, run);
    int rc, cap = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (v->n == cap) {
            cap = cap ? 2 * cap : 16;
            void *a = realloc(v->name, (size_t)cap * sizeof *v->name);
            if (a) v->name = a;
            void *b = a ? realloc(v->passed, (size_t)cap * sizeof *v->passed) : NULL;
            if (b) v->passed = b;
            if (!a || !b) {
                sqlite3_reset(st);
                snprintf(err, errlen, "out of memory for the verdicts");
                return -1;
            }
        }
        snprintf(v->name[v->n], sizeof v->name[0], "%s", (const char *)sqlite3_column_text(st, 0));
        v->passed[v->n++] = sqlite3_column_int(st, 1);
    }
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 0 : db_fail(s, "reading the verdicts", err, errlen);
}

/* ---- output ----------------------------------------------------------------------------- */

struct writer {
    FILE *f;
    const struct diff_options *o;
    int rows; /* JSON: the objects written in the current array */
    int matched, changed, figures_differ;
    int by_gear; /* a side ran several gears: Markdown names each row's gear */
};

/* Markdown: a run's source, and its gear when a side ran several. */
static void md_source(const struct writer *w, const struct key *k)
{
    report_md_text(w->f, k->source);
    if (!w->by_gear) return;
    fputs(", ", w->f);
    report_md_text(w->f, k->gear);
}

/* The condition in words, in the units asked: "V = 3.048 m/s, N = 1, m = 9400 kg". */
static void condition_text(const struct key *k, enum units_system sys, char *out, size_t n)
{
    struct display v = display_in("m/s", sys), m = display_in("kg", sys),
                   a = display_in("rad", sys);
    int w = snprintf(out, n, "V = %.6g %s, N = %.6g, m = %.6g %s", k->k[0] * v.scale, v.unit,
                     k->k[1], k->k[2] * m.scale, m.unit);
    if (w > 0 && (size_t)w < n && k->k[3] != 0)
        w += snprintf(out + w, n - (size_t)w, ", attitude %.6g %s", k->k[3] * a.scale, a.unit);
    if (w > 0 && (size_t)w < n && k->k[4] != 0)
        snprintf(out + w, n - (size_t)w, ", V_L = %.6g %s", k->k[4] * v.scale, v.unit);
}

static void csv_key(FILE *f, const struct key *k)
{
    report_csv_text(f, k->source);
    for (int i = 0; i < NKEY; i++)
        fprintf(f, ",%.10g", k->k[i]);
}

static cJSON *json_key(const struct key *k)
{
    cJSON *c = cJSON_CreateObject();
    cJSON_AddStringToObject(c, "source", k->source);
    for (int i = 0; i < NKEY; i++)
        cJSON_AddNumberToObject(c, key_name[i], k->k[i]);
    return c;
}

/* A number, or null where it is missing (NaN). */
static void json_number(cJSON *o, const char *key, double v)
{
    if (isnan(v))
        cJSON_AddNullToObject(o, key);
    else
        cJSON_AddNumberToObject(o, key, v);
}

/* One object of an array of the document's top level, printed and freed: cJSON's layout two
 * levels deeper (the object's and the array's: two tabs after each line break), ", " between
 * objects as cJSON_Print puts it. */
static void json_item(struct writer *w, cJSON *o)
{
    char *text = cJSON_Print(o);
    cJSON_Delete(o);
    if (!text) return;
    if (w->rows++) fputs(", ", w->f);
    for (const char *p = text; *p; p++) {
        fputc(*p, w->f);
        if (*p == '\n') fputs("\t\t", w->f);
    }
    free(text);
}

/* ",value" in CSV, or "," where it is missing. */
static void csv_number(FILE *f, double v)
{
    if (isnan(v))
        fputc(',', f);
    else
        fprintf(f, ",%.10g", v);
}

static void begin(struct writer *w, const struct side *a, const struct side *b,
                  const struct diff_side *da, const struct diff_side *db)
{
    FILE *f = w->f;
    switch (w->o->format) {
    case DIFF_MD:
        fputs("### Campaign ", f);
        report_md_text(f, a->name);
        fprintf(f, " (A, id %" PRId64 "%s", a->id, da->gear ? ", gear " : "");
        if (da->gear) report_md_text(f, da->gear);
        fputs(") against ", f);
        report_md_text(f, b->name);
        fprintf(f, " (B, id %" PRId64 "%s", b->id, db->gear ? ", gear " : "");
        if (db->gear) report_md_text(f, db->gear);
        fputs(")\n\n", f);
        fputs("| Source | Condition | Figure | A | B | B - A | (B - A) / A |\n"
              "| --- | --- | --- | ---: | ---: | ---: | ---: |\n",
              f);
        break;
    case DIFF_CSV: {
        struct display v = display_in("m/s", w->o->units), m = display_in("kg", w->o->units);
        fprintf(f,
                "source,sink speed / %s,lift ratio,drop mass / %s,attitude / rad,horizontal "
                "speed / %s,run A,run B,figure,unit,A,B,B - A,relative / %%\n",
                v.unit, m.unit, v.unit);
        break;
    }
    case DIFF_JSON: {
        /* the document is written as it goes, as cJSON_Print would lay it out whole: the
         * head (a, b, units) printed by cJSON without its closing brace, then each array's
         * objects one by one (json_item), then the counts */
        cJSON *root = cJSON_CreateObject(), *ca = cJSON_AddObjectToObject(root, "a"),
              *cb = cJSON_AddObjectToObject(root, "b");
        cJSON_AddNumberToObject(ca, "campaign_id", (double)a->id);
        cJSON_AddStringToObject(ca, "campaign", a->name);
        cJSON_AddStringToObject(ca, "store", store_path(da->store));
        if (da->gear) cJSON_AddStringToObject(ca, "gear", da->gear);
        cJSON_AddNumberToObject(cb, "campaign_id", (double)b->id);
        cJSON_AddStringToObject(cb, "campaign", b->name);
        cJSON_AddStringToObject(cb, "store", store_path(db->store));
        if (db->gear) cJSON_AddStringToObject(cb, "gear", db->gear);
        cJSON_AddStringToObject(root, "units", "SI");
        char *text = cJSON_Print(root);
        cJSON_Delete(root);
        size_t n = text ? strlen(text) : 0;
        if (n >= 2) fprintf(f, "%.*s,\n\t\"conditions\":\t[", (int)(n - 2), text); /* no "\n}" */
        free(text);
        break;
    }
    }
}

/* One matched condition: each figure either run has, and the verdicts that changed. */
static void matched(struct writer *w, const struct key *ka, const struct key *kb, const int *m,
                    int nm, const double *va, const double *vb, const struct verdicts *pa,
                    const struct verdicts *pb, char (*changes)[1024], int *nchanges)
{
    FILE *f = w->f;
    char cond[256];
    condition_text(ka, w->o->units, cond, sizeof cond);
    cJSON *row = NULL, *figs = NULL;
    if (w->o->format == DIFF_JSON) {
        row = json_key(ka);
        cJSON_AddNumberToObject(row, "run_a", (double)ka->run);
        cJSON_AddNumberToObject(row, "run_b", (double)kb->run);
        cJSON_AddStringToObject(row, "gear_a", ka->gear);
        cJSON_AddStringToObject(row, "gear_b", kb->gear);
        figs = cJSON_AddObjectToObject(row, "figures");
    }
    for (int i = 0; i < nm; i++) {
        double a = va[m[i]], b = vb[m[i]];
        if (isnan(a) && isnan(b)) continue;
        const char *si = metric_info[m[i]].unit;
        /* (B - A) / |A|: the change relative to A, NAN where A is 0 or either is missing */
        double d = b - a, rel = a != 0 ? 100.0 * d / fabs(a) : NAN;
        if (d != 0 || isnan(d)) w->figures_differ++;
        struct display u = display_in(si, w->o->units);
        int pure = !*u.unit;
        switch (w->o->format) {
        case DIFF_MD: {
            char ta[64] = "-", tb[64] = "-", td[64] = "-", tr[64] = "-";
            int dec = pure ? 4 : u.decimals;
            if (!isnan(a)) snprintf(ta, sizeof ta, "%.*f", dec, a * u.scale);
            if (!isnan(b)) snprintf(tb, sizeof tb, "%.*f", dec, b * u.scale);
            if (!isnan(d))
                snprintf(td, sizeof td, "%+.*f%s%s", dec, d * u.scale, pure ? "" : " ", u.unit);
            if (!isnan(rel)) snprintf(tr, sizeof tr, "%+.2f %%", rel);
            fputs("| ", f);
            md_source(w, ka);
            fputs(" | ", f);
            report_md_text(f, cond);
            fprintf(f, " | %s%s%s | %s | %s | %s | %s |\n", metric_info[m[i]].key,
                    pure ? "" : " / ", u.unit, ta, tb, td, tr);
            break;
        }
        case DIFF_CSV:
            csv_key(f, ka);
            fprintf(f, ",%" PRId64 ",%" PRId64 ",%s,", ka->run, kb->run, metric_info[m[i]].key);
            report_csv_text(f, pure ? "1" : u.unit);
            csv_number(f, a * u.scale);
            csv_number(f, b * u.scale);
            csv_number(f, d * u.scale);
            csv_number(f, rel);
            fputc('\n', f);
            break;
        case DIFF_JSON: {
            cJSON *x = cJSON_AddObjectToObject(figs, metric_info[m[i]].key);
            json_number(x, "a", a);
            json_number(x, "b", b);
            json_number(x, "difference", d);
            json_number(x, "relative_percent", rel);
            cJSON_AddStringToObject(x, "unit", si);
            break;
        }
        }
    }
    /* the verdicts, merged by criterion name (both lists sorted): those that differ */
    cJSON *vj = row ? cJSON_AddArrayToObject(row, "verdicts_changed") : NULL;
    for (int i = 0, j = 0; i < pa->n || j < pb->n;) {
        int c = i == pa->n ? 1 : j == pb->n ? -1 : strcmp(pa->name[i], pb->name[j]);
        const char *name = c <= 0 ? pa->name[i] : pb->name[j];
        int x = c <= 0 ? pa->passed[i] : -1, y = c >= 0 ? pb->passed[j] : -1;
        if (c <= 0) i++;
        if (c >= 0) j++;
        if (x == y) continue;
        static const char *const word[] = {"none", "fail", "pass"};
        w->changed++;
        if (vj) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "criterion", name);
            cJSON_AddStringToObject(e, "a", word[x + 1]);
            cJSON_AddStringToObject(e, "b", word[y + 1]);
            cJSON_AddItemToArray(vj, e);
        } else if (*nchanges < 256) {
            snprintf(changes[(*nchanges)++], sizeof changes[0], "%s%s%s\x1f%s\x1f%s\x1f%s\x1f%s",
                     ka->source, w->by_gear ? ", " : "", w->by_gear ? ka->gear : "", cond, name,
                     word[x + 1], word[y + 1]);
        }
    }
    if (row) json_item(w, row);
    w->matched++;
}

/* The runs of one side the other did not match, after the matched ones: md a list, csv a row
 * with its side's run alone and no figures, JSON the array's objects. Each is read again by its
 * run id. */
static int list_unmatched(struct writer *w, const struct side *s, const char *which, char *err,
                          size_t errlen)
{
    FILE *f = w->f;
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s->store), sql_key, -1, &st, NULL) != SQLITE_OK)
        return db_fail(s->store, "reading the runs", err, errlen);
    w->rows = 0;
    for (size_t i = 0; i < s->nonly; i++) {
        sqlite3_bind_int64(st, 1, s->only[i]);
        if (sqlite3_step(st) != SQLITE_ROW) {
            sqlite3_finalize(st);
            return db_fail(s->store, "reading the runs", err, errlen);
        }
        struct key k;
        read_key(st, &k);
        sqlite3_reset(st);
        char cond[256];
        condition_text(&k, w->o->units, cond, sizeof cond);
        if (w->o->format == DIFF_MD) {
            if (i == 0) fprintf(f, "\nOnly in %s:\n\n", which);
            fputs("- ", f);
            md_source(w, &k);
            fputs(", ", f);
            report_md_text(f, cond);
            fprintf(f, " (run %" PRId64 ")\n", k.run);
        } else if (w->o->format == DIFF_CSV) {
            csv_key(f, &k);
            if (which[0] == 'A')
                fprintf(f, ",%" PRId64 ",,,,,,,\n", k.run);
            else
                fprintf(f, ",,%" PRId64 ",,,,,,\n", k.run);
        } else {
            cJSON *x = json_key(&k);
            cJSON_AddNumberToObject(x, "run", (double)k.run);
            cJSON_AddStringToObject(x, "gear", k.gear);
            json_item(w, x);
        }
    }
    sqlite3_finalize(st);
    return 0;
}

int diff_write(const struct diff_side *da, const struct diff_side *db, const struct diff_options *o,
               FILE *out, char *err, size_t errlen)
{
    struct side a = {0}, b = {0};
    int m[METRIC_COUNT], nm = chosen_metrics(o->metrics, m, err, errlen);
    if (nm < 0) return -1;
    sqlite3_stmt *ma = NULL, *mb = NULL, *sa = NULL, *sb = NULL;
    int rc = -1;
    struct verdicts pa = {0}, pb = {0};
    char(*changes)[1024] = malloc(256 * sizeof *changes);
    int nchanges = 0;
    struct writer w = {.f = out, .o = o};
    if (load_side(da, &a, err, errlen) || load_side(db, &b, err, errlen)) goto done;
    /* a side of several gears pairs each gear with the other side's of that name; one gear a
     * side (or one named by --gear-a and --gear-b) is compared with the other whatever its name */
    int by_gear = a.gears > 1 || b.gears > 1;
    w.by_gear = by_gear;
    sqlite3_bind_int(a.runs, 3, by_gear), sqlite3_bind_int(b.runs, 3, by_gear);
    if (!changes) {
        snprintf(err, errlen, "out of memory for the verdicts that changed");
        goto done;
    }
    if (sqlite3_prepare_v2(store_db(da->store), sql_metrics, -1, &ma, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(store_db(da->store), sql_verdicts, -1, &sa, NULL) != SQLITE_OK) {
        db_fail(da->store, "reading the figures", err, errlen);
        goto done;
    }
    if (sqlite3_prepare_v2(store_db(db->store), sql_metrics, -1, &mb, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(store_db(db->store), sql_verdicts, -1, &sb, NULL) != SQLITE_OK) {
        db_fail(db->store, "reading the figures", err, errlen);
        goto done;
    }
    if (side_next(&a, err, errlen) || side_next(&b, err, errlen)) goto done;
    begin(&w, &a, &b, da, db);
    /* a merge of the two sorted cursors: O(n) pairs, each two indexed reads a side, and the
     * memory of two keys (and of the unmatched runs' ids) whatever n */
    double va[METRIC_COUNT], vb[METRIC_COUNT];
    while (a.has && b.has) {
        int c = key_cmp(&a.k, &b.k, by_gear);
        if (c < 0 || c > 0) { /* listed after the merge */
            if (side_skip(c < 0 ? &a : &b, err, errlen)) goto done;
            continue;
        }
        if (run_metrics(da->store, ma, a.k.run, va, err, errlen) ||
            run_metrics(db->store, mb, b.k.run, vb, err, errlen) ||
            run_verdicts(da->store, sa, a.k.run, &pa, err, errlen) ||
            run_verdicts(db->store, sb, b.k.run, &pb, err, errlen))
            goto done;
        matched(&w, &a.k, &b.k, m, nm, va, vb, &pa, &pb, changes, &nchanges);
        if (side_next(&a, err, errlen) || side_next(&b, err, errlen)) goto done;
    }
    while (a.has)
        if (side_skip(&a, err, errlen)) goto done;
    while (b.has)
        if (side_skip(&b, err, errlen)) goto done;
    if (o->format == DIFF_MD && nchanges > 0) {
        fputs("\nVerdicts that changed:\n\n| Source | Condition | Criterion | A | B |\n"
              "| --- | --- | --- | --- | --- |\n",
              out);
        for (int k = 0; k < nchanges; k++) {
            fputs("|", out);
            for (char *p = changes[k], *q; p; p = q) {
                q = strchr(p, '\x1f');
                if (q) *q++ = '\0';
                fputc(' ', out);
                report_md_text(out, p);
                fputs(" |", out);
            }
            fputc('\n', out);
        }
        if (w.changed > nchanges) /* the table holds the first 256 */
            fprintf(out, "\n(the first %d of the %d verdicts that changed)\n", nchanges, w.changed);
    }
    if (o->format == DIFF_JSON) fputs("],\n\t\"only_a\":\t[", out);
    if (list_unmatched(&w, &a, "A", err, errlen)) goto done;
    if (o->format == DIFF_JSON) fputs("],\n\t\"only_b\":\t[", out);
    if (list_unmatched(&w, &b, "B", err, errlen)) goto done;
    if (o->format == DIFF_JSON)
        fprintf(out, "],\n\t\"matched\":\t%d,\n\t\"verdicts_changed\":\t%d\n}\n", w.matched,
                w.changed);
    if (o->format == DIFF_MD)
        fprintf(out,
                "\n%d conditions matched, %zu only in A, %zu only in B; %d verdicts "
                "changed.\n",
                w.matched, a.nonly, b.nonly, w.changed);
    rc = 0;
done:
    sqlite3_finalize(ma), sqlite3_finalize(mb), sqlite3_finalize(sa), sqlite3_finalize(sb);
    sqlite3_finalize(a.runs), sqlite3_finalize(b.runs);
    free(pa.name), free(pa.passed), free(pb.name), free(pb.passed);
    free(changes), free(a.only), free(b.only);
    return rc;
}
