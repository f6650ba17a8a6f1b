/* The `sim` driver: a virtual drop rig. Its physical truth is the rig model (drop_run with
 * DROP_RIG) of the gear on the rig; between the truth and the caller stand the imperfections of a
 * real bench (positioning error, lock delay, guide friction, pressure drift, sensors with gain,
 * offset and noise, an anti-alias filter and the acquisition's sampling) and the faults a
 * test injects (a sensor dropping out, a leak, a stuck lock, miscalibrations). Every random
 * draw comes from one seeded generator, so a seed reproduces a session. Time is the bench's
 * own clock, advanced by what each operation would take, and with wait_scale waited on the
 * wall clock too (scaled), as a rig in real time. docs/bench.md has every parameter. */
#define _POSIX_C_SOURCE 200809L /* clock_nanosleep, for a wait in real time */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench.h"

struct sim {
    struct gear gear;
    struct rig rig;
    struct bench_sim_params p;
    char name[128];
    uint64_t rng;
    double clock; /* s */
    double ballast;
    double gain[BENCH_NMEASURED], offset[BENCH_NMEASURED];
    double p_set, t_set; /* the actuators' air when it was set, and when */
    int vented;
    double height; /* m, the body's true height above contact; 0: down */
    double rate, duration;
    int stuck_left, dropout_left;
    double lock_delay;
    int (*monitor)(void *ctx, double now); /* the layer's, for a wait in real time; or NULL */
    void *monitor_ctx;
    /* the sequence (raised, armed, released) is the layer's to keep and check */
};

/* ---- one seeded generator: splitmix64, and normal draws by Box-Muller ----------------------- */

