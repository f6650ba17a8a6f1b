#include "pool.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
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

/* A worker: a task's arguments in, its answer out, until the request pipe closes. A framed
 * answer (a stream's) is gathered and written whole after its length, so that the parent can
 * read it as it comes, from whichever worker answers first. */
static void work(int in, int out, pool_task task, void *ctx, size_t arg_size, int framed)
{
    signal(SIGINT, SIG_IGN); /* the parent stops between jobs; a worker just finishes */
    signal(SIGTERM, SIG_DFL);
    char *arg = malloc(arg_size);
    if (!arg) _exit(1);
    struct pool_answer a = {out, framed, malloc(4096), 0, 4096};
    if (!a.buf) _exit(1);
    while (full_read(in, arg, arg_size) == 0) {
        a.len = framed ? sizeof(uint64_t) : 0; /* the length goes first */
        task(ctx, arg, &a);
        if (framed) {
            uint64_t len = a.len - sizeof len;
            memcpy(a.buf, &len, sizeof len);
            if (full_write(out, a.buf, a.len)) _exit(1);
        }
    }
    free(arg);
    free(a.buf);
    _exit(0); /* nothing of the parent's is flushed, closed or freed here */
}

void pool_answer(struct pool_answer *a, const void *buf, size_t len)
{
    if (!a->framed) {
        if (full_write(a->fd, buf, len)) _exit(1); /* the parent is gone, or stopped reading */
        return;
    }
    if (a->len + len > a->cap) {
        size_t cap = a->cap ? a->cap : 4096;
        while (cap < a->len + len)
            cap *= 2;
        char *b = realloc(a->buf, cap);
        if (!b) _exit(1); /* the parent sees the worker lost */
        a->buf = b;
        a->cap = cap;
    }
    memcpy(a->buf + a->len, buf, len);
    a->len += len;
}

/* Forks up to want workers into w for task and ctx. Returns how many run, with the parent's
 * SIGPIPE handler in *sigpipe (SIGPIPE ignored now) when there is one. */
