/* check: the range check every parameter check (gear_check, rig_check) makes, with the message
 * that names the parameter, its value, its unit and what was expected. */
#ifndef DROPTEST_CHECK_H
#define DROPTEST_CHECK_H

#include <stddef.h>

/* 0 when v is finite and inside (lo, hi] (lo_open) or [lo, hi]; otherwise -1 with
 * "name = v unit: why" in err. */
int check_range(const char *name, double v, const char *unit, double lo, int lo_open, double hi,
                const char *why, char *err, size_t errlen);

/* check_range, returning -1 from the calling function (which has err and errlen) on failure. */
#define CHECK_RANGE(name, v, unit, lo, lo_open, hi, why)                                           \
    do {                                                                                           \
        if (check_range(name, v, unit, lo, lo_open, hi, why, err, errlen)) return -1;              \
    } while (0)

#endif
