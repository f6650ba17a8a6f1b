#include "calibrate.h"

#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const struct {
    const char *name;
    nlopt_algorithm algorithm;
} methods[] = {
    {"bobyqa", NLOPT_LN_BOBYQA},
    {"neldermead", NLOPT_LN_NELDERMEAD},
    {"sbplx", NLOPT_LN_SBPLX},
    {"cobyla", NLOPT_LN_COBYLA},
};

/* The global phases (docs/calibration.md): NLopt's multi-level single-linkage with
 * low-discrepancy starts, controlled random search with local mutation, improved stochastic
 * ranking evolution. */
static const struct {
    const char *name;
    nlopt_algorithm algorithm;
} globals[] = {
    {"mlsl", NLOPT_G_MLSL_LDS},
    {"crs2", NLOPT_GN_CRS2_LM},
    {"isres", NLOPT_GN_ISRES},
};

/* The algorithm of name in the n entries of a table of names and algorithms (methods,
 * globals): 0 and *out, or -1. */
#define FIND_ALGORITHM(table, name, out)                                                           \
    do {                                                                                           \
        for (size_t i_ = 0; i_ < sizeof table / sizeof table[0]; i_++)                             \
            if (strcmp(name, table[i_].name) == 0) {                                               \
                *(out) = (int)table[i_].algorithm;                                                 \
                return 0;                                                                          \
            }                                                                                      \
        return -1;                                                                                 \
    } while (0)

int calibrate_global_parse(const char *name, int *out)
{
    FIND_ALGORITHM(globals, name, out);
}

int calibrate_method_parse(const char *name, int *out)
{
    FIND_ALGORITHM(methods, name, out);
}

/* A working copy of the gear with the parameters at p (SI). Returns 0, or -1 when the gear
 * cannot work there (message in err). */
/* Sets parameter path (a gear's, or with "rig." a rig's) of the working gear and rig. */
/* The drop test's own nuisance quantities: the deviations of its actual sink speed (relative)
 * and lift ratio (absolute) from the measured runs' nominal ones (docs/bench.md's
 * deviations), applied to the calibration's targets, never to its predictions. */
static int nuisance(const char *path)
{
    return strcmp(path, "drop.sink_speed") == 0 ? 1 : strcmp(path, "drop.lift_ratio") == 0 ? 2 : 0;
}

static int set_param(const struct gear *base, struct gear *g, struct rig *rig, const char *path,
                     double v)
{
    if (nuisance(path)) return 0; /* the condition's, applied where each target runs */
    if (strncmp(path, "rig.", 4) == 0) return rig ? rig_set_parameter(rig, path + 4, v) : -1;
    return gear_set_parameter(g, base, path, v);
}

static int get_param(const struct gear *g, const struct rig *rig, const char *path, double *v)
{
    if (nuisance(path)) {
        *v = 0.0; /* no deviation */
        return 0;
    }
    if (strncmp(path, "rig.", 4) == 0) return rig ? rig_get_parameter(rig, path + 4, v) : -1;
    return gear_get_parameter(g, path, v);
}

/* Target condition c as the drop test actually made it, with the parameters' deviations at p. */
static struct drop_condition actual(const struct calibrate_problem *pb, const double *p,
                                    struct drop_condition c)
{
    for (int i = 0; i < pb->nparams; i++) {
        int k = nuisance(pb->params[i].path);
        if (k == 1) c.sink_speed *= 1.0 + p[i];
        if (k == 2) c.lift_ratio += p[i];
    }
    return c;
}

static int gear_at(const struct calibrate_problem *pb, struct gear *work, struct rig *rig,
                   const double *p, char *err, size_t errlen)
{
    for (int i = 0; i < pb->nparams; i++)
        set_param(pb->gear, work, rig, pb->params[i].path, p[i]);
    if (gear_check(work, err, errlen)) return -1;
    return rig ? rig_check(rig, err, errlen) : 0;
}

static int run_model(const struct calibrate_problem *pb, const struct gear *g,
                     const struct rig *rig, const struct drop_condition *c, int history,
                     struct drop_result *r)
{
    struct drop_options o = pb->options;
    o.keep_history = history;
    return drop_run(g, rig, pb->model, c, &o, r);
}

/* The model's channel c at time t, linear between its samples (held past its ends). */
static double sample_at(const struct drop_history *h, int c, double t, size_t *k)
{
    size_t nch = (size_t)h->nch;
    while (*k + 1 < h->n && h->data[(*k + 1) * nch + DROP_CH_TIME] < t)
        (*k)++;
    if (*k + 1 >= h->n) return h->data[(h->n - 1) * nch + (size_t)c];
    double t0 = h->data[*k * nch + DROP_CH_TIME], t1 = h->data[(*k + 1) * nch + DROP_CH_TIME];
    double y0 = h->data[*k * nch + (size_t)c], y1 = h->data[(*k + 1) * nch + (size_t)c];
    if (t <= t0 || t1 <= t0) return y0;
    return y0 + (y1 - y0) * (t - t0) / (t1 - t0);
}

/* The mean over the channels of (RMS(model - measured) / measured range)^2, the model
 * resampled onto the measured samples' times. */
static double history_residual(const struct calibrate_target *t, const struct drop_history *model)
{
    const struct drop_history *m = t->history;
    double sum = 0.0;
    int used = 0;
    for (int i = 0; i < t->nchannels; i++) {
        int c = t->channels[i];
        if (c >= m->nch || c >= model->nch || m->n == 0 || model->n == 0) continue;
        double lo = INFINITY, hi = -INFINITY, sq = 0.0;
        size_t k = 0, n = 0;
        for (size_t j = 0; j < m->n; j++) {
            double y = m->data[j * (size_t)m->nch + (size_t)c];
            double tj = m->data[j * (size_t)m->nch + DROP_CH_TIME];
            if (!isfinite(y)) continue;
            double e = sample_at(model, c, tj, &k) - y;
            sq += e * e;
            n++;
            lo = fmin(lo, y);
            hi = fmax(hi, y);
        }
        if (n == 0 || !(hi > lo)) continue;
        double rel = sqrt(sq / (double)n) / (hi - lo);
        sum += rel * rel;
        used++;
    }
    return used ? sum / used : NAN;
}

