/* The `modbus` driver: a rig controller over Modbus TCP through a register map, with the
 * heartbeat its watchdog needs (docs/bench.md, "A real rig controller over Modbus TCP"). */
#define _POSIX_C_SOURCE 200809L

#include "modbus.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <modbus/modbus.h>

const struct bench_mb_command_def bench_mb_commands[BENCH_MB_NCOMMANDS] = {
    [BENCH_MB_PRESSURISE] = {"pressurise", {"pressure"}, {"Pa"}, 1},
    [BENCH_MB_VENT] = {"vent", {0}, {0}, 0},
    [BENCH_MB_RAISE] = {"raise", {"height"}, {"m"}, 1},
    [BENCH_MB_LOCK] = {"lock", {0}, {0}, 0},
    [BENCH_MB_ZERO_POINT] = {"zero_point", {0}, {0}, 1},
    [BENCH_MB_ZERO] = {"zero", {0}, {0}, 1},
    [BENCH_MB_BALLAST] = {"ballast", {"mass"}, {"kg"}, 0},
    [BENCH_MB_HOLD] = {"hold", {"seconds"}, {"s"}, 0},
    [BENCH_MB_SELF_TEST] = {"self_test", {0}, {0}, 0},
    [BENCH_MB_ARM] = {"arm", {"rate", "duration"}, {"Hz", "s"}, 1},
    [BENCH_MB_RELEASE] = {"release", {0}, {0}, 1},
    [BENCH_MB_SAFE] = {"safe", {0}, {0}, 1},
};

const struct bench_mb_reading_def bench_mb_readings[BENCH_MB_NREADINGS] = {
    [BENCH_MB_MASS] = {"mass", "kg", 1},         [BENCH_MB_FILLING] = {"filling", "Pa", 0},
    [BENCH_MB_PRESSURE] = {"pressure", "Pa", 1}, [BENCH_MB_HEIGHT] = {"height", "m", 1},
    [BENCH_MB_LOCKED] = {"locked", "1", 0},
};

/* ---- the encodings ------------------------------------------------------------------------ */

int bench_mb_width(const struct bench_mb_point *p)
{
    if (p->table == BENCH_MB_COIL || p->table == BENCH_MB_DISCRETE) return 1;
    if (p->length > 0) return p->length;
    return p->type == BENCH_MB_U16 || p->type == BENCH_MB_I16 ? 1 : 2;
}

/* A message about point p: "map:line: field: ..." */
static void point_err(const struct bench_mb_point *p, const char *path, char *err, size_t errlen,
                      const char *what)
{
    if (p->line)
        snprintf(err, errlen, "%s:%d: %s: %s", path ? path : "the map", p->line, p->name, what);
    else
        snprintf(err, errlen, "%s: %s: %s", path ? path : "the map", p->name, what);
}

int bench_mb_encode(const struct bench_mb_point *p, const char *path, double v, uint16_t *regs,
                    char *err, size_t errlen)
{
    static const char *const types[] = {"u16", "i16", "u32", "i32", "f32"};
    static const double lo[] = {0.0, -32768.0, 0.0, -2147483648.0},
                        hi[] = {65535.0, 32767.0, 4294967295.0, 2147483647.0};
    char what[160];
    if (p->table == BENCH_MB_COIL || p->table == BENCH_MB_DISCRETE) {
        regs[0] = v != 0.0;
        return 0;
    }
    double x = v / p->scale; /* the raw count (or the value in the map's unit) */
    if (!isfinite(x) ||
        (p->type != BENCH_MB_F32 && (x < lo[p->type] - 0.5 || x > hi[p->type] + 0.5)) ||
        (p->type == BENCH_MB_F32 && fabs(x) > 3.4e38)) {
        snprintf(what, sizeof what, "%g (SI) does not fit its register's type, %s%s", v,
                 types[p->type],
                 p->type == BENCH_MB_U16 || p->type == BENCH_MB_U32 ? " (unsigned)" : "");
        point_err(p, path, err, errlen, what);
        return -1;
    }
    uint32_t raw;
    if (p->type == BENCH_MB_F32) {
        float f = (float)x;
        memcpy(&raw, &f, sizeof raw);
    } else {
        double r = nearbyint(x);
        r = fmin(fmax(r, lo[p->type]), hi[p->type]);
        raw = r < 0.0 ? (uint32_t)(int32_t)r : (uint32_t)r;
    }
    if (bench_mb_width(p) == 1) {
        regs[0] = (uint16_t)(raw & 0xffffu);
    } else { /* abcd: the high word first, as Modbus sends a 16-bit register; cdab: swapped */
        uint16_t high = (uint16_t)(raw >> 16), low = (uint16_t)(raw & 0xffffu);
        regs[0] = p->cdab ? low : high;
        regs[1] = p->cdab ? high : low;
    }
    return 0;
}

