/* droptest merge: brings the stores of a campaign's shards into one store (docs/cli.md). */
#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "campaign.h"
#include "fields.h"
#include "merge.h"
#include "store.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest merge --db OUT.db SHARD.db...\n"
    "\n"
    "Brings the stores of a campaign's shards (droptest run CAMPAIGN.lua --shard K/N --db\n"
    "SHARD.db) into OUT, made when absent: gears and rigs found again by their hash, runs\n"
    "with their metrics, histories and verdicts under new ids in the plan's order, then the\n"
    "campaign's comparisons and error criteria judged over every run. A run OUT holds already\n"
    "(by its plan key) is not taken twice: merging a shard again adds nothing, and shards\n"
    "merged later join the same campaign. Shards of another script or of other --param\n"
    "values are refused. OUT is written whole or not at all (a temporary copy beside it,\n"
    "renamed over it at the end); no other process may write OUT meanwhile.\n"
    "\n"
    "  --db FILE    the merged store\n"
    "  -h, --help   this help\n"
    "\n"
    "Exit codes: 0 the plan covered and every criterion passed, 1 a criterion failed, 2 bad\n"
    "arguments or input (OUT untouched), 3 runs failed, or shards or runs are missing (the\n"
    "campaign is then not completed), 130 interrupted by SIGINT, 143 by SIGTERM (OUT\n"
    "untouched).\n";

/* One shard on the command line, as read. */
struct shard {
    const char *path;
    struct merge_shard sh;
    int k, n;
    cJSON *rest; /* its parameters without --shard */
};

/* "K/N" into *k and *n. Returns 0, or -1. */
static int parse_spec(const char *text, int *k, int *n)
{
    char tail;
    return text && sscanf(text, "%d/%d%c", k, n, &tail) == 2 && *k >= 1 && *k <= *n ? 0 : -1;
}

/* Says how two parameter sets differ (the first key of a's that b lacks or holds otherwise, or
 * b's that a lacks) into why. */
static void param_difference(const cJSON *a, const cJSON *b, const char *a_file, const char *b_file,
                             char *why, size_t n)
{
    const cJSON *p;
    cJSON_ArrayForEach(p, a)
    {
        const cJSON *q = cJSON_GetObjectItemCaseSensitive(b, p->string);
        if (!q || !cJSON_Compare(p, q, 1)) {
            const char *opt = p->string[0] == '-' ? "" : "--param ";
            const char *sep = p->string[0] == '-' ? " " : "=";
            if (q && cJSON_IsString(q))
                snprintf(why, n, "%s was run with %s%s%s%s where %s was run with %s%s%s%s", a_file,
                         opt, p->string, sep, cJSON_IsString(p) ? p->valuestring : "?", b_file, opt,
                         p->string, sep, q->valuestring);
            else
                snprintf(why, n, "%s was run with %s%s%s%s, %s without it", a_file, opt, p->string,
                         sep, cJSON_IsString(p) ? p->valuestring : "?", b_file);
            return;
        }
    }
    cJSON_ArrayForEach(p, b)
    {
        if (!cJSON_GetObjectItemCaseSensitive(a, p->string)) {
            param_difference(b, a, b_file, a_file, why, n);
            return;
        }
    }
    snprintf(why, n, "%s and %s differ in their parameters", a_file, b_file);
}

/* Reads every shard's campaign and checks they are parts of one: same name, script, split
 * and parameters. Returns 0, or -1 with err. */
