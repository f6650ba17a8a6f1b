/* The rig model: the drop rig of Fig. 3 and 5 (Eq. 8-12) carrying the gear of Fig. 4 (Eq.
 * 13-15). The basket (sprung mass M_C) slides on its guides and meets the caps of the
 * lift-simulation actuators through their pads; the actuators' pistons (mass M_L) are pushed up
 * by their air (Eq. 10 and 16); the strut, inclined at the attitude theta, carries the unsprung
 * mass M_U on its axis and, through its fore-aft compliance, normal to it; the wheel turns under
 * the platform's friction. docs/model.md gives the equations and their sign conventions. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "rig.h"
#include "rigmodel.h"

/* States, vertical ones positive down: basket displacement and velocity from its position at
 * tire contact, stroke and its rate, the axle's deflection normal to the strut (forward +) and
 * its rate, the actuator piston's travel down from its top stop and its rate, the wheel speed
 * (rolling forward +). */
enum { YC, VC, S, VS, XN, VN, YL, VL, W, NSTATE };
enum {
    Q_GROUND_CG = DROP_Q_GROUND_CG, /* work of the tire's vertical force along the basket's
                                     * travel */
    Q_STRUT = DROP_Q_STRUT,         /* work of the strut force along the stroke */
    Q_OIL,                          /* dissipated: oil */
    Q_FRICTION,                     /* dissipated: seal and bending friction */
    Q_TIRE_DAMPING,                 /* dissipated: tire damping */
    Q_PAD,      /* absorbed by the pads (their damping, and what a parting pad keeps) */
    Q_GUIDE,    /* dissipated: guide friction */
    Q_FORE_AFT, /* dissipated: fore-aft damping */
    Q_SLIP,     /* dissipated: tire-platform friction, -D v_slip */
    Q_BELT,     /* work on the ground moving at V_L under the axle, D V_L */
    Q_LIFT,     /* work of the lift on the basket */
    NQUAD
};
enum {
    R_CONTACT,         /* tire deflection: contact and lift-off */
    R_TOPOUT,          /* S: full extension */
    R_BOTTOMOUT,       /* S - S_max */
    R_STROKE_VELOCITY, /* S' falling through zero: a maximum of the stroke */
    R_CG_VELOCITY,     /* basket velocity falling through zero: a maximum of its displacement */
    R_AXLE_VELOCITY,   /* deflection rate falling through zero: a maximum of the deflection */
    R_TIRE_PEAK,       /* dV_T/dt in contact */
    R_STRUT_PEAK,      /* dF_s/dt in contact */
    R_PAD,             /* pad compression: the basket meets or leaves the caps (Eq. 8) */
    R_PAD_PULL,        /* pad force through zero while compressed: erratum 4, it never pulls */
    R_UNLOCK,          /* the pad pushes the piston off its top stop */
    R_RELOCK,          /* the piston returns to its top stop */
    R_ACT_BOTTOM,      /* the piston reaches its bottom stop */
    R_SLIP,            /* slip velocity through zero: the wheel is spun up */
    R_DRAG_PEAK,       /* d(D^2)/dt falling through zero while the wheel spins up: the drag
                        * peak (later ones, far smaller, are read off the samples) */
    R_LIFT_PEAK,       /* dF_L/dt through zero during the impact: a maximum or minimum of the
                        * lift (a rate near nought elsewhere would make events of noise) */
    R_LIFT_RISE,       /* the lift reaches its set-point after contact */
    NROOT
};

struct rig_eval {
    double delta, ddelta, dddelta; /* tire deflection, its rate and acceleration */
    double xu_rate;                /* axle horizontal velocity, forward */
    double re, re_slope;           /* rolling radius and d re / d delta */
    double slip_velocity, slip, mu, mu_slope;
    double drag;  /* N, the platform's horizontal force on the tire, forward + */
    double fn;    /* N, fore-aft spring and damper force on the axle (bending load) */
    double strut; /* N, strut force along its axis, bending friction included */
    double bending;
    struct strut_forces s;
    struct tire_forces t;
    double gap, gap_rate, pad_raw, lift;
    double air, air_slope, stop, guide;
    double a_c, a_s, a_n, a_l, a_w;
};

