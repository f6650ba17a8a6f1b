#include "report.h"

#include "store_raw.h"

#include <cjson/cJSON.h>
#include <limits.h>
#include <ctype.h>
#include <math.h>
#include <nettle/base64.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "calibrate.h"
#include "headline.h"
#include "metrics.h"
#include "plot.h"
#include "report_units.h"

#define NCOL 5

/* The columns of Tables 3-4: view column, header, SI unit (printed as report_units says). */
static const struct column {
    const char *label;
    const char *si;
} columns[NCOL] = {
    {"Maximum vertical displacement of center of gravity", "m"},
    {"Maximum shock-absorber stroke", "m"},
    {"Maximum tire vertical force", "N"},
    {"Shock-absorbing system energy", "J"},
    {"Shock absorber energy", "J"},
};

/* Column c's header in sys: "label / unit", into buf. Returns buf. */
static const char *column_header(int c, enum units_system sys, char *buf, size_t n)
{
    snprintf(buf, n, "%s / %s", columns[c].label, display_in(columns[c].si, sys).unit);
    return buf;
}

/* A row as printed: its label and values (already scaled; NAN prints "-"), or percentages. */
struct row {
    char label[256];
    double v[NCOL];
    int percent;
    /* a calibrated row's band: +- 2 standard deviations beside each figure (scaled as v; 0:
     * none, INFINITY: unbounded) */
    double band[NCOL];
};

int report_format_parse(const char *name, enum report_format *f)
{
    static const char *const names[] = {"md", "csv", "tex", "html"};
    for (int i = 0; i < 4; i++) {
        if (strcmp(name, names[i]) == 0) {
            *f = (enum report_format)i;
            return 0;
        }
    }
    return -1;
}

static int fail(struct store *s, const char *what, char *err, size_t errlen)
{
    snprintf(err, errlen, "%s: %s: %s", store_path(s), what, sqlite3_errmsg(store_db(s)));
    return -1;
}

static void cell(const struct row *r, int c, char *out, size_t n)
{
    double v = r->v[c];
    if (!isfinite(v))
        snprintf(out, n, "-");
    else if (r->percent) /* truncated to 0.01 %, as Table 3 prints 0.2289 % as 0.22 % */
        snprintf(out, n, "%.2f%%", floor(v * 100.0 + 1e-6) / 100.0);
    else if (r->band[c] > 0.0 && isfinite(r->band[c]))
        snprintf(out, n, "%.2f +- %.2f", v, r->band[c]);
    else if (r->band[c] > 0.0)
        snprintf(out, n, "%.2f +- unbounded", v);
    else
        snprintf(out, n, "%.2f", v);
}

/* Text from scripts and gear files (names, labels, messages) escaped for each format, one
 * function each; every text cell of a report goes through put_text. Control characters (a
 * newline ends a Markdown row, a blank line a TeX cell) print as spaces, but in CSV, whose
 * quoted cells hold them. */

/* TeX: the ten specials as text, so that a name never becomes a command. A text that begins
 * with [ or * gets {} before it: after a row's \\ they would be its optional arguments
 * (\\[2pt] a vertical skip, \\* no page break), and the text would vanish or break the build. */
/* TeX's specials escaped; in a table's cell (cell), a name may also wrap at a gear variant's
 * changed field, its path and value ("[strut.oil.main.orifice=7.088e-05]"), whose one word
 * overran its column. */
static void put_tex_in(FILE *f, const char *s, int cell)
{
    if (*s == '[' || *s == '*') fputs("{}", f);
    int word = 1;   /* at a word's start: after a space or an underscore's break */
    size_t len = 0; /* the word's bytes */
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        /* a word longer than 20 bytes, wider than a paragraph column, may wrap between any
         * two of its characters (not inside one of UTF-8's): a name of 250 letters had run
         * 1 260 pt past its column and off the page. Shorter words are kept whole. */
        if (word) len = strcspn(s, " _");
        if (!word && len > 20 && c != ' ' && c != '_' && (c < 0x80 || c >= 0xc0))
            fputs("\\allowbreak{}", f);
        word = c == ' ' || c == '_';
        if (c == '_') /* a name's words may wrap in a paragraph column (p{}, X) */
            fputs("\\_\\allowbreak{}", f);
        else if (cell && ((c == '=' && isalnum((unsigned char)s[1])) ||
                          (c == '.' && isalpha((unsigned char)s[1]))))
            fprintf(f, "%c\\allowbreak{}", c);
        else if (strchr("&%$#{}", c))
            fprintf(f, "\\%c", c);
        else if (c == '\\')
            fputs("\\textbackslash{}", f);
        else if (c == '^')
            fputs("\\textasciicircum{}", f);
        else if (c == '~')
            fputs("\\textasciitilde{}", f);
        else if (c == '<' || c == '>') /* OT1 has no < and > in text */
            fputs(c == '<' ? "\\textless{}" : "\\textgreater{}", f);
        else if (c == '|')
            fputs("$|$", f);
        else
            fputc(c < 0x20 || c == 0x7f ? ' ' : c, f);
    }
}

static void put_tex(FILE *f, const char *s)
{
    put_tex_in(f, s, 0);
}

/* Markdown (GitHub's tables, CommonMark, Python-Markdown): a | ends a cell unless escaped and a
 * \ escapes what follows; a [ would open a link or an image (![), a ` a code span (inside which
 * no escape holds): both escaped with a \. A < opens raw HTML or an autolink only before a
 * letter, /, ! or ? (CommonMark 0.30, sections 6.5 and 6.6), an & an entity only before a letter
 * or #: there they print as the entities &lt; and &amp;, which every renderer shows as < and &
 * (Python-Markdown has no \< and passed \<script> on as a tag), and as they are everywhere
 * else ("<=" reads "<=" in the file and in the rendering). A > first in a cell is escaped with
 * a \ (a block quote first on a line). */
static void put_md(FILE *f, const char *s)
{
    for (const char *p = s; *p; p++) {
        unsigned char c = (unsigned char)*p, next = (unsigned char)p[1];
        int letter = (next | 0x20) >= 'a' && (next | 0x20) <= 'z';
        if (c == '<' && (letter || (next && strchr("/!?", next))))
            fputs("&lt;", f);
        else if (c == '&' && (letter || next == '#'))
            fputs("&amp;", f);
        else if (c == '|' || c == '\\' || c == '[' || c == '`' || (c == '>' && p == s))
            fprintf(f, "\\%c", c);
        else
            fputc(c < 0x20 || c == 0x7f ? ' ' : c, f);
    }
}

void report_md_text(FILE *f, const char *s)
{
    put_md(f, s);
}

/* HTML: element text and attribute values alike; with wrap, a line may break after each
 * underscore (<wbr>), so that a metric's name as a header wraps in a narrow column. */
static void put_html_wrap(FILE *f, const char *s, int wrap)
{
    for (; *s; s++) {
        switch (*s) {
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '&': fputs("&amp;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&#39;", f); break;
        case '_': fputs(wrap ? "_<wbr>" : "_", f); break;
        default: fputc(*s, f);
        }
    }
}

static void put_html(FILE *f, const char *s)
{
    put_html_wrap(f, s, 0);
}

/* CSV (RFC 4180): every text cell quoted, a quote doubled. A text cell that begins with
 * = + - @, a tab or a carriage return is a formula to a spreadsheet (CSV injection, OWASP):
 * it gets a leading ' inside the quotes, which the spreadsheet shows as text. Numbers are
 * printed bare by their callers and never get one. */