/* sum over targets and metrics of w ((computed - measured) / measured)^2 */
static double objective_of(const struct calibrate_problem *pb, const double *computed)
{
    double sum = 0.0;
    for (int t = 0; t < pb->ntargets; t++) {
        const struct calibrate_target *x = &pb->targets[t];
        if (x->history)
            sum += x->history_weight * computed[t * METRIC_COUNT + METRIC_HISTORY_RESIDUAL];
        for (int m = 0; m < METRIC_COUNT; m++) {
            double w = pb->weight[m], meas = pb->targets[t].measured[m];
            if (!(w > 0.0) || !isfinite(meas) || meas == 0.0) continue;
            double e = (computed[t * METRIC_COUNT + m] - meas) / meas;
            sum += w * e * e;
        }
    }
    return sum;
}

/* The measured figures' relative sd (0: 1 %). */
static double noise_of(const struct calibrate_problem *pb)
{
    return pb->noise > 0.0 ? pb->noise : 0.01;
}

/* The prior's mean of parameter i (the gear's value unless given). */
static double prior_mean(const struct calibrate_param *c)
{
    return isfinite(c->prior_mean) ? c->prior_mean : c->start;
}

/* noise^2 sum over the parameters with a prior of ((p - p0) / sd)^2: with the misfit's sum of
 * w e^2 it is 2 noise^2 times the negative log posterior under Gaussian errors of relative sd
 * noise / sqrt(w) and Gaussian priors (the maximum a posteriori estimate; Tarantola, Inverse
 * Problem Theory, 2005, Eq. 3.46). 0 without priors: the objective is then the plain least
 * squares. */
static double prior_term(const struct calibrate_problem *pb, const double *p)
{
    double sum = 0.0, s2 = noise_of(pb) * noise_of(pb);
    for (int i = 0; i < pb->nparams; i++) {
        const struct calibrate_param *c = &pb->params[i];
        if (!(c->prior_sd > 0.0)) continue;
        double z = (p[i] - prior_mean(c)) / c->prior_sd;
        sum += s2 * z * z;
    }
    return sum;
}

struct search {
    int stop_reason; /* what the stop callback returned, 0 while it has not */
    const struct calibrate_problem *pb;
    struct gear work; /* the jobs' own gear and rig (a worker's copies in a worker) */
    struct rig rig;
    int has_rig;
    double *p, *computed;
    int evaluations;
    struct batch *batch;
    nlopt_opt opt;
    /* the least objective evaluated and where (scaled), whatever a method returns when it is
     * stopped (MLSL's stopped local search gave back its start) */
    double best_f;
    double best_x[CALIBRATE_MAX_PARAMS];
};

/* x (and *f) to the best point evaluated when it is better than what the method returned. */
static void keep_best(const struct search *s, double *x, double *f)
{
    if (!(s->best_f < *f)) return;
    memcpy(x, s->best_x, (size_t)s->pb->nparams * sizeof *x);
    *f = s->best_f;
}

/* A job: the gear at the parameters p, parameter `shift` (or none, -1) moved to `value`, run
 * at target `target`. Each job builds its gear itself, so that it may run anywhere. */
struct calibrate_arg {
    int target, shift;
    double value;
    double p[CALIBRATE_MAX_PARAMS];
};

static void calibrate_job(void *ctx, const void *arg, struct metrics *out)
{
    struct search *s = ctx;
    const struct calibrate_arg *a = arg;
    const struct calibrate_problem *pb = s->pb;
    metrics_clear(out);
    struct rig *rig = s->has_rig ? &s->rig : NULL;
    for (int i = 0; i < pb->nparams; i++)
        set_param(pb->gear, &s->work, rig, pb->params[i].path, i == a->shift ? a->value : a->p[i]);
    char err[400];
    if (gear_check(&s->work, err, sizeof err) || (rig && rig_check(rig, err, sizeof err))) return;
    struct drop_result r;
    if (a->target >= pb->ntargets) { /* a predicted condition: its figures only */
        if (run_model(pb, &s->work, rig, &pb->predict[a->target - pb->ntargets], 0, &r) == 0)
            *out = r.metrics;
        drop_result_free(&r);
        return;
    }
    const struct calibrate_target *t = &pb->targets[a->target];
    double p[CALIBRATE_MAX_PARAMS];
    for (int i = 0; i < pb->nparams; i++)
        p[i] = i == a->shift ? a->value : a->p[i];
    struct drop_condition c = actual(pb, p, t->condition);
    if (run_model(pb, &s->work, rig, &c, t->history != NULL, &r) == 0) {
        *out = r.metrics;
        if (t->history) out->v[METRIC_HISTORY_RESIDUAL] = history_residual(t, &r.history);
    }
    drop_result_free(&r);
}

/* The figures of every target with the gear at p, into computed[target][metric]. Returns 0,
 * or -1 (a gear that cannot work, a run that failed: why in err). */
static int figures(struct search *s, const double *p, double *computed, char *err, size_t errlen)
{
    const struct calibrate_problem *pb = s->pb;
    if (gear_at(pb, &s->work, s->has_rig ? &s->rig : NULL, p, err, errlen)) return -1;
    struct calibrate_arg args[CALIBRATE_MAX_TARGETS];
    struct metrics out[CALIBRATE_MAX_TARGETS];
    int nt = pb->ntargets; /* at most CALIBRATE_MAX_TARGETS: check_counts */
    for (int t = 0; t < nt; t++) {
        args[t] = (struct calibrate_arg){.target = t, .shift = -1};
        memcpy(args[t].p, p, (size_t)pb->nparams * sizeof *p);
    }
    if (batch_map(s->batch, nt, args, out)) {
        snprintf(err, errlen, "a worker process was lost");
        return -1;
    }
    for (int t = 0; t < nt; t++) {
        for (int m = 0; m < METRIC_COUNT; m++)
            computed[t * METRIC_COUNT + m] = out[t].v[m];
        if (isnan(out[t].v[METRIC_MAX_STROKE])) {
            snprintf(err, errlen, "the run at %g m/s failed", pb->targets[t].condition.sink_speed);
            return -1;
        }
    }
    return 0;
}

