/* pool: a batch runner (core/batch.h) that keeps worker processes for the independent model
 * runs of calibrations and orifice designs (`droptest run --jobs N`). The workers are forked
 * when a batch opens, so they hold the model as it is then; each job's arguments go to a free
 * worker through a pipe and its figures come back through another. Only the parent, the one
 * writer of the database, touches it. */
#ifndef DROPTEST_POOL_H
#define DROPTEST_POOL_H

#include "batch.h"

struct pool_factory {
    int jobs; /* worker processes; 1 or less: none, the jobs run in turn here */
};

/* The batch_runner of a factory: pool_runner(&factory) fills r. */
void pool_runner(struct batch_runner *r, struct pool_factory *factory);

/* The number of processors online, at least 1. */
int pool_default_jobs(void);

#endif
