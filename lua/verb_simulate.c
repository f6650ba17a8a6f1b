/* droptest simulate: one drop of a gear by a model, printed as a table or JSON, its time
 * history optionally written as CSV. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drop.h"
#include "names.h"
#include "fields.h"
#include "gearfile.h"
#include "rig.h"
#include "rigfile.h"
#include "outfile.h"
#include "report_units.h"
#include "store.h"
#include "units.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest simulate --gear FILE --sink V [options]\n"
    "\n"
    "Drops a gear once with a model and prints the figures of the paper's Tables 3-4.\n"
    "\n"
    "  --gear FILE        gear file (Lua, SI units; see docs/gear-file.md)\n"
    "  --sink V           sink speed at contact, m/s, or with a unit: \"10 ft/s\"\n"
    "  --lift N           lift ratio N = L / W, 0 to 1 (default 1; \"80 %\" too)\n"
    "  --mass M           drop mass, kg or \"20000 lb\" (default the gear's M1 + M2)\n"
    "  --model M          theoretical (default), reduced-mass or rig (needs --rig)\n"
    "  --rig FILE         rig file for the rig model (Lua, SI units; docs/rig-file.md)\n"
    "  --attitude DEG     landing attitude theta, degrees (or \"0.05 rad\"), axle forward +\n"
    "                     (rig model)\n"
    "  --horizontal-speed V  horizontal speed V_L, m/s (rig model: the wheel is dragged)\n"
    "  --height H         release height, m (or \"6 in\"): the free-fall height that\n"
    "                     gives the sink speed (alone, V = sqrt(2 g H); default\n"
    "                     V^2 / 2 g); the run starts at touchdown, as a campaign's\n"
    "  --duration T       time limit, s (default 1); the run also ends once settled\n"
    "  --rate HZ          time-history sample rate, Hz (default 1000)\n"
    "  --rtol R           solver relative tolerance (default 1e-6)\n"
    "  --units SYSTEM     the table's units: si (default: mm, kN, J) or imperial (in, lbf,\n"
    "                     ft-lbf, ft/s, lb)\n"
    "  --json             print one JSON object (SI units) instead of the table\n"
    "  --csv FILE         write the time history as CSV (SI units, a unit in each header)\n"
    "  --db FILE          store the run (gear, condition, metrics, history) in FILE;\n"
    "                     a failed run is stored as failed, with its reason\n"
    "  --campaign NAME    the campaign the stored run joins (default: simulate)\n"
    "  -h, --help         this help\n"
    "\n"
    "Exit codes: 0 ok, 1 the run failed (the message says why), 2 bad arguments or gear,\n"
    "or a database that cannot be opened or written.\n";

void verb_catch_signals(void (*handler)(int))
{
    struct sigaction sa; /* not signal(): its System V semantics reset the handler */
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int verb_parse_number(const char *verb, const char *option, const char *text, const char *unit,
                      double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(text, &end);
    if (errno || end == text || *end != '\0' || !isfinite(v)) {
        fprintf(stderr, "droptest %s: %s '%s': expected a number (%s)\n", verb, option, text, unit);
        return -1;
    }
    *out = v;
    return 0;
}

int verb_parse_units(const char *verb, const char *text, enum units_system *sys)
{
    if (units_system_parse(text, sys) == 0) return 0;
    fprintf(stderr, "droptest %s: --units '%s': expected si or imperial\n", verb, text);
    return -1;
}

int verb_unknown_option(const char *verb, const char *arg, const struct option *longopts,
                        const char *usage)
{
    const char *known[64];
    char names[64][40];
    int n = 0;
    for (const struct option *o = longopts; o->name && n < 63; o++, n++) {
        snprintf(names[n], sizeof names[n], "--%s", o->name);
        known[n] = names[n];
    }
    known[n] = NULL;
    char word[64], hint[96];
    snprintf(word, sizeof word, "%.*s", (int)strcspn(arg, "="), arg); /* --sinc=5: --sinc */
    fprintf(stderr, "droptest %s: unknown or incomplete option '%s'%s\n%s", verb, arg,
            names_hint(hint, sizeof hint, word, known), usage);
    return EXIT_BAD_INPUT;
}