/* A gear that cannot work, or a run that fails, is far from any measurement: a large finite
 * value keeps the derivative-free methods' models sane. */
#define PENALTY 1e6

static double nlopt_objective(unsigned n, const double *x, double *grad, void *data)
{
    (void)grad; /* derivative-free methods only */
    struct search *s = data;
    const struct calibrate_problem *pb = s->pb;
    for (unsigned i = 0; i < n; i++) /* x in [0, 1]: each parameter scaled to its bounds */
        s->p[i] = pb->params[i].lower + x[i] * (pb->params[i].upper - pb->params[i].lower);
    char err[512];
    double f = figures(s, s->p, s->computed, err, sizeof err)
                   ? PENALTY
                   : objective_of(pb, s->computed) + prior_term(pb, s->p);
    if (!isfinite(f)) f = PENALTY;
    if (f < s->best_f) {
        s->best_f = f;
        memcpy(s->best_x, x, n * sizeof *x);
    }
    s->evaluations++;
    if (pb->on_evaluation) pb->on_evaluation(pb->user, s->evaluations, f, s->p);
    if (pb->stop && (s->stop_reason = pb->stop(pb->stop_user)) != 0)
        nlopt_force_stop(s->opt); /* Ctrl-C or the time limit: the last */
    return f;
}

static int check_nparams(int n, char *err, size_t errlen)
{
    if (n >= 1 && n <= CALIBRATE_MAX_PARAMS) return 0;
    snprintf(err, errlen, "%d parameters: expected 1 to %d", n, CALIBRATE_MAX_PARAMS);
    return -1;
}

/* The numbers of parameters and targets within what a calibration takes. */
static int check_counts(const struct calibrate_problem *p, char *err, size_t errlen)
{
    if (check_nparams(p->nparams, err, errlen)) return -1;
    if (p->ntargets < 1) {
        snprintf(err, errlen, "no target: give the measured figures to match");
        return -1;
    }
    if (p->ntargets > CALIBRATE_MAX_TARGETS) {
        snprintf(err, errlen, "%d targets: expected 1 to %d", p->ntargets, CALIBRATE_MAX_TARGETS);
        return -1;
    }
    return 0;
}

int calibrate_check(struct calibrate_problem *p, char *err, size_t errlen)
{
    int algorithm;
    if (drop_model_check_rig(p->model, p->rig, err, errlen)) return -1;
    if (calibrate_method_parse(p->method ? p->method : "bobyqa", &algorithm)) {
        snprintf(err, errlen, "method '%s': expected bobyqa, neldermead, sbplx or cobyla",
                 p->method);
        return -1;
    }
    if (check_counts(p, err, errlen)) return -1;
    int matched = 0;
    for (int t = 0; t < p->ntargets; t++) {
        const struct calibrate_target *x = &p->targets[t];
        if (x->history && x->nchannels > 0 && x->history_weight > 0.0) matched++;
        for (int m = 0; m < METRIC_COUNT; m++)
            if (p->weight[m] > 0.0 && m != METRIC_HISTORY_RESIDUAL && isfinite(x->measured[m]))
                matched++;
    }
    if (!matched) {
        snprintf(err, errlen,
                 "no weighted metric has a measured value to match, and no measured history");
        return -1;
    }
    if (p->max_evaluations < 1) {
        snprintf(err, errlen, "max_evaluations = %d: expected at least 1", p->max_evaluations);
        return -1;
    }
    int galgorithm;
    if (p->global && calibrate_global_parse(p->global, &galgorithm)) {
        snprintf(err, errlen, "global = '%s': expected mlsl, crs2 or isres", p->global);
        return -1;
    }
    if (p->global && !(p->global_evaluations >= 1 && p->global_evaluations < p->max_evaluations)) {
        snprintf(err, errlen,
                 "global_evaluations = %d: expected 1 to max_evaluations - 1 = %d (the local "
                 "phase takes the rest of the budget)",
                 p->global_evaluations, p->max_evaluations - 1);
        return -1;
    }
    if (!(p->noise >= 0.0 && p->noise < 1.0)) { /* NAN too */
        snprintf(err, errlen,
                 "noise = %g: expected the measured figures' relative standard deviation, from "
                 "0 (1 %%) to below 1",
                 p->noise);
        return -1;
    }
    return calibrate_check_params(p->gear, p->rig, p->params, p->nparams, err, errlen);
}

/* The gear and rig valid? */
static int valid(const struct gear *g, const struct rig *rig, char *err, size_t errlen)
{
    return gear_check(g, err, errlen) || (rig && rig_check(rig, err, errlen)) ? -1 : 0;
}

/* Parameter c's prior, its bounds valid: none (sd 0), or a finite sd not below 1e-6 of the
 * bound range (a tighter one holds the parameter: leave it out; its 1 / sd^2 would swamp the
 * posterior's eigenvalues and leave the other parameters "free") and a mean, when given,
 * within the bounds (outside, the prior fights the bounds and its term is read as a misfit of
 * the model family). 0, or -1 with err. */
static int check_prior(const struct calibrate_param *c, char *err, size_t errlen)
{
    if (c->prior_sd == 0.0) return 0;
    double range = c->upper - c->lower;
    if (!(isfinite(c->prior_sd) && c->prior_sd >= 1e-6 * range) || isinf(c->prior_mean)) {
        snprintf(err, errlen,
                 "parameter '%s': prior sd %g: expected a finite sd of at least 1e-6 of the bound "
                 "range (%g), or none (to hold the parameter, leave it out of the parameters)",
                 c->path, c->prior_sd, 1e-6 * range);
        return -1;
    }
    if (isfinite(c->prior_mean) && !(c->prior_mean >= c->lower && c->prior_mean <= c->upper)) {
        snprintf(err, errlen,
                 "parameter '%s': prior mean %g outside the bounds [%g, %g]: expected a mean "
                 "within them (in the parameter's SI unit)",
                 c->path, c->prior_mean, c->lower, c->upper);
        return -1;
    }
    return 0;
}

