/* calibrun: a campaign's calibrations and orifice designs (dt.calibrate, dt.design_orifice,
 * docs/calibration.md), carried out after the runs and the drop tests: each searched (its
 * independent runs in --jobs worker processes), stored with every evaluation, and its gear
 * run where it was calibrated and where it predicts; --resume keeps the finished ones and
 * Ctrl-C stops one after the evaluation under way. */
#include "campaign.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "calibrate.h"
#include "fields.h"
#include "orifice.h"
#include "pool.h"
#include "progress.h"
#include "sandbox.h"
#include "store.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The time the calibration or design under way must end by (CLOCK_MONOTONIC), or 0. */
static double deadline;

/* An interrupt (Ctrl-C, SIGTERM) or --max-seconds stops a calibration's or design's search. */
static int interrupted(void *user)
{
    const struct campaign *c = user;
    if (*c->interrupted) return 1;
    return deadline > 0 && now() > deadline ? CALIBRATE_STOP_TIME : 0;
}

/* The measured figures of the source's runs in this campaign (those of the tag, when one is
 * given), as targets; with channels, the runs' stored time histories too (into hist[], which
 * the caller frees), where they have one. */
static int measured_targets(struct campaign *c, const char *source, const char *tag,
                            const int *channels, int nchannels, double history_weight,
                            struct calibrate_target *t, struct drop_history *hist, int max, int *n,
                            char *err, size_t errlen)
{
    struct store_measured_run *runs = malloc((size_t)max * sizeof *runs);
    *n = 0;
    if (!runs) {
        snprintf(err, errlen, "out of memory for %d measured runs", max);
        return -1;
    }
    int got = store_measured_runs(c->host->store, c->host->campaign_id, source, tag, runs, max, err,
                                  errlen);
    if (got < 0) {
        free(runs);
        return -1;
    }
    *n = got;
    for (int i = 0; i < *n; i++) {
        struct calibrate_target *x = &t[i];
        x->condition = runs[i].condition; /* as stored: its release height and drop mass too */
        memcpy(x->measured, runs[i].metrics, sizeof x->measured);
        if (nchannels > 0) {
            int stored;
            char herr[512];
            struct drop_history *h = &hist[i];
            if (store_get_history(c->host->store, runs[i].run_id, h, &stored, herr, sizeof herr) ==
                0) {
                x->history = h;
                memcpy(x->channels, channels, (size_t)nchannels * sizeof *channels);
                x->nchannels = nchannels;
                x->history_weight = history_weight;
            }
        }
    }
    free(runs);
    if (*n == 0) {
        char names[512];
        int k = store_run_sources(c->host->store, c->host->campaign_id, tag, names, sizeof names,
                                  err, errlen);
        if (k < 0) return -1;
        snprintf(err, errlen,
                 "measured = '%s'%s%s%s: the campaign has no successful run of that source%s; "
                 "%s%s (a dt.import's or dt.measured's source, or a drop test's)",
                 source, tag && *tag ? ", tag = '" : "", tag && *tag ? tag : "",
                 tag && *tag ? "'" : "", tag && *tag ? " and tag" : "",
                 k ? "its runs' sources are " : "it has no successful run", k ? names : "");
        return -1;
    }
    return 0;
}

struct evaluation_log {
    double *rows; /* [k][1 + n] */
    int n, count, cap;
    struct progress bar; /* the evaluations' line on a terminal */
    double best;         /* the least objective so far */
};

static void log_evaluation(void *user, int k, double objective, const double *x)
{
    struct evaluation_log *log = user;
    char best[64];
    if (!(objective >= log->best)) log->best = objective; /* NAN never best */
    snprintf(best, sizeof best, "best objective %.6g", log->best);
    progress_update(&log->bar, k, best);
    if (log->count == log->cap) {
        int cap = log->cap ? 2 * log->cap : 64;
        double *rows = realloc(log->rows, (size_t)cap * (size_t)(1 + log->n) * sizeof *rows);
        if (!rows) return; /* the log is short then; the calibration goes on */
        log->rows = rows;
        log->cap = cap;
    }
    double *row = log->rows + (size_t)log->count++ * (size_t)(1 + log->n);
    row[0] = objective;
    memcpy(row + 1, x, (size_t)log->n * sizeof *x);
}

/* Runs a derived gear (calibrated, designed) with the model at a condition (history kept),
 * stores it under the derivation's source with its tag, and judges it. */
static int store_derived_run(struct campaign *c, enum drop_model model,
                             const struct drop_options *options, const struct gear *g,
                             const char *origin, const struct rig *rig, const char *rig_origin,
                             const struct drop_condition *dc, const char *source, const char *tag,
                             const char *key)
{
    char err[1024];
    struct lcondition k = {.c = *dc};
    snprintf(k.tag, sizeof k.tag, "%s", tag);
    int64_t run_id;
    int done = store_run_done(c->host->store, c->host->campaign_id, key, &run_id, err, sizeof err);
    int failed = done > 0 ? store_run_failed(c->host->store, run_id, err, sizeof err) : 0;
    if (done < 0 || failed < 0) return campaign_script_error(c, "a derived gear's run", err);
    if (done) { /* stored before an interruption: kept, counted, judged again */
        c->resumed++;
        c->failed += failed;
        campaign_run_verdicts(c, run_id, source, &k);
        return 0;
    }
    struct drop_options o = *options;
    o.keep_history = 1;
    struct drop_result r;
    double t0 = now();
    drop_run(g, rig, model, dc, &o, &r);
    if (r.failed) c->failed++;
    struct store_run sr = {.campaign_id = c->host->campaign_id,
                           .gear = g,
                           .gear_origin = origin,
                           .condition = dc,
                           .source = source,
                           .result = &r,
                           .rate = o.rate,
                           .rtol = o.rtol,
                           .wall_time = now() - t0,
                           .plan_key = key,
                           .tag = tag,
                           .rig = rig,
                           .rig_origin = rig_origin};
    int rc = store_put_run(c->host->store, &sr, &run_id, err, sizeof err);
    drop_result_free(&r);
    if (rc) return campaign_script_error(c, "storing a derived gear's run", err);
    c->runs++;
    campaign_run_verdicts(c, run_id, source, &k);
    return 0;
}

