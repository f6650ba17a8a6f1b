/* The bench layer in front of every driver, and the metrics of a bench drop from its channels
 * (docs/bench.md). */
#include "bench.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

const int bench_channel_map[BENCH_NCH] = {
    [BENCH_TIME] = DROP_CH_TIME,
    [BENCH_DISPLACEMENT] = DROP_CH_CG_DISPLACEMENT,
    [BENCH_STROKE] = DROP_CH_STROKE,
    [BENCH_FORCE] = DROP_CH_TIRE_FORCE,
    [BENCH_DRAG] = DROP_CH_DRAG_FORCE,
    [BENCH_LIFT] = DROP_CH_LIFT,
    [BENCH_PRESSURE] = DROP_CH_ACTUATOR_PRESSURE,
    [BENCH_WHEEL] = DROP_CH_WHEEL_SPEED,
    [BENCH_ACCEL] = DROP_CH_CG_ACCELERATION,
    [BENCH_AXLE_ACCEL] = DROP_CH_AXLE_ACCELERATION,
    [BENCH_ATTITUDE] = DROP_CH_ATTITUDE,
    [BENCH_STRUT_FORCE] = DROP_CH_STRUT_FORCE,
};

void bench_record_free(struct bench_record *r)
{
    if (!r) return;
    free(r->h.data);
    r->h.data = NULL;
    r->h.n = r->h.cap = 0;
}

/* ---- the metrics of a drop from its channels ----------------------------------------------- */

#define X(i, c) (h->data[(size_t)(i)*BENCH_NCH + (c)])

/* One record's analysis as it goes: the setup's masses, contact, the impact's end. */
struct analysis {
    struct drop_history *h;
    const struct bench_setup *s;
    struct metrics *m;
    size_t n, ic, imax; /* samples; contact's; the maximum CG displacement's */
    double mass, mu, mc, w;
    double threshold, tc, vc, d, es;
};

/* The strut force from the unsprung mass's vertical balance, Eq. 1's second line read
 * backwards: M2 y2'' = M2 g + F_s - F_t; unless the record brings one a load cell measured. */
static void derive_strut_force(struct drop_history *h, size_t n, double mu)
{
    int measured = 0;
    for (size_t i = 0; i < n && !measured; i++)
        measured = isfinite(X(i, BENCH_STRUT_FORCE));
    for (size_t i = 0; i < n && !measured; i++)
        X(i, BENCH_STRUT_FORCE) = X(i, BENCH_FORCE) + mu * (X(i, BENCH_AXLE_ACCEL) - DROP_G);
}

/* Contact: the platform force first above 2 % of the weight (at least 200 N, well above the
 * platform's noise), the crossing interpolated between samples. Returns 0, or -1 with err. */
static int find_contact(struct analysis *a, char *err, size_t errlen)
{
    struct drop_history *h = a->h;
    a->threshold = fmax(0.02 * a->w, 200.0);
    size_t ic = 0;
    while (ic < a->n && !(X(ic, BENCH_FORCE) >= a->threshold))
        ic++;
    if (ic == 0 || ic >= a->n) {
        snprintf(err, errlen,
                 "no contact in the record: the platform force is never above %.0f N after the "
                 "first sample",
                 a->threshold);
        return -1;
    }
    double f0 = X(ic - 1, BENCH_FORCE), f1 = X(ic, BENCH_FORCE);
    double t0 = X(ic - 1, BENCH_TIME), t1 = X(ic, BENCH_TIME);
    a->ic = ic;
    a->tc = f1 > f0 ? t0 + (a->threshold - f0) / (f1 - f0) * (t1 - t0) : t1;
    return 0;
}

/* The sink speed at contact: a free fall is a parabola in time, so a least-squares parabola
 * through the displacement of the 20 ms before contact, differentiated there; NAN with fewer
 * than 5 samples. */
