/* The bench layer and its drivers, each test named after the law or the rule it checks: a
 * perfect virtual rig measures what the rig model computes; free fall gives the sink speed at
 * contact; with the lift equal to the weight the system energy is the impact energy; the
 * platform force balances the drop body's inertia; the interlocks refuse, never clamp; a seed
 * reproduces a session; a sim drop written out and replayed gives identical metrics; each
 * injected fault shows where it should; the record at the defaults is pinned; the observer
 * sees every driver call, and a wait in real time as it goes, which an interrupt ends (not the
 * safe state's). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "fixture.h"

#define PAPER_GEAR DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua"
#define PAPER_RIG  DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua"

struct fixture {
    struct gear g;
    struct rig r;
    double mass, weight;
};

static int setup(void **state)
{
    static struct fixture f;
    char err[1024];
    memset(&f, 0, sizeof f);
    if (fixture_paper_gear(&f.g, err, sizeof err)) fail_msg("%s", err);
    if (fixture_paper_rig(&f.r, err, sizeof err)) fail_msg("%s", err);
    f.mass = f.g.sprung_mass + f.g.unsprung_mass;
    f.weight = f.mass * DROP_G;
    *state = &f;
    return 0;
}

static int teardown(void **state)
{
    struct fixture *f = *state;
    gear_free(&f->g);
    rig_free(&f->r);
    return 0;
}

/* A virtual rig without imperfections: exact sensors, no filter, no positioning error, no lock
 * delay, no drift, frictionless guides. */
static void perfect(struct bench_sim_params *p)
{
    bench_sim_defaults(p);
    p->height_error = p->lock_delay = p->lock_jitter = 0.0;
    p->guide_friction = 0.0;
    p->gain_error = p->offset = 0.0;
    memset(p->noise, 0, sizeof p->noise);
    p->filter_cutoff = -1.0;
    p->oversample = 1.0;
    p->pressure_drift = 0.0;
    p->weigh_error = 0.0;
}

static struct bench *open_sim(const struct fixture *f, const struct bench_sim_params *p)
{
    const struct bench_driver *d;
    void *self;
    char err[512];
    if (bench_sim_new(&f->g, &f->r, p, "test rig", &d, &self, err, sizeof err)) fail_msg("%s", err);
    struct bench *b;
    assert_int_equal(bench_open(&b, d, self, 600.0, NULL), 0);
    return b;
}

static struct bench_setup plan_at(const struct fixture *f, double sink_speed)
{
    return (struct bench_setup){.drop_mass = f->mass,
                                .unsprung_mass = f->g.unsprung_mass,
                                .piston_area = rig_piston_area(&f->r),
                                .sink_speed = sink_speed,
                                .lift_ratio = 1.0,
                                .tire_radius = f->g.tire.radius};
}

/* The test procedure's drop, shortly: ballast to the drop mass, the Eq. 16 set-point, the zero
 * point, raise to h, zero, arm, release, capture. */
static void drop(struct bench *b, const struct fixture *f, double h, double sink_speed,
                 struct bench_record *rec)
{
    char err[512];
    double m, p, hh;
    assert_int_equal(bench_weigh(b, &m, err, sizeof err), 0);
    if (fabs(f->mass - m) > 1.0) {
        assert_int_equal(bench_set_ballast(b, f->mass - m, err, sizeof err), 0);
        assert_int_equal(bench_weigh(b, &m, err, sizeof err), 0);
    }
    if (bench_set_pressure(b, rig_setpoint_pressure(&f->r, 1.0, f->weight), err, sizeof err))
        fail_msg("%s", err);
    assert_int_equal(bench_read_pressure(b, &p, err, sizeof err), 0);
    assert_int_equal(bench_zero_point(b, err, sizeof err), 0);
    assert_int_equal(bench_raise(b, h, err, sizeof err), 0);
    assert_int_equal(bench_read_height(b, &hh, err, sizeof err), 0);
    assert_int_equal(bench_zero(b, err, sizeof err), 0);
    assert_int_equal(bench_arm(b, 2000.0, 1.3, err, sizeof err), 0);
    assert_int_equal(bench_release(b, err, sizeof err), 0);
    struct bench_setup plan = plan_at(f, sink_speed);
    if (bench_capture(b, &plan, rec, err, sizeof err)) fail_msg("%s", err);
}

