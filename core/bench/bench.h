/* bench: the bench I/O layer, one interface to a drop rig whatever drives it (docs/bench.md).
 *
 * A driver (sim: the virtual rig; replay: a recorded drop) implements the operations of
 * struct bench_driver. The layer in front of it is what callers use: it refuses, never clamps,
 * a command past the driver's declared limits or out of sequence (no release unless raised,
 * locked and armed), bounds every wait by the bench's timeout, tells an observer of every
 * driver call (bench_observe), logs every command and reading with the bench's clock, and
 * returns the rig to its safe state (vented, lowered) on bench_safe, bench_abort and
 * bench_close. The captured channels are a struct bench_record:
 * the drop-channel history of a bench drop, whose metrics bench_analyse computes with the
 * models' definitions (docs/metrics.md). */
#ifndef DROPTEST_BENCH_H
#define DROPTEST_BENCH_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "drop.h"
#include "gear.h"
#include "rig.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Return codes of the layer and of the drivers: 0, or one of these (the message says why). */
enum {
    BENCH_OK = 0,
    BENCH_REFUSED = -1, /* past a limit, out of sequence, or a driver's own refusal */
    BENCH_FAULT = -2,   /* the rig reports a fault (a sensor, the lock, the air) */
    BENCH_TIMEOUT = -3, /* a wait ran past the bench's timeout */
    BENCH_STOPPED = -4, /* an interrupt (Ctrl-C) ended a wait */
};

/* The channels a bench measures, in a record's column order, and the one derived from them.
 * Those between time and attitude are channels the rig model records too (the virtual rig
 * reads them off its truth). */
enum bench_channel {
    BENCH_TIME,         /* s, from the release */
    BENCH_DISPLACEMENT, /* m, basket (CG) displacement, down, zero at the zero point */
    BENCH_STROKE,       /* m, strut stroke */
    BENCH_FORCE,        /* N, platform vertical force */
    BENCH_DRAG,         /* N, platform drag force, rearward + */
    BENCH_LIFT,         /* N, lift on the basket: the actuator caps' load cells */
    BENCH_PRESSURE,     /* Pa gauge, lift actuators */
    BENCH_WHEEL,        /* rad/s, wheel speed */
    BENCH_ACCEL,        /* m/s2, basket acceleration, down */
    BENCH_AXLE_ACCEL,   /* m/s2, axle vertical acceleration, down */
    BENCH_ATTITUDE,     /* rad, drop body's pitch */
    BENCH_NMEASURED,
    BENCH_STRUT_FORCE = BENCH_NMEASURED, /* N, derived: docs/bench.md */
    BENCH_NCH
};

/* The drop channel (enum drop_channel) of each bench channel: a record's history map. */
extern const int bench_channel_map[BENCH_NCH];

struct bench_limits {
    double max_release_height; /* m above contact */
    double max_pressure;       /* Pa gauge, the lift actuators */
    double min_mass, max_mass; /* kg, the drop body */
    double max_rate;           /* Hz, acquisition */
};

struct bench_info {
    char name[128];
    char driver[32];
    struct bench_limits limits;
    int repeatable; /* 0: a recording, which holds one drop */
};

/* What a drop was and what is needed to read its channels: written with a record and read
 * back by replay. */
struct bench_setup {
    double drop_mass;        /* kg, weighed */
    double unsprung_mass;    /* kg, the gear's M2 (for the strut force, docs/bench.md) */
    double piston_area;      /* m2, n pi R^2 of Eq. 16 */
    double release_height;   /* m, measured before the release */
    double lift_pressure;    /* Pa gauge, measured before the release */
    double sink_speed;       /* m/s, the condition's */
    double lift_ratio;       /* the condition's N */
    double attitude;         /* rad, the condition's */
    double horizontal_speed; /* m/s, the condition's */
    double tire_radius;      /* m, for the spin-up time */
};

struct bench_record {
    struct drop_history h; /* BENCH_NCH columns, map bench_channel_map */
    double rate;           /* Hz */
    struct bench_setup setup;
};

/* Frees a record's samples; r may be NULL. */
void bench_record_free(struct bench_record *r);

/* Computes a bench drop's metrics from its channels (docs/metrics.md, docs/bench.md: the
 * models' definitions, and the procedure's checks force_deviation, energy_deviation,
 * lift_from_energy, sink_speed_deviation, attitude_change), deriving the strut-force column
 * first. Returns 0, or -1 with the reason in err (no contact in the record, too few samples). */
int bench_analyse(struct bench_record *r, struct metrics *m, char *err, size_t errlen);

/* Prints a record as the CSV file replay reads (docs/bench.md), SI values to 17 digits so
 * that it reads back exactly. The caller checks f for write errors; the host writes the file
 * whole or not at all, as its other files (lua/outfile.h). */
void bench_record_print(const struct bench_record *r, FILE *f);

/* Reads a record from a CSV file (units in its header converted to SI). Returns 0, or -1 with
 * err naming the file and line. */
