/* The worker pool (lua/pool.c), the batch runner of calibrations and designs behind --jobs N:
 * every job's figures come back in the place of its arguments whichever worker ran it, the
 * jobs run in the workers (a batch of one, and a pool of one job or fewer, run here), a worker
 * that dies is reported and its job's figures are NAN, and closing the batch ends every
 * worker; the ordered stream of a campaign's runs answers in the order sent, answers of any
 * size, gives a job to the worker least behind, says a lost worker and ends with jobs
 * unanswered. The job's figures are exact functions
 * of its argument: they must come back equal. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "pool.h"

struct arg {
    int i;
    int die;  /* the worker that runs this job exits without an answer */
    int hold; /* the worker waits for a byte on the release pipe first */
    int tell; /* the worker writes a byte on the told pipe when it has answered */
};

static int release[2], told[2]; /* made before a stream's workers, which share them */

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

/* A stream task's answer: i, then i doubles i + k / 8 (an answer of i * 8 bytes more), and the
 * process that ran it. */
static void task(void *ctx, const void *arg, struct pool_answer *a)
{
    (void)ctx;
    const struct arg *g = arg;
    if (g->die) _exit(3);
    char byte = 0;
    if (g->hold && read(release[0], &byte, 1) != 1) _exit(4);
    int head[2] = {g->i, (int)getpid()};
    pool_answer(a, head, sizeof head);
    for (int k = 0; k < g->i; k++) {
        double v = g->i + k / 8.0;
        pool_answer(a, &v, sizeof v);
    }
    if (g->tell && write(told[1], &byte, 1) != 1) _exit(4);
}

/* Read job i's answer from the stream and check it (0 when it was job i's, from a worker). */
static int read_answer(struct pool_stream *s, int i)
{
    int head[2];
    if (pool_stream_read(s, head, sizeof head)) return -1;
    if (head[0] != i || head[1] == (int)getpid()) return -1;
    for (int k = 0; k < i; k++) {
        double v;
        if (pool_stream_read(s, &v, sizeof v) || v != i + k / 8.0) return -1;
    }
    pool_stream_next(s);
    return 0;
}

/* Three workers, 200 jobs sent 30 ahead of the one read, answers of up to 1.6 kB and some of
 * 80 kB (more than a pipe holds): each answer is its job's, read in the order sent;
 * the stream closed with jobs unanswered ends every worker. */
static void a_stream_answers_in_the_order_sent(void **state)
{
    (void)state;
    struct pool_stream *s = pool_stream_open(3, task, NULL, sizeof(struct arg));
    assert_non_null(s);
    assert_int_equal(pool_stream_workers(s), 3);
    int sent = 0;
    for (int i = 0; i < 200; i++) {
        while (sent < 200 && sent < i + 30) {
            struct arg a = {.i = sent % 7 == 0 ? 10000 : sent % 200};
            assert_int_equal(pool_stream_send(s, &a), 0);
            sent++;
        }
        assert_int_equal(read_answer(s, i % 7 == 0 ? 10000 : i % 200), 0);
    }
    assert_int_equal(pool_stream_read(s, &sent, sizeof sent), -1); /* nothing more sent */
    for (int i = 0; i < 10; i++) {
        struct arg a = {.i = 3000};
        assert_int_equal(pool_stream_send(s, &a), 0);
    }
    pool_stream_close(s); /* ten jobs unanswered, workers stopped in answers none reads */
    no_worker_left();
    assert_null(pool_stream_open(1, task, NULL, sizeof(struct arg))); /* one job: here */
}

/* The answers taken are not held on: after 100 answers of 800 kB (a run's full history), read
 * 20 ahead, the stream holds no more than its small buffers (each slot of the ring kept the
 * largest answer it had held: 64 slots of 800 kB). */
static void a_stream_lets_go_of_the_answers_taken(void **state)
{
    (void)state;
    struct pool_stream *s = pool_stream_open(2, task, NULL, sizeof(struct arg));
    assert_non_null(s);
    int sent = 0;
    for (int i = 0; i < 100; i++) {
        while (sent < 100 && sent < i + 20) {
            struct arg a = {.i = 100000};
            assert_int_equal(pool_stream_send(s, &a), 0);
            sent++;
        }
        assert_int_equal(read_answer(s, 100000), 0);
    }
    assert_true(pool_stream_held(s) <= (size_t)64 * 65536);
    pool_stream_close(s);
    no_worker_left();
}