double bench_mb_decode(const struct bench_mb_point *p, const uint16_t *regs)
{
    if (p->table == BENCH_MB_COIL || p->table == BENCH_MB_DISCRETE) return regs[0] ? 1.0 : 0.0;
    uint32_t raw = regs[0];
    if (bench_mb_width(p) == 2)
        raw = p->cdab ? (uint32_t)regs[1] << 16 | regs[0] : (uint32_t)regs[0] << 16 | regs[1];
    double x;
    switch (p->type) {
    case BENCH_MB_I16: x = (int16_t)(uint16_t)raw; break;
    case BENCH_MB_I32: x = (double)(int32_t)raw; break;
    case BENCH_MB_F32: {
        float f;
        memcpy(&f, &raw, sizeof f);
        x = f;
        break;
    }
    default: x = raw;
    }
    return x * p->scale;
}

size_t bench_mb_points(const struct bench_mb_map *m, const struct bench_mb_point **out)
{
    size_t n = 0;
    out[n++] = &m->heartbeat;
    out[n++] = &m->done;
    out[n++] = &m->result;
    out[n++] = &m->message;
    for (int c = 0; c < BENCH_MB_NCOMMANDS; c++) {
        out[n++] = &m->command[c];
        for (int k = 0; k < BENCH_MB_NSETPOINTS; k++)
            out[n++] = &m->setpoint[c][k];
    }
    for (int r = 0; r < BENCH_MB_NREADINGS; r++)
        out[n++] = &m->reading[r];
    out[n++] = &m->capture.ready;
    out[n++] = &m->capture.samples;
    out[n++] = &m->capture.rate;
    out[n++] = &m->capture.offset;
    for (int c = 0; c < BENCH_NMEASURED; c++)
        out[n++] = &m->capture.channel[c];
    return n;
}

long bench_mb_span(const struct bench_mb_map *m, const struct bench_mb_point *p)
{
    long w = bench_mb_width(p);
    for (int c = 0; c < BENCH_NMEASURED; c++)
        if (p == &m->capture.channel[c]) return w * m->capture.window;
    return w;
}

/* Coils and discrete inputs share no address space with registers; holding and input
 * registers are tables of their own too. */
int bench_mb_check(const struct bench_mb_map *m, char *err, size_t errlen)
{
    const struct bench_mb_point *p[BENCH_MB_MAXPOINTS];
    size_t n = bench_mb_points(m, p);
    char what[300];
    for (size_t i = 0; i < n; i++) {
        if (!p[i]->table) continue;
        /* a block (length) is the message's only: every other point is read into and
         * written from one or two registers */
        if (p[i] == &m->message ? p[i]->length < 1 || p[i]->length > 120 : p[i]->length != 0) {
            snprintf(what, sizeof what, "length %d: %s", p[i]->length,
                     p[i] == &m->message ? "expected 1 to 120 registers"
                                         : "applies to handshake.message only");
            point_err(p[i], m->path, err, errlen, what);
            return -1;
        }
        long end = p[i]->address + bench_mb_span(m, p[i]);
        if (p[i]->address < 0 || end > 65536) {
            snprintf(what, sizeof what,
                     "address %d: its %ld registers run past the protocol's 65535", p[i]->address,
                     bench_mb_span(m, p[i]));
            point_err(p[i], m->path, err, errlen, what);
            return -1;
        }
        for (size_t j = 0; j < i; j++) {
            if (p[j]->table != p[i]->table) continue;
            long a0 = p[i]->address, b0 = p[j]->address, b1 = b0 + bench_mb_span(m, p[j]);
            /* commands may share one register, each with a value of its own */
            int shared = p[i]->value != p[j]->value && a0 == b0 && bench_mb_span(m, p[i]) == 1 &&
                         bench_mb_span(m, p[j]) == 1 && p[i]->table == BENCH_MB_HOLDING &&
                         p[i]->value > 0 && p[j]->value > 0;
            if (!shared && a0 < b1 && b0 < end) {
                snprintf(what, sizeof what, "address %d overlaps %s (address %d, line %d)",
                         p[i]->address, p[j]->name, p[j]->address, p[j]->line);
                point_err(p[i], m->path, err, errlen, what);
                return -1;
            }
        }
    }
    /* a period under 10 ms would have the heartbeat's thread hammer the controller (1e-6 s: a
     * million writes a second, a core spent) */
    if (!(m->watchdog > 0.0) || !(m->heartbeat_period >= 0.01) ||
        m->heartbeat_period > 0.5 * m->watchdog) {
        snprintf(what, sizeof what,
                 "period %g s with the controller's watchdog %g s: expected a period of 0.01 s "
                 "or more and at most half the watchdog, so that one lost beat does not trip it",
                 m->heartbeat_period, m->watchdog);
        point_err(&m->heartbeat, m->path, err, errlen, what);
        return -1;
    }
    if (m->capture.window < 1 || m->capture.window > 4096) {
        snprintf(err, errlen, "%s: capture.window = %d: expected 1 to 4096 samples", m->path,
                 m->capture.window);
        return -1;
    }
    return 0;
}