int bench_record_read(struct bench_record *r, const char *path, char *err, size_t errlen);

/* The same from an open stream, path naming it in messages (lines of any length). */
int bench_record_fread(struct bench_record *r, FILE *f, const char *path, char *err, size_t errlen);

/* The scale of unit u (its first n characters) to the SI unit si (the units a record file's
 * header takes, docs/bench.md); 0 when u is not one of si's. */
double bench_unit_scale(const char *u, size_t n, const char *si);

/* The setup lines of a record file, `# key = value unit`, in the order they are written: the
 * key, its SI unit, where it goes and whether a record must give it (the others read 0).
 * docs/bench.md's table of them is checked against this one (tests/test_bench.c). */
struct bench_setup_key {
    const char *key, *unit;
    size_t offset; /* in struct bench_setup */
    int required;
};
extern const struct bench_setup_key bench_setup_keys[];
extern const size_t bench_nsetup_keys;

/* ---- the driver interface ----------------------------------------------------------------- */

/* Every operation returns 0 or a BENCH_ code with its message in err; a waiting one gives up
 * after timeout seconds of the bench's clock, and ends early when *stop is set. */
struct bench_driver {
    const char *name;
    int (*identify)(void *self, struct bench_info *info);
    double (*clock)(void *self); /* s, the bench's time */
    int (*read_filling)(void *self, double *pressure, char *err, size_t errlen);
    int (*weigh)(void *self, double *mass, char *err, size_t errlen);
    int (*set_ballast)(void *self, double mass, char *err, size_t errlen);
    int (*read_pressure)(void *self, double *pressure, char *err, size_t errlen);
    int (*set_pressure)(void *self, double pressure, double timeout, char *err, size_t errlen);
    int (*zero_point)(void *self, double timeout, char *err, size_t errlen);
    int (*raise)(void *self, double height, double timeout, char *err, size_t errlen);
    int (*read_height)(void *self, double *height, char *err, size_t errlen);
    int (*zero)(void *self, char *err, size_t errlen);
    int (*hold)(void *self, double seconds, char *err, size_t errlen);
    int (*check_sensors)(void *self, char *report, size_t reportlen);
    int (*arm)(void *self, double rate, double duration, char *err, size_t errlen);
    int (*release)(void *self, double timeout, char *err, size_t errlen);
    int (*capture)(void *self, struct bench_record *rec, double timeout,
                   volatile sig_atomic_t *stop, char *err, size_t errlen);
    int (*safe)(void *self, char *err, size_t errlen);
    void (*close)(void *self);
    /* Optional (NULL: none): the layer hands over fn and ctx, which the driver calls during a
     * long wait with the latest value of what it waits for (NAN: none, it only still waits);
     * when fn returns nonzero (an interrupt) the driver ends the wait with BENCH_STOPPED. */
    void (*monitor)(void *self, int (*fn)(void *ctx, double now), void *ctx);
};

/* ---- the layer --------------------------------------------------------------------------- */

struct bench_log_entry {
    double time; /* s, the bench's clock */
    char kind;   /* 'c' command, 'r' reading */
    char operation[24];
    double value; /* SI, NAN for none */
    char unit[8];
    int status; /* 0 or a BENCH_ code */
    char message[200];
};

struct bench;

/* A driver call under way, as the layer tells its observer: every driver call waits on the
 * rig, each bounded by the bench's timeout. */
struct bench_wait {
    const char *operation; /* the log's name: "raise", "set_pressure", "capture", ... */
    char kind;             /* 'c' a command, 'r' a reading */
    const char *what;      /* what it waits for: "height", "the lock to open", ... */
    const char *unit;      /* target's and now's SI unit, or "" */
    double target;         /* the value waited for, SI; NAN: none */
    double now;            /* the latest value, SI (a reading's result at the end); NAN: none */
    double elapsed;        /* s of the bench's clock since the call began */
    double timeout;        /* s, the bound of the call */
};

/* What a bench tells its caller of its driver calls (bench_observe): begin before each, update
 * as the driver reports on a long wait (a raise's height as it rises), end after it with its
 * status. The host excludes the time between begin and end from a script's time limit and
 * shows the wait on the terminal (docs/bench.md). Any of the three may be NULL. */
struct bench_observer {
    void (*begin)(void *user, const struct bench_wait *w);
    void (*update)(void *user, const struct bench_wait *w);
    void (*end)(void *user, const struct bench_wait *w, int status);
    void *user;
};

/* Opens a bench over a driver instance (which the bench owns from then on, and closes).
 * timeout bounds each wait, s. Returns 0 and *out, or -1 (out of memory; the driver closed). */
int bench_open(struct bench **out, const struct bench_driver *d, void *self, double timeout,
               volatile sig_atomic_t *stop);

/* Returns the rig to its safe state and closes it (and its driver); b may be NULL. */
void bench_close(struct bench *b);

const struct bench_info *bench_info(const struct bench *b);