struct rigm {
    struct drop_run run; /* first: the run state the model layer shares */
    const struct rig *rig;
    double m_c, m_u, m_l, inertia;
    double p0;       /* Pa gauge set-point */
    double setpoint; /* N, n p0 pi R^2 (Eq. 16) */
    double cos_t, sin_t;
    double vl, vref; /* m/s: ground speed under the axle, slip-ratio reference */
    double s0, cap_gap;
    double setpoint_slope; /* N/m, the air's stiffness at the set-point (the piston on its stop) */
    double kn, cn, kpad, cpad, kstop;
    int horizontal; /* a horizontal speed, a pre-spin or an attitude: the wheel is dragged */
    /* modes, changed only at restarts */
    int on_ground, pad_contact, locked, spinning, impact, risen;
    double stop_loss;      /* J, lost when the piston lands on its top stop */
    double release_height; /* m, where the run starts above contact */
    double q_end[NQUAD];
    int cached;
    double cache_t, cache_y[NSTATE];
    struct rig_eval cache_e;
};

static void eval_now(const struct rigm *m, const double *y, struct rig_eval *e)
{
    const struct gear *g = m->run.gear;
    const struct rig *rg = m->rig;
    double ct = m->cos_t, st = m->sin_t;
    /* The axle sits at (l0 - S) a + x_n n from the basket, a = (sin th, cos th) along the
     * strut and n = (cos th, -sin th) normal to it (x forward, y down; Eq. 15). */
    e->delta = y[YC] - (y[S] - m->s0) * ct - y[XN] * st;
    e->ddelta = y[VC] - y[VS] * ct - y[VN] * st;
    e->xu_rate = -y[VS] * st + y[VN] * ct;
    tire_eval(&g->tire, e->delta, e->ddelta, &e->t); /* Eq. 5, Eq. 11 with L0 = 0 */
    e->re = rig_rolling_radius(rg, g->tire.radius, e->delta, &e->re_slope);
    /* The contact point's velocity over the platform (Eq. 13's D_T^x opposes it). */
    e->slip_velocity = m->vl + e->xu_rate - y[W] * e->re;
    e->slip = e->slip_velocity / m->vref;
    e->mu = rig_friction(rg, e->slip, &e->mu_slope);
    e->drag = -e->mu * e->t.force;
    e->fn = m->kn * y[XN] + m->cn * y[VN];
    strut_eval(&g->strut, y[S], y[VS], &e->s);
    e->bending = strut_bending_friction(&g->strut, e->fn, y[VS], NULL, NULL);
    e->strut = e->s.total + e->bending;
    /* Eq. 8 with erratum 4: the pads push while compressed and never pull. */
    e->gap = y[YC] - y[YL] - m->cap_gap;
    e->gap_rate = y[VC] - y[VL];
    e->pad_raw = m->kpad * e->gap + m->cpad * e->gap_rate;
    e->lift = e->gap > 0.0 && e->pad_raw > 0.0 ? e->pad_raw : 0.0;
    if (y[YL] == 0.0) /* on its top stop, for most of a drop */
        e->air = m->setpoint, e->air_slope = m->setpoint_slope;
    else
        e->air = rig_air_force(rg, m->p0, y[YL], &e->air_slope);
    double over = y[YL] - rg->actuator.stroke;
    e->stop = over > 0.0 ? m->kstop * over : 0.0;
    e->guide = rg->guide_friction * tanh(y[VC] / rg->guide_velocity);
    /* Eq. 9, with the strut's force along a and the fore-aft force along n (Eq. 13, 15):
     *   M_C y_C'' = M_C g - F_L - F_guide - F_s cos th - F_n sin th
     *   M_U p''   = F_s a - F_n n + (D, M_U g - V_T),  p'' = (0, y_C'') - S'' a + x_n'' n
     *   M_L y_L'' = F_L + M_L g - F_a - F_stop           (held on its top stop while locked)
     *   I_U w'    = -D r_e                                (Eq. 9, 13) */
    double wu = m->m_u * DROP_G - e->t.force;
    e->a_c = DROP_G - (e->lift + e->guide + e->strut * ct + e->fn * st) / m->m_c;
    e->a_s = e->a_c * ct - (e->strut + e->drag * st + wu * ct) / m->m_u;
    e->a_n = e->a_c * st + (-e->fn + e->drag * ct - wu * st) / m->m_u;
    e->a_l = m->locked ? 0.0 : DROP_G + (e->lift - e->air - e->stop) / m->m_l;
    e->a_w = -e->drag * e->re / m->inertia;
    e->dddelta = e->a_c - e->a_s * ct - e->a_n * st;
}