/* ---- the driver --------------------------------------------------------------------------- */

struct mb {
    struct bench_mb_map map;
    char host[256], port[16], name[128];
    int unit, retries;
    double timeout, t0;
    double deadline; /* monotonic s the driver call under way must end by (its timeout) */
    volatile sig_atomic_t *stop;
    int (*monitor)(void *ctx, double now); /* the layer's (bench_driver.monitor), or NULL */
    void *monitor_ctx;
    modbus_t *ctx; /* the commands' connection; NULL while lost */
    int unsafe;
    char unsafe_why[600];
    double armed_rate, armed_duration;
    /* the heartbeat's thread, with its own connection */
    pthread_t thread;
    int running;
    pthread_mutex_t lock;
    pthread_cond_t wake;
    int quit;
    double beat_ok; /* monotonic s of the last heartbeat the controller took */
    char beat_err[200];
    uint16_t beat;
};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A driver call begins: it ends within the bench's timeout, whatever its requests meet. */
static void begin(struct mb *m)
{
    m->deadline = now() + m->timeout;
}

static void nap(double seconds)
{
    struct timespec ts = {(time_t)seconds, (long)((seconds - floor(seconds)) * 1e9)};
    nanosleep(&ts, NULL);
}

/* A request on ctx bounded by t, s, whole: libmodbus waits its response timeout for the
 * answer's first bytes and its byte timeout for each later read, so half of t for the first
 * and the other half spread over the 260 bytes an answer has at most (a controller that
 * trickles its answer a byte at a time still ends within t). */
static void bound_request(modbus_t *ctx, double t)
{
    double first = 0.5 * t, later = fmax(0.5 * t / MODBUS_TCP_MAX_ADU_LENGTH, 0.001);
    modbus_set_response_timeout(ctx, (uint32_t)first, (uint32_t)((first - floor(first)) * 1e6));
    modbus_set_byte_timeout(ctx, (uint32_t)later, (uint32_t)((later - floor(later)) * 1e6));
}

/* A new connection to the controller, its connect and each request bounded by t, s. */
static modbus_t *connect_within(const struct mb *m, double t, char *err, size_t errlen)
{
    modbus_t *ctx = modbus_new_tcp_pi(m->host, m->port);
    if (!ctx) {
        snprintf(err, errlen, "modbus %s:%s: %s", m->host, m->port, modbus_strerror(errno));
        return NULL;
    }
    modbus_set_slave(ctx, m->unit);
    bound_request(ctx, t);
    modbus_set_error_recovery(ctx, MODBUS_ERROR_RECOVERY_NONE);
    if (modbus_connect(ctx) == -1) {
        snprintf(err, errlen, "modbus %s:%s: cannot connect: %s", m->host, m->port,
                 modbus_strerror(errno));
        modbus_free(ctx);
        return NULL;
    }
    return ctx;
}

/* The commands' connection, bounded by the bench's timeout. */
static modbus_t *connect_to(const struct mb *m, char *err, size_t errlen)
{
    return connect_within(m, m->timeout, err, errlen);
}

static void disconnect(modbus_t **ctx)
{
    if (!*ctx) return;
    modbus_close(*ctx);
    modbus_free(*ctx);
    *ctx = NULL;
}

/* One request on ctx: read (write 0) or write a point's registers or coil. */
static int request(modbus_t *ctx, const struct bench_mb_point *p, uint16_t *regs, int count,
                   int write)
{
    uint8_t bits[1];
    switch (p->table) {
    case BENCH_MB_HOLDING:
        if (write)
            return count == 1 ? modbus_write_register(ctx, p->address, regs[0])
                              : modbus_write_registers(ctx, p->address, count, regs);
        return modbus_read_registers(ctx, p->address, count, regs);
    case BENCH_MB_INPUT:
        if (write) return errno = EMBXILFUN, -1;
        return modbus_read_input_registers(ctx, p->address, count, regs);
    case BENCH_MB_COIL:
        if (write) return modbus_write_bit(ctx, p->address, regs[0] != 0);
        if (modbus_read_bits(ctx, p->address, 1, bits) != 1) return -1;
        regs[0] = bits[0];
        return 1;
    case BENCH_MB_DISCRETE:
        if (write) return errno = EMBXILFUN, -1;
        if (modbus_read_input_bits(ctx, p->address, 1, bits) != 1) return -1;
        regs[0] = bits[0];
        return 1;
    }
    return errno = EINVAL, -1;
}