/* What the gear (rig) has at path instead, for the message of a path that is no parameter:
 * "base[k]" of a single value, or past a curve's (pin's) last point, or a curve (pin) asked
 * for whole. Writes "" when there is nothing to add. */
static void param_hint(const struct gear *g, const struct rig *rig, const char *path, char *out,
                       size_t len)
{
    char base[128], probe[160];
    double v;
    out[0] = '\0';
    const char *open = strchr(path, '[');
    size_t n = open ? (size_t)(open - path) : strlen(path);
    if (n == 0 || n >= sizeof base) return;
    memcpy(base, path, n);
    base[n] = '\0';
    int points = 0;
    for (int k = 1; k <= 1000; k++) {
        snprintf(probe, sizeof probe, "%s[%d]", base, k);
        if (get_param(g, rig, probe, &v)) break;
        points = k;
    }
    if (open && points == 0 && get_param(g, rig, base, &v) == 0)
        snprintf(out, len,
                 ": '%s' is one value in this gear, not a curve or a metering pin; free '%s' "
                 "itself, or give the gear a curve (pin) of points with gear:with "
                 "(docs/lua-api.md) and free its points",
                 base, base);
    else if (open && points > 0)
        snprintf(out, len, ": '%s' has %d points: k from 1 to %d", base, points, points);
    else if (!open && points > 0)
        snprintf(out, len,
                 ": '%s' is a curve (metering pin) of %d points in this gear; free its points as "
                 "'%s[k]', k from 1 to %d",
                 base, points, base, points);
}

int calibrate_check_params(const struct gear *g, const struct rig *rig,
                           struct calibrate_param *params, int n, char *err, size_t errlen)
{
    if (check_nparams(n, err, errlen)) return -1;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < i; j++)
            if (strcmp(params[i].path, params[j].path) == 0) {
                snprintf(err, errlen,
                         "parameter '%s' is freed twice (parameters %d and %d): free each once",
                         params[i].path, j + 1, i + 1);
                return -1;
            }
    /* tire.scale and tire.progression shape the curve as given: a point freed too is lost */
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            if (strncmp(params[i].path, "tire.curve[", 11) == 0 &&
                (strcmp(params[j].path, "tire.scale") == 0 ||
                 strcmp(params[j].path, "tire.progression") == 0)) {
                snprintf(err, errlen,
                         "parameters '%s' and '%s': the scale and progression shape the tire "
                         "curve as given, overwriting its points: free one or the other",
                         params[j].path, params[i].path);
                return -1;
            }
    struct gear work;
    struct rig wrig;
    if (gear_copy(&work, g)) {
        snprintf(err, errlen, "out of memory for the gear");
        return -1;
    }
    if (rig && rig_copy(&wrig, rig)) {
        gear_free(&work);
        snprintf(err, errlen, "out of memory for the rig");
        return -1;
    }
    struct rig *wr = rig ? &wrig : NULL;
    int rc = 0;
    for (int i = 0; i < n && !rc; i++) {
        struct calibrate_param *c = &params[i];
        double v;
        if (get_param(g, rig, c->path, &v)) {
            char hint[1024];
            param_hint(g, rig, c->path, hint, sizeof hint);
            snprintf(
                err, errlen,
                "parameter '%s': not a parameter of gear '%s'%s%s (docs/calibration.md lists "
                "them; a metering pin, an air curve or a missing chamber has none, a curve's or "
                "a pin's point is <path>[k] with k from 1, the drop test's deviations are "
                "drop.sink_speed and drop.lift_ratio, and a rig's are \"rig.<path>\" with the "
                "rig model)",
                c->path, g->name, rig ? " or of its rig" : "", hint);
            rc = -1;
            break;
        }
        if (!(isfinite(c->lower) && isfinite(c->upper) && c->lower < c->upper)) {
            snprintf(err, errlen, "parameter '%s': bounds [%g, %g]: expected lower < upper",
                     c->path, c->lower, c->upper);
            rc = -1;
            break;
        }
        if (check_prior(c, err, errlen)) {
            rc = -1;
            break;
        }
        /* no valid gear at either end: the box holds none along this parameter */
        char lo_err[400], hi_err[400];
        set_param(g, &work, wr, c->path, c->lower);
        int lo_bad = valid(&work, wr, lo_err, sizeof lo_err);
        set_param(g, &work, wr, c->path, c->upper);
        int hi_bad = valid(&work, wr, hi_err, sizeof hi_err);
        set_param(g, &work, wr, c->path, v);
        if (lo_bad && hi_bad) {
            snprintf(err, errlen,
                     "parameter '%s': bounds [%g, %g] exclude every valid gear: at the lower "
                     "bound %s; at the upper %s",
                     c->path, c->lower, c->upper, lo_err, hi_err);
            rc = -1;
        }
        c->start = v < c->lower ? c->lower : v > c->upper ? c->upper : v;
    }
    gear_free(&work);
    if (wr) rig_free(wr);
    return rc;
}

void calibrate_result_free(struct calibrate_result *r)
{
    if (!r) return;
    gear_free(&r->gear);
    if (r->has_rig) rig_free(&r->rig);
    r->has_rig = 0;
    free(r->computed);
    free(r->sensitivity);
    free(r->covariance);
    free(r->correlation);
    free(r->predicted);
    free(r->predicted_sd);
    free(r->computed_sd);
    r->computed = r->sensitivity = r->covariance = r->correlation = NULL;
    r->predicted = r->predicted_sd = r->computed_sd = NULL;
}

/* d figure / d parameter at the optimum at the nc conditions (the targets, then the predicted
 * ones), by central differences of 1e-3 of each bound range (one-sided at a bound). */
