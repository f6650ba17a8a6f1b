/* droptest check: gear, rig, campaign and bench-record files validated without running them. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench.h"
#include "fields.h"
#include "gearfile.h"
#include "rigfile.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest check [--] FILE...\n"
    "\n"
    "Validates each file as the verb that reads it would, without running anything, and says\n"
    "every problem at file:line. The kind is told by the file itself:\n"
    "  a .csv file     a bench record (docs/bench.md), read whole: setup lines, header, samples\n"
    "  a Lua file that requires droptest: a campaign, its plan built as --dry-run builds it\n"
    "                  (every call checked, nothing simulated or stored)\n"
    "  another Lua file: a gear file (it returns a table with `strut`) or a rig file (a table\n"
    "                  with `actuator`), every field checked as simulate and run check it\n"
    "\n"
    "  -h, --help   this help\n"
    "\n"
    "Exit codes: 0 every file is good, 2 a file has a problem (or none was given).\n";

/* The whole file at path (NUL-terminated, caller frees), or NULL with err. */
static char *slurp(const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 4096, n = 0, got;
    char *text = malloc(cap);
    while (text && (got = fread(text + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (n + 1 == cap) {
            if (cap > (64u << 20)) break; /* a file that large is no gear file: the readers say */
            char *t = realloc(text, cap *= 2);
            if (!t) free(text);
            text = t;
        }
    }
    fclose(f);
    if (!text) snprintf(err, errlen, "%s: out of memory", path);
    if (text) text[n] = '\0';
    return text;
}

/* The line (from 1) where text gives the field at dotted path (strut.air.pressure): each key
 * "key =" found after its group's line; the deepest found when the last is absent (a missing
 * field: its group's line). 0 when not even the first is found. */
static int field_line(const char *text, const char *dotted)
{
    const char *at = text;
    int found = 0;
    char key[64];
    for (const char *p = dotted; *p;) {
        size_t len = strcspn(p, ".");
        snprintf(key, sizeof key, "%.*s", (int)(len < 63 ? len : 63), p);
        p += len + (p[len] == '.');
        const char *hit = NULL;
        for (const char *q = strstr(at, key); q; q = strstr(q + 1, key)) {
            int starts = q == text || !(q[-1] == '_' || (q[-1] >= 'a' && q[-1] <= 'z'));
            const char *r = q + strlen(key);
            r += strspn(r, " \t");
            if (starts && *r == '=' && r[1] != '=') {
                hit = q;
                break;
            }
        }
        if (!hit) break;
        at = hit;
        found = 1;
    }
    if (!found) return 0;
    int line = 1;
    for (const char *q = text; q < at; q++)
        line += *q == '\n';
    return line;
}

/* A reader's message on stderr, control characters made harmless (a file's bytes may be in it). */
static void say(const char *msg)
{
    char shown[4096];
    fprintf(stderr, "%s\n", fields_term(shown, sizeof shown, msg, 1));
}

/* A reader's message "path: field...: why" with the field's line put after the path. */
static void say_at_line(const char *path, const char *text, const char *msg)
{
    size_t plen = strlen(path);
    if (strncmp(msg, path, plen) != 0 || strncmp(msg + plen, ": ", 2) != 0 ||
        (msg[plen + 2] >= '0' && msg[plen + 2] <= '9')) { /* its own file:line already */
        say(msg);
        return;
    }
    const char *rest = msg + plen + 2, *field = rest;
    char dotted[128];
    if (strncmp(rest, "unknown field '", 15) == 0 || strncmp(rest, "missing field '", 15) == 0)
        field = rest + 15;
    size_t n = strcspn(field, " :='");
    snprintf(dotted, sizeof dotted, "%.*s", (int)(n < 127 ? n : 127), field);
    int line = field_line(text, dotted);
    char shown[2400];
    if (line > 0)
        fprintf(stderr, "%s:%d: %s\n", path, line, fields_term(shown, sizeof shown, rest, 1));
    else
        fprintf(stderr, "%s\n", fields_term(shown, sizeof shown, msg, 1));
}

/* One line of the dry run's stderr as check says it: run's "droptest run: " taken off (the
 * problem at file:line first, as for the other files) and its stack traceback left out (lines
 * of droptest's own Lua half, not the user's); *traceback carries that over lines. */
static void say_campaign_line(char *line, int *traceback)
{
    static const char prefix[] = "droptest run: ";
    if (*traceback && line[0] == '\t') return;
    *traceback = strcmp(line, "stack traceback:\n") == 0;
    if (*traceback) return;
    fputs(strncmp(line, prefix, sizeof prefix - 1) == 0 ? line + sizeof prefix - 1 : line, stderr);
}

/* A campaign: its plan built by `run --dry-run` in a child (whose plan listing is not ours to
 * print), its messages on our stderr (say_campaign_line). Returns 0 good, -1 not. */
static int check_campaign(const char *path)
{
    fflush(stdout);
    fflush(stderr);
    int talk[2];
    if (pipe(talk) != 0) {
        fprintf(stderr, "%s: cannot check: pipe: %s\n", path, strerror(errno));
        return -1;
    }
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "%s: cannot check: fork: %s\n", path, strerror(errno));
        close(talk[0]);
        close(talk[1]);
        return -1;
    }
    if (pid == 0) {
        int fd = open("/dev/null", O_WRONLY);
        if (fd >= 0) dup2(fd, STDOUT_FILENO);
        close(talk[0]);
        dup2(talk[1], STDERR_FILENO);
        close(talk[1]);
        char run[] = "run", dry[] = "--dry-run", db[] = "--db", mem[] = ":memory:";
        /* "-x.lua" is a file to run, not run's options: "./-x.lua" */
        char *script = (char *)path;
        if (path[0] == '-') {
            script = malloc(strlen(path) + 3);
            if (!script) _exit(EXIT_BAD_INPUT);
            strcpy(script, "./");
            strcat(script, path);
        }
        char *args[] = {run, script, dry, db, mem, NULL};
        _exit(verb_run(5, args));
    }
    close(talk[1]);
    FILE *in = fdopen(talk[0], "r");
    if (in) {
        char line[4096];
        int traceback = 0;
        while (fgets(line, sizeof line, in))
            say_campaign_line(line, &traceback);
        fclose(in);
    } else {
        close(talk[0]);
    }
    int status;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
}