void report_csv_text(FILE *f, const char *s)
{
    fputc('"', f);
    if (*s && strchr("=+-@\t\r", *s)) fputc('\'', f);
    for (; *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static void put_text(FILE *f, enum report_format fmt, const char *s)
{
    switch (fmt) {
    case REPORT_MD: put_md(f, s); break;
    case REPORT_CSV: report_csv_text(f, s); break;
    case REPORT_TEX: put_tex(f, s); break;
    case REPORT_HTML: put_html(f, s); break;
    }
}

/* The columns' headers in TeX, two short lines each (the unit goes in a row below them). */
static const char *const tex_header[NCOL][2] = {
    {"Max. CG", "displacement"}, {"Max.", "stroke"},     {"Max. tire", "force"},
    {"System", "energy"},        {"Absorber", "energy"},
};

static void table_begin(FILE *f, enum report_format fmt, enum units_system sys, const char *title)
{
    char h[128];
    switch (fmt) {
    case REPORT_MD:
        fputs("### ", f);
        put_text(f, fmt, title);
        fputs("\n\n| Condition |", f);
        for (int c = 0; c < NCOL; c++)
            fprintf(f, " %s |", column_header(c, sys, h, sizeof h));
        fputs("\n| --- |", f);
        for (int c = 0; c < NCOL; c++)
            fputs(" ---: |", f);
        fputc('\n', f);
        break;
    case REPORT_CSV: break; /* one header for the whole file, written by report_write */
    case REPORT_TEX: {
        /* one float a condition that fits the text width: the source's column takes what the
         * numbers leave (tabularx's X, its names wrapped), the headers in two short lines
         * and their units in a row of their own */
        fputs("\\begin{table}[htbp]\n\\centering\\small\\setlength{\\tabcolsep}{4pt}\n\\caption{",
              f);
        put_text(f, fmt, title);
        fputs("}\n\\begin{tabularx}{\\linewidth}{@{}>{\\raggedright\\arraybackslash}Xrrrrr@{}}\n"
              "\\hline\n",
              f);
        for (int line = 0; line < 3; line++) {
            put_text(f, fmt, line == 1 ? "Condition" : "");
            for (int c = 0; c < NCOL; c++) {
                const char *unit = strstr(column_header(c, sys, h, sizeof h), " / ");
                fputs(" & ", f);
                put_text(f, fmt, line < 2 ? tex_header[c][line] : unit ? unit + 3 : "");
            }
            fputs(" \\\\\n", f);
        }
        fputs("\\hline\n", f);
        break;
    }
    case REPORT_HTML:
        fputs("<table class=\"table34\">\n<caption>", f);
        put_text(f, fmt, title);
        fputs("</caption>\n<thead><tr><th>Condition</th>", f);
        for (int c = 0; c < NCOL; c++) {
            fputs("<th>", f);
            put_text(f, fmt, column_header(c, sys, h, sizeof h));
            fputs("</th>", f);
        }
        fputs("</tr></thead>\n<tbody>\n", f);
        break;
    }
}

static void table_row(FILE *f, enum report_format fmt, const char *campaign, double sink,
                      double lift, const struct row *r)
{
    char text[64];
    switch (fmt) {
    case REPORT_MD:
        fputs("| ", f);
        put_text(f, fmt, r->label);
        for (int c = 0; c < NCOL; c++) {
            cell(r, c, text, sizeof text);
            fprintf(f, " | %s", text);
        }
        fputs(" |\n", f);
        break;
    case REPORT_CSV:
        put_text(f, fmt, campaign);
        fprintf(f, ",%.10g,%.10g,", sink, lift);
        put_text(f, fmt, r->label);
        for (int c = 0; c < NCOL; c++) {
            /* numbers only in CSV: percentages without the sign, '-' as an empty field */
            if (isfinite(r->v[c]))
                fprintf(f, ",%.6f", r->v[c]);
            else
                fputc(',', f);
        }
        fputc('\n', f);
        break;
    case REPORT_TEX:
        put_tex_in(f, r->label, 1); /* the source's column wraps its names (X) */
        for (int c = 0; c < NCOL; c++) {
            cell(r, c, text, sizeof text);
            fputs(" & ", f);
            put_text(f, fmt, text);
        }
        fputs(" \\\\\n", f);
        break;
    case REPORT_HTML:
        fprintf(f, "<tr class=\"%s\"><th scope=\"row\">", r->percent ? "error" : "source");
        put_text(f, fmt, r->label);
        fputs("</th>", f);
        for (int c = 0; c < NCOL; c++) {
            cell(r, c, text, sizeof text);
            fprintf(f, "<td>%s</td>", text);
        }
        fputs("</tr>\n", f);
        break;
    }
}

static void table_end(FILE *f, enum report_format fmt)
{
    if (fmt == REPORT_MD) fputc('\n', f);
    if (fmt == REPORT_TEX)
        fputs("\\hline\n\\end{tabularx}\n\n", f); /* the float ends below its notes */
    if (fmt == REPORT_HTML) fputs("</tbody>\n</table>\n", f);
}

/* SQL beside each query, as the store does it: bind, step, read, reset. */
static const char sql_campaign_named[] = "SELECT campaign_id, name FROM campaign WHERE name = ?1 "
                                         "ORDER BY started_at DESC, campaign_id DESC LIMIT 1";
static const char sql_campaign_latest[] =
    "SELECT c.campaign_id, c.name FROM campaign c "
    "WHERE EXISTS (SELECT 1 FROM run r WHERE r.campaign_id = c.campaign_id) "
    "ORDER BY c.started_at DESC, c.campaign_id DESC LIMIT 1";
/* The conditions, and whether each has a measured or bench row. */
static const char sql_conditions[] =
    "SELECT condition_id, sink_speed, lift_ratio, max(source_kind IN ('measured', 'bench')) "
    "FROM table34 WHERE campaign_id = ?1 AND (?2 IS NULL OR abs(sink_speed - ?2) <= ?3) "
    "GROUP BY condition_id ORDER BY sink_speed, lift_ratio, condition_id";
/* The sink speeds a campaign has, for the message when --sink matches none. */
static const char sql_sink_speeds[] =
    "SELECT DISTINCT sink_speed FROM table34 WHERE campaign_id = ?1 ORDER BY sink_speed";
/* A row per source and gear (schema 13), then the gear's name and how many gears the
 * source SOURCE (an id) has at the condition: a row's label names its gear where its source
 * has several (two variants of one model), not where a source has a gear of its own. */
#define SOURCE_GEARS(SOURCE)                                                                       \
    "(SELECT count(DISTINCT r.gear_id) FROM run r WHERE r.campaign_id = ?1 "                       \
    "AND r.condition_id = ?2 AND r.source_id = " SOURCE " AND r.status = 'ok')"
#define RUN_SOURCE(RUN) "(SELECT x.source_id FROM run x WHERE x.run_id = " RUN ")"
#define ROW_GEARS       SOURCE_GEARS("table34.source_id")
#define CAND_GEARS      SOURCE_GEARS(RUN_SOURCE("candidate_run_id"))
#define REF_GEARS       SOURCE_GEARS(RUN_SOURCE("reference_run_id"))
static const char sql_rows[] =
    "SELECT source, source_kind, source_label, max_cg_displacement, max_stroke, "
    "max_tire_force, system_energy, strut_energy, gear, " ROW_GEARS " FROM table34 "
    "WHERE campaign_id = ?1 AND condition_id = ?2 "
    "ORDER BY CASE source_kind WHEN 'model' THEN 0 WHEN 'reference' THEN 1 "
    "WHEN 'bench' THEN 2 ELSE 3 END, "
    "CASE source WHEN 'theoretical' THEN 0 WHEN 'rig' THEN 1 ELSE 2 END, source, gear";
static const char sql_errors[] =
    "SELECT candidate_label, reference_label, max_cg_displacement_error, max_stroke_error, "
    "max_tire_force_error, system_energy_error, strut_energy_error, candidate_gear, "
    "reference_gear, max(" CAND_GEARS ", " REF_GEARS ") FROM table34_error "
    "WHERE campaign_id = ?1 AND condition_id = ?2 AND reference = ?3 "
    "ORDER BY CASE candidate_kind WHEN 'model' THEN 0 WHEN 'reference' THEN 1 "
    "WHEN 'bench' THEN 2 ELSE 3 END, "
    "CASE candidate WHEN 'theoretical' THEN 0 WHEN 'rig' THEN 1 ELSE 2 END, candidate, "
    "candidate_gear, reference_gear";

static const char sql_rig_note[] =
    "SELECT g.name, "
    "m.lift_pressure, m.lift, m.lift_setpoint_ratio, m.lift_min_ratio, m.lift_max_ratio "
    "FROM run r JOIN rig g USING (rig_id) LEFT JOIN run_metric m ON m.run_id = r.run_id "
    "WHERE r.condition_id = ?2 AND r.source_id = (SELECT source_id FROM source WHERE name = "
    "'rig') AND r.campaign_id = ?1 AND r.status = 'ok' "
    "ORDER BY r.run_id DESC LIMIT 1";

/* ... with its latest calibration's misfit (NULL: none, no degree of freedom), its number of
 * unidentified parameters and of parameters (schema 12; NULL before it), and whether it has
 * bands at the condition (none before schema 12, nor past its first 64 predicted conditions). */
static const char sql_calibration_note[] =
    "SELECT s.label, r.tag, c.misfit, c.unidentified, (SELECT count(*) FROM "
    "calibration_parameter p WHERE p.calibration_id = c.calibration_id), EXISTS (SELECT 1 FROM "
    "calibration_band b WHERE b.calibration_id = c.calibration_id AND b.condition_id = ?2) "
    "FROM run r JOIN source s USING (source_id) LEFT JOIN calibration c ON c.calibration_id = "
    "(SELECT max(calibration_id) FROM calibration WHERE campaign_id = ?1 AND 'calibrated:' || "
    "name = s.name) "
    "WHERE r.campaign_id = ?1 AND r.condition_id = ?2 AND r.status = 'ok' "
    "AND s.name LIKE 'calibrated:%' AND r.tag IN ('calibration', 'prediction') "
    "GROUP BY s.source_id ORDER BY s.name";

static double column_or_nan(sqlite3_stmt *st, int i)
{
    return sqlite3_column_type(st, i) == SQLITE_NULL ? NAN : sqlite3_column_double(st, i);
}

/* A calibrated source's bands at a condition, from its latest calibration (schema 12). */
static const char sql_bands[] =
    "SELECT b.metric, b.sd FROM calibration_band b WHERE b.condition_id = ?3 AND "
    "b.calibration_id = (SELECT max(calibration_id) FROM calibration WHERE campaign_id = ?1 "
    "AND 'calibrated:' || name = ?2)";

/* The band of a calibrated source's row (r->band, +- 2 sd, the coverage of about 95 % of a
 * Gaussian). Nothing in CSV, which holds the table's numbers only. */
static int row_bands(struct store *s, const struct report_options *o, int64_t campaign_id,
                     int64_t condition_id, const char *source, struct row *r, char *err,
                     size_t errlen)
{
    if (o->format == REPORT_CSV || strncmp(source, "calibrated:", 11) != 0) return 0;
    static const char *const metric[NCOL] = {"max_cg_displacement", "max_stroke", "max_tire_force",
                                             "system_energy", "strut_energy"};
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_db(s), sql_bands, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the calibration's bands", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    sqlite3_bind_text(st, 2, source, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 3, condition_id);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW)
        for (int c = 0; c < NCOL; c++)
            if (strcmp((const char *)sqlite3_column_text(st, 0), metric[c]) == 0) {
                double sd = column_or_nan(st, 1);
                r->band[c] =
                    isnan(sd) ? INFINITY : 2.0 * sd * display_in(columns[c].si, o->units).scale;
            }
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : fail(s, "reading the calibration's bands", err, errlen);
}

static void put_note(FILE *out, enum report_format fmt, const char *text)
{
    fputs(fmt == REPORT_HTML ? "<p class=\"note\">" : "", out);
    put_text(out, fmt, text);
    fputs(fmt == REPORT_HTML ? ".</p>\n" : ".\n\n", out);
}

/* Under a condition's table, what a calibrated model's row is there: calibrated on this
 * condition, or a prediction where it was not calibrated. */
static int calibration_note(struct store *s, const struct report_options *o, FILE *out,
                            int64_t campaign_id, int64_t condition_id, char *err, size_t errlen)
{
    sqlite3_stmt *st = NULL;
    if (o->format == REPORT_CSV) return 0;
    if (sqlite3_prepare_v2(store_db(s), sql_calibration_note, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the calibrations", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    sqlite3_bind_int64(st, 2, condition_id);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        char text[1024];
        int used = strcmp((const char *)sqlite3_column_text(st, 1), "calibration") == 0;
        int len = snprintf(
            text, sizeof text, "%s: %s; %s", (const char *)sqlite3_column_text(st, 0),
            used ? "calibrated on this condition's drop test (not a validation)"
                 : "predicted; this condition was not used for its calibration",
            sqlite3_column_int(st, 5)
                ? "+- is two standard deviations of its figures from the calibration's "
                  "parameter covariance (linearised, about 95 % coverage)"
                : "no band (+-) is stored for its figures here (a calibration before schema "
                  "12, or a condition past its first 64 predicted ones)");
        /* what the calibration says of itself (docs/calibration.md, when not to trust it) */
        if (sqlite3_column_type(st, 3) != SQLITE_NULL && len > 0 && (size_t)len < sizeof text) {
            double misfit = column_or_nan(st, 2);
            int unidentified = sqlite3_column_int(st, 3), n = sqlite3_column_int(st, 4);
            char m[64];
            if (isnan(misfit))
                snprintf(m, sizeof m, "none (no degree of freedom left)");
            else
                snprintf(m, sizeof m, "%.3g", misfit);
            snprintf(text + len, sizeof text - (size_t)len,
                     ". The calibration's misfit %s (reduced chi-square: near 1 when the model "
                     "fits the drop test within its noise, above %g it cannot), %d of %d "
                     "parameters unidentified by the data%s",
                     m, CALIBRATE_MISFIT_UNTRUSTED, unidentified, n,
                     !(misfit <= CALIBRATE_MISFIT_UNTRUSTED) || unidentified > 0
                         ? ": its figures here are not to be trusted"
                         : "");
        }
        put_note(out, o->format, text);
    }
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : fail(s, "reading the calibrations", err, errlen);
}

/* Under a condition's table, the drop simulation's rig and its lift set-point: Eq. 16's
 * pressure, the lift it gives and the lift's range over the impact. Nothing in CSV, which
 * holds the table's numbers only. */
static int rig_note(struct store *s, const struct report_options *o, FILE *out, int64_t campaign_id,
                    int64_t condition_id, char *err, size_t errlen)
{
    sqlite3_stmt *st = NULL;
    if (o->format == REPORT_CSV) return 0;
    if (sqlite3_prepare_v2(store_db(s), sql_rig_note, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the rig", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    sqlite3_bind_int64(st, 2, condition_id);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        char text[768];
        double p = column_or_nan(st, 1), t = column_or_nan(st, 2), n = column_or_nan(st, 3);
        double lo = column_or_nan(st, 4), hi = column_or_nan(st, 5);
        struct display dp = display_in("Pa", o->units), dt = display_in("N", o->units);
        int len = snprintf(text, sizeof text,
                           "Drop simulation on %s: lift set-point %.*f %s gauge (Eq. 16, "
                           "T = n p pi R^2 = %.*f %s, N = %.3f)",
                           (const char *)sqlite3_column_text(st, 0), dp.decimals, p * dp.scale,
                           dp.unit, dt.decimals, t * dt.scale, dt.unit, n);
        if (isfinite(lo) && isfinite(hi) && len > 0 && (size_t)len < sizeof text)
            snprintf(text + len, sizeof text - (size_t)len,
                     "; over the impact the lift stays within %.2f to %.2f of it", lo, hi);
        put_note(out, o->format, text);
    }
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? 0 : fail(s, "reading the rig", err, errlen);
}

static int html_figure(struct store *s, FILE *out, const struct plot_request *rq,
                       const char *caption, char *err, size_t errlen);

static int write_condition(struct store *s, const struct report_options *o, FILE *out,
                           int64_t campaign_id, const char *campaign, int64_t condition_id,
                           double sink, double lift, int *references_found, char *err,
                           size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st = NULL;
    char title[512], reference[256] = "";
    struct display v = display_in("m/s", o->units); /* the sink speed as the report prints */
    snprintf(title, sizeof title, "Campaign %s: V_s = %g %s, lift ratio N = %g", campaign,
             sink * v.scale, v.unit, lift);
    table_begin(out, o->format, o->units, title);

    if (sqlite3_prepare_v2(db, sql_rows, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading table34", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    sqlite3_bind_int64(st, 2, condition_id);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        struct row r = {.percent = 0};
        const char *source = (const char *)sqlite3_column_text(st, 0);
        const char *kind = (const char *)sqlite3_column_text(st, 1);
        const char *label = (const char *)sqlite3_column_text(st, 2);
        if (sqlite3_column_int(st, 9) >
            1) /* its source has several gears here: each row names its own */
            snprintf(r.label, sizeof r.label, "%s, %s", label,
                     (const char *)sqlite3_column_text(st, 8));
        else
            snprintf(r.label, sizeof r.label, "%s", label);
        for (int c = 0; c < NCOL; c++)
            r.v[c] = column_or_nan(st, 3 + c) * display_in(columns[c].si, o->units).scale;
        if (row_bands(s, o, campaign_id, condition_id, source, &r, err, errlen)) {
            sqlite3_finalize(st);
            return -1;
        }
        table_row(out, o->format, campaign, sink * v.scale, lift, &r);
        int is_ref = o->reference ? strcmp(source, o->reference) == 0
                                  : !reference[0] && (strcmp(kind, "measured") == 0 ||
                                                      strcmp(kind, "bench") == 0);
        if (is_ref) snprintf(reference, sizeof reference, "%s", source);
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) return fail(s, "reading table34", err, errlen);

    if (reference[0]) {
        (*references_found)++;
        if (sqlite3_prepare_v2(db, sql_errors, -1, &st, NULL) != SQLITE_OK)
            return fail(s, "reading table34_error", err, errlen);
        sqlite3_bind_int64(st, 1, campaign_id);
        sqlite3_bind_int64(st, 2, condition_id);
        sqlite3_bind_text(st, 3, reference, -1, SQLITE_TRANSIENT);
        while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
            struct row r = {.percent = 1};
            const char *cand = (const char *)sqlite3_column_text(st, 0);
            const char *ref = (const char *)sqlite3_column_text(st, 1);
            /* the paper's error definition, as its error rows read; with the gears compared
             * where the candidate's or the reference's source has several */
            const char *gc = (const char *)sqlite3_column_text(st, 7),
                       *gr = (const char *)sqlite3_column_text(st, 8);
            int w = snprintf(r.label, sizeof r.label, "|%s - %s| / %s x 100%%", cand, ref, ref);
            if (sqlite3_column_int(st, 9) > 1 && w > 0 && (size_t)w < sizeof r.label)
                snprintf(r.label + w, sizeof r.label - (size_t)w,
                         strcmp(gc, gr) ? ", %s against %s" : ", %s", gc, gr);
            for (int c = 0; c < NCOL; c++)
                r.v[c] = 100.0 * column_or_nan(st, 2 + c);
            table_row(out, o->format, campaign, sink * v.scale, lift, &r);
        }
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE) return fail(s, "reading table34_error", err, errlen);
    }
    table_end(out, o->format);
    if (rig_note(s, o, out, campaign_id, condition_id, err, errlen) ||
        calibration_note(s, o, out, campaign_id, condition_id, err, errlen))
        return -1;
    if (o->format == REPORT_TEX) fputs("\\end{table}\n\n", out); /* its notes inside it */
    if (o->format != REPORT_HTML) return 0;
    struct plot_request rq = {.kind = PLOT_LOAD_STROKE,
                              .campaign_id = campaign_id,
                              .sink = sink,
                              .lift = lift,
                              .units = o->units};
    char caption[200];
    snprintf(caption, sizeof caption,
             "Load-stroke diagram at V_s = %g %s, N = %g: strut force against stroke, tire "
             "force against CG displacement, one curve per source (the paper's Figs. 9-12)",
             sink * v.scale, v.unit, lift);
    return html_figure(s, out, &rq, caption, err, errlen);
}

/* ---- the HTML campaign report --------------------------------------------------------- */

/* A figure, embedded whole: the plot's SVG as a data URI, so that the file needs nothing
 * beside it and the figures' own ids cannot clash. A plot with nothing to draw is left out. */
static int html_figure(struct store *s, FILE *out, const struct plot_request *rq,
                       const char *caption, char *err, size_t errlen)
{
    char *svg;
    size_t len;
    int rc = plot_svg(s, rq, &svg, &len, err, errlen);
    if (rc == PLOT_NOTHING) return 0; /* nothing to draw here: no figure */
    if (rc) return -1;
    char *b64 = malloc(BASE64_ENCODE_RAW_LENGTH(len) + 1);
    if (!b64) {
        free(svg);
        snprintf(err, errlen, "out of memory for a figure");
        return -1;
    }
    base64_encode_raw(b64, len, (const uint8_t *)svg);
    b64[BASE64_ENCODE_RAW_LENGTH(len)] = '\0';
    fputs("<figure><img src=\"data:image/svg+xml;base64,", out);
    fputs(b64, out);
    fputs("\" alt=\"", out);
    put_html(out, caption); /* an attribute: its quotes escaped too */
    fputs("\"><figcaption>", out);
    put_text(out, REPORT_HTML, caption);
    fputs("</figcaption></figure>\n", out);
    free(b64);
    free(svg);
    return 0;
}

static void html_cell(FILE *out, const char *tag, const char *text)
{
    fprintf(out, "<%s>", tag);
    put_text(out, REPORT_HTML, text ? text : "-");
    fprintf(out, "</%s>", tag);
}

/* Parameters as stored (canonical JSON), printed readable. */
static void html_parameters(FILE *out, const char *what, const char *name, const char *origin,
                            const char *hash, const char *json)
{
    fputs("<details><summary>", out);
    put_text(out, REPORT_HTML, what);
    fputs(" <b>", out);
    put_text(out, REPORT_HTML, name);
    fputs("</b> from ", out);
    put_text(out, REPORT_HTML, origin ? origin : "(no file)");
    fputs(", SHA-256 <code>", out);
    put_text(out, REPORT_HTML, hash);
    fputs("</code></summary><pre>", out);
    cJSON *j = cJSON_Parse(json);
    char *pretty = j ? cJSON_Print(j) : NULL;
    put_text(out, REPORT_HTML, pretty ? pretty : json);
    cJSON_free(pretty);
    cJSON_Delete(j);
    fputs("</pre></details>\n", out);
}

static const char sql_identity[] =
    "SELECT name, script, script_sha256, started_at, ended_at, status, "
    "message, droptest_version, host, parameters FROM campaign "
    "WHERE campaign_id = ?1";

/* the gears and rigs of the campaign's runs */
static const char *const sql_gears_rigs[2] = {
    "SELECT DISTINCT g.name, g.origin, g.content_hash, g.parameters FROM run r "
    "JOIN gear g USING (gear_id) WHERE r.campaign_id = ?1 ORDER BY g.gear_id",
    "SELECT DISTINCT g.name, g.origin, g.content_hash, g.parameters FROM run r "
    "JOIN rig g USING (rig_id) WHERE r.campaign_id = ?1 ORDER BY g.rig_id"};

/* The campaign's identity: what was run, by which version, when, on what gears and rigs. */
static int html_identity(struct store *s, FILE *out, int64_t campaign_id, const char *headline,
                         char *err, size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st;
    /* SELECT name, script, script_sha256, started_at, ended_at, status, message,
     *        droptest_version, host, parameters FROM campaign WHERE campaign_id = ?1 */
    if (sqlite3_prepare_v2(db, sql_identity, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the campaign", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    if (sqlite3_step(st) == SQLITE_ROW) {
        const char *name = (const char *)sqlite3_column_text(st, 0);
        fputs("<h1>Drop-test campaign ", out);
        put_text(out, REPORT_HTML, name);
        fputs("</h1>\n<table class=\"identity\"><tbody>\n", out);
        static const char *const labels[] = {
            NULL,     NULL,      "Script SHA-256",   "Started (UTC)", "Ended (UTC)",
            "Status", "Message", "droptest version", "Host",          "Parameters (--param)"};
        for (int i = 2; i < 10; i++) {
            const char *v = (const char *)sqlite3_column_text(st, i);
            if (!v && i == 6) continue;
            fputs("<tr>", out);
            html_cell(out, "th", labels[i]);
            html_cell(out, "td", v);
            fputs("</tr>\n", out);
        }
        fputs("</tbody></table>\n", out);
        if (headline[0]) put_note(out, REPORT_HTML, headline);
        const char *script = (const char *)sqlite3_column_text(st, 1);
        if (script) {
            fputs("<details><summary>The campaign script</summary><pre>", out);
            put_text(out, REPORT_HTML, script);
            fputs("</pre></details>\n", out);
        }
    }
    sqlite3_finalize(st);
    /* the gears and rigs of the campaign's runs */

    fputs("<h2>Gears and rigs</h2>\n", out);
    for (int k = 0; k < 2; k++) {
        if (sqlite3_prepare_v2(db, sql_gears_rigs[k], -1, &st, NULL) != SQLITE_OK)
            return fail(s, "reading the gears and rigs", err, errlen);
        sqlite3_bind_int64(st, 1, campaign_id);
        int rc;
        while ((rc = sqlite3_step(st)) == SQLITE_ROW)
            html_parameters(out, k ? "Rig" : "Gear", (const char *)sqlite3_column_text(st, 0),
                            (const char *)sqlite3_column_text(st, 1),
                            (const char *)sqlite3_column_text(st, 2),
                            (const char *)sqlite3_column_text(st, 3));
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE) return fail(s, "reading the gears and rigs", err, errlen);
    }
    return 0;
}

/* The campaign's calibrations (docs/calibration.md), each with its parameters as the run printed
 * them: start, calibrated, one posterior sd, bounds, prior and whether the data identified
 * it, under its misfit and condition number, so that the report shows what the bands below
 * rest on (issue 18: "stored, queryable, and shown in the report"). Nothing without one. */
static const char sql_html_calibrations[] =
    "SELECT k.calibration_id, k.name, k.model, k.status, k.evaluations, k.final_objective, "
    "k.misfit, k.condition_number, k.unidentified, k.noise, "
    "(SELECT count(*) FROM calibration_parameter p WHERE p.calibration_id = k.calibration_id) "
    "FROM calibration k WHERE k.campaign_id = ?1 ORDER BY k.calibration_id";
static const char sql_html_calibration_parameters[] =
    "SELECT path, start, final, sd, lower, upper, prior_mean, prior_sd, unidentified "
    "FROM calibration_parameter WHERE calibration_id = ?1 ORDER BY position";

static void html_number_cell(FILE *out, sqlite3_stmt *st, int col, const char *none)
{
    char text[64];
    if (sqlite3_column_type(st, col) == SQLITE_NULL)
        snprintf(text, sizeof text, "%s", none);
    else
        snprintf(text, sizeof text, "%.6g", sqlite3_column_double(st, col));
    html_cell(out, "td", text);
}

static int html_calibrations(struct store *s, FILE *out, int64_t campaign_id, char *err,
                             size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st, *pt;
    if (sqlite3_prepare_v2(db, sql_html_calibrations, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the calibrations", err, errlen);
    if (sqlite3_prepare_v2(db, sql_html_calibration_parameters, -1, &pt, NULL) != SQLITE_OK) {
        sqlite3_finalize(st);
        return fail(s, "reading the calibrations", err, errlen);
    }
    sqlite3_bind_int64(st, 1, campaign_id);
    int rc, n = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (n++ == 0) fputs("<h2>Calibrations</h2>\n", out);
        char text[1024], misfit[32] = "-", cond[32] = "-";
        if (sqlite3_column_type(st, 6) != SQLITE_NULL)
            snprintf(misfit, sizeof misfit, "%.3g", sqlite3_column_double(st, 6));
        if (sqlite3_column_type(st, 7) != SQLITE_NULL)
            snprintf(cond, sizeof cond, "%.3g", sqlite3_column_double(st, 7));
        else if (sqlite3_column_type(st, 6) != SQLITE_NULL)
            snprintf(cond, sizeof cond, "inf");
        double noise =
            sqlite3_column_type(st, 9) == SQLITE_NULL || !(sqlite3_column_double(st, 9) > 0)
                ? 0.01
                : sqlite3_column_double(st, 9);
        snprintf(text, sizeof text,
                 "Calibration %s (%s model): %s in %d evaluations, objective %.4g; misfit %s "
                 "(reduced chi-square, figures' noise %g: near 1 when the model family fits the "
                 "drop test, above %g it cannot), condition number of J^T W J %s; %d of %d "
                 "parameters unidentified%s%s. The parameters in their SI units; +- is one "
                 "posterior standard deviation, the tables' bands two",
                 (const char *)sqlite3_column_text(st, 1), (const char *)sqlite3_column_text(st, 2),
                 (const char *)sqlite3_column_text(st, 3), sqlite3_column_int(st, 4),
                 sqlite3_column_double(st, 5), misfit, noise, CALIBRATE_MISFIT_UNTRUSTED, cond,
                 sqlite3_column_int(st, 8), sqlite3_column_int(st, 10),
                 sqlite3_column_int(st, 8) > 0
                     ? " (their values are their priors', not the drop test's)"
                     : "",
                 sqlite3_column_type(st, 6) != SQLITE_NULL &&
                         sqlite3_column_double(st, 6) > CALIBRATE_MISFIT_UNTRUSTED
                     ? ". WARNING: the misfit is above 3: the model family cannot fit the drop "
                       "test within its noise, and its predictions are not to be trusted"
                     : "");
        put_note(out, REPORT_HTML, text);
        fputs("<table class=\"calibration\"><thead><tr><th>Parameter</th><th>Start</th>"
              "<th>Calibrated</th><th>+- sd</th><th>Lower</th><th>Upper</th><th>Prior mean</th>"
              "<th>Prior sd</th><th>Identified</th></tr></thead><tbody>\n",
              out);
        sqlite3_bind_int64(pt, 1, sqlite3_column_int64(st, 0));
        int prc;
        while ((prc = sqlite3_step(pt)) == SQLITE_ROW) {
            int flagged = sqlite3_column_type(pt, 8) != SQLITE_NULL && sqlite3_column_int(pt, 8);
            fputs(flagged ? "<tr class=\"fail\">" : "<tr>", out);
            html_cell(out, "td", (const char *)sqlite3_column_text(pt, 0));
            for (int c = 1; c < 8; c++)
                html_number_cell(out, pt, c, c == 3 ? "free" : "-");
            html_cell(out, "td",
                      sqlite3_column_type(pt, 8) == SQLITE_NULL ? "-"
                      : flagged                                 ? "UNIDENTIFIED"
                                                                : "yes");
            fputs("</tr>\n", out);
        }
        sqlite3_reset(pt);
        fputs("</tbody></table>\n", out);
        if (prc != SQLITE_DONE) {
            rc = prc;
            break;
        }
    }
    sqlite3_finalize(pt);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW)
        return fail(s, "reading the calibrations", err, errlen);
    return 0;
}

#define REPORT_TABLES_ALL 8   /* a sweep of at most this many conditions keeps every table */
#define VERDICTS_LISTED   200 /* verdicts listed, failures first; the rest are counted */

static const char sql_bench_steps[] =
    "SELECT position, name, attempt, status, value, limit_value, unit, "
    "run_id, message FROM bench_step WHERE test_id = ?1 ORDER BY position";

/* The steps of one drop test, in order, as a table. */
static int html_bench_steps(struct store *s, FILE *out, int64_t test_id, char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_bench_steps, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading a drop test's steps", err, errlen);
    sqlite3_bind_int64(st, 1, test_id);
    fputs("<table class=\"verdicts\"><thead><tr><th>#</th><th>Step</th><th>Status</th>"
          "<th>Checked</th><th>Limit</th><th>Run</th><th>What happened</th></tr></thead>\n"
          "<tbody>\n",
          out);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *status = (const char *)sqlite3_column_text(st, 3);
        const char *unit = (const char *)sqlite3_column_text(st, 6);
        int pure = !unit || strcmp(unit, "1") == 0;
        char num[64], name[300]; /* a criterion (at most 255) and " (again)" */
        fprintf(out, "<tr class=\"%s\">",
                strcmp(status, "failed") == 0   ? "fail"
                : strcmp(status, "repeat") == 0 ? "error"
                                                : "pass");
        snprintf(num, sizeof num, "%d", sqlite3_column_int(st, 0));
        html_cell(out, "td", num);
        snprintf(name, sizeof name, "%s%s", (const char *)sqlite3_column_text(st, 1),
                 sqlite3_column_int(st, 2) > 1 ? " (again)" : "");
        html_cell(out, "td", name);
        html_cell(out, "td", status);
        for (int c = 4; c <= 5; c++) {
            if (sqlite3_column_type(st, c) == SQLITE_NULL) {
                html_cell(out, "td", NULL);
                continue;
            }
            double v = sqlite3_column_double(st, c);
            struct display d = display_unit(unit ? unit : "");
            if (pure)
                snprintf(num, sizeof num, "%.2f %%", 100.0 * v);
            else if (*d.unit)
                snprintf(num, sizeof num, "%.*f %s", d.decimals, v * d.scale, d.unit);
            else
                snprintf(num, sizeof num, "%.6g %s", v, unit);
            html_cell(out, "td", num);
        }
        if (sqlite3_column_type(st, 7) == SQLITE_NULL)
            html_cell(out, "td", NULL);
        else {
            snprintf(num, sizeof num, "%lld", (long long)sqlite3_column_int64(st, 7));
            html_cell(out, "td", num);
        }
        html_cell(out, "td", (const char *)sqlite3_column_text(st, 8));
        fputs("</tr>\n", out);
    }
    sqlite3_finalize(st);
    fputs("</tbody></table>\n", out);
    return rc == SQLITE_DONE ? 0 : fail(s, "reading a drop test's steps", err, errlen);
}

static const char sql_bench_tests[] =
    "SELECT t.test_id, b.name, b.driver, c.sink_speed, c.lift_ratio, "
    "t.label, t.status, t.message, (SELECT count(*) FROM bench_step s "
    "WHERE s.test_id = t.test_id AND s.name = 'drop') "
    "FROM bench_test t JOIN bench b USING (bench_id) "
    "JOIN condition c USING (condition_id) WHERE t.campaign_id = ?1 "
    "ORDER BY t.status = 'passed', t.test_id";

/* The campaign's drop tests on a bench: one line each, failures first, and every step. */
static int html_bench_tests(struct store *s, FILE *out, int64_t campaign_id, char *err,
                            size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_bench_tests, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the drop tests", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    int rows = 0, rc = 0, step = SQLITE_DONE;
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        if (rows++ == 0) fputs("<h2>Drop tests on a bench (Fig. 6)</h2>\n", out);
        const char *status = (const char *)sqlite3_column_text(st, 6);
        const char *label = (const char *)sqlite3_column_text(st, 5);
        char title[1024], said[16]; /* a label (255), the bench (127), its driver */
        snprintf(said, sizeof said, "%s", status);
        for (char *p = said; *p && strcmp(status, "passed") != 0; p++)
            *p = (char)(*p - 'a' + 'A'); /* a test that did not pass, in capitals */
        snprintf(title, sizeof title,
                 "Test %lld%s%s: %s (%s), %g m/s, lift ratio %g: %s, %d drop%s",
                 (long long)sqlite3_column_int64(st, 0), label ? " " : "", label ? label : "",
                 (const char *)sqlite3_column_text(st, 1), (const char *)sqlite3_column_text(st, 2),
                 sqlite3_column_double(st, 3), sqlite3_column_double(st, 4), said,
                 sqlite3_column_int(st, 8), sqlite3_column_int(st, 8) == 1 ? "" : "s");
        fprintf(out, "<details%s><summary>", strcmp(status, "passed") == 0 ? "" : " open");
        put_text(out, REPORT_HTML, title);
        fputs("</summary>\n", out);
        if (sqlite3_column_type(st, 7) != SQLITE_NULL) {
            fputs("<p class=\"note\">", out);
            put_text(out, REPORT_HTML, (const char *)sqlite3_column_text(st, 7));
            fputs("</p>\n", out);
        }
        rc = html_bench_steps(s, out, sqlite3_column_int64(st, 0), err, errlen);
        fputs("</details>\n", out);
    }
    sqlite3_finalize(st);
    if (rc == 0 && step != SQLITE_DONE) return fail(s, "reading the drop tests", err, errlen);
    return rc;
}

/* ---- the summary of a sweep ------------------------------------------------------------- */

#define NVAR      PLOT_NVARS
#define NUMERIC   PLOT_NUMERIC_VARS
#define MAX_SHOWN 24

/* A row per condition, gear, rig and source: the latest successful run, its verdicts. */
static const char sql_summary[] =
    "SELECT r.run_id, r.condition_id, c.sink_speed, c.lift_ratio, c.attitude, "
    "c.horizontal_speed, c.drop_mass, g.name, ig.name, s.label, "
    "(SELECT count(*) FROM verdict v WHERE v.run_id = r.run_id), "
    "(SELECT sum(v.passed) FROM verdict v WHERE v.run_id = r.run_id) "
    "FROM run r JOIN condition c USING (condition_id) JOIN gear g USING (gear_id) "
    "JOIN source s USING (source_id) LEFT JOIN rig ig ON ig.rig_id = r.rig_id "
    "WHERE r.campaign_id = ?1 AND r.status = 'ok' "
    "AND r.run_id = (SELECT max(r2.run_id) FROM run r2 WHERE r2.campaign_id = r.campaign_id "
    "AND r2.condition_id = r.condition_id AND r2.source_id = r.source_id AND r2.status = 'ok' "
    "AND r2.gear_id = r.gear_id AND r2.rig_id IS r.rig_id) "
    "ORDER BY c.sink_speed, c.lift_ratio, c.attitude, c.horizontal_speed, c.drop_mass, "
    "r.gear_id, r.rig_id, r.source_id";
/* A run's built-in metrics, its row of run_metric: column m + 1 is metric_info[m] (schema 14;
 * tests/test_store.c holds the columns to metric_info's order). */
static const char sql_metric_value[] = "SELECT * FROM run_metric WHERE run_id = ?1";
/* A campaign's runs that succeeded and that failed. */
static const char sql_run_counts[] =
    "SELECT count(*) FILTER (WHERE status = 'ok'), count(*) FILTER (WHERE status = 'failed') "
    "FROM run WHERE campaign_id = ?1";
/* Its failed runs, the first ?2 (-1: all), with their conditions (plot_vars' order) and
 * their stored reasons. */
static const char sql_failed[] =
    "SELECT r.run_id, r.condition_id, c.sink_speed, c.lift_ratio, c.attitude, "
    "c.horizontal_speed, c.drop_mass, g.name, ig.name, s.label, r.message "
    "FROM run r JOIN condition c USING (condition_id) JOIN gear g USING (gear_id) "
    "JOIN source s USING (source_id) LEFT JOIN rig ig ON ig.rig_id = r.rig_id "
    "WHERE r.campaign_id = ?1 AND r.status = 'failed' ORDER BY r.run_id LIMIT ?2";
#define FAILED_LISTED 200
/* The metrics of the campaign's criteria, in the order declared. */
static const char sql_criterion_metrics[] =
    "SELECT quantity FROM criterion WHERE campaign_id = ?1 GROUP BY quantity "
    "ORDER BY min(criterion_id)";

struct summary {
    int swept[NVAR]; /* the variables that take more than one value, in sweep_vars' order */
    int nswept;
    int metric[MAX_SHOWN]; /* metric_info indices */
    int nmetric;
    int contour;           /* the metric (its index in metric[]) a contour shows */
    long rows, conditions; /* rows, and the conditions among them */
    int64_t last_condition;
    /* the verdict matrix over the first two numeric swept variables */
    int a, b; /* their sweep_vars indices, or -1 */
    double *av, *bv;
    signed char *state; /* per row: 1 passed, 0 failed, -1 no verdict */
    long cap;
};

static int summary_add_metric(struct summary *u, int m)
{
    for (int i = 0; i < u->nmetric; i++)
        if (u->metric[i] == m) return 0;
    if (u->nmetric == MAX_SHOWN) return -1;
    u->metric[u->nmetric++] = m;
    return 0;
}

/* The metrics shown: --metrics, or Tables 3-4's five and those the criteria check. */
static int summary_metrics(struct store *s, const struct report_options *o, int64_t campaign_id,
                           struct summary *u, char *err, size_t errlen)
{
    if (o->metrics) {
        const char *p = o->metrics;
        while (*p) {
            size_t n = strcspn(p, ",");
            char name[64];
            snprintf(name, sizeof name, "%.*s", (int)(n < 63 ? n : 63), p);
            int m = metrics_find(name);
            if (m < 0) {
                snprintf(err, errlen, "--metrics: unknown metric '%s' (docs/metrics.md lists them)",
                         name);
                return -1;
            }
            if (summary_add_metric(u, m)) {
                snprintf(err, errlen, "--metrics: at most %d metrics", MAX_SHOWN);
                return -1;
            }
            p += n + (p[n] == ',');
        }
        return 0;
    }
    static const char *const table34[] = {"max_cg_displacement", "max_stroke", "max_tire_force",
                                          "system_energy", "strut_energy"};
    for (int i = 0; i < 5; i++)
        summary_add_metric(u, metrics_find(table34[i]));
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_criterion_metrics, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the criteria", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    int rc, criteria = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        int m = metrics_find((const char *)sqlite3_column_text(st, 0));
        if (m < 0) continue; /* a condition's quantity or an error: not here */
        summary_add_metric(u, m);
        for (int i = 0; i < u->nmetric && !criteria; i++)
            if (u->metric[i] == m) u->contour = i;
        criteria = 1;
    }
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : fail(s, "reading the criteria", err, errlen);
}