/* Marks the bench unsafe: no command goes out any more but the safe state's. */
static int lost(struct mb *m, const char *why, int retries, char *err, size_t errlen)
{
    char tries[40];
    snprintf(tries, sizeof tries, "%d reconnect%s", retries, retries == 1 ? "" : "s");
    if (!m->unsafe)
        snprintf(m->unsafe_why, sizeof m->unsafe_why,
                 "the connection to the controller at %.100s:%s is lost (%.200s) and %s failed: "
                 "the bench is unsafe",
                 m->host, m->port, why, tries);
    m->unsafe = 1;
    snprintf(err, errlen, "%s", m->unsafe_why);
    return BENCH_FAULT;
}

/* A point read or written on the commands' connection, reconnecting up to retries times when
 * the connection fails (an exception the controller answers is its refusal, never retried).
 * once: a write that must not be repeated blindly (a command's trigger): after a reconnect
 * it returns 1 for the caller to find out whether the controller took it. */
static int transfer(struct mb *m, const struct bench_mb_point *p, uint16_t *regs, int count,
                    int write, int once, char *err, size_t errlen)
{
    char why[200] = "not connected";
    int attempt;
    for (attempt = 0; attempt <= m->retries; attempt++) {
        /* each request and connect waits at most the call's time left (and a second more,
         * so that the last read of a wait is not cut short): the retries of a controller
         * that has stopped answering never outlast the call's timeout */
        double left = fmin(m->timeout, m->deadline + 1.0 - now());
        if (!(left > 0.001)) {
            if (attempt == 0) snprintf(why, sizeof why, "no answer on %s", p->name);
            snprintf(why + strlen(why), sizeof why - strlen(why),
                     " within the call's timeout, %g s", m->timeout);
            break;
        }
        if (!m->ctx) {
            m->ctx = connect_within(m, left, why, sizeof why);
            if (!m->ctx) continue;
            if (once && attempt > 0) return 1;
        }
        bound_request(m->ctx, left);
        if (request(m->ctx, p, regs, count, write) != -1) return 0;
        int e = errno;
        if (e >= MODBUS_ENOBASE && e != EMBBADDATA && e != EMBBADCRC) {
            char what[200];
            snprintf(what, sizeof what, "the controller answers %s at address %d",
                     modbus_strerror(e), p->address);
            point_err(p, m->map.path, err, errlen, what);
            return BENCH_FAULT;
        }
        snprintf(why, sizeof why, "%s on %s", modbus_strerror(e), p->name);
        disconnect(&m->ctx);
    }
    return lost(m, why, attempt > m->retries ? m->retries : attempt, err, errlen);
}

/* 0 while the bench may take commands: connected, and the heartbeat reaching the controller
 * within its watchdog's time. */
static int live(struct mb *m, char *err, size_t errlen)
{
    if (m->unsafe) {
        snprintf(err, errlen, "%s", m->unsafe_why);
        return BENCH_FAULT;
    }
    pthread_mutex_lock(&m->lock);
    double silent = now() - m->beat_ok;
    char why[200];
    snprintf(why, sizeof why, "%s", m->beat_err);
    pthread_mutex_unlock(&m->lock);
    if (silent > m->map.watchdog) {
        snprintf(m->unsafe_why, sizeof m->unsafe_why,
                 "the heartbeat has not reached the controller for %.1f s (%s), past its "
                 "watchdog's %g s: the controller has made the rig safe by itself; the bench is "
                 "unsafe",
                 silent, why, m->map.watchdog);
        m->unsafe = 1;
        snprintf(err, errlen, "%s", m->unsafe_why);
        return BENCH_FAULT;
    }
    return 0;
}

static int read_point(struct mb *m, const struct bench_mb_point *p, double *v, char *err,
                      size_t errlen)
{
    uint16_t regs[2];
    int rc = transfer(m, p, regs, bench_mb_width(p), 0, 0, err, errlen);
    if (rc == 0) *v = bench_mb_decode(p, regs);
    return rc;
}

static int write_point(struct mb *m, const struct bench_mb_point *p, double v, char *err,
                       size_t errlen)
{
    uint16_t regs[2];
    if (bench_mb_encode(p, m->map.path, v, regs, err, errlen)) return BENCH_REFUSED;
    return transfer(m, p, regs, bench_mb_width(p), 1, 0, err, errlen);
}

/* The controller's message block as text (two characters a register, the first high). */
static void read_message(struct mb *m, char *out, size_t n)
{
    const struct bench_mb_point *p = &m->map.message;
    uint16_t regs[128];
    char err[64];
    out[0] = '\0';
    if (!p->table || transfer(m, p, regs, p->length, 0, 0, err, sizeof err)) return;
    size_t k = 0;
    for (int i = 0; i < p->length && k + 2 < n; i++) {
        char c[2] = {(char)(regs[i] >> 8), (char)(regs[i] & 0xff)};
        for (int j = 0; j < 2; j++) {
            if (!c[j]) goto end;
            out[k++] = (unsigned char)c[j] < 0x20 || (unsigned char)c[j] >= 0x7f ? '?' : c[j];
        }
    }
end:
    out[k] = '\0';
}