/* The forces at a converged point are asked for by the quadratures and the event functions
 * one after the other: computed once. */
static void eval(struct rigm *m, double t, const double *y, struct rig_eval *e)
{
    if (m->cached && t == m->cache_t && memcmp(y, m->cache_y, sizeof m->cache_y) == 0) {
        *e = m->cache_e;
        return;
    }
    eval_now(m, y, e);
    m->cached = 1;
    m->cache_t = t;
    memcpy(m->cache_y, y, sizeof m->cache_y);
    m->cache_e = *e;
}

static int rhs(double t, const double *y, double *ydot, void *user)
{
    struct rig_eval e;
    eval(user, t, y, &e);
    ydot[YC] = y[VC];
    ydot[VC] = e.a_c;
    ydot[S] = y[VS];
    ydot[VS] = e.a_s;
    ydot[XN] = y[VN];
    ydot[VN] = e.a_n;
    ydot[YL] = ((struct rigm *)user)->locked ? 0.0 : y[VL];
    ydot[VL] = e.a_l;
    ydot[W] = e.a_w;
    for (int i = 0; i < NSTATE; i++)
        if (!isfinite(ydot[i])) return 1;
    return 0;
}

/* d f / d y of rhs, column-major (solver.h), from the same force laws and their slopes: each
 * intermediate of eval_now carries its gradient over the nine states, by the chain rule
 * through Eq. 5 (tire), Eq. 2-4 and 6 (strut), Eq. 4 (bending friction), Eq. 8 (pads), Eq. 9,
 * 13 and 15 (the accelerations), Eq. 16 (actuator air) and the slip curve; docs/model.md
 * writes it out. The branches (contact, pad, stop, lock) are eval_now's own. */
static int rig_jac(double t, const double *y, double *J, void *user)
{
    struct rigm *m = user;
    struct rig_eval e;
    eval(m, t, y, &e);
    const struct rig *rg = m->rig;
    double ct = m->cos_t, st = m->sin_t;
    /* gradients of the deflection, its rate and the axle's forward speed (Eq. 15) */
    double dl[NSTATE] = {[YC] = 1.0, [S] = -ct, [XN] = -st};
    double dr[NSTATE] = {[VC] = 1.0, [VS] = -ct, [VN] = -st};
    double dx[NSTATE] = {[VS] = -st, [VN] = ct};
    /* the fore-aft force and the strut's own force, bending friction included (Eq. 4) */
    double dfn[NSTATE] = {[XN] = m->kn, [VN] = m->cn};
    double bend_v, bend_n;
    strut_bending_friction(&m->run.gear->strut, e.fn, y[VS], &bend_v, &bend_n);
    /* the pads (Eq. 8, erratum 4), the actuator's air (Eq. 16), its bottom stop, the guides */
    int pad = e.gap > 0.0 && e.pad_raw > 0.0;
    double kp = pad ? m->kpad : 0.0, cp = pad ? m->cpad : 0.0;
    double stop = y[YL] - rg->actuator.stroke > 0.0 ? m->kstop : 0.0;
    double th = tanh(y[VC] / rg->guide_velocity);
    double guide = rg->guide_friction * (1.0 - th * th) / rg->guide_velocity;
    double mu_s = e.mu_slope / m->vref;
#define JAC(row, col) J[(col)*NSTATE + (row)]
    memset(J, 0, NSTATE * NSTATE * sizeof *J);
    JAC(YC, VC) = 1.0;
    JAC(S, VS) = 1.0;
    JAC(XN, VN) = 1.0;
    JAC(YL, VL) = m->locked ? 0.0 : 1.0;
    for (int c = 0; c < NSTATE; c++) {
        double ft = e.t.d_deflection * dl[c] + e.t.d_rate * dr[c]; /* Eq. 5 */
        double re = e.re_slope * dl[c];
        double sv = dx[c] - y[W] * re - (c == W ? e.re : 0.0);
        double drag = -(e.mu * ft + e.t.force * mu_s * sv);
        double strut = (c == S ? e.s.d_stroke : 0.0) + (c == VS ? e.s.d_velocity + bend_v : 0.0) +
                       bend_n * dfn[c];
        double lift = kp * ((c == YC) - (c == YL)) + cp * ((c == VC) - (c == VL));
        double ac = -(lift + (c == VC ? guide : 0.0) + strut * ct + dfn[c] * st) / m->m_c;
        JAC(VC, c) = ac;
        JAC(VS, c) = ac * ct - (strut + drag * st - ft * ct) / m->m_u;
        JAC(VN, c) = ac * st + (-dfn[c] + drag * ct + ft * st) / m->m_u;
        if (!m->locked) JAC(VL, c) = (lift - (c == YL ? e.air_slope + stop : 0.0)) / m->m_l;
        JAC(W, c) = -(drag * e.re + e.drag * re) / m->inertia;
    }
#undef JAC
    return 0;
}

