#include "drop.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "rigmodel.h"

const struct drop_channel_info drop_channels[DROP_NCHANNELS] = {
    [DROP_CH_TIME] = {"time", "s", "time from the start of the run"},
    [DROP_CH_CG_DISPLACEMENT] = {"cg_displacement", "m",
                                 "sprung-mass (CG) displacement, down from touchdown"},
    [DROP_CH_STROKE] = {"stroke", "m", "shock-absorber stroke S, from full extension"},
    [DROP_CH_TIRE_DEFLECTION] = {"tire_deflection", "m", "tire deflection delta"},
    [DROP_CH_CG_VELOCITY] = {"cg_velocity", "m/s", "sprung-mass velocity, down"},
    [DROP_CH_AXLE_VELOCITY] = {"axle_velocity", "m/s", "unsprung-mass velocity, down"},
    [DROP_CH_AIR_FORCE] = {"air_force", "N", "air-spring force F_a (Eq. 2)"},
    [DROP_CH_OIL_FORCE] = {"oil_force", "N", "oil damping force F_h (Eq. 3)"},
    [DROP_CH_FRICTION_FORCE] = {"friction_force", "N", "strut friction F_f (Eq. 4)"},
    [DROP_CH_LIMIT_FORCE] = {"limit_force", "N", "stroke-limit force F_l (Eq. 6)"},
    [DROP_CH_STRUT_FORCE] = {"strut_force", "N", "strut force F_a + F_h + F_f + F_l"},
    [DROP_CH_TIRE_FORCE] = {"tire_force", "N", "tire vertical force F_t (Eq. 5)"},
    [DROP_CH_LIFT] = {"lift", "N", "lift on the sprung mass (the rig: pad force F_L, Eq. 8)"},
    [DROP_CH_PISTON_TRAVEL] = {"piston_travel", "m",
                               "lift-actuator piston travel y_L, down from its top stop"},
    [DROP_CH_ACTUATOR_PRESSURE] = {"actuator_pressure", "Pa",
                                   "lift-actuator gauge pressure p (Eq. 16)"},
    [DROP_CH_DRAG_FORCE] = {"drag_force", "N",
                            "platform drag force on the tire D, rearward positive"},
    [DROP_CH_WHEEL_SPEED] = {"wheel_speed", "rad/s", "wheel speed omega, rolling forward"},
    [DROP_CH_SLIP] = {"slip", "1", "tire-platform slip ratio"},
    [DROP_CH_FORE_AFT_DEFLECTION] = {"fore_aft_deflection", "m",
                                     "axle deflection normal to the strut, forward positive"},
    [DROP_CH_CG_ACCELERATION] = {"cg_acceleration", "m/s2", "sprung-mass acceleration, down"},
    [DROP_CH_AXLE_ACCELERATION] = {"axle_acceleration", "m/s2", "axle vertical acceleration, down"},
    [DROP_CH_ATTITUDE] = {"attitude", "rad", "drop body's pitch, theta of Eq. 15 (a bench's)"},
};

int drop_history_channel(const struct drop_history *h, int k)
{
    return h->map ? h->map[k] : k;
}

int drop_history_column(const struct drop_history *h, int ch)
{
    for (int k = 0; k < h->nch; k++)
        if (drop_history_channel(h, k) == ch) return k;
    return -1;
}

double *drop_history_append(struct drop_history *h)
{
    if (h->n == h->cap) {
        size_t cap = h->cap ? 2 * h->cap : 1024;
        double *d = realloc(h->data, cap * (size_t)h->nch * sizeof *d);
        if (!d) return NULL;
        h->data = d;
        h->cap = cap;
    }
    return h->data + h->n++ * (size_t)h->nch;
}

void drop_history_reserve(struct drop_history *h, const struct drop_options *o)
{
    if (!o->keep_history) return;
    size_t rows = (size_t)floor(o->duration * o->rate + 1e-9) + 1;
    h->data = malloc(rows * (size_t)h->nch * sizeof *h->data);
    h->cap = h->data ? rows : 0;
}

