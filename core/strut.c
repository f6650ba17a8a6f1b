#include "strut.h"

#include <math.h>

/* Air-chamber volume ratio V/V0 = 1 - A_a S / V0 (Eq. 2), kept positive: past the structural
 * stroke the limit stop (Eq. 6) carries the load long before the ratio could reach zero. */
static double volume_ratio(const struct strut_air *a, double stroke)
{
    double r = 1.0 - a->area * stroke / a->volume;
    return r > 1e-6 ? r : 1e-6;
}

double strut_air_force(const struct strut *s, double stroke, double *slope)
{
    const struct strut_air *a = &s->air;
    if (a->model == STRUT_AIR_CURVE) return table_eval(&a->curve, stroke, slope);
    /* Eq. 2: F_a = A_a [P_a0 / (1 - A_a S / V0)^n - P_atm] */
    double r = volume_ratio(a, stroke);
    double p = a->pressure * pow(r, -a->polytropic);
    if (slope) *slope = a->area * a->polytropic * p / r * (a->area / a->volume);
    return a->area * (p - STRUT_P_ATM);
}

double strut_air_energy(const struct strut *s, double stroke)
{
    const struct strut_air *a = &s->air;
    if (a->model == STRUT_AIR_CURVE)
        return table_integral(&a->curve, stroke) - table_integral(&a->curve, 0.0);
    /* Integral of Eq. 2 from 0 to S: P_a0 V0 / (n - 1) [(V/V0)^(1-n) - 1] - A_a P_atm S,
     * and -P_a0 V0 ln(V/V0) - A_a P_atm S for the isothermal n = 1. */
    double r = volume_ratio(a, stroke), n = a->polytropic;
    double gas = fabs(n - 1.0) < 1e-12
                     ? -a->pressure * a->volume * log(r)
                     : a->pressure * a->volume / (n - 1.0) * (pow(r, 1.0 - n) - 1.0);
    return gas - a->area * STRUT_P_ATM * stroke;
}

/* Eq. 6: K_l S below full extension, K_l (S - S_max) past the structural stroke. */
static double limit_force(const struct strut *s, double stroke, double *slope)
{
    if (stroke < 0.0) {
        *slope = s->limit_stiffness;
        return s->limit_stiffness * stroke;
    }
    if (stroke > s->stroke) {
        *slope = s->limit_stiffness;
        return s->limit_stiffness * (stroke - s->stroke);
    }
    *slope = 0.0;
    return 0.0;
}

double strut_limit_energy(const struct strut *s, double stroke)
{
    double x = stroke < 0.0 ? stroke : stroke > s->stroke ? stroke - s->stroke : 0.0;
    return 0.5 * s->limit_stiffness * x * x;
}

/* The orifice coefficient rho A^3 / (2 C^2 A_o^2) of one term of Eq. 3: the pressure drop of
 * the flow A S' through an orifice of area A_o times the chamber area A. */
static double orifice_coefficient(double density, double area, double cd, double orifice)
{
    return density * area * area * area / (2.0 * cd * cd * orifice * orifice);
}

static void oil_force(const struct strut_oil *o, double stroke, double v, double *force,
                      double *d_stroke, double *d_velocity)
{
    *force = *d_stroke = *d_velocity = 0.0;
    if (!o->present) return;
    /* Main chamber, both directions; a metering pin makes A_d a function of stroke. */
    double ad = o->main.orifice_area, ad_slope = 0.0;
    if (o->main.pin.n) ad = table_eval(&o->main.pin, stroke, &ad_slope);
    double k = orifice_coefficient(o->density, o->main_piston_area, o->main_cd, ad);
    double k_stroke = -2.0 * k * ad_slope / ad;
    /* Return chamber (erratum 1): its own area and orifice, which a one-way valve makes
     * different in compression and in rebound. An orifice of 0 means the valve is open. */
    if (o->has_rebound) {
        double ads = v < 0.0 ? o->rebound_orifice_area : o->rebound_compression_orifice_area;
        if (ads > 0.0)
            k += orifice_coefficient(o->density, o->rebound_piston_area, o->rebound_cd, ads);
    }
    /* Eq. 3 with Sng the sign function: F_h = k S'|S'| opposes the stroke velocity. */
    double vv = v * fabs(v);
    *force = k * vv;
    *d_stroke = k_stroke * vv;
    *d_velocity = 2.0 * k * fabs(v);
}

void strut_eval(const struct strut *s, double stroke, double velocity, struct strut_forces *f)
{
    double air_slope, limit_slope, oil_ds, oil_dv;
    f->air = strut_air_force(s, stroke, &air_slope);
    oil_force(&s->oil, stroke, velocity, &f->oil, &oil_ds, &oil_dv);
    f->limit = limit_force(s, stroke, &limit_slope);

    /* Eq. 4, erratum 3: seal friction proportional to the air-spring force, opposing the
     * stroke velocity. sign(S') is regularised as tanh(S'/v_eps) so that the right-hand side
     * stays smooth through every stroke reversal; v_eps is strut.friction.velocity. */
    double th = tanh(velocity / s->friction.velocity);
    double mag = s->friction.seal * fabs(f->air);
    f->friction = mag * th;
    double fric_ds = s->friction.seal * (f->air < 0.0 ? -air_slope : air_slope) * th;
    double fric_dv = mag * (1.0 - th * th) / s->friction.velocity;

    f->total = f->air + f->oil + f->friction + f->limit;
    f->d_stroke = air_slope + oil_ds + fric_ds + limit_slope;
    f->d_velocity = oil_dv + fric_dv;
}

double strut_bending_friction(const struct strut *s, double normal_load, double velocity,
                              double *d_velocity, double *d_load)
{
    /* Eq. 4, erratum 3: F_fc = mu_b |N| sign(S'), the sign regularised as for seal friction.
     * The normal load is the bending load at the axle; the bearings' lever ratio is folded into
     * mu_b (docs/gear-file.md). */
    double mag = s->friction.bending * fabs(normal_load);
    /* no load (a vertical drop) and no d_load asked for: mag th is a zero of S''s sign, exactly */
    double th = mag == 0.0 && !d_load && !isnan(velocity) ? copysign(0.0, velocity)
                                                          : tanh(velocity / s->friction.velocity);
    if (d_velocity) *d_velocity = mag * (1.0 - th * th) / s->friction.velocity;
    /* d|N|/dN = sign N; at N = 0, where a vertical drop holds it, |N| has no slope and the
     * mean of its two sides, 0, is taken */
    if (d_load) *d_load = s->friction.bending * ((normal_load > 0.0) - (normal_load < 0.0)) * th;
    return mag * th;
}

double strut_topout_stroke(const struct strut *s)
{
    /* Newton on F_a(S) + K_l S = 0 from S = 0; K_l dominates the slope, so it converges in a
     * few steps. */
    double slope, f0 = strut_air_force(s, 0.0, &slope);
    if (f0 <= 0.0) return 0.0;
    double x = 0.0;
    for (int i = 0; i < 50; i++) {
        double f = strut_air_force(s, x, &slope) + s->limit_stiffness * x;
        double dx = -f / (slope + s->limit_stiffness);
        x += dx;
        if (fabs(dx) < 1e-15) break;
    }
    return x;
}

void strut_free(struct strut *s)
{
    if (!s) return;
    table_free(&s->air.curve);
    table_free(&s->oil.main.pin);
}