static int quad(double t, const double *y, double *qdot, void *user)
{
    struct rigm *m = user;
    struct rig_eval e;
    eval(m, t, y, &e);
    qdot[Q_GROUND_CG] = e.t.force * y[VC];
    qdot[Q_STRUT] = e.strut * y[VS];
    qdot[Q_OIL] = e.s.oil * y[VS];
    qdot[Q_FRICTION] = (e.s.friction + e.bending) * y[VS];
    qdot[Q_TIRE_DAMPING] = (e.t.force - e.t.elastic) * e.ddelta;
    qdot[Q_PAD] = e.lift * e.gap_rate;
    qdot[Q_GUIDE] = e.guide * y[VC];
    qdot[Q_FORE_AFT] = m->cn * y[VN] * y[VN];
    qdot[Q_SLIP] = -e.drag * e.slip_velocity;
    qdot[Q_BELT] = e.drag * m->vl;
    qdot[Q_LIFT] = e.lift * y[VC];
    return 0;
}

static int roots(double t, const double *y, double *g, void *user)
{
    struct rigm *m = user;
    struct rig_eval e;
    eval(m, t, y, &e);
    g[R_CONTACT] = e.delta;
    g[R_TOPOUT] = y[S];
    g[R_BOTTOMOUT] = y[S] - m->run.gear->strut.stroke;
    g[R_STROKE_VELOCITY] = y[VS];
    g[R_CG_VELOCITY] = y[VC];
    g[R_AXLE_VELOCITY] = e.ddelta;
    /* Rates by the chain rule along the motion; constants where a mode rules the event out
     * (modes change only at restarts). */
    g[R_TIRE_PEAK] = m->on_ground ? e.t.d_deflection * e.ddelta + e.t.d_rate * e.dddelta : -1.0;
    g[R_STRUT_PEAK] = m->on_ground ? e.s.d_stroke * y[VS] + e.s.d_velocity * e.a_s : -1.0;
    g[R_PAD] = e.gap;
    g[R_PAD_PULL] = m->pad_contact ? e.pad_raw : 1.0;
    g[R_UNLOCK] = m->locked ? e.lift + m->m_l * DROP_G - e.air : -1.0;
    g[R_RELOCK] = m->locked ? 1.0 : y[YL];
    g[R_ACT_BOTTOM] = y[YL] - m->rig->actuator.stroke;
    g[R_SLIP] = m->spinning ? e.slip_velocity : 1.0;
    if (m->on_ground && m->spinning) {
        double xu_acc = -e.a_s * m->sin_t + e.a_n * m->cos_t;
        double slip_rate = (xu_acc - e.a_w * e.re - y[W] * e.re_slope * e.ddelta) / m->vref;
        double vt_rate = e.t.d_deflection * e.ddelta + e.t.d_rate * e.dddelta;
        double drag_rate = -(e.mu_slope * slip_rate * e.t.force + e.mu * vt_rate);
        g[R_DRAG_PEAK] = e.drag * drag_rate;
    } else {
        g[R_DRAG_PEAK] = -1.0;
    }
    g[R_LIFT_PEAK] = m->pad_contact && m->impact && e.lift > 0.0
                         ? m->kpad * e.gap_rate + m->cpad * (e.a_c - e.a_l)
                         : 1.0;
    g[R_LIFT_RISE] = m->run.contact && !m->risen && m->setpoint > 0.0 ? e.lift - m->setpoint : -1.0;
    return 0;
}