/* fields_load's reader that only tells a rig's table (it has `actuator`) from a gear's. */
static int table_kind(lua_State *L, int idx, const char *source, void *out, char *err,
                      size_t errlen)
{
    (void)source, (void)err, (void)errlen;
    *(int *)out = lua_istable(L, idx) && lua_getfield(L, idx, "actuator") == LUA_TTABLE;
    return 0;
}

/* Whether a Lua file's text requires the droptest library (a campaign). */
static int requires_droptest(const char *text)
{
    for (const char *q = strstr(text, "require"); q; q = strstr(q + 1, "require")) {
        const char *r = q + 7;
        r += strspn(r, " \t(");
        if ((*r == '"' || *r == '\'') && strncmp(r + 1, "droptest", 8) == 0) return 1;
    }
    return 0;
}

static int check_file(const char *path)
{
    char err[4096];
    size_t len = strlen(path);
    if (len > 4 && strcmp(path + len - 4, ".csv") == 0) {
        struct bench_record r = {0};
        int rc = bench_record_read(&r, path, err, sizeof err);
        bench_record_free(&r);
        if (rc)
            say(err);
        else
            printf("%s: a bench record, good\n", path);
        return rc;
    }
    char *text = slurp(path, err, sizeof err);
    if (!text) {
        say(err);
        return -1;
    }
    int rc, is_rig = 0;
    if (requires_droptest(text)) {
        rc = check_campaign(path);
        if (rc == 0) printf("%s: a campaign, good\n", path);
    } else if ((rc = fields_load(path, table_kind, &is_rig, err, sizeof err)) != 0) {
        say(err); /* the file's own Lua error, at its line */
    } else if (is_rig) {
        struct rig r = {0};
        rc = rigfile_load(path, &r, err, sizeof err);
        if (rc)
            say_at_line(path, text, err);
        else
            printf("%s: a rig file, good\n", path);
        if (rc == 0) rig_free(&r);
    } else {
        struct gear g;
        rc = gearfile_load(path, &g, err, sizeof err);
        if (rc)
            say_at_line(path, text, err);
        else
            printf("%s: a gear file, good\n", path);
        if (rc == 0) gear_free(&g);
    }
    free(text);
    return rc;
}

int verb_check(int argc, char **argv)
{
    int files = 0, bad = 0, first = 1, last = argc; /* the files: argv[first, argc) */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0) { /* the rest are files, "-x.lua" among them */
            last = i;
            break;
        }
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            fputs(usage, stdout);
            return EXIT_OK;
        }
        if (argv[i][0] == '-' && argv[i][1]) {
            static const struct option none[] = {{"help", no_argument, NULL, 'h'},
                                                 {NULL, 0, NULL, 0}};
            return verb_unknown_option("check", argv[i], none, usage);
        }
    }
    for (int i = first; i < argc; i++) {
        if (i == last) continue;
        files++;
        bad += check_file(argv[i]) != 0;
    }
    if (files == 0) {
        fprintf(stderr, "droptest check: no file given\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    if (bad) fprintf(stderr, "droptest check: %d of %d files with problems\n", bad, files);
    return bad ? EXIT_BAD_INPUT : EXIT_OK;
}
