#include "progress.h"

#include <stdio.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void progress_begin(struct progress *p, int on, const char *what, int total)
{
    *p = (struct progress){.on = on, .what = what, .total = total, .t0 = seconds(), .shown = -1.0};
}

/* The line of the last update. */
static void show(struct progress *p, double t)
{
    const char *sep = *p->extra ? ", " : "";
    p->shown = t;
    p->printed = 1;
    p->pending = 0;
    if (!p->what) { /* a line of its own, cut at the terminal's width so that \r rewrites it */
        struct winsize ws;
        int width = ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 3
                        ? ws.ws_col - 3
                        : (int)sizeof p->extra;
        fprintf(stderr, "\r  %.*s\033[K", width, p->extra);
    } else if (p->total > 0) {
        double el = t - p->t0, eta = p->done ? el / p->done * (p->total - p->done) : 0.0;
        fprintf(stderr, "\r  %d / %d %s%s%s, ETA %.0f s   ", p->done, p->total, p->what, sep,
                p->extra, eta);
    } else {
        fprintf(stderr, "\r  %d %s%s%s   ", p->done, p->what, sep, p->extra);
    }
    fflush(stderr);
}

void progress_update(struct progress *p, int done, const char *extra)
{
    if (!p->on) return;
    p->done = done;
    snprintf(p->extra, sizeof p->extra, "%s", extra ? extra : "");
    p->pending = 1;
    double t = seconds();
    if (!p->printed || t - p->shown >= 0.1 || (p->total > 0 && done >= p->total)) show(p, t);
}

void progress_text(struct progress *p, const char *line)
{
    if (!p->on) return;
    snprintf(p->extra, sizeof p->extra, "%s", line);
    p->what = NULL;
    p->pending = 1;
    double t = seconds();
    if (!p->printed || t - p->shown >= 0.1) show(p, t);
}

void progress_clear(struct progress *p)
{
    if (!p->on || !p->printed) return;
    fputs("\r\033[K", stderr); /* back to the line's start, the line erased */
    p->printed = 0;            /* the next update draws it again */
}

void progress_end(struct progress *p)
{
    if (!p->on) return;
    if (p->pending) show(p, seconds()); /* where the phase ended, not a line a moment old */
    if (p->printed) fputc('\n', stderr);
    p->printed = 0;
}

void progress_report(void *user, int done, int total)
{
    struct progress *p = user;
    if (done == total) { /* the end */
        if (done) progress_update(p, done, "written");
        progress_end(p);
        return;
    }
    progress_update(p, done, NULL);
}
