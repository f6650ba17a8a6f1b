/* The `replay` driver and the bench record's file: a recorded drop (CSV, docs/bench.md) driven
 * through the same operations as a live bench. Readings come from the recording; a command
 * the recording contradicts (another release height) is a fault, since the data would then
 * stand for a drop that was not made; and a recording holds one drop. */
#define _POSIX_C_SOURCE 200809L /* getline */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "units.h"

/* The scale of unit u (its first n characters) to the SI unit si, by the one unit table
 * (core/units.c); 0 when u is not one of si's. */
double bench_unit_scale(const char *u, size_t n, const char *si)
{
    char name[32];
    if (n >= sizeof name) return 0.0;
    memcpy(name, u, n);
    name[n] = '\0';
    const struct units_unit *x = units_find(name);
    return x && strcmp(x->si, si) == 0 ? x->factor : 0.0;
}

const struct bench_setup_key bench_setup_keys[] = {
    {"drop_mass", "kg", offsetof(struct bench_setup, drop_mass), 1},
    {"unsprung_mass", "kg", offsetof(struct bench_setup, unsprung_mass), 1},
    {"piston_area", "m2", offsetof(struct bench_setup, piston_area), 1},
    {"release_height", "m", offsetof(struct bench_setup, release_height), 1},
    {"lift_pressure", "Pa", offsetof(struct bench_setup, lift_pressure), 1},
    {"sink_speed", "m/s", offsetof(struct bench_setup, sink_speed), 1},
    {"lift_ratio", "1", offsetof(struct bench_setup, lift_ratio), 1},
    {"attitude", "rad", offsetof(struct bench_setup, attitude), 0},
    {"horizontal_speed", "m/s", offsetof(struct bench_setup, horizontal_speed), 0},
    {"tire_radius", "m", offsetof(struct bench_setup, tire_radius), 0},
};
#define NSETUP (sizeof bench_setup_keys / sizeof *bench_setup_keys)
const size_t bench_nsetup_keys = NSETUP;
#define RECORD_MAGIC "# droptest bench record 1"

static double *setup_field(struct bench_setup *s, size_t k)
{
    return (double *)((char *)s + bench_setup_keys[k].offset);
}

void bench_record_print(const struct bench_record *r, FILE *f)
{
    fprintf(f, "%s\n# rate = %.17g Hz\n", RECORD_MAGIC, r->rate);
    for (size_t k = 0; k < NSETUP; k++)
        fprintf(f, "# %s = %.17g %s\n", bench_setup_keys[k].key,
                *(const double *)((const char *)&r->setup + bench_setup_keys[k].offset),
                bench_setup_keys[k].unit);
    for (int c = 0; c < BENCH_NMEASURED; c++) {
        const struct drop_channel_info *ch = &drop_channels[bench_channel_map[c]];
        fprintf(f, "%s%s [%s]", c ? "," : "", ch->name, ch->unit);
    }
    fputc('\n', f);
    for (size_t i = 0; i < r->h.n; i++)
        for (int c = 0; c < BENCH_NMEASURED; c++)
            fprintf(f, "%.17g%c", r->h.data[i * BENCH_NCH + (size_t)c],
                    c + 1 < BENCH_NMEASURED ? ',' : '\n');
}

/* The length of the name (a-z and _) that starts at s. */
static size_t name_span(const char *s)
{
    return strspn(s, "abcdefghijklmnopqrstuvwxyz_");
}

/* "value unit" into SI by the unit expected; returns 0, or -1 with err at file:line. */
static int setup_value(const char *text, const char *si, double *out, const char *path, int line,
                       const char *key, char *err, size_t errlen)
{
    char *end;
    double v = strtod(text, &end);
    const char *unit = end + strspn(end, " \t");
    size_t n = strcspn(unit, " \t");
    double scale = n ? bench_unit_scale(unit, n, si) : 1.0;
    if (end == text || !isfinite(v) || scale == 0.0 || unit[n + strspn(unit + n, " \t")] != '\0') {
        snprintf(err, errlen, "%s:%d: %s = '%.40s%s': expected a number in %s (or a unit of it)",
                 path, line, key, text, strlen(text) > 40 ? "..." : "", si);
        return -1;
    }
    *out = v * scale;
    return 0;
}

/* A header column "name [unit]" (spaces around either) into its channel and scale; returns 0,
 * or -1 with err at file:line. */