static int read_shards(struct store *s, struct shard *sh, int n, char *err, size_t errlen)
{
    for (int i = 0; i < n; i++) {
        int rc = merge_read_shard(s, sh[i].path, &sh[i].sh, err, errlen);
        if (rc < 0) return -1;
        if (rc == 0) {
            snprintf(err, errlen, "%s: holds no campaign run with --shard", sh[i].path);
            return -1;
        }
        sh[i].rest = cJSON_Parse(sh[i].sh.parameters);
        const cJSON *spec = cJSON_GetObjectItemCaseSensitive(sh[i].rest, "--shard");
        if (!sh[i].rest || parse_spec(cJSON_GetStringValue(spec), &sh[i].k, &sh[i].n) ||
            !cJSON_IsString(cJSON_GetObjectItemCaseSensitive(sh[i].rest, "--shard-plan"))) {
            snprintf(err, errlen, "%s: campaign %lld: its --shard parameters do not read (%.80s)",
                     sh[i].path, (long long)sh[i].sh.campaign_id, sh[i].sh.parameters);
            return -1;
        }
        cJSON_DeleteItemFromObjectCaseSensitive(sh[i].rest, "--shard");
        const struct shard *a = &sh[0], *b = &sh[i];
        char why[1200];
        if (strcmp(a->sh.name, b->sh.name) != 0 || strcmp(a->sh.sha256, b->sh.sha256) != 0) {
            snprintf(
                err, errlen,
                "%s: a shard of campaign '%s' (script sha256 %.12s...), not of '%s' (%.12s...) "
                "as %s",
                b->path, b->sh.name, b->sh.sha256, a->sh.name, a->sh.sha256, a->path);
            return -1;
        }
        if (a->n != b->n) {
            snprintf(err, errlen, "%s: shard %d/%d, where %s is shard %d/%d: not one split",
                     b->path, b->k, b->n, a->path, a->k, a->n);
            return -1;
        }
        if (!cJSON_Compare(a->rest, b->rest, 1)) {
            param_difference(b->rest, a->rest, b->path, a->path, why, sizeof why);
            snprintf(err, errlen, "%s: not a shard of the same campaign: %s", b->path, why);
            return -1;
        }
    }
    return 0;
}

/* The merged campaign of OUT that these shards continue, when there is one. */
struct found {
    const cJSON *rest;
    int64_t id;
    cJSON *params; /* its parameters */
};

static int same_campaign(void *user, int64_t id, const char *parameters)
{
    struct found *f = user;
    cJSON *p = cJSON_Parse(parameters), *rest = cJSON_Duplicate(p, 1);
    cJSON_DeleteItemFromObjectCaseSensitive(rest, "--shards");
    cJSON_DeleteItemFromObjectCaseSensitive(rest, "--merged");
    int same = p && cJSON_Compare(rest, f->rest, 1);
    cJSON_Delete(rest);
    if (!same) {
        cJSON_Delete(p);
        return 0;
    }
    f->id = id;
    f->params = p;
    return 1;
}

/* Which of shards 1..n were merged, as "1-3,5" ranges, from and into have[]. */
static void ranges(const unsigned char *have, int n, int want, char *out, size_t len)
{
    size_t at = 0;
    out[0] = '\0';
    for (int i = 1; i <= n && at < len; i++) {
        if (have[i] != want || (i > 1 && have[i - 1] == want)) continue;
        int j = i;
        while (j < n && have[j + 1] == want)
            j++;
        int w = j > i ? snprintf(out + at, len - at, "%s%d-%d", at ? "," : "", i, j)
                      : snprintf(out + at, len - at, "%s%d", at ? "," : "", i);
        at += w > 0 ? (size_t)w : 0;
    }
}

static void read_ranges(const char *text, unsigned char *have, int n)
{
    while (text && *text) {
        char *end;
        long a = strtol(text, &end, 10), b = a;
        if (end == text) return;
        if (*end == '-') b = strtol(end + 1, &end, 10);
        for (long i = a; i <= b && i <= n; i++)
            if (i >= 1) have[i] = 1;
        text = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') return;
    }
}

static int count_verdict(void *user, const struct store_verdict_row *v)
{
    long long *c = user;
    c[v->passed ? 0 : 1]++;
    return 0;
}

/* What the merge made of the campaign: its status and summary. */
struct outcome {
    int64_t id;
    long long staged, planned, measured, failed, verdicts[2];
    long long plan_runs, plan_measured;
    int covered;
    char shards_missing[512];
};

