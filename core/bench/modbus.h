/* modbus: the bench over Modbus TCP (docs/bench.md, "A real rig controller over Modbus TCP").
 *
 * A register map (struct bench_mb_map, read from a map file by lua/mapfile.c) names where a
 * rig controller keeps each command, setpoint and reading and how each value is encoded; the
 * `modbus` driver speaks to the controller through it (libmodbus), writes a heartbeat at the
 * map's period from a thread of its own while the bench is open, bounds every call by the
 * bench's timeout and reconnects a stated number of times before it calls the bench unsafe.
 * The emulator serves a driver of this layer (the virtual rig) as such a controller, with
 * the watchdog a real controller must have. Core knows no Lua: the map is a plain struct. */
#ifndef DROPTEST_MODBUS_H
#define DROPTEST_MODBUS_H

#include <stdint.h>

#include "bench.h"

/* Where a point lives: the four Modbus tables. 0: the map does not name it. */
enum bench_mb_table {
    BENCH_MB_ABSENT,
    BENCH_MB_HOLDING,
    BENCH_MB_INPUT,
    BENCH_MB_COIL,
    BENCH_MB_DISCRETE
};

/* A register's encoding: 16 or 32 bits, signed or not, or an IEEE 754 single. */
enum bench_mb_type { BENCH_MB_U16, BENCH_MB_I16, BENCH_MB_U32, BENCH_MB_I32, BENCH_MB_F32 };

/* One point of the map: a coil, or a register (two for 32 bits) and how to read it. */
struct bench_mb_point {
    int table;     /* enum bench_mb_table */
    int address;   /* 0 .. 65535, the protocol's (0-based) */
    int type;      /* enum bench_mb_type */
    int cdab;      /* 32 bits: 1 the low word first (cdab), 0 the high word first (abcd) */
    double scale;  /* SI per count: the map's scale times its unit's factor (f32: per unit) */
    int value;     /* a command's register: the value that triggers it (a coil: 1) */
    int length;    /* a text block: registers (two characters each) */
    int line;      /* the map file's line, for messages; 0 unknown */
    char name[96]; /* the field, "commands.raise.height" */
};

/* The commands a controller takes, and the setpoints each writes first. */
enum bench_mb_command {
    BENCH_MB_PRESSURISE, /* setpoint pressure, Pa gauge */
    BENCH_MB_VENT,
    BENCH_MB_RAISE, /* setpoint height, m */
    BENCH_MB_LOCK,
    BENCH_MB_ZERO_POINT,
    BENCH_MB_ZERO,
    BENCH_MB_BALLAST, /* setpoint mass, kg */
    BENCH_MB_HOLD,    /* setpoint seconds, s */
    BENCH_MB_SELF_TEST,
    BENCH_MB_ARM, /* setpoints rate, Hz, and duration, s */
    BENCH_MB_RELEASE,
    BENCH_MB_SAFE,
    BENCH_MB_NCOMMANDS
};

/* The readings a controller serves. */
enum bench_mb_reading {
    BENCH_MB_MASS,     /* kg, the drop body on the scale */
    BENCH_MB_FILLING,  /* Pa, the strut's air charge */
    BENCH_MB_PRESSURE, /* Pa gauge, the lift actuators */
    BENCH_MB_HEIGHT,   /* m above contact */
    BENCH_MB_LOCKED,   /* 1 the lock holds the body */
    BENCH_MB_NREADINGS
};

#define BENCH_MB_NSETPOINTS 2

struct bench_mb_command_def {
    const char *name;
    const char *setpoint[BENCH_MB_NSETPOINTS + 1], *unit[BENCH_MB_NSETPOINTS]; /* NULL-ended */
    int required;
};
extern const struct bench_mb_command_def bench_mb_commands[BENCH_MB_NCOMMANDS];

struct bench_mb_reading_def {
    const char *name, *unit;
    int required;
};
extern const struct bench_mb_reading_def bench_mb_readings[BENCH_MB_NREADINGS];

/* The result codes of the handshake's result register. */
enum { BENCH_MB_OK, BENCH_MB_REFUSED, BENCH_MB_FAULT, BENCH_MB_TIMEOUT };
/* The recorder's ready register. */
enum { BENCH_MB_RECORDING, BENCH_MB_READY, BENCH_MB_FAILED };