/* Which variables the campaign sweeps. Returns 0 with u->nswept (0: not a sweep), or -1. */
static int summary_swept(struct store *s, int64_t campaign_id, struct summary *u, char *err,
                         size_t errlen)
{
    long long counts[PLOT_NVARS], runs;
    if (plot_swept(s, campaign_id, counts, &runs, err, errlen)) return -1;
    u->nswept = 0;
    u->a = u->b = -1;
    int varied = 0; /* the sources alone are Tables 3-4's rows, not a sweep */
    for (int i = 0; i < NVAR - 1; i++)
        varied |= counts[i] > 1;
    for (int i = 0; varied && i < NVAR; i++)
        if (counts[i] > 1) {
            u->swept[u->nswept++] = i;
            if (i < NUMERIC && u->a < 0)
                u->a = i;
            else if (i < NUMERIC && u->b < 0)
                u->b = i;
        }
    return 0;
}

static void var_header(char *out, size_t n, int v, enum units_system sys)
{
    const struct plot_var *x = &plot_vars[v];
    if (!x->unit || strcmp(x->unit, "1") == 0)
        snprintf(out, n, "%s", x->label);
    else
        snprintf(out, n, "%s / %s", x->label, display_in(x->unit, sys).unit);
}

static void var_value(char *out, size_t n, int v, double value, enum units_system sys)
{
    snprintf(out, n, "%.10g", value * display_in(plot_vars[v].unit, sys).scale);
}

