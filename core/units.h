/* units: the one parser of quantities typed with a unit ("12 ft/s", "320 mm", "45 kN") into
 * SI, for the command line, gear and rig files and campaign scripts alike, and the one table
 * of how an SI value is printed: in SI (mm, kN, J, as the paper's tables) or in US customary
 * units (in, lbf, ft/s, ft-lbf, psi, lb, as US drop-test reports are written).
 *
 * The US factors are the exact ones of NIST SP 811 (2008), Appendix B: ft = 0.3048 m,
 * in = 0.0254 m, lbf = 4.4482216152605 N, lb = 0.45359237 kg; the derived ones (psi, ft-lbf,
 * lbf/in, ...) are their products, computed in double precision. */
#ifndef DROPTEST_UNITS_H
#define DROPTEST_UNITS_H

#include <stddef.h>

/* A unit the parser takes: its name, the factor to SI (SI value = value * factor) and the SI
 * unit it measures, which names its kind ("m/s": a speed). */
struct units_unit {
    const char *name;
    double factor;
    const char *si;
};

/* The systems a report prints in. */
enum units_system { UNITS_SI, UNITS_IMPERIAL };

/* How an SI value prints: printed value = SI value * scale, with decimals places. */
struct units_display {
    const char *unit; /* "" when the SI unit has no printed form (a pure number) */
    double scale;
    int decimals;
};

/* The unit called name (case matters: "mm" is not "Mm"), or NULL. */
const struct units_unit *units_find(const char *name);

/* The i-th unit of the table (from 0), or NULL past the last. */
const struct units_unit *units_at(int i);

/* The kind of quantity SI unit si measures, in words ("a speed"); "a quantity in SI" for one
 * the table does not name. */
const char *units_kind(const char *si);

/* The units of SI unit si (every unit when si is NULL), comma-separated, into buf of n bytes.
 * Returns buf. */
char *units_list(char *buf, size_t n, const char *si);

/* Parses text, a number with an optional unit ("12 ft/s", "12ft/s", "3.05"), into *out in
 * SI. expect is the SI unit the field takes ("m/s"), or NULL for any; a unit of another kind is
 * refused. *given (when not NULL) is set to the SI unit of the unit given, or NULL when the
 * text has no unit (the number is then the field's own unit, taken as it is). Returns 0, or -1
 * with "what = 'text': reason" in err (not a number; an unknown unit, with the known units of
 * the kind expected; a unit of another kind, naming both kinds). */
int units_parse(const char *text, const char *expect, const char *what, double *out,
                const char **given, char *err, size_t errlen);

/* How a value in SI unit si prints in system sys. SI keeps the paper's units (mm, kN, J, MPa);
 * imperial gives in, lbf, ft-lbf, ft/s, psi, lb. */
struct units_display units_display(const char *si, enum units_system sys);

/* Parses "si" or "imperial" into *sys. Returns 0, or -1. */
int units_system_parse(const char *name, enum units_system *sys);

#endif