static void sensitivities(struct search *s, const double *p, int nc, double *out)
{
    const struct calibrate_problem *pb = s->pb;
    int n = pb->nparams, jobs = 2 * n * nc;
    for (size_t k = 0; k < (size_t)nc * METRIC_COUNT * (size_t)n; k++)
        out[k] = NAN;
    struct calibrate_arg *args = malloc((size_t)jobs * sizeof *args);
    double *step = malloc((size_t)n * sizeof *step);
    struct metrics *m = malloc((size_t)jobs * sizeof *m);
    if (args && step && m) {
        /* every parameter moved down and up at every condition: one batch of 2 n nc runs */
        for (int i = 0; i < n; i++) {
            const struct calibrate_param *c = &pb->params[i];
            double h = 1e-3 * (c->upper - c->lower);
            double a = fmax(c->lower, p[i] - h), b = fmin(c->upper, p[i] + h);
            step[i] = b - a;
            for (int t = 0; t < nc; t++) {
                int j = (i * nc + t) * 2;
                args[j] = (struct calibrate_arg){.target = t, .shift = i, .value = a};
                args[j + 1] = (struct calibrate_arg){.target = t, .shift = i, .value = b};
                memcpy(args[j].p, p, (size_t)n * sizeof *p);
                memcpy(args[j + 1].p, p, (size_t)n * sizeof *p);
            }
        }
        batch_map(s->batch, jobs, args, m);
        for (int i = 0; i < n; i++)
            for (int t = 0; t < nc; t++)
                for (int k = 0; k < METRIC_COUNT; k++)
                    if (step[i] > 0.0)
                        out[((size_t)t * METRIC_COUNT + (size_t)k) * (size_t)n + (size_t)i] =
                            (m[(i * nc + t) * 2 + 1].v[k] - m[(i * nc + t) * 2].v[k]) / step[i];
    }
    free(args);
    free(step);
    free(m);
}

/* The eigenvalues (w) and eigenvectors (the columns of v) of the symmetric n x n matrix a,
 * by cyclic Jacobi rotations (Golub and Van Loan, Matrix Computations, 4th ed., Sec. 8.5);
 * a is destroyed. */
static void eigen_symmetric(int n, double *a, double *w, double *v)
{
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            v[i * n + j] = i == j;
    for (int sweep = 0; sweep < 100; sweep++) {
        double off = 0.0, diag = 0.0;
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++)
                *(i == j ? &diag : &off) += a[i * n + j] * a[i * n + j];
        if (off <= 1e-30 * diag || off == 0.0) break;
        for (int p = 0; p < n; p++)
            for (int q = p + 1; q < n; q++) {
                double apq = a[p * n + q];
                if (apq == 0.0) continue;
                double theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), sn = t * c;
                for (int k = 0; k < n; k++) { /* a <- a J */
                    double akp = a[k * n + p], akq = a[k * n + q];
                    a[k * n + p] = c * akp - sn * akq;
                    a[k * n + q] = sn * akp + c * akq;
                }
                for (int k = 0; k < n; k++) { /* a <- J^T a */
                    double apk = a[p * n + k], aqk = a[q * n + k];
                    a[p * n + k] = c * apk - sn * aqk;
                    a[q * n + k] = sn * apk + c * aqk;
                }
                for (int k = 0; k < n; k++) {
                    double vkp = v[k * n + p], vkq = v[k * n + q];
                    v[k * n + p] = c * vkp - sn * vkq;
                    v[k * n + q] = sn * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < n; i++)
        w[i] = a[i * n + i];
}

/* A direction of J^T W J (scaled) is near its null space below this share of its largest
 * eigenvalue; a posterior eigenvalue below POSTERIOR_FREE of the largest leaves its direction
 * free (infinite variance). */
#define NEAR_NULL      1e-6
#define POSTERIOR_FREE 1e-12

/* The posterior covariance at the optimum (the Laplace approximation of the MAP estimate):
 * C = (J^T W J / noise^2 + P)^-1 with J the relative residuals' Jacobian, d e_k / d p_i =
 * (d figure_k / d p_i) / measured_k, W the weights, P = diag(1 / prior_sd^2); worked on the
 * parameters scaled by their bound ranges. Also the correlations, the condition number of the
 * scaled J^T W J, the unidentified parameters (posterior sd at least 0.9 of the prior's, or
 * without a prior at least the bound range, an infinite sd, no figure moving it, or a
 * component of at least 0.5 on a direction near the null space of J^T W J's correlation
 * form, which no parameter's bounds change) and the misfit; the scaled posterior precision's
 * eigenvalues and eigenvectors (columns) into pw and pv, for the bands. Returns 0, or -1 out of
 * memory. */
