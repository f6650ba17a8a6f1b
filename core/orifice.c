#include "orifice.h"

#include "calibrate.h"

#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct design {
    int stop_reason; /* what the stop callback returned, 0 while it has not */
    const struct orifice_problem *pb;
    struct gear work;
    int n; /* variables */
    double last_x[ORIFICE_MAX_PIN + 1];
    int have_last;
    double objective; /* what NLopt minimises: -mean efficiency, or the largest load factor */
    double c[3];      /* constraint values, <= 0 within: stroke, load factor, rebound */
    int ok;           /* the runs worked */
    int evaluations;
    double best_x[ORIFICE_MAX_PIN + 1], best;
    int have_best;
    struct batch *batch;
    nlopt_opt opt;
};

/* A job: the design x, run at condition `condition`. */
struct orifice_arg {
    int condition;
    double x[ORIFICE_MAX_PIN + 1];
};

static int nvars(const struct orifice_problem *p)
{
    return (p->pin_points ? p->pin_points : 1) + (p->rebound ? 1 : 0);
}

/* The gear for variables x in [0, 1]: the main area, or the pin's first area and, point by
 * point, the share of the way down to the lower bound it keeps (so it never increases), then
 * the rebound orifice. Returns 0, or -1 when memory is short. */
static int apply(const struct orifice_problem *p, struct gear *g, const double *x)
{
    struct strut_oil *o = &g->strut.oil;
    double lo = p->area_lower, hi = p->area_upper;
    int k = 0;
    if (p->pin_points == 0) {
        table_free(&o->main.pin);
        o->main.orifice_area = lo + x[k++] * (hi - lo);
    } else {
        double s[ORIFICE_MAX_PIN], a[ORIFICE_MAX_PIN], prev = hi;
        for (int i = 0; i < p->pin_points; i++) {
            s[i] = g->strut.stroke * i / (p->pin_points - 1);
            a[i] = i == 0 ? lo + x[k] * (hi - lo) : lo + (prev - lo) * x[k];
            prev = a[i];
            k++;
        }
        char err[128];
        table_free(&o->main.pin);
        if (table_init(&o->main.pin, (size_t)p->pin_points, s, a, TABLE_CLAMP, err, sizeof err))
            return -1;
    }
    if (p->rebound)
        o->rebound_orifice_area = p->rebound_lower + x[k] * (p->rebound_upper - p->rebound_lower);
    return 0;
}

static int apply(const struct orifice_problem *p, struct gear *g, const double *x);

/* One condition's run with design x, the gear built here (a worker builds its own). */
static void condition_job(void *ctx, const void *arg, struct metrics *out)
{
    struct design *d = ctx;
    const struct orifice_arg *a = arg;
    const struct orifice_problem *p = d->pb;
    metrics_clear(out);
    char err[400];
    if (apply(p, &d->work, a->x) || gear_check(&d->work, err, sizeof err)) return;
    struct drop_options o = p->options;
    o.keep_history = 0;
    struct drop_result r;
    int rc = drop_run(&d->work, p->rig, p->model, &p->conditions[a->condition], &o, &r);
    if (rc == 0) *out = r.metrics;
    drop_result_free(&r);
}

/* Runs every condition with the design x and fills the objective and constraints. */
static void evaluate(struct design *d, const double *x)
{
    const struct orifice_problem *p = d->pb;
    if (d->have_last && memcmp(x, d->last_x, (size_t)d->n * sizeof *x) == 0) return;
    memcpy(d->last_x, x, (size_t)d->n * sizeof *x);
    d->have_last = 1;
    d->evaluations++;
    d->ok = 0;
    d->objective = 1e6;
    d->c[0] = d->c[1] = d->c[2] = 1e6;
    char err[400];
    if (apply(p, &d->work, x) || gear_check(&d->work, err, sizeof err)) return;
    double eff = 0.0, lf = 0.0, reb = 0.0, stroke_top = -1.0, v_top = -1.0;
    struct metrics out[ORIFICE_MAX_CONDITIONS];
    struct orifice_arg args[ORIFICE_MAX_CONDITIONS];
    for (int i = 0; i < p->nconditions; i++) {
        args[i].condition = i;
        memcpy(args[i].x, x, (size_t)d->n * sizeof *x);
    }
    if (batch_map(d->batch, p->nconditions, args, out)) return;
    for (int i = 0; i < p->nconditions; i++) {
        const double *m = out[i].v;
        if (isnan(m[METRIC_MAX_STROKE])) return; /* the run failed */
        eff += m[METRIC_STRUT_EFFICIENCY] / p->nconditions;
        lf = fmax(lf, m[METRIC_LOAD_FACTOR]);
        if (isfinite(m[METRIC_REBOUND])) reb = fmax(reb, m[METRIC_REBOUND]);
        if (p->conditions[i].sink_speed > v_top) { /* the highest sink speed's stroke */
            v_top = p->conditions[i].sink_speed;
            stroke_top = m[METRIC_MAX_STROKE];
        }
    }
    d->ok = isfinite(eff) && isfinite(lf);
    if (!d->ok) return;
    d->objective = p->goal == ORIFICE_EFFICIENCY ? -eff : lf;
    d->c[0] = stroke_top - p->max_stroke;
    d->c[1] = p->max_load_factor > 0.0 ? lf - p->max_load_factor : -1.0;
    d->c[2] = p->max_rebound > 0.0 ? reb - p->max_rebound : -1.0;
    int feasible = d->c[0] <= 0.0 && d->c[1] <= 0.0 && d->c[2] <= 0.0;
    if (feasible && (!d->have_best || d->objective < d->best)) {
        d->have_best = 1;
        d->best = d->objective;
        memcpy(d->best_x, x, (size_t)d->n * sizeof *x);
    }
}