static uint64_t next_u64(struct sim *s)
{
    uint64_t z = (s->rng += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double uniform(struct sim *s) /* in (0, 1) */
{
    return ((double)(next_u64(s) >> 11) + 0.5) * 0x1.0p-53;
}

static double normal(struct sim *s)
{
    return sqrt(-2.0 * log(uniform(s))) * cos(2.0 * M_PI * uniform(s));
}

/* Each channel's full scale, which its offset before zeroing is a share of. */
static const double full_scale[BENCH_NMEASURED] = {
    [BENCH_DISPLACEMENT] = 2.0, [BENCH_STROKE] = 0.5,  [BENCH_FORCE] = 5e5,
    [BENCH_DRAG] = 2e5,         [BENCH_LIFT] = 2e5,    [BENCH_PRESSURE] = 2e6,
    [BENCH_WHEEL] = 200.0,      [BENCH_ACCEL] = 200.0, [BENCH_AXLE_ACCEL] = 2000.0,
    [BENCH_ATTITUDE] = 0.5,
};

void bench_sim_defaults(struct bench_sim_params *p)
{
    memset(p, 0, sizeof *p);
    p->seed = 1;
    p->limits = (struct bench_limits){.max_release_height = 3.0,
                                      .max_pressure = 1.6e6,
                                      .min_mass = 0.0,
                                      .max_mass = 20000.0,
                                      .max_rate = 50000.0};
    p->height_error = 0.002;
    p->lock_delay = 0.015;
    p->lock_jitter = 0.002;
    p->guide_friction = -1.0;
    p->gain_error = 0.002;
    p->offset = 0.002;
    static const double noise[BENCH_NMEASURED] = {
        [BENCH_DISPLACEMENT] = 5e-5, [BENCH_STROKE] = 5e-5, [BENCH_FORCE] = 150.0,
        [BENCH_DRAG] = 150.0,        [BENCH_LIFT] = 100.0,  [BENCH_PRESSURE] = 200.0,
        [BENCH_WHEEL] = 0.05,        [BENCH_ACCEL] = 0.05,  [BENCH_AXLE_ACCEL] = 0.5,
        [BENCH_ATTITUDE] = 1e-4,
    };
    memcpy(p->noise, noise, sizeof noise);
    p->oversample = 8.0;
    p->pressure_drift = -2.0;
    p->weigh_error = 2.0;
    p->raise_speed = 0.05;
    p->pitch_compliance = 1e-6;
    p->actuator_arm = 0.5;
    p->dropout_channel = -1;
    p->dropout_drops = 1;
}

/* The bench's clock advanced by dt s. With wait_scale, dt x wait_scale s of wall clock pass
 * too, in slices of at most 50 ms, each told to the layer's monitor with the value the wait is
 * at (from to `to` over the first `ramp` s, linear; then `to`; NAN: none); when the monitor
 * says stop, the wait ends there: BENCH_STOPPED with err. */
static int elapse(struct sim *s, double dt, double from, double to, double ramp, char *err,
                  size_t errlen)
{
    if (!(s->p.wait_scale > 0.0) || !(dt > 0.0)) {
        s->clock += dt;
        return 0;
    }
    double real = dt * s->p.wait_scale, t0 = s->clock;
    long n = (long)ceil(real / 0.05);
    struct timespec at;
    clock_gettime(CLOCK_MONOTONIC, &at);
    for (long i = 1; i <= n; i++) {
        double slice = real / (double)n;
        at.tv_sec += (time_t)slice;
        at.tv_nsec += (long)((slice - floor(slice)) * 1e9);
        if (at.tv_nsec >= 1000000000L) at.tv_sec++, at.tv_nsec -= 1000000000L;
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL); /* a signal: cut short */
        double f = (double)i / (double)n, g = ramp > 0.0 ? fmin(f * dt / ramp, 1.0) : 1.0;
        s->clock = t0 + f * dt;
        if (s->monitor && s->monitor(s->monitor_ctx, from + g * (to - from))) {
            snprintf(err, errlen, "interrupted after %.1f s of the wait's %.1f s", f * dt, dt);
            return BENCH_STOPPED;
        }
    }
    return 0;
}

/* A wait with nothing to show but that it goes on. */
static int wait_for(struct sim *s, double dt, char *err, size_t errlen)
{
    return elapse(s, dt, NAN, NAN, 0.0, err, errlen);
}

static void sim_monitor(void *self, int (*fn)(void *ctx, double now), void *ctx)
{
    struct sim *s = self;
    s->monitor = fn;
    s->monitor_ctx = ctx;
}

static double sim_clock(void *self)
{
    return ((struct sim *)self)->clock;
}

static int sim_identify(void *self, struct bench_info *info)
{
    struct sim *s = self;
    memset(info, 0, sizeof *info);
    snprintf(info->name, sizeof info->name, "%s", s->name);
    snprintf(info->driver, sizeof info->driver, "sim");
    info->limits = s->p.limits;
    info->repeatable = 1;
    return 0;
}

/* The actuators' true gauge pressure now: the set value, drifting and leaking since. */
static double air_now(const struct sim *s)
{
    if (s->vented) return 0.0;
    return fmax(s->p_set + (s->p.pressure_drift - s->p.leak_rate) * (s->clock - s->t_set), 0.0);
}

/* A sensor's reading of a true value x. */
static double sense(struct sim *s, int c, double x)
{
    double gain = 1.0 + s->gain[c];
    if (c == BENCH_FORCE) gain *= 1.0 + s->p.force_gain;
    if (c == BENCH_PRESSURE) gain *= 1.0 + s->p.pressure_gain;
    return gain * x + s->offset[c] + s->p.noise[c] * normal(s);
}

static int sim_read_filling(void *self, double *pressure, char *err, size_t errlen)
{
    struct sim *s = self;
    if (wait_for(s, 30.0, err, errlen)) return BENCH_STOPPED;
    *pressure = s->gear.strut.air.pressure * (1.0 + 1e-3 * normal(s)); /* as charged */
    return 0;
}

static double body_mass(const struct sim *s)
{
    return s->rig.basket_mass + s->gear.unsprung_mass + s->ballast;
}

static int sim_weigh(void *self, double *mass, char *err, size_t errlen)
{
    struct sim *s = self;
    if (wait_for(s, 60.0, err, errlen)) return BENCH_STOPPED;
    *mass = body_mass(s) + s->p.weigh_error * normal(s);
    return 0;
}

static int sim_set_ballast(void *self, double mass, char *err, size_t errlen)
{
    struct sim *s = self;
    if (s->ballast + mass < 0.0) {
        snprintf(err, errlen, "ballast %+.1f kg: only %.1f kg of ballast is loaded", mass,
                 s->ballast);
        return BENCH_REFUSED;
    }
    if (wait_for(s, 120.0, err, errlen)) return BENCH_STOPPED;
    s->ballast += mass;
    return 0;
}

static int sim_read_pressure(void *self, double *pressure, char *err, size_t errlen)
{
    struct sim *s = self;
    if (wait_for(s, 0.5, err, errlen)) return BENCH_STOPPED;
    *pressure = sense(s, BENCH_PRESSURE, air_now(s));
    return 0;
}

/* The controller fills the actuators until its transducer reads the command, then closes the
 * valve: a transducer's gain error is a set-point error. */
static int sim_set_pressure(void *self, double pressure, double timeout, char *err, size_t errlen)
{
    struct sim *s = self;
    double fill = 20.0, from = air_now(s);
    if (fill > timeout) {
        if (elapse(s, timeout, from, from + (pressure - from) * timeout / fill, timeout, err,
                   errlen))
            return BENCH_STOPPED;
        snprintf(err, errlen, "the actuators did not reach %.0f Pa within the timeout, %g s",
                 pressure, timeout);
        return BENCH_TIMEOUT;
    }
    if (elapse(s, fill, from, pressure, fill, err, errlen)) return BENCH_STOPPED;
    s->p_set = pressure / ((1.0 + s->gain[BENCH_PRESSURE]) * (1.0 + s->p.pressure_gain));
    s->t_set = s->clock;
    s->vented = pressure == 0.0;
    return 0;
}

static int sim_zero_point(void *self, double timeout, char *err, size_t errlen)
{
    struct sim *s = self;
    if (10.0 > timeout) {
        snprintf(err, errlen, "the zero point took longer than the timeout, %g s", timeout);
        return BENCH_TIMEOUT;
    }
    if (wait_for(s, 10.0, err, errlen)) return BENCH_STOPPED;
    s->offset[BENCH_DISPLACEMENT] = s->offset[BENCH_STROKE] = 0.0;
    return 0;
}

static int sim_raise(void *self, double height, double timeout, char *err, size_t errlen)
{
    struct sim *s = self;
    double travel = fabs(height - s->height) / s->p.raise_speed;
    double way = height > s->height ? 1.0 : -1.0;
    if (travel > timeout) {
        if (elapse(s, timeout, s->height, s->height + way * s->p.raise_speed * timeout, timeout,
                   err, errlen))
            return BENCH_STOPPED;
        snprintf(err, errlen, "the lift did not reach %.3f m within the timeout, %g s", height,
                 timeout);
        return BENCH_TIMEOUT;
    }
    if (elapse(s, travel + 5.0, s->height, height, travel, err, errlen)) return BENCH_STOPPED;
    s->height = fmax(height + s->p.height_error * normal(s), 1e-3);
    return 0;
}

/* The height is read off the displacement sensor: minus the basket's displacement. */
static int sim_read_height(void *self, double *height, char *err, size_t errlen)
{
    struct sim *s = self;
    if (wait_for(s, 0.5, err, errlen)) return BENCH_STOPPED;
    *height = -sense(s, BENCH_DISPLACEMENT, -s->height);
    return 0;
}

/* Zeroing the platform and the sensors at rest: their offsets go (not the displacement's,
 * which the zero point sets, nor the inclinometer's). */
static int sim_zero(void *self, char *err, size_t errlen)
{
    struct sim *s = self;
    if (wait_for(s, 2.0, err, errlen)) return BENCH_STOPPED;
    int zeroed[] = {BENCH_FORCE, BENCH_DRAG, BENCH_LIFT, BENCH_ACCEL, BENCH_AXLE_ACCEL};
    for (size_t i = 0; i < sizeof zeroed / sizeof *zeroed; i++)
        s->offset[zeroed[i]] = 0.0;
    return 0;
}

static int sim_hold(void *self, double seconds, char *err, size_t errlen)
{
    return wait_for(self, seconds, err, errlen);
}

/* A persistent dropout fails the self-test; line interference (a dropout that lasts some
 * drops) does not show in it. */
static int sim_check_sensors(void *self, char *report, size_t reportlen)
{
    struct sim *s = self;
    if (wait_for(s, 60.0, report, reportlen)) return BENCH_STOPPED;
    if (s->p.dropout_channel >= 0 && s->p.dropout_drops == 0) {
        snprintf(report, reportlen, "sensor %s fails its self-test: no signal",
                 drop_channels[bench_channel_map[s->p.dropout_channel]].name);
        return BENCH_FAULT;
    }
    return 0;
}

static int sim_arm(void *self, double rate, double duration, char *err, size_t errlen)
{
    struct sim *s = self;
    if (wait_for(s, 1.0, err, errlen)) return BENCH_STOPPED;
    s->rate = rate;
    s->duration = duration;
    return 0;
}

static int sim_release(void *self, double timeout, char *err, size_t errlen)
{
    struct sim *s = self;
    if (s->stuck_left != 0) {
        if (s->stuck_left > 0) s->stuck_left--;
        if (wait_for(s, timeout, err, errlen)) return BENCH_STOPPED;
        snprintf(err, errlen, "the electromagnetic lock did not open within the timeout, %g s",
                 timeout);
        return BENCH_TIMEOUT;
    }
    s->lock_delay = fmax(s->p.lock_delay + s->p.lock_jitter * normal(s), 0.0);
    return 0;
}

/* A second-order Butterworth low-pass at fc for samples at fs (bilinear transform), run
 * forward as the acquisition's analogue filter would, from rest at its first input: one for
 * each measured channel (1 .. BENCH_NMEASURED - 1), a row of them at a time. */
#define NFILTER (BENCH_NMEASURED - 1)
struct lowpass {
    double b0, b1, a1, a2;
    double x1[NFILTER], x2[NFILTER], y1[NFILTER], y2[NFILTER];
};

static void lowpass_start(struct lowpass *f, double fc, double fs, const double *in)
{
    double k = tan(M_PI * fc / fs), q = sqrt(2.0), norm = 1.0 / (1.0 + q * k + k * k);
    f->b0 = k * k * norm;
    f->b1 = 2.0 * f->b0;
    f->a1 = 2.0 * (k * k - 1.0) * norm;
    f->a2 = (1.0 - q * k + k * k) * norm;
    for (int c = 0; c < NFILTER; c++)
        f->x1[c] = f->x2[c] = f->y1[c] = f->y2[c] = in[c];
}

/* in[c] filtered, in place; the channels side by side, for the compiler to pair */
static void lowpass_row(struct lowpass *f, double *in)
{
    const double b0 = f->b0, b1 = f->b1, a1 = f->a1, a2 = f->a2;
    for (int c = 0; c < NFILTER; c++) {
        double out = b0 * in[c] + b1 * f->x1[c] + b0 * f->x2[c] - a1 * f->y1[c] - a2 * f->y2[c];
        f->x2[c] = f->x1[c];
        f->x1[c] = in[c];
        f->y2[c] = f->y1[c];
        f->y1[c] = out;
        in[c] = out;
    }
}

static int sim_capture(void *self, struct bench_record *rec, double timeout,
                       volatile sig_atomic_t *stop, char *err, size_t errlen)
{
    (void)stop; /* a wait in real time asks the layer's monitor, which answers the interrupt */
    struct sim *s = self;
    if (s->duration > timeout) {
        snprintf(err, errlen, "the acquisition's %g s exceed the timeout, %g s", s->duration,
                 timeout);
        return BENCH_TIMEOUT;
    }
    double fs = s->rate * s->p.oversample;
    double fc = s->p.filter_cutoff == 0.0 ? 0.25 * s->rate : s->p.filter_cutoff; /* < 0: none */
    /* the truth: the rig model from the lock's opening, at the body's mass and height and the
     * air the actuators hold then */
    struct gear g;
    struct rig r;
    memset(&g, 0, sizeof g);
    memset(&r, 0, sizeof r);
    if (gear_copy(&g, &s->gear) || rig_copy(&r, &s->rig)) {
        gear_free(&g);
        rig_free(&r);
        snprintf(err, errlen, "out of memory for the virtual rig's truth");
        return BENCH_FAULT;
    }
    g.sprung_mass = body_mass(s) - g.unsprung_mass;
    s->clock += s->lock_delay;
    r.lift_pressure = air_now(s);
    r.lift_ratio = 0.0; /* no air: no lift (the condition's ratio below is 0 too) */
    if (s->p.guide_friction >= 0.0) r.guide_friction = s->p.guide_friction;
    struct drop_condition c = {.sink_speed = 0.0,
                               .lift_ratio = 0.0,
                               .release_height = s->height,
                               .drop_mass = 0.0, /* the body's: g is set to it above */
                               .attitude = s->p.attitude,
                               .horizontal_speed = s->p.horizontal_speed};
    struct drop_options o;
    drop_options_default(&o);
    o.duration = s->duration;
    o.rate = fs;
    o.start_height = s->height;         /* the truth falls from the release, guides and all */
    o.keep_history = DROP_HISTORY_ONLY; /* the truth's metrics are not the bench's */
    struct drop_result truth;
    memset(&truth, 0, sizeof truth);
    int rc = drop_run(&g, &r, DROP_RIG, &c, &o, &truth);
    gear_free(&g);
    rig_free(&r);
    int stopped = wait_for(s, s->duration, err, errlen); /* the acquisition's time */
    s->height = 0.0;
    if (rc || stopped) {
        if (!stopped) snprintf(err, errlen, "the virtual rig's drop failed: %s", truth.message);
        drop_result_free(&truth);
        return stopped ? BENCH_STOPPED : BENCH_FAULT;
    }

    /* the truth at the fine rate, on the acquisition's time base (from the release command),
     * filtered, then sampled: a row at a time, every os-th kept */
    size_t os = (size_t)s->p.oversample, fine = (size_t)floor(s->duration * fs) + 1,
           n = (fine - 1) / os + 1;
    rec->h.data = malloc(n * BENCH_NCH * sizeof *rec->h.data);
    if (!rec->h.data) {
        drop_result_free(&truth);
        snprintf(err, errlen, "out of memory for %zu samples", n);
        return BENCH_FAULT;
    }
    const struct drop_history *th = &truth.history;
    size_t tn = th->n;
    struct lowpass f = {0};
    for (size_t i = 0; i < fine; i++) {
        /* the truth at the record's time less the lock's delay, linear between its samples */
        double tau = (double)i / fs, tt = tau - s->lock_delay, at = tt > 0.0 ? tt * fs : 0.0;
        size_t k = (size_t)floor(at);
        double w = at - (double)k;
        if (k + 1 >= tn) k = tn - 1, w = 0.0;
        const double *r0 = th->data + k * (size_t)th->nch, *r1 = w > 0.0 ? r0 + th->nch : r0;
        double x[BENCH_NMEASURED];
        x[BENCH_TIME] = tau;
        for (int c = BENCH_TIME + 1; c < BENCH_ATTITUDE; c++) { /* the rig model's channels */
            int d = bench_channel_map[c];
            x[c] = r0[d] + w * (r1[d] - r0[d]);
        }
        if (tt <= 0.0) x[BENCH_ACCEL] = x[BENCH_AXLE_ACCEL] = 0.0; /* held by the lock */
        /* the pitch an unbalanced lift gives the basket on its guides */
        x[BENCH_ATTITUDE] = s->p.attitude + s->p.pitch_compliance * s->p.imbalance * x[BENCH_LIFT] *
                                                s->p.actuator_arm;
        if (fc > 0.0) {
            if (i == 0) lowpass_start(&f, fc, fs, x + 1);
            lowpass_row(&f, x + 1);
        }
        if (i % os == 0) memcpy(rec->h.data + i / os * BENCH_NCH, x, sizeof x);
    }
    drop_result_free(&truth);
    int dropout = s->p.dropout_channel >= 0 && (s->p.dropout_drops == 0 || s->dropout_left > 0);
    if (dropout && s->dropout_left > 0) s->dropout_left--;
    for (size_t j = 0; j < n; j++) {
        double *out = rec->h.data + j * BENCH_NCH;
        for (int ch = 1; ch < BENCH_NMEASURED; ch++) {
            out[ch] = sense(s, ch, out[ch]);
            if (dropout && ch == s->p.dropout_channel && out[BENCH_TIME] >= s->p.dropout_time)
                out[ch] = 0.0; /* a dead line */
        }
        out[BENCH_STRUT_FORCE] = NAN;
    }
    rec->h.n = rec->h.cap = n;
    rec->h.nch = BENCH_NCH;
    rec->h.map = bench_channel_map;
    rec->rate = s->rate;
    return 0;
}

static int sim_safe(void *self, char *err, size_t errlen)
{
    struct sim *s = self;
    if (!s->vented || s->height > 0.0) /* lowered, vented: never stopped (the layer says so) */
        elapse(s, 10.0 + s->height / s->p.raise_speed, s->height, 0.0, s->height / s->p.raise_speed,
               err, errlen);
    s->vented = 1;
    s->p_set = 0.0;
    s->height = 0.0;
    return 0;
}

static void sim_close(void *self)
{
    struct sim *s = self;
    if (!s) return;
    gear_free(&s->gear);
    rig_free(&s->rig);
    free(s);
}

static const struct bench_driver sim_driver = {
    "sim",           sim_identify,      sim_clock,        sim_read_filling,  sim_weigh,
    sim_set_ballast, sim_read_pressure, sim_set_pressure, sim_zero_point,    sim_raise,
    sim_read_height, sim_zero,          sim_hold,         sim_check_sensors, sim_arm,
    sim_release,     sim_capture,       sim_safe,         sim_close,         sim_monitor,
};

int bench_sim_new(const struct gear *g, const struct rig *r, const struct bench_sim_params *p,
                  const char *name, const struct bench_driver **d, void **self, char *err,
                  size_t errlen)
{
    if (p->dropout_channel >= BENCH_NMEASURED || p->dropout_channel == BENCH_TIME ||
        p->dropout_channel < -1) {
        snprintf(err, errlen, "faults.dropout: channel %d is not a bench sensor",
                 p->dropout_channel);
        return -1;
    }
    if (!(p->wait_scale >= 0.0) || p->wait_scale > 1.0) {
        snprintf(err, errlen,
                 "wait_scale %g: expected 0 (no waiting) to 1 (the rig's own time), s of wall "
                 "clock per s of the bench's",
                 p->wait_scale);
        return -1;
    }
    if (!(p->oversample >= 1.0) || p->oversample > 64.0 || !(p->raise_speed > 0.0)) {
        snprintf(err, errlen,
                 "oversample %g (expected 1 to 64) or raise_speed %g m/s (expected > 0)",
                 p->oversample, p->raise_speed);
        return -1;
    }
    struct sim *s = calloc(1, sizeof *s);
    if (!s || gear_copy(&s->gear, g) || rig_copy(&s->rig, r)) {
        if (s) gear_free(&s->gear), rig_free(&s->rig);
        free(s);
        snprintf(err, errlen, "out of memory for the virtual rig");
        return -1;
    }
    s->p = *p;
    s->p.oversample = floor(p->oversample);
    snprintf(s->name, sizeof s->name, "%s", name && *name ? name : "virtual rig");
    s->rng = p->seed;
    for (int c = 1; c < BENCH_NMEASURED; c++) {
        s->gain[c] = p->gain_error * normal(s);
        s->offset[c] = p->offset * full_scale[c] * normal(s);
    }
    s->vented = 1;
    s->stuck_left = p->lock_stuck;
    s->dropout_left = p->dropout_drops;
    /* the strut as charged, which the filling check reads */
    if (p->filling_error != 0.0) s->gear.strut.air.pressure *= 1.0 + p->filling_error;
    *d = &sim_driver;
    *self = s;
    return 0;
}
