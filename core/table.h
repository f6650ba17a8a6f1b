/* table: a piecewise-linear function y(x) given by points with strictly increasing x.
 *
 * Used for the tire static curve f(delta) (Fig. 2), a measured static air curve and a
 * metering-pin orifice area against stroke. Evaluation returns the value and the slope, and
 * the exact integral of the interpolant, so that stored elastic energies are exact. */
#ifndef DROPTEST_TABLE_H
#define DROPTEST_TABLE_H

#include <stddef.h>

/* Beyond the last point: continue the last segment, or hold the end value. */
enum table_extrapolation { TABLE_LINEAR, TABLE_CLAMP };

struct table {
    size_t n;
    double *x;
    double *y;
    enum table_extrapolation extrapolation;
};

/* Copies n points into t (t owns them). Returns 0, or -1 with a message in err naming the
 * first point whose x does not increase, or -1 when memory is short. n must be at least 2. */
int table_init(struct table *t, size_t n, const double *x, const double *y,
               enum table_extrapolation extrapolation, char *err, size_t errlen);

/* Frees the points; t may be NULL or already freed. */
void table_free(struct table *t);

/* Deep copy of src into dst. Returns 0, or -1 when memory is short. */
int table_copy(struct table *dst, const struct table *src);

/* y(x) of the interpolant, and dy/dx in *slope when slope is not NULL. */
double table_eval(const struct table *t, double x, double *slope);

/* The integral of the interpolant from t->x[0] to x (negative when x < x[0]). */
double table_integral(const struct table *t, double x);

#endif