int verb_parse_quantity(const char *verb, const char *option, const char *text, const char *si,
                        double *out)
{
    char err[1024];
    if (units_parse(text, si, option, out, NULL, err, sizeof err) == 0) return 0;
    fprintf(stderr, "droptest %s: %s\n", verb, err);
    return -1;
}

static int write_csv(const char *path, const struct drop_history *h)
{
    struct outfile o;
    char err[2200];
    if (outfile_open(&o, path, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: --csv %s\n", err);
        return -1;
    }
    for (int c = 0; c < h->nch; c++)
        fprintf(o.f, "%s%s [%s]", c ? "," : "", drop_channels[c].name, drop_channels[c].unit);
    fputc('\n', o.f);
    for (size_t i = 0; i < h->n; i++) {
        const double *row = h->data + i * (size_t)h->nch;
        for (int c = 0; c < h->nch; c++)
            fprintf(o.f, "%s%.10g", c ? "," : "", row[c]);
        fputc('\n', o.f);
    }
    if (outfile_close(&o, 1, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: --csv %s\n", err);
        return -1;
    }
    return 0;
}

static void print_json(const struct gear *g, enum drop_model model, const struct drop_condition *c,
                       const struct drop_result *r)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "gear", g->name);
    cJSON_AddStringToObject(root, "model", drop_model_name(model));
    cJSON_AddStringToObject(root, "status", r->failed ? "failed" : "ok");
    if (r->failed) cJSON_AddStringToObject(root, "message", r->message);
    cJSON *cond = cJSON_AddObjectToObject(root, "condition");
    cJSON_AddNumberToObject(cond, "sink_speed", c->sink_speed);
    cJSON_AddNumberToObject(cond, "lift_ratio", c->lift_ratio);
    cJSON_AddNumberToObject(cond, "release_height", c->release_height);
    cJSON_AddNumberToObject(cond, "attitude", c->attitude);
    cJSON_AddNumberToObject(cond, "horizontal_speed", c->horizontal_speed);
    cJSON *m = cJSON_AddObjectToObject(root, "metrics");
    cJSON *u = cJSON_AddObjectToObject(root, "units");
    for (int i = 0; i < METRIC_COUNT; i++) {
        double v = r->metrics.v[i];
        if (isfinite(v))
            cJSON_AddNumberToObject(m, metric_info[i].key, v);
        else
            cJSON_AddNullToObject(m, metric_info[i].key);
        cJSON_AddStringToObject(u, metric_info[i].key, metric_info[i].unit);
    }
    cJSON *s = cJSON_AddObjectToObject(root, "solver");
    cJSON_AddNumberToObject(s, "steps", (double)r->stats.steps);
    cJSON_AddNumberToObject(s, "rhs_evals", (double)r->stats.rhs_evals);
    cJSON_AddNumberToObject(s, "jac_evals", (double)r->stats.jac_evals);
    cJSON_AddNumberToObject(s, "root_evals", (double)r->stats.root_evals);
    cJSON_AddNumberToObject(s, "restarts", (double)r->stats.restarts);
    cJSON_AddNumberToObject(s, "error_test_fails", (double)r->stats.error_test_fails);
    cJSON_AddNumberToObject(s, "nonlin_fails", (double)r->stats.nonlin_fails);
    cJSON_AddNumberToObject(s, "samples", (double)r->history.n);
    char *text = cJSON_Print(root);
    if (text) puts(text);
    free(text);
    cJSON_Delete(root);
}

