#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

double drop_start_speed(const struct drop_condition *c, double h)
{
    return h > 0.0 ? sqrt(fmax(c->sink_speed * c->sink_speed - 2.0 * DROP_G * h, 0.0))
                   : c->sink_speed;
}

void drop_run_touchdown(struct drop_run *run, double t, double sink_speed, const double *q)
{
    struct metrics *mt = &run->r->metrics;
    run->contact = 1;
    run->t_contact = t;
    for (int i = 0; i < run->ops->nq; i++)
        run->q_contact[i] = q ? q[i] : 0.0;
    mt->v[METRIC_TIME_CONTACT] = t;
    mt->v[METRIC_SINK_SPEED_CONTACT] = sink_speed;
}

void drop_run_liftoff(struct drop_run *run, double cg)
{
    if (run->contact && !run->lifted_off &&
        isfinite(run->r->metrics.v[METRIC_TIME_MAX_CG_DISPLACEMENT])) {
        run->lifted_off = 1; /* the first lift-off after the compression: the rebound */
        run->cg_liftoff = cg;
    }
}

void drop_run_max_cg(struct drop_run *run, double cg, double t, const double *q)
{
    struct metrics *mt = &run->r->metrics;
    if (metrics_peak(mt, METRIC_MAX_CG_DISPLACEMENT, METRIC_TIME_MAX_CG_DISPLACEMENT, cg, t)) {
        /* from the first contact: a lift or guide before it shows in the sink speed there */
        mt->v[METRIC_SYSTEM_ENERGY] = q[DROP_Q_GROUND_CG] - run->q_contact[DROP_Q_GROUND_CG];
        mt->v[METRIC_STRUT_ENERGY] = q[DROP_Q_STRUT] - run->q_contact[DROP_Q_STRUT];
        mt->v[METRIC_LIFT_WORK] = q[run->ops->q_lift] - run->q_contact[run->ops->q_lift];
    }
}

void drop_run_peaks(struct drop_run *run, double t, double stroke, double tire, double strut,
                    double deflection)
{
    struct metrics *mt = &run->r->metrics;
    metrics_peak(mt, METRIC_MAX_STROKE, METRIC_TIME_MAX_STROKE, stroke, t);
    metrics_peak(mt, METRIC_MAX_TIRE_FORCE, METRIC_TIME_MAX_TIRE_FORCE, tire, t);
    metrics_peak(mt, METRIC_MAX_STRUT_FORCE, METRIC_TIME_MAX_STRUT_FORCE, strut, t);
    metrics_max(mt, METRIC_MAX_TIRE_DEFLECTION, deflection);
}

/* Settled: the masses (and the model's one more speed) slower than the settle velocity and
 * their accelerations below what that velocity could change in 0.1 s, some time after
 * contact. */
static int settled(const struct drop_run *run, double t, const struct drop_sample *s)
{
    double vs = run->o->settle_velocity, as = 10.0 * vs;
    return run->contact && t > run->r->metrics.v[METRIC_TIME_CONTACT] + 0.05 &&
           fabs(s->cg_velocity) < vs && fabs(s->axle_velocity) < vs && fabs(s->still) < vs &&
           fabs(s->cg_acceleration) < as && fabs(s->axle_acceleration) < as;
}

/* Peaks come exactly from the events; the samples also feed them, so that a peak at the
 * start or the end of the run (no event there) is still seen. A sample of the problem p: 1
 * when the drop has settled, 0 to go on, -1 failed (message written). */
static int sample(struct drop_run *run, const struct solver_problem *p, double t, const double *y,
                  const double *q)
{
    struct drop_result *r = run->r;
    double *row = NULL;
    if (run->o->keep_history) {
        row = drop_history_append(&r->history);
        if (!row) {
            snprintf(r->message, sizeof r->message, "out of memory for %zu time-history samples",
                     r->history.n + 1);
            return -1;
        }
    }
    struct drop_sample s;
    if (run->ops->sample(run, t, y, q, &s, row)) return -1;
    if (q) { /* else a run for its history only: no metric at the samples */
        double err = fabs(s.energy - run->e0);
        if (err > run->max_error) run->max_error = err;
        run->cg_last = s.cg;
        if (run->contact) {
            drop_run_max_cg(run, s.cg, t, q);
            drop_run_peaks(run, t, s.stroke, s.tire, s.strut, s.deflection);
        }
    }
    if (row) {
        row[DROP_CH_TIME] = t;
        row[DROP_CH_CG_DISPLACEMENT] = s.cg;
        row[DROP_CH_STROKE] = s.stroke;
        row[DROP_CH_TIRE_DEFLECTION] = s.deflection;
        row[DROP_CH_CG_VELOCITY] = s.cg_velocity;
        row[DROP_CH_AXLE_VELOCITY] = s.axle_velocity;
        row[DROP_CH_AIR_FORCE] = s.air;
        row[DROP_CH_OIL_FORCE] = s.oil;
        row[DROP_CH_FRICTION_FORCE] = s.friction;
        row[DROP_CH_LIMIT_FORCE] = s.limit;
        row[DROP_CH_STRUT_FORCE] = s.strut;
        row[DROP_CH_TIRE_FORCE] = s.tire;
        row[DROP_CH_LIFT] = s.lift;
    }
    const struct drop_probe *probe = run->o->probe;
    if (probe) probe->visit(probe->user, t, y, p);
    return settled(run, t, &s);
}

