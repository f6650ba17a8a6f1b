/* The rig emulator: a driver of the bench layer (the virtual rig) served as a Modbus TCP rig
 * controller through a register map, with the watchdog a real controller must have: past the
 * map's watchdog time without a heartbeat, the rig is made safe (docs/bench.md). The rig's
 * own time is its driver's (the virtual rig's clock runs by what each operation takes); only
 * the watchdog runs on the wall clock. */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>

#include <modbus/modbus.h>

#include "modbus.h"

#define MAXCLIENTS 16

struct bench_emulator {
    struct bench_mb_map map;
    bench_emulate_make make;
    void *make_ctx;
    const struct bench_driver *d;
    void *self;
    double timeout;
    modbus_t *ctx;
    modbus_mapping_t *regs;
    int listener, clients[MAXCLIENTS], nclients;
    FILE *log;
    /* the rig's state as the controller keeps it */
    int pressurised, raised, locked, armed;
    uint16_t done, beat;
    double beat_time; /* monotonic s of the last heartbeat; 0: none yet */
    int tripped;
    struct bench_record rec; /* the last drop's, handed over window by window */
};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The registers (or bits) of a point in the mapping. */
static uint16_t *words(struct bench_emulator *e, const struct bench_mb_point *p, uint16_t *bit)
{
    switch (p->table) {
    case BENCH_MB_HOLDING: return e->regs->tab_registers + p->address;
    case BENCH_MB_INPUT: return e->regs->tab_input_registers + p->address;
    case BENCH_MB_COIL: *bit = e->regs->tab_bits[p->address]; return bit;
    default: *bit = e->regs->tab_input_bits[p->address]; return bit;
    }
}

static void put(struct bench_emulator *e, const struct bench_mb_point *p, double v)
{
    if (!p->table) return;
    uint16_t regs[2] = {0, 0};
    char err[1400];
    if (bench_mb_encode(p, e->map.path, v, regs, err, sizeof err) && e->log)
        fprintf(e->log, "droptest emulate: %s\n", err);
    if (p->table == BENCH_MB_COIL)
        e->regs->tab_bits[p->address] = (uint8_t)regs[0];
    else if (p->table == BENCH_MB_DISCRETE)
        e->regs->tab_input_bits[p->address] = (uint8_t)regs[0];
    else
        memcpy(words(e, p, NULL), regs, (size_t)bench_mb_width(p) * sizeof *regs);
}

static double get(struct bench_emulator *e, const struct bench_mb_point *p)
{
    uint16_t bit;
    return bench_mb_decode(p, words(e, p, &bit));
}

/* The message block: text, two characters a register, the first in the high byte. */
static void put_message(struct bench_emulator *e, const char *msg)
{
    const struct bench_mb_point *p = &e->map.message;
    if (!p->table) return;
    uint16_t *w = words(e, p, NULL);
    size_t n = strlen(msg);
    for (int i = 0; i < p->length; i++) {
        size_t k = 2 * (size_t)i;
        unsigned hi = k < n ? (unsigned char)msg[k] : 0,
                 lo = k + 1 < n ? (unsigned char)msg[k + 1] : 0;
        w[i] = (uint16_t)(hi << 8 | lo);
    }
    if (p->length > 0) w[p->length - 1] &= 0xff00u; /* always terminated */
}

/* The capture's window at the offset the driver wrote. */
static void fill_window(struct bench_emulator *e)
{
    size_t off = (size_t)fmax(get(e, &e->map.capture.offset), 0.0),
           win = (size_t)e->map.capture.window;
    for (int c = 1; c < BENCH_NMEASURED; c++) {
        struct bench_mb_point p = e->map.capture.channel[c];
        if (!p.table) continue;
        int w = bench_mb_width(&p);
        for (size_t j = 0; j < win; j++) {
            size_t i = off + j;
            put(e, &p, i < e->rec.h.n ? e->rec.h.data[i * BENCH_NCH + (size_t)c] : 0.0);
            p.address += w;
        }
    }
}

/* A fresh rig (the old one kept when none can be made). */
static int session(struct bench_emulator *e, char *err, size_t errlen)
{
    const struct bench_driver *d;
    void *self;
    if (e->make(e->make_ctx, &d, &self, err, errlen)) return -1;
    if (e->self) e->d->close(e->self);
    e->d = d;
    e->self = self;
    bench_record_free(&e->rec);
    e->pressurised = e->raised = e->locked = e->armed = 0;
    put(e, &e->map.capture.ready, BENCH_MB_RECORDING);
    return 0;
}

static int rig_safe(const struct bench_emulator *e)
{
    return !e->pressurised && !e->raised && !e->armed;
}

static int heartbeat_live(const struct bench_emulator *e)
{
    return e->beat_time > 0.0 && now() - e->beat_time <= e->map.watchdog;
}

