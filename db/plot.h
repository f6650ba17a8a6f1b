/* plot: the diagrams of a campaign, drawn from the store with PLplot (cairo drivers): the
 * load-stroke diagrams of the paper's Figs. 9-12, time histories, and a metric swept against a
 * condition variable. Values are SI inside; the axes print mm, kN, MPa as the reports do. */
#ifndef DROPTEST_PLOT_H
#define DROPTEST_PLOT_H

#include <stddef.h>
#include <stdint.h>

#include "units.h"

#include "store.h"

enum plot_kind { PLOT_LOAD_STROKE, PLOT_TIME, PLOT_SWEEP, PLOT_CONTOUR, PLOT_KIND_COUNT };

/* What plot_write and plot_svg return when the request is sound but finds nothing to draw
 * (no run with a time history, a metric or a channel there); err then says what is missing. */
#define PLOT_NOTHING 1

/* "load-stroke", "time", "sweep", "contour"; plot_kind_parse gives 0 and *k for one of them. */
const char *plot_kind_name(enum plot_kind k);
int plot_kind_parse(const char *name, enum plot_kind *k);

#define PLOT_MAX_RUNS     32
#define PLOT_MAX_CHANNELS 6
#define PLOT_MAX_LINES    8  /* a sweep's lines, one per value of its second variable */
#define PLOT_MAX_GRID     30 /* a contour's grid points along each axis, evenly chosen */

/* The variables a campaign can sweep: the condition's columns (the first PLOT_NUMERIC_VARS,
 * numbers in the unit given), then the gear, the rig and the source (names). */
#define PLOT_NVARS        8
#define PLOT_NUMERIC_VARS 5
struct plot_var {
    const char *name, *unit, *label;
};
extern const struct plot_var plot_vars[PLOT_NVARS];

/* How many values each of plot_vars takes among the campaign's successful runs (counts), and
 * how many such runs (*runs). Returns 0, or -1 with err. */
int plot_swept(struct store *s, int64_t campaign_id, long long counts[PLOT_NVARS], long long *runs,
               char *err, size_t errlen);

/* The SQL plot_write and plot_svg prepare, one statement each for i = 0, 1, ... and NULL past
 * the last (sweeps' statements with sink_speed and lift_ratio as their variables): for the
 * test that reads their query plans. buf holds those made on demand. */
const char *plot_statement(int i, char *buf, size_t n);

struct plot_request {
    enum plot_kind kind;
    const int64_t *runs; /* the runs to draw, or NULL: the campaign's */
    int nruns;
    int64_t campaign_id;  /* the campaign; 0: by name */
    const char *campaign; /* campaign name (its latest execution); NULL: the latest campaign */
    double sink;          /* m/s: only the runs at that sink speed; NAN: all */
    double lift;          /* with a sink speed, only the runs at that lift ratio too; NAN: all */
    const char *const *channels; /* time: channel names; NULL: strut_force, tire_force, lift */
    int nchannels;
    const char *metric;      /* sweep: the metric (default max_tire_force) */
    const char *x;           /* sweep, contour: the condition variable (default sink_speed) */
    const char *group;       /* sweep: one line per value of this condition variable (at most
                                PLOT_MAX_LINES of them, evenly chosen); contour: the second axis.
                                NULL: the campaign's other swept condition variable, if any */
    const char *title;       /* NULL: made from the runs */
    enum units_system units; /* the axes' units: SI (mm, kN, kJ) or imperial (in, lbf, ft-lbf) */
};

/* Draws the plot into path, the device chosen by its suffix (.svg, .png, .pdf), written whole
 * or not at all as every output is (outfile.h). Returns 0; PLOT_NOTHING with
 * err when there is nothing to draw; or -1 with err: an unknown suffix, run, channel or metric,
 * a run without a stored time history. No file is left behind but on 0. */
int plot_write(struct store *s, const struct plot_request *rq, const char *path, char *err,
               size_t errlen);

/* The plot as SVG text in *svg (malloc'd, *len bytes), for embedding. Same returns. */
int plot_svg(struct store *s, const struct plot_request *rq, char **svg, size_t *len, char *err,
             size_t errlen);

/* A sweep's caption note on its bands (docs/calibration.md): "" when the campaign stores no
 * calibration band of metric, else that the calibrated model's figures are shaded +- 2 sd
 * (linearised), and at which values of condition variable x (NULL: sink_speed), in units,
 * there is no band because the sd is unbounded. Returns 0, or -1 with err. */
int plot_band_note(struct store *s, int64_t campaign_id, const char *metric, const char *x,
                   enum units_system units, char *out, size_t n, char *err, size_t errlen);

#endif