/* Sets the observer of b's driver calls (o copied; NULL: none). */
void bench_observe(struct bench *b, const struct bench_observer *o);

/* The state: 1 when the air is not vented, or the body is above its rest, or armed. */
int bench_pressurised(const struct bench *b);
int bench_raised(const struct bench *b);
int bench_armed(const struct bench *b);

int bench_read_filling(struct bench *b, double *pressure, char *err, size_t errlen);
int bench_weigh(struct bench *b, double *mass, char *err, size_t errlen);
int bench_set_ballast(struct bench *b, double mass, char *err, size_t errlen);
int bench_read_pressure(struct bench *b, double *pressure, char *err, size_t errlen);
int bench_set_pressure(struct bench *b, double pressure, char *err, size_t errlen);
int bench_zero_point(struct bench *b, char *err, size_t errlen);
int bench_raise(struct bench *b, double height, char *err, size_t errlen);
int bench_read_height(struct bench *b, double *height, char *err, size_t errlen);
int bench_zero(struct bench *b, char *err, size_t errlen);
int bench_hold(struct bench *b, double seconds, char *err, size_t errlen);
/* 0 when every sensor passes its self-test, else BENCH_FAULT with the failing ones in err. */
int bench_check_sensors(struct bench *b, char *err, size_t errlen);
int bench_arm(struct bench *b, double rate, double duration, char *err, size_t errlen);
int bench_release(struct bench *b, char *err, size_t errlen);
/* The channels of the drop released; the caller frees rec with bench_record_free. Its setup
 * is plan's, with the mass, release height and lift pressure the bench last read (a
 * recording's are its own). */
int bench_capture(struct bench *b, const struct bench_setup *plan, struct bench_record *rec,
                  char *err, size_t errlen);
/* Vents the actuators and lowers the body. */
int bench_safe(struct bench *b, char *err, size_t errlen);
/* Stops what is under way and returns to the safe state. */
int bench_abort(struct bench *b, char *err, size_t errlen);

/* The log entries since the last call (the caller frees them with free()); n gets their
 * number. */
struct bench_log_entry *bench_take_log(struct bench *b, size_t *n);

/* ---- the drivers ------------------------------------------------------------------------- */

/* The virtual rig's imperfections and faults (docs/bench.md has each with its default). */
struct bench_sim_params {
    uint64_t seed;
    struct bench_limits limits;
    double height_error;   /* m, std dev of the lift's positioning */
    double lock_delay;     /* s, from the release command to the lock opening */
    double lock_jitter;    /* s, its std dev */
    double guide_friction; /* N; < 0: the rig's */
    double gain_error;     /* std dev of each sensor's gain error, drawn at open */
    double offset;         /* std dev of each sensor's offset before zeroing, of its scale */
    double noise[BENCH_NMEASURED]; /* each channel's noise std dev, its unit */
    double filter_cutoff;          /* Hz of the anti-alias filter; 0: a quarter of the rate,
                                    * < 0: none */
    double oversample;             /* truth samples per acquisition sample */
    double pressure_drift;         /* Pa/s, the actuators' air after it is set */
    double weigh_error;            /* kg, std dev of the scale */
    double raise_speed;            /* m/s */
    double imbalance;              /* fore-aft share of the lift the actuators do not balance */
    double pitch_compliance;       /* rad / (N m), the basket on its guides */
    double actuator_arm;           /* m, from the drop body's CG to the actuators' line */
    double attitude;               /* rad, the fixture's landing attitude (theta of Eq. 15) */
    double horizontal_speed;       /* m/s, the landing's V_L the wheel's pre-spin stands for */
    double wait_scale; /* s of wall clock per s of the bench's clock a wait takes; 0: none */
    /* faults */
    int dropout_channel;  /* a bench_channel that drops out (reads 0); -1: none */
    double dropout_time;  /* s after the release */
    int dropout_drops;    /* drops it lasts; 0: until the sensor is repaired (never) */
    double leak_rate;     /* Pa/s, a leak of the actuators' air */
    int lock_stuck;       /* releases the lock refuses; -1: every one */
    double force_gain;    /* the platform's calibration error, a fraction */
    double pressure_gain; /* the pressure transducer's, a fraction */
    double filling_error; /* the strut's charge off the gear file's, a fraction */
};

/* The defaults of docs/bench.md. */
void bench_sim_defaults(struct bench_sim_params *p);

/* A virtual rig: the rig model (drop_run with DROP_RIG) of the gear on the rig is its physical
 * truth. The gear and rig are copied. Returns 0 and the driver and its instance, or -1 with err. */
int bench_sim_new(const struct gear *g, const struct rig *r, const struct bench_sim_params *p,
                  const char *name, const struct bench_driver **d, void **self, char *err,
                  size_t errlen);

/* A replay of the recorded drop in a CSV file (bench_record_print's format). Returns 0 and
 * the driver and its instance, or -1 with err naming the file and line. */
int bench_replay_new(const char *path, const struct bench_driver **d, void **self, char *err,
                     size_t errlen);

#endif