/* The ring grows (64 slots at first) under answers in flight: 300 jobs sent 150 ahead, some
 * answers larger than a pipe holds and partly read when the ring is moved; each still its
 * job's, in the order sent. */
static void a_stream_grows_with_answers_in_flight(void **state)
{
    (void)state;
    struct pool_stream *s = pool_stream_open(3, task, NULL, sizeof(struct arg));
    assert_non_null(s);
    int sent = 0;
    for (int i = 0; i < 300; i++) {
        while (sent < 300 && sent < i + 150) {
            struct arg a = {.i = sent % 5 == 0 ? 20000 : sent % 50};
            assert_int_equal(pool_stream_send(s, &a), 0);
            sent++;
        }
        assert_int_equal(read_answer(s, i % 5 == 0 ? 20000 : i % 50), 0);
    }
    pool_stream_close(s);
    no_worker_left();
}

/* A worker that dies is said by the read of its answer. */
static void a_stream_says_a_lost_worker(void **state)
{
    (void)state;
    struct pool_stream *s = pool_stream_open(2, task, NULL, sizeof(struct arg));
    assert_non_null(s);
    for (int i = 0; i < 4; i++) {
        struct arg a = {.i = i, .die = i == 2};
        assert_int_equal(pool_stream_send(s, &a), 0);
    }
    assert_int_equal(read_answer(s, 0), 0);
    assert_int_equal(read_answer(s, 1), 0);
    assert_int_equal(read_answer(s, 2), -1);
    pool_stream_close(s);
    no_worker_left();
}

/* Read job i's answer and give the process that ran it (-1: not job i's). */
static int ran_by(struct pool_stream *s, int i)
{
    int head[2];
    if (pool_stream_read(s, head, sizeof head) || head[0] != i) return -1;
    pool_stream_next(s);
    return head[1];
}

/* A job goes to the worker with the fewest answers outstanding, not in turn: while job 0
 * holds the first worker, job 2 goes to the second, which has answered job 1 (in turn it
 * would wait behind job 0); the answers are still taken in the order sent. */
static void a_stream_gives_a_job_to_the_worker_least_behind(void **state)
{
    (void)state;
    assert_int_equal(pipe(release), 0);
    assert_int_equal(pipe(told), 0);
    struct pool_stream *s = pool_stream_open(2, task, NULL, sizeof(struct arg));
    assert_non_null(s);
    struct arg held = {.i = 0, .hold = 1}, quick = {.i = 1, .tell = 1}, next = {.i = 2};
    assert_int_equal(pool_stream_send(s, &held), 0);
    assert_int_equal(pool_stream_send(s, &quick), 0);
    char byte;
    assert_int_equal(read(told[0], &byte, 1), 1);      /* job 1 answered ... */
    nanosleep(&(struct timespec){0, 100000000}, NULL); /* ... its frame written after it */
    assert_int_equal(pool_stream_send(s, &next), 0);
    assert_int_equal(write(release[1], &byte, 1), 1);
    int first = ran_by(s, 0), second = ran_by(s, 1), third = ran_by(s, 2);
    assert_true(first > 0 && second > 0 && first != second);
    assert_int_equal(third, second);
    pool_stream_close(s);
    no_worker_left();
    for (int i = 0; i < 2; i++) {
        close(release[i]);
        close(told[i]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_figures_come_back_in_the_order_of_the_jobs),
        cmocka_unit_test(one_job_runs_the_batch_here),
        cmocka_unit_test(a_lost_worker_is_reported_and_its_figures_are_nan),
        cmocka_unit_test(a_stream_answers_in_the_order_sent),
        cmocka_unit_test(a_stream_lets_go_of_the_answers_taken),
        cmocka_unit_test(a_stream_grows_with_answers_in_flight),
        cmocka_unit_test(a_stream_says_a_lost_worker),
        cmocka_unit_test(a_stream_gives_a_job_to_the_worker_least_behind),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
