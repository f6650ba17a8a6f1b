/* gear: one landing gear as the models see it, the two masses of Fig. 1, the strut and the
 * tire, in SI units, and the check that refuses a gear that cannot work. */
#ifndef DROPTEST_GEAR_H
#define DROPTEST_GEAR_H

#include <stddef.h>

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

/* Deep copy (the tables are copied). Returns 0, or -1 when memory is short. */
int gear_copy(struct gear *dst, const struct gear *src);

/* Frees what the gear owns (its tables); g may be NULL. */
void gear_free(struct gear *g);

#endif
