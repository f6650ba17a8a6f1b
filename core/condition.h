/* condition: what a drop is run at (the condition, as a test plan and the store hold it) and
 * how it is run (the options), with the one check of each that the CLI and the campaign
 * library both call.
 *
 * Who derives what: whoever builds a condition (droptest.condition in a campaign script,
 * `droptest simulate`, a bench test from its record) gives the sink speed at contact and the
 * release height, deriving the one not given by free fall (drop_condition_fall_speed and
 * drop_condition_fall_height). From there on nothing is derived again: the models, the
 * calibration and the store take the condition as it is, and the drop mass it names. */
#ifndef DROPTEST_CONDITION_H
#define DROPTEST_CONDITION_H

#include <stddef.h>

#include "gear.h"

/* Standard gravity, m/s2. */
#define DROP_G 9.80665

struct drop_condition {
    /* m/s, the vertical speed at contact: the figure a test plan gives (14 CFR 23.725). Every
     * model run starts at touchdown with it (Eq. 12); 0 places the gear on the ground. */
    double sink_speed;
    double lift_ratio; /* N, lift over weight, 0 to 1 (Eq. 10) */
    /* m, the release height of the drop test: the free-fall height above contact from which
     * the rig reaches the sink speed, h = V^2 / (2 g (1 - mu)) with mu the guides' friction as
     * a fraction of the drop weight (V^2 / 2 g without friction; a bench test stores the
     * height it measured). A figure of the plan, stored with the condition: the models start
     * at touchdown whatever it is, so that one stored condition is one run. (A run that
     * simulates the fall itself, as the virtual bench does, says so in drop_options.) */
    double release_height;
    /* kg, the mass dropped, M1 + M2; 0: the gear's. The unsprung mass stays the gear's and the
     * sprung mass takes the difference (drop_condition_gear); the models apply it. */
    double drop_mass;
    double attitude;         /* rad, theta of Eq. 15: the strut's pitch from vertical, axle
                              * forward positive; the vertical models take 0 only */
    double horizontal_speed; /* m/s, V_L of Eq. 12/14: the landing's horizontal speed; the
                              * vertical models ignore it */
};

/* Checks a condition's ranges: the parameter, its value, unit and the expected range on
 * failure. Returns 0 or -1 with err. */
int drop_condition_check(const struct drop_condition *c, char *err, size_t errlen);

/* The sink speed a free fall from h reaches with guide friction mu (a fraction of the drop
 * weight, 0 to below 1): V = sqrt(2 g h (1 - mu)), energy balance over the fall. */
double drop_condition_fall_speed(double h, double mu);

/* The release height that reaches sink speed v with guide friction mu: h = v^2 / (2 g (1 - mu)),
 * the inverse of drop_condition_fall_speed. */
double drop_condition_fall_height(double v, double mu);

/* The mass the condition drops: its drop_mass, or the gear's M1 + M2 when it names none. */
double drop_condition_mass(const struct drop_condition *c, const struct gear *g);

/* The gear as the condition drops it into *out (a shallow copy of *g: it owns nothing, do not
 * free it): the sprung mass is the drop mass less the unsprung mass. Returns 0, or -1 with err
 * when the drop mass is not above the unsprung mass. */
int drop_condition_gear(const struct gear *g, const struct drop_condition *c, struct gear *out,
                        char *err, size_t errlen);

struct drop_probe; /* model.h: a look inside a run, for the models' tests */

struct drop_options {
    double duration;        /* s, time limit from the start */
    double rate;            /* Hz, time-history samples */
    double rtol;            /* relative tolerance; absolute ones scale with it */
    double max_step;        /* s, largest solver step */
    double settle_velocity; /* m/s: settled when both masses move slower, and hardly accelerate */
    /* m, 0: the run starts at touchdown (every campaign's and `simulate`'s run). Above 0: the
     * run simulates the fall too, starting this far above contact at the speed whose free fall
     * reaches the condition's sink speed at contact (at rest when that is 0): the virtual
     * bench's drop, whose guide friction and early lift then show in the speed it reaches. */
    double start_height;
    int keep_history; /* 0: metrics only; 1: metrics and history; DROP_HISTORY_ONLY */
    /* Optional lift law: the lift ratio N at time t after touchdown, in place of the constant
     * condition's. Called from the right-hand side: it must not longjmp; on failure it sets
     * *failed, writes why into message (400 bytes) and the run fails with it. */
    double (*lift_law)(void *user, double t, int *failed, char *message);
    void *lift_user;
    const struct drop_probe *probe; /* tests only (model.h); NULL in every run */
};

/* keep_history for a run only its history is read from (the virtual rig's truth): the samples
 * take no metric (no energy balance, maxima or quadratures interpolated there) and the run
 * leaves every metric NaN; the same history, bit for bit, in the same steps. */
#define DROP_HISTORY_ONLY 2

/* The defaults: 1 s, 1 kHz, rtol 1e-6, 5 ms steps at most, settled below 1 mm/s, from
 * touchdown, history, constant lift, no probe. */
void drop_options_default(struct drop_options *o);

/* Checks the options a user sets (rtol, duration, rate, max_step, start_height): the
 * parameter, its value, unit and the expected range on failure. Returns 0 or -1 with err. */
int drop_options_check(const struct drop_options *o, char *err, size_t errlen);

#endif