/* A header cell in TeX: its words joined by underscores and its unit after " / " on lines
 * of their own (a tabular inside the cell), so that a long metric name takes a narrow column. */
static void tex_stacked(FILE *f, const char *head)
{
    const char *unit = strstr(head, " / ");
    size_t end = unit ? (size_t)(unit - head) : strlen(head);
    char part[256];
    fputs("\\begin{tabular}[b]{@{}c@{}}", f);
    for (size_t i = 0; i < end;) {
        size_t n = strcspn(head + i, "_");
        if (i + n > end) n = end - i;
        snprintf(part, sizeof part, "%.*s", (int)n, head + i);
        put_tex(f, part);
        i += n;
        if (i < end) { /* an underscore: kept, and the line broken after it */
            fputs("\\_\\\\", f);
            i++;
        }
    }
    if (unit) {
        fputs("\\\\", f);
        put_tex(f, unit + 3);
    }
    fputs("\\end{tabular}", f);
}

/* A table of text cells in each format: its header, a row, its end. */
/* tex_cols: the TeX columns (NULL: the first l, the others r) */
static void grid_begin(FILE *f, enum report_format fmt, const char *title, const char *const *head,
                       int n, const char *tex_cols)
{
    switch (fmt) {
    case REPORT_MD:
        fputs("### ", f);
        put_text(f, fmt, title);
        fputs("\n\n|", f);
        for (int c = 0; c < n; c++) {
            fputc(' ', f);
            put_text(f, fmt, head[c]);
            fputs(" |", f);
        }
        fputs("\n|", f);
        for (int c = 0; c < n; c++)
            fputs(" ---: |", f);
        fputc('\n', f);
        break;
    case REPORT_CSV:
        for (int c = 0; c < n; c++) {
            if (c) fputc(',', f);
            put_text(f, fmt, head[c]);
        }
        fputc('\n', f);
        break;
    case REPORT_TEX:
        /* small type, each header stacked at its underscores with its unit below, and a
         * table of more than six columns on landscape pages (lscape), so that it fits */
        fprintf(f, "\\begingroup\\footnotesize\\setlength{\\tabcolsep}{3pt}\n%s\\begin{longtable}{",
                n > 6 ? "\\begin{landscape}\n" : "");
        for (int c = 0; !tex_cols && c < n; c++)
            fputc(c ? 'r' : 'l', f);
        if (tex_cols) fputs(tex_cols, f);
        fputs("}\n\\caption{", f);
        put_text(f, fmt, title);
        fputs("}\\\\\n\\hline\n", f);
        for (int c = 0; c < n; c++) {
            if (c) fputs(" & ", f);
            tex_stacked(f, head[c]);
        }
        fputs(" \\\\\n\\hline\n\\endhead\n", f);
        break;
    case REPORT_HTML:
        fputs("<table class=\"summary\">\n<caption>", f);
        put_text(f, fmt, title);
        fputs("</caption>\n<thead><tr>", f);
        for (int c = 0; c < n; c++) { /* a metric's name may wrap after its underscores */
            fputs("<th>", f);
            put_html_wrap(f, head[c], 1);
        }
        fputs("</thead>\n<tbody>\n", f);
        break;
    }
}