static double objective(unsigned n, const double *x, double *grad, void *data)
{
    (void)n;
    (void)grad; /* COBYLA: derivative-free */
    struct design *d = data;
    evaluate(d, x);
    if (d->pb->on_evaluation)
        d->pb->on_evaluation(d->pb->user, d->evaluations, d->have_best ? d->best : NAN);
    if (d->pb->stop && (d->stop_reason = d->pb->stop(d->pb->stop_user)) != 0)
        nlopt_force_stop(d->opt); /* Ctrl-C or the time limit */
    return d->objective;
}

/* The three inequality constraints, c(x) <= 0, scaled to be of order 1. */
static double constraint_stroke(unsigned n, const double *x, double *grad, void *data)
{
    (void)n;
    (void)grad;
    struct design *d = data;
    evaluate(d, x);
    return d->c[0] / d->pb->max_stroke;
}

static double constraint_load(unsigned n, const double *x, double *grad, void *data)
{
    (void)n;
    (void)grad;
    struct design *d = data;
    evaluate(d, x);
    return d->pb->max_load_factor > 0.0 ? d->c[1] / d->pb->max_load_factor : -1.0;
}

static double constraint_rebound(unsigned n, const double *x, double *grad, void *data)
{
    (void)n;
    (void)grad;
    struct design *d = data;
    evaluate(d, x);
    return d->pb->max_rebound > 0.0 ? d->c[2] / d->pb->max_rebound : -1.0;
}

int orifice_check(const struct orifice_problem *p, char *err, size_t errlen)
{
    const struct strut_oil *o = &p->gear->strut.oil;
    if (drop_model_check_rig(p->model, p->rig, err, errlen)) return -1;
    if (!o->present) {
        snprintf(err, errlen, "gear '%s' has no oil: no orifice to design", p->gear->name);
        return -1;
    }
    if (!(p->area_lower > 0.0 && p->area_lower < p->area_upper &&
          p->area_upper <= o->main_piston_area)) {
        snprintf(err, errlen,
                 "main orifice bounds [%g, %g] m2: expected 0 < lower < upper <= the oil area "
                 "A_h = %g m2",
                 p->area_lower, p->area_upper, o->main_piston_area);
        return -1;
    }
    if (p->pin_points != 0 && (p->pin_points < 2 || p->pin_points > ORIFICE_MAX_PIN)) {
        snprintf(err, errlen, "pin_points = %d: expected 0 (a constant orifice) or 2 to %d",
                 p->pin_points, ORIFICE_MAX_PIN);
        return -1;
    }
    if (p->rebound && !o->has_rebound) {
        snprintf(err, errlen, "gear '%s' has no rebound chamber: no rebound orifice to design",
                 p->gear->name);
        return -1;
    }
    if (p->rebound && !(p->rebound_lower > 0.0 && p->rebound_lower < p->rebound_upper &&
                        p->rebound_upper <= o->rebound_piston_area)) {
        snprintf(err, errlen,
                 "rebound orifice bounds [%g, %g] m2: expected 0 < lower < upper <= A_hs = %g m2",
                 p->rebound_lower, p->rebound_upper, o->rebound_piston_area);
        return -1;
    }
    if (p->nconditions < 1 || p->nconditions > ORIFICE_MAX_CONDITIONS) {
        snprintf(err, errlen, "%d conditions: expected 1 to %d", p->nconditions,
                 ORIFICE_MAX_CONDITIONS);
        return -1;
    }
    if (!(p->max_stroke > 0.0)) {
        snprintf(err, errlen, "max_stroke = %g m: expected a stroke limit above 0 m",
                 p->max_stroke);
        return -1;
    }
    if (p->max_evaluations < 1) {
        snprintf(err, errlen, "max_evaluations = %d: expected at least 1", p->max_evaluations);
        return -1;
    }
    return 0;
}

void orifice_result_free(struct orifice_result *r)
{
    if (r) gear_free(&r->gear);
}