/* Kinetic + gravity + stored energy + what was dissipated or done on the moving ground: the
 * energy balance holds it constant along an exact solution. */
static double energy(const struct rigm *m, const double *y, const double *q,
                     const struct rig_eval *ev)
{
    const struct gear *g = m->run.gear;
    const struct rig *rg = m->rig;
    double over = y[YL] - rg->actuator.stroke;
    double kinetic = 0.5 * m->m_c * y[VC] * y[VC] +
                     0.5 * m->m_u * (ev->xu_rate * ev->xu_rate + ev->ddelta * ev->ddelta) +
                     0.5 * m->m_l * y[VL] * y[VL] + 0.5 * m->inertia * y[W] * y[W];
    double gravity = -DROP_G * (m->m_c * y[YC] + m->m_u * ev->delta + m->m_l * y[YL]);
    double stored = strut_air_energy(&g->strut, y[S]) + strut_limit_energy(&g->strut, y[S]) +
                    tire_energy(&g->tire, ev->delta) + 0.5 * m->kn * y[XN] * y[XN] +
                    rig_air_energy(rg, m->p0, y[YL]) +
                    (over > 0.0 ? 0.5 * m->kstop * over * over : 0.0);
    double spent = q[Q_OIL] + q[Q_FRICTION] + q[Q_TIRE_DAMPING] + q[Q_PAD] + q[Q_GUIDE] +
                   q[Q_FORE_AFT] + q[Q_SLIP] + q[Q_BELT] + m->stop_loss;
    return kinetic + gravity + stored + spent;
}

/* The energy at the start (the model layer's hook). */
static double start_energy(void *model, const double *y, const double *q)
{
    struct rig_eval e;
    eval_now(model, y, &e);
    return energy(model, y, q, &e);
}

/* The lift over its set-point while the impact lasts: from the moment it first reaches the
 * set-point after contact (the pads must be compressed first: that is the rise time) to the
 * first maximum of the basket's displacement. */
static void record_lift(struct rigm *m, double lift)
{
    if (!(m->run.contact && m->impact && m->risen && m->setpoint > 0.0)) return;
    metrics_max(&m->run.r->metrics, METRIC_LIFT_MAX_RATIO, lift / m->setpoint);
    metrics_min(&m->run.r->metrics, METRIC_LIFT_MIN_RATIO, lift / m->setpoint);
}

/* The rig's own maxima (the model layer keeps the shared ones at the samples). */
static void record_own_peaks(struct rigm *m, double t, const double *y, const struct rig_eval *e)
{
    struct metrics *mt = &m->run.r->metrics;
    if (!m->run.contact) return;
    metrics_peak(mt, METRIC_MAX_DRAG_LOAD, METRIC_TIME_MAX_DRAG_LOAD, fabs(e->drag), t);
    metrics_max(mt, METRIC_ACTUATOR_TRAVEL, y[YL]);
    if (m->horizontal) {
        metrics_max(mt, METRIC_MAX_AFT_DEFLECTION, -y[XN]);
        metrics_max(mt, METRIC_MAX_SPRING_BACK, y[XN]);
    }
    record_lift(m, e->lift);
}