static int spawn(struct worker *w, int want, pool_task task, void *ctx, size_t arg_size, int framed,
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
            work(req[0], ans[1], task, ctx, arg_size, framed);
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
    p->n = spawn(p->w, n, batch_task, p, arg_size, 0, &p->sigpipe);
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

/* A job sent and not yet taken by the reader: the worker it went to and its answer as it comes
 * in (the frame: its length, then its bytes). */
struct slot {
    int worker;
    long next; /* the next job sent to the same worker, or -1 */
    unsigned char head[sizeof(uint64_t)];
    char *buf;       /* the answer (kept for the slot's next job) */
    size_t len, cap; /* len: the answer's length, once its head is in */
    size_t got;      /* bytes of the frame read so far */
    size_t pos;      /* bytes of the answer the reader has taken */
};

struct pool_stream {
    struct worker w[POOL_MAX];
    int n;
    size_t arg_size;
    /* each job goes to the worker with the fewest answers outstanding, so that a worker
     * slowed by the storing process (or given long runs) is given fewer; the answers are read
     * as they come, from every worker, and taken in the order the jobs were sent */
    long sent, answered;
    struct slot *slots; /* job k at slots[k % cap], for answered <= k < sent */
    long cap;
    long oldest[POOL_MAX], newest[POOL_MAX]; /* a worker's oldest job not answered in full
                                              * (-1: none) and the last sent to it */
    int outstanding[POOL_MAX], lost[POOL_MAX];
    void (*sigpipe)(int);
    volatile sig_atomic_t *stop; /* set: reads give up, close kills the workers */
};

static int set_nonblocking(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    return fl < 0 ? -1 : fcntl(fd, F_SETFL, fl | O_NONBLOCK);
}

struct pool_stream *pool_stream_open(int jobs, pool_task task, void *ctx, size_t arg_size)
{
    int n = jobs > 1 ? (jobs < POOL_MAX ? jobs : POOL_MAX) : 0;
    if (n == 0) return NULL;
    struct pool_stream *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->arg_size = arg_size;
    s->cap = 64;
    s->slots = calloc((size_t)s->cap, sizeof *s->slots);
    s->n = s->slots ? spawn(s->w, n, task, ctx, arg_size, 1, &s->sigpipe) : 0;
    if (s->n == 0) {
        free(s->slots);
        free(s);
        return NULL;
    }
    for (int i = 0; i < s->n; i++) {
        s->oldest[i] = s->newest[i] = -1;
        /* the parent never blocks on one pipe while another worker waits to be read */
        if (set_nonblocking(s->w[i].to) || set_nonblocking(s->w[i].from)) s->lost[i] = 1;
    }
    return s;
}

int pool_stream_workers(const struct pool_stream *s)
{
    return s ? s->n : 0;
}

static struct slot *slot_of(const struct pool_stream *s, long k)
{
    return &s->slots[k % s->cap];
}

static int answered_in_full(const struct slot *sl)
{
    return sl->got >= sizeof sl->head && sl->got - sizeof sl->head == sl->len;
}

/* Reads what worker i has written of its answers, without waiting. Returns 0, or -1 (the
 * worker is lost: it is marked so). */
static int take_in(struct pool_stream *s, int i)
{
    while (s->oldest[i] >= 0) {
        struct slot *sl = slot_of(s, s->oldest[i]);
        const size_t hl = sizeof sl->head;
        char *to;
        size_t want;
        if (sl->got < hl) {
            to = (char *)sl->head + sl->got;
            want = hl - sl->got;
        } else {
            to = sl->buf + (sl->got - hl);
            want = sl->len - (sl->got - hl);
        }
        ssize_t r = want ? read(s->w[i].from, to, want) : 0;
        if (want && r < 0 && errno == EINTR) continue;
        if (want && r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
        if (want && r <= 0) {
            s->lost[i] = 1;
            return -1;
        }
        sl->got += (size_t)r;
        if (sl->got == hl && want) { /* its length: room for it */
            uint64_t len;
            memcpy(&len, sl->head, sizeof len);
            if (len > sl->cap) {
                char *b = realloc(sl->buf, len);
                if (!b) {
                    s->lost[i] = 1; /* its answer cannot be held: as if the worker were lost */
                    return -1;
                }
                sl->buf = b;
                sl->cap = len;
            }
            sl->len = len;
        }
        if (answered_in_full(sl)) {
            s->outstanding[i]--;
            s->oldest[i] = sl->next;
        }
    }
    return 0;
}

/* Waits up to timeout ms (-1: without end) for any worker's answer, and reads what has come;
 * with want_write >= 0, also for room in that worker's request pipe. Returns 0, or -1 (poll
 * failed). */
static int gather(struct pool_stream *s, int timeout, int want_write)
{
    struct pollfd fds[POOL_MAX + 1];
    int map[POOL_MAX + 1], k = 0;
    for (int i = 0; i < s->n; i++) {
        if (s->lost[i] || s->oldest[i] < 0) continue;
        fds[k] = (struct pollfd){.fd = s->w[i].from, .events = POLLIN};
        map[k++] = i;
    }
    if (want_write >= 0) {
        fds[k] = (struct pollfd){.fd = s->w[want_write].to, .events = POLLOUT};
        map[k++] = -1;
    }
    if (k == 0) return 0;
    int r = poll(fds, (nfds_t)k, timeout);
    if (r < 0) return errno == EINTR ? 0 : -1;
    for (int q = 0; q < k; q++)
        if (map[q] >= 0 && (fds[q].revents & (POLLIN | POLLHUP | POLLERR))) take_in(s, map[q]);
    return 0;
}

/* Makes room for one more job in the ring. Returns 0, or -1 (out of memory). */
static int grow(struct pool_stream *s)
{
    if (s->sent - s->answered < s->cap) return 0;
    long cap = 2 * s->cap;
    struct slot *b = calloc((size_t)cap, sizeof *b);
    if (!b) return -1;
    for (long k = s->answered; k < s->sent; k++) {
        b[k % cap] = *slot_of(s, k);
        *slot_of(s, k) = (struct slot){0};
    }
    for (long k = 0; k < s->cap; k++) /* the spare buffers go */
        free(s->slots[k].buf);
    free(s->slots);
    s->slots = b;
    s->cap = cap;
    return 0;
}

int pool_stream_send(struct pool_stream *s, const void *arg)
{
    gather(s, 0, -1); /* the answers in now: who has the fewest outstanding */
    int best = -1;
    for (int d = 0; d < s->n; d++) {
        int i = (int)((s->sent + d) % s->n);
        if (!s->lost[i] && (best < 0 || s->outstanding[i] < s->outstanding[best])) best = i;
    }
    if (best < 0 || grow(s)) return -1;
    const char *p = arg;
    size_t left = s->arg_size;
    while (left) {
        ssize_t w = write(s->w[best].to, p, left);
        if (w < 0 && errno == EINTR) continue;
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            /* its pipe is full: read answers while waiting, or the worker may wait on us */
            if (gather(s, 100, best)) return -1;
            if (s->stop && *s->stop) return -1;
            continue;
        }
        if (w <= 0) {
            s->lost[best] = 1;
            return -1;
        }
        p += w;
        left -= (size_t)w;
    }
    long k = s->sent++;
    struct slot *sl = slot_of(s, k);
    sl->worker = best;
    sl->next = -1;
    sl->got = sl->len = sl->pos = 0;
    if (s->oldest[best] < 0)
        s->oldest[best] = k;
    else
        slot_of(s, s->newest[best])->next = k;
    s->newest[best] = k;
    s->outstanding[best]++;
    return 0;
}

void pool_stream_stop_on(struct pool_stream *s, volatile sig_atomic_t *stop)
{
    if (s) s->stop = stop;
}

int pool_stream_read(struct pool_stream *s, void *buf, size_t len)
{
    if (s->answered >= s->sent) return -1;
    struct slot *sl = slot_of(s, s->answered);
    /* waits in slices of 0.1 s when it can be stopped, so that a stop (an interrupt) is seen
     * even while a worker hangs (stopped, or stuck in a long run) */
    while (!answered_in_full(sl)) {
        if (s->lost[sl->worker] || (s->stop && *s->stop)) return -1;
        if (gather(s, s->stop ? 100 : -1, -1)) return -1;
    }
    if (len > sl->len - sl->pos) return -1; /* not what the worker answered */
    memcpy(buf, sl->buf + sl->pos, len);
    sl->pos += len;
    return 0;
}

/* An answer buffer larger than this is freed once its answer is taken, not kept for the slot's
 * next job: every slot of the ring would otherwise keep the largest answer it ever held (a
 * run's full history, megabytes), whatever the reader holds. */
#define SLOT_KEEP 65536

void pool_stream_next(struct pool_stream *s)
{
    struct slot *sl = slot_of(s, s->answered);
    if (sl->cap > SLOT_KEEP) {
        free(sl->buf);
        sl->buf = NULL;
        sl->cap = 0;
    }
    s->answered++;
}

size_t pool_stream_held(const struct pool_stream *s)
{
    size_t n = 0;
    for (long k = 0; s && k < s->cap; k++)
        n += s->slots[k].cap;
    return n;
}

void pool_stream_close(struct pool_stream *s)
{
    if (!s) return;
    if (s->stop && *s->stop) /* stopped: a worker may hang (SIGSTOP, a long run); it is ended */
        for (int i = 0; i < s->n; i++)
            kill(s->w[i].pid, SIGKILL);
    reap(s->w, s->n, s->sigpipe);
    for (long k = 0; k < s->cap; k++)
        free(s->slots[k].buf);
    free(s->slots);
    free(s);
}