static int header_column(const char *tok, int ncol, int *channel, double *scale, const char *path,
                         int line, char *err, size_t errlen)
{
    const char *name = tok + strspn(tok, " \t");
    size_t n = name_span(name);
    const char *p = name + n + strspn(name + n, " \t"), *unit = "";
    size_t un = 0;
    if (*p == '[') {
        unit = p + 1;
        un = strcspn(unit, "]");
        p = unit[un] == ']' ? unit + un + 1 + strspn(unit + un + 1, " \t") : "[";
    }
    if (n == 0 || *p != '\0') {
        snprintf(err, errlen, "%s:%d: column %d '%.40s%s': expected 'name [unit]'", path, line,
                 ncol + 1, tok, strlen(tok) > 40 ? "..." : "");
        return -1;
    }
    int c = 0; /* a measured channel, or a strut force a load cell measured */
    while (c < BENCH_NCH && (strlen(drop_channels[bench_channel_map[c]].name) != n ||
                             strncmp(drop_channels[bench_channel_map[c]].name, name, n)))
        c++;
    if (c == BENCH_NCH) {
        snprintf(err, errlen, "%s:%d: unknown channel '%.*s%s' (docs/bench.md lists them)", path,
                 line, n > 40 ? 40 : (int)n, name, n > 40 ? "..." : "");
        return -1;
    }
    const char *si = drop_channels[bench_channel_map[c]].unit;
    *scale = un ? bench_unit_scale(unit, un, si) : 1.0;
    if (*scale == 0.0) {
        snprintf(err, errlen, "%s:%d: channel %s in '%.*s%s': expected %s or a unit of it", path,
                 line, drop_channels[bench_channel_map[c]].name, un > 40 ? 40 : (int)un, unit,
                 un > 40 ? "..." : "", si);
        return -1;
    }
    *channel = c;
    return 0;
}

int bench_record_read(struct bench_record *r, const char *path, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    int rc = bench_record_fread(r, f, path, err, errlen);
    fclose(f);
    return rc;
}