static int sample(void *model, double t, const double *y, const double *q, struct drop_sample *s,
                  double *row)
{
    struct rigm *m = model;
    struct rig_eval e;
    eval_now(m, y, &e); /* a sample lies between the solver's points: no cached forces there */
    if (q) {            /* else a run for its history only: no metric */
        memcpy(m->q_end, q, sizeof m->q_end);
        record_own_peaks(m, t, y, &e);
    }
    *s = (struct drop_sample){.energy = q ? energy(m, y, q, &e) : 0.0,
                              .cg = y[YC],
                              .stroke = y[S],
                              .deflection = e.delta > 0.0 ? e.delta : 0.0,
                              .cg_velocity = y[VC],
                              .axle_velocity = e.ddelta,
                              .air = e.s.air,
                              .oil = e.s.oil,
                              .friction = e.s.friction + e.bending,
                              .limit = e.s.limit,
                              .strut = e.strut,
                              .tire = e.t.force,
                              .lift = e.lift,
                              .cg_acceleration = e.a_c,
                              .axle_acceleration = e.dddelta,
                              .still = y[VL]}; /* the piston at rest too; the wheel may roll */
    if (row) {
        row[DROP_CH_PISTON_TRAVEL] = y[YL];
        row[DROP_CH_ACTUATOR_PRESSURE] = e.air / rig_piston_area(m->rig); /* Eq. 16 */
        row[DROP_CH_DRAG_FORCE] = -e.drag; /* the platform's drag channel: rearward + */
        row[DROP_CH_WHEEL_SPEED] = y[W];
        row[DROP_CH_SLIP] = e.slip;
        row[DROP_CH_FORE_AFT_DEFLECTION] = y[XN];
        row[DROP_CH_CG_ACCELERATION] = e.a_c;
        row[DROP_CH_AXLE_ACCELERATION] = e.dddelta;
    }
    return 0;
}

/* Sets the modes from the state at a restart (or the start): which contacts hold, whether the
 * piston is on its top stop. y may be changed (a piston landing on its stop stops there).
 * Returns 1 when a mode changed. */
static int update_modes(struct rigm *m, double *y)
{
    struct rig_eval e;
    int changed = 0;
    eval_now(m, y, &e);
    int on = e.delta > 0.0 || (e.delta == 0.0 && e.ddelta > 0.0);
    int pad = e.gap > 0.0 || (e.gap == 0.0 && e.gap_rate > 0.0);
    if (on != m->on_ground || pad != m->pad_contact) changed = 1;
    m->on_ground = on;
    m->pad_contact = pad;
    if (!m->locked && y[YL] <= 0.0 && y[VL] < 0.0) {
        /* the piston lands on its top stop and stays: an inelastic stop */
        m->stop_loss += 0.5 * m->m_l * y[VL] * y[VL];
        y[YL] = 0.0;
        y[VL] = 0.0;
        m->locked = 1;
        changed = 1;
        eval_now(m, y, &e);
    }
    if (m->locked && e.lift + m->m_l * DROP_G - e.air > 0.0) {
        m->locked = 0;
        changed = 1;
    }
    m->cached = 0;
    return changed;
}

static void record_contact(struct rigm *m, double t, const double *y, const double *q)
{
    struct rig_eval e;
    struct metrics *mt = &m->run.r->metrics;
    eval_now(m, y, &e);
    drop_run_touchdown(&m->run, t, e.ddelta, q);
    m->impact = 1;
    mt->v[METRIC_LIFT_CONTACT] = e.lift;
    if (m->setpoint > 0.0 && e.lift >= m->setpoint) { /* the caps were met before: risen */
        m->risen = 1;
        mt->v[METRIC_LIFT_RISE_TIME] = 0.0;
    }
}