void drop_result_free(struct drop_result *r)
{
    if (!r) return;
    free(r->history.data);
    r->history.data = NULL;
    r->history.n = r->history.cap = 0;
}

/* ---- the two-mass model, Eq. 1-7 ---------------------------------------------------------- */

/* States: CG (sprung-mass) displacement and velocity, stroke and stroke velocity, x down.
 * The stroke is a state of its own, not x1 - x2: the events on S and S' must not lose their
 * zero to cancellation between two nearly equal displacements or velocities. */
enum { X1, V1, S, VS, NSTATE };
enum {
    Q_GROUND_CG = DROP_Q_GROUND_CG,
    Q_STRUT = DROP_Q_STRUT,
    Q_OIL,
    Q_FRICTION,
    Q_TIRE_DAMPING,
    Q_LIFT,
    NQUAD
};
enum {
    R_CONTACT,         /* x2: the tire touches (rising) or leaves (falling) the platform */
    R_TOPOUT,          /* S: the strut leaves or reaches full extension */
    R_BOTTOMOUT,       /* S - S_max: the strut reaches or leaves its structural stroke */
    R_STROKE_VELOCITY, /* S': falling through zero, a maximum of the stroke */
    R_CG_VELOCITY,     /* x1': falling through zero, a maximum of the CG displacement */
    R_AXLE_VELOCITY,   /* x2': falling through zero, a maximum of the tire deflection */
    R_TIRE_PEAK,       /* dF_t/dt in contact: falling through zero, a tire-force peak */
    R_STRUT_PEAK,      /* dF_s/dt in contact: falling through zero, a strut-force peak */
    NROOT
};

struct twomass_eval {
    double stroke, velocity, x2, v2, lift, a1, a2;
    struct strut_forces s;
    struct tire_forces t;
};

struct twomass {
    struct drop_run run; /* first: the run state the model layer shares */
    double m1, m2;       /* kg: the gear's, or the effective sprung mass of the reduced-mass drop */
    double lift;         /* N, L of Eq. 7 once on */
    int lift_on;         /* lift acts from touchdown */
    int on_ground;       /* the tire touches the platform: set and cleared by the contact events */
    double s0;           /* m, the stroke at rest on the top-out stop */
    int law_failed;      /* the lift law failed: the right-hand side reports it to CVODE */
    char law_message[400];
    /* the last evaluation, reused at the same (t, y, lift) */
    int cached, cache_lift_on;
    double cache_t, cache_y[4];
    struct twomass_eval cache_e;
};

static void twomass_eval_now(struct twomass *m, double t, const double *y, struct twomass_eval *e);

/* CVODE asks for the quadratures and the event functions at the same converged point, one
 * after the other: the forces there are computed once. */
static void twomass_eval(struct twomass *m, double t, const double *y, struct twomass_eval *e)
{
    if (m->cached && t == m->cache_t && m->lift_on == m->cache_lift_on &&
        memcmp(y, m->cache_y, sizeof m->cache_y) == 0) {
        *e = m->cache_e;
        return;
    }
    twomass_eval_now(m, t, y, e);
    m->cached = 1;
    m->cache_t = t;
    m->cache_lift_on = m->lift_on;
    memcpy(m->cache_y, y, sizeof m->cache_y);
    m->cache_e = *e;
}