/* Samples the start (y, q at t = 0), then steps sv (solving p) to the duration, sampling at the
 * rate and handing events to the model, until it has settled; the samples of a DROP_HISTORY_ONLY
 * run get no quadratures (q NULL). Returns 0 with the end time in *t_end and *settled, or -1
 * with the reason in the result's message. */
static int integrate(struct drop_run *run, const struct solver_problem *p, struct solver *sv,
                     double *y, double *q, double *t_end, int *settled_out)
{
    const struct drop_options *o = run->o;
    char *msg = run->r->message;
    size_t msglen = sizeof run->r->message;
    double t = 0.0, ys[DROP_MAX_STATES], qs[DROP_MAX_QUADS];
    int roots[DROP_MAX_ROOTS];
    size_t nsamples = (size_t)floor(o->duration * o->rate + 1e-9);
    double *qk = o->keep_history == DROP_HISTORY_ONLY ? NULL : qs;
    int settled = sample(run, p, t, y, qk ? q : NULL);
    if (settled < 0) return -1;
    /* One solver step at a time: the samples inside a step are read off its polynomial, in
     * time order with the events, and the step size is the solver's own, not the rate's. */
    size_t k = 1;
    while (!settled && k <= nsamples) {
        int flag = solver_step(sv, o->duration, &t, y, q, roots, msg, msglen);
        if (flag == SOLVER_FAILED) return -1;
        for (; !settled && k <= nsamples && (double)k / o->rate <= t; k++) {
            double tk = (double)k / o->rate;
            if (solver_interpolate(sv, tk, ys, qk, msg, msglen)) return -1;
            settled = sample(run, p, tk, ys, qk);
            if (settled < 0) return -1;
            if (settled) t = tk;
        }
        if (flag == SOLVER_EVENT && !settled && run->ops->event(run, sv, t, y, q, roots)) return -1;
    }
    *t_end = t;
    *settled_out = settled;
    return 0;
}

int drop_model_integrate(struct drop_run *run, const struct drop_condition *c)
{
    const struct drop_model_ops *ops = run->ops;
    const struct drop_options *o = run->o;
    struct drop_result *r = run->r;
    struct solver *sv = NULL;
    double y[DROP_MAX_STATES] = {0}, q[DROP_MAX_QUADS] = {0}, atol[DROP_MAX_STATES], h, t;
    int is_settled;

    drop_result_free(r);
    metrics_clear(&r->metrics);
    r->stats = (struct solver_stats){0};
    r->failed = 0;
    r->message[0] = '\0';
    if (ops->start(run, c, y, atol, &h)) goto fail;

    struct solver_problem p = {ops->n,   ops->nq,  ops->nroot, run,
                               ops->rhs, ops->jac, ops->quad,  ops->roots};
    /* BDF order 4 at most and a Newton test 3x tighter than CVODE's default: on these drops
     * (stiff stops and friction) order 5 and the loose test fail steps, and the pair takes
     * 12 % fewer steps (docs/performance.md). */
    struct solver_settings set = {o->rtol, atol, o->max_step, 100000, 4, 0.03};
    if (solver_open(&sv, &p, &set, 0.0, y, q, r->message, sizeof r->message)) goto fail;
    run->e0 = ops->energy(run, y, q);
    r->history.nch = ops->nch;
    drop_history_reserve(&r->history, o);
    if (integrate(run, &p, sv, y, q, &t, &is_settled)) goto fail;
    solver_add_stats(sv, &r->stats);
    solver_close(sv);
    sv = NULL;

    struct metrics *mt = &r->metrics;
    if (!run->contact) {
        snprintf(r->message, sizeof r->message,
                 "no contact within the duration of %g s (release height %g m)", o->duration, h);
        goto fail;
    }
    if (o->keep_history == DROP_HISTORY_ONLY) { /* no metric was taken at the samples */
        metrics_clear(mt);
        return 0;
    }
    mt->v[METRIC_SETTLED] = is_settled ? 1.0 : 0.0;
    mt->v[METRIC_END_TIME] = t;
    ops->finish(run, mt);
    mt->v[METRIC_DROP_MASS] = run->drop_mass;
    /* Residual relative to the energy the gear must absorb: the kinetic energy at contact
     * and the fall through the maximum CG displacement. */
    double vc = mt->v[METRIC_SINK_SPEED_CONTACT], d = mt->v[METRIC_MAX_CG_DISPLACEMENT];
    double m = run->drop_mass;
    double eref = 0.5 * m * vc * vc + m * DROP_G * fmax(fabs(d), 1e-3);
    mt->v[METRIC_ENERGY_RESIDUAL] = run->max_error / eref;
    /* the sprung mass's rise from its maximum displacement to the tire's lift-off (or to the
     * run's end when the tire stays on), over that maximum */
    mt->v[METRIC_REBOUND] = metrics_rebound(d, run->lifted_off ? run->cg_liftoff : run->cg_last);
    metrics_finish(mt, run->weight);
    return 0;
fail:
    if (sv) {
        solver_add_stats(sv, &r->stats);
        solver_close(sv);
    }
    r->failed = 1;
    return -1;
}