static int on_event(void *model, struct solver *sv, double t, const double *y_in, const double *q,
                    const int *rt)
{
    struct rigm *m = model;
    struct metrics *mt = &m->run.r->metrics;
    struct rig_eval e;
    double y[NSTATE];
    memcpy(y, y_in, sizeof y);
    eval_now(m, y, &e);
    int restart = rt[R_CONTACT] || rt[R_TOPOUT] || rt[R_BOTTOMOUT] || rt[R_PAD] || rt[R_PAD_PULL] ||
                  rt[R_UNLOCK] || rt[R_RELOCK] || rt[R_ACT_BOTTOM];
    if (rt[R_CONTACT] > 0 && !m->run.contact) record_contact(m, t, y, q);
    if (rt[R_CONTACT] < 0) drop_run_liftoff(&m->run, y[YC]);
    if (m->run.contact) {
        drop_run_peaks(&m->run, t, y[S], e.t.force, e.strut, e.delta > 0.0 ? e.delta : 0.0);
        record_own_peaks(m, t, y, &e);
        if (rt[R_CG_VELOCITY] < 0) {
            drop_run_max_cg(&m->run, y[YC], t, q);
            restart |= m->impact; /* the lift-peak event ends with it */
            m->impact = 0;        /* the energy-absorbing stroke is over */
        }
    }
    if (rt[R_LIFT_RISE] > 0 && m->run.contact && !m->risen) {
        m->risen = 1;
        mt->v[METRIC_LIFT_RISE_TIME] = t - m->run.t_contact;
        record_lift(m, e.lift); /* no restart: no event function depends on the rise */
    }
    if (rt[R_SLIP] && m->spinning && m->run.contact) {
        mt->v[METRIC_SPIN_UP_TIME] = t - m->run.t_contact;
        m->spinning = 0;
        restart = 1;
    }
    if (rt[R_UNLOCK] > 0) {
        m->locked = 0;
        m->cached = 0;
    }
    if (update_modes(m, y)) restart = 1;
    if (restart && solver_restart(sv, t, y, q, m->run.r->message, sizeof m->run.r->message))
        return -1;
    return 0;
}

static void fail(struct drop_result *r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->message, sizeof r->message, fmt, ap);
    va_end(ap);
    r->failed = 1;
}

/* The start: the start height above contact (a simulated fall), or (from touchdown) far
 * enough above the caps when the basket meets them first. The speed there is the free fall's that
 * reaches the sink speed at contact; guide friction and an early lift then show in the sink speed
 * the run reaches. */
static int start(void *model, const struct drop_condition *c, double *y, double *atol,
                 double *height)
{
    struct rigm *m = model;
    const struct gear *g = m->run.gear;
    double h = m->run.o->start_height; /* 0: at touchdown, as every run but a simulated fall */
    if (h == 0.0 && m->rig->actuator.cap_gap < 0.0) h = -m->rig->actuator.cap_gap + 1e-3;
    y[YC] = -h;
    y[VC] = drop_start_speed(c, h);
    y[S] = m->s0;
    /* Eq. 14 in the landing frame: the ground passes under the axle at V_L and the wheel turns
     * at the pre-spin's share of the rolling speed. On the rig the platform stands still and
     * the wheel is spun backwards by V_L / R more; the slip, and so everything, is the same. */
    y[W] = m->rig->prespin * c->horizontal_speed / g->tire.radius;
    m->locked = 1;
    update_modes(m, y);
    m->spinning = m->horizontal && (m->vl - y[W] * g->tire.radius) != 0.0;
    if (h == 0.0) {
        record_contact(m, 0.0, y, NULL);
        m->on_ground = 1;
    }
    double rtol = m->run.o->rtol;
    for (int i = 0; i < NSTATE; i++)
        atol[i] = (i % 2 == 0 ? 0.1 : 1.0) * rtol; /* 0.1 m of travel, 1 m/s of speed */
    atol[W] = 10.0 * rtol;                         /* 10 rad/s of wheel speed */
    m->release_height = h;
    *height = h;
    return 0;
}