/* Whether a wait is to end: the host's interrupt flag, or the layer's monitor (told the latest
 * value of what the wait is for, NAN when none is read) asking it to stop. */
static int stopped(struct mb *m, double value)
{
    return (m->stop && *m->stop) || (m->monitor && m->monitor(m->monitor_ctx, value));
}

/* Waits for the done counter to move from before; the timeout ends the wait, and so does
 * stop when the wait is stoppable (the safe state's never is: it is what an interrupt asks for).
 * watch (or NULL): the reading the wait is for, read a few times a second for the monitor. */
static int await_done(struct mb *m, const char *what, uint16_t before, double timeout,
                      int stoppable, const struct bench_mb_point *watch, char *err, size_t errlen)
{
    double t_end = fmin(now() + timeout, m->deadline), pause = 0.001, t_watch = now(), latest = NAN;
    for (;;) {
        double v;
        int rc = read_point(m, &m->map.done, &v, err, errlen);
        if (rc) return rc;
        if ((uint16_t)v != before) return 0;
        if (watch && watch->table && m->monitor && now() >= t_watch) {
            if ((rc = read_point(m, watch, &latest, err, errlen))) return rc;
            t_watch = now() + 0.2;
        }
        if (stoppable && stopped(m, latest)) {
            snprintf(err, errlen, "%s: interrupted while the controller carried it out", what);
            return BENCH_STOPPED;
        }
        if (now() > t_end) {
            snprintf(err, errlen, "%s: the controller did not finish it within the timeout, %g s",
                     what, timeout);
            return BENCH_TIMEOUT;
        }
        nap(pause);
        pause = fmin(2.0 * pause, 0.02);
    }
}

/* A command: its setpoints written, its trigger, the wait for the controller's done counter
 * to move, its result (the controller's message on anything but ok). */
static int command(struct mb *m, int c, const double *setpoint, double timeout, char *err,
                   size_t errlen)
{
    const char *name = bench_mb_commands[c].name;
    const struct bench_mb_point *trigger = &m->map.command[c];
    int rc = c == BENCH_MB_SAFE ? 0 : live(m, err, errlen); /* the safe state: tried always */
    if (rc) return rc;
    if (!trigger->table) {
        snprintf(err, errlen, "%s: the map names no command '%s'", m->map.path, name);
        return BENCH_REFUSED;
    }
    for (int k = 0; k < BENCH_MB_NSETPOINTS; k++)
        if (m->map.setpoint[c][k].table &&
            (rc = write_point(m, &m->map.setpoint[c][k], setpoint[k], err, errlen)))
            return rc;
    double v;
    if ((rc = read_point(m, &m->map.done, &v, err, errlen))) return rc;
    uint16_t before = (uint16_t)v, regs[1] = {(uint16_t)trigger->value};
    if (trigger->table == BENCH_MB_COIL) regs[0] = 1;
    rc = transfer(m, trigger, regs, 1, 1, 1, err, errlen);
    if (rc == 1) { /* reconnected: did the controller take the trigger before the loss? */
        if ((rc = read_point(m, &m->map.done, &v, err, errlen))) return rc;
        rc = (uint16_t)v != before ? 0 : transfer(m, trigger, regs, 1, 1, 0, err, errlen);
    }
    if (rc) return rc;
    const struct bench_mb_point *watch = c == BENCH_MB_RAISE ? &m->map.reading[BENCH_MB_HEIGHT]
                                         : c == BENCH_MB_PRESSURISE
                                             ? &m->map.reading[BENCH_MB_PRESSURE]
                                             : NULL;
    if ((rc = await_done(m, name, before, timeout, c != BENCH_MB_SAFE, watch, err, errlen)))
        return rc;
    if ((rc = read_point(m, &m->map.result, &v, err, errlen))) return rc;
    if (v == BENCH_MB_OK) return 0;
    char msg[256];
    read_message(m, msg, sizeof msg);
    if (!*msg)
        snprintf(msg, sizeof msg, "the controller did not carry out %s (result %g)", name, v);
    snprintf(err, errlen, "%s", msg);
    return v == BENCH_MB_REFUSED   ? BENCH_REFUSED
           : v == BENCH_MB_TIMEOUT ? BENCH_TIMEOUT
                                   : BENCH_FAULT;
}

static int reading(struct mb *m, int r, double *v, char *err, size_t errlen)
{
    *v = NAN;
    begin(m);
    int rc = live(m, err, errlen);
    if (rc) return rc;
    if (!m->map.reading[r].table) return 0; /* the bench does not read it */
    return read_point(m, &m->map.reading[r], v, err, errlen);
}