/* The merge into the store at tmp (a copy of OUT, or new). Returns 0, or -1 with err. */
static int merge_into(struct store *s, struct shard *sh, int n, struct outcome *o, char *err,
                      size_t errlen)
{
    if (read_shards(s, sh, n, err, errlen) || merge_prepare(s, err, errlen)) return -1;
    int N = sh[0].n;
    struct found f = {.rest = sh[0].rest};
    if (merge_each_merged(s, sh[0].sh.name, sh[0].sh.sha256, same_campaign, &f, err, errlen) < 0)
        return -1;
    unsigned char *have = calloc((size_t)N + 2, 1);
    char *merged = NULL;
    cJSON *params = f.params ? f.params : cJSON_Duplicate(sh[0].rest, 1);
    int rc = -1;
    if (!have || !params) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    if (f.params) {
        const cJSON *was = cJSON_GetObjectItemCaseSensitive(f.params, "--shards");
        if (!cJSON_IsString(was) || atoi(was->valuestring) != N) {
            snprintf(err, errlen,
                     "%s: holds campaign %lld of '%s' merged from %s shards; these are of %d",
                     store_path(s), (long long)f.id, sh[0].sh.name,
                     cJSON_IsString(was) ? was->valuestring : "?", N);
            goto out;
        }
        read_ranges(cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(f.params, "--merged")),
                    have, N);
        o->id = f.id;
    } else {
        char text[32];
        snprintf(text, sizeof text, "%d", N);
        cJSON_AddStringToObject(params, "--shards", text);
        char *json = cJSON_PrintUnformatted(params);
        int bad = !json || store_campaign_begin(s, sh[0].sh.name, sh[0].sh.script, json, &o->id,
                                                err, errlen);
        cJSON_free(json);
        if (bad) goto out;
    }

    for (int i = 0; i < n; i++) {
        long long staged;
        if (merge_stage(s, i + 1, sh[i].path, sh[i].sh.campaign_id, o->id, &staged, err, errlen))
            goto out;
        o->staged += staged;
        have[sh[i].k] = 1;
    }
    if (merge_number(s, err, errlen)) goto out;
    for (int i = 0; i < n; i += MERGE_GROUP) { /* MERGE_GROUP shards a transaction */
        const char *paths[MERGE_GROUP];
        int64_t campaigns[MERGE_GROUP];
        int g = n - i < MERGE_GROUP ? n - i : MERGE_GROUP;
        for (int j = 0; j < g; j++) {
            paths[j] = sh[i + j].path;
            campaigns[j] = sh[i + j].sh.campaign_id;
        }
        if (merge_copy(s, i + 1, g, paths, campaigns, o->id, err, errlen)) goto out;
    }

    const char *plan =
        cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(sh[0].rest, "--shard-plan"));
    cJSON *pj = cJSON_Parse(plan);
    o->plan_runs = (long long)cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(pj, "runs"));
    o->plan_measured =
        (long long)cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(pj, "measured"));
    cJSON_Delete(pj);
    struct merge_counts c;
    if (merge_unjudge(s, o->id, err, errlen) || campaign_judge(s, o->id, plan, err, errlen) ||
        merge_count(s, o->id, &c, err, errlen) ||
        store_each_verdict(s, o->id, count_verdict, o->verdicts, err, errlen))
        goto out;
    o->planned = c.planned;
    o->measured = c.measured;
    o->failed = c.failed;

    /* every merged shard said, however scattered: at most "K," a shard */
    size_t merged_len = (size_t)N * 9 + 16;
    merged = malloc(merged_len);
    if (!merged) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    ranges(have, N, 1, merged, merged_len);
    ranges(have, N, 0, o->shards_missing, sizeof o->shards_missing);
    o->covered =
        !*o->shards_missing && o->planned == o->plan_runs && o->measured == o->plan_measured;
    cJSON_DeleteItemFromObjectCaseSensitive(params, "--merged");
    cJSON_AddStringToObject(params, "--merged", merged);
    char *json = cJSON_PrintUnformatted(params), message[1024];
    int bad = !json || merge_set_parameters(s, o->id, json, err, errlen);
    cJSON_free(json);
    if (bad) goto out;
    if (*o->shards_missing)
        snprintf(message, sizeof message,
                 "merged shards %.300s of %d: shards %.300s missing, %lld of the plan's %lld runs",
                 merged, N, o->shards_missing, o->plan_runs - o->planned, o->plan_runs);
    else
        snprintf(
            message, sizeof message,
            "merged shards %.300s of %d: %lld of the plan's %lld runs missing (a shard that did "
            "not finish: droptest run --shard K/%d --resume, then merge it again)",
            merged, N, o->plan_runs - o->planned, o->plan_runs, N);
    rc = store_campaign_end(s, o->id, o->covered ? "completed" : "interrupted",
                            o->covered ? NULL : message, err, errlen) ||
                 merge_finish(s, err, errlen)
             ? -1
             : 0;