static int posterior(const struct calibrate_problem *pb, struct calibrate_result *r, double *pw,
                     double *pv)
{
    int n = pb->nparams, nt = pb->ntargets;
    double s2 = noise_of(pb) * noise_of(pb);
    double *a = calloc((size_t)n * (size_t)n, sizeof *a), *h = calloc((size_t)n * n, sizeof *h);
    double *v = malloc((size_t)n * n * sizeof *v), *w = malloc((size_t)n * sizeof *w);
    double *range = malloc((size_t)n * sizeof *range);
    r->covariance = malloc((size_t)n * n * sizeof *r->covariance);
    r->correlation = malloc((size_t)n * n * sizeof *r->correlation);
    int rc = -1;
    if (!a || !h || !v || !w || !range || !r->covariance || !r->correlation) goto out;
    for (int i = 0; i < n; i++)
        range[i] = pb->params[i].upper - pb->params[i].lower;
    double sum_we2 = 0.0;
    for (int t = 0; t < nt; t++)
        for (int m = 0; m < METRIC_COUNT; m++) {
            double wt = pb->weight[m], meas = pb->targets[t].measured[m];
            if (!(wt > 0.0) || !isfinite(meas) || meas == 0.0 || m == METRIC_HISTORY_RESIDUAL)
                continue;
            const double *g = r->sensitivity + ((size_t)t * METRIC_COUNT + (size_t)m) * n;
            double e = (r->computed[t * METRIC_COUNT + m] - meas) / meas;
            sum_we2 += wt * e * e;
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++) {
                    double gi = g[i] * range[i] / meas, gj = g[j] * range[j] / meas;
                    if (isfinite(gi) && isfinite(gj)) a[i * n + j] += wt * gi * gj;
                }
        }
    /* the reduced chi-square of the figures and the priors at the optimum: chi^2 over the
     * degrees of freedom, rows (figures and priors) less parameters */
    int rows = 0;
    for (int t = 0; t < nt; t++)
        for (int m = 0; m < METRIC_COUNT; m++)
            rows += pb->weight[m] > 0.0 && isfinite(pb->targets[t].measured[m]) &&
                    pb->targets[t].measured[m] != 0.0 && m != METRIC_HISTORY_RESIDUAL;
    int figure_rows = rows;
    for (int i = 0; i < n; i++)
        rows += pb->params[i].prior_sd > 0.0;
    double fin[CALIBRATE_MAX_PARAMS] = {0};
    for (int i = 0; i < n; i++)
        fin[i] = pb->params[i].final;
    double chi2 = sum_we2 / s2 + prior_term(pb, fin) / s2;
    r->dof = rows - n;
    r->misfit = r->dof > 0 ? chi2 / r->dof : NAN;
    for (int i = 0; i < n * n; i++)
        h[i] = a[i] / s2;
    for (int i = 0; i < n; i++)
        if (pb->params[i].prior_sd > 0.0)
            h[i * n + i] += range[i] * range[i] / (pb->params[i].prior_sd * pb->params[i].prior_sd);
    /* the data's part in its correlation form, a_ij / sqrt(a_ii a_jj): what the figures say of
     * each parameter whatever its unit or anyone's bounds (Brun, Reichert and Kuensch, Water
     * Resour. Res. 37(4), 2001, Eq. 7: the columns of the Jacobian scaled to unit length) */
    double *nrm = malloc((size_t)n * n * sizeof *nrm);
    if (!nrm) goto out;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double d = sqrt(a[i * n + i] * a[j * n + j]);
            nrm[i * n + j] = d > 0.0 ? a[i * n + j] / d : (double)(i == j && a[i * n + i] > 0.0);
        }
    for (int i = 0; i < n; i++)
        pb->params[i].unidentified = !(a[i * n + i] > 0.0); /* no figure moves it */
    eigen_symmetric(n, nrm, w, v);
    double nmax = 0.0;
    for (int k = 0; k < n; k++)
        nmax = fmax(nmax, w[k]);
    for (int k = 0; k < n; k++)
        if (!(w[k] > NEAR_NULL * nmax))
            for (int i = 0; i < n; i++)
                if (fabs(v[i * n + k]) >= 0.5) pb->params[i].unidentified = 1;
    free(nrm);
    /* its condition number, of the matrix scaled by the bound ranges */
    eigen_symmetric(n, a, w, v);
    double wmax = 0.0, wmin = INFINITY;
    for (int k = 0; k < n; k++) {
        wmax = fmax(wmax, w[k]);
        wmin = fmin(wmin, w[k]);
    }
    /* singular (INFINITY) with fewer figures than parameters, and below POSTERIOR_FREE: an
     * eigenvalue at the rounding's level (one figure and two parameters gave 2.3e16) */
    r->condition_number =
        figure_rows >= n && wmax > 0.0 && wmin > POSTERIOR_FREE * wmax ? wmax / wmin : INFINITY;
    /* the posterior's: C~ = V diag(1 / mu) V^T; a free direction spreads INFINITY */
    eigen_symmetric(n, h, w, v);
    memcpy(pw, w, (size_t)n * sizeof *w);
    memcpy(pv, v, (size_t)n * n * sizeof *v);
    wmax = 0.0;
    for (int k = 0; k < n; k++)
        wmax = fmax(wmax, w[k]);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double c = 0.0;
            for (int k = 0; k < n; k++) {
                double vv = v[i * n + k] * v[j * n + k];
                if (w[k] > POSTERIOR_FREE * wmax)
                    c += vv / w[k];
                else if (fabs(vv) > 1e-12)
                    c = INFINITY;
            }
            r->covariance[i * n + j] = c * range[i] * range[j];
        }
    r->unidentified = 0;
    for (int i = 0; i < n; i++) {
        struct calibrate_param *c = &pb->params[i];
        c->sd = sqrt(r->covariance[i * n + i]);
        if (!isfinite(c->sd) || (c->prior_sd > 0.0 && c->sd >= 0.9 * c->prior_sd) ||
            (!(c->prior_sd > 0.0) && c->sd >= range[i]))
            c->unidentified = 1;
        r->unidentified += c->unidentified;
    }
    r->untrusted = r->unidentified > 0 || !(r->misfit <= CALIBRATE_MISFIT_UNTRUSTED);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double d = pb->params[i].sd * pb->params[j].sd;
            /* within [-1, 1]: C's rounding near a free direction stepped out (the store's
             * CHECK refuses beyond 1.000001) */
            r->correlation[i * n + j] =
                isfinite(d) && d > 0.0 ? fmax(-1.0, fmin(1.0, r->covariance[i * n + j] / d)) : NAN;
        }
    rc = 0;
out:
    free(a);
    free(h);
    free(v);
    free(w);
    free(range);
    return rc;
}

/* The standard deviation of each figure from the covariance, linearised: sqrt(g^T C g) with g
 * its sensitivities (nc conditions' worth of [metric][param] rows), worked from the scaled
 * posterior precision's eigenvalues w and eigenvectors v (columns) as the sum over its
 * directions of (g~ . v_k)^2 / w_k, g~ the sensitivities scaled by the bound ranges: INFINITY
 * only when a free direction (w_k below POSTERIOR_FREE of the largest) reaches the figure, by
 * more than 1e-6 of |g~| (the figures' own rounding); NAN where a sensitivity is. (Summed over
 * C's entries, a free direction's INFINITY made every figure that moves at all unbounded, or
 * NaN from inf - inf, even one the data hold, such as the figure fitted by two parameters.) */
