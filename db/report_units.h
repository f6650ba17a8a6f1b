/* report_units: the one place where SI values become the units a report prints (mm, kN),
 * as the paper's tables do. Inside, everything stays SI. */
#ifndef DROPTEST_REPORT_UNITS_H
#define DROPTEST_REPORT_UNITS_H

#include <string.h>

struct display {
    const char *unit; /* printed unit */
    double scale;     /* printed value = SI value * scale */
    int decimals;
};

static inline struct display display_unit(const char *si_unit)
{
    if (strcmp(si_unit, "m") == 0) return (struct display){"mm", 1e3, 2};
    if (strcmp(si_unit, "N") == 0) return (struct display){"kN", 1e-3, 2};
    if (strcmp(si_unit, "J") == 0) return (struct display){"J", 1.0, 2};
    if (strcmp(si_unit, "kg") == 0) return (struct display){"kg", 1.0, 1};
    if (strcmp(si_unit, "s") == 0) return (struct display){"s", 1.0, 4};
    if (strcmp(si_unit, "m/s") == 0) return (struct display){"m/s", 1.0, 3};
    if (strcmp(si_unit, "Pa") == 0) return (struct display){"MPa", 1e-6, 4};
    if (strcmp(si_unit, "rad/s") == 0) return (struct display){"rad/s", 1.0, 2};
    if (strcmp(si_unit, "m/s2") == 0) return (struct display){"m/s2", 1.0, 2};
    if (strcmp(si_unit, "rad") == 0) return (struct display){"deg", 57.29577951308232, 3};
    return (struct display){"", 1.0, 6};
}

#endif
