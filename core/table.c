#include "table.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int table_init(struct table *t, size_t n, const double *x, const double *y,
               enum table_extrapolation extrapolation, char *err, size_t errlen)
{
    memset(t, 0, sizeof *t);
    if (n < 2) {
        snprintf(err, errlen, "needs at least 2 points, got %zu", n);
        return -1;
    }
    for (size_t i = 1; i < n; i++) {
        if (!(x[i] > x[i - 1])) {
            snprintf(err, errlen,
                     "point %zu: first column %g does not increase (previous point %g)", i + 1,
                     x[i], x[i - 1]);
            return -1;
        }
    }
    t->x = malloc(n * sizeof *t->x);
    t->y = malloc(n * sizeof *t->y);
    if (!t->x || !t->y) {
        table_free(t);
        snprintf(err, errlen, "out of memory for %zu points", n);
        return -1;
    }
    memcpy(t->x, x, n * sizeof *x);
    memcpy(t->y, y, n * sizeof *y);
    t->n = n;
    t->extrapolation = extrapolation;
    return 0;
}

void table_free(struct table *t)
{
    if (!t) return;
    free(t->x);
    free(t->y);
    t->x = t->y = NULL;
    t->n = 0;
}

int table_copy(struct table *dst, const struct table *src)
{
    char err[64];
    if (src->n == 0) {
        memset(dst, 0, sizeof *dst);
        return 0;
    }
    return table_init(dst, src->n, src->x, src->y, src->extrapolation, err, sizeof err);
}

/* Index i of the segment [x[i], x[i+1]] that holds x, ends included in the outer segments. */
static size_t segment(const struct table *t, double x)
{
    size_t lo = 0, hi = t->n - 1;
    if (x <= t->x[0]) return 0;
    if (x >= t->x[hi]) return hi - 1;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (t->x[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

double table_eval(const struct table *t, double x, double *slope)
{
    size_t i = segment(t, x);
    double k = (t->y[i + 1] - t->y[i]) / (t->x[i + 1] - t->x[i]);
    if (t->extrapolation == TABLE_CLAMP && (x < t->x[0] || x > t->x[t->n - 1])) {
        if (slope) *slope = 0.0;
        return x < t->x[0] ? t->y[0] : t->y[t->n - 1];
    }
    if (slope) *slope = k;
    return t->y[i] + k * (x - t->x[i]);
}

double table_integral(const struct table *t, double x)
{
    /* Trapezoids over whole segments, then the part segment up to x: exact for a linear
     * interpolant. Outside the points the extrapolation rule is integrated the same way. */
    double sum = 0.0;
    if (x <= t->x[0]) {
        double y = table_eval(t, x, NULL);
        return -0.5 * (y + t->y[0]) * (t->x[0] - x);
    }
    size_t i = 0;
    while (i + 1 < t->n && t->x[i + 1] <= x) {
        sum += 0.5 * (t->y[i] + t->y[i + 1]) * (t->x[i + 1] - t->x[i]);
        i++;
    }
    double xa = t->x[i];
    return sum + 0.5 * (t->y[i] + table_eval(t, x, NULL)) * (x - xa);
}