static void analyse(struct bench_record *rec, struct metrics *m)
{
    char err[512];
    if (bench_analyse(rec, m, err, sizeof err)) fail_msg("%s", err);
}

/* One drop from h on a fresh virtual rig of parameters p, closed again: its record (which the
 * caller frees) and, when m is given, its metrics. */
static void drop_on(const struct fixture *f, const struct bench_sim_params *p, double h,
                    double sink_speed, struct bench_record *rec, struct metrics *m)
{
    struct bench *b = open_sim(f, p);
    drop(b, f, h, sink_speed, rec);
    bench_close(b);
    if (m) analyse(rec, m);
}

/* The paper's drop at 5 m/s (from 1.275 m) on a virtual rig at its defaults: its record (which
 * the caller frees) and metrics. */
static void default_drop(const struct fixture *f, struct bench_record *rec, struct metrics *m)
{
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    drop_on(f, &p, 25.0 / (2.0 * DROP_G), 5.0, rec, m);
}

/* The limit of a perfect bench: what it measures is the rig model's run from the same height
 * with the same air, within what sampling at 2 kHz and the force threshold of contact cost
 * (0.5 %; the energies by the trapezoidal rule on the samples). */
static void perfect_bench_measures_the_rig_model(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    perfect(&p);
    double h = 25.0 / (2.0 * DROP_G);
    struct bench_record rec;
    struct metrics bm;
    drop_on(f, &p, h, 5.0, &rec, &bm);

    struct rig r;
    rig_copy(&r, &f->r);
    r.guide_friction = 0.0;
    r.lift_pressure = rig_setpoint_pressure(&f->r, 1.0, f->weight);
    struct drop_condition c = {.sink_speed = 0.0, .release_height = h};
    struct drop_options o;
    drop_options_default(&o);
    o.duration = 1.3;
    o.start_height = h; /* the bench's fall, simulated */
    struct drop_result model;
    memset(&model, 0, sizeof model);
    if (drop_run(&f->g, &r, DROP_RIG, &c, &o, &model)) fail_msg("%s", model.message);
    const enum metric same[] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                METRIC_MAX_TIRE_FORCE,      METRIC_MAX_STRUT_FORCE,
                                METRIC_SYSTEM_ENERGY,       METRIC_STRUT_ENERGY,
                                METRIC_SINK_SPEED_CONTACT,  METRIC_LIFT_MAX_RATIO};
    for (size_t i = 0; i < sizeof same / sizeof *same; i++)
        assert_rel(bm.v[same[i]], model.metrics.v[same[i]], 5e-3);
    drop_result_free(&model);
    rig_free(&r);
    bench_record_free(&rec);
}

/* Free fall: from h the sink speed at contact is sqrt(2 g h), guide friction aside; with the
 * bench's default imperfections (positioning error 2 mm, noise, filter) within 0.5 %. */
static void free_fall_gives_the_sink_speed(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    p.guide_friction = 0.0;
    p.height_error = 0.0;
    double h = 1.5;
    struct bench_record rec;
    struct metrics m;
    drop_on(f, &p, h, sqrt(2.0 * DROP_G * h), &rec, &m);
    assert_rel(m.v[METRIC_SINK_SPEED_CONTACT], sqrt(2.0 * DROP_G * h), 5e-3);
    assert_true(m.v[METRIC_SINK_SPEED_DEVIATION] < 5e-3);
    bench_record_free(&rec);
}

/* With the lift equal to the weight the ground's work along the CG travel is the impact
 * energy 1/2 M V^2 (docs/model.md), but for the lift's rise at contact: on the paper's rig it
 * passes the procedure's 3 % (it is 1.7 %: for the 5 ms the lift takes to rise, W - L works
 * over 25 mm). The drop body's force balance closes on the platform's peak within 1 %, its
 * sensors' noise and gains (0.2 %) and the guide friction being all that is left. */