/* What a resumed campaign holds of a calibration or design: its derived gear's canonical
 * JSON (NULL when it failed or found no feasible design). */
struct kept {
    int found;
    char *gear_json; /* malloc'd */
};

/* How many of the n derived runs whose plan keys fmt (with index, name and j) makes are not
 * stored yet; -1 with err. */
static int missing_runs(struct campaign *c, const char *fmt, int index, const char *name, int n,
                        char *err, size_t errlen)
{
    int missing = 0;
    char key[512];
    for (int j = 0; j < n; j++) {
        int64_t run_id;
        snprintf(key, sizeof key, fmt, index, name, j);
        int done = store_run_done(c->host->store, c->host->campaign_id, key, &run_id, err, errlen);
        if (done < 0) return -1;
        missing += !done;
    }
    return missing;
}

/* A kept derivation searched again to complete its runs must find the gear it found then (g
 * NULL: it found none). Returns 0, or -1 with the campaign's message. */
static int same_gear(struct campaign *c, const struct kept *kept, const struct gear *g,
                     const char *what, const char *name)
{
    char *json = g ? store_gear_json(g) : NULL;
    int same = json && kept->gear_json && strcmp(json, kept->gear_json) == 0;
    free(json);
    if (same) return 0;
    char msg[512];
    snprintf(msg, sizeof msg,
             "%s '%s': searched again to complete the runs an interruption left missing, it "
             "found another gear than the stored one; run the campaign anew (without --resume)",
             what, name);
    return campaign_script_error(c, "--resume", msg);
}

/* What a calibration and an orifice design hold alike: the campaign, the plan's table at t
 * (the index-th derivation), its name, gear and rig, and the pool its runs go to. */
struct derivation {
    struct campaign *c;
    int t, index;
    char name[128];
    struct lgear *g;
    struct lrig *rig;
    struct pool_factory pool;
    struct batch_runner runner;
};

/* Fills b from the plan's table at t. */
static void derivation_begin(struct derivation *b, struct campaign *c, int t, int index)
{
    b->c = c;
    b->t = t;
    b->index = index;
    b->g = campaign_field_gear(c->L, t);
    b->rig = ldroptest_field_rig(c->L, t);
    ldroptest_field_string(c->L, t, "name", b->name, sizeof b->name);
    b->pool = (struct pool_factory){c->host->jobs};
    pool_runner(&b->runner, &b->pool);
}

/* A planned calibration as C holds it while it is carried out. The target arrays have room
 * for one more than a calibration takes: a measured source with more runs is read one past
 * the limit, and calibrate_check refuses the count instead of a silent cut. */
struct calibration {
    struct derivation base;
    int npredict;
    char method[32], global[32];
    struct calibrate_problem p;
    struct calibrate_param params[CALIBRATE_MAX_PARAMS];
    struct calibrate_target targets[CALIBRATE_MAX_TARGETS + 1];
    struct drop_history histories[CALIBRATE_MAX_TARGETS + 1]; /* measured, read from the store */
    struct drop_condition predict[CALIBRATE_MAX_TARGETS];     /* those with bands */
    char origin[1024];                                        /* the calibrated gear's */
};

/* The measured histories a calibration read from the store. */
static void free_histories(struct drop_history *h)
{
    for (int i = 0; i < CALIBRATE_MAX_TARGETS + 1; i++) {
        free(h[i].data);
        h[i].data = NULL;
    }
}

/* A count of the plan's table t (dflt when absent) into *out: 0, or -1 with err for a value
 * that is not a whole number from lo to hi (a cast would have cut 2.9 to 2 and wrapped 1e10). */
static int count_field(lua_State *L, int t, const char *key, int dflt, int lo, int hi, int *out,
                       char *err, size_t errlen)
{
    double v = ldroptest_field_number(L, t, key, dflt);
    if (!(v >= lo && v <= hi && v == floor(v))) {
        snprintf(err, errlen, "%s = %g: expected a whole number from %d to %d", key, v, lo, hi);
        return -1;
    }
    *out = (int)v;
    return 0;
}