/* The heartbeat: an incrementing counter at the map's period on a connection of its own, so
 * that neither a long wait nor a script's long step lets the controller's watchdog trip. */
static void *heartbeat(void *arg)
{
    struct mb *m = arg;
    modbus_t *ctx = NULL;
    pthread_mutex_lock(&m->lock);
    while (!m->quit) {
        uint16_t beat = ++m->beat;
        pthread_mutex_unlock(&m->lock);
        char why[200] = "";
        /* a beat later than half the watchdog is no beat: the heartbeat's connection waits
         * no longer, so that closing the bench never waits on a dead controller for long */
        if (!ctx) ctx = connect_within(m, fmin(m->timeout, 0.5 * m->map.watchdog), why, sizeof why);
        int ok = ctx && request(ctx, &m->map.heartbeat, &beat, 1, 1) != -1;
        if (ctx && !ok) {
            snprintf(why, sizeof why, "%s", modbus_strerror(errno));
            disconnect(&ctx);
        }
        pthread_mutex_lock(&m->lock);
        if (ok)
            m->beat_ok = now();
        else
            snprintf(m->beat_err, sizeof m->beat_err, "%s", why);
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        double t = (double)ts.tv_nsec * 1e-9 + m->map.heartbeat_period;
        ts.tv_sec += (time_t)floor(t);
        ts.tv_nsec = (long)((t - floor(t)) * 1e9);
        while (!m->quit && pthread_cond_timedwait(&m->wake, &m->lock, &ts) != ETIMEDOUT) {
        }
    }
    pthread_mutex_unlock(&m->lock);
    disconnect(&ctx);
    return NULL;
}

static double mb_clock(void *self)
{
    return now() - ((struct mb *)self)->t0;
}

static int mb_identify(void *self, struct bench_info *info)
{
    struct mb *m = self;
    memset(info, 0, sizeof *info);
    snprintf(info->name, sizeof info->name, "%s", m->name);
    snprintf(info->driver, sizeof info->driver, "modbus");
    info->limits = m->map.limits;
    info->repeatable = 1;
    return 0;
}

static int mb_read_filling(void *self, double *pressure, char *err, size_t errlen)
{
    return reading(self, BENCH_MB_FILLING, pressure, err, errlen);
}

static int mb_weigh(void *self, double *mass, char *err, size_t errlen)
{
    return reading(self, BENCH_MB_MASS, mass, err, errlen);
}

static int mb_set_ballast(void *self, double mass, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    return command(m, BENCH_MB_BALLAST, (double[]){mass, 0}, m->timeout, err, errlen);
}

static int mb_read_pressure(void *self, double *pressure, char *err, size_t errlen)
{
    return reading(self, BENCH_MB_PRESSURE, pressure, err, errlen);
}

static int mb_set_pressure(void *self, double pressure, double timeout, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    if (pressure == 0.0 && m->map.command[BENCH_MB_VENT].table)
        return command(m, BENCH_MB_VENT, (double[]){0, 0}, timeout, err, errlen);
    return command(m, BENCH_MB_PRESSURISE, (double[]){pressure, 0}, timeout, err, errlen);
}

static int mb_zero_point(void *self, double timeout, char *err, size_t errlen)
{
    begin(self);
    return command(self, BENCH_MB_ZERO_POINT, (double[]){0, 0}, timeout, err, errlen);
}

/* Raised, then locked (when the controller locks on a command of its own), the lock read. */
static int mb_raise(void *self, double height, double timeout, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    int rc = command(m, BENCH_MB_RAISE, (double[]){height, 0}, timeout, err, errlen);
    if (!rc && m->map.command[BENCH_MB_LOCK].table)
        rc = command(m, BENCH_MB_LOCK, (double[]){0, 0}, timeout, err, errlen);
    double locked;
    if (!rc && m->map.reading[BENCH_MB_LOCKED].table &&
        !(rc = reading(m, BENCH_MB_LOCKED, &locked, err, errlen)) && locked != 1.0) {
        snprintf(err, errlen, "raise: the lock does not read locked after the body was raised");
        rc = BENCH_FAULT;
    }
    return rc;
}

static int mb_read_height(void *self, double *height, char *err, size_t errlen)
{
    return reading(self, BENCH_MB_HEIGHT, height, err, errlen);
}

static int mb_zero(void *self, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    return command(m, BENCH_MB_ZERO, (double[]){0, 0}, m->timeout, err, errlen);
}

/* A hold the controller times when the map names one; else waited here, the heartbeat going
 * on, Ctrl-C ending it. */