static void twomass_eval_now(struct twomass *m, double t, const double *y, struct twomass_eval *e)
{
    e->stroke = y[S];
    e->velocity = y[VS];
    e->x2 = y[X1] - y[S];
    e->v2 = y[V1] - y[VS];
    const struct drop_options *o = m->run.o;
    strut_eval(&m->run.gear->strut, e->stroke, e->velocity, &e->s);
    /* Eq. 11 with L0 = 0: the tire deflection is the axle travel x2 past contact. */
    tire_eval(&m->run.gear->tire, e->x2, e->v2, &e->t);
    e->lift = m->lift_on ? m->lift : 0.0;
    if (m->lift_on && o->lift_law) {
        /* a user lift law: N(t) (M1 + M2) g, t from touchdown (Eq. 7 with N a function) */
        int failed = 0;
        double since = t - m->run.t_contact;
        double n = o->lift_law(o->lift_user, since, &failed, m->law_message);
        if (failed || !isfinite(n)) {
            if (!failed)
                snprintf(m->law_message, sizeof m->law_message,
                         "the lift law returned %g at t = %g s, not a number", n, since);
            m->law_failed = 1;
            n = 0.0;
        }
        e->lift = n * m->run.weight;
    }
    /* Eq. 1 with erratum 2, x down: the strut force F_a + F_h + F_f + F_l pushes the masses
     * apart, the lift pushes the sprung mass up, the tire the unsprung mass.
     *   M1 x1'' = M1 g - L - F_strut
     *   M2 x2'' = M2 g - F_t + F_strut */
    e->a1 = DROP_G - (e->lift + e->s.total) / m->m1;
    e->a2 = DROP_G + (e->s.total - e->t.force) / m->m2;
}

static int twomass_rhs(double t, const double *y, double *ydot, void *user)
{
    struct twomass *m = user;
    struct twomass_eval e;
    twomass_eval(user, t, y, &e);
    ydot[X1] = y[V1];
    ydot[V1] = e.a1;
    ydot[S] = y[VS];
    ydot[VS] = e.a1 - e.a2;
    if (m->law_failed) return -1; /* fatal: the run fails with the law's message */
    return isfinite(e.a1) && isfinite(e.a2) ? 0 : 1;
}

static int twomass_jac(double t, const double *y, double *J, void *user)
{
    struct twomass *m = user;
    struct twomass_eval e;
    twomass_eval(m, t, y, &e);
    double fs = e.s.d_stroke, fv = e.s.d_velocity; /* partials of F_strut in S and S' */
    double td = e.t.d_deflection, tv = e.t.d_rate; /* partials of F_t in delta and delta' */
#define JAC(row, col) J[(col)*NSTATE + (row)]
    memset(J, 0, NSTATE * NSTATE * sizeof *J);
    /* a1 depends on S, S'; a2 on S, S' and, through delta = x1 - S, delta' = x1' - S', on
     * x1, x1'. */
    double a1[NSTATE] = {0.0, 0.0, -fs / m->m1, -fv / m->m1};
    double a2[NSTATE] = {-td / m->m2, -tv / m->m2, (fs + td) / m->m2, (fv + tv) / m->m2};
    JAC(X1, V1) = 1.0;
    JAC(S, VS) = 1.0;
    for (int c = 0; c < NSTATE; c++) {
        JAC(V1, c) = a1[c];
        JAC(VS, c) = a1[c] - a2[c];
    }
#undef JAC
    return 0;
}

static int twomass_quad(double t, const double *y, double *qdot, void *user)
{
    struct twomass_eval e;
    twomass_eval(user, t, y, &e);
    qdot[Q_GROUND_CG] = e.t.force * y[V1];  /* work of the ground force along the CG travel */
    qdot[Q_STRUT] = e.s.total * e.velocity; /* work of the strut force along the stroke */
    qdot[Q_OIL] = e.s.oil * e.velocity;
    qdot[Q_FRICTION] = e.s.friction * e.velocity;
    qdot[Q_TIRE_DAMPING] = (e.t.force - e.t.elastic) * e.v2;
    qdot[Q_LIFT] = e.lift * y[V1];
    return 0;
}

