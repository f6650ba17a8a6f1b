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

/* A worker: a task's arguments in, its answer out, until the request pipe closes. */
static void work(int in, int out, pool_task task, void *ctx, size_t arg_size)
{
    signal(SIGINT, SIG_IGN); /* the parent stops between jobs; a worker just finishes */
    signal(SIGTERM, SIG_DFL);
    char *arg = malloc(arg_size);
    if (!arg) _exit(1);
    struct pool_answer a = {out};
    while (full_read(in, arg, arg_size) == 0)
        task(ctx, arg, &a);
    free(arg);
    _exit(0); /* nothing of the parent's is flushed, closed or freed here */
}

void pool_answer(struct pool_answer *a, const void *buf, size_t len)
{
    if (full_write(a->fd, buf, len)) _exit(1); /* the parent is gone, or stopped reading */
}

/* Forks up to want workers into w for task and ctx. Returns how many run, with the parent's
 * SIGPIPE handler in *sigpipe (SIGPIPE ignored now) when there is one. */
static int spawn(struct worker *w, int want, pool_task task, void *ctx, size_t arg_size,
                 void (**sigpipe)(int))
{
    int n = 0;
    fflush(NULL); /* nothing buffered is written twice by a worker */
    for (int i = 0; i < want; i++) {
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
            for (int k = 0; k < n; k++) { /* the earlier workers' pipes are not ours */
                close(w[k].to);
                close(w[k].from);
            }
            work(req[0], ans[1], task, ctx, arg_size);
        }
        close(req[0]);
        close(ans[1]);
        w[n++] = (struct worker){pid, req[1], ans[0], -1};
    }
    if (n) *sigpipe = signal(SIGPIPE, SIG_IGN); /* a write to a lost worker fails, and is said */
    return n;
}

/* Ends the workers: each reads the end of its requests and exits (or, stopped in an answer
 * nobody reads, fails to write it and exits). */
static void reap(struct worker *w, int n, void (*sigpipe)(int))
{
    for (int i = 0; i < n; i++) {
        close(w[i].to);
        close(w[i].from);
    }
    for (int i = 0; i < n; i++)
        while (waitpid(w[i].pid, NULL, 0) < 0 && errno == EINTR) {
        }
    if (n) signal(SIGPIPE, sigpipe);
}

static void pool_close(void *handle)
{
    struct pool *p = handle;
    if (!p) return;
    reap(p->w, p->n, p->sigpipe);
    free(p);
}

/* The batch's job as a task: its figures are the answer. */
static void batch_task(void *ctx, const void *arg, struct pool_answer *a)
{
    const struct pool *p = ctx;
    struct metrics m;
    p->job(p->ctx, arg, &m);
    pool_answer(a, &m, sizeof m);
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
    p->n = spawn(p->w, n, batch_task, p, arg_size, &p->sigpipe);
    if (p->n == 0) {
        free(p);
        return NULL; /* no worker: the jobs run in turn */
    }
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

/* ---- a stream of jobs answered in order ------------------------------------------------- */

struct pool_stream {
    struct worker w[POOL_MAX];
    int n;
    size_t arg_size;
    long sent, answered; /* job k goes to worker k % n, which answers its jobs in turn */
    void (*sigpipe)(int);
    volatile sig_atomic_t *stop; /* set: reads give up, close kills the workers */
};

struct pool_stream *pool_stream_open(int jobs, pool_task task, void *ctx, size_t arg_size)
{
    int n = jobs > 1 ? (jobs < POOL_MAX ? jobs : POOL_MAX) : 0;
    if (n == 0) return NULL;
    struct pool_stream *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->arg_size = arg_size;
    s->n = spawn(s->w, n, task, ctx, arg_size, &s->sigpipe);
    if (s->n == 0) {
        free(s);
        return NULL;
    }
    return s;
}

int pool_stream_workers(const struct pool_stream *s)
{
    return s ? s->n : 0;
}

int pool_stream_send(struct pool_stream *s, const void *arg)
{
    return full_write(s->w[s->sent++ % s->n].to, arg, s->arg_size);
}

void pool_stream_stop_on(struct pool_stream *s, volatile sig_atomic_t *stop)
{
    if (s) s->stop = stop;
}

int pool_stream_read(struct pool_stream *s, void *buf, size_t len)
{
    if (s->answered >= s->sent) return -1;
    int fd = s->w[s->answered % s->n].from;
    /* waits in slices of 0.1 s, so that a stop (an interrupt) is seen even while a worker
     * hangs (stopped, or stuck in a long run) */
    while (s->stop) {
        if (*s->stop) return -1;
        struct pollfd p = {.fd = fd, .events = POLLIN};
        int r = poll(&p, 1, 100);
        if (r > 0) break;
        if (r < 0 && errno != EINTR) return -1;
    }
    return full_read(fd, buf, len);
}

void pool_stream_next(struct pool_stream *s)
{
    s->answered++;
}

void pool_stream_close(struct pool_stream *s)
{
    if (!s) return;
    if (s->stop && *s->stop) /* stopped: a worker may hang (SIGSTOP, a long run); it is ended */
        for (int i = 0; i < s->n; i++)
            kill(s->w[i].pid, SIGKILL);
    reap(s->w, s->n, s->sigpipe);
    free(s);
}