static void energy_and_force_checks_hold_on_a_sound_bench(void **state)
{
    struct fixture *f = *state;
    struct bench_record rec;
    struct metrics m;
    default_drop(f, &rec, &m);
    assert_true(m.v[METRIC_ENERGY_DEVIATION] < 0.03);
    assert_true(m.v[METRIC_FORCE_DEVIATION] < 0.01);
    assert_rel(m.v[METRIC_LIFT_FROM_ENERGY], f->weight, 0.06);
    bench_record_free(&rec);
}

/* One drop at 5 m/s on a bench with the platform's and the pressure transducer's gains off
 * by force_gain and pressure_gain. */
static void drop_miscalibrated(const struct fixture *f, double force_gain, double pressure_gain,
                               struct metrics *m)
{
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    p.force_gain = force_gain;
    p.pressure_gain = pressure_gain;
    struct bench_record rec;
    drop_on(f, &p, 25.0 / (2.0 * DROP_G), 5.0, &rec, m);
    bench_record_free(&rec);
}

/* A platform calibrated 5 % high shows as a force-check error of 0.05 / 1.05, within what
 * the sound bench's own error is (its sensors' gains, 0.7 % with seed 1).
 * A pressure transducer reading 10 % high sets the air 1/1.1 low: E = 1/2 M v^2 + (W - L) d
 * is linear in L, so the lift the energy balance finds falls by W (1 - 1/1.1), within a tenth
 * of it (the rise at contact changes a little with the air), and the energy check fails. */
static void miscalibrations_show_in_the_checks(void **state)
{
    struct fixture *f = *state;
    struct metrics sound, platform, transducer;
    drop_miscalibrated(f, 0.0, 0.0, &sound);
    drop_miscalibrated(f, 0.05, 0.0, &platform);
    drop_miscalibrated(f, 0.0, 0.10, &transducer);
    assert_near(platform.v[METRIC_FORCE_DEVIATION], 0.05 / 1.05,
                sound.v[METRIC_FORCE_DEVIATION] + 1e-3);
    double drop = f->weight * (1.0 - 1.0 / 1.1);
    assert_near(sound.v[METRIC_LIFT_FROM_ENERGY] - transducer.v[METRIC_LIFT_FROM_ENERGY], drop,
                0.1 * drop);
    assert_true(transducer.v[METRIC_ENERGY_DEVIATION] > 0.03);
    assert_true(transducer.v[METRIC_FORCE_DEVIATION] < 0.01);
}

/* The interlocks refuse a command past a limit or out of sequence, and change nothing. */
static void interlocks_refuse_never_clamp(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    struct bench *b = open_sim(f, &p);
    char err[512];
    double m;
    assert_int_equal(bench_raise(b, 3.5, err, sizeof err), BENCH_REFUSED);
    assert_non_null(strstr(err, "up to 3.000 m"));
    assert_false(bench_raised(b));
    assert_int_equal(bench_set_pressure(b, 2e6, err, sizeof err), BENCH_REFUSED);
    assert_int_equal(bench_set_pressure(b, -1.0, err, sizeof err), BENCH_REFUSED);
    assert_false(bench_pressurised(b));
    assert_int_equal(bench_set_ballast(b, 100.0, err, sizeof err), BENCH_REFUSED); /* unweighed */
    assert_int_equal(bench_weigh(b, &m, err, sizeof err), 0);
    assert_int_equal(bench_set_ballast(b, 30000.0, err, sizeof err), BENCH_REFUSED);
    assert_int_equal(bench_release(b, err, sizeof err), BENCH_REFUSED); /* not raised */
    assert_int_equal(bench_raise(b, 1.0, err, sizeof err), 0);
    assert_int_equal(bench_release(b, err, sizeof err), BENCH_REFUSED); /* not armed */
    assert_non_null(strstr(err, "not armed"));
    assert_int_equal(bench_arm(b, 1e6, 1.0, err, sizeof err), BENCH_REFUSED);
    struct bench_record rec;
    struct bench_setup plan = plan_at(f, 5.0);
    assert_int_equal(bench_capture(b, &plan, &rec, err, sizeof err), BENCH_REFUSED);
    assert_true(bench_raised(b));
    /* every refusal is in the log, with its value and why */
    size_t n;
    struct bench_log_entry *log = bench_take_log(b, &n);
    int refused = 0;
    for (size_t i = 0; i < n; i++)
        refused += log[i].status == BENCH_REFUSED;
    assert_int_equal(refused, 9);
    assert_string_equal(log[0].operation, "raise");
    assert_true(log[0].value == 3.5);
    free(log);
    /* the safe state: vented and lowered */
    assert_int_equal(bench_set_pressure(b, 5e5, err, sizeof err), 0);
    assert_int_equal(bench_abort(b, err, sizeof err), 0);
    assert_false(bench_raised(b));
    assert_false(bench_pressurised(b));
    bench_close(b);
}