static void print_table(const struct gear *g, enum drop_model model, const struct drop_condition *c,
                        const struct drop_result *r, enum units_system sys)
{
    const double *v = r->metrics.v;
    char shown[300];
    struct display sink = display_in("m/s", sys);
    printf("%s: %s model, sink speed %.*f %s at contact, lift ratio %.3f\n\n",
           fields_term(shown, sizeof shown, g->name, 0), drop_model_name(model), sink.decimals,
           v[METRIC_SINK_SPEED_CONTACT] * sink.scale, sink.unit, c->lift_ratio);
    static const struct {
        enum metric m;
        int at; /* the metric holding its time, or -1 */
    } rows[] = {
        {METRIC_MAX_CG_DISPLACEMENT, METRIC_TIME_MAX_CG_DISPLACEMENT},
        {METRIC_MAX_STROKE, METRIC_TIME_MAX_STROKE},
        {METRIC_MAX_TIRE_FORCE, METRIC_TIME_MAX_TIRE_FORCE},
        {METRIC_SYSTEM_ENERGY, -1},
        {METRIC_STRUT_ENERGY, -1},
        {METRIC_MAX_STRUT_FORCE, METRIC_TIME_MAX_STRUT_FORCE},
        {METRIC_MAX_TIRE_DEFLECTION, -1},
        {METRIC_STRUT_EFFICIENCY, -1},
        {METRIC_SYSTEM_EFFICIENCY, -1},
        {METRIC_LOAD_FACTOR, -1},
        {METRIC_LIFT, -1},
        {METRIC_DROP_MASS, -1},
        {METRIC_EFFECTIVE_MASS, -1},
        {METRIC_LIFT_PRESSURE, -1},
        {METRIC_LIFT_SETPOINT_RATIO, -1},
        {METRIC_LIFT_CONTACT, -1},
        {METRIC_LIFT_RISE_TIME, -1},
        {METRIC_LIFT_MAX_RATIO, -1},
        {METRIC_LIFT_MIN_RATIO, -1},
        {METRIC_ACTUATOR_TRAVEL, -1},
        {METRIC_MAX_DRAG_LOAD, METRIC_TIME_MAX_DRAG_LOAD},
        {METRIC_SPIN_UP_TIME, -1},
        {METRIC_MAX_AFT_DEFLECTION, -1},
        {METRIC_MAX_SPRING_BACK, -1},
        {METRIC_PLATFORM_FRICTION_WORK, -1},
        {METRIC_GUIDE_FRICTION_WORK, -1},
        {METRIC_ENERGY_RESIDUAL, -1},
    };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        enum metric m = rows[i].m;
        if (isnan(v[m])) continue;
        struct display d = display_in(metric_info[m].unit, sys);
        if (m == METRIC_ENERGY_RESIDUAL) /* a small pure number: scientific notation */
            printf("  %-52s %12.2e %-3s", metric_info[m].label, v[m], d.unit);
        else
            printf("  %-52s %12.*f %-3s", metric_info[m].label, d.decimals, v[m] * d.scale, d.unit);
        if (rows[i].at >= 0) printf("   at %.4f s", v[rows[i].at]);
        putchar('\n');
    }
    printf("\n  %s at %.3f s; %ld steps, %ld right-hand sides, %ld restarts\n",
           v[METRIC_SETTLED] > 0 ? "settled" : "time limit", v[METRIC_END_TIME], r->stats.steps,
           r->stats.rhs_evals, r->stats.restarts);
}

/* What the command line asks for. */
struct simulate_args {
    const char *gear_path, *csv, *db, *campaign, *rig_path;
    double attitude_deg;
    int json, have_sink, have_height;
    enum units_system units; /* the table's, not --json's (SI always) */
    enum drop_model model;
    struct drop_condition cond;
    struct drop_options opt;
};

