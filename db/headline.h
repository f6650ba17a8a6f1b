/* headline: the largest disagreement between a model row and the measured row of a campaign
 * (which figure, which condition, how large), said beside the verdict count in every
 * comparison report and in the campaign's closing summary, so that "17 criteria passed" never
 * stands alone over a 32 % error. */
#ifndef DROPTEST_HEADLINE_H
#define DROPTEST_HEADLINE_H

#include <stddef.h>
#include <stdint.h>

#include "store.h"
#include "units.h"

struct headline {
    int found;                /* 0: no model row shares a condition with a measured (bench) row */
    char metric[64];          /* the figure: "max_tire_force" */
    char model[256];          /* the model row's source label */
    char measured[256];       /* the measured row's source label */
    double sink, lift;        /* the condition: m/s, 1 */
    double error;             /* |model - measured| / |measured| */
    long long passed, failed; /* the campaign's verdicts */
};

/* The largest relative error of a Tables 3-4 figure between a model row and a measured or
 * bench row of the campaign, and its verdict count. Returns 0, or -1 with err. */
int headline_find(struct store *s, int64_t campaign_id, struct headline *h, char *err,
                  size_t errlen);

/* The headline in words into buf of n bytes ("largest disagreement with the measured row:
 * max_tire_force at V_s = 5 m/s, N = 1: Theoretical simulation 31.80 % from Drop test"), or
 * one saying there is none; with counts, the verdict count before it; the sink speed in sys
 * (core/units.c). Returns buf. */
char *headline_text(const struct headline *h, int counts, enum units_system sys, char *buf,
                    size_t n);

#endif