/* One seed, one session: the same seed gives the same samples, another seed others. */
static void a_seed_reproduces_a_session(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    struct bench_record a, b2, c;
    drop_on(f, &p, 1.0, 4.43, &a, NULL);
    drop_on(f, &p, 1.0, 4.43, &b2, NULL);
    p.seed = 2;
    drop_on(f, &p, 1.0, 4.43, &c, NULL);
    assert_int_equal(a.h.n, b2.h.n);
    assert_memory_equal(a.h.data, b2.h.data, a.h.n * BENCH_NCH * sizeof *a.h.data);
    assert_true(memcmp(a.h.data, c.h.data, a.h.n * BENCH_NCH * sizeof *a.h.data) != 0);
    bench_record_free(&a);
    bench_record_free(&b2);
    bench_record_free(&c);
}

/* A sim drop written out and replayed through the layer gives identical metrics. */
static void sim_to_file_to_replay_is_identical(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    struct bench_record rec;
    struct metrics live;
    drop_on(f, &p, 1.274, 5.0, &rec, &live);
    char err[512], path[] = DROPTEST_BINARY_DIR "/replay_test.csv";
    FILE *out = fopen(path, "w");
    if (!out) fail_msg("%s: cannot write", path);
    bench_record_print(&rec, out);
    if (fclose(out)) fail_msg("%s: cannot write", path);

    const struct bench_driver *d;
    void *self;
    struct bench *b;
    if (bench_replay_new(path, &d, &self, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(bench_open(&b, d, self, 600.0, NULL), 0);
    assert_int_equal(bench_raise(b, 1.5, err, sizeof err), BENCH_FAULT); /* not as recorded */
    assert_int_equal(bench_raise(b, rec.setup.release_height, err, sizeof err), 0);
    assert_int_equal(bench_arm(b, 2000.0, 1.3, err, sizeof err), 0);
    assert_int_equal(bench_release(b, err, sizeof err), 0);
    struct bench_record back;
    struct bench_setup plan = plan_at(f, 5.0);
    if (bench_capture(b, &plan, &back, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(bench_release(b, err, sizeof err), BENCH_REFUSED); /* not raised */
    bench_close(b);
    struct metrics replayed;
    analyse(&back, &replayed);
    for (int i = 0; i < METRIC_COUNT; i++) {
        if (isnan(live.v[i])) {
            assert_true(isnan(replayed.v[i]));
            continue;
        }
        if (live.v[i] != replayed.v[i])
            fail_msg("%s: live %.17g, replayed %.17g", metric_info[i].key, live.v[i],
                     replayed.v[i]);
    }
    bench_record_free(&rec);
    bench_record_free(&back);
    remove(path);
}

/* The faults: a stuck lock times out the release; a dead sensor fails its self-test; line
 * interference drops the force out of one drop only; a leak empties the actuators at its
 * rate (within the transducer's noise). */
static void injected_faults_show_where_they_should(void **state)
{
    struct fixture *f = *state;
    char err[512];
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    p.lock_stuck = -1;
    struct bench *b = open_sim(f, &p);
    assert_int_equal(bench_raise(b, 1.0, err, sizeof err), 0);
    assert_int_equal(bench_arm(b, 2000.0, 1.0, err, sizeof err), 0);
    assert_int_equal(bench_release(b, err, sizeof err), BENCH_TIMEOUT);
    assert_non_null(strstr(err, "lock did not open"));
    assert_true(bench_raised(b));
    bench_close(b);

    bench_sim_defaults(&p);
    p.dropout_channel = BENCH_FORCE;
    p.dropout_drops = 0;
    b = open_sim(f, &p);
    assert_int_equal(bench_check_sensors(b, err, sizeof err), BENCH_FAULT);
    assert_non_null(strstr(err, "tire_force"));
    bench_close(b);

    bench_sim_defaults(&p);
    p.dropout_channel = BENCH_FORCE;
    p.dropout_time = 0.45;
    p.dropout_drops = 1;
    b = open_sim(f, &p);
    assert_int_equal(bench_check_sensors(b, err, sizeof err), 0);
    struct bench_record rec;
    struct metrics m;
    drop(b, f, 1.274, 5.0, &rec);
    char aerr[256];
    int rc = bench_analyse(&rec, &m, aerr, sizeof aerr);
    assert_true(rc != 0 || m.v[METRIC_FORCE_DEVIATION] > 0.03);
    bench_record_free(&rec);
    drop(b, f, 1.274, 5.0, &rec);
    analyse(&rec, &m);
    assert_true(m.v[METRIC_FORCE_DEVIATION] < 0.01);
    bench_record_free(&rec);
    bench_close(b);

    bench_sim_defaults(&p);
    p.leak_rate = 2000.0;
    b = open_sim(f, &p);
    double p0, p1;
    assert_int_equal(bench_set_pressure(b, 7e5, err, sizeof err), 0);
    assert_int_equal(bench_read_pressure(b, &p0, err, sizeof err), 0);
    assert_int_equal(bench_hold(b, 10.0, err, sizeof err), 0);
    assert_int_equal(bench_read_pressure(b, &p1, err, sizeof err), 0);
    assert_near((p0 - p1) / 10.5, 2000.0 + 2.0, 100.0); /* the read takes 0.5 s; drift 2 Pa/s */
    bench_close(b);
}

/* A drop recorded elsewhere: its own units (mm, kN, ms, t), its own column order, a strut
 * load cell instead of an axle accelerometer, no lift or pressure channels. Read back into SI,
 * the Tables' five figures are the live drop's (to rounding, 1e-12), and what needs a channel
 * the file lacks is left out, not made up. */
static void replay_reads_a_foreign_record(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    struct bench_record rec;
    struct metrics live;
    drop_on(f, &p, 1.274, 5.0, &rec, &live); /* the analysis derives the strut force column */
    char err[512], path[] = DROPTEST_BINARY_DIR "/replay_foreign.csv";
    FILE *out = fopen(path, "w");
    const struct bench_setup *s = &rec.setup;
    fprintf(out,
            "# droptest bench record 1\n# from another lab's acquisition, units of its own\n"
            "# drop_mass = %.17g t\n# unsprung_mass = %.17g kg\n# piston_area = %.17g cm2\n"
            "# release_height = %.17g mm\n# lift_pressure = %.17g bar\n# sink_speed = %.17g m/s\n"
            "# lift_ratio = 1\n"
            "tire_force [kN],time [ms],cg_displacement [mm],stroke [mm],strut_force [kN]\n",
            s->drop_mass / 1e3, s->unsprung_mass, s->piston_area / 1e-4, s->release_height * 1e3,
            s->lift_pressure / 1e5, s->sink_speed);
    for (size_t i = 0; i < rec.h.n; i++) {
        const double *row = rec.h.data + i * BENCH_NCH;
        fprintf(out, "%.17g,%.17g,%.17g,%.17g,%.17g\n", row[BENCH_FORCE] / 1e3,
                row[BENCH_TIME] * 1e3, row[BENCH_DISPLACEMENT] * 1e3, row[BENCH_STROKE] * 1e3,
                row[BENCH_STRUT_FORCE] / 1e3);
    }
    fclose(out);
    struct bench_record back;
    if (bench_record_read(&back, path, err, sizeof err)) fail_msg("%s", err);
    assert_rel(back.rate, 2000.0, 1e-9);
    struct metrics m;
    analyse(&back, &m);
    const enum metric five[] = {METRIC_MAX_CG_DISPLACEMENT, METRIC_MAX_STROKE,
                                METRIC_MAX_TIRE_FORCE, METRIC_SYSTEM_ENERGY, METRIC_STRUT_ENERGY};
    for (size_t i = 0; i < sizeof five / sizeof *five; i++)
        assert_rel(m.v[five[i]], live.v[five[i]], 1e-12);
    assert_true(isnan(m.v[METRIC_FORCE_DEVIATION])); /* no accelerometers */
    assert_true(isnan(m.v[METRIC_LIFT_MAX_RATIO]));  /* no lift channel */
    assert_true(isfinite(m.v[METRIC_SINK_SPEED_CONTACT]));
    bench_record_free(&rec);
    bench_record_free(&back);
    remove(path);
}

/* A record file that is wrong is refused with its file and line. */
static void replay_refuses_bad_files(void **state)
{
    (void)state;
    char err[512], path[] = DROPTEST_BINARY_DIR "/replay_bad.csv";
    struct bench_record r;
    FILE *f = fopen(path, "w");
    fprintf(f, "# droptest bench record 1\n# drop_mass = 9400 kg\n# unsprung_mass = 200 kg\n"
               "# piston_area = 0.1257 m2\n# release_height = 1274 mm\n# lift_pressure = 7.3 bar\n"
               "# sink_speed = 5 m/s\n# lift_ratio = 1\n"
               "time [s],tire_force [kN],stroke [furlong]\n0,0,0\n");
    fclose(f);
    assert_int_equal(bench_record_read(&r, path, err, sizeof err), -1);
    assert_non_null(strstr(err, "replay_bad.csv:9: channel stroke in 'furlong'"));
    f = fopen(path, "w");
    fprintf(f, "# droptest bench record 1\n# drop_mass = 9400 kg\n");
    fprintf(f, "time [s],tire_force [kN]\n0,0\n");
    fclose(f);
    assert_int_equal(bench_record_read(&r, path, err, sizeof err), -1);
    assert_non_null(strstr(err, ":3: the setup line '# unsprung_mass"));
    remove(path);
}

/* Writes text into the file at path. */
static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* A line of a record has no length limit: a setup line and a header line of 20 000 bytes read
 * as what they say (a split line used to read as a second line, and the error named a setup
 * line that was there), and a 20 000-character key that is no setup key is refused as one,
 * at its line, its name shortened. */
static void replay_reads_lines_of_any_length(void **state)
{
    (void)state;
    char err[512], path[] = DROPTEST_BINARY_DIR "/replay_long.csv";
    enum { LONG = 20000 };
    size_t cap = 4 * LONG + 4096;
    char *text = malloc(cap), *p = text;
    p += sprintf(p, "# droptest bench record 1\n# drop_mass = 9400.");
    memset(p, '0', LONG), p += LONG; /* 9400.000...0: one number of 20 000 digits */
    p += sprintf(p, " kg\n# unsprung_mass = 200 kg\n# piston_area = 0.1257 m2\n"
                    "# release_height = 1274 mm\n# lift_pressure = 7.3 bar\n"
                    "# sink_speed = 5 m/s\n# lift_ratio = 1\n# ");
    memset(p, 'x', LONG), p += LONG; /* a comment: skipped, however long */
    p += sprintf(p, "\ntime [s],");
    memset(p, ' ', LONG), p += LONG; /* the header's second column after 20 000 spaces */
    p += sprintf(p, "tire_force [kN]\n0,0\n0.001,1\n");
    write_file(path, text);
    struct bench_record r;
    if (bench_record_read(&r, path, err, sizeof err)) fail_msg("%s", err);
    assert_near(r.setup.drop_mass, 9400.0, 0.0);
    assert_near(r.setup.lift_ratio, 1.0, 0.0);
    assert_int_equal(r.h.n, 2);
    assert_near(r.h.data[BENCH_NCH + BENCH_FORCE], 1000.0, 0.0);
    bench_record_free(&r);

    p = text + sprintf(text, "# droptest bench record 1\n# ");
    memset(p, 'a', LONG), p += LONG;
    sprintf(p, " = 1 kg\n");
    write_file(path, text);
    assert_int_equal(bench_record_read(&r, path, err, sizeof err), -1);
    assert_non_null(strstr(err, "replay_long.csv:2: unknown setup 'aaaaaaaaaa"));
    assert_non_null(strstr(err, "aaa...' (docs/bench.md lists them)"));
    free(text);
    remove(path);
}

/* docs/bench.md's table of setup keys is the reader's: the same keys in the same order, with
 * the same units and the same ones required. */
static void setup_keys_are_the_documented_ones(void **state)
{
    (void)state;
    FILE *f = fopen(DROPTEST_SOURCE_DIR "/docs/bench.md", "r");
    assert_non_null(f);
    char line[1024];
    size_t k = 0;
    int in_table = 0;
    while (fgets(line, sizeof line, f)) {
        if (!in_table) {
            in_table = strncmp(line, "| setup key | unit | required |", 30) == 0;
            continue;
        }
        if (strncmp(line, "| ---", 5) == 0) continue;
        if (line[0] != '|') break;
        char key[64], unit[16], required[8];
        assert_int_equal(sscanf(line, "| `%63[a-z_]` | %15s | %7[a-z] |", key, unit, required), 3);
        if (k == bench_nsetup_keys) fail_msg("docs/bench.md lists '%s', the reader does not", key);
        assert_string_equal(key, bench_setup_keys[k].key);
        assert_string_equal(unit, bench_setup_keys[k].unit);
        assert_string_equal(required, bench_setup_keys[k].required ? "yes" : "no");
        k++;
    }
    fclose(f);
    assert_true(in_table);
    if (k < bench_nsetup_keys)
        fail_msg("the reader knows '%s', docs/bench.md does not list it", bench_setup_keys[k].key);
}

/* The virtual rig's record at its defaults (gains, offsets, noise, the anti-alias filter, the
 * truth at 8 times the rate) pinned: each channel's sum over the 2 601 samples and three
 * metrics, to 1e-12 relative. The values are those the capture gave before it was made
 * faster (docs/performance.md; the rig model already with its analytic Jacobian): a change of
 * the algorithm, not of its rounding, fails here. */
static void the_virtual_rigs_record_is_pinned(void **state)
{
    struct bench_record rec;
    struct metrics m;
    default_drop(*state, &rec, &m);
    assert_int_equal(rec.h.n, 2601);
    double sum[BENCH_NMEASURED] = {0};
    for (size_t j = 0; j < rec.h.n; j++)
        for (int c = 0; c < BENCH_NMEASURED; c++)
            sum[c] += rec.h.data[j * BENCH_NCH + c];
    static const double pinned[BENCH_NMEASURED] = {
        1690.6499999999999, -595.52633721638381, 487.74687461042123,   119877960.52597992,
        9760.6778981478674, 104717024.09076506,  1926961585.1236231,   -270.29976785565003,
        1251.6134217557401, 1731.9123759858301,  -0.80760965035843768,
    };
    for (int c = 0; c < BENCH_NMEASURED; c++)
        assert_rel(sum[c], pinned[c], 1e-12);
    assert_rel(m.v[METRIC_MAX_TIRE_FORCE], 317321.81801242637, 1e-12);
    assert_rel(m.v[METRIC_MAX_STROKE], 0.43390815097054647, 1e-12);
    assert_rel(m.v[METRIC_SINK_SPEED_CONTACT], 4.9920912373015591, 1e-12);
    bench_record_free(&rec);
}

/* What an observer saw: the driver calls begun and ended, in order, and a wait's reports. */
struct seen {
    int begun, ended, open, updates, nested;
    double first, last; /* the first and last value reported */
    char ops[256];
};

static void seen_begin(void *user, const struct bench_wait *w)
{
    struct seen *s = user;
    s->nested |= s->open;
    s->open = 1;
    s->begun++;
    s->first = s->last = NAN;
    strncat(s->ops, w->operation, sizeof s->ops - strlen(s->ops) - 2);
    strcat(s->ops, " ");
}

static void seen_update(void *user, const struct bench_wait *w)
{
    struct seen *s = user;
    s->nested |= !s->open;
    s->updates++;
    if (isnan(s->first)) s->first = w->now;
    s->last = w->now;
}

static void seen_end(void *user, const struct bench_wait *w, int status)
{
    (void)w, (void)status;
    struct seen *s = user;
    s->open = 0;
    s->ended++;
}

/* Every driver call is begun and ended for the observer, one at a time (a refusal calls none);
 * on the virtual rig waiting in real time (wait_scale) a raise reports the height as it rises,
 * up to the target; an interrupt ends a wait (BENCH_STOPPED), but never the safe state's. */
static void the_observer_sees_every_driver_call(void **state)
{
    struct fixture *f = *state;
    struct bench_sim_params p;
    bench_sim_defaults(&p);
    p.wait_scale = 0.02; /* a raise of 0.5 m, 15 s of the bench's clock: 0.3 s, in 6 reports */
    const struct bench_driver *d;
    void *self;
    char err[512];
    if (bench_sim_new(&f->g, &f->r, &p, "test rig", &d, &self, err, sizeof err))
        fail_msg("%s", err);
    volatile sig_atomic_t stop = 0;
    struct bench *b;
    assert_int_equal(bench_open(&b, d, self, 600.0, &stop), 0);
    struct seen s = {0};
    bench_observe(b, &(struct bench_observer){seen_begin, seen_update, seen_end, &s});
    double h;
    assert_int_equal(bench_raise(b, 5.0, err, sizeof err), BENCH_REFUSED);
    assert_int_equal(s.begun, 0);
    assert_int_equal(bench_set_pressure(b, 7e5, err, sizeof err), 0);
    assert_int_equal(bench_raise(b, 0.5, err, sizeof err), 0);
    assert_true(s.updates > 3);
    assert_true(s.first > 0.0 && s.first < 0.5);
    assert_near(s.last, 0.5, 1e-12);
    assert_int_equal(bench_read_height(b, &h, err, sizeof err), 0);
    assert_int_equal(bench_safe(b, err, sizeof err), 0);
    assert_int_equal(s.begun, 4);
    assert_int_equal(s.ended, 4);
    assert_false(s.nested);
    assert_string_equal(s.ops, "set_pressure raise height safe ");
    /* interrupted: the raise ends at its next report; the safe state is made whatever */
    stop = 1;
    assert_int_equal(bench_raise(b, 0.5, err, sizeof err), BENCH_STOPPED);
    assert_non_null(strstr(err, "interrupted after"));
    assert_int_equal(bench_set_pressure(b, 7e5, err, sizeof err), BENCH_STOPPED);
    assert_int_equal(bench_safe(b, err, sizeof err), 0);
    bench_observe(b, NULL);
    bench_close(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(perfect_bench_measures_the_rig_model),
        cmocka_unit_test(free_fall_gives_the_sink_speed),
        cmocka_unit_test(energy_and_force_checks_hold_on_a_sound_bench),
        cmocka_unit_test(miscalibrations_show_in_the_checks),
        cmocka_unit_test(interlocks_refuse_never_clamp),
        cmocka_unit_test(a_seed_reproduces_a_session),
        cmocka_unit_test(sim_to_file_to_replay_is_identical),
        cmocka_unit_test(injected_faults_show_where_they_should),
        cmocka_unit_test(replay_reads_a_foreign_record),
        cmocka_unit_test(replay_refuses_bad_files),
        cmocka_unit_test(replay_reads_lines_of_any_length),
        cmocka_unit_test(setup_keys_are_the_documented_ones),
        cmocka_unit_test(the_virtual_rigs_record_is_pinned),
        cmocka_unit_test(the_observer_sees_every_driver_call),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
