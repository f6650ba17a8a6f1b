/* diff: two campaigns (or two gear variants) side by side, condition by condition, from one
 * store or two: each figure's two values, their difference with its unit and relative, the
 * verdicts that changed, and the conditions only one side has. All its SQL is here. */
#ifndef DROPTEST_DIFF_H
#define DROPTEST_DIFF_H

#include <stdio.h>

#include "store.h"
#include "units.h"

enum diff_format { DIFF_MD, DIFF_CSV, DIFF_JSON };

/* One side: a campaign of a store, by id ("12") or name (the latest of that name), and
 * optionally only its runs of one gear (by name). */
struct diff_side {
    struct store *store;
    const char *campaign;
    const char *gear; /* NULL: every gear (the latest run of each source and condition) */
};

struct diff_options {
    enum diff_format format;
    enum units_system units; /* md and csv; JSON is SI */
    const char *metrics;     /* comma-separated metric keys; NULL: Tables 3-4's five; "all":
                                every metric either side has */
};

/* Two runs match when they have the same source (model) and condition: sink speed, lift
 * ratio, drop mass, attitude and horizontal speed equal within this relative distance (the
 * stored values of one typed figure, read back, are equal; 1e-9 only forgives a conversion's
 * last bit). */
#define DIFF_MATCH_TOLERANCE 1e-9

/* Writes a against b to out in the format asked. Returns 0, or -1 with err (no such
 * campaign, naming those the store has; an unknown metric; a database error). */
int diff_write(const struct diff_side *a, const struct diff_side *b, const struct diff_options *o,
               FILE *out, char *err, size_t errlen);

/* Parses "md", "csv" or "json". Returns 0, or -1. */
int diff_format_parse(const char *name, enum diff_format *f);

#endif