static int twomass_roots(double t, const double *y, double *g, void *user)
{
    struct twomass *m = user;
    struct twomass_eval e;
    twomass_eval(m, t, y, &e);
    int contact = m->on_ground;
    g[R_CONTACT] = e.x2;
    g[R_TOPOUT] = e.stroke;
    g[R_BOTTOMOUT] = e.stroke - m->run.gear->strut.stroke;
    g[R_STROKE_VELOCITY] = e.velocity;
    g[R_CG_VELOCITY] = y[V1];
    g[R_AXLE_VELOCITY] = e.v2;
    /* Rates of the forces by the chain rule along the motion; -1 off the ground (the flag
     * changes only at a restart), so that only a fall through zero in contact is a peak. */
    g[R_TIRE_PEAK] = contact ? e.t.d_deflection * e.v2 + e.t.d_rate * e.a2 : -1.0;
    g[R_STRUT_PEAK] = contact ? e.s.d_stroke * e.velocity + e.s.d_velocity * (e.a1 - e.a2) : -1.0;
    return 0;
}

/* Kinetic + gravity + stored elastic energy + what has been dissipated or done against the
 * lift. It stays constant along an exact solution: the energy balance. */
static double twomass_energy(void *model, const double *y, const double *q)
{
    const struct twomass *m = model;
    const struct gear *g = m->run.gear;
    double x2 = y[X1] - y[S], v2 = y[V1] - y[VS];
    return 0.5 * m->m1 * y[V1] * y[V1] + 0.5 * m->m2 * v2 * v2 -
           DROP_G * (m->m1 * y[X1] + m->m2 * x2) + strut_air_energy(&g->strut, y[S]) +
           strut_limit_energy(&g->strut, y[S]) + tire_energy(&g->tire, x2) + q[Q_OIL] +
           q[Q_FRICTION] + q[Q_TIRE_DAMPING] + q[Q_LIFT];
}

static void record_contact(struct twomass *m, double t, const double *y, const double *q)
{
    drop_run_touchdown(&m->run, t, y[V1] - y[VS], q);
    m->lift_on = 1;
}

static int twomass_sample(void *model, double t, const double *y, const double *q,
                          struct drop_sample *s, double *row)
{
    struct twomass *m = model;
    struct twomass_eval e;
    (void)row; /* the two-mass channels are all the model has */
    twomass_eval(m, t, y, &e);
    *s = (struct drop_sample){.energy = q ? twomass_energy(m, y, q) : 0.0,
                              .cg = y[X1] - m->s0,
                              .stroke = e.stroke,
                              .deflection = e.x2 > 0.0 ? e.x2 : 0.0,
                              .cg_velocity = y[V1],
                              .axle_velocity = e.v2,
                              .air = e.s.air,
                              .oil = e.s.oil,
                              .friction = e.s.friction,
                              .limit = e.s.limit,
                              .strut = e.s.total,
                              .tire = e.t.force,
                              .lift = e.lift,
                              .cg_acceleration = e.a1,
                              .axle_acceleration = e.a2};
    return 0;
}

/* An event: keep the peak it marks, and restart where the right-hand side jumps or kinks
 * (lift switched on at touchdown, the tire curve and the stroke limits at their ends). */
static int twomass_event(void *model, struct solver *sv, double t, const double *y, const double *q,
                         const int *roots)
{
    struct twomass *m = model;
    struct twomass_eval e;
    struct metrics *mt = &m->run.r->metrics;
    int restart = 0;
    if (roots[R_CONTACT] > 0 && !m->run.contact) record_contact(m, t, y, q);
    if (roots[R_CONTACT]) m->on_ground = roots[R_CONTACT] > 0;
    twomass_eval(m, t, y, &e);
    if (roots[R_CONTACT] || roots[R_TOPOUT] || roots[R_BOTTOMOUT]) restart = 1;
    if (roots[R_CONTACT] < 0) drop_run_liftoff(&m->run, y[X1] - m->s0);
    if (m->run.contact) {
        if (roots[R_STROKE_VELOCITY] < 0)
            metrics_peak(mt, METRIC_MAX_STROKE, METRIC_TIME_MAX_STROKE, e.stroke, t);
        if (roots[R_CG_VELOCITY] < 0) drop_run_max_cg(&m->run, y[X1] - m->s0, t, q);
        if (roots[R_AXLE_VELOCITY] < 0) metrics_max(mt, METRIC_MAX_TIRE_DEFLECTION, e.x2);
        if (roots[R_TIRE_PEAK] < 0)
            metrics_peak(mt, METRIC_MAX_TIRE_FORCE, METRIC_TIME_MAX_TIRE_FORCE, e.t.force, t);
        if (roots[R_STRUT_PEAK] < 0)
            metrics_peak(mt, METRIC_MAX_STRUT_FORCE, METRIC_TIME_MAX_STRUT_FORCE, e.s.total, t);
    }
    if (restart && solver_restart(sv, t, y, q, m->run.r->message, sizeof m->run.r->message))
        return -1;
    return 0;
}