/* The search's settings and the parameters from the plan's table. */
static void read_search(struct calibration *k)
{
    lua_State *L = k->base.c->L;
    int t = k->base.t;
    char model_name[32];
    struct calibrate_problem *p = &k->p;
    *p = (struct calibrate_problem){.gear = &k->base.g->g,
                                    .rig = k->base.rig ? &k->base.rig->r : NULL};
    p->model = DROP_THEORETICAL;
    drop_model_parse(ldroptest_field_string(L, t, "model", model_name, sizeof model_name),
                     &p->model);
    p->method =
        *ldroptest_field_string(L, t, "method", k->method, sizeof k->method) ? k->method : "bobyqa";
    p->xtol = ldroptest_field_number(L, t, "xtol", 1e-4);
    p->global =
        *ldroptest_field_string(L, t, "global", k->global, sizeof k->global) ? k->global : NULL;
    p->noise = ldroptest_field_number(L, t, "noise", 0.0);
    drop_options_default(&p->options);
    p->options.rtol = ldroptest_field_number(L, t, "rtol", p->options.rtol);
    p->runner = &k->base.runner;
    p->stop = interrupted;
    p->stop_user = k->base.c;
    ldroptest_rawfield(L, t, "parameters");
    p->nparams = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0; /* more: calibrate_check says */
    for (int i = 0; i < p->nparams && i < CALIBRATE_MAX_PARAMS; i++) {
        lua_rawgeti(L, -1, i + 1);
        ldroptest_field_string(L, -1, "path", k->params[i].path, sizeof k->params[i].path);
        k->params[i].lower = ldroptest_field_number(L, -1, "lower", NAN);
        k->params[i].upper = ldroptest_field_number(L, -1, "upper", NAN);
        k->params[i].prior_sd = ldroptest_field_number(L, -1, "prior_sd", 0.0);
        k->params[i].prior_mean = ldroptest_field_number(L, -1, "prior_mean", NAN);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    p->params = k->params;
    ldroptest_rawfield(L, t, "metrics");
    lua_pushnil(L);
    while (lua_istable(L, -2) && lua_next(L, -2)) {
        int m = lua_type(L, -2) == LUA_TSTRING ? metrics_find(lua_tostring(L, -2)) : -1;
        if (m >= 0) p->weight[m] = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

/* The measured source's runs as targets (with their histories when channels are asked for).
 * Returns 0, or -1 with err. */
static int read_measured_targets(struct calibration *k, const char *source, char *err,
                                 size_t errlen)
{
    lua_State *L = k->base.c->L;
    char tag[64];
    int channels[CALIBRATE_MAX_CHANNELS], nchannels = 0;
    double history_weight = 1.0;
    ldroptest_rawfield(L, k->base.t, "histories"); /* {channels..., weight = w} */
    if (lua_istable(L, -1)) {
        int m = (int)lua_rawlen(L, -1);
        for (int i = 0; i < m && nchannels < CALIBRATE_MAX_CHANNELS; i++) {
            lua_rawgeti(L, -1, i + 1);
            const char *name = lua_tostring(L, -1);
            for (int ch = 0; name && ch < DROP_NCHANNELS; ch++)
                if (strcmp(name, drop_channels[ch].name) == 0) channels[nchannels++] = ch;
            lua_pop(L, 1);
        }
        history_weight = ldroptest_field_number(L, -1, "weight", 1.0);
    }
    lua_pop(L, 1);
    if (measured_targets(k->base.c, source,
                         ldroptest_field_string(L, k->base.t, "tag", tag, sizeof tag), channels,
                         nchannels, history_weight, k->targets, k->histories,
                         CALIBRATE_MAX_TARGETS + 1, &k->p.ntargets, err, errlen))
        return -1;
    return 0;
}

/* The plan's own targets: a condition and the figures to match each. Returns 0, or -1. */
static int read_plan_targets(struct calibration *k, char *err, size_t errlen)
{
    lua_State *L = k->base.c->L;
    ldroptest_rawfield(L, k->base.t, "targets");
    k->p.ntargets = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0; /* more: refused later */
    for (int i = 0; i < k->p.ntargets && i < CALIBRATE_MAX_TARGETS; i++) {
        struct calibrate_target *x = &k->targets[i];
        lua_rawgeti(L, -1, i + 1);
        struct lcondition lc;
        ldroptest_rawfield(L, -1, "condition");
        if (ldroptest_condition(L, -1, &lc, err, errlen)) return -1;
        lua_pop(L, 1);
        x->condition = lc.c;
        for (int m = 0; m < METRIC_COUNT; m++)
            x->measured[m] = NAN;
        ldroptest_rawfield(L, -1, "figures");
        lua_pushnil(L);
        while (lua_istable(L, -2) && lua_next(L, -2)) {
            int m = lua_type(L, -2) == LUA_TSTRING ? metrics_find(lua_tostring(L, -2)) : -1;
            if (m >= 0) x->measured[m] = lua_tonumber(L, -1);
            lua_pop(L, 1);
        }
        lua_pop(L, 2);
    }
    lua_pop(L, 1);
    return 0;
}

/* Reads the calibration and refuses, before any run, one that cannot work. Returns 0, or -1
 * with the campaign's message. */
static int read_calibration(struct calibration *k)
{
    lua_State *L = k->base.c->L;
    char err[2048], source[128];
    read_search(k);
    if (count_field(L, k->base.t, "max_evaluations", 200, 1, 10000000, &k->p.max_evaluations, err,
                    sizeof err))
        return campaign_script_error(k->base.c, "calibrate", err);
    if (count_field(L, k->base.t, "global_evaluations", k->p.global ? k->p.max_evaluations / 2 : 0,
                    0, 10000000, &k->p.global_evaluations, err, sizeof err))
        return campaign_script_error(k->base.c, "calibrate", err);
    int rc = *ldroptest_field_string(L, k->base.t, "measured", source, sizeof source)
                 ? read_measured_targets(k, source, err, sizeof err)
                 : read_plan_targets(k, err, sizeof err);
    if (rc) return campaign_script_error(k->base.c, "calibrate", err);
    k->p.targets = k->targets;
    if (calibrate_check(&k->p, err, sizeof err)) { /* refused before any run */
        char what[200];
        snprintf(what, sizeof what, "calibration '%s'", k->base.name);
        return campaign_script_error(k->base.c, what, err);
    }
    ldroptest_rawfield(L, k->base.t, "predict");
    k->npredict = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0;
    /* the first CALIBRATE_MAX_TARGETS predicted conditions get bands (docs/calibration.md) */
    for (int i = 0; i < k->npredict && i < CALIBRATE_MAX_TARGETS; i++) {
        lua_rawgeti(L, -1, i + 1);
        struct lcondition lc;
        if (ldroptest_condition(L, -1, &lc, err, sizeof err))
            return campaign_script_error(k->base.c, "calibrate: predict", err);
        lua_pop(L, 1);
        k->predict[i] = lc.c;
    }
    lua_pop(L, 1);
    k->p.predict = k->predict;
    k->p.npredict = k->npredict < CALIBRATE_MAX_TARGETS ? k->npredict : CALIBRATE_MAX_TARGETS;
    return 0;
}

/* What a resumed campaign kept of the calibration: sets *search when it must be searched
 * again (runs are missing). Returns 1 when nothing is left to do, 0 to go on, -1 failed. */
static int resume_calibration(struct calibration *k, const struct kept *kept, int *search)
{
    char err[2048];
    *search = 1;
    if (!kept->found) return 0;
    int missing = 0, more = 0;
    if (kept->gear_json &&
        ((missing = missing_runs(k->base.c, "calibration#%d|%s|calibration|%d", k->base.index,
                                 k->base.name, k->p.ntargets, err, sizeof err)) < 0 ||
         (more = missing_runs(k->base.c, "calibration#%d|%s|prediction|%d", k->base.index,
                              k->base.name, k->npredict, err, sizeof err)) < 0))
        return campaign_script_error(k->base.c, "calibrate", err);
    missing += more;
    *search = missing > 0;
    char shown[sizeof k->base.name];
    fields_term(shown, sizeof shown, k->base.name, 0);
    if (*search)
        fprintf(stderr,
                "calibration %s: kept from before; searched again for its %d missing runs\n", shown,
                missing);
    else
        fprintf(stderr, "calibration %s: kept from before%s\n", shown,
                kept->gear_json ? "" : " (it failed)");
    if (kept->gear_json) return 0;
    k->base.c->failed++;
    return 1;
}

/* Under the parameters (their +- is one standard deviation): the correlations, the
 * condition number, the misfit and whether the calibration may be trusted to predict. */
static void print_uncertainty(const struct calibration *k, const struct calibrate_result *r)
{
    int n = k->p.nparams;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double c = r->correlation[i * n + j];
            if (fabs(c) >= 0.9)
                fprintf(stderr, "  correlation of %s and %s: %.3f\n", k->params[i].path,
                        k->params[j].path, c);
        }
    fprintf(stderr,
            "  condition number of J^T W J %.3g; misfit %.3g (reduced chi-square, %d degrees of "
            "freedom, figures' noise %g; +- is one standard deviation)\n",
            r->condition_number, r->misfit, r->dof, k->p.noise > 0.0 ? k->p.noise : 0.01);
    if (r->unidentified) {
        fprintf(stderr, "  WARNING: %d of %d parameters %s not identified by the data (",
                r->unidentified, n, r->unidentified == 1 ? "is" : "are");
        for (int i = 0, said = 0; i < n; i++)
            if (k->params[i].unidentified)
                fprintf(stderr, "%s%s", said++ ? ", " : "", k->params[i].path);
        fprintf(stderr,
                "; the sd is not smaller than 0.9 of the prior's, or the parameter lies on a "
                "direction the figures do not see): their values are the prior's, not the drop "
                "test's, and so is what the predictions take from them; to identify one, match "
                "a figure or a time history that moves it (histories = {...}), add a drop test "
                "at another condition, or narrow its prior from what else is known of it "
                "(docs/calibration.md)\n");
    }
    if (r->misfit > CALIBRATE_MISFIT_UNTRUSTED)
        fprintf(stderr,
                "  WARNING: a misfit of %.3g (above %g): the model family cannot fit the drop test "
                "within its noise, and its predictions are not to be trusted\n",
                r->misfit, CALIBRATE_MISFIT_UNTRUSTED);
    else if (!(r->dof > 0))
        fprintf(stderr,
                "  WARNING: %d degrees of freedom (matched figures and priors less parameters): "
                "nothing checks the model family, and its predictions are not to be trusted\n",
                r->dof);
}

/* " m3": the SI unit of parameter path to print after its figures, "" for a ratio (unit 1, a
 * drop test's deviation) or a path without a unit. */
static const char *param_unit(const char *path)
{
    const char *u = strncmp(path, "drop.", 5) == 0  ? NULL
                    : strncmp(path, "rig.", 4) == 0 ? fieldtab_parameter_unit(rig_fields, path + 4)
                                                    : fieldtab_parameter_unit(gear_fields, path);
    static char buf[32];
    if (!u || strcmp(u, "1") == 0) return "";
    snprintf(buf, sizeof buf, " %s", u);
    return buf;
}

/* Stores the searched calibration and prints its outcome. Returns 1 when it ends there
 * (failed, stopped), 0 to run the calibrated gear, -1 failed. */
static int store_calibration(struct calibration *k, const struct calibrate_result *r,
                             const struct evaluation_log *log, double wall)
{
    static const char *const status[] = {"converged", "budget", "failed", "stopped"};
    char err[2048];
    struct calibrate_problem *p = &k->p;
    int ok = r->status != CALIBRATE_FAILED;
    struct store_calibration sc = {.campaign_id = k->base.c->host->campaign_id,
                                   .name = k->base.name,
                                   .model = drop_model_name(p->model),
                                   .method = p->method,
                                   .gear = &k->base.g->g,
                                   .gear_origin = k->base.g->origin,
                                   .gear_hash = k->base.g->hash,
                                   .calibrated = ok ? &r->gear : NULL,
                                   .calibrated_origin = k->origin,
                                   .status = status[r->status],
                                   .message = r->message,
                                   .evaluations = r->evaluations,
                                   .max_evaluations = p->max_evaluations,
                                   .start_objective = r->start_objective,
                                   .final_objective = r->final_objective,
                                   .wall_time = wall,
                                   .params = k->params,
                                   .nparams = p->nparams,
                                   .iterations = log->rows,
                                   .niterations = log->count,
                                   .targets = k->targets,
                                   .ntargets = p->ntargets,
                                   .weight = p->weight,
                                   .computed = ok ? r->computed : NULL,
                                   .sensitivity = ok ? r->sensitivity : NULL,
                                   .global = p->global,
                                   .global_evaluations = p->global_evaluations,
                                   .noise = p->noise > 0.0 ? p->noise : 0.01,
                                   .predict = p->predict,
                                   .npredict = p->npredict,
                                   .result = ok ? r : NULL};
    int64_t cal_id;
    if (store_put_calibration(k->base.c->host->store, &sc, &cal_id, NULL, err, sizeof err))
        return campaign_script_error(k->base.c, "storing the calibration", err);
    char shown[sizeof k->base.name];
    fprintf(stderr, "calibration %s: %s%s\n", fields_term(shown, sizeof shown, k->base.name, 0),
            ok ? "" : "FAILED: ", r->message);
    for (int i = 0; i < p->nparams; i++) {
        const struct calibrate_param *c = &k->params[i];
        const char *u = param_unit(c->path);
        fprintf(stderr, "  %-28s %12.6g -> %12.6g", c->path, c->start, c->final);
        char sd[48];
        snprintf(sd, sizeof sd, "%.4g%s", c->sd, u);
        if (ok) fprintf(stderr, " +- %-14s", isfinite(c->sd) ? sd : "free");
        fprintf(stderr, "   [%g, %g]%s", c->lower, c->upper, u);
        if (c->prior_sd > 0.0)
            fprintf(stderr, " prior %g +- %g%s", isfinite(c->prior_mean) ? c->prior_mean : c->start,
                    c->prior_sd, u);
        fprintf(stderr, "%s\n", ok && c->unidentified ? "  UNIDENTIFIED" : "");
    }
    if (ok) print_uncertainty(k, r);
    if (ok && r->status != CALIBRATE_STOPPED) return 0;
    k->base.c->failed += !ok;
    return 1; /* an interrupted one is stored as stopped; the campaign ends interrupted */
}

/* Searches, names the calibrated gear and stores the calibration (or, kept from before,
 * checks that it found the same gear). Returns 1 when it ends there, 0 to run the calibrated
 * gear, -1 failed. */
static int search_calibration(struct calibration *k, const struct kept *kept,
                              struct calibrate_result *r)
{
    struct evaluation_log log = {.n = k->p.nparams, .best = INFINITY};
    k->p.on_evaluation = log_evaluation;
    k->p.user = &log;
    progress_begin(&log.bar, k->base.c->progress, "evaluations", k->p.max_evaluations);
    double t0 = now();
    calibrate_run(&k->p, r);
    progress_end(&log.bar);
    double wall = now() - t0;
    /* the calibrated gear: a gear row whose name and origin say where it comes from */
    int len = snprintf(k->origin, sizeof k->origin,
                       "calibration '%s' (campaign %lld) of %s:", k->base.name,
                       (long long)k->base.c->host->campaign_id, k->base.g->origin);
    for (int i = 0; i < k->p.nparams && len > 0 && (size_t)len < sizeof k->origin; i++)
        len += snprintf(k->origin + len, sizeof k->origin - (size_t)len, " %s=%.6g",
                        k->params[i].path, k->params[i].final);
    if (r->status != CALIBRATE_FAILED)
        snprintf(r->gear.name, sizeof r->gear.name, "%.80s [calibrated: %.30s]", k->base.g->g.name,
                 k->base.name);
    int rc;
    if (!kept->found)
        rc = store_calibration(k, r, &log, wall);
    else if (r->status == CALIBRATE_STOPPED)
        rc = 1; /* the campaign ends interrupted; --resume completes it later */
    else
        rc = same_gear(k->base.c, kept, r->status == CALIBRATE_FAILED ? NULL : &r->gear,
                       "calibration", k->base.name);
    free(log.rows);
    free_histories(k->histories); /* the measured histories served */
    return rc;
}

/* The calibrated model as a source of its own, run at the calibration's conditions and at
 * those it predicts (with nothing searched, every one of them is stored already). Returns 0,
 * or -1 failed. */
static int run_calibrated(struct calibration *k, struct calibrate_result *r)
{
    lua_State *L = k->base.c->L;
    char err[2048], label[256], source[200], sinks[96] = "", key[512];
    for (int i = 0, n = 0; i < k->p.ntargets && n < 80; i++)
        n += snprintf(sinks + n, sizeof sinks - (size_t)n, "%s%g", i ? ", " : "",
                      k->targets[i].condition.sink_speed);
    if (!*ldroptest_field_string(L, k->base.t, "label", label, sizeof label))
        snprintf(label, sizeof label, "%s (calibrated at %s m/s)", drop_model_label(k->p.model),
                 sinks);
    snprintf(source, sizeof source, "calibrated:%s", k->base.name);
    const struct rig *cal_rig = r->has_rig ? &r->rig : NULL; /* with its calibrated values */
    if (cal_rig)
        snprintf(r->rig.name, sizeof r->rig.name, "%.80s [calibrated: %.30s]", k->base.rig->r.name,
                 k->base.name);
    if (store_source(k->base.c->host->store, source, "model", label, err, sizeof err))
        return campaign_script_error(k->base.c, "calibrate", err);
    const char *rig_origin = k->base.rig ? k->origin : NULL;
    for (int i = 0; i < k->p.ntargets; i++) {
        snprintf(key, sizeof key, "calibration#%d|%s|calibration|%d", k->base.index, k->base.name,
                 i);
        if (store_derived_run(k->base.c, k->p.model, &k->p.options, &r->gear, k->origin, cal_rig,
                              rig_origin, &k->targets[i].condition, source, "calibration", key))
            return -1;
    }
    ldroptest_rawfield(L, k->base.t, "predict");
    for (int i = 0; i < k->npredict; i++) {
        lua_rawgeti(L, -1, i + 1);
        struct lcondition lc;
        if (ldroptest_condition(L, -1, &lc, err, sizeof err))
            return campaign_script_error(k->base.c, "calibrate: predict", err);
        lua_pop(L, 1);
        snprintf(key, sizeof key, "calibration#%d|%s|prediction|%d", k->base.index, k->base.name,
                 i);
        if (store_derived_run(k->base.c, k->p.model, &k->p.options, &r->gear, k->origin, cal_rig,
                              rig_origin, &lc.c, source, "prediction", key))
            return -1;
    }
    lua_pop(L, 1);
    return 0;
}

/* One planned calibration: checked (refused before any run), searched, stored, and the
 * calibrated gear run at the calibration's conditions and at those it predicts. */
static int carry_out_calibration(struct campaign *c, int t, int index, const struct kept *kept)
{
    struct calibration k;
    memset(&k, 0, sizeof k);
    derivation_begin(&k.base, c, t, index);
    struct calibrate_result r;
    memset(&r, 0, sizeof r);
    int search = 0;
    int rc = read_calibration(&k);
    if (rc == 0) rc = resume_calibration(&k, kept, &search);
    if (rc == 0 && search) rc = search_calibration(&k, kept, &r);
    if (rc == 0) rc = run_calibrated(&k, &r);
    free_histories(k.histories);
    calibrate_result_free(&r);
    return rc < 0 ? -1 : 0;
}

/* A planned orifice design as C holds it while it is carried out. */
struct design {
    struct derivation base;
    struct orifice_problem p;
    struct drop_condition conds[ORIFICE_MAX_CONDITIONS];
    struct progress bar; /* the evaluations' line on a terminal */
};

/* Reads the design from the plan's table and refuses, before any run, one that cannot work.
 * Returns 0, or -1 with the campaign's message. */
static int read_design(struct design *d)
{
    lua_State *L = d->base.c->L;
    int t = d->base.t;
    char err[2048], model_name[32], goal[32];
    struct orifice_problem *p = &d->p;
    *p = (struct orifice_problem){.gear = &d->base.g->g,
                                  .rig = d->base.rig ? &d->base.rig->r : NULL};
    p->model = DROP_THEORETICAL;
    drop_model_parse(ldroptest_field_string(L, t, "model", model_name, sizeof model_name),
                     &p->model);
    p->goal = strcmp(ldroptest_field_string(L, t, "goal", goal, sizeof goal), "peak-load") == 0
                  ? ORIFICE_PEAK_LOAD
                  : ORIFICE_EFFICIENCY;
    if (count_field(L, t, "pin_points", 0, 0, ORIFICE_MAX_PIN, &p->pin_points, err, sizeof err))
        return campaign_script_error(d->base.c, "design_orifice", err);
    p->area_lower = ldroptest_field_number(L, t, "area_lower", NAN);
    p->area_upper = ldroptest_field_number(L, t, "area_upper", NAN);
    p->rebound_lower = ldroptest_field_number(L, t, "rebound_lower", NAN);
    p->rebound_upper = ldroptest_field_number(L, t, "rebound_upper", NAN);
    p->rebound = isfinite(p->rebound_lower);
    p->max_stroke = ldroptest_field_number(L, t, "max_stroke", NAN);
    p->max_load_factor = ldroptest_field_number(L, t, "max_load_factor", 0.0);
    p->max_rebound = ldroptest_field_number(L, t, "max_rebound", 0.0);
    if (count_field(L, t, "max_evaluations", 300, 1, 10000000, &p->max_evaluations, err,
                    sizeof err))
        return campaign_script_error(d->base.c, "design_orifice", err);
    p->xtol = ldroptest_field_number(L, t, "xtol", 1e-4);
    drop_options_default(&p->options);
    p->runner = &d->base.runner;
    p->stop = interrupted;
    p->stop_user = d->base.c;
    ldroptest_rawfield(L, t, "conditions");
    p->nconditions = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0;
    for (int i = 0; i < p->nconditions && i < ORIFICE_MAX_CONDITIONS; i++) {
        lua_rawgeti(L, -1, i + 1);
        struct lcondition k;
        if (ldroptest_condition(L, -1, &k, err, sizeof err))
            return campaign_script_error(d->base.c, "design_orifice", err);
        lua_pop(L, 1);
        d->conds[i] = k.c;
    }
    lua_pop(L, 1);
    p->conditions = d->conds;
    if (orifice_check(p, err, sizeof err)) { /* refused before any run */
        char what[200];
        snprintf(what, sizeof what, "orifice design '%s'", d->base.name);
        return campaign_script_error(d->base.c, what, err);
    }
    return 0;
}

/* Stores the designed (or, kept, the starting) gear's runs at the design's conditions under
 * its source. Returns 0, or -1 failed. */
static int run_designed(struct design *d, const struct gear *g, const char *origin,
                        const struct rig *rig, const char *rig_origin)
{
    char source[200], key[512];
    snprintf(source, sizeof source, "designed:%s", d->base.name);
    for (int i = 0; i < d->p.nconditions; i++) {
        snprintf(key, sizeof key, "design#%d|%s|%d", d->base.index, d->base.name, i);
        if (store_derived_run(d->base.c, d->p.model, &d->p.options, g, origin, rig, rig_origin,
                              &d->conds[i], source, "design", key))
            return -1;
    }
    return 0;
}

/* What a resumed campaign kept of the design. Returns 1 when nothing is left to search (its
 * runs kept, counted and judged again), 0 to search, -1 failed. */
static int resume_design(struct design *d, const struct kept *kept)
{
    char err[2048];
    if (!kept->found) return 0; /* as a kept calibration: whole, or searched again for its runs */
    int missing = kept->gear_json ? missing_runs(d->base.c, "design#%d|%s|%d", d->base.index,
                                                 d->base.name, d->p.nconditions, err, sizeof err)
                                  : 0;
    if (missing < 0) return campaign_script_error(d->base.c, "design_orifice", err);
    char shown[sizeof d->base.name];
    fields_term(shown, sizeof shown, d->base.name, 0);
    if (missing)
        fprintf(stderr,
                "orifice design %s: kept from before; searched again for its %d missing runs\n",
                shown, missing);
    else
        fprintf(stderr, "orifice design %s: kept from before\n", shown);
    if (!kept->gear_json) return 1;
    if (missing) return 0;
    return run_designed(d, &d->base.g->g, d->base.g->origin, NULL, NULL) ? -1 : 1;
}

/* The design's outcome on the terminal: its margins and the orifice it found. */
static void print_design(const struct design *d, const struct orifice_result *r)
{
    static const char *const what[3] = {"stroke at the highest sink speed", "load factor",
                                        "rebound"};
    char shown[sizeof d->base.name];
    fprintf(stderr, "orifice design %s: %s%s\n", fields_term(shown, sizeof shown, d->base.name, 0),
            r->feasible ? "" : "NO FEASIBLE DESIGN: ", r->message);
    for (int i = 0; i < 3; i++)
        if (isfinite(r->start_margin[i]))
            fprintf(stderr, "  margin of the %-34s %10.4g -> %10.4g%s\n", what[i],
                    r->start_margin[i], r->feasible ? r->final_margin[i] : NAN, i == 0 ? " m" : "");
    const struct strut_oil *o = &r->gear.strut.oil;
    for (size_t i = 0; r->feasible && i < o->main.pin.n; i++)
        fprintf(stderr, "  metering pin at %6.1f mm: %10.4g mm2\n", 1e3 * o->main.pin.x[i],
                1e6 * o->main.pin.y[i]);
    if (r->feasible && !o->main.pin.n)
        fprintf(stderr, "  main orifice %10.4g mm2\n", 1e6 * o->main.orifice_area);
    if (r->feasible && d->p.rebound)
        fprintf(stderr, "  rebound orifice %10.4g mm2\n", 1e6 * o->rebound_orifice_area);
}

/* A design's evaluation on its progress line, with the best feasible design's figure. */
static void design_progress(void *user, int k, double best)
{
    struct design *d = user;
    char text[64] = "no feasible design yet";
    if (isfinite(best))
        snprintf(text, sizeof text,
                 d->p.goal == ORIFICE_EFFICIENCY ? "best mean efficiency %.4f"
                                                 : "best load factor %.4f",
                 d->p.goal == ORIFICE_EFFICIENCY ? -best : best);
    progress_update(&d->bar, k, text);
}

/* Optimises, stores the design (or, kept, checks it found the same gear), prints it and runs
 * the designed gear. Returns 0, or -1 failed. */
static int search_design(struct design *d, const struct kept *kept, struct orifice_result *r)
{
    char err[2048], what[200], origin[1300], label[256], source[200];
    double t0 = now();
    progress_begin(&d->bar, d->base.c->progress, "evaluations", d->p.max_evaluations);
    d->p.on_evaluation = design_progress;
    d->p.user = d;
    int failed = orifice_run(&d->p, r);
    progress_end(&d->bar);
    if (failed) {
        snprintf(what, sizeof what, "orifice design '%s'", d->base.name);
        return campaign_script_error(d->base.c, what, r->message);
    }
    snprintf(origin, sizeof origin, "orifice design '%s' (campaign %lld) of %s", d->base.name,
             (long long)d->base.c->host->campaign_id, d->base.g->origin);
    if (r->feasible)
        snprintf(r->gear.name, sizeof r->gear.name, "%.70s [orifice design: %.30s]",
                 d->base.g->g.name, d->base.name);
    struct store_design sd = {.campaign_id = d->base.c->host->campaign_id,
                              .name = d->base.name,
                              .goal = d->p.goal == ORIFICE_PEAK_LOAD ? "peak-load" : "efficiency",
                              .gear = &d->base.g->g,
                              .gear_origin = d->base.g->origin,
                              .gear_hash = d->base.g->hash,
                              .designed = r->feasible ? &r->gear : NULL,
                              .designed_origin = origin,
                              .result = r,
                              .stroke_limit = d->p.max_stroke,
                              .load_factor_limit = d->p.max_load_factor,
                              .rebound_limit = d->p.max_rebound,
                              .wall_time = now() - t0};
    if (kept->found) {
        if (r->stopped) return 0; /* the campaign ends interrupted; --resume completes it later */
        if (same_gear(d->base.c, kept, r->feasible ? &r->gear : NULL, "orifice design",
                      d->base.name))
            return -1;
    } else if (store_put_design(d->base.c->host->store, &sd, NULL, err, sizeof err)) {
        return campaign_script_error(d->base.c, "storing the orifice design", err);
    }
    print_design(d, r);
    if (!r->feasible || r->stopped) return 0;
    if (!*ldroptest_field_string(d->base.c->L, d->base.t, "label", label, sizeof label))
        snprintf(label, sizeof label, "%s, orifice designed (%s)", drop_model_label(d->p.model),
                 d->base.name);
    snprintf(source, sizeof source, "designed:%s", d->base.name);
    if (store_source(d->base.c->host->store, source, "model", label, err, sizeof err))
        return campaign_script_error(d->base.c, "design_orifice", err);
    return run_designed(d, &r->gear, origin, d->base.rig ? &d->base.rig->r : NULL,
                        d->base.rig ? d->base.rig->origin : NULL);
}

/* One planned orifice design: checked (refused before any run), optimised, stored, and the
 * designed gear run at the design's conditions. */
static int carry_out_design(struct campaign *c, int t, int index, const struct kept *kept)
{
    struct design d;
    memset(&d, 0, sizeof d);
    derivation_begin(&d.base, c, t, index);
    int rc = read_design(&d);
    if (rc == 0) rc = resume_design(&d, kept);
    if (rc != 0) return rc < 0 ? -1 : 0;
    struct orifice_result r;
    rc = search_design(&d, kept, &r);
    orifice_result_free(&r);
    return rc;
}

/* Whether this campaign already holds the calibration or design of that name, finished (a
 * resumed campaign keeps it, as it keeps finished runs; an interrupted one is searched again),
 * and its derived gear. 0, or -1 with err. */
static int already_done(struct campaign *c, int design, const char *name, struct kept *kept,
                        char *err, size_t errlen)
{
    kept->found = 0;
    kept->gear_json = NULL;
    int64_t id = c->host->campaign_id;
    int rc = design
                 ? store_kept_design(c->host->store, id, name, &kept->gear_json, err, errlen)
                 : store_kept_calibration(c->host->store, id, name, &kept->gear_json, err, errlen);
    kept->found = rc == 1;
    return rc < 0 ? -1 : 0;
}

int calibrun_carry_out(struct campaign *c)
{
    lua_State *L = c->L;
    campaign_plan_list(L, "calibrations");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        ldroptest_rawfield(L, t, "design");
        int design = lua_toboolean(L, -1);
        lua_pop(L, 1);
        char name[128];
        struct kept kept;
        char err[1024];
        if (already_done(c, design, ldroptest_field_string(L, t, "name", name, sizeof name), &kept,
                         err, sizeof err))
            return campaign_script_error(c, "calibrate", err);
        /* --max-seconds bounds each: its search stops ("stopped"), the watchdog ends what
         * does not */
        double limit = sandbox_seconds(L);
        deadline = limit > 0 ? now() + limit : 0;
        /* a grace as long again: the evaluation under way (many model runs) ends first */
        sandbox_watchdog_arm(NULL, limit, limit > SANDBOX_GRACE ? limit : SANDBOX_GRACE,
                             design ? "an orifice design" : "a calibration");
        int rc = design ? carry_out_design(c, t, i, &kept) : carry_out_calibration(c, t, i, &kept);
        sandbox_watchdog_disarm();
        free(kept.gear_json);
        int late = deadline > 0 && now() > deadline;
        deadline = 0;
        if (rc) return -1;
        if (late && !*c->interrupted)
            fprintf(stderr,
                    "droptest run: %s %s: stopped at the time limit of %g s (raise it with "
                    "--max-seconds)\n",
                    design ? "orifice design" : "calibration", name, limit);
        if (*c->interrupted) return 0; /* stored as stopped; the campaign ends interrupted */
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return 0;
}