/* One row; a number cell (num[c]) is printed bare in CSV, every other cell as text. In HTML the
 * end tags a row and a cell may leave out are left out: a 100 000-row summary stays small. */
static void grid_row(FILE *f, enum report_format fmt, const char *const *cell, const int *num,
                     int n)
{
    for (int c = 0; c < n; c++) {
        switch (fmt) {
        case REPORT_MD:
            fputs(c ? " " : "| ", f);
            put_text(f, fmt, cell[c]);
            fputs(" |", f);
            break;
        case REPORT_CSV:
            if (c) fputc(',', f);
            if (num[c])
                fputs(strcmp(cell[c], "-") == 0 ? "" : cell[c], f);
            else
                put_text(f, fmt, cell[c]);
            break;
        case REPORT_TEX:
            if (c) fputs(" & ", f);
            put_tex_in(f, cell[c], 1);
            break;
        case REPORT_HTML:
            fputs(c ? "<td>" : "<tr><td>", f);
            put_text(f, fmt, cell[c]);
            break;
        }
    }
    fputs(fmt == REPORT_TEX ? " \\\\\n" : "\n", f);
}

static void grid_end(FILE *f, enum report_format fmt, int wide)
{
    if (fmt == REPORT_MD || fmt == REPORT_CSV) fputc('\n', f);
    if (fmt == REPORT_TEX)
        fprintf(f, "\\hline\n\\end{longtable}\n%s\\endgroup\n\n", wide ? "\\end{landscape}\n" : "");
    if (fmt == REPORT_HTML) fputs("</tbody>\n</table>\n", f);
}

/* report_quantity in the unit system sys (the report's --units) */
static int quantity_in(char *out, size_t n, double value, const char *si_unit, int sign,
                       enum units_system sys)
{
    if (isnan(value)) return snprintf(out, n, "-");
    struct display d = display_in(si_unit, sys);
    const char *unit = *d.unit ? d.unit : strcmp(si_unit, "1") == 0 ? "" : si_unit;
    /* a known unit with its decimals; another (a user metric's) with six figures */
    if (*d.unit)
        return snprintf(out, n, sign ? "%+.*f%s%s" : "%.*f%s%s", d.decimals, value * d.scale,
                        *unit ? " " : "", unit);
    return snprintf(out, n, sign ? "%+.6g%s%s" : "%.6g%s%s", value, *unit ? " " : "", unit);
}

int report_quantity(char *out, size_t n, double value, const char *si_unit, int sign)
{
    return quantity_in(out, n, value, si_unit, sign, UNITS_SI);
}

/* The verdicts' columns, and how many verdicts each format lists (failures first; the rest are
 * counted): a TeX page holds fewer rows than a screen scrolls. */
enum { VERDICT_COLS = 10 };
static const char *const verdict_head[VERDICT_COLS] = {"Verdict",
                                                       "Criterion",
                                                       "Limit",
                                                       "Value",
                                                       "Margin",
                                                       "Run: id, model, gear",
                                                       "Sink speed / m/s",
                                                       "Lift ratio",
                                                       "Drop mass / kg",
                                                       "Attitude / deg"};

struct verdict_walk {
    FILE *out;
    enum report_format fmt;
    int rows, failed, listed;
    enum units_system units; /* the report's --units: the limit, value, margin, speed, mass */
};