/* Eq. 12: both masses at the sink speed, the strut at rest on its top-out stop. */
static int twomass_start(void *model, const struct drop_condition *c, double *y, double *atol,
                         double *height)
{
    struct twomass *m = model;
    double h = m->run.o->start_height; /* 0: at touchdown, as every run but a simulated fall */
    y[X1] = m->s0 - h;
    y[V1] = drop_start_speed(c, h);
    y[S] = m->s0;
    y[VS] = 0.0;
    if (h == 0.0) {
        record_contact(m, 0.0, y, NULL);
        m->on_ground = 1;
    }
    /* Absolute tolerances scale with rtol: 0.1 m of travel, 1 m/s of speed. */
    atol[X1] = atol[S] = 0.1 * m->run.o->rtol;
    atol[V1] = atol[VS] = 1.0 * m->run.o->rtol;
    *height = h;
    return 0;
}

static void twomass_finish(void *model, struct metrics *mt)
{
    mt->v[METRIC_LIFT] = ((struct twomass *)model)->lift;
}

static int run_theoretical(const struct gear *g, const struct rig *rig,
                           const struct drop_condition *c, const struct drop_options *o,
                           struct drop_result *r);
static int run_reduced_mass(const struct gear *g, const struct rig *rig,
                            const struct drop_condition *c, const struct drop_options *o,
                            struct drop_result *r);

/* The two-mass models share their equations and hooks; they differ in their masses and lift
 * (run_theoretical, run_reduced_mass). */
#define TWOMASS_OPS                                                                                \
    .n = NSTATE, .nq = NQUAD, .nroot = NROOT, .nch = DROP_NCH_TWOMASS, .q_lift = Q_LIFT,           \
    .start = twomass_start, .rhs = twomass_rhs, .jac = twomass_jac, .quad = twomass_quad,          \
    .roots = twomass_roots, .energy = twomass_energy, .sample = twomass_sample,                    \
    .event = twomass_event, .finish = twomass_finish

static const struct drop_model_ops theoretical = {.name = "theoretical",
                                                  .label = "Theoretical simulation",
                                                  .takes_lift_law = 1,
                                                  .run = run_theoretical,
                                                  TWOMASS_OPS};
static const struct drop_model_ops reduced_mass = {
    .name = "reduced-mass", .label = "Reduced-mass drop", .run = run_reduced_mass, TWOMASS_OPS};

_Static_assert(NSTATE <= DROP_MAX_STATES && NQUAD <= DROP_MAX_QUADS && NROOT <= DROP_MAX_ROOTS,
               "the two-mass model outgrows model.h's limits");

static int run_twomass(const struct gear *g, double m1, double m2, double lift,
                       const struct drop_condition *c, const struct drop_options *o,
                       struct drop_result *r)
{
    /* both two-mass models step with the one set of hooks: theoretical's table serves */
    struct twomass m = {.run = {.ops = &theoretical,
                                .gear = g,
                                .o = o,
                                .r = r,
                                .drop_mass = m1 + m2,
                                .weight = (g->sprung_mass + g->unsprung_mass) * DROP_G},
                        .m1 = m1,
                        .m2 = m2,
                        .lift = lift,
                        .s0 = strut_topout_stroke(&g->strut)};
    int rc = drop_model_integrate(&m.run, c);
    if (rc && m.law_failed) snprintf(r->message, sizeof r->message, "lift law: %s", m.law_message);
    return rc;
}