static int mb_hold(void *self, double seconds, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    if (m->map.command[BENCH_MB_HOLD].table)
        return command(m, BENCH_MB_HOLD, (double[]){seconds, 0}, seconds + m->timeout, err, errlen);
    double t_end = now() + seconds;
    while (now() < t_end) {
        int rc = live(m, err, errlen);
        if (rc) return rc;
        if (stopped(m, NAN)) {
            snprintf(err, errlen, "hold: interrupted");
            return BENCH_STOPPED;
        }
        nap(fmin(0.05, fmax(t_end - now(), 0.0)));
    }
    return 0;
}

static int mb_check_sensors(void *self, char *report, size_t reportlen)
{
    struct mb *m = self;
    begin(m);
    if (!m->map.command[BENCH_MB_SELF_TEST].table) return 0; /* none to run */
    return command(m, BENCH_MB_SELF_TEST, (double[]){0, 0}, m->timeout, report, reportlen);
}

static int mb_arm(void *self, double rate, double duration, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    int rc = command(m, BENCH_MB_ARM, (double[]){rate, duration}, m->timeout, err, errlen);
    if (!rc) m->armed_rate = rate, m->armed_duration = duration;
    return rc;
}

static int mb_release(void *self, double timeout, char *err, size_t errlen)
{
    begin(self);
    return command(self, BENCH_MB_RELEASE, (double[]){0, 0}, timeout, err, errlen);
}

/* The recorder's handover: ready, then the sample count and rate, then each channel's block
 * window by window at the offset the driver writes. */
static int mb_capture(void *self, struct bench_record *rec, double timeout,
                      volatile sig_atomic_t *stop, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    int rc = live(m, err, errlen);
    if (rc) return rc;
    double t_end = fmin(now() + timeout, m->deadline), ready = BENCH_MB_RECORDING, count, rate;
    while (!(rc = read_point(m, &m->map.capture.ready, &ready, err, errlen)) &&
           ready == BENCH_MB_RECORDING) {
        if ((stop && *stop) || stopped(m, NAN)) {
            snprintf(err, errlen, "capture: interrupted while the recorder recorded");
            return BENCH_STOPPED;
        }
        if (now() > t_end) {
            snprintf(err, errlen,
                     "capture: the recorder did not hand the drop over within the "
                     "timeout, %g s",
                     timeout);
            return BENCH_TIMEOUT;
        }
        nap(0.01);
    }
    if (rc) return rc;
    if (ready != BENCH_MB_READY) {
        read_message(m, err, errlen);
        if (!*err) snprintf(err, errlen, "capture: the recorder failed (ready = %g)", ready);
        return BENCH_FAULT;
    }
    if ((rc = read_point(m, &m->map.capture.samples, &count, err, errlen)) ||
        (rc = read_point(m, &m->map.capture.rate, &rate, err, errlen)))
        return rc;
    double most = floor(m->armed_rate * m->armed_duration) + 2.0;
    if (!(count >= 8.0) || count > most || !(rate > 0.0) || rate > 1.001 * m->armed_rate) {
        snprintf(err, errlen,
                 "capture: the recorder hands over %g samples at %g Hz for an acquisition armed "
                 "at %g Hz for %g s: expected 8 to %g samples at up to its rate",
                 count, rate, m->armed_rate, m->armed_duration, most);
        return BENCH_FAULT;
    }
    size_t n = (size_t)count, window = (size_t)m->map.capture.window;
    rec->h.data = malloc(n * BENCH_NCH * sizeof *rec->h.data);
    uint16_t *regs = malloc(window * 2 * sizeof *regs);
    if (!rec->h.data || !regs) {
        free(regs);
        bench_record_free(rec);
        snprintf(err, errlen, "out of memory for %zu samples", n);
        return BENCH_FAULT;
    }
    for (size_t j = 0; j < n; j++) {
        double *row = rec->h.data + j * BENCH_NCH;
        for (int c = 0; c < BENCH_NCH; c++)
            row[c] = NAN;
        row[BENCH_TIME] = (double)j / rate;
    }
    for (size_t off = 0; off < n && !rc; off += window) {
        size_t k = n - off < window ? n - off : window;
        rc = write_point(m, &m->map.capture.offset, (double)off, err, errlen);
        for (int c = 1; c < BENCH_NMEASURED && !rc; c++) {
            const struct bench_mb_point *p = &m->map.capture.channel[c];
            if (!p->table) continue;
            int w = bench_mb_width(p);
            /* a read carries 125 registers at most: whole samples of them */
            size_t per = (size_t)(MODBUS_MAX_READ_REGISTERS / w), done = 0;
            while (done < k && !rc) {
                size_t take = k - done < per ? k - done : per;
                struct bench_mb_point at = *p;
                at.address = p->address + (int)(done * (size_t)w);
                rc = transfer(m, &at, regs + done * (size_t)w, (int)(take * (size_t)w), 0, 0, err,
                              errlen);
                done += take;
            }
            for (size_t j = 0; j < k && !rc; j++)
                rec->h.data[(off + j) * BENCH_NCH + (size_t)c] =
                    bench_mb_decode(p, regs + j * (size_t)w);
        }
    }
    free(regs);
    if (rc) {
        bench_record_free(rec);
        return rc;
    }
    rec->h.n = rec->h.cap = n;
    rec->h.nch = BENCH_NCH;
    rec->h.map = bench_channel_map;
    rec->rate = rate;
    return 0;
}