static double contact_speed(const struct analysis *a)
{
    const struct drop_history *h = a->h;
    double sx[5] = {0}, sy[3] = {0};
    int used = 0;
    for (size_t i = 0; i < a->ic; i++) {
        double tau = X(i, BENCH_TIME) - a->tc, y = X(i, BENCH_DISPLACEMENT);
        if (tau < -0.02 || !isfinite(y)) continue;
        double p = 1.0;
        for (int k = 0; k < 5; k++, p *= tau)
            sx[k] += p;
        sy[0] += y;
        sy[1] += y * tau;
        sy[2] += y * tau * tau;
        used++;
    }
    if (used < 5) return NAN;
    /* the normal equations by Cramer's rule: b of y = a + b tau + c tau^2 */
    double m[3][3] = {{sx[0], sx[1], sx[2]}, {sx[1], sx[2], sx[3]}, {sx[2], sx[3], sx[4]}};
    double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                 m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                 m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    double detb = m[0][0] * (sy[1] * m[2][2] - m[1][2] * sy[2]) -
                  sy[0] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                  m[0][2] * (m[1][0] * sy[2] - sy[1] * m[2][0]);
    return det != 0.0 ? detb / det : NAN;
}

/* Peaks after contact; the impact lasts to the first maximum of the CG displacement. Then the
 * energies as docs/metrics.md defines them: the work of the ground force along the CG travel
 * and of the strut force along the stroke, contact to the maximum CG displacement, by the
 * trapezoidal rule on the samples. */
static void impact(struct analysis *a)
{
    const struct drop_history *h = a->h;
    struct metrics *m = a->m;
    size_t imax = a->ic;
    for (size_t i = a->ic; i < a->n; i++) {
        double t = X(i, BENCH_TIME);
        if (X(i, BENCH_DISPLACEMENT) > X(imax, BENCH_DISPLACEMENT)) imax = i;
        metrics_peak(m, METRIC_MAX_STROKE, METRIC_TIME_MAX_STROKE, X(i, BENCH_STROKE), t);
        metrics_peak(m, METRIC_MAX_TIRE_FORCE, METRIC_TIME_MAX_TIRE_FORCE, X(i, BENCH_FORCE), t);
        metrics_peak(m, METRIC_MAX_STRUT_FORCE, METRIC_TIME_MAX_STRUT_FORCE,
                     X(i, BENCH_STRUT_FORCE), t);
    }
    a->imax = imax;
    a->d = X(imax, BENCH_DISPLACEMENT);
    m->v[METRIC_MAX_CG_DISPLACEMENT] = a->d;
    m->v[METRIC_TIME_MAX_CG_DISPLACEMENT] = X(imax, BENCH_TIME);
    double es = 0.0, ea = 0.0;
    for (size_t i = a->ic; i <= imax; i++) {
        es += 0.5 * (X(i, BENCH_FORCE) + X(i - 1, BENCH_FORCE)) *
              (X(i, BENCH_DISPLACEMENT) - X(i - 1, BENCH_DISPLACEMENT));
        ea += 0.5 * (X(i, BENCH_STRUT_FORCE) + X(i - 1, BENCH_STRUT_FORCE)) *
              (X(i, BENCH_STROKE) - X(i - 1, BENCH_STROKE));
    }
    a->es = es;
    m->v[METRIC_SYSTEM_ENERGY] = es;
    m->v[METRIC_STRUT_ENERGY] = ea;
}

/* The lift over the impact, from its rise to the maximum CG displacement (the rig model's
 * definition). */
static void lift_figures(const struct analysis *a)
{
    const struct drop_history *h = a->h;
    struct metrics *m = a->m;
    double set = m->v[METRIC_LIFT];
    size_t irise = a->ic;
    while (irise < a->imax && !(X(irise, BENCH_LIFT) >= set))
        irise++;
    int risen = X(irise, BENCH_LIFT) >= set;
    if (risen) m->v[METRIC_LIFT_RISE_TIME] = fmax(X(irise, BENCH_TIME) - a->tc, 0);
    for (size_t i = irise; risen && i <= a->imax && set > 0.0; i++) { /* never risen: undefined */
        metrics_max(m, METRIC_LIFT_MAX_RATIO, X(i, BENCH_LIFT) / set);
        metrics_min(m, METRIC_LIFT_MIN_RATIO, X(i, BENCH_LIFT) / set);
    }
}