static int run_theoretical(const struct gear *g, const struct rig *rig,
                           const struct drop_condition *c, const struct drop_options *o,
                           struct drop_result *r)
{
    (void)rig;
    /* Eq. 7 / Eq. 10: L = N (M1 + M2) g */
    double lift = c->lift_ratio * (g->sprung_mass + g->unsprung_mass) * DROP_G;
    return run_twomass(g, g->sprung_mass, g->unsprung_mass, lift, c, o, r);
}

/* ---- the reduced-mass free drop, 14 CFR 23.725(b) ----------------------------------------- */

static int run_reduced_mass(const struct gear *g, const struct rig *rig,
                            const struct drop_condition *c, const struct drop_options *o,
                            struct drop_result *r)
{
    (void)rig;
    if (c->sink_speed == 0.0 && o->start_height == 0.0) {
        snprintf(r->message, sizeof r->message,
                 "reduced-mass drop needs a sink speed or a start height above 0");
        r->failed = 1;
        return -1;
    }
    if (o->keep_history == DROP_HISTORY_ONLY) {
        snprintf(r->message, sizeof r->message,
                 "keep_history = DROP_HISTORY_ONLY: the reduced-mass drop iterates on its maximum "
                 "CG displacement, a metric such a run does not take");
        r->failed = 1;
        return -1;
    }
    const double w = (g->sprung_mass + g->unsprung_mass) * DROP_G;
    const double n = c->lift_ratio;
    /* h: the free-fall height that gives the sink speed at contact. */
    double vc = o->start_height > 0.0 && c->sink_speed == 0.0
                    ? drop_condition_fall_speed(o->start_height, 0.0)
                    : c->sink_speed;
    double h = vc * vc / (2.0 * DROP_G);
    double d = g->strut.stroke; /* first guess of the CG travel after contact */
    struct solver_stats total = {0};
    for (int it = 1; it <= 50; it++) {
        /* W_e = W (h + (1 - L) d) / (h + d), L the lift ratio (docs/model.md's model map). */
        double we = h + d > 0.0 ? w * (h + (1.0 - n) * d) / (h + d) : w;
        double m1 = we / DROP_G - g->unsprung_mass;
        if (!(m1 > 0.0)) {
            snprintf(r->message, sizeof r->message,
                     "effective mass %g kg is not above the unsprung mass %g kg (d = %g m)",
                     we / DROP_G, g->unsprung_mass, d);
            r->failed = 1;
            return -1;
        }
        int rc = run_twomass(g, m1, g->unsprung_mass, 0.0, c, o, r);
        total.steps += r->stats.steps;
        total.rhs_evals += r->stats.rhs_evals;
        total.jac_evals += r->stats.jac_evals;
        total.root_evals += r->stats.root_evals;
        total.restarts += r->stats.restarts;
        total.error_test_fails += r->stats.error_test_fails;
        total.nonlin_fails += r->stats.nonlin_fails;
        r->stats = total;
        if (rc) return -1;
        double dn = r->metrics.v[METRIC_MAX_CG_DISPLACEMENT];
        r->metrics.v[METRIC_EFFECTIVE_MASS] = we / DROP_G;
        r->metrics.v[METRIC_EFFECTIVE_MASS_ITERATIONS] = it;
        if (fabs(dn - d) <= 1e-7 + 1e-6 * fabs(dn)) return 0;
        d = dn;
    }
    snprintf(r->message, sizeof r->message,
             "effective mass did not converge in 50 iterations on d (last d = %g m)", d);
    r->failed = 1;
    return -1;
}

