/* perf: what the benchmarks share: a monotonic clock and a comparison for qsort. */
#ifndef DROPTEST_PERF_H
#define DROPTEST_PERF_H

#include <time.h>

static inline double perf_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static inline int perf_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#endif