/* Section 2.3's other two criteria, the sink speed at contact and the attitude; and the drag
 * and spin-up of a landing with a horizontal speed or an attitude. */
static void landing_figures(const struct analysis *a)
{
    const struct drop_history *h = a->h;
    const struct bench_setup *s = a->s;
    struct metrics *m = a->m;
    if (s->sink_speed > 0.0)
        m->v[METRIC_SINK_SPEED_DEVIATION] = fabs(a->vc - s->sink_speed) / s->sink_speed;
    /* The attitude against the one the fixture set: the mean over the record's first 20 ms
     * before contact, when no lift acts (the body hangs on its lock or falls free), so that
     * the inclinometer's offset cancels; the condition's attitude when the record starts at
     * contact. */
    double sum = 0.0, theta0 = s->attitude;
    size_t count = 0;
    for (size_t i = 0; i < a->ic && X(i, BENCH_TIME) <= X(0, BENCH_TIME) + 0.02; i++, count++)
        sum += X(i, BENCH_ATTITUDE);
    if (count) theta0 = sum / (double)count;
    for (size_t i = a->ic; i <= a->imax; i++)
        metrics_max(m, METRIC_ATTITUDE_CHANGE, fabs(X(i, BENCH_ATTITUDE) - theta0));
    if (s->horizontal_speed > 0.0 || s->attitude != 0.0) {
        for (size_t i = a->ic; i < a->n; i++)
            metrics_peak(m, METRIC_MAX_DRAG_LOAD, METRIC_TIME_MAX_DRAG_LOAD, X(i, BENCH_DRAG),
                         X(i, BENCH_TIME));
    }
    if (s->horizontal_speed > 0.0) { /* spun up: the wheel speed's maximum, first reached */
        size_t iw = a->ic;
        for (size_t i = a->ic; i < a->n; i++)
            if (X(i, BENCH_WHEEL) > X(iw, BENCH_WHEEL)) iw = i;
        m->v[METRIC_SPIN_UP_TIME] = X(iw, BENCH_TIME) - a->tc;
    }
}

/* The procedure's checks and the rebound. */
static void checks(const struct analysis *a)
{
    const struct drop_history *h = a->h;
    const struct bench_setup *s = a->s;
    double *v = a->m->v, w = a->w, d = a->d, es = a->es;
    /* The force check: the platform's force against the force the drop body's own sensors
     * give, Newton's second law on basket and gear (down +):
     * M_C a_C + M_U a_U = W - F_platform - F_lift, its largest misfit over the impact as a
     * share of the platform's peak. Every channel passes the same linear filter, so the law
     * holds sample by sample; a sensor that drops out or reads off breaks it. */
    double worst = 0.0;
    for (size_t i = a->ic; i <= a->imax; i++) {
        double fref =
            w - X(i, BENCH_LIFT) - a->mc * X(i, BENCH_ACCEL) - a->mu * X(i, BENCH_AXLE_ACCEL);
        double e = fabs(X(i, BENCH_FORCE) - fref);
        worst = e > worst || isnan(e) ? e : worst;
    }
    v[METRIC_FORCE_DEVIATION] = worst / v[METRIC_MAX_TIRE_FORCE];
    /* The energy check: the system energy against the impact energy the condition asks for,
     * 1/2 M V^2 + (W - N W) d with the measured d; and the lift that the energy says acted,
     * from E = 1/2 M v_c^2 + (W - L) d: what the set-point is corrected by (Eq. 16). */
    double eref = 0.5 * a->mass * s->sink_speed * s->sink_speed + (1.0 - s->lift_ratio) * w * d;
    if (eref > 0.0) v[METRIC_ENERGY_DEVIATION] = fabs(es - eref) / eref;
    if (d > 0.0) v[METRIC_LIFT_FROM_ENERGY] = w - (es - 0.5 * a->mass * a->vc * a->vc) / d;
    /* Rebound: the CG's rise to the tire's leaving the platform after the maximum. */
    size_t ioff = a->imax;
    while (ioff + 1 < a->n && X(ioff, BENCH_FORCE) >= a->threshold)
        ioff++;
    v[METRIC_REBOUND] = metrics_rebound(d, X(ioff, BENCH_DISPLACEMENT));
}