/* The safe state: tried whatever came before (a lost connection is tried once more). */
static int mb_safe(void *self, char *err, size_t errlen)
{
    struct mb *m = self;
    begin(m);
    int was_unsafe = m->unsafe;
    char why[600];
    snprintf(why, sizeof why, "%s", m->unsafe_why);
    m->unsafe = 0;
    /* once unsafe, one reconnect tried (within the timeout), not the retries again: on a cut
     * network each safe state asked for would wait that many timeouts */
    int retries = m->retries;
    if (was_unsafe) m->retries = 1;
    int rc = command(m, BENCH_MB_SAFE, (double[]){0, 0}, m->timeout, err, errlen);
    m->retries = retries;
    if (rc && was_unsafe) {
        char msg[600];
        snprintf(msg, sizeof msg, "the safe state could not be commanded: %s", err);
        snprintf(err, errlen, "%s", msg);
    }
    if (was_unsafe) { /* safe or not, what came before stands */
        m->unsafe = 1;
        snprintf(m->unsafe_why, sizeof m->unsafe_why, "%s", why);
    }
    return rc;
}

static void mb_close(void *self)
{
    struct mb *m = self;
    if (!m) return;
    if (m->running) {
        pthread_mutex_lock(&m->lock);
        m->quit = 1;
        pthread_cond_signal(&m->wake);
        pthread_mutex_unlock(&m->lock);
        pthread_join(m->thread, NULL);
    }
    disconnect(&m->ctx);
    pthread_mutex_destroy(&m->lock);
    pthread_cond_destroy(&m->wake);
    free(m);
}

static void mb_monitor(void *self, int (*fn)(void *ctx, double now), void *ctx)
{
    struct mb *m = self;
    m->monitor = fn;
    m->monitor_ctx = ctx;
}

static const struct bench_driver modbus_driver = {
    "modbus",       mb_identify,      mb_clock,        mb_read_filling,  mb_weigh,
    mb_set_ballast, mb_read_pressure, mb_set_pressure, mb_zero_point,    mb_raise,
    mb_read_height, mb_zero,          mb_hold,         mb_check_sensors, mb_arm,
    mb_release,     mb_capture,       mb_safe,         mb_close,         mb_monitor,
};

int bench_modbus_new(const struct bench_mb_map *map, const char *host, int port, int unit,
                     double timeout, int retries, const char *name, volatile sig_atomic_t *stop,
                     const struct bench_driver **d, void **self, char *err, size_t errlen)
{
    if (port < 1 || port > 65535 || unit < 0 || unit > 255 || retries < 0 || retries > 100 ||
        !(timeout > 0.0)) {
        snprintf(err, errlen,
                 "modbus: port %d (expected 1 to 65535), unit %d (0 to 255), retries %d (0 to "
                 "100), timeout %g s (above 0)",
                 port, unit, retries, timeout);
        return -1;
    }
    if (bench_mb_check(map, err, errlen)) return -1;
    struct mb *m = calloc(1, sizeof *m);
    if (!m) {
        snprintf(err, errlen, "out of memory for the modbus driver");
        return -1;
    }
    m->map = *map;
    snprintf(m->host, sizeof m->host, "%s", host);
    snprintf(m->port, sizeof m->port, "%d", port);
    snprintf(m->name, sizeof m->name, "%s",
             name && *name ? name
             : *map->name  ? map->name
                           : "rig controller");
    m->unit = unit;
    m->retries = retries;
    m->timeout = timeout;
    m->stop = stop;
    m->t0 = now();
    pthread_mutex_init(&m->lock, NULL);
    pthread_cond_init(&m->wake, NULL);
    begin(m);
    char why[300];
    m->ctx = connect_to(m, why, sizeof why);
    /* the first beat before any command, so that the controller takes them */
    uint16_t beat = m->beat = 1;
    if (!m->ctx || transfer(m, &map->heartbeat, &beat, 1, 1, 0, why, sizeof why)) {
        snprintf(err, errlen, "%s", why);
        mb_close(m);
        return -1;
    }
    m->beat_ok = now();
    if (pthread_create(&m->thread, NULL, heartbeat, m)) {
        snprintf(err, errlen, "modbus: cannot start the heartbeat's thread");
        mb_close(m);
        return -1;
    }
    m->running = 1;
    *d = &modbus_driver;
    *self = m;
    return 0;
}