/* The starting gear's design as variables: its constant orifice, or its pin at the points. */
static void start_point(const struct orifice_problem *p, double *x)
{
    const struct strut_oil *o = &p->gear->strut.oil;
    double lo = p->area_lower, hi = p->area_upper, prev = hi;
    int k = 0;
    int points = p->pin_points ? p->pin_points : 1;
    for (int i = 0; i < points; i++) {
        double s = p->pin_points ? p->gear->strut.stroke * i / (p->pin_points - 1) : 0.0;
        double a = o->main.pin.n ? table_eval(&o->main.pin, s, NULL) : o->main.orifice_area;
        a = fmin(fmax(a, lo), i == 0 ? hi : prev);
        x[k++] = i == 0 ? (a - lo) / (hi - lo) : (prev > lo ? (a - lo) / (prev - lo) : 1.0);
        prev = a;
    }
    if (p->rebound) {
        double a = fmin(fmax(o->rebound_orifice_area, p->rebound_lower), p->rebound_upper);
        x[k] = (a - p->rebound_lower) / (p->rebound_upper - p->rebound_lower);
    }
}

static void margins(const struct design *d, double out[3])
{
    out[0] = -d->c[0];
    out[1] = d->pb->max_load_factor > 0.0 ? -d->c[1] : NAN;
    out[2] = d->pb->max_rebound > 0.0 ? -d->c[2] : NAN;
}

int orifice_run(const struct orifice_problem *p, struct orifice_result *r)
{
    memset(r, 0, sizeof *r);
    struct design d = {.pb = p, .n = nvars(p)};
    double x[ORIFICE_MAX_PIN + 1], lb[ORIFICE_MAX_PIN + 1] = {0}, ub[ORIFICE_MAX_PIN + 1];
    if (gear_copy(&d.work, p->gear)) {
        snprintf(r->message, sizeof r->message, "out of memory for the gear");
        return -1;
    }
    for (int i = 0; i < d.n; i++)
        ub[i] = 1.0;
    d.batch = batch_open(p->runner, condition_job, &d, sizeof(struct orifice_arg));
    if (!d.batch) {
        snprintf(r->message, sizeof r->message, "out of memory for the design's runs");
        gear_free(&d.work);
        return -1;
    }
    start_point(p, x);
    evaluate(&d, x);
    if (!d.ok) {
        snprintf(r->message, sizeof r->message, "the starting design's runs failed");
        batch_close(d.batch);
        gear_free(&d.work);
        return -1;
    }
    r->start_objective = p->goal == ORIFICE_EFFICIENCY ? -d.objective : d.objective;
    margins(&d, r->start_margin);
    r->start_feasible = d.have_best;
    nlopt_opt opt = nlopt_create(NLOPT_LN_COBYLA, (unsigned)d.n);
    d.opt = opt;
    int rc = -1;
    if (!opt || nlopt_set_min_objective(opt, objective, &d) < 0 ||
        nlopt_set_lower_bounds(opt, lb) < 0 || nlopt_set_upper_bounds(opt, ub) < 0 ||
        nlopt_add_inequality_constraint(opt, constraint_stroke, &d, 1e-6) < 0 ||
        nlopt_add_inequality_constraint(opt, constraint_load, &d, 1e-6) < 0 ||
        nlopt_add_inequality_constraint(opt, constraint_rebound, &d, 1e-6) < 0 ||
        nlopt_set_xtol_rel(opt, p->xtol > 0.0 ? p->xtol : 1e-4) < 0 ||
        nlopt_set_maxeval(opt, p->max_evaluations) < 0 || nlopt_set_initial_step1(opt, 0.1) < 0) {
        snprintf(r->message, sizeof r->message, "NLopt could not set up COBYLA");
        goto out;
    }
    double f;
    nlopt_result res = nlopt_optimize(opt, x, &f);
    r->evaluations = d.evaluations;
    r->converged = res > 0 && res != NLOPT_MAXEVAL_REACHED;
    r->stopped = res == NLOPT_FORCED_STOP;
    if (!d.have_best) { /* no feasible design seen: the constraints cannot all hold */
        snprintf(r->message, sizeof r->message,
                 "no design within the constraints in %d evaluations (the starting one's "
                 "margins: stroke %.4g m, load factor %.4g, rebound %.4g)",
                 d.evaluations, r->start_margin[0], r->start_margin[1], r->start_margin[2]);
        r->feasible = 0;
        rc = 0;
        goto out;
    }
    /* the best feasible design seen, which COBYLA's last point need not be */
    d.have_last = 0;
    memcpy(x, d.best_x, (size_t)d.n * sizeof *x);
    int evaluations = d.evaluations;
    evaluate(&d, x);
    d.evaluations = evaluations;
    r->feasible = 1;
    r->final_objective = p->goal == ORIFICE_EFFICIENCY ? -d.objective : d.objective;
    margins(&d, r->final_margin);
    snprintf(r->message, sizeof r->message, "%s in %d evaluations: %s %.4g (from %.4g)",
             r->converged ? "converged"
             : r->stopped ? (d.stop_reason == CALIBRATE_STOP_TIME ? "stopped at the time limit"
                                                                  : "interrupted")
                          : "stopped at its budget",
             d.evaluations,
             p->goal == ORIFICE_EFFICIENCY ? "mean strut efficiency" : "largest load factor",
             r->final_objective, r->start_objective);
    r->gear = d.work;
    memset(&d.work, 0, sizeof d.work);
    rc = 0;
out:
    if (opt) nlopt_destroy(opt);
    batch_close(d.batch);
    gear_free(&d.work);
    return rc;
}