out:
    free(have);
    free(merged);
    cJSON_Delete(params);
    return rc;
}

/* The temporary file and its -wal and -shm while a merge writes it, for on_signal. */
static char temp_files[3][4210];

/* SIGINT, SIGTERM: the temporary files go, OUT stays as it was (only unlink and _exit here,
 * both async-signal-safe). */
static void on_signal(int sig)
{
    for (int i = 0; i < 3; i++)
        if (temp_files[i][0]) unlink(temp_files[i]);
    static const char msg[] = "droptest merge: interrupted: the output is untouched\n";
    ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)w;
    _exit(128 + sig);
}

static void remove_temp(const char *tmp)
{
    char side[4210];
    unlink(tmp);
    snprintf(side, sizeof side, "%s-wal", tmp);
    unlink(side);
    snprintf(side, sizeof side, "%s-shm", tmp);
    unlink(side);
}

/* The temporary file's descriptor, locked (flock) while this merge writes it: a merge that
 * was killed (SIGKILL, where no handler runs) left its copy unlocked. */
static int temp_fd = -1;

/* Removes what merges into out that were killed left beside it: the hidden copies
 * .NAME.merge-XXXXXX (with their -wal and -shm) that no merge holds locked. */
static void remove_leftovers(const char *out)
{
    const char *slash = strrchr(out, '/');
    int dir = slash ? (int)(slash - out + 1) : 0;
    char folder[4100], prefix[4100], path[4100];
    if ((size_t)snprintf(folder, sizeof folder, "%.*s", dir ? dir : 1, dir ? out : ".") >=
            sizeof folder ||
        (size_t)snprintf(prefix, sizeof prefix, ".%s.merge-", out + dir) >= sizeof prefix)
        return;
    DIR *d = opendir(folder);
    if (!d) return;
    size_t plen = strlen(prefix);
    struct dirent *e;
    while ((e = readdir(d))) {
        if (strncmp(e->d_name, prefix, plen) != 0 || strlen(e->d_name) != plen + 6) continue;
        if ((size_t)snprintf(path, sizeof path, "%.*s%s", dir, out, e->d_name) >= sizeof path)
            continue;
        int fd = open(path, O_RDWR | O_NOFOLLOW | O_CLOEXEC);
        struct stat st;
        if (fd < 0) continue;
        if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && flock(fd, LOCK_EX | LOCK_NB) == 0) {
            remove_temp(path);
            fprintf(stderr, "droptest merge: removed %s, the copy a merge that was killed left\n",
                    path);
        }
        close(fd);
    }
    closedir(d);
}

/* A fresh empty file beside out into tmp (a hidden .NAME.merge-XXXXXX), locked in temp_fd.
 * Returns 0, or -1. */
static int make_temp(const char *out, char *tmp, size_t len, char *err, size_t errlen)
{
    const char *slash = strrchr(out, '/');
    int dir = slash ? (int)(slash - out + 1) : 0;
    if ((size_t)snprintf(tmp, len, "%.*s.%s.merge-XXXXXX", dir, out, out + dir) >= len) {
        snprintf(err, errlen, "%s: the name is too long", out);
        return -1;
    }
    remove_leftovers(out);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        snprintf(err, errlen, "%s: cannot make a temporary file beside it: %s", out,
                 strerror(errno));
        return -1;
    }
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        snprintf(err, errlen, "%.4000s: cannot lock it: %s", tmp, strerror(errno));
        close(fd);
        unlink(tmp);
        return -1;
    }
    temp_fd = fd;
    return 0;
}

