/* rig: the drop rig of Fig. 5 and Eq. 8-16 as the rig model sees it, in SI units: the basket
 * on its guides, the lift-simulation actuators with their pads and pressure-stabilising tank,
 * the force platform and the wheel; the check that refuses a rig that cannot work, the lift
 * set-point of Eq. 16, the actuator's air force and the tire-platform friction curve.
 * docs/rig-file.md describes every field. */
#ifndef DROPTEST_RIG_H
#define DROPTEST_RIG_H

#include <stddef.h>

#include "fieldtab.h"
#include "table.h"

/* The wheel's effective rolling radius (docs/model.md, erratum 5). */
enum rig_radius_rule {
    RIG_RADIUS_THIRD,    /* R - delta/3, Eq. 9 (the default) */
    RIG_RADIUS_FULL,     /* R - delta, Eq. 13 */
    RIG_RADIUS_UNLOADED, /* R */
    RIG_RADIUS_RULE_COUNT
};

struct rig_actuator {
    int count;             /* n of Eq. 16 */
    double radius;         /* m, R of Eq. 16: radius of the piston the air pushes on */
    double rod_mass;       /* kg, M_L of Eq. 9, each actuator's piston and rod */
    double stroke;         /* m, piston travel from its top stop to its bottom stop */
    double stop_stiffness; /* N/m, the bottom stop, each actuator */
    double volume;         /* m3, each actuator's air volume at the top stop; 0: Eq. 10's
                            * constant air force */
    double tank_volume;    /* m3, the pressure-stabilising tank, shared by all actuators */
    double polytropic;     /* n of the air in actuators and tank */
    double pad_stiffness;  /* N/m, K_L of Eq. 8, each pad */
    double pad_damping;    /* N s/m, C_L of Eq. 8, each pad */
    double cap_gap;        /* m, basket-to-cap gap when the tire touches; < 0: the basket meets
                            * the caps before the tire meets the platform */
};

struct rig {
    char name[128];
    double basket_mass; /* kg, basket and fixture: the least a drop body weighs */
    struct rig_actuator actuator;
    double lift_pressure;     /* Pa gauge, the actuators' set-point; 0: none */
    double lift_ratio;        /* the set-point as a lift ratio N (Eq. 10), when no pressure is
                               * given; 0: the condition's lift ratio */
    double guide_friction;    /* N, Coulomb friction of the basket on its guides */
    double guide_velocity;    /* m/s, regularisation of the sign of the basket's velocity */
    double platform_friction; /* mu_p, the peak tire-platform friction coefficient */
    struct table slip_curve;  /* friction coefficient against slip ratio, from slip 0; n == 0:
                               * the default curve of docs/rig-file.md */
    double wheel_inertia;     /* kg m2, I_U of Eq. 9 */
    enum rig_radius_rule radius_rule;
    double prespin; /* the wheel spun before the drop, as a fraction of the rolling speed at the
                     * horizontal speed (0: none, 1: rolling; Eq. 14) */
};

/* Returns 0 when the rig can work, or -1 with a message naming the parameter, its value, its
 * unit and what was expected. */
int rig_check(const struct rig *r, char *err, size_t errlen);

/* The rules' names, "R - delta/3", "R - delta", "R", NULL-terminated, in enum order. */
extern const char *const rig_radius_rules[RIG_RADIUS_RULE_COUNT + 1];

/* The piston area the air pushes on, all actuators: n pi R^2 (Eq. 16), m2. */
double rig_piston_area(const struct rig *r);

/* Eq. 16 solved for p: the gauge pressure (Pa) whose lift n p pi R^2 equals N times the weight
 * (N), N the condition's lift ratio; the rig's own set-point (a pressure, or a ratio) when it
 * has one. */
double rig_setpoint_pressure(const struct rig *r, double lift_ratio, double weight);

/* The air force on all pistons (N) at piston travel y (m, down from the top stop) from the
 * gauge set-point p0 at y = 0, and its slope (N/m) in *slope: constant (Eq. 10) without an
 * air volume, else the polytropic compression of actuators and tank together. */
double rig_air_force(const struct rig *r, double p0, double travel, double *slope);

/* The air's stored energy (J) at travel y: the integral of rig_air_force from 0 to y. */
double rig_air_energy(const struct rig *r, double p0, double travel);

/* The tire-platform friction coefficient at slip ratio s (odd in s), and d mu / d s. */
double rig_friction(const struct rig *r, double slip, double *slope);

/* The effective rolling radius (m) of a tire of radius R at deflection delta, and its
 * derivative in delta. */
double rig_rolling_radius(const struct rig *r, double radius, double deflection, double *slope);

/* The rig's fields: its rig-file paths, units, bounds and defaults (docs/rig-file.md). The
 * entries flagged FIELDTAB_FREE are what a calibration may free: the pads' stiffness and
 * damping, the rod mass, the air and tank volumes, the exponent, the cap gap, the guide and
 * platform friction and the wheel's inertia. */
extern const struct fieldtab rig_fields[];

/* A parameter's value into *v, or sets it. Return 0, or -1 for a path that is not a free field of
 * rig_fields. */
int rig_get_parameter(const struct rig *r, const char *path, double *v);
int rig_set_parameter(struct rig *r, const char *path, double v);

/* Deep copy; returns 0, or -1 when memory is short. */
int rig_copy(struct rig *dst, const struct rig *src);

/* Frees the slip curve; r may be NULL. */
void rig_free(struct rig *r);

#endif