/* The rig's driver's code as the handshake's result. */
static int result_of(int rc)
{
    switch (rc) {
    case 0: return BENCH_MB_OK;
    case BENCH_REFUSED: return BENCH_MB_REFUSED;
    case BENCH_TIMEOUT: return BENCH_MB_TIMEOUT;
    default: return BENCH_MB_FAULT;
    }
}

/* Carries out command c, as the rig's driver does, with the controller's own interlocks. */
static void carry_out(struct bench_emulator *e, int c)
{
    const struct bench_driver *d = e->d;
    void *s = e->self;
    char msg[512] = "";
    double sp[BENCH_MB_NSETPOINTS] = {0, 0};
    for (int k = 0; k < BENCH_MB_NSETPOINTS; k++)
        if (e->map.setpoint[c][k].table) sp[k] = get(e, &e->map.setpoint[c][k]);
    int rc = 0;
    if (!heartbeat_live(e) && c != BENCH_MB_SAFE && c != BENCH_MB_VENT) {
        snprintf(msg, sizeof msg,
                 "%s: refused: no heartbeat within the watchdog's %g s, the controller takes no "
                 "command but the safe state",
                 bench_mb_commands[c].name, e->map.watchdog);
        rc = BENCH_REFUSED;
    } else {
        switch (c) {
        case BENCH_MB_PRESSURISE:
            rc = d->set_pressure(s, sp[0], e->timeout, msg, sizeof msg);
            if (!rc) e->pressurised = sp[0] > 0.0;
            break;
        case BENCH_MB_VENT:
            rc = d->set_pressure(s, 0.0, e->timeout, msg, sizeof msg);
            if (!rc) e->pressurised = 0;
            break;
        case BENCH_MB_RAISE:
            rc = d->raise(s, sp[0], e->timeout, msg, sizeof msg);
            if (!rc) e->raised = 1, e->locked = !e->map.command[BENCH_MB_LOCK].table;
            break;
        case BENCH_MB_LOCK:
            if (!e->raised) {
                snprintf(msg, sizeof msg, "lock: refused: the body is not raised");
                rc = BENCH_REFUSED;
            }
            e->locked = e->raised;
            break;
        case BENCH_MB_ZERO_POINT: rc = d->zero_point(s, e->timeout, msg, sizeof msg); break;
        case BENCH_MB_ZERO: rc = d->zero(s, msg, sizeof msg); break;
        case BENCH_MB_BALLAST: rc = d->set_ballast(s, sp[0], msg, sizeof msg); break;
        case BENCH_MB_HOLD: rc = d->hold(s, sp[0], msg, sizeof msg); break;
        case BENCH_MB_SELF_TEST: rc = d->check_sensors(s, msg, sizeof msg); break;
        case BENCH_MB_ARM:
            rc = d->arm(s, sp[0], sp[1], msg, sizeof msg);
            if (!rc) e->armed = 1;
            put(e, &e->map.capture.ready, BENCH_MB_RECORDING);
            break;
        case BENCH_MB_RELEASE:
            if (!e->locked || !e->armed) {
                snprintf(msg, sizeof msg,
                         "release: refused: the body is not raised and locked, or the "
                         "acquisition is not armed");
                rc = BENCH_REFUSED;
                break;
            }
            rc = d->release(s, e->timeout, msg, sizeof msg);
            if (rc) break;
            e->raised = e->locked = 0;
            { /* the recorder records the drop, and hands it over */
                char cerr[512] = "";
                bench_record_free(&e->rec);
                int crc = d->capture(s, &e->rec, e->timeout, NULL, cerr, sizeof cerr);
                e->armed = 0;
                if (crc) {
                    put(e, &e->map.capture.ready, BENCH_MB_FAILED);
                    put_message(e, cerr);
                    if (e->log) fprintf(e->log, "droptest emulate: capture: %s\n", cerr);
                } else {
                    put(e, &e->map.capture.samples, (double)e->rec.h.n);
                    put(e, &e->map.capture.rate, e->rec.rate);
                    fill_window(e);
                    put(e, &e->map.capture.ready, BENCH_MB_READY);
                }
            }
            break;
        case BENCH_MB_SAFE:
            rc = d->safe(s, msg, sizeof msg);
            if (!rc) e->pressurised = e->raised = e->locked = e->armed = 0;
            break;
        }
    }
    put(e, &e->map.result, result_of(rc));
    put_message(e, rc ? msg : "");
    put(e, &e->map.done, (double)++e->done);
    if (e->log) {
        fprintf(e->log, "droptest emulate: %s", bench_mb_commands[c].name);
        for (int k = 0; k < BENCH_MB_NSETPOINTS; k++)
            if (e->map.setpoint[c][k].table)
                fprintf(e->log, " %s %.6g %s", bench_mb_commands[c].setpoint[k], sp[k],
                        bench_mb_commands[c].unit[k]);
        fprintf(e->log, ": %s%s%s\n", rc ? "not done: " : "ok", rc ? msg : "", "");
        fflush(e->log);
    }
}

