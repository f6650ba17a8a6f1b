/* report: the comparison tables of the paper's Tables 3-4, from the database's table34 and
 * table34_error views: for each condition a row per source (theoretical simulation, drop
 * simulation, drop test, ...) and the relative-error rows against the reference row. Every
 * value comes from the database; a missing one prints as "-". Units convert here, at the edge:
 * mm, kN and J as the paper prints them. */
#ifndef DROPTEST_REPORT_H
#define DROPTEST_REPORT_H

#include <stdint.h>
#include <stdio.h>

#include "store.h"
#include "units.h"

enum report_format { REPORT_MD, REPORT_CSV, REPORT_TEX, REPORT_HTML };

struct report_options {
    const char *campaign;  /* campaign name; NULL: the latest campaign that has runs */
    double sink;           /* m/s; NAN: every condition */
    const char *reference; /* the reference source; NULL: each condition's measured (or
                              bench) source */
    enum report_format format;
    enum units_system units;   /* the printed units: UNITS_SI (mm, kN, J) or UNITS_IMPERIAL
                                  (in, lbf, ft-lbf, ft/s, lb); stored values stay SI */
    const char *metrics;       /* the summary's metrics, comma-separated (max_stroke,load_factor);
                                  NULL: Tables 3-4's five and those the campaign's criteria check */
    const int64_t *conditions; /* the conditions (condition_id) whose Tables 3-4 to print */
    int nconditions;
    int all_conditions; /* every condition's Tables 3-4 */
    /* called after each condition written (total 0: not counted ahead) and once at the end
     * (done = total), for a progress line: db/ prints none; NULL: none */
    void (*progress)(void *user, int done, int total);
    void *progress_user;
};

/* --sink V matches the conditions within this relative distance of V (0.5 %: a speed typed
 * to three figures, 3.05 for 3.048 m/s, or converted, 10 ft/s, finds its drop; the speeds of a
 * campaign's sweep lie much farther apart). */
#define REPORT_SINK_TOLERANCE 0.005

/* The absolute tolerance within which a stored sink speed matches sink (m/s). */
double report_sink_tolerance(double sink);

/* Writes s to f as one CSV text cell (RFC 4180, always quoted); a cell that begins with
 * = + - @, a tab or a carriage return gets a leading ' so that a spreadsheet shows it as text. */
void report_csv_text(FILE *f, const char *s);

/* A figure as a report prints it into out (n bytes): an SI value in its printed unit ("489.36
 * mm", "0.85" for a dimensionless "1"), signed with sign, "-" for NAN. Returns snprintf's. */
int report_quantity(char *out, size_t n, double value, const char *si_unit, int sign);

/* text in single quotes for a POSIX shell, into out (n bytes; cut to fit) */
void report_shell_quoted(char *out, size_t n, const char *text);

/* Writes s to f as Markdown table-cell text: | and \ escaped, < and > as entities (no raw
 * HTML), control characters as spaces. */
void report_md_text(FILE *f, const char *s);

/* Parses "md", "csv", "tex" or "html". Returns 0, or -1. */
int report_format_parse(const char *name, enum report_format *f);

/* Writes the report to out. A sweep (a campaign whose successful runs differ in a condition
 * variable, the gear, the rig or the source) gets a summary: a row per condition, the verdict
 * matrix over the first two swept condition variables, and (HTML) its figures; then Tables 3-4
 * of the conditions with a measured or bench row, or those chosen, and a note of how many were
 * left out and the command that prints them. Returns 0, or -1 with err (an unknown campaign, no
 * runs, a reference source that no condition has, a database error). */
int report_write(struct store *s, const struct report_options *o, FILE *out, char *err,
                 size_t errlen);

/* The SQL report_write prepares, one statement each for i = 0, 1, ... and NULL past the last,
 * for the test that reads their query plans (plot_statement gives the figures'). */
const char *report_statement(int i);

#endif