/* Flushes the file at path to disk (the merge wrote it without syncs). Returns 0, or -1. */
static int sync_file(const char *path)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0) return -1;
    int rc = fsync(fd);
    close(fd);
    return rc;
}

/* Whether path is a file with something in it. */
static int nonempty(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && st.st_size > 0;
}

/* The whole merge. Returns the exit code. */
static int merge(const char *out, struct shard *sh, int n)
{
    char err[4096], tmp[4200];
    struct stat st_out;
    int have_out = lstat(out, &st_out) == 0;
    if (have_out && !S_ISREG(st_out.st_mode)) { /* renamed over, a link or a FIFO would go */
        fprintf(stderr,
                "droptest merge: %s: not a regular file (%s): a results store is a SQLite "
                "file; name the file itself\n",
                out,
                S_ISLNK(st_out.st_mode)   ? "a symbolic link"
                : S_ISDIR(st_out.st_mode) ? "a directory"
                                          : "a FIFO or a device");
        return EXIT_BAD_INPUT;
    }
    if (have_out && access(out, W_OK) != 0) { /* the rename would replace what may not be written */
        fprintf(stderr, "droptest merge: %s: cannot write it: %s; it is untouched\n", out,
                strerror(errno));
        return EXIT_BAD_INPUT;
    }
    for (int i = 0; i < n; i++) { /* each a droptest store this program reads, not OUT */
        struct store *s;
        struct stat st;
        if (have_out && stat(sh[i].path, &st) == 0 && st.st_dev == st_out.st_dev &&
            st.st_ino == st_out.st_ino) {
            fprintf(stderr, "droptest merge: %s: is the output (--db %s)\n", sh[i].path, out);
            return EXIT_BAD_INPUT;
        }
        if (store_open(&s, sh[i].path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
            fprintf(stderr, "droptest merge: %s\n", err);
            return EXIT_BAD_INPUT;
        }
        store_close(s);
    }
    if (make_temp(out, tmp, sizeof tmp, err, sizeof err)) {
        fprintf(stderr, "droptest merge: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    snprintf(temp_files[0], sizeof temp_files[0], "%s", tmp);
    snprintf(temp_files[1], sizeof temp_files[1], "%s-wal", tmp);
    snprintf(temp_files[2], sizeof temp_files[2], "%s-shm", tmp);
    verb_catch_signals(on_signal);
    mode_t mask = umask(0); /* OUT's mode, or a new file's */
    umask(mask);
    mode_t mode = have_out ? st_out.st_mode & 07777 : 0666 & ~mask;
    struct store *s = NULL;
    int rc = 0;
    char wal[4210], shm[4210];
    snprintf(wal, sizeof wal, "%s-wal", out);
    snprintf(shm, sizeof shm, "%s-shm", out);
    if (have_out) { /* the merge works on a copy of it */
        int sides = access(wal, F_OK) == 0 || access(shm, F_OK) == 0;
        rc = store_open(&s, out, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err) ||
             merge_snapshot(s, tmp, err, sizeof err);
        store_close(s);
        s = NULL;
        if (!sides && !nonempty(wal)) { /* what the reading left beside OUT, empty */
            unlink(wal);
            unlink(shm);
        }
    } else
        rc = merge_new_file(tmp, err, sizeof err);
    struct outcome o;
    memset(&o, 0, sizeof o);
    if (rc == 0) rc = store_open(&s, tmp, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err);
    if (rc == 0) rc = merge_into(s, sh, n, &o, err, sizeof err);
    store_close(s);
    if (rc == 0 && (chmod(tmp, mode) != 0 || sync_file(tmp) != 0)) {
        snprintf(err, sizeof err, "%.1000s: cannot set its mode or flush it: %s", tmp,
                 strerror(errno));
        rc = -1;
    }
    if (rc == 0 && nonempty(wal)) {
        snprintf(err, sizeof err,
                 "%.1000s: another process has it open (%.1000s holds commits); "
                 "close it and merge again",
                 out, wal);
        rc = -1;
    }
    struct stat st_now; /* OUT as the merge found it: not written, replaced nor made meanwhile */
    int have_now = lstat(out, &st_now) == 0;
    if (rc == 0 &&
        (have_now != have_out ||
         (have_out &&
          (st_now.st_dev != st_out.st_dev || st_now.st_ino != st_out.st_ino ||
           st_now.st_size != st_out.st_size || st_now.st_mtim.tv_sec != st_out.st_mtim.tv_sec ||
           st_now.st_mtim.tv_nsec != st_out.st_mtim.tv_nsec)))) {
        snprintf(err, sizeof err,
                 "%.1000s: %s while the merge ran (another process wrote it): merge again", out,
                 have_out ? (have_now ? "changed" : "removed") : "made");
        rc = -1;
    }
    sigset_t block, old; /* the rename is the end: no signal between it and forgetting tmp */
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigprocmask(SIG_BLOCK, &block, &old);
    if (rc == 0 && rename(tmp, out) != 0) {
        snprintf(err, sizeof err, "%s: cannot replace it: %s", out, strerror(errno));
        rc = -1;
    }
    if (rc) remove_temp(tmp);
    memset(temp_files, 0, sizeof temp_files);
    close(temp_fd); /* its lock with it */
    temp_fd = -1;
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    sigprocmask(SIG_SETMASK, &old, NULL);
    if (rc) {
        fprintf(stderr, "droptest merge: %s; %s is untouched\n", err, out);
        return EXIT_BAD_INPUT;
    }
    char shown[300];
    fields_term(shown, sizeof shown, sh[0].sh.name, 0);
    printf("campaign %s: %lld runs new in %s (campaign %lld): %lld of the plan's %lld runs "
           "(%lld failed), %lld of %lld measured; criteria: %lld passed, %lld failed\n",
           shown, o.staged, out, (long long)o.id, o.planned, o.plan_runs, o.failed, o.measured,
           o.plan_measured, o.verdicts[0], o.verdicts[1]);
    if (!o.covered) {
        if (*o.shards_missing)
            fprintf(stderr,
                    "droptest merge: shards %s of %d missing: the campaign is not "
                    "completed\n",
                    o.shards_missing, sh[0].n);
        fprintf(stderr,
                "droptest merge: %lld of the plan's %lld runs missing: the campaign is "
                "not completed\n",
                o.plan_runs - o.planned, o.plan_runs);
        return CAMPAIGN_RUNS_FAILED;
    }
    if (o.failed) return CAMPAIGN_RUNS_FAILED;
    return o.verdicts[1] ? CAMPAIGN_CRITERION_FAILED : EXIT_OK;
}

int verb_merge(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"db", required_argument, NULL, 'd'}, {"help", no_argument, NULL, 'h'}, {NULL, 0, NULL, 0}};
    const char *out = NULL;
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': out = optarg; break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default:
            fprintf(stderr, "droptest merge: unknown or incomplete option '%s'\n%s",
                    argv[optind - 1], usage);
            return EXIT_BAD_INPUT;
        }
    }
    if (!out || !*out || optind >= argc) {
        fprintf(stderr, "droptest merge: expected --db OUT.db and at least one shard's store\n%s",
                usage);
        return EXIT_BAD_INPUT;
    }
    int n = argc - optind;
    struct shard *sh = calloc((size_t)n, sizeof *sh);
    if (!sh) {
        fprintf(stderr, "droptest merge: out of memory\n");
        return EXIT_BAD_INPUT;
    }
    for (int i = 0; i < n; i++)
        sh[i].path = argv[optind + i];
    int code = merge(out, sh, n);
    for (int i = 0; i < n; i++) {
        merge_shard_free(&sh[i].sh);
        cJSON_Delete(sh[i].rest);
    }
    free(sh);
    return code;
}