static void bands(const struct calibrate_problem *pb, int nc, const double *sens, const double *w,
                  const double *v, double *sd)
{
    int n = pb->nparams;
    double wmax = 0.0;
    for (int k = 0; k < n; k++)
        wmax = fmax(wmax, w[k]);
    for (int t = 0; t < nc; t++)
        for (int m = 0; m < METRIC_COUNT; m++) {
            const double *g = sens + ((size_t)t * METRIC_COUNT + (size_t)m) * n;
            double gs[CALIBRATE_MAX_PARAMS], norm = 0.0, var = 0.0;
            for (int i = 0; i < n; i++) {
                gs[i] = g[i] * (pb->params[i].upper - pb->params[i].lower);
                norm += gs[i] * gs[i];
            }
            if (!isfinite(norm)) {
                sd[t * METRIC_COUNT + m] = NAN;
                continue;
            }
            for (int k = 0; k < n; k++) {
                double proj = 0.0;
                for (int i = 0; i < n; i++)
                    proj += gs[i] * v[i * n + k];
                if (w[k] > POSTERIOR_FREE * wmax)
                    var += proj * proj / w[k];
                else if (fabs(proj) > 1e-6 * sqrt(norm))
                    var = INFINITY;
            }
            sd[t * METRIC_COUNT + m] = sqrt(var);
        }
}

/* The global phase on the scaled box [lb, ub] from x (its best point back into x), within
 * its budget: 0, or -1 with msg when NLopt cannot set it up. MLSL's local searches use the
 * local method; NLopt's random numbers are seeded, so that a search is the same each time
 * (--resume relies on it). */
static int global_phase(struct search *s, int galgorithm, int algorithm, double *x,
                        const double *lb, const double *ub, char *msg, size_t msglen)
{
    const struct calibrate_problem *pb = s->pb;
    unsigned n = (unsigned)pb->nparams;
    nlopt_srand(18);
    nlopt_opt g = nlopt_create((nlopt_algorithm)galgorithm, n);
    nlopt_opt local = g ? nlopt_create((nlopt_algorithm)algorithm, n) : NULL;
    s->opt = g;
    int bad = !g || !local || nlopt_set_min_objective(g, nlopt_objective, s) < 0 ||
              nlopt_set_lower_bounds(g, lb) < 0 || nlopt_set_upper_bounds(g, ub) < 0 ||
              nlopt_set_maxeval(g, pb->global_evaluations) < 0 ||
              nlopt_set_xtol_rel(local, pb->xtol > 0.0 ? pb->xtol : 1e-4) < 0 ||
              nlopt_set_initial_step1(local, 0.1) < 0 ||
              (galgorithm == NLOPT_G_MLSL_LDS && nlopt_set_local_optimizer(g, local) < 0);
    double best = INFINITY;
    nlopt_result res = bad ? NLOPT_FAILURE : nlopt_optimize(g, x, &best);
    keep_best(s, x, &best);
    if (local) nlopt_destroy(local);
    if (g) nlopt_destroy(g);
    s->opt = NULL;
    if (bad || (res < 0 && res != NLOPT_FORCED_STOP)) {
        snprintf(msg, msglen, "NLopt %s (%s, %d evaluations): %d",
                 bad ? "could not set up the global phase" : "failed in the global phase",
                 nlopt_algorithm_name((nlopt_algorithm)galgorithm), s->evaluations, (int)res);
        return -1;
    }
    return 0;
}

/* At the optimum (s->p, figures in r->computed): the sensitivities at the targets and the
 * predicted conditions, the figures there, the posterior covariance and the bands. Returns 0,
 * or -1 out of memory. */
static int uncertainty(struct search *s, struct calibrate_result *r)
{
    const struct calibrate_problem *pb = s->pb;
    /* a stopped search (an interrupt, the time limit) is searched again: no bands then for
     * its predictions, whose runs would outlast the limit */
    int n = pb->nparams, nt = pb->ntargets,
        np = pb->npredict > 0 && !s->stop_reason ? pb->npredict : 0;
    size_t row = (size_t)METRIC_COUNT * (size_t)n;
    double *sens = malloc((size_t)(nt + np) * row * sizeof *sens);
    struct calibrate_arg *args = malloc((size_t)(np ? np : 1) * sizeof *args);
    struct metrics *m = malloc((size_t)(np ? np : 1) * sizeof *m);
    r->predicted = malloc((size_t)(np ? np : 1) * METRIC_COUNT * sizeof *r->predicted);
    r->predicted_sd = malloc((size_t)(np ? np : 1) * METRIC_COUNT * sizeof *r->predicted_sd);
    r->computed_sd = malloc((size_t)nt * METRIC_COUNT * sizeof *r->computed_sd);
    int rc = -1;
    if (!sens || !args || !m || !r->predicted || !r->predicted_sd || !r->computed_sd) goto out;
    sensitivities(s, s->p, nt + np, sens);
    memcpy(r->sensitivity, sens, (size_t)nt * row * sizeof *sens);
    for (int j = 0; j < np; j++) {
        args[j] = (struct calibrate_arg){.target = nt + j, .shift = -1};
        memcpy(args[j].p, s->p, (size_t)n * sizeof *s->p);
    }
    if (np) batch_map(s->batch, np, args, m);
    for (int j = 0; j < np; j++)
        for (int k = 0; k < METRIC_COUNT; k++)
            r->predicted[j * METRIC_COUNT + k] = m[j].v[k];
    double pw[CALIBRATE_MAX_PARAMS], pv[CALIBRATE_MAX_PARAMS * CALIBRATE_MAX_PARAMS];
    if (posterior(pb, r, pw, pv)) goto out;
    bands(pb, nt, sens, pw, pv, r->computed_sd);
    if (np) bands(pb, np, sens + (size_t)nt * row, pw, pv, r->predicted_sd);
    rc = 0;
out:
    free(sens);
    free(args);
    free(m);
    return rc;
}

