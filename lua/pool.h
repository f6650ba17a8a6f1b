/* pool: worker processes for independent model runs (`droptest run --jobs N`): a batch runner
 * (core/batch.h) for calibrations and orifice designs, and a stream of jobs answered in order
 * for a campaign's runs. The workers are forked when a batch or stream opens, so they hold the
 * model as it is then; each job's arguments go to a worker through a pipe and its answer comes
 * back through another. Only the parent, the one writer of the database, touches it. */
#ifndef DROPTEST_POOL_H
#define DROPTEST_POOL_H

#include <signal.h>

#include "batch.h"

struct pool_factory {
    int jobs; /* worker processes; 1 or less: none, the jobs run in turn here */
};

/* The batch_runner of a factory: pool_runner(&factory) fills r. */
void pool_runner(struct batch_runner *r, struct pool_factory *factory);

/* The number of processors online, at least 1. */
int pool_default_jobs(void);

/* A worker's answer, written by pool_answer. */
struct pool_answer {
    int fd;
    int framed; /* a stream's: gathered in buf, written whole when the job ends */
    char *buf;
    size_t len, cap;
};

/* Writes len bytes of buf into the answer (a worker that cannot write exits). */
void pool_answer(struct pool_answer *a, const void *buf, size_t len);

/* A job in a worker: does what arg says and answers with pool_answer, the same bytes in the
 * same order as the parent reads them. It changes nothing but what ctx keeps for its own use. */
typedef void (*pool_task)(void *ctx, const void *arg, struct pool_answer *a);

struct pool_stream;

/* Starts jobs (at most 64) workers for task and ctx (as they are now), arguments of arg_size
 * bytes. Returns the stream, or NULL (jobs 1 or less, or no process could start). */
struct pool_stream *pool_stream_open(int jobs, pool_task task, void *ctx, size_t arg_size);

/* The stream's workers (0 for NULL). */
int pool_stream_workers(const struct pool_stream *s);

/* Sends a job, to the worker with the fewest answers outstanding. Jobs are taken in the order
 * sent; the answers are read as they come and held until taken, so keep the jobs unanswered
 * to a window (a few dozen a worker). Returns 0, or -1 (no worker left, or out of memory). */
int pool_stream_send(struct pool_stream *s, const void *arg);

/* Makes reads of s give up (-1) once *stop is set, and its close end the workers (SIGKILL)
 * rather than wait for them: an interrupt is then seen even while a worker hangs. */
void pool_stream_stop_on(struct pool_stream *s, volatile sig_atomic_t *stop);

/* Reads the next len bytes of the oldest job's answer into buf (waiting for it). Returns 0, or
 * -1 (no job sent, or a worker lost: the stream is then of no more use). */
int pool_stream_read(struct pool_stream *s, void *buf, size_t len);

/* The oldest job's answer is read: the next reads are the next job's. */
void pool_stream_next(struct pool_stream *s);

/* The bytes the stream holds for answers (0 for NULL): those not yet taken, and small buffers
 * kept for the next answers. */
size_t pool_stream_held(const struct pool_stream *s);

/* Ends the stream and its workers (the jobs unanswered are dropped); s may be NULL. */
void pool_stream_close(struct pool_stream *s);

#endif