int bench_analyse(struct bench_record *r, struct metrics *m, char *err, size_t errlen)
{
    struct drop_history *h = &r->h;
    const struct bench_setup *s = &r->setup;
    metrics_clear(m);
    if (h->nch != BENCH_NCH || h->n < 8) {
        snprintf(err, errlen, "a bench record of %zu samples: too few to analyse", h->n);
        return -1;
    }
    struct analysis a = {.h = h, .s = s, .m = m, .n = h->n, .mass = s->drop_mass};
    a.mu = s->unsprung_mass;
    a.mc = a.mass - a.mu;
    a.w = a.mass * DROP_G;
    derive_strut_force(h, a.n, a.mu);
    if (find_contact(&a, err, errlen)) return -1;
    a.vc = contact_speed(&a);
    double *v = m->v;
    v[METRIC_TIME_CONTACT] = a.tc;
    v[METRIC_SINK_SPEED_CONTACT] = a.vc;
    v[METRIC_DROP_MASS] = a.mass;
    v[METRIC_RELEASE_HEIGHT] = s->release_height;
    v[METRIC_LIFT_PRESSURE] = s->lift_pressure;
    v[METRIC_LIFT] = s->lift_pressure * s->piston_area; /* Eq. 16 */
    v[METRIC_LIFT_SETPOINT_RATIO] = v[METRIC_LIFT] / a.w;
    v[METRIC_LIFT_CONTACT] = X(a.ic, BENCH_LIFT);
    v[METRIC_END_TIME] = X(a.n - 1, BENCH_TIME);
    impact(&a);
    lift_figures(&a);
    landing_figures(&a);
    checks(&a);
    metrics_finish(m, a.w);
    return 0;
}

#undef X

/* ---- the layer ------------------------------------------------------------------------------ */

struct bench {
    const struct bench_driver *d;
    void *self;
    struct bench_info info;
    double timeout;
    volatile sig_atomic_t *stop;
    int pressurised, raised, armed, released;
    double mass;             /* kg, last weighed; NAN before, and after a ballast change */
    double height, pressure; /* m and Pa, the last readings; NAN before */
    struct bench_log_entry *log;
    size_t nlog, caplog;
    struct bench_observer obs;
    struct bench_wait w; /* the driver call under way, as the observer sees it */
    double w_start;      /* s, the bench's clock at its start */
    int w_stoppable;     /* an interrupt ends it (not the safe state's) */
};

/* ---- a driver call, told to the observer ------------------------------------------------- */

/* The driver call op begins: a command ('c') or a reading ('r'), waiting for what (target in
 * unit, or NAN). */
static void call_begin(struct bench *b, const char *op, char kind, const char *what, double target,
                       const char *unit)
{
    b->w = (struct bench_wait){.operation = op,
                               .kind = kind,
                               .what = what,
                               .unit = unit,
                               .target = target,
                               .now = NAN,
                               .timeout = b->timeout};
    b->w_start = b->d->clock(b->self);
    b->w_stoppable = strcmp(op, "safe") != 0;
    if (b->obs.begin) b->obs.begin(b->obs.user, &b->w);
}

/* It ended with rc (value: a reading's, or NAN); returns rc. */
static int call_end(struct bench *b, int rc, double value)
{
    if (rc == 0 && !isnan(value)) b->w.now = value;
    b->w.elapsed = b->d->clock(b->self) - b->w_start;
    if (b->obs.end) b->obs.end(b->obs.user, &b->w, rc);
    return rc;
}

/* The driver's report on a long wait (struct bench_driver's monitor): 1 to stop it. */
static int on_monitor(void *ctx, double now)
{
    struct bench *b = ctx;
    b->w.now = now;
    b->w.elapsed = b->d->clock(b->self) - b->w_start;
    if (b->obs.update) b->obs.update(b->obs.user, &b->w);
    return b->w_stoppable && b->stop && *b->stop;
}

void bench_observe(struct bench *b, const struct bench_observer *o)
{
    b->obs = o ? *o : (struct bench_observer){0};
}