/* A reading's value, fresh from the rig, before a read request that covers it is answered. */
static void refresh(struct bench_emulator *e, int table, int addr, int count)
{
    for (int r = 0; r < BENCH_MB_NREADINGS; r++) {
        const struct bench_mb_point *p = &e->map.reading[r];
        if (p->table != table || p->address < addr || p->address >= addr + count) continue;
        double v = NAN;
        char msg[256];
        switch (r) {
        case BENCH_MB_MASS: e->d->weigh(e->self, &v, msg, sizeof msg); break;
        case BENCH_MB_FILLING: e->d->read_filling(e->self, &v, msg, sizeof msg); break;
        case BENCH_MB_PRESSURE: e->d->read_pressure(e->self, &v, msg, sizeof msg); break;
        case BENCH_MB_HEIGHT: e->d->read_height(e->self, &v, msg, sizeof msg); break;
        default: v = e->locked;
        }
        put(e, p, v);
    }
}

static int covers(const struct bench_mb_point *p, int table, int addr, int count)
{
    return p->table == table && p->address >= addr && p->address < addr + count;
}

/* After a write: a heartbeat, a capture offset, a command's trigger. */
static void written(struct bench_emulator *e, int table, int addr, int count)
{
    const struct bench_mb_map *m = &e->map;
    if (covers(&m->heartbeat, table, addr, count)) {
        e->beat_time = now();
        e->tripped = 0;
    }
    if (covers(&m->capture.offset, table, addr, count)) fill_window(e);
    for (int c = 0; c < BENCH_MB_NCOMMANDS; c++) {
        const struct bench_mb_point *p = &m->command[c];
        if (!covers(p, table, addr, count)) continue;
        double v = get(e, p);
        if (p->table == BENCH_MB_COIL ? v != 1.0 : v != p->value) continue;
        carry_out(e, c);
        put(e, p, 0.0); /* the trigger taken */
    }
}

/* The watchdog: past its time without a heartbeat, the rig made safe, once. */
static void watchdog(struct bench_emulator *e)
{
    if (e->beat_time == 0.0 || e->tripped) return;
    double silent = now() - e->beat_time;
    if (silent <= e->map.watchdog) return;
    e->tripped = 1;
    if (rig_safe(e)) return;
    char msg[256] = "";
    int rc = e->d->safe(e->self, msg, sizeof msg);
    if (!rc) e->pressurised = e->raised = e->locked = e->armed = 0;
    if (e->log) {
        fprintf(e->log, "droptest emulate: watchdog: no heartbeat for %.3f s (watchdog %g s): %s\n",
                silent, e->map.watchdog, rc ? msg : "the rig vented and lowered (safe state)");
        fflush(e->log);
    }
}

/* The span of the map's points in each table, for the mapping's size. */
static void extent(const struct bench_mb_map *m, int *bits, int *ibits, int *regs, int *iregs)
{
    const struct bench_mb_point *p[BENCH_MB_MAXPOINTS];
    size_t n = bench_mb_points(m, p);
    *bits = *ibits = *regs = *iregs = 1;
    for (size_t i = 0; i < n; i++) {
        int end = p[i]->address + (int)bench_mb_span(m, p[i]);
        int *t = p[i]->table == BENCH_MB_COIL       ? bits
                 : p[i]->table == BENCH_MB_DISCRETE ? ibits
                 : p[i]->table == BENCH_MB_HOLDING  ? regs
                                                    : iregs;
        if (p[i]->table && end > *t) *t = end;
    }
}

int bench_emulate_new(struct bench_emulator **out, const struct bench_mb_map *map,
                      bench_emulate_make make, void *ctx, double timeout, const char *host,
                      int port, int *bound, char *err, size_t errlen)
{
    *out = NULL;
    if (bench_mb_check(map, err, errlen)) return -1;
    struct bench_emulator *e = calloc(1, sizeof *e);
    if (!e) {
        snprintf(err, errlen, "out of memory for the emulator");
        return -1;
    }
    e->map = *map;
    e->make = make;
    e->make_ctx = ctx;
    e->timeout = timeout;
    e->listener = -1;
    int nb, nib, nr, nir;
    extent(map, &nb, &nib, &nr, &nir);
    e->regs = modbus_mapping_new(nb, nib, nr, nir);
    e->ctx = modbus_new_tcp(host, port);
    if (!e->regs || !e->ctx) {
        snprintf(err, errlen, "cannot serve on %s:%d: %s", host, port, modbus_strerror(errno));
        bench_emulate_free(e);
        return -1;
    }
    /* a client that stops in the middle of a request is dropped after a tenth of the
     * watchdog (10 to 100 ms), never waited for: the heartbeat's requests and the watchdog
     * must not wait behind it */
    uint32_t stall = (uint32_t)(fmin(fmax(0.1 * map->watchdog, 0.01), 0.1) * 1e6);
    modbus_set_indication_timeout(e->ctx, 0, stall);
    modbus_set_byte_timeout(e->ctx, 0, stall);
    e->listener = modbus_tcp_listen(e->ctx, MAXCLIENTS);
    struct sockaddr_in a;
    socklen_t alen = sizeof a;
    if (e->listener < 0 || getsockname(e->listener, (struct sockaddr *)&a, &alen)) {
        snprintf(err, errlen, "cannot listen on %s:%d: %s", host, port, strerror(errno));
        bench_emulate_free(e);
        return -1;
    }
    *bound = ntohs(a.sin_port);
    if (session(e, err, errlen)) {
        bench_emulate_free(e);
        return -1;
    }
    *out = e;
    return 0;
}