/* One option into a. Returns -1 to go on, or the exit code. */
static int simulate_option(int ch, const char *arg, struct simulate_args *a)
{
    int bad = 0;
    switch (ch) {
    case 'g': a->gear_path = arg; break;
    case 's':
        bad = verb_parse_quantity("simulate", "--sink", arg, "m/s", &a->cond.sink_speed);
        a->have_sink = 1;
        break;
    case 'l': bad = verb_parse_quantity("simulate", "--lift", arg, "1", &a->cond.lift_ratio); break;
    case 'M': bad = verb_parse_quantity("simulate", "--mass", arg, "kg", &a->cond.drop_mass); break;
    case 'H':
        bad = verb_parse_quantity("simulate", "--height", arg, "m", &a->cond.release_height);
        a->have_height = 1;
        break;
    case 'd':
        bad = verb_parse_quantity("simulate", "--duration", arg, "s", &a->opt.duration);
        break;
    case 'r': bad = verb_parse_number("simulate", "--rate", arg, "Hz", &a->opt.rate); break;
    case 't': bad = verb_parse_number("simulate", "--rtol", arg, "1", &a->opt.rtol); break;
    case 'm':
        if (drop_model_parse(arg, &a->model)) {
            char list[256];
            fprintf(stderr, "droptest simulate: --model '%s': expected %s\n", arg,
                    drop_model_list(list, sizeof list));
            return EXIT_BAD_INPUT;
        }
        break;
    case 'R': a->rig_path = arg; break;
    case 'a': {
        const char *given; /* a bare number is in degrees; "0.05 rad" or "3 deg" converts */
        char err[1024];
        bad = units_parse(arg, "rad", "--attitude", &a->attitude_deg, &given, err, sizeof err);
        if (bad) fprintf(stderr, "droptest simulate: %s\n", err);
        if (!bad && given) a->attitude_deg *= 180.0 / 3.14159265358979323846;
        break;
    }
    case 'x':
        bad = verb_parse_quantity("simulate", "--horizontal-speed", arg, "m/s",
                                  &a->cond.horizontal_speed);
        break;
    case 'U': bad = verb_parse_units("simulate", arg, &a->units); break;
    case 'j': a->json = 1; break;
    case 'c': a->csv = arg; break;
    case 'D': a->db = arg; break;
    case 'C': a->campaign = arg; break;
    default: return EXIT_BAD_INPUT;
    }
    return bad ? EXIT_BAD_INPUT : -1;
}

