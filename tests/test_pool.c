/* The worker pool (lua/pool.c), the batch runner of calibrations and designs behind --jobs N:
 * every job's figures come back in the place of its arguments whichever worker ran it, the
 * jobs run in the workers (a batch of one, and a pool of one job or fewer, run here), a worker
 * that dies is reported and its job's figures are NAN, and closing the batch ends every
 * worker. The job's figures are exact functions of its argument: they must come back equal. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <sys/wait.h>
#include <unistd.h>

#include "pool.h"

struct arg {
    int i;
    int die; /* the worker that runs this job exits without an answer */
};

struct ctx {
    double scale;
};

/* figures of job i: scale i^2, and the process that ran it */
static void job(void *ctx, const void *arg, struct metrics *out)
{
    const struct ctx *c = ctx;
    const struct arg *a = arg;
    if (a->die) _exit(3);
    metrics_clear(out);
    out->v[METRIC_MAX_STROKE] = c->scale * a->i * a->i;
    out->v[METRIC_END_TIME] = (double)getpid();
}

static void no_worker_left(void)
{
    errno = 0;
    assert_int_equal(waitpid(-1, NULL, WNOHANG), -1);
    assert_int_equal(errno, ECHILD);
}

/* With three workers, twenty jobs' figures come back in their places, from the workers and
 * not from here; a second map on the same batch too (the workers are kept between maps). */
static void the_figures_come_back_in_the_order_of_the_jobs(void **state)
{
    (void)state;
    struct pool_factory f = {.jobs = 3};
    struct batch_runner r;
    pool_runner(&r, &f);
    struct ctx c = {.scale = 0.5};
    struct batch *b = batch_open(&r, job, &c, sizeof(struct arg));
    assert_non_null(b);
    enum { N = 20 };
    struct arg args[N];
    struct metrics out[N];
    for (int round = 0; round < 2; round++) {
        for (int i = 0; i < N; i++)
            args[i] = (struct arg){.i = i + round * N};
        assert_int_equal(batch_map(b, N, args, out), 0);
        for (int i = 0; i < N; i++) {
            double k = i + round * N;
            assert_true(out[i].v[METRIC_MAX_STROKE] == 0.5 * k * k);
            assert_true(out[i].v[METRIC_END_TIME] != (double)getpid()); /* a worker's */
            assert_true(isnan(out[i].v[METRIC_MAX_CG_DISPLACEMENT]));
        }
    }
    /* a batch of one runs here: the pipes would only slow it */
    args[0] = (struct arg){.i = 7};
    assert_int_equal(batch_map(b, 1, args, out), 0);
    assert_true(out[0].v[METRIC_MAX_STROKE] == 0.5 * 49);
    assert_true(out[0].v[METRIC_END_TIME] == (double)getpid());
    batch_close(b);
    no_worker_left();
}

/* A pool of one job or fewer keeps no worker: the jobs run here, in turn, in order. */
static void one_job_runs_the_batch_here(void **state)
{
    (void)state;
    struct pool_factory f = {.jobs = 1};
    struct batch_runner r;
    pool_runner(&r, &f);
    struct ctx c = {.scale = 2.0};
    struct batch *b = batch_open(&r, job, &c, sizeof(struct arg));
    struct arg args[5];
    struct metrics out[5];
    for (int i = 0; i < 5; i++)
        args[i] = (struct arg){.i = i};
    assert_int_equal(batch_map(b, 5, args, out), 0);
    for (int i = 0; i < 5; i++) {
        assert_true(out[i].v[METRIC_MAX_STROKE] == 2.0 * i * i);
        assert_true(out[i].v[METRIC_END_TIME] == (double)getpid());
    }
    batch_close(b);
    no_worker_left();
    assert_true(pool_default_jobs() >= 1);
}

/* A worker that dies is reported (-1): its job's figures are NAN, every figure that came back
 * is its job's, and closing the batch still ends (and reaps) every worker. */
static void a_lost_worker_is_reported_and_its_figures_are_nan(void **state)
{
    (void)state;
    struct pool_factory f = {.jobs = 2};
    struct batch_runner r;
    pool_runner(&r, &f);
    struct ctx c = {.scale = 1.0};
    struct batch *b = batch_open(&r, job, &c, sizeof(struct arg));
    enum { N = 8 };
    struct arg args[N];
    struct metrics out[N];
    for (int i = 0; i < N; i++)
        args[i] = (struct arg){.i = i, .die = i == 3};
    assert_int_equal(batch_map(b, N, args, out), -1);
    assert_true(isnan(out[3].v[METRIC_MAX_STROKE]));
    int back = 0;
    for (int i = 0; i < N; i++)
        if (!isnan(out[i].v[METRIC_MAX_STROKE])) {
            assert_true(out[i].v[METRIC_MAX_STROKE] == (double)(i * i));
            back++;
        }
    assert_true(back >= 3); /* the jobs handed out before the loss, at least */
    /* the pool now has a worker less: a later map says so again (the lost worker is handed a
     * job first) rather than hang */
    for (int i = 0; i < N; i++)
        args[i].die = 0;
    int rc = batch_map(b, N, args, out);
    for (int i = 0; i < N; i++)
        if (!isnan(out[i].v[METRIC_MAX_STROKE]))
            assert_true(out[i].v[METRIC_MAX_STROKE] == (double)(i * i));
    assert_int_equal(rc, -1);
    batch_close(b);
    no_worker_left();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_figures_come_back_in_the_order_of_the_jobs),
        cmocka_unit_test(one_job_runs_the_batch_here),
        cmocka_unit_test(a_lost_worker_is_reported_and_its_figures_are_nan),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