/* One request from client fd: answered, and acted on. Returns 0, or -1 when the client went. */
static int serve_one(struct bench_emulator *e, int fd)
{
    uint8_t q[MODBUS_TCP_MAX_ADU_LENGTH] = {0};
    modbus_set_socket(e->ctx, fd);
    int rc = modbus_receive(e->ctx, q);
    if (rc == 0) return 0;
    if (rc < 0) return -1;
    int h = modbus_get_header_length(e->ctx);
    int fc = q[h], addr = q[h + 1] << 8 | q[h + 2], count = q[h + 3] << 8 | q[h + 4];
    static const int read_table[] = {0, BENCH_MB_COIL, BENCH_MB_DISCRETE, BENCH_MB_HOLDING,
                                     BENCH_MB_INPUT};
    if (fc >= 1 && fc <= 4) refresh(e, read_table[fc], addr, count);
    if (modbus_reply(e->ctx, q, rc, e->regs) < 0) return -1;
    switch (fc) {
    case 5: written(e, BENCH_MB_COIL, addr, 1); break;
    case 6: written(e, BENCH_MB_HOLDING, addr, 1); break;
    case 15: written(e, BENCH_MB_COIL, addr, count); break;
    case 16: written(e, BENCH_MB_HOLDING, addr, count); break;
    }
    return 0;
}

int bench_emulate_serve(struct bench_emulator *e, volatile sig_atomic_t *stop, FILE *log, char *err,
                        size_t errlen)
{
    e->log = log;
    while (!*stop) {
        fd_set rd;
        FD_ZERO(&rd);
        FD_SET(e->listener, &rd);
        int top = e->listener;
        for (int i = 0; i < e->nclients; i++) {
            FD_SET(e->clients[i], &rd);
            if (e->clients[i] > top) top = e->clients[i];
        }
        struct timeval tv = {0, 20000}; /* the watchdog looks 50 times a second */
        int n = select(top + 1, &rd, NULL, NULL, &tv);
        if (n < 0 && errno != EINTR) {
            snprintf(err, errlen, "select: %s", strerror(errno));
            return -1;
        }
        watchdog(e);
        if (n <= 0) continue;
        /* the clients first: a session that ended is seen before the next one begins */
        for (int i = 0; i < e->nclients; i++) {
            if (!FD_ISSET(e->clients[i], &rd) || serve_one(e, e->clients[i]) == 0) continue;
            close(e->clients[i]);
            e->clients[i--] = e->clients[--e->nclients];
        }
        if (FD_ISSET(e->listener, &rd)) {
            int fd = accept(e->listener, NULL, NULL), one = 1;
            if (fd < 0) continue;
            setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one); /* replies at once */
            if (e->nclients == MAXCLIENTS) {
                close(fd);
                continue;
            }
            /* a new session on a safe rig that nobody holds: the rig afresh, as the sim
             * driver's is at each bench.open */
            if (e->nclients == 0 && rig_safe(e)) {
                char msg[512];
                if (session(e, msg, sizeof msg) && log) fprintf(log, "droptest emulate: %s\n", msg);
            }
            e->clients[e->nclients++] = fd;
        }
    }
    char msg[256];
    if (!rig_safe(e) && e->d->safe(e->self, msg, sizeof msg) == 0 && log)
        fprintf(log, "droptest emulate: stopped: the rig vented and lowered (safe state)\n");
    return 0;
}

void bench_emulate_free(struct bench_emulator *e)
{
    if (!e) return;
    for (int i = 0; i < e->nclients; i++)
        close(e->clients[i]);
    if (e->listener >= 0) close(e->listener);
    if (e->ctx) modbus_free(e->ctx);
    if (e->regs) modbus_mapping_free(e->regs);
    if (e->self) e->d->close(e->self);
    bench_record_free(&e->rec);
    free(e);
}