struct bench_mb_map {
    char path[1024]; /* the map file, for messages */
    char name[128];
    struct bench_limits limits;
    struct bench_mb_point heartbeat;             /* a u16 the driver increments */
    double heartbeat_period;                     /* s */
    double watchdog;                             /* s, the controller's: safe by itself past it */
    struct bench_mb_point done, result, message; /* the handshake */
    struct bench_mb_point command[BENCH_MB_NCOMMANDS];
    struct bench_mb_point setpoint[BENCH_MB_NCOMMANDS][BENCH_MB_NSETPOINTS];
    struct bench_mb_point reading[BENCH_MB_NREADINGS];
    struct {
        struct bench_mb_point ready, samples, rate, offset;
        struct bench_mb_point channel[BENCH_NMEASURED]; /* BENCH_TIME: none, it is j / rate */
        int window;                                     /* samples a channel's block holds */
    } capture;
};

/* Every point of a map, in one list (BENCH_MB_MAXPOINTS at most; absent ones too): their
 * number. */
#define BENCH_MB_MAXPOINTS                                                                         \
    (4 + BENCH_MB_NCOMMANDS * (1 + BENCH_MB_NSETPOINTS) + BENCH_MB_NREADINGS + 4 + BENCH_NMEASURED)
size_t bench_mb_points(const struct bench_mb_map *m, const struct bench_mb_point **out);

/* Registers a point takes: 1 or 2 (a coil: 1). */
int bench_mb_width(const struct bench_mb_point *p);

/* Registers (or bits) a point of map m spans: a capture channel's block its window's samples. */
long bench_mb_span(const struct bench_mb_map *m, const struct bench_mb_point *p);

/* The SI value v into a point's registers (regs[0..width-1]); a value past the type's range
 * or not finite is refused. Returns 0, or -1 with err naming the map's file (path, NULL: "the
 * map"), the point's line and field, the value and the type. */
int bench_mb_encode(const struct bench_mb_point *p, const char *path, double v, uint16_t *regs,
                    char *err, size_t errlen);

/* A point's registers as the SI value. */
double bench_mb_decode(const struct bench_mb_point *p, const uint16_t *regs);

/* Checks a map whole: addresses within 0 .. 65535 and none of two points overlapping in one
 * table, the heartbeat's period under the watchdog's half, the capture's window within what
 * a read may carry. Returns 0, or -1 with err naming the map file, the line and the field. */
int bench_mb_check(const struct bench_mb_map *m, char *err, size_t errlen);

/* A Modbus TCP controller at host:port (unit its unit id) through map (copied). timeout
 * bounds each call, s; a lost connection is reconnected up to retries times; stop ends a
 * wait. Connects, writes the first heartbeat and starts the heartbeat's thread. Returns 0 and
 * the driver and its instance, or -1 with err (host, port and why). */
int bench_modbus_new(const struct bench_mb_map *map, const char *host, int port, int unit,
                     double timeout, int retries, const char *name, volatile sig_atomic_t *stop,
                     const struct bench_driver **d, void **self, char *err, size_t errlen);

/* ---- the emulator: a driver of this layer served as a controller -------------------------- */

/* Makes the rig the emulator serves (afresh for each session): returns 0 and a driver and
 * its instance, or -1 with err. */
typedef int (*bench_emulate_make)(void *ctx, const struct bench_driver **d, void **self, char *err,
                                  size_t errlen);

struct bench_emulator;

/* An emulator serving the rig make makes through map, listening on host:port (0: a free
 * one, *bound gets it). timeout is the controller's bound of each operation, s. Returns 0,
 * or -1 with err. */
int bench_emulate_new(struct bench_emulator **out, const struct bench_mb_map *map,
                      bench_emulate_make make, void *ctx, double timeout, const char *host,
                      int port, int *bound, char *err, size_t errlen);

/* Serves requests until *stop is set, logging each command, the sessions and the watchdog's
 * acts to log; the rig made safe at the end. Returns 0, or -1 with err. */
int bench_emulate_serve(struct bench_emulator *e, volatile sig_atomic_t *stop, FILE *log, char *err,
                        size_t errlen);

void bench_emulate_free(struct bench_emulator *e);

#endif
