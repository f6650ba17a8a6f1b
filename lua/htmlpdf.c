#define _XOPEN_SOURCE 700 /* nftw, mkdtemp, realpath */
#include "htmlpdf.h"

#include <sys/stat.h>
#include <sys/wait.h>

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <ftw.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* How long the browser may print, in seconds: $DROPTEST_PDF_TIMEOUT, else this (a report of
 * some hundred conditions prints in well under a minute; a browser that hangs must not hang
 * droptest, a job on a cluster above all). */
#define PDF_TIMEOUT_DEFAULT 120.0

static double pdf_timeout(void)
{
    const char *env = getenv("DROPTEST_PDF_TIMEOUT");
    char *end;
    double t = env && *env ? strtod(env, &end) : 0;
    return env && *env && *end == '\0' && t > 0 && t <= 86400 ? t : PDF_TIMEOUT_DEFAULT;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The browser: $DROPTEST_CHROMIUM, or the first of chromium, chromium-browser on PATH (Debian
 * names it chromium). Returns 0 and its path in out, or -1. */
static int find_browser(char *out, size_t n)
{
    const char *env = getenv("DROPTEST_CHROMIUM");
    if (env && *env) {
        snprintf(out, n, "%s", env);
        return access(out, X_OK) == 0 ? 0 : -1;
    }
    static const char *const names[] = {"chromium", "chromium-browser"};
    const char *path = getenv("PATH");
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        for (const char *p = path && *path ? path : "/usr/bin:/bin"; *p;) {
            size_t len = strcspn(p, ":");
            snprintf(out, n, "%.*s/%s", (int)len, len ? p : ".", names[k]);
            if (access(out, X_OK) == 0) return 0;
            p += len;
            if (*p == ':') p++;
        }
    }
    return -1;
}

static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    remove(path);
    return 0;
}

/* Whether the file begins as a PDF does. */
static int is_pdf(const char *path)
{
    FILE *f = fopen(path, "rb");
    char head[5] = {0};
    int ok = f && fread(head, 1, sizeof head, f) == sizeof head && memcmp(head, "%PDF-", 5) == 0;
    if (f) fclose(f);
    return ok;
}

/* While the browser prints: the signal that asked droptest to stop, passed on to it. */
static volatile sig_atomic_t stop_signal;
static volatile pid_t printing;

static void on_stop(int sig)
{
    stop_signal = sig;
    if (printing > 0) kill(-printing, SIGTERM); /* the browser's group: its renderers too */
}

int htmlpdf_print(const char *html, const char *pdf, int *interrupted, char *err, size_t errlen)
{
    *interrupted = 0;
    char browser[PATH_MAX], abs[PATH_MAX];
    if (find_browser(browser, sizeof browser)) {
        const char *env = getenv("DROPTEST_CHROMIUM");
        if (env && *env)
            snprintf(err, errlen, "--format pdf: DROPTEST_CHROMIUM=%s is not an executable browser",
                     env);
        else
            snprintf(err, errlen,
                     "--format pdf prints the HTML report with headless Chromium, and neither "
                     "chromium nor chromium-browser is on PATH: install it (apt-get install "
                     "chromium), set DROPTEST_CHROMIUM to its path, or use --format html and "
                     "print that from a browser");
        return -1;
    }
    if (!realpath(html, abs)) {
        snprintf(err, errlen, "%s: %s", html, strerror(errno));
        return -1;
    }
    const char *tmp = getenv("TMPDIR");
    char profile[PATH_MAX];
    snprintf(profile, sizeof profile, "%s/droptest-chromium-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(profile)) {
        snprintf(err, errlen, "%s: cannot make the browser's profile folder: %s", profile,
                 strerror(errno));
        return -1;
    }
    char a_profile[PATH_MAX + 32], a_pdf[PATH_MAX + 32], url[PATH_MAX + 16];
    snprintf(a_profile, sizeof a_profile, "--user-data-dir=%s", profile);
    snprintf(a_pdf, sizeof a_pdf, "--print-to-pdf=%s", pdf);
    snprintf(url, sizeof url, "file://%s", abs);
    char *const argv[] = {browser,
                          "--headless",
                          "--no-sandbox",
                          "--disable-gpu",
                          "--no-first-run",
                          "--no-pdf-header-footer",
                          "--print-to-pdf-no-header", /* its name before Chromium 120 */
                          a_profile,
                          a_pdf,
                          url,
                          NULL};
    fflush(NULL);
    /* Ctrl-C or a SIGTERM stops the browser, and droptest after it has removed its folders */
    struct sigaction sa = {.sa_handler = on_stop}, old_int, old_term;
    sigemptyset(&sa.sa_mask);
    stop_signal = 0;
    printing = 0;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    pid_t pid = fork();
    if (pid == 0) {
        setpgid(0, 0); /* a group of its own, stopped whole at a signal or the time limit */
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        int null = open("/dev/null", O_RDWR);
        if (null >= 0) {
            dup2(null, STDIN_FILENO);
            dup2(null, STDOUT_FILENO);
            dup2(null, STDERR_FILENO);
        }
        execv(browser, argv);
        _exit(127);
    }
    int status = 0, timed_out = 0;
    double limit = pdf_timeout();
    if (pid > 0) {
        setpgid(pid, pid); /* as the child does, whichever runs first */
        printing = pid;
        if (stop_signal) kill(-pid, SIGTERM); /* a signal before it was known */
        double deadline = now() + limit;
        for (;;) { /* exited, not yet reaped: its pid, and so its group's, not reused */
            siginfo_t info = {0};
            int w = waitid(P_PID, (id_t)pid, &info, WEXITED | WNOHANG | WNOWAIT);
            if ((w == 0 && info.si_pid == pid) || (w < 0 && errno != EINTR)) break;
            if (!timed_out && now() > deadline) {
                timed_out = 1;
                kill(-pid, SIGKILL);
            }
            nanosleep(&(struct timespec){0, 20 * 1000 * 1000}, NULL);
        }
        kill(-pid, SIGKILL); /* what the browser left running in its group */
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
            ;
    }
    printing = 0;
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    nftw(profile, remove_one, 16, FTW_DEPTH | FTW_PHYS);
    if (stop_signal) {
        *interrupted = stop_signal;
        snprintf(err, errlen, "--format pdf: interrupted by %s; no PDF written",
                 stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
        remove(pdf);
        return -1;
    }
    if (pid < 0) {
        snprintf(err, errlen, "--format pdf: cannot start %s: %s", browser, strerror(errno));
        return -1;
    }
    if (timed_out) {
        snprintf(err, errlen,
                 "--format pdf: %s did not finish within %g s and was stopped; no PDF written "
                 "(DROPTEST_PDF_TIMEOUT=SECONDS gives it longer)",
                 browser, limit);
        remove(pdf);
        return -1;
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !is_pdf(pdf)) {
        char how[64];
        if (WIFSIGNALED(status))
            snprintf(how, sizeof how, "was killed by signal %d", WTERMSIG(status));
        else
            snprintf(how, sizeof how, "exited with status %d", WEXITSTATUS(status));
        snprintf(err, errlen, "--format pdf: %s %s%s", browser, how,
                 WIFEXITED(status) && WEXITSTATUS(status) == 0 ? " and wrote no PDF" : "");
        remove(pdf);
        return -1;
    }
    return 0;
}
