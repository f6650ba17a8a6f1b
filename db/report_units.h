/* report_units: the one place where SI values become the units a report prints (mm, kN, as
 * the paper's tables do; or in, lbf, ft/s with --units imperial). Inside, everything stays SI;
 * the table itself is core/units.c's. */
#ifndef DROPTEST_REPORT_UNITS_H
#define DROPTEST_REPORT_UNITS_H

#include "units.h"

struct display {
    const char *unit; /* printed unit */
    double scale;     /* printed value = SI value * scale */
    int decimals;
};

/* How a value in SI unit si_unit prints in system sys. */
static inline struct display display_in(const char *si_unit, enum units_system sys)
{
    struct units_display d = units_display(si_unit, sys);
    return (struct display){d.unit, d.scale, d.decimals};
}

/* ... in SI, the paper's units. */
static inline struct display display_unit(const char *si_unit)
{
    return display_in(si_unit, UNITS_SI);
}

#endif
