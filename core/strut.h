/* strut: the oleo-pneumatic shock absorber of the two-mass model, Eq. 2-4 and 6.
 *
 * Gives the strut force as the sum of the air spring (Eq. 2, or a measured static curve), the
 * oil damping of the main and the return chamber (Eq. 3, docs/model.md erratum 1), seal friction
 * (Eq. 4, erratum 3) and the stroke limits (Eq. 6), with its partial derivatives, and the elastic
 * energies stored in the air spring and the limit stops. Sign convention: stroke S grows in
 * compression, a positive force pushes the two masses apart. */
#ifndef DROPTEST_STRUT_H
#define DROPTEST_STRUT_H

#include "table.h"

/* Standard atmosphere, Pa: P_atm of Eq. 2. */
#define STRUT_P_ATM 101325.0

enum strut_air_model { STRUT_AIR_POLYTROPIC, STRUT_AIR_CURVE };

struct strut_air {
    enum strut_air_model model;
    double area;        /* m2, A_a */
    double volume;      /* m3, V_0 at full extension */
    double pressure;    /* Pa absolute, P_a0 at full extension */
    double polytropic;  /* n */
    struct table curve; /* STRUT_AIR_CURVE: static force (N) against stroke (m) */
};

struct strut_orifice {
    double orifice_area; /* m2, A_d: the constant orifice's flow area, when pin.n == 0 (the gear
                          * file's oil.main.orifice) */
    struct table pin;    /* metering pin: net orifice area (m2) against stroke (m) */
};

struct strut_oil {
    int present;             /* 0: no oil, no damping */
    double density;          /* kg/m3, rho */
    double main_piston_area; /* m2, A_h: the piston's hydraulic area on the main chamber (the
                              * gear file's oil.main.area), not the orifice's */
    double main_cd;          /* C_d */
    struct strut_orifice main;
    int has_rebound;             /* the return (rebound) chamber of erratum 1 */
    double rebound_piston_area;  /* m2, A_hs: the hydraulic area on the return chamber */
    double rebound_cd;           /* C_ds */
    double rebound_orifice_area; /* m2, A_ds: the return orifice's flow area in rebound */
    double rebound_compression_orifice_area; /* m2, A_dsc in compression; 0: valve open */
};

struct strut_friction {
    double seal;     /* coefficient on |F_a| (Eq. 4, F_fp) */
    double bending;  /* coefficient on bearing normal loads (Eq. 4, F_fc); zero drag here */
    double velocity; /* m/s, regularisation of the sign of the stroke velocity */
};

/* The strut's bending compliance at the axle, normal to its axis: the fore-aft (drag)
 * stiffness of Fig. 4's gear, which the rig model's horizontal degree of freedom needs. */
struct strut_fore_aft {
    double stiffness; /* N/m; 0: not given (the rig model then takes vertical drops only) */
    double damping;   /* N s/m */
};

struct strut {
    double stroke;           /* m, structural stroke S_max */
    double operating_stroke; /* m, the design operating stroke; 0 when not given */
    double limit_stiffness;  /* N/m, K_l */
    struct strut_air air;
    struct strut_oil oil;
    struct strut_friction friction;
    struct strut_fore_aft fore_aft;
};

/* The force terms at one stroke and stroke velocity, and the partials of their sum. */
struct strut_forces {
    double air, oil, friction, limit;
    double total;
    double d_stroke;   /* d total / d S */
    double d_velocity; /* d total / d S' */
};

/* Fills f with the strut force at stroke S (m) and stroke velocity v (m/s). */
void strut_eval(const struct strut *s, double stroke, double velocity, struct strut_forces *f);

/* Eq. 4's bending friction F_fc (N) at a bearing normal load (N, the strut's bending load at
 * the axle) and stroke velocity v, opposing the stroke velocity (erratum 3); its partials in
 * v and in the normal load in *d_velocity and *d_load when not NULL (in the load 0 at a load
 * of 0, where |N| has no slope). */
double strut_bending_friction(const struct strut *s, double normal_load, double velocity,
                              double *d_velocity, double *d_load);

/* Air-spring force alone (N) and its slope (N/m) in *slope when not NULL. */
double strut_air_force(const struct strut *s, double stroke, double *slope);

/* Work stored in the air spring from S = 0 to stroke (J): the integral of F_a dS. */
double strut_air_energy(const struct strut *s, double stroke);

/* Elastic energy in the limit stops at stroke (J), 1/2 K_l x^2 past either end (Eq. 6). */
double strut_limit_energy(const struct strut *s, double stroke);

/* The stroke at rest with no stroke velocity and no external load: where the air preload is
 * carried by the top-out stop, F_a(S) + F_l(S) = 0 with S <= 0. */
double strut_topout_stroke(const struct strut *s);

/* Frees the tables the strut owns; s may be NULL. */
void strut_free(struct strut *s);

#endif
