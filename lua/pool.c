#include "pool.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define POOL_MAX 64

struct worker {
    pid_t pid;
    int to, from; /* the worker's request pipe (we write) and answer pipe (we read) */
    int job;      /* the job it is running, or -1 */
};

struct pool {
    struct worker w[POOL_MAX];
    int n;
    size_t arg_size;
    batch_job job; /* a batch of one runs here: the pipes would only slow it */
    void *ctx;
    void (*sigpipe)(int); /* the handler before: a lost worker must not kill us by SIGPIPE */
};

int pool_default_jobs(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

static int full_write(int fd, const void *buf, size_t len)
{
    const char *p = buf;
    while (len) {
        ssize_t w = write(fd, p, len);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        p += w;
        len -= (size_t)w;
    }
    return 0;
}

static int full_read(int fd, void *buf, size_t len)
{
    char *p = buf;
    while (len) {
        ssize_t r = read(fd, p, len);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return -1;
        p += r;
        len -= (size_t)r;
    }
    return 0;
}

/* A worker: a job's arguments in, its figures out, until the request pipe closes. */
static void work(int in, int out, batch_job job, void *ctx, size_t arg_size)
{
    signal(SIGINT, SIG_IGN); /* the parent stops between batches; a worker just finishes */
    signal(SIGTERM, SIG_DFL);
    char *arg = malloc(arg_size);
    if (!arg) _exit(1);
    while (full_read(in, arg, arg_size) == 0) {
        struct metrics m;
        job(ctx, arg, &m);
        if (full_write(out, &m, sizeof m)) _exit(1);
    }
    free(arg);
    _exit(0); /* nothing of the parent's is flushed, closed or freed here */
}

static void pool_close(void *handle)
{
    struct pool *p = handle;
    if (!p) return;
    for (int i = 0; i < p->n; i++) {
        close(p->w[i].to); /* the worker reads the end and exits */
        close(p->w[i].from);
    }
    for (int i = 0; i < p->n; i++)
        while (waitpid(p->w[i].pid, NULL, 0) < 0 && errno == EINTR) {
        }
    signal(SIGPIPE, p->sigpipe);
    free(p);
}

static void *pool_open(void *factory, batch_job job, void *ctx, size_t arg_size)
{
    const struct pool_factory *f = factory;
    int n = f && f->jobs > 1 ? (f->jobs < POOL_MAX ? f->jobs : POOL_MAX) : 0;
    if (n == 0) return NULL;
    struct pool *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->arg_size = arg_size;
    p->job = job;
    p->ctx = ctx;
    fflush(NULL); /* nothing buffered is written twice by a worker */
    for (int i = 0; i < n; i++) {
        int req[2], ans[2];
        if (pipe(req) != 0) break;
        if (pipe(ans) != 0) {
            close(req[0]);
            close(req[1]);
            break;
        }
        pid_t pid = fork();
        if (pid < 0) {
            close(req[0]);
            close(req[1]);
            close(ans[0]);
            close(ans[1]);
            break;
        }
        if (pid == 0) {
            close(req[1]);
            close(ans[0]);
            for (int k = 0; k < p->n; k++) { /* the earlier workers' pipes are not ours */
                close(p->w[k].to);
                close(p->w[k].from);
            }
            work(req[0], ans[1], job, ctx, arg_size);
        }
        close(req[0]);
        close(ans[1]);
        p->w[p->n++] = (struct worker){pid, req[1], ans[0], -1};
    }
    if (p->n == 0) {
        free(p);
        return NULL; /* no worker: the jobs run in turn */
    }
    p->sigpipe = signal(SIGPIPE, SIG_IGN); /* a write to a lost worker fails, and is said */
    return p;
}

/* Hands job j to worker w. Returns 0, or -1 when the worker is gone. */
static int hand(struct pool *p, struct worker *w, const char *args, int j)
{
    w->job = j;
    return full_write(w->to, args + (size_t)j * p->arg_size, p->arg_size);
}

static int pool_map(void *handle, int n, const void *args, struct metrics *out)
{
    struct pool *p = handle;
    const char *a = args;
    int next = 0, busy = 0, lost = 0;
    for (int i = 0; i < n; i++)
        metrics_clear(&out[i]);
    if (n == 1) {
        p->job(p->ctx, a, &out[0]);
        return 0;
    }
    for (int i = 0; i < p->n && next < n; i++) {
        if (hand(p, &p->w[i], a, next++)) lost = 1;
        busy++;
    }
    while (busy > 0) {
        struct pollfd fds[POOL_MAX];
        int map[POOL_MAX], k = 0;
        for (int i = 0; i < p->n; i++) {
            if (p->w[i].job < 0) continue;
            fds[k] = (struct pollfd){.fd = p->w[i].from, .events = POLLIN};
            map[k++] = i;
        }
        if (poll(fds, (nfds_t)k, -1) < 0) {
            if (errno == EINTR) continue;
            lost = 1;
            break;
        }
        for (int q = 0; q < k; q++) {
            if (!(fds[q].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            struct worker *w = &p->w[map[q]];
            struct metrics m;
            if (full_read(w->from, &m, sizeof m) == 0)
                out[w->job] = m;
            else
                lost = 1; /* its job stays NAN */
            w->job = -1;
            busy--;
            if (next < n && !lost) {
                if (hand(p, w, a, next++)) lost = 1;
                busy++;
            }
        }
    }
    return lost ? -1 : 0;
}

void pool_runner(struct batch_runner *r, struct pool_factory *factory)
{
    *r = (struct batch_runner){pool_open, pool_map, pool_close, factory};
}