int bench_open(struct bench **out, const struct bench_driver *d, void *self, double timeout,
               volatile sig_atomic_t *stop)
{
    *out = NULL;
    struct bench *b = calloc(1, sizeof *b);
    if (!b) {
        d->close(self);
        return -1;
    }
    b->d = d;
    b->self = self;
    b->timeout = timeout;
    b->stop = stop;
    b->mass = b->height = b->pressure = NAN;
    d->identify(self, &b->info);
    if (d->monitor) d->monitor(self, on_monitor, b);
    *out = b;
    return 0;
}

const struct bench_info *bench_info(const struct bench *b)
{
    return &b->info;
}

int bench_pressurised(const struct bench *b)
{
    return b->pressurised;
}

int bench_raised(const struct bench *b)
{
    return b->raised;
}

int bench_armed(const struct bench *b)
{
    return b->armed;
}

/* One entry of the log; a log out of memory loses the entry, never the command. */
static void note(struct bench *b, char kind, const char *op, double value, const char *unit,
                 int status, const char *message)
{
    if (b->nlog == b->caplog) {
        size_t cap = b->caplog ? 2 * b->caplog : 32;
        struct bench_log_entry *grown = realloc(b->log, cap * sizeof *grown);
        if (!grown) return;
        b->log = grown;
        b->caplog = cap;
    }
    struct bench_log_entry *e = &b->log[b->nlog++];
    e->time = b->d->clock(b->self);
    e->kind = kind;
    snprintf(e->operation, sizeof e->operation, "%s", op);
    e->value = value;
    snprintf(e->unit, sizeof e->unit, "%s", unit);
    e->status = status;
    snprintf(e->message, sizeof e->message, "%s", status ? message : "");
}

struct bench_log_entry *bench_take_log(struct bench *b, size_t *n)
{
    struct bench_log_entry *l = b->log;
    *n = b->nlog;
    b->log = NULL;
    b->nlog = b->caplog = 0;
    return l;
}

/* A refusal: logged, and the message in err. */
static int refuse(struct bench *b, const char *op, double value, const char *unit, char *err,
                  size_t errlen, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
    note(b, 'c', op, value, unit, BENCH_REFUSED, err);
    return BENCH_REFUSED;
}

/* A command's outcome, logged. */
static int command(struct bench *b, const char *op, double value, const char *unit, int rc,
                   const char *err)
{
    note(b, 'c', op, value, unit, rc, err);
    return rc;
}

/* A reading's outcome, logged. */
static int reading(struct bench *b, const char *op, double value, const char *unit, int rc,
                   const char *err)
{
    note(b, 'r', op, rc ? NAN : value, unit, rc, err);
    return rc;
}

int bench_read_filling(struct bench *b, double *pressure, char *err, size_t errlen)
{
    call_begin(b, "filling", 'r', "the strut's filling", NAN, "Pa");
    int rc = b->d->read_filling(b->self, pressure, err, errlen);
    call_end(b, rc, *pressure);
    return reading(b, "filling", *pressure, "Pa", rc, err);
}

int bench_weigh(struct bench *b, double *mass, char *err, size_t errlen)
{
    if (b->raised)
        return refuse(b, "weigh", NAN, "kg", err, errlen,
                      "weigh: the drop body is raised; lower it onto the scale first");
    call_begin(b, "weigh", 'r', "the scale", NAN, "kg");
    int rc = b->d->weigh(b->self, mass, err, errlen);
    call_end(b, rc, *mass);
    if (rc == 0) b->mass = *mass;
    return reading(b, "weigh", *mass, "kg", rc, err);
}

