#include "check.h"

#include <math.h>
#include <stdio.h>

int check_range(const char *name, double v, const char *unit, double lo, int lo_open, double hi,
                const char *why, char *err, size_t errlen)
{
    int ok = isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
    if (!ok) snprintf(err, errlen, "%s = %g%s%s: %s", name, v, *unit ? " " : "", unit, why);
    return ok ? 0 : -1;
}