static int verdict_row(void *user, const struct store_verdict_row *v)
{
    struct verdict_walk *w = user;
    w->failed += !v->passed;
    if (w->rows++ >= w->listed) return 0; /* past the listed: counted */
    struct display vs = display_in("m/s", w->units), vm = display_in("kg", w->units);
    char hsink[40], hmass[40];
    snprintf(hsink, sizeof hsink, "Sink speed / %s", vs.unit);
    snprintf(hmass, sizeof hmass, "Drop mass / %s", vm.unit);
    const char *head[VERDICT_COLS];
    for (int c = 0; c < VERDICT_COLS; c++)
        head[c] = c == 6 ? hsink : c == 8 ? hmass : verdict_head[c];
    if (w->rows == 1) {
        if (w->fmt == REPORT_HTML) {
            fputs("<table class=\"verdicts\"><thead><tr>", w->out);
            for (int c = 0; c < VERDICT_COLS; c++)
                html_cell(w->out, "th", head[c]);
            fputs("</tr></thead>\n<tbody>\n", w->out);
        } else {
            /* in TeX the names wrap in paragraph columns, so that the table fits a
             * landscape page */
            grid_begin(w->out, w->fmt, "Criteria and verdicts", head, VERDICT_COLS,
                       "lp{2.4cm}p{2.4cm}rrp{2.8cm}rrrr");
        }
    }
    char limit[400], value[64], margin[64], run[700], sink[32], lift[32], mass[32], att[32];
    char lim[64];
    quantity_in(lim, sizeof lim, v->limit, v->unit, 0, w->units);
    /* a criterion's quantity is at most 127 characters (init.lua), a gear name 255 */
    snprintf(limit, sizeof limit, "%.127s %s %s", v->quantity, v->op, lim);
    if (isnan(v->value))
        snprintf(value, sizeof value, "missing");
    else
        quantity_in(value, sizeof value, v->value, v->unit, 0, w->units);
    quantity_in(margin, sizeof margin, v->margin, v->unit, 1, w->units);
    snprintf(run, sizeof run, "%lld: %.63s, %.255s%s%.255s%s%.63s", (long long)v->run_id, v->source,
             v->gear, v->label ? ", " : "", v->label ? v->label : "", v->tag ? ", tag " : "",
             v->tag ? v->tag : "");
    snprintf(sink, sizeof sink, "%.3f", v->sink_speed * vs.scale);
    snprintf(lift, sizeof lift, "%.3f", v->lift_ratio);
    snprintf(mass, sizeof mass, "%.1f", v->drop_mass * vm.scale);
    snprintf(att, sizeof att, "%.2f", v->attitude * 57.29577951308232); /* rad to degrees */
    const char *cells[VERDICT_COLS] = {v->passed ? "passed" : "FAILED",
                                       v->criterion,
                                       limit,
                                       value,
                                       margin,
                                       run,
                                       sink,
                                       lift,
                                       mass,
                                       att};
    if (w->fmt != REPORT_HTML) {
        static const int num[VERDICT_COLS] = {0};
        grid_row(w->out, w->fmt, cells, num, VERDICT_COLS);
        return 0;
    }
    fprintf(w->out, "<tr class=\"%s\">", v->passed ? "pass" : "fail");
    for (int c = 0; c < VERDICT_COLS; c++)
        html_cell(w->out, "td", cells[c]);
    fputs("</tr>\n", w->out);
    return 0;
}

/* The criteria and their verdicts, failures first, each with its limit, value, margin and the
 * run it judged with its condition (verdict_overview's rows); CSV has none (one table a file). */
static int verdicts_section(struct store *s, const struct report_options *o, FILE *out,
                            int64_t campaign_id, char *err, size_t errlen)
{
    if (o->format == REPORT_CSV) return 0;
    struct verdict_walk w = {out, o->format, 0, 0, o->format == REPORT_TEX ? 40 : 200, o->units};
    if (o->format == REPORT_HTML) fputs("<h2>Criteria and verdicts</h2>\n", out);
    if (store_each_verdict(s, campaign_id, verdict_row, &w, err, errlen)) return -1;
    char text[1900], more[1500] = "", db[1100];
    if (w.rows > w.listed) {
        report_shell_quoted(db, sizeof db, store_path(s)); /* the store this report read */
        snprintf(more, sizeof more,
                 " (the first %d listed, failures first, the worst first; all of them: droptest "
                 "sql --db %s \"SELECT * FROM verdict_overview WHERE campaign_id = %lld\")",
                 w.listed, db, (long long)campaign_id);
    }
    snprintf(text, sizeof text,
             "%d of %d verdicts failed%s. Margin: how far the value lies inside the limit, in "
             "the limit's unit (limit - value for < and <=, value - limit for > and >=); "
             "negative: failed by that much",
             w.failed, w.rows, more);
    if (w.rows) {
        if (o->format == REPORT_HTML)
            fputs("</tbody></table>\n", out);
        else
            grid_end(out, o->format, VERDICT_COLS > 6);
        put_note(out, o->format, text);
    } else if (o->format == REPORT_HTML) {
        fputs("<p>The campaign declares no criteria.</p>\n", out);
    }
    return 0;
}

/* The verdict of a row: "pass", "FAIL (k of n)", or "-" with no criterion checked. */
static signed char verdict_of(sqlite3_stmt *st, char *out, size_t n)
{
    int checked = sqlite3_column_int(st, 10), passed = sqlite3_column_int(st, 11);
    if (checked == 0) {
        snprintf(out, n, "-");
        return -1;
    }
    if (passed == checked) {
        snprintf(out, n, "pass");
        return 1;
    }
    snprintf(out, n, "FAIL (%d of %d)", checked - passed, checked);
    return 0;
}

/* The summary table: a row per condition (and gear, rig, source where they vary), the swept
 * variables, the metrics in the units a report prints, the verdict. Keeps each row's two
 * matrix variables and verdict in u for the matrix. */