/* The command line into a. Returns -1 to go on, or the exit code. */
static int parse_simulate(int argc, char **argv, struct simulate_args *a)
{
    static const struct option longopts[] = {{"gear", required_argument, NULL, 'g'},
                                             {"sink", required_argument, NULL, 's'},
                                             {"lift", required_argument, NULL, 'l'},
                                             {"mass", required_argument, NULL, 'M'},
                                             {"units", required_argument, NULL, 'U'},
                                             {"model", required_argument, NULL, 'm'},
                                             {"height", required_argument, NULL, 'H'},
                                             {"duration", required_argument, NULL, 'd'},
                                             {"rate", required_argument, NULL, 'r'},
                                             {"rtol", required_argument, NULL, 't'},
                                             {"json", no_argument, NULL, 'j'},
                                             {"csv", required_argument, NULL, 'c'},
                                             {"db", required_argument, NULL, 'D'},
                                             {"campaign", required_argument, NULL, 'C'},
                                             {"rig", required_argument, NULL, 'R'},
                                             {"attitude", required_argument, NULL, 'a'},
                                             {"horizontal-speed", required_argument, NULL, 'x'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        if (ch == 'h') {
            fputs(usage, stdout);
            return EXIT_OK;
        }
        if (ch == '?' || ch == ':') {
            return verb_unknown_option("simulate", argv[optind - 1], longopts, usage);
        }
        int code = simulate_option(ch, optarg, a);
        if (code >= 0) return code;
    }
    if (optind < argc) {
        fprintf(stderr, "droptest simulate: unexpected argument '%s'\n", argv[optind]);
        return EXIT_BAD_INPUT;
    }
    return -1;
}

/* The options that must be given, the run options' and the condition's checks; the condition
 * completed as a campaign's droptest.condition completes it (condition.h). Returns -1 to go
 * on, or the exit code. */
static int check_simulate(struct simulate_args *a)
{
    char err[1024];
    if (!a->gear_path) {
        fprintf(stderr, "droptest simulate: --gear FILE is required\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    if (!a->have_sink && !a->have_height) {
        fprintf(stderr, "droptest simulate: --sink V (m/s) or --height H (m) is required\n");
        return EXIT_BAD_INPUT;
    }
    /* the height as given, before a sink speed is derived from it (the message then names
     * what the user wrote) */
    double h = a->cond.release_height;
    if (a->have_height && !(isfinite(h) && h >= 0.0 && h <= 20.0)) {
        fprintf(stderr, "droptest simulate: --height %g m: expected 0 to 20 m\n", h);
        return EXIT_BAD_INPUT;
    }
    if (drop_options_check(&a->opt, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    if (drop_model_takes_rig(a->model) != (a->rig_path != NULL)) {
        fprintf(stderr, "droptest simulate: %s\n",
                a->rig_path ? "--rig FILE is for --model rig" : "--model rig needs --rig FILE");
        return EXIT_BAD_INPUT;
    }
    a->cond.attitude = a->attitude_deg * (3.14159265358979323846 / 180.0); /* degrees in */
    /* a height alone sets the sink speed at contact by free fall, V = sqrt(2 g h); a sink
     * speed alone the release height that gives it, h = V^2 / 2 g. The run starts at
     * touchdown either way. */
    if (!a->have_sink) a->cond.sink_speed = drop_condition_fall_speed(a->cond.release_height, 0.0);
    if (!a->have_height)
        a->cond.release_height = drop_condition_fall_height(a->cond.sink_speed, 0.0);
    if (drop_condition_check(&a->cond, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    return -1;
}

/* Stores the run in the store and says so. Returns the exit code's part: 0, or bad input. */
static int store_simulation(struct store *store, int64_t campaign_id, const struct simulate_args *a,
                            const struct gear *gear, const struct rig *rig,
                            const struct drop_result *r, double wall)
{
    char err[1024];
    struct store_run sr = {.campaign_id = campaign_id,
                           .gear = gear,
                           .gear_origin = a->gear_path,
                           .rig = a->rig_path ? rig : NULL,
                           .rig_origin = a->rig_path,
                           .condition = &a->cond,
                           .source = drop_model_name(a->model),
                           .result = r,
                           .rate = a->opt.rate,
                           .rtol = a->opt.rtol,
                           .wall_time = wall};
    int64_t run_id;
    if (store_put_run(store, &sr, &run_id, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    fprintf(stderr, "  stored as run %lld in %s (campaign %s)\n", (long long)run_id, a->db,
            a->campaign);
    return EXIT_OK;
}

/* Runs the drop, prints it and writes or stores what was asked for. Returns the exit code. */
static int simulate(struct simulate_args *a, const struct gear *gear, const struct rig *rig,
                    struct store *store, int64_t campaign_id)
{
    a->opt.keep_history = a->csv != NULL || a->db != NULL;
    struct drop_result r;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int rc = drop_run(gear, a->rig_path ? rig : NULL, a->model, &a->cond, &a->opt, &r);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    int code = EXIT_OK;
    if (a->json) print_json(gear, a->model, &a->cond, &r);
    if (rc) {
        fprintf(stderr, "droptest simulate: run failed: %s\n", r.message);
        code = EXIT_RUN_FAILED;
    } else {
        if (!a->json) print_table(gear, a->model, &a->cond, &r, a->units);
        if (a->csv && write_csv(a->csv, &r.history)) code = EXIT_BAD_INPUT;
    }
    double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (store && store_simulation(store, campaign_id, a, gear, rig, &r, wall))
        code = EXIT_BAD_INPUT;
    drop_result_free(&r);
    return code;
}

int verb_simulate(int argc, char **argv)
{
    struct simulate_args a = {.campaign = "simulate",
                              .model = DROP_THEORETICAL,
                              .cond = {.sink_speed = 0.0, .lift_ratio = 1.0}};
    drop_options_default(&a.opt);
    int code = parse_simulate(argc, argv, &a);
    if (code < 0) code = check_simulate(&a);
    if (code >= 0) return code;
    char err[1024];
    struct gear gear;
    struct rig rig = {0};
    if (gearfile_load(a.gear_path, &gear, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    if (a.rig_path && rigfile_load(a.rig_path, &rig, err, sizeof err)) {
        fprintf(stderr, "droptest simulate: %s\n", err);
        gear_free(&gear);
        return EXIT_BAD_INPUT;
    }
    /* The store is opened before the run, so that a database that cannot take it is said
     * before any work is done. */
    struct store *store = NULL;
    int64_t campaign_id = 0;
    if (a.db && (store_open(&store, a.db, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err) ||
                 store_campaign_for(store, a.campaign, &campaign_id, err, sizeof err))) {
        fprintf(stderr, "droptest simulate: %s\n", err);
        code = EXIT_BAD_INPUT;
    } else {
        code = simulate(&a, &gear, &rig, store, campaign_id);
    }
    store_close(store);
    gear_free(&gear);
    rig_free(&rig);
    return code;
}