static void finish(void *model, struct metrics *mt)
{
    struct rigm *m = model;
    mt->v[METRIC_LIFT] = m->setpoint;
    mt->v[METRIC_LIFT_PRESSURE] = m->p0;
    mt->v[METRIC_LIFT_SETPOINT_RATIO] = m->setpoint / m->run.weight;
    mt->v[METRIC_RELEASE_HEIGHT] = m->release_height;
    mt->v[METRIC_PLATFORM_FRICTION_WORK] = m->q_end[Q_SLIP];
    mt->v[METRIC_GUIDE_FRICTION_WORK] = m->q_end[Q_GUIDE];
    if (!m->horizontal) mt->v[METRIC_MAX_DRAG_LOAD] = mt->v[METRIC_TIME_MAX_DRAG_LOAD] = NAN;
}

static int run_rig(const struct gear *g, const struct rig *rig, const struct drop_condition *c,
                   const struct drop_options *o, struct drop_result *r)
{
    /* a lift law: refused by drop_run, the rig's lift being its actuators' */
    const struct rig_actuator *a = &rig->actuator;
    struct rigm m = {.run = {.ops = &drop_model_rig,
                             .gear = g,
                             .o = o,
                             .r = r,
                             .drop_mass = g->sprung_mass + g->unsprung_mass,
                             .weight = (g->sprung_mass + g->unsprung_mass) * DROP_G},
                     .rig = rig};
    m.m_c = g->sprung_mass;
    m.m_u = g->unsprung_mass;
    m.m_l = a->count * a->rod_mass;
    m.inertia = rig->wheel_inertia;
    m.p0 = rig_setpoint_pressure(rig, c->lift_ratio, m.run.weight);
    m.setpoint = rig_air_force(rig, m.p0, 0.0, &m.setpoint_slope);
    m.cos_t = cos(c->attitude);
    m.sin_t = sin(c->attitude);
    m.vl = c->horizontal_speed;
    m.vref = fmax(c->horizontal_speed, 1.0);
    m.s0 = strut_topout_stroke(&g->strut);
    m.cap_gap = a->cap_gap;
    m.kn = g->strut.fore_aft.stiffness;
    m.cn = g->strut.fore_aft.damping;
    m.kpad = a->count * a->pad_stiffness;
    m.cpad = a->count * a->pad_damping;
    m.kstop = a->count * a->stop_stiffness;
    m.horizontal = c->horizontal_speed > 0.0 || c->attitude != 0.0;
    if (m.horizontal && !(m.kn > 0.0)) {
        fail(r,
             "gear '%s' has no strut.fore_aft.stiffness (N/m): the rig model needs it for a "
             "horizontal speed (here %g m/s) or an attitude (here %g rad)",
             g->name, c->horizontal_speed, c->attitude);
        return -1;
    }
    if (rig->basket_mass > g->sprung_mass) {
        fail(r,
             "sprung mass %g kg is below the rig's basket and fixture, %g kg: the rig cannot drop "
             "so light a body",
             g->sprung_mass, rig->basket_mass);
        return -1;
    }
    if (o->start_height > 0.0 && o->start_height < -a->cap_gap) {
        fail(r,
             "start height = %g m: the basket meets the actuator caps %g m above contact "
             "(actuator.cap_gap = %g m) and would start on compressed pads; start it from "
             "%g m or higher, or give no height (the run then starts 1 mm above the caps)",
             o->start_height, -a->cap_gap, a->cap_gap, -a->cap_gap);
        return -1;
    }
    return drop_model_integrate(&m.run, c);
}

_Static_assert(NSTATE <= DROP_MAX_STATES && NQUAD <= DROP_MAX_QUADS && NROOT <= DROP_MAX_ROOTS,
               "the rig model outgrows model.h's limits");

const struct drop_model_ops drop_model_rig = {
    .name = "rig",
    .label = "Drop simulation",
    .takes_rig = 1,
    .takes_attitude = 1,
    .n = NSTATE,
    .nq = NQUAD,
    .nroot = NROOT,
    .nch = DROP_NCH_RIG,
    .q_lift = Q_LIFT,
    .run = run_rig,
    .start = start,
    .rhs = rhs,
    .jac = rig_jac,
    .quad = quad,
    .roots = roots,
    .energy = start_energy,
    .sample = sample,
    .event = on_event,
    .finish = finish,
};