int bench_record_fread(struct bench_record *r, FILE *f, const char *path, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    char *line = NULL; /* a line of any length: getline grows it */
    size_t linecap = 0;
    int lineno = 0, have_header = 0, ncol = 0, col_channel[64];
    double col_scale[64];
    int seen[NSETUP] = {0};
    size_t cap = 0;
    errno = 0;
    while (getline(&line, &linecap, f) >= 0) {
        lineno++;
        line[strcspn(line, "\r\n")] = '\0';
        if (lineno == 1 && strcmp(line, RECORD_MAGIC) != 0) {
            snprintf(err, errlen, "%s:1: expected '%s' (docs/bench.md)", path, RECORD_MAGIC);
            goto fail;
        }
        if (line[0] == '#') { /* # key = value unit; any other comment is skipped */
            const char *key = line + 1 + strspn(line + 1, " \t");
            size_t n = name_span(key);
            const char *eq = key + n + strspn(key + n, " \t");
            if (n == 0 || *eq != '=') continue;
            const char *value = eq + 1 + strspn(eq + 1, " \t");
            char name[64];
            snprintf(name, sizeof name, "%.*s%s", n > 40 ? 40 : (int)n, key, n > 40 ? "..." : "");
            if (n == 4 && strncmp(key, "rate", 4) == 0) {
                if (setup_value(value, "Hz", &r->rate, path, lineno, name, err, errlen)) goto fail;
                continue;
            }
            size_t k = 0;
            while (k < NSETUP && (strlen(bench_setup_keys[k].key) != n ||
                                  strncmp(bench_setup_keys[k].key, key, n) != 0))
                k++;
            if (k == NSETUP) {
                snprintf(err, errlen, "%s:%d: unknown setup '%s' (docs/bench.md lists them)", path,
                         lineno, name);
                goto fail;
            }
            if (setup_value(value, bench_setup_keys[k].unit, setup_field(&r->setup, k), path,
                            lineno, name, err, errlen))
                goto fail;
            seen[k] = 1;
            continue;
        }
        if (line[0] == '\0') continue;
        if (!have_header) { /* name [unit],... */
            for (size_t k = 0; k < NSETUP; k++)
                if (bench_setup_keys[k].required && !seen[k]) {
                    snprintf(err, errlen, "%s:%d: the setup line '# %s = ... %s' is missing", path,
                             lineno, bench_setup_keys[k].key, bench_setup_keys[k].unit);
                    goto fail;
                }
            for (char *tok = line, *next; tok; tok = next) {
                next = strchr(tok, ',');
                if (next) *next++ = '\0';
                if (ncol == 64) {
                    snprintf(err, errlen, "%s:%d: more than 64 columns", path, lineno);
                    goto fail;
                }
                if (header_column(tok, ncol, &col_channel[ncol], &col_scale[ncol], path, lineno,
                                  err, errlen))
                    goto fail;
                ncol++;
            }
            int has_time = 0, has_force = 0;
            for (int k = 0; k < ncol; k++) {
                for (int j = 0; j < k; j++)
                    if (col_channel[j] == col_channel[k]) {
                        snprintf(err, errlen, "%s:%d: channel %s given twice", path, lineno,
                                 drop_channels[bench_channel_map[col_channel[k]]].name);
                        goto fail;
                    }
                has_time |= col_channel[k] == BENCH_TIME;
                has_force |= col_channel[k] == BENCH_FORCE;
            }
            if (!has_time || !has_force) {
                snprintf(err, errlen,
                         "%s:%d: a record needs the columns time [s] and tire_force [N] (the "
                         "platform's vertical force) at least",
                         path, lineno);
                goto fail;
            }
            have_header = 1;
            continue;
        }
        if (r->h.n == cap) {
            cap = cap ? 2 * cap : 1024;
            double *grown = realloc(r->h.data, cap * BENCH_NCH * sizeof *grown);
            if (!grown) {
                snprintf(err, errlen, "%s:%d: out of memory", path, lineno);
                goto fail;
            }
            r->h.data = grown;
        }
        double *row = r->h.data + r->h.n * BENCH_NCH;
        for (int c = 0; c < BENCH_NCH; c++)
            row[c] = NAN; /* a channel the recording does not have */
        char *p = line;
        for (int k = 0; k < ncol; k++) {
            char *end;
            double v = strtod(p, &end);
            if (end == p || (*end != ',' && *end != '\0') || (k + 1 < ncol) != (*end == ',')) {
                snprintf(err, errlen, "%s:%d: field %d: expected %d numbers", path, lineno, k + 1,
                         ncol);
                goto fail;
            }
            row[col_channel[k]] = v * col_scale[k];
            p = end + 1;
        }
        if (r->h.n > 0 && !(row[BENCH_TIME] > row[BENCH_TIME - BENCH_NCH])) {
            snprintf(err, errlen, "%s:%d: time %g s does not follow %g s", path, lineno,
                     row[BENCH_TIME], row[BENCH_TIME - BENCH_NCH]);
            goto fail;
        }
        r->h.n++;
    }
    if (ferror(f)) {
        snprintf(err, errlen, "%s:%d: %s", path, lineno + 1,
                 errno ? strerror(errno) : "read error");
        goto fail;
    }
    free(line);
    line = NULL;
    if (!have_header || r->h.n < 2) {
        snprintf(err, errlen, "%s: %s", path,
                 have_header ? "fewer than 2 samples" : "no header line");
        goto fail;
    }
    r->h.cap = r->h.n;
    r->h.nch = BENCH_NCH;
    r->h.map = bench_channel_map;
    if (!(r->rate > 0.0))
        r->rate = (double)(r->h.n - 1) / (r->h.data[(r->h.n - 1) * BENCH_NCH] - r->h.data[0]);
    return 0;
fail:
    free(line);
    bench_record_free(r);
    return -1;
}

/* ---- the driver --------------------------------------------------------------------------- */

struct replay {
    struct bench_record rec;
    char path[1024];
    double clock;
    int captured, released;
};

static double replay_clock(void *self)
{
    return ((struct replay *)self)->clock;
}

static int replay_identify(void *self, struct bench_info *info)
{
    struct replay *r = self;
    memset(info, 0, sizeof *info);
    snprintf(info->name, sizeof info->name, "replay of %.100s", r->path);
    snprintf(info->driver, sizeof info->driver, "replay");
    /* a recording was made within its own bench's limits: these refuse nothing it holds */
    info->limits = (struct bench_limits){HUGE_VAL, HUGE_VAL, 0.0, HUGE_VAL, HUGE_VAL};
    info->repeatable = 0;
    return 0;
}

static int replay_nothing(void *self, char *err, size_t errlen)
{
    (void)self, (void)err, (void)errlen;
    return 0;
}