/* The registry: each model's table, in enum drop_model's order. */
static const struct drop_model_ops *const drop_models[DROP_MODEL_COUNT] = {
    [DROP_THEORETICAL] = &theoretical,
    [DROP_REDUCED_MASS] = &reduced_mass,
    [DROP_RIG] = &drop_model_rig,
};

static const struct drop_model_ops *model_ops(enum drop_model m)
{
    return m >= 0 && m < DROP_MODEL_COUNT ? drop_models[m] : NULL;
}

const char *drop_model_name(enum drop_model m)
{
    return model_ops(m) ? model_ops(m)->name : "?";
}

const char *drop_model_label(enum drop_model m)
{
    return model_ops(m) ? model_ops(m)->label : "?";
}

int drop_model_takes_rig(enum drop_model m)
{
    return model_ops(m) && model_ops(m)->takes_rig;
}

int drop_model_takes_attitude(enum drop_model m)
{
    return model_ops(m) && model_ops(m)->takes_attitude;
}

int drop_model_takes_lift_law(enum drop_model m)
{
    return model_ops(m) && model_ops(m)->takes_lift_law;
}

int drop_model_parse(const char *name, enum drop_model *m)
{
    for (int i = 0; i < DROP_MODEL_COUNT; i++) {
        if (strcmp(name, drop_models[i]->name) == 0) {
            *m = (enum drop_model)i;
            return 0;
        }
    }
    return -1;
}

const char *drop_model_list(char *out, size_t n)
{
    size_t at = 0;
    out[0] = '\0';
    for (int i = 0; i < DROP_MODEL_COUNT && at < n; i++) {
        const char *sep = i == 0 ? "" : i == DROP_MODEL_COUNT - 1 ? " or " : ", ";
        int w = snprintf(out + at, n - at, "%s%s", sep, drop_models[i]->name);
        at += w > 0 ? (size_t)w : 0;
    }
    return out;
}

int drop_model_check_rig(enum drop_model model, const struct rig *rig, char *err, size_t errlen)
{
    if (!model_ops(model)) {
        snprintf(err, errlen, "model = %d: expected one of enum drop_model, 0 to %d", (int)model,
                 DROP_MODEL_COUNT - 1);
        return -1;
    }
    if (drop_model_takes_rig(model) && !rig) {
        snprintf(err, errlen, "the %s model needs a rig (rig = NULL)", drop_model_name(model));
        return -1;
    }
    if (!drop_model_takes_rig(model) && rig) {
        snprintf(err, errlen, "a rig given to the %s model: a rig is for the rig model",
                 drop_model_name(model));
        return -1;
    }
    return 0;
}

int drop_run(const struct gear *g, const struct rig *rig, enum drop_model model,
             const struct drop_condition *c, const struct drop_options *o, struct drop_result *r)
{
    memset(r, 0, sizeof *r);
    metrics_clear(&r->metrics);
    struct gear dropped; /* the gear at the condition's drop mass */
    if (drop_model_check_rig(model, rig, r->message, sizeof r->message) ||
        drop_condition_check(c, r->message, sizeof r->message) ||
        drop_options_check(o, r->message, sizeof r->message) ||
        drop_condition_gear(g, c, &dropped, r->message, sizeof r->message)) {
        r->failed = 1;
        return -1;
    }
    g = &dropped;
    const struct drop_model_ops *ops = drop_models[model];
    if (o->lift_law && !ops->takes_lift_law) {
        snprintf(r->message, sizeof r->message,
                 "a lift law is for the theoretical model: the %s model's lift is its own (the "
                 "reduced-mass drop's effective mass, the rig's actuators)",
                 ops->name);
        r->failed = 1;
        return -1;
    }
    if (c->attitude != 0.0 && !ops->takes_attitude) {
        snprintf(r->message, sizeof r->message,
                 "attitude = %g rad: the %s model drops vertically (level only; the rig model "
                 "takes an attitude)",
                 c->attitude, ops->name);
        r->failed = 1;
        return -1;
    }
    return ops->run(g, rig, c, o, r);
}
