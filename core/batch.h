/* batch: model runs that do not depend on each other (a calibration's targets and its
 * sensitivities, an orifice design's conditions), handed to a runner that may spread them over
 * processes. A batch is opened with the job and its context, which must not change but through
 * the jobs' arguments while it is open (a runner may copy them into other processes then);
 * each job is described by an argument record of fixed size. Without a runner the jobs run in
 * turn, here; the host supplies one that keeps worker processes (lua/pool.c, --jobs N). */
#ifndef DROPTEST_BATCH_H
#define DROPTEST_BATCH_H

#include <stddef.h>

#include "metrics.h"

/* One job: fills *out with the figures of the run that arg describes (every value NAN when it
 * failed). It may run in another process: it must change nothing but what ctx keeps for its
 * own use, and *out. */
typedef void (*batch_job)(void *ctx, const void *arg, struct metrics *out);

struct batch_runner {
    /* Starts a pool for job and ctx (copied as they are at this moment), arguments of
     * arg_size bytes. Returns a handle, or NULL: the jobs then run in turn. */
    void *(*open)(void *factory, batch_job job, void *ctx, size_t arg_size);
    /* Runs the n jobs of args, their figures into out[0..n-1]. Returns 0, or -1 (a worker
     * lost: its jobs' figures NAN). */
    int (*map)(void *pool, int n, const void *args, struct metrics *out);
    void (*close)(void *pool);
    void *factory;
};

struct batch;

/* Opens a batch (never NULL unless memory is short; then every map runs in turn too). */
struct batch *batch_open(const struct batch_runner *r, batch_job job, void *ctx, size_t arg_size);

/* Runs n jobs (args: n records of arg_size bytes). Returns 0, or -1 as the runner's map. */
int batch_map(struct batch *b, int n, const void *args, struct metrics *out);

/* Ends the batch and its workers; b may be NULL. */
void batch_close(struct batch *b);

#endif
