/* tire: the vertical tire force of Eq. 5, F_t = n_t (1 + C_T delta') f(delta), with the static
 * curve f(delta) of Fig. 2 given per tire as a table, and the elastic energy it stores. */
#ifndef DROPTEST_TIRE_H
#define DROPTEST_TIRE_H

#include "table.h"

struct tire {
    int count;          /* n_t */
    double radius;      /* m, unloaded radius R */
    double damping;     /* s/m, C_T */
    struct table curve; /* f(delta) per tire: N against m, linear past the last point */
    /* The shape a calibration gave the curve as given (gear_set_parameter's tire.scale and
     * tire.progression): 0 and 0 when it has not (a scale of 0 is read as 1). Not a file
     * field: the curve holds the shaped forces. */
    double shape_scale, shape_progression;
};

struct tire_forces {
    double force;        /* N, F_t of all tires, never negative */
    double elastic;      /* N, n_t f(delta): the part stored as elastic energy */
    double d_deflection; /* dF_t / d delta */
    double d_rate;       /* dF_t / d delta' */
};

/* Fills f at deflection delta (m; zero or negative: no contact) and its rate (m/s). */
void tire_eval(const struct tire *t, double deflection, double rate, struct tire_forces *f);

/* Elastic energy of all tires at deflection delta (J): n_t times the integral of f. */
double tire_energy(const struct tire *t, double deflection);

/* Frees the curve; t may be NULL. */
void tire_free(struct tire *t);

#endif