int bench_set_ballast(struct bench *b, double mass, char *err, size_t errlen)
{
    const struct bench_limits *l = &b->info.limits;
    if (!isfinite(mass))
        return refuse(b, "ballast", mass, "kg", err, errlen, "ballast %g kg: expected a number",
                      mass);
    if (isnan(b->mass))
        return refuse(b, "ballast", mass, "kg", err, errlen,
                      "ballast %g kg: weigh the drop body first", mass);
    double after = b->mass + mass;
    if (after < l->min_mass || after > l->max_mass)
        return refuse(b, "ballast", mass, "kg", err, errlen,
                      "ballast %+.1f kg would make the drop body %.1f kg: the bench takes "
                      "%.1f to %.1f kg",
                      mass, after, l->min_mass, l->max_mass);
    if (b->raised)
        return refuse(b, "ballast", mass, "kg", err, errlen,
                      "ballast: the drop body is raised; lower it first");
    call_begin(b, "ballast", 'c', "the ballast", NAN, "kg");
    int rc = call_end(b, b->d->set_ballast(b->self, mass, err, errlen), NAN);
    if (rc == 0) b->mass = NAN; /* weigh again */
    return command(b, "ballast", mass, "kg", rc, err);
}

int bench_read_pressure(struct bench *b, double *pressure, char *err, size_t errlen)
{
    call_begin(b, "pressure", 'r', "the lift pressure", NAN, "Pa");
    int rc = b->d->read_pressure(b->self, pressure, err, errlen);
    call_end(b, rc, *pressure);
    if (rc == 0) b->pressure = *pressure;
    return reading(b, "pressure", *pressure, "Pa", rc, err);
}

int bench_set_pressure(struct bench *b, double pressure, char *err, size_t errlen)
{
    const struct bench_limits *l = &b->info.limits;
    if (!(pressure >= 0.0) || pressure > l->max_pressure)
        return refuse(b, "set_pressure", pressure, "Pa", err, errlen,
                      "lift pressure %.0f Pa: the actuators take 0 to %.0f Pa (gauge)", pressure,
                      l->max_pressure);
    call_begin(b, "set_pressure", 'c', "lift pressure", pressure, "Pa");
    int rc = call_end(b, b->d->set_pressure(b->self, pressure, b->timeout, err, errlen), NAN);
    if (rc == 0) b->pressurised = pressure > 0.0;
    return command(b, "set_pressure", pressure, "Pa", rc, err);
}

int bench_zero_point(struct bench *b, char *err, size_t errlen)
{
    if (b->raised)
        return refuse(b, "zero_point", NAN, "", err, errlen,
                      "zero point: the drop body is raised; lower it first");
    call_begin(b, "zero_point", 'c', "the tire to touch", NAN, "");
    int rc = call_end(b, b->d->zero_point(b->self, b->timeout, err, errlen), NAN);
    return command(b, "zero_point", NAN, "", rc, err);
}

int bench_raise(struct bench *b, double height, char *err, size_t errlen)
{
    const struct bench_limits *l = &b->info.limits;
    if (!(height > 0.0) || height > l->max_release_height)
        return refuse(b, "raise", height, "m", err, errlen,
                      "release height %.4f m: the bench raises the body above 0 and up to %.3f m",
                      height, l->max_release_height);
    if (isfinite(b->mass) && b->mass > l->max_mass)
        return refuse(b, "raise", height, "m", err, errlen,
                      "raise: the drop body weighs %.1f kg, above the bench's %.1f kg", b->mass,
                      l->max_mass);
    if (b->released)
        return refuse(b, "raise", height, "m", err, errlen,
                      "raise: a drop is under way; capture it first");
    call_begin(b, "raise", 'c', "height", height, "m");
    int rc = call_end(b, b->d->raise(b->self, height, b->timeout, err, errlen), NAN);
    if (rc == 0) b->raised = 1;
    return command(b, "raise", height, "m", rc, err);
}

int bench_read_height(struct bench *b, double *height, char *err, size_t errlen)
{
    call_begin(b, "height", 'r', "the height", NAN, "m");
    int rc = b->d->read_height(b->self, height, err, errlen);
    call_end(b, rc, *height);
    if (rc == 0) b->height = *height;
    return reading(b, "height", *height, "m", rc, err);
}

int bench_zero(struct bench *b, char *err, size_t errlen)
{
    call_begin(b, "zero", 'c', "the sensors to zero", NAN, "");
    return command(b, "zero", NAN, "", call_end(b, b->d->zero(b->self, err, errlen), NAN), err);
}

