/* gear: one landing gear as the models see it, the two masses of Fig. 1, the strut and the
 * tire, in SI units, and the check that refuses a gear that cannot work. */
#ifndef DROPTEST_GEAR_H
#define DROPTEST_GEAR_H

#include <stddef.h>

#include "fieldtab.h"
#include "strut.h"
#include "tire.h"

struct gear {
    char name[128];
    double sprung_mass;   /* kg, M1 */
    double unsprung_mass; /* kg, M2 */
    struct strut strut;
    struct tire tire;
};

/* Returns 0 when the gear can work, or -1 with a message in err that names the parameter, its
 * value, its unit and what was expected. */
int gear_check(const struct gear *g, char *err, size_t errlen);

/* The gear's fields: its gear-file paths, units, bounds and defaults (docs/gear-file.md). The
 * entries flagged FIELDTAB_FREE are what a calibration or an optimisation may free: the air
 * spring's volume, pressure and exponent, the stop stiffness, the oil's orifices, areas and
 * discharge coefficients, the seal and bending friction, tire.damping, tire.scale, a
 * factor on the tire curve's forces (1 for the gear as given), and tire.progression q, the
 * curve's shape (0 as given; f = scale f0 (delta / delta_n)^q). */
extern const struct fieldtab gear_fields[];

/* The value of parameter path of g into *v (tire.scale: 1). Returns 0, or -1 for a path that
 * is not a free field of gear_fields or does not apply to this gear (no rebound chamber, a metering
 * pin, an air curve). */
int gear_get_parameter(const struct gear *g, const char *path, double *v);

/* Sets parameter path of g to value; tire.scale and tire.progression shape base's tire curve
 * into g's, each keeping the other's value that g has (g and base share the curve's size).
 * Returns 0, or -1 as gear_get_parameter. */
int gear_set_parameter(struct gear *g, const struct gear *base, const char *path, double value);

/* Deep copy (the tables are copied). Returns 0, or -1 when memory is short. */
int gear_copy(struct gear *dst, const struct gear *src);

/* Frees what the gear owns (its tables); g may be NULL. */
void gear_free(struct gear *g);

#endif