static int summary_table(struct store *s, const struct report_options *o, FILE *out,
                         int64_t campaign_id, const char *campaign, struct summary *u, char *err,
                         size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st = NULL, *mv = NULL;
    enum { MAXC = 2 + NVAR + MAX_SHOWN + 1 };
    char head[MAXC][160], text[MAXC][300];
    const char *hp[MAXC], *tp[MAXC];
    int num[MAXC], n = 0;
    if (o->format == REPORT_CSV) {
        snprintf(head[n], sizeof head[n], "campaign");
        num[n++] = 0;
    }
    snprintf(head[n], sizeof head[n], "Condition");
    num[n++] = 1;
    for (int i = 0; i < u->nswept; i++) {
        var_header(head[n], sizeof head[n], u->swept[i], o->units);
        num[n++] = u->swept[i] < NUMERIC;
    }
    for (int i = 0; i < u->nmetric; i++) {
        const struct metric_info *m = &metric_info[u->metric[i]];
        struct display d = display_in(m->unit, o->units);
        if (*d.unit)
            snprintf(head[n], sizeof head[n], "%s / %s", m->key, d.unit);
        else if (strcmp(m->unit, "1") == 0)
            snprintf(head[n], sizeof head[n], "%s", m->key);
        else
            snprintf(head[n], sizeof head[n], "%s / %s", m->key, m->unit);
        num[n++] = 1;
    }
    snprintf(head[n], sizeof head[n], "Verdict");
    num[n++] = 0;
    for (int c = 0; c < n; c++) {
        hp[c] = head[c];
        tp[c] = text[c];
    }
    char title[400];
    snprintf(title, sizeof title, "Campaign %s: summary, a row per condition", campaign);
    if (sqlite3_prepare_v2(db, sql_summary, -1, &st, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(db, sql_metric_value, -1, &mv, NULL) != SQLITE_OK) {
        sqlite3_finalize(st);
        return fail(s, "reading the summary", err, errlen);
    }
    /* in TeX a text column (a gear's or rig's name: a variant's is long) wraps in a paragraph
     * column, so that the table keeps to the page's width */
    char cols[MAXC * 40] = "";
    for (int c = 0; c < n; c++)
        strcat(cols, c == 0                 ? "l"
                     : num[c] || c == n - 1 ? "r"
                                            : ">{\\raggedright\\arraybackslash}p{3cm}");
    grid_begin(out, o->format, title, hp, n, cols);
    sqlite3_bind_int64(st, 1, campaign_id);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        int k = 0;
        if (o->format == REPORT_CSV) snprintf(text[k++], sizeof text[0], "%s", campaign);
        int64_t condition = sqlite3_column_int64(st, 1);
        u->conditions += u->conditions == 0 || condition != u->last_condition;
        u->last_condition = condition;
        snprintf(text[k++], sizeof text[0], "%lld", (long long)condition);
        for (int i = 0; i < u->nswept; i++, k++) {
            int v = u->swept[i];
            if (v < NUMERIC)
                var_value(text[k], sizeof text[0], v, sqlite3_column_double(st, 2 + v), o->units);
            else {
                const char *t = (const char *)sqlite3_column_text(st, 2 + v);
                snprintf(text[k], sizeof text[0], "%s", t ? t : "-");
            }
        }
        sqlite3_bind_int64(mv, 1, sqlite3_column_int64(st, 0));
        int mrc = sqlite3_step(mv); /* the run's metrics, one row */
        for (int i = 0; i < u->nmetric; i++, k++) {
            const struct metric_info *m = &metric_info[u->metric[i]];
            if (mrc == SQLITE_ROW && sqlite3_column_type(mv, 1 + u->metric[i]) != SQLITE_NULL) {
                struct display d = display_in(m->unit, o->units);
                double x = sqlite3_column_double(mv, 1 + u->metric[i]) * d.scale;
                snprintf(text[k], sizeof text[0], "%.*f", *d.unit ? d.decimals : 4, x);
            } else
                snprintf(text[k], sizeof text[0], "-");
        }
        sqlite3_reset(mv);
        if (mrc != SQLITE_ROW && mrc != SQLITE_DONE) rc = mrc;
        if (rc != SQLITE_ROW) break;
        signed char state = verdict_of(st, text[k++], sizeof text[0]);
        grid_row(out, o->format, tp, num, k);
        if (u->rows == u->cap) {
            long cap = u->cap ? 2 * u->cap : 1024;
            double *av = realloc(u->av, (size_t)cap * sizeof *av);
            if (av) u->av = av;
            double *bv = realloc(u->bv, (size_t)cap * sizeof *bv);
            if (bv) u->bv = bv;
            signed char *sv = realloc(u->state, (size_t)cap);
            if (sv) u->state = sv;
            if (!av || !bv || !sv) {
                sqlite3_finalize(st);
                sqlite3_finalize(mv);
                snprintf(err, errlen, "out of memory for the summary");
                return -1;
            }
            u->cap = cap;
        }
        u->av[u->rows] = u->a >= 0 ? sqlite3_column_double(st, 2 + u->a) : 0;
        u->bv[u->rows] = u->b >= 0 ? sqlite3_column_double(st, 2 + u->b) : 0;
        u->state[u->rows++] = state;
    }
    sqlite3_finalize(st);
    sqlite3_finalize(mv);
    if (rc != SQLITE_DONE) return fail(s, "reading the summary", err, errlen);
    grid_end(out, o->format, n > 6);
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The distinct values of v[0..n), sorted, into a fresh array; *m of them. */
static double *distinct(const double *v, long n, long *m)
{
    double *d = malloc((size_t)(n ? n : 1) * sizeof *d);
    if (!d) return NULL;
    memcpy(d, v, (size_t)n * sizeof *d);
    qsort(d, (size_t)n, sizeof *d, cmp_double);
    *m = 0;
    for (long i = 0; i < n; i++)
        if (*m == 0 || d[*m - 1] != d[i]) d[(*m)++] = d[i];
    return d;
}

static long index_of(const double *d, long m, double x)
{
    const double *p = bsearch(&x, d, (size_t)m, sizeof *d, cmp_double);
    return p ? p - d : -1;
}

/* How many condition variables (not the gear, rig or source) the campaign sweeps. */
static int swept_conditions(const struct summary *u)
{
    int n = 0;
    for (int i = 0; i < u->nswept; i++)
        n += u->swept[i] < NUMERIC;
    return n;
}

/* The verdict matrix: a row per value of the first swept variable, a column per value of the
 * second; a cell passes when every verdict of its runs passed (over any other swept variable
 * too: the worst case), fails when one failed, and is missing without a verdict (no successful
 * run there, or no criterion checked). */
static int verdict_matrix(const struct report_options *o, FILE *out, const char *campaign,
                          const struct summary *u, char *err, size_t errlen)
{
    int any = 0;
    for (long i = 0; i < u->rows; i++)
        any |= u->state[i] >= 0;
    if (u->a < 0 || u->b < 0 || !any) return 0;
    long na, nb;
    double *av = distinct(u->av, u->rows, &na), *bv = distinct(u->bv, u->rows, &nb);
    signed char *cell = av && bv ? malloc((size_t)(na * nb)) : NULL;
    const char **tp = cell ? malloc((size_t)(nb + 1) * sizeof *tp) : NULL;
    char(*text)[32] = tp ? malloc((size_t)(nb + 1) * sizeof *text) : NULL;
    int *num = text ? calloc((size_t)(nb + 1), sizeof *num) : NULL;
    if (!num) {
        free(av), free(bv), free(cell), free(tp), free(text);
        snprintf(err, errlen, "out of memory for the verdict matrix");
        return -1;
    }
    memset(cell, -1, (size_t)(na * nb));
    for (long i = 0; i < u->rows; i++) {
        signed char *c = &cell[index_of(av, na, u->av[i]) * nb + index_of(bv, nb, u->bv[i])];
        if (u->state[i] == 0 || *c == 0)
            *c = 0;
        else if (u->state[i] == 1)
            *c = 1;
    }
    char corner[200], a[96], b[96], title[400];
    var_header(a, sizeof a, u->a, o->units);
    var_header(b, sizeof b, u->b, o->units);
    snprintf(corner, sizeof corner, "%s \\ %s", a, b);
    int numeric = swept_conditions(u); /* more than the two: a cell is their worst */
    snprintf(title, sizeof title, "Campaign %s: verdicts, %s against %s%s", campaign, a, b,
             numeric > 2 ? " (each cell the worst over the other swept variables)" : "");
    snprintf(text[0], sizeof text[0], "%s", "");
    tp[0] = corner;
    for (long j = 0; j < nb; j++) {
        var_value(text[j + 1], sizeof text[0], u->b, bv[j], o->units);
        tp[j + 1] = text[j + 1];
    }
    grid_begin(out, o->format, title, tp, (int)nb + 1, NULL);
    for (long i = 0; i < na; i++) {
        var_value(text[0], sizeof text[0], u->a, av[i], o->units);
        tp[0] = text[0];
        for (long j = 0; j < nb; j++) {
            signed char c = cell[i * nb + j];
            tp[j + 1] = c == 1 ? "pass" : c == 0 ? "FAIL" : "missing";
        }
        grid_row(out, o->format, tp, num, (int)nb + 1);
    }
    grid_end(out, o->format, (int)nb + 1 > 6);
    free(av), free(bv), free(cell), free(tp), free(text), free(num);
    return 0;
}

/* The sweep's figures: each metric against the first swept variable, a line per value of the
 * second, and where both vary, a contour over them of one metric (u->contour: the first a
 * criterion checks, or the first shown; a contour is some megabytes of SVG). */
static int summary_figures(struct store *s, FILE *out, int64_t campaign_id, const struct summary *u,
                           enum units_system units, char *err, size_t errlen)
{
    if (u->a < 0) return 0;
    int numeric = swept_conditions(u);
    if (numeric > 2) { /* plot.c draws none: a third variable would be joined into the lines */
        fprintf(out,
                "<h2>Sweeps</h2>\n<p>The campaign sweeps %d condition variables: a figure "
                "over two of them would join the others' values into its lines, so none is "
                "drawn. The summary table lists every condition; the verdict matrix takes, "
                "in each cell, the worst over the other variables.</p>\n",
                numeric);
        return 0;
    }
    fputs("<h2>Sweeps</h2>\n<div class=\"sweeps\">\n", out);
    for (int i = 0; i < u->nmetric; i++) {
        for (int k = 0; k < (u->b >= 0 && i == u->contour ? 2 : 1); k++) {
            struct plot_request rq = {.kind = k ? PLOT_CONTOUR : PLOT_SWEEP,
                                      .units = units,
                                      .campaign_id = campaign_id,
                                      .sink = NAN,
                                      .lift = NAN,
                                      .metric = metric_info[u->metric[i]].key,
                                      .x = plot_vars[u->a].name,
                                      .group = u->b >= 0 ? plot_vars[u->b].name : NULL};
            char caption[800];
            if (k)
                snprintf(caption, sizeof caption,
                         "Contour: %s over %s and %s (at most %d values of each, evenly chosen)",
                         metric_info[u->metric[i]].label, plot_vars[u->a].label,
                         plot_vars[u->b].label, PLOT_MAX_GRID);
            else if (u->b >= 0)
                snprintf(caption, sizeof caption,
                         "Sweep: %s against %s, one line per value of %s (at most %d, evenly "
                         "chosen)",
                         metric_info[u->metric[i]].label, plot_vars[u->a].label,
                         plot_vars[u->b].label, PLOT_MAX_LINES);
            else {
                char note[600]; /* plot_band_note's: its list of values is 255 at most */
                if (plot_band_note(s, campaign_id, metric_info[u->metric[i]].key,
                                   plot_vars[u->a].name, units, note, sizeof note, err, errlen))
                    return -1;
                snprintf(caption, sizeof caption, "Sweep: %s against %s, one line per source%s",
                         metric_info[u->metric[i]].label, plot_vars[u->a].label, note);
            }
            if (html_figure(s, out, &rq, caption, err, errlen)) return -1;
        }
    }
    fputs("</div>\n", out);
    return 0;
}

/* text in single quotes for a POSIX shell */
void report_shell_quoted(char *out, size_t n, const char *text)
{
    size_t k = 0;
    if (n < 3) return;
    out[k++] = '\'';
    for (; *text && k + 6 < n; text++) {
        if (*text == '\'') {
            memcpy(out + k, "'\\''", 4);
            k += 4;
        } else
            out[k++] = *text;
    }
    out[k++] = '\'';
    out[k] = '\0';
}

double report_sink_tolerance(double sink)
{
    return 1e-9 + REPORT_SINK_TOLERANCE * fabs(sink);
}

/* The campaign's failed runs (of failed, counted): a table of each run's id, model, gear,
 * condition and stored reason, at most FAILED_LISTED with the query for the rest (CSV all). */
static int failed_section(struct store *s, const struct report_options *o, FILE *out,
                          int64_t campaign_id, const char *campaign, long long failed, char *err,
                          size_t errlen)
{
    if (failed == 0) return 0;
    enum { NC = 4 + NUMERIC + 1 }; /* the TeX columns below follow NUMERIC (5) */
    char head[NC][160], text[NC][600], title[400];
    const char *hp[NC], *tp[NC];
    int num[NC], n = 0;
    snprintf(head[n], sizeof head[n], "Run"), num[n++] = 1;
    snprintf(head[n], sizeof head[n], "Model"), num[n++] = 0;
    snprintf(head[n], sizeof head[n], "Gear"), num[n++] = 0;
    for (int v = 0; v < NUMERIC; v++, n++) {
        var_header(head[n], sizeof head[n], v, o->units);
        num[n] = 1;
    }
    snprintf(head[n], sizeof head[n], "Reason"), num[n++] = 0;
    for (int c = 0; c < n; c++)
        hp[c] = head[c], tp[c] = text[c];
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_failed, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the failed runs", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    /* CSV, data, has them all; the others list FAILED_LISTED and count the rest */
    int listed = o->format == REPORT_CSV ? INT_MAX : FAILED_LISTED;
    sqlite3_bind_int64(st, 2, o->format == REPORT_CSV ? -1 : FAILED_LISTED + 1);
    snprintf(title, sizeof title, "Campaign %s: %lld failed run%s", campaign, failed,
             failed == 1 ? "" : "s");
    if (o->format == REPORT_HTML) fputs("<h2>Failed runs</h2>\n", out);
    /* run, model, gear, the NUMERIC condition variables, the reason (it wraps) */
    grid_begin(out, o->format, title, hp, n, "rllrrrrrp{5cm}");
    int rc, rows = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW && rows < listed) {
        int k = 0;
        const char *model = (const char *)sqlite3_column_text(st, 9),
                   *gear = (const char *)sqlite3_column_text(st, 7),
                   *why = (const char *)sqlite3_column_text(st, 10);
        snprintf(text[k++], sizeof text[0], "%lld", (long long)sqlite3_column_int64(st, 0));
        snprintf(text[k++], sizeof text[0], "%s", model ? model : "-");
        snprintf(text[k++], sizeof text[0], "%s", gear ? gear : "-");
        for (int v = 0; v < NUMERIC; v++)
            var_value(text[k++], sizeof text[0], v, sqlite3_column_double(st, 2 + v), o->units);
        snprintf(text[k++], sizeof text[0], "%s", why ? why : "-");
        grid_row(out, o->format, tp, num, n);
        rows++;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW)
        return fail(s, "reading the failed runs", err, errlen);
    grid_end(out, o->format, n > 6);
    if (failed > rows && o->format != REPORT_CSV) {
        char q[1400], db[1100];
        report_shell_quoted(db, sizeof db, store_path(s)); /* the store this report read */
        snprintf(q, sizeof q,
                 "%lld more failed runs not listed; all of them: droptest sql --db %s \"SELECT * "
                 "FROM run WHERE campaign_id = %lld AND status = 'failed'\"",
                 failed - rows, db, (long long)campaign_id);
        put_note(out, o->format, q);
    }
    return 0;
}

/* "no successful run at V m/s (within 0.5 %); the campaign's sink speeds: ..." into err. */
static int no_sink(struct store *s, int64_t campaign_id, const char *campaign, double sink,
                   char *err, size_t errlen)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_db(s), sql_sink_speeds, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the sink speeds", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    char list[1024] = "";
    size_t used = 0;
    int n = 0, rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (used + 40 >= sizeof list) { /* the rest counted, not listed */
            n++;
            continue;
        }
        used += (size_t)snprintf(list + used, sizeof list - used, "%s%.6g", n ? ", " : "",
                                 sqlite3_column_double(st, 0));
        n++;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) return fail(s, "reading the sink speeds", err, errlen);
    snprintf(err, errlen,
             "%s: campaign '%s' has no successful run at %g m/s (within %g %%); its sink "
             "speeds: %s m/s%s",
             store_path(s), campaign, sink, 100.0 * REPORT_SINK_TOLERANCE, n ? list : "none",
             used + 40 >= sizeof list ? ", ..." : "");
    return -1;
}

