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

int calibrate_method_parse(const char *name, int *out)
{
    for (size_t i = 0; i < sizeof methods / sizeof methods[0]; i++) {
        if (strcmp(name, methods[i].name) == 0) {
            *out = (int)methods[i].algorithm;
            return 0;
        }
    }
    return -1;
}

/* A working copy of the gear with the parameters at p (SI). Returns 0, or -1 when the gear
 * cannot work there (message in err). */
/* Sets parameter path (a gear's, or with "rig." a rig's) of the working gear and rig. */
static int set_param(const struct gear *base, struct gear *g, struct rig *rig, const char *path,
                     double v)
{
    if (strncmp(path, "rig.", 4) == 0) return rig ? rig_set_parameter(rig, path + 4, v) : -1;
    return gear_set_parameter(g, base, path, v);
}

static int get_param(const struct gear *g, const struct rig *rig, const char *path, double *v)
{
    if (strncmp(path, "rig.", 4) == 0) return rig ? rig_get_parameter(rig, path + 4, v) : -1;
    return gear_get_parameter(g, path, v);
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
};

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
    const struct calibrate_target *t = &pb->targets[a->target];
    if (run_model(pb, &s->work, rig, &t->condition, t->history != NULL, &r) == 0) {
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
    double f =
        figures(s, s->p, s->computed, err, sizeof err) ? PENALTY : objective_of(pb, s->computed);
    if (!isfinite(f)) f = PENALTY;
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
    return calibrate_check_params(p->gear, p->rig, p->params, p->nparams, err, errlen);
}

/* The gear and rig valid? */
static int valid(const struct gear *g, const struct rig *rig, char *err, size_t errlen)
{
    return gear_check(g, err, errlen) || (rig && rig_check(rig, err, errlen)) ? -1 : 0;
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
            snprintf(err, errlen,
                     "parameter '%s': not a parameter of gear '%s'%s (docs/calibration.md lists "
                     "them; a metering pin, an air curve or a missing chamber has none, and a "
                     "rig's are \"rig.<path>\" with the rig model)",
                     c->path, g->name, rig ? " or of its rig" : "");
            rc = -1;
            break;
        }
        if (!(isfinite(c->lower) && isfinite(c->upper) && c->lower < c->upper)) {
            snprintf(err, errlen, "parameter '%s': bounds [%g, %g]: expected lower < upper",
                     c->path, c->lower, c->upper);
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
    r->computed = r->sensitivity = NULL;
}

/* d figure / d parameter at the optimum, by central differences of 1e-3 of each bound range
 * (one-sided at a bound). */
static void sensitivities(struct search *s, const double *p, double *out)
{
    const struct calibrate_problem *pb = s->pb;
    int n = pb->nparams, nt = pb->ntargets, jobs = 2 * n * nt;
    for (size_t k = 0; k < (size_t)nt * METRIC_COUNT * (size_t)n; k++)
        out[k] = NAN;
    struct calibrate_arg *args = malloc((size_t)jobs * sizeof *args);
    double *step = malloc((size_t)n * sizeof *step);
    struct metrics *m = malloc((size_t)jobs * sizeof *m);
    if (args && step && m) {
        /* every parameter moved down and up at every target: one batch of 2 n nt runs */
        for (int i = 0; i < n; i++) {
            const struct calibrate_param *c = &pb->params[i];
            double h = 1e-3 * (c->upper - c->lower);
            double a = fmax(c->lower, p[i] - h), b = fmin(c->upper, p[i] + h);
            step[i] = b - a;
            for (int t = 0; t < nt; t++) {
                int j = (i * nt + t) * 2;
                args[j] = (struct calibrate_arg){.target = t, .shift = i, .value = a};
                args[j + 1] = (struct calibrate_arg){.target = t, .shift = i, .value = b};
                memcpy(args[j].p, p, (size_t)n * sizeof *p);
                memcpy(args[j + 1].p, p, (size_t)n * sizeof *p);
            }
        }
        batch_map(s->batch, jobs, args, m);
        for (int i = 0; i < n; i++)
            for (int t = 0; t < nt; t++)
                for (int k = 0; k < METRIC_COUNT; k++)
                    if (step[i] > 0.0)
                        out[((size_t)t * METRIC_COUNT + (size_t)k) * (size_t)n + (size_t)i] =
                            (m[(i * nt + t) * 2 + 1].v[k] - m[(i * nt + t) * 2].v[k]) / step[i];
    }
    free(args);
    free(step);
    free(m);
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
    struct search s = {.pb = pb};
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
    r->start_objective = objective_of(pb, s.computed);
    opt = nlopt_create((nlopt_algorithm)algorithm, (unsigned)n);
    s.opt = opt;
    if (!opt || nlopt_set_min_objective(opt, nlopt_objective, &s) < 0 ||
        nlopt_set_lower_bounds(opt, lb) < 0 || nlopt_set_upper_bounds(opt, ub) < 0 ||
        nlopt_set_xtol_rel(opt, pb->xtol > 0.0 ? pb->xtol : 1e-4) < 0 ||
        nlopt_set_maxeval(opt, pb->max_evaluations) < 0 || nlopt_set_initial_step1(opt, 0.1) < 0) {
        snprintf(r->message, sizeof r->message, "NLopt could not set up the %s method",
                 nlopt_algorithm_name((nlopt_algorithm)algorithm));
        goto out;
    }
    double best;
    nlopt_result res = nlopt_optimize(opt, x, &best);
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
    r->final_objective = objective_of(pb, r->computed);
    sensitivities(&s, s.p, r->sensitivity);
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