static int replay_read_filling(void *self, double *pressure, char *err, size_t errlen)
{
    (void)self, (void)err, (void)errlen;
    *pressure = NAN; /* a recording holds no strut filling */
    return 0;
}

static int replay_weigh(void *self, double *mass, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    *mass = ((struct replay *)self)->rec.setup.drop_mass;
    return 0;
}

static int replay_set_ballast(void *self, double mass, char *err, size_t errlen)
{
    struct replay *r = self;
    if (mass == 0.0) return 0;
    snprintf(err, errlen,
             "replay: the recorded drop body weighed %.1f kg; a recording takes no "
             "ballast (%+.1f kg)",
             r->rec.setup.drop_mass, mass);
    return BENCH_FAULT;
}

static int replay_read_pressure(void *self, double *pressure, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    *pressure = ((struct replay *)self)->rec.setup.lift_pressure;
    return 0;
}

/* The air a recording was made with is what it was: a command is logged, and the readings stay
 * the recording's, for the checks to judge. */
static int replay_set_pressure(void *self, double pressure, double timeout, char *err,
                               size_t errlen)
{
    (void)self, (void)pressure, (void)timeout, (void)err, (void)errlen;
    return 0;
}

static int replay_wait(void *self, double timeout, char *err, size_t errlen)
{
    (void)timeout;
    return replay_nothing(self, err, errlen);
}

static int replay_raise(void *self, double height, double timeout, char *err, size_t errlen)
{
    (void)timeout;
    struct replay *r = self;
    double h = r->rec.setup.release_height;
    if (fabs(height - h) > 0.01 * h) {
        snprintf(err, errlen,
                 "replay: the recording was dropped from %.4f m, not %.4f m (more than 1 %% off)",
                 h, height);
        return BENCH_FAULT;
    }
    return 0;
}

static int replay_read_height(void *self, double *height, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    *height = ((struct replay *)self)->rec.setup.release_height;
    return 0;
}

static int replay_hold(void *self, double seconds, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    ((struct replay *)self)->clock += seconds;
    return 0;
}

static int replay_check_sensors(void *self, char *report, size_t reportlen)
{
    return replay_nothing(self, report, reportlen);
}

static int replay_arm(void *self, double rate, double duration, char *err, size_t errlen)
{
    (void)self, (void)rate, (void)duration, (void)err, (void)errlen;
    return 0;
}

static int replay_release(void *self, double timeout, char *err, size_t errlen)
{
    (void)timeout;
    struct replay *r = self;
    if (r->captured) {
        snprintf(err, errlen, "replay: the recording holds one drop, and it has been replayed");
        return BENCH_REFUSED;
    }
    r->released = 1;
    return 0;
}

static int replay_capture(void *self, struct bench_record *rec, double timeout,
                          volatile sig_atomic_t *stop, char *err, size_t errlen)
{
    (void)timeout, (void)stop;
    struct replay *r = self;
    size_t bytes = r->rec.h.n * BENCH_NCH * sizeof *rec->h.data;
    *rec = r->rec;
    rec->h.data = malloc(bytes);
    if (!rec->h.data) {
        snprintf(err, errlen, "out of memory for the replayed record");
        return BENCH_FAULT;
    }
    memcpy(rec->h.data, r->rec.h.data, bytes);
    r->captured = 1;
    r->clock += r->rec.h.data[(r->rec.h.n - 1) * BENCH_NCH];
    return 0;
}

static void replay_close(void *self)
{
    struct replay *r = self;
    if (!r) return;
    bench_record_free(&r->rec);
    free(r);
}

static const struct bench_driver replay_driver = {
    "replay",       replay_identify,      replay_clock,         replay_read_filling,
    replay_weigh,   replay_set_ballast,   replay_read_pressure, replay_set_pressure,
    replay_wait,    replay_raise,         replay_read_height,   replay_nothing,
    replay_hold,    replay_check_sensors, replay_arm,           replay_release,
    replay_capture, replay_nothing,       replay_close,         NULL, /* replay waits for nothing */
};

int bench_replay_new(const char *path, const struct bench_driver **d, void **self, char *err,
                     size_t errlen)
{
    struct replay *r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    if (bench_record_read(&r->rec, path, err, errlen)) {
        free(r);
        return -1;
    }
    snprintf(r->path, sizeof r->path, "%s", path);
    *d = &replay_driver;
    *self = r;
    return 0;
}