int report_write(struct store *s, const struct report_options *o, FILE *out, char *err,
                 size_t errlen)
{
    sqlite3 *db = store_db(s);
    sqlite3_stmt *st = NULL;
    int64_t campaign_id = 0;
    char campaign[256] = "";

    if (sqlite3_prepare_v2(db, o->campaign ? sql_campaign_named : sql_campaign_latest, -1, &st,
                           NULL) != SQLITE_OK)
        return fail(s, "finding the campaign", err, errlen);
    if (o->campaign) sqlite3_bind_text(st, 1, o->campaign, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        campaign_id = sqlite3_column_int64(st, 0);
        snprintf(campaign, sizeof campaign, "%s", (const char *)sqlite3_column_text(st, 1));
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW) {
        if (rc != SQLITE_DONE) return fail(s, "finding the campaign", err, errlen);
        if (o->campaign)
            snprintf(err, errlen, "%s: no campaign named '%s'", store_path(s), o->campaign);
        else
            snprintf(err, errlen, "%s: no campaign with runs to report", store_path(s));
        return -1;
    }
    long long ok = 0, failed = 0; /* its runs that succeeded, that failed */
    if (sqlite3_prepare_v2(db, sql_run_counts, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "counting the runs", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) ok = sqlite3_column_int64(st, 0), failed = sqlite3_column_int64(st, 1);
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW) return fail(s, "counting the runs", err, errlen);
    /* a campaign whose runs all failed: its report is the failed runs (exit 0, as any report
     * written; a condition asked for has no successful run: refused below) */
    int only_failed = ok == 0 && failed > 0 && !isfinite(o->sink) && o->nconditions == 0;

    /* the honest headline first (docs/cli.md, report): in HTML under the campaign's identity,
     * above the gears and the verdicts, as the other formats open with it */
    char headline[1024] = "";
    if (o->format != REPORT_CSV) {
        struct headline h;
        if (headline_find(s, campaign_id, &h, err, errlen)) return -1;
        if (h.found) headline_text(&h, 1, o->units, headline, sizeof headline);
    }
    if (sqlite3_prepare_v2(db, sql_conditions, -1, &st, NULL) != SQLITE_OK)
        return fail(s, "reading the conditions", err, errlen);
    sqlite3_bind_int64(st, 1, campaign_id);
    if (isfinite(o->sink)) {
        sqlite3_bind_double(st, 2, o->sink);
        sqlite3_bind_double(st, 3, report_sink_tolerance(o->sink));
        /* refused before anything is written: on standard output a refusal would leave half a
         * report (its verdicts and summary) behind it */
        rc = sqlite3_step(st);
        if (rc != SQLITE_ROW) {
            sqlite3_finalize(st);
            if (rc != SQLITE_DONE) return fail(s, "reading the conditions", err, errlen);
            return no_sink(s, campaign_id, campaign, o->sink, err, errlen);
        }
        sqlite3_reset(st);
    }

    if (o->format == REPORT_TEX) /* a fragment to \input: what it needs of the preamble */
        fputs("% droptest report: a fragment for a LaTeX document whose preamble has "
              "\\usepackage{longtable,tabularx,lscape}\n\n",
              out);
    if (o->format == REPORT_HTML) {
        fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\">"
              "<title>droptest report: ",
              out);
        put_text(out, REPORT_HTML, campaign);
        fputs(
            "</title>\n<style>body{font-family:sans-serif;max-width:72em;margin:1em auto;"
            "padding:0 1em}table{border-collapse:collapse;margin:1em 0}"
            "th,td{border:1px solid #888;padding:.2em .5em}td{text-align:right}"
            "table.identity td,table.verdicts td{text-align:left}tr.error{color:#555}"
            "tr.fail td{background:#fdd;font-weight:bold}tr.pass td:first-child{color:#060}"
            "figure{margin:1em 0}figure img{max-width:100%;height:auto;"
            "border:1px solid #ccc}figcaption{font-size:90%;color:#333}"
            "div.sweeps{display:grid;grid-template-columns:repeat(auto-fill,minmax(30em,1fr));"
            "gap:1em}pre{background:#f6f6f6;padding:.5em;overflow:auto;font-size:85%}"
            "p.note{font-size:90%}table.summary td{white-space:nowrap}"
            "table.verdicts td:nth-child(n+4):nth-child(-n+5){white-space:nowrap}"
            /* a name without a space (a criterion's, a gear's) wraps anywhere in its cell
             * rather than widen the table past the page: the verdicts' criterion and run, the
             * summary's gear and source, the Tables 3-4 rows' names, a gear's or rig's heading */
            "table.verdicts td:nth-child(2),table.verdicts td:nth-child(6),"
            "table.summary td:nth-child(2),table.summary td:nth-child(3),table.table34 "
            "td:first-child,summary{white-space:normal;overflow-wrap:anywhere}"
            /* the run judged: a gear variant's long name keeps the table's last column on the
             * page */
            "table.verdicts td:nth-child(6){min-width:18em}"
            /* printed (a browser's print, or --format pdf): A4, each condition on a page of
             * its own, no table, row or figure cut across pages, no tinted backgrounds, the
             * sweeps' figures two abreast, none higher than a page */
            "@page{size:A4;margin:14mm}"
            "@media print{body{max-width:none;margin:0;padding:0;font-size:10pt}"
            "h2{break-after:avoid}section.condition+section.condition{break-before:page}"
            "caption{break-after:avoid}"
            "table,tr,figure,pre,section.condition>p.note{break-inside:avoid}"
            "pre{background:none;border:1px solid #ccc;white-space:pre-wrap}"
            "tr.fail td{background:none;border-width:2px}"
            "div.sweeps{grid-template-columns:1fr 1fr;gap:4mm}section.condition{break-inside:avoid}"
            "figure img{max-height:23cm;width:100%;border:none}"
            /* a summary of many metrics: small type, its headers wrapped after their names'
             * underscores (<wbr>), so that its last column stays on the page */
            "table.summary{font-size:65%;width:100%}"
            "table.summary th{padding:.1em .2em}"
            "table.summary td{padding:.1em .2em}}"
            "</style></head>\n<body>\n",
            out);
        if (html_identity(s, out, campaign_id, headline, err, errlen) ||
            html_calibrations(s, out, campaign_id, err, errlen) ||
            verdicts_section(s, o, out, campaign_id, err, errlen) ||
            html_bench_tests(s, out, campaign_id, err, errlen)) {
            sqlite3_finalize(st); /* the conditions' statement, prepared above */
            return -1;
        }
    }
    if (o->format != REPORT_CSV && o->format != REPORT_HTML && headline[0])
        put_note(out, o->format, headline);
    struct summary u = {.nswept = 0};
    int chosen = isfinite(o->sink) || o->all_conditions || o->nconditions > 0;
    if (summary_swept(s, campaign_id, &u, err, errlen) ||
        (u.nswept && summary_metrics(s, o, campaign_id, &u, err, errlen))) {
        sqlite3_finalize(st);
        return -1;
    }
    if (o->format != REPORT_HTML && verdicts_section(s, o, out, campaign_id, err, errlen)) {
        sqlite3_finalize(st);
        return -1;
    }
    int summarise = u.nswept > 0 && !(o->format == REPORT_CSV && chosen);
    if (summarise) {
        if (o->format == REPORT_HTML) fputs("<h2>Summary</h2>\n", out);
        rc = summary_table(s, o, out, campaign_id, campaign, &u, err, errlen);
        if (rc == 0) rc = verdict_matrix(o, out, campaign, &u, err, errlen);
        if (rc == 0 && o->format == REPORT_HTML)
            rc = summary_figures(s, out, campaign_id, &u, o->units, err, errlen);
        free(u.av), free(u.bv), free(u.state);
        if (rc) {
            sqlite3_finalize(st);
            return -1;
        }
    }
    if (o->format == REPORT_HTML && !only_failed)
        fputs("<h2>Tables 3-4: computed against measured</h2>\n", out);
    if (o->format == REPORT_CSV && !summarise && !only_failed) {
        char h[128];
        fprintf(out, "campaign,sink speed / %s,lift ratio,condition",
                display_in("m/s", o->units).unit);
        for (int c = 0; c < NCOL; c++) {
            fputc(',', out);
            put_text(out, REPORT_CSV, column_header(c, o->units, h, sizeof h));
        }
        fputc('\n', out);
    }
    int conditions = 0, references = 0, left_out = 0;
    char found[256] = {0}; /* which of the conditions asked for the campaign has */
    if (o->nconditions > (int)sizeof found) {
        sqlite3_finalize(st);
        snprintf(err, errlen, "--conditions: %d ids, at most %zu", o->nconditions, sizeof found);
        return -1;
    }
    int few =
        u.conditions <= REPORT_TABLES_ALL; /* at the paper's scale: every condition's tables */
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        conditions++;
        int64_t id = sqlite3_column_int64(st, 0);
        int listed = o->all_conditions || isfinite(o->sink);
        for (int i = 0; i < o->nconditions; i++)
            if (o->conditions[i] == id) listed = 1, found[i] = 1;
        int shown = listed || (!chosen && (u.nswept == 0 || few || sqlite3_column_int(st, 3)));
        if (!shown || (summarise && o->format == REPORT_CSV)) {
            left_out += !shown;
            continue;
        }
        if (o->format == REPORT_HTML) fputs("<section class=\"condition\">\n", out);
        if (write_condition(s, o, out, campaign_id, campaign, sqlite3_column_int64(st, 0),
                            sqlite3_column_double(st, 1), sqlite3_column_double(st, 2), &references,
                            err, errlen)) {
            sqlite3_finalize(st);
            return -1;
        }
        if (o->format == REPORT_HTML) fputs("</section>\n", out);
        if (o->progress) o->progress(o->progress_user, conditions, 0);
    }
    sqlite3_finalize(st);
    if (o->progress) o->progress(o->progress_user, conditions, conditions);
    if (rc != SQLITE_DONE) return fail(s, "reading the conditions", err, errlen);
    for (int i = 0; i < o->nconditions; i++)
        if (!found[i]) {
            snprintf(err, errlen,
                     "--conditions %lld: campaign '%s' has no condition of that id (the summary's "
                     "Condition column gives them)",
                     (long long)o->conditions[i], campaign);
            return -1;
        }
    if (left_out && o->format != REPORT_CSV) {
        char db[1100], name[600], text[2400];
        report_shell_quoted(db, sizeof db, store_path(s));
        report_shell_quoted(name, sizeof name, campaign);
        snprintf(text, sizeof text,
                 "%d of %d conditions left out of the per-condition tables (those without a "
                 "measured or bench row; the summary has them). All of them: droptest report "
                 "--db %s --campaign %s --conditions all --format %s; some: --conditions ID,ID "
                 "(the summary's Condition column) or --sink V",
                 left_out, conditions, db, name,
                 (const char *[]){"md", "csv", "tex", "html"}[o->format]);
        put_note(out, o->format, text);
    }
    /* the failed runs: in CSV (one table a file) when they are all the campaign has */
    if ((o->format != REPORT_CSV || only_failed) &&
        failed_section(s, o, out, campaign_id, campaign, failed, err, errlen))
        return -1;
    if (o->format == REPORT_HTML) {
        fprintf(out, "<footer><p>Made by droptest %s from ", DROPTEST_VERSION);
        put_html(out, store_path(s));
        fputs(".</p></footer>\n", out);
        fputs("</body>\n</html>\n", out);
    }
    if (conditions == 0 && !only_failed) {
        if (isfinite(o->sink))
            return no_sink(s, campaign_id, campaign, o->sink, err, errlen);
        else
            snprintf(err, errlen, "%s: campaign '%s' has no successful run", store_path(s),
                     campaign);
        return -1;
    }
    if (o->reference && references == 0) {
        snprintf(err, errlen, "%s: reference source '%s' has no run in campaign '%s'",
                 store_path(s), o->reference, campaign);
        return -1;
    }
    return 0;
}

const char *report_statement(int i)
{
    static const char *const all[] = {sql_campaign_named,
                                      sql_sink_speeds,
                                      sql_campaign_latest,
                                      sql_conditions,
                                      sql_rows,
                                      sql_errors,
                                      sql_run_counts,
                                      sql_failed,
                                      sql_rig_note,
                                      sql_calibration_note,
                                      sql_bands,
                                      sql_identity,
                                      NULL, /* the verdicts: the store's walk, below */
                                      sql_bench_steps,
                                      sql_bench_tests,
                                      sql_criterion_metrics,
                                      sql_summary,
                                      sql_metric_value,
                                      NULL};
    static const int n = (int)(sizeof all / sizeof all[0]) - 1;
    if (i >= 0 && i < n) return all[i] ? all[i] : store_verdicts_sql();
    if (i == n) return sql_gears_rigs[0];
    if (i == n + 1) return sql_gears_rigs[1];
    return NULL;
}