int bench_hold(struct bench *b, double seconds, char *err, size_t errlen)
{
    if (!(seconds >= 0.0) || seconds > b->timeout)
        return refuse(b, "hold", seconds, "s", err, errlen,
                      "hold %g s: expected 0 to the bench's timeout, %g s", seconds, b->timeout);
    call_begin(b, "hold", 'c', "the hold's end", NAN, "");
    int rc = call_end(b, b->d->hold(b->self, seconds, err, errlen), NAN);
    return command(b, "hold", seconds, "s", rc, err);
}

int bench_check_sensors(struct bench *b, char *err, size_t errlen)
{
    call_begin(b, "check_sensors", 'c', "the sensors' self-test", NAN, "");
    int rc = call_end(b, b->d->check_sensors(b->self, err, errlen), NAN);
    return command(b, "check_sensors", NAN, "", rc, err);
}

int bench_arm(struct bench *b, double rate, double duration, char *err, size_t errlen)
{
    const struct bench_limits *l = &b->info.limits;
    if (!(rate > 0.0) || rate > l->max_rate)
        return refuse(b, "arm", rate, "Hz", err, errlen,
                      "sample rate %g Hz: the acquisition takes above 0 to %g Hz", rate,
                      l->max_rate);
    if (!(duration > 0.0) || duration > b->timeout)
        return refuse(b, "arm", rate, "Hz", err, errlen,
                      "record duration %g s: expected above 0 and within the timeout, %g s",
                      duration, b->timeout);
    call_begin(b, "arm", 'c', "the acquisition", NAN, "");
    int rc = call_end(b, b->d->arm(b->self, rate, duration, err, errlen), NAN);
    if (rc == 0) b->armed = 1;
    return command(b, "arm", rate, "Hz", rc, err);
}

int bench_release(struct bench *b, char *err, size_t errlen)
{
    if (!b->raised)
        return refuse(b, "release", NAN, "", err, errlen,
                      "release: the drop body is not raised and locked");
    if (!b->armed)
        return refuse(b, "release", NAN, "", err, errlen,
                      "release: the acquisition is not armed; the drop would not be recorded");
    call_begin(b, "release", 'c', "the lock to open", NAN, "");
    int rc = call_end(b, b->d->release(b->self, b->timeout, err, errlen), NAN);
    if (rc == 0) {
        b->released = 1;
        b->raised = 0;
    }
    return command(b, "release", NAN, "", rc, err);
}

int bench_capture(struct bench *b, const struct bench_setup *plan, struct bench_record *rec,
                  char *err, size_t errlen)
{
    memset(rec, 0, sizeof *rec);
    if (!b->released)
        return refuse(b, "capture", NAN, "", err, errlen, "capture: no drop has been released");
    /* what the bench measured before the release, beside what the test planned (a recording
     * brings its own) */
    rec->setup = *plan;
    if (!isnan(b->mass)) rec->setup.drop_mass = b->mass;
    if (!isnan(b->height)) rec->setup.release_height = b->height;
    if (!isnan(b->pressure)) rec->setup.lift_pressure = b->pressure;
    call_begin(b, "capture", 'c', "the drop's record", NAN, "");
    int rc = call_end(b, b->d->capture(b->self, rec, b->timeout, b->stop, err, errlen), NAN);
    b->released = b->armed = 0;
    note(b, 'r', "capture", rc ? NAN : (double)rec->h.n, "1", rc, err);
    return rc;
}

int bench_safe(struct bench *b, char *err, size_t errlen)
{
    call_begin(b, "safe", 'c', "height", 0.0, "m"); /* lowered, and vented */
    int rc = call_end(b, b->d->safe(b->self, err, errlen), NAN);
    if (rc == 0) b->pressurised = b->raised = b->armed = b->released = 0;
    return command(b, "safe", NAN, "", rc, err);
}

int bench_abort(struct bench *b, char *err, size_t errlen)
{
    note(b, 'c', "abort", NAN, "", 0, "");
    return bench_safe(b, err, errlen);
}

void bench_close(struct bench *b)
{
    if (!b) return;
    char err[256];
    bench_safe(b, err, sizeof err);
    b->d->close(b->self);
    free(b->log);
    free(b);
}
