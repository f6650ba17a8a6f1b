#include "batch.h"

#include <stdlib.h>

struct batch {
    const struct batch_runner *r;
    void *pool; /* NULL: in turn */
    batch_job job;
    void *ctx;
    size_t arg_size;
};

struct batch *batch_open(const struct batch_runner *r, batch_job job, void *ctx, size_t arg_size)
{
    struct batch *b = malloc(sizeof *b);
    if (!b) return NULL;
    *b = (struct batch){r, NULL, job, ctx, arg_size};
    if (r && r->open) b->pool = r->open(r->factory, job, ctx, arg_size);
    return b;
}

int batch_map(struct batch *b, int n, const void *args, struct metrics *out)
{
    if (b && b->pool) return b->r->map(b->pool, n, args, out);
    for (int i = 0; b && i < n; i++)
        b->job(b->ctx, (const char *)args + (size_t)i * b->arg_size, &out[i]);
    return b ? 0 : -1;
}

void batch_close(struct batch *b)
{
    if (!b) return;
    if (b->pool) b->r->close(b->pool);
    free(b);
}