int calibrate_run(const struct calibrate_problem *pb, struct calibrate_result *r)
{
    memset(r, 0, sizeof *r);
    r->status = CALIBRATE_FAILED;
    if (check_counts(pb, r->message, sizeof r->message)) return -1;
    int n = pb->nparams, nt = pb->ntargets, algorithm = NLOPT_LN_BOBYQA;
    calibrate_method_parse(pb->method ? pb->method : "bobyqa", &algorithm);
    /* BOBYQA's quadratic model needs two dimensions at least */
    if (n == 1 && algorithm == NLOPT_LN_BOBYQA) algorithm = NLOPT_LN_NELDERMEAD;
    struct search s = {.pb = pb, .best_f = INFINITY};
    double *x = malloc((size_t)n * sizeof *x), *lb = calloc((size_t)n, sizeof *lb);
    double *ub = malloc((size_t)n * sizeof *ub);
    s.p = malloc((size_t)n * sizeof *s.p);
    s.computed = malloc((size_t)nt * METRIC_COUNT * sizeof *s.computed);
    r->computed = malloc((size_t)nt * METRIC_COUNT * sizeof *r->computed);
    r->sensitivity = malloc((size_t)nt * METRIC_COUNT * (size_t)n * sizeof *r->sensitivity);
    nlopt_opt opt = NULL;
    int rc = -1;
    if (!x || !lb || !ub || !s.p || !s.computed || !r->computed || !r->sensitivity ||
        gear_copy(&s.work, pb->gear) || (pb->rig && rig_copy(&s.rig, pb->rig))) {
        snprintf(r->message, sizeof r->message, "out of memory for the calibration");
        goto out;
    }
    s.has_rig = pb->rig != NULL;
    for (int i = 0; i < n; i++) {
        const struct calibrate_param *c = &pb->params[i];
        x[i] = (c->start - c->lower) / (c->upper - c->lower);
        ub[i] = 1.0;
        s.p[i] = c->start;
    }
    char err[512];
    s.batch = batch_open(pb->runner, calibrate_job, &s, sizeof(struct calibrate_arg));
    if (!s.batch) {
        snprintf(r->message, sizeof r->message, "out of memory for the calibration's runs");
        goto out;
    }
    if (figures(&s, s.p, s.computed, err, sizeof err)) {
        snprintf(r->message, sizeof r->message, "the starting gear: %.400s", err);
        goto out;
    }
    r->start_objective = objective_of(pb, s.computed) + prior_term(pb, s.p);
    int galgorithm;
    if (pb->global && calibrate_global_parse(pb->global, &galgorithm) == 0) {
        if (global_phase(&s, galgorithm, algorithm, x, lb, ub, r->message, sizeof r->message))
            goto out;
    }
    int local_budget = pb->max_evaluations - s.evaluations;
    if (local_budget < 1) local_budget = 1;
    opt = nlopt_create((nlopt_algorithm)algorithm, (unsigned)n);
    s.opt = opt;
    if (!opt || nlopt_set_min_objective(opt, nlopt_objective, &s) < 0 ||
        nlopt_set_lower_bounds(opt, lb) < 0 || nlopt_set_upper_bounds(opt, ub) < 0 ||
        nlopt_set_xtol_rel(opt, pb->xtol > 0.0 ? pb->xtol : 1e-4) < 0 ||
        nlopt_set_maxeval(opt, local_budget) < 0 || nlopt_set_initial_step1(opt, 0.1) < 0) {
        snprintf(r->message, sizeof r->message, "NLopt could not set up the %s method",
                 nlopt_algorithm_name((nlopt_algorithm)algorithm));
        goto out;
    }
    double best = INFINITY;
    nlopt_result res = s.stop_reason ? NLOPT_FORCED_STOP : nlopt_optimize(opt, x, &best);
    keep_best(&s, x, &best);
    r->evaluations = s.evaluations;
    if (res < 0 && res != NLOPT_FORCED_STOP) {
        snprintf(r->message, sizeof r->message, "NLopt failed (%d) after %d evaluations", (int)res,
                 s.evaluations);
        goto out;
    }
    for (int i = 0; i < n; i++) {
        s.p[i] = pb->params[i].lower + x[i] * (pb->params[i].upper - pb->params[i].lower);
        pb->params[i].final = s.p[i];
    }
    if (figures(&s, s.p, r->computed, err, sizeof err)) {
        snprintf(r->message, sizeof r->message, "the calibrated gear: %.400s", err);
        goto out;
    }
    r->final_objective = objective_of(pb, r->computed) + prior_term(pb, s.p);
    if (uncertainty(&s, r)) {
        snprintf(r->message, sizeof r->message, "out of memory for the calibration's covariance");
        goto out;
    }
    gear_at(pb, &s.work, s.has_rig ? &s.rig : NULL, s.p, err, sizeof err);
    r->gear = s.work;
    memset(&s.work, 0, sizeof s.work); /* r owns it now, and the rig */
    r->rig = s.rig;
    r->has_rig = s.has_rig;
    s.has_rig = 0;
    if (res == NLOPT_FORCED_STOP) {
        r->status = CALIBRATE_STOPPED;
        snprintf(r->message, sizeof r->message,
                 "%s after %d evaluations, objective %.4g (from %.4g), not converged",
                 s.stop_reason == CALIBRATE_STOP_TIME ? "stopped at the time limit" : "interrupted",
                 s.evaluations, r->final_objective, r->start_objective);
    } else if (res == NLOPT_MAXEVAL_REACHED) {
        r->status = CALIBRATE_BUDGET;
        snprintf(r->message, sizeof r->message,
                 "stopped at its budget of %d evaluations, objective %.4g (from %.4g), not "
                 "converged",
                 pb->max_evaluations, r->final_objective, r->start_objective);
    } else {
        r->status = CALIBRATE_CONVERGED;
        snprintf(r->message, sizeof r->message,
                 "converged in %d evaluations, objective %.4g (from %.4g)", s.evaluations,
                 r->final_objective, r->start_objective);
    }
    rc = 0;
out:
    if (opt) nlopt_destroy(opt);
    batch_close(s.batch);
    gear_free(&s.work);
    if (s.has_rig) rig_free(&s.rig);
    free(x);
    free(lb);
    free(ub);
    free(s.p);
    free(s.computed);
    return rc;
}
