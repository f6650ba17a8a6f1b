/* droptest slurm: a campaign in shards on a Slurm cluster (docs/cluster.md). Writes a job
 * array script (one task a shard, run on the node's local disk and copied beside the store
 * when done) and a merge script, and submits both with sbatch, the merge after the array. */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "campaign.h"
#include "host.h"
#include "outfile.h"
#include "store.h"
#include "verbs.h"

/* The most shards: Slurm's own limit on an array (MaxArraySize, 1001 by default) is lower on
 * most clusters, and sbatch says so. */
#define SLURM_MAX_SHARDS 100000

static const char usage[] =
    "usage: droptest slurm CAMPAIGN.lua --shards N [--db FILE] [--partition P] [--time T]\n"
    "                      [--param k=v ...] [--history KEEP] [--only LIST] [--dry-run]\n"
    "                      [-- SBATCH-OPTIONS...]\n"
    "\n"
    "Runs a campaign in N shards on a Slurm cluster: a job array of N tasks, each running one\n"
    "shard (droptest run --shard K/N) on the node's local disk ($TMPDIR, else /tmp) and\n"
    "copying its store to FILE.shards/shard_K_of_N.db when done, and a merge job that runs\n"
    "once every task ended well and merges the shards into FILE (droptest merge). The job\n"
    "scripts and the tasks' logs are written in FILE.shards/ too. docs/cluster.md.\n"
    "\n"
    "  --shards N             the number of shards, 1 to 100000 (Slurm's MaxArraySize\n"
    "                         may allow fewer)\n"
    "  --db FILE              the merged store, in a folder every node sees (default\n"
    "                         droptest.db)\n"
    "  --partition P          the Slurm partition of both jobs\n"
    "  --time T               each job's time limit, as sbatch --time takes it (minutes,\n"
    "                         H:MM:SS, D-HH:MM...)\n"
    "  --param NAME=VALUE     a value for the script's droptest.param(NAME, ...)\n"
    "  --history KEEP         what each run keeps of its history: none, full or RATE (Hz)\n"
    "  --only LIST            submit only these shards (\"2,4,7-9\"): the ones missing after\n"
    "                         a task failed; the merge job then merges every shard there\n"
    "  --dry-run              print the job scripts and the sbatch commands; submit and\n"
    "                         write nothing\n"
    "  -- SBATCH-OPTIONS      the rest goes to both sbatch commands as given\n"
    "                         (--account=A, --cpus-per-task=C: each task then runs C jobs)\n"
    "  -h, --help             this help\n"
    "\n"
    "Exit codes: 0 submitted (or printed), 2 bad arguments, a campaign that does not plan,\n"
    "a shards folder holding an earlier submission's shards (resubmit with --only, or remove\n"
    "the folder), sbatch missing or refusing a job (its message is shown).\n";

struct slurm_args {
    const char *script, *db, *partition, *time, *history, *only;
    long shards;
    int dry_run;
    const char *param[HOST_MAX_PARAMS];
    int nparams;
    char **extra; /* after "--", for sbatch */
    int nextra;
    char *chosen; /* chosen[k] for k in 1..shards: submitted */
};

/* The absolute paths the scripts use. */
struct slurm_paths {
    char self[PATH_MAX];   /* this droptest binary */
    char script[PATH_MAX]; /* the campaign script */
    char db[PATH_MAX];     /* the merged store */
    char shards[PATH_MAX]; /* FILE.shards */
    char name[256];        /* the campaign's file name without .lua, for the job names */
};

/* text single-quoted for sh: every character stands for itself, a quote as '\''. */
static void shell_quote(FILE *f, const char *text)
{
    fputc('\'', f);
    for (const char *p = text; *p; p++) {
        if (*p == '\'')
            fputs("'\\''", f);
        else
            fputc(*p, f);
    }
    fputc('\'', f);
}

/* The characters a partition name or a time limit may hold; 0 when text has another one. */
static int only_chars(const char *text, const char *allowed)
{
    if (!*text) return 0;
    for (const char *p = text; *p; p++)
        if (!strchr(allowed, *p)) return 0;
    return 1;
}

/* --only LIST ("2,4,7-9") into a->chosen. Returns 0, or -1 (said on stderr). */
static int parse_only(struct slurm_args *a)
{
    const char *p = a->only;
    int any = 0;
    while (*p) {
        char *end;
        errno = 0;
        long lo = strtol(p, &end, 10), hi = lo;
        int ok = end != p && !errno && *p >= '0' && *p <= '9';
        if (ok && *end == '-') {
            const char *q = end + 1;
            hi = strtol(q, &end, 10);
            ok = end != q && !errno && *q >= '0' && *q <= '9' && hi >= lo;
        }
        if (!ok || (*end != ',' && *end != '\0') || lo < 1 || hi > a->shards) {
            fprintf(stderr,
                    "droptest slurm: --only '%s': expected shard numbers from 1 to %ld and "
                    "ranges (2,4,7-9)\n",
                    a->only, a->shards);
            return -1;
        }
        for (long k = lo; k <= hi; k++)
            a->chosen[k] = 1;
        any = 1;
        p = *end ? end + 1 : end;
        if (*end == ',' && !*p) any = 0; /* a trailing comma */
    }
    if (!any) {
        fprintf(stderr, "droptest slurm: --only '%s': expected shard numbers (2,4,7-9)\n", a->only);
        return -1;
    }
    return 0;
}

/* The chosen shards as sbatch --array takes them: "1-4", "2,4,7-9". */
static void array_spec(FILE *f, const struct slurm_args *a)
{
    int first = 1;
    for (long k = 1; k <= a->shards; k++) {
        if (!a->chosen[k]) continue;
        long hi = k;
        while (hi < a->shards && a->chosen[hi + 1])
            hi++;
        fprintf(f, first ? "%ld" : ",%ld", k);
        if (hi > k) fprintf(f, "-%ld", hi);
        first = 0;
        k = hi;
    }
}

/* The options of droptest slurm. */
static const struct option longopts[] = {{"shards", required_argument, NULL, 'N'},
                                         {"db", required_argument, NULL, 'd'},
                                         {"partition", required_argument, NULL, 'P'},
                                         {"time", required_argument, NULL, 'T'},
                                         {"param", required_argument, NULL, 'p'},
                                         {"history", required_argument, NULL, 'H'},
                                         {"only", required_argument, NULL, 'o'},
                                         {"dry-run", no_argument, NULL, 'n'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};

/* An option that takes a value, spelled in full (--db, not --db=FILE): an argument "--" right
 * after one is its value, not the start of the sbatch options. */
static int takes_value(const char *arg)
{
    for (const struct option *o = longopts; o->name; o++)
        if (o->has_arg == required_argument && arg[0] == '-' && arg[1] == '-' &&
            strcmp(arg + 2, o->name) == 0)
            return 1;
    return 0;
}

/* One option into a. Returns -1 to go on, or the exit code. */
static int slurm_option(struct slurm_args *a, int ch, const char *arg)
{
    double n;
    char *end;
    switch (ch) {
    case 'N':
        errno = 0;
        n = strtod(arg, &end);
        if (errno || end == arg || *end || !(n >= 1 && n <= SLURM_MAX_SHARDS) || n != (long)n) {
            fprintf(stderr,
                    "droptest slurm: --shards '%s': expected the number of shards, a whole number "
                    "from 1 to %d (each task's --shard K/N is the job script's)\n",
                    arg, SLURM_MAX_SHARDS);
            return EXIT_BAD_INPUT;
        }
        a->shards = (long)n;
        return -1;
    case 'P':
        if (!only_chars(arg,
                        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-,")) {
            fprintf(stderr,
                    "droptest slurm: --partition '%s': expected a partition name (letters, "
                    "digits, _ . - and , between names)\n",
                    arg);
            return EXIT_BAD_INPUT;
        }
        a->partition = arg;
        return -1;
    case 'T':
        if (!only_chars(arg, "0123456789:-") && strcmp(arg, "INFINITE") != 0 &&
            strcmp(arg, "UNLIMITED") != 0) {
            fprintf(stderr,
                    "droptest slurm: --time '%s': expected a time limit as sbatch takes it "
                    "(minutes, H:MM:SS, D-HH:MM, D-HH:MM:SS)\n",
                    arg);
            return EXIT_BAD_INPUT;
        }
        a->time = arg;
        return -1;
    case 'p': {
        const char *eq = strchr(arg, '=');
        if (!eq || eq == arg) {
            fprintf(stderr, "droptest slurm: --param '%s': expected NAME=VALUE\n", arg);
            return EXIT_BAD_INPUT;
        }
        if (a->nparams == HOST_MAX_PARAMS) {
            fprintf(stderr, "droptest slurm: --param '%.*s': more than %d parameters\n",
                    (int)(eq - arg), arg, HOST_MAX_PARAMS);
            return EXIT_BAD_INPUT;
        }
        a->param[a->nparams++] = arg;
        return -1;
    }
    default: { /* 'H' */
        double hz;
        if (campaign_history_parse(arg, &hz)) {
            fprintf(stderr,
                    "droptest slurm: --history %s: expected none, full or a rate in Hz above 0\n",
                    arg);
            return EXIT_BAD_INPUT;
        }
        a->history = arg;
        return -1;
    }
    }
}

/* The command line into a (the sbatch options after the first "--" that is no option's
 * value). Returns -1 to go on, or the exit code. */
static int parse_args(int argc, char **argv, struct slurm_args *a)
{
    int nopts = argc;
    for (int i = 1; i < argc; i++) {
        if (takes_value(argv[i])) {
            i++;
        } else if (strcmp(argv[i], "--") == 0) {
            nopts = i;
            a->extra = argv + i + 1;
            a->nextra = argc - i - 1;
            break;
        }
    }
    optind = 1;
    opterr = 0;
    int ch, code = -1;
    while (code < 0 && (ch = getopt_long(nopts, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': a->db = optarg; break;
        case 'o': a->only = optarg; break;
        case 'n': a->dry_run = 1; break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        case 'N':
        case 'P':
        case 'T':
        case 'p':
        case 'H': code = slurm_option(a, ch, optarg); break;
        default:
            fprintf(stderr, "droptest slurm: unknown or incomplete option '%s'\n%s",
                    argv[optind - 1], usage);
            return EXIT_BAD_INPUT;
        }
    }
    if (code >= 0) return code;
    if (optind != nopts - 1) {
        fprintf(stderr, "droptest slurm: expected one campaign script\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    a->script = argv[optind];
    if (!a->shards) {
        fprintf(stderr, "droptest slurm: --shards N is needed (the number of shards)\n");
        return EXIT_BAD_INPUT;
    }
    a->chosen = calloc((size_t)a->shards + 1, 1);
    if (!a->chosen) {
        fprintf(stderr, "droptest slurm: out of memory\n");
        return EXIT_BAD_INPUT;
    }
    if (a->only) return parse_only(a) ? EXIT_BAD_INPUT : -1;
    memset(a->chosen + 1, 1, (size_t)a->shards);
    return -1;
}

/* path made absolute as the shell sees it: relative to $PWD when that is this folder (its
 * symbolic links kept: a shared folder reached through one is named the same on every node),
 * else to getcwd(). Returns 0, or -1 when it does not fit outlen or the folder is unknown. */
static int absolute(const char *path, char *out, size_t outlen)
{
    char cwd[PATH_MAX];
    const char *pwd = getenv("PWD");
    struct stat here, there;
    if (path[0] == '/') {
        cwd[0] = '\0';
    } else if (pwd && pwd[0] == '/' && strlen(pwd) < sizeof cwd && stat(pwd, &there) == 0 &&
               stat(".", &here) == 0 && here.st_dev == there.st_dev &&
               here.st_ino == there.st_ino) {
        strcpy(cwd, pwd);
    } else if (!getcwd(cwd, sizeof cwd)) {
        return -1;
    }
    while (path[0] == '.' && path[1] == '/')
        path += 2;
    size_t n = strlen(cwd);
    int w = snprintf(out, outlen, "%s%s%s", cwd, n && cwd[n - 1] != '/' ? "/" : "", path);
    return w >= 0 && (size_t)w < outlen ? 0 : -1;
}

/* The absolute paths into p. Returns 0, or -1 (said on stderr). */
static int resolve_paths(const struct slurm_args *a, struct slurm_paths *p)
{
    ssize_t n = readlink("/proc/self/exe", p->self, sizeof p->self - 1);
    if (n <= 0 || n >= (ssize_t)sizeof p->self - 1) {
        fprintf(stderr, "droptest slurm: /proc/self/exe: cannot read this program's path: %s\n",
                strerror(errno));
        return -1;
    }
    p->self[n] = '\0';
    struct stat st;
    if (absolute(a->script, p->script, sizeof p->script)) {
        fprintf(stderr, "droptest slurm: %s: the path is too long\n", a->script);
        return -1;
    }
    if (stat(p->script, &st) || !S_ISREG(st.st_mode) || access(p->script, R_OK)) {
        fprintf(stderr, "droptest slurm: %s: cannot open: %s\n", a->script,
                errno ? strerror(errno) : "not a file");
        return -1;
    }
    const char *base = strrchr(p->script, '/') + 1;
    snprintf(p->name, sizeof p->name, "%s", base);
    char *dot = strrchr(p->name, '.');
    if (dot && strcmp(dot, ".lua") == 0) *dot = '\0';
    for (char *c = p->name; *c; c++) /* a job name: only plain characters */
        if (!strchr("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-", *c))
            *c = '_';
    /* the store made absolute, its folder existing; the store itself need not exist yet */
    const char *file = strrchr(a->db, '/') ? strrchr(a->db, '/') + 1 : a->db;
    if (!*file || strcmp(file, ".") == 0 || strcmp(file, "..") == 0) {
        fprintf(stderr, "droptest slurm: --db %s: expected a file name\n", a->db);
        return -1;
    }
    if (absolute(a->db, p->db, sizeof p->db - 16) ||
        snprintf(p->shards, sizeof p->shards, "%s.shards", p->db) >= (int)sizeof p->shards) {
        fprintf(stderr, "droptest slurm: --db %s: the path is too long\n", a->db);
        return -1;
    }
    char folder[PATH_MAX];
    int cut = (int)(strrchr(p->db, '/') - p->db);
    snprintf(folder, sizeof folder, "%.*s", cut ? cut : 1, p->db);
    errno = 0;
    if (stat(folder, &st) || !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "droptest slurm: --db %s: its folder %s: %s\n", a->db, folder,
                errno ? strerror(errno) : "not a folder");
        return -1;
    }
    return 0;
}

/* This droptest with its verb's first words and a path, quoted for sh: 'DROPTEST' WORDS 'PATH'. */
static void self_command(FILE *f, const struct slurm_paths *p, const char *words, const char *path)
{
    shell_quote(f, p->self);
    fputs(words, f);
    shell_quote(f, path);
}

/* The droptest run options every shard shares: --param and --history, quoted for sh. */
static void run_options(FILE *f, const struct slurm_args *a)
{
    for (int i = 0; i < a->nparams; i++) {
        fputs(" --param ", f);
        shell_quote(f, a->param[i]);
    }
    if (a->history) {
        fputs(" --history ", f);
        shell_quote(f, a->history);
    }
}

/* The command that resubmits shards, quoted for sh (for the merge script's message): its
 * droptest options (sbatch 0), or the sbatch options after "--" that end it (sbatch 1). */
static void resubmit_command(FILE *f, const struct slurm_args *a, const struct slurm_paths *p,
                             int sbatch)
{
    if (sbatch) {
        if (a->nextra) fputs(" --", f);
        for (int i = 0; i < a->nextra; i++) {
            fputc(' ', f);
            shell_quote(f, a->extra[i]);
        }
        return;
    }
    self_command(f, p, " slurm ", p->script);
    fprintf(f, " --shards %ld --db ", a->shards);
    shell_quote(f, p->db);
    if (a->partition) fprintf(f, " --partition %s", a->partition);
    if (a->time) fprintf(f, " --time %s", a->time);
    run_options(f, a);
}

/* name='the resubmit command's part', quoted twice: its text, quoted for sh */
static void resubmit_variable(FILE *f, const char *name, const struct slurm_args *a,
                              const struct slurm_paths *p, int sbatch)
{
    char *text = NULL;
    size_t len = 0;
    FILE *mem = open_memstream(&text, &len);
    if (mem) {
        resubmit_command(mem, a, p, sbatch);
        fclose(mem);
    }
    fprintf(f, "%s=", name);
    shell_quote(f, text ? text : "droptest slurm");
    fputc('\n', f);
    free(text);
}

/* The job array's script: one task a shard. */
static void write_array_script(FILE *f, const struct slurm_args *a, const struct slurm_paths *p)
{
    fprintf(f,
            "#!/bin/sh\n"
            "# droptest slurm: a task of this job array runs shard SLURM_ARRAY_TASK_ID of %ld of\n"
            "# the campaign below on the node's local disk ($TMPDIR, else /tmp), and copies its\n"
            "# store into the shards folder when it is done. Written by droptest %s;\n"
            "# docs/cluster.md. The shell quotes every argument: nothing in them is run.\n"
            "set -u\n"
            "n=%ld\n"
            "k=${SLURM_ARRAY_TASK_ID:?droptest slurm: not a task of a Slurm job array}\n"
            "shards=",
            a->shards, DROPTEST_VERSION, a->shards);
    shell_quote(f, p->shards);
    fputs("\n"
          "final=\"$shards/shard_${k}_of_${n}.db\"\n"
          "partial=\"$shards/shard_${k}_of_${n}.partial.db\"\n"
          "part=\"$shards/.shard_${k}_of_${n}.db.${SLURM_JOB_ID:-$$}\"\n"
          "stopped=\n"
          "trap 'stopped=143' TERM\n"
          "trap 'stopped=130' INT\n"
          "scratch=$(mktemp -d \"${TMPDIR:-/tmp}/droptest-shard.XXXXXX\") || exit 2\n"
          "trap 'rm -rf \"$scratch\"; rm -f \"$part\"' EXIT\n"
          "# keep FILE TARGET: FILE copied to TARGET whole or not at all (to a temporary beside\n"
          "# it, then renamed)\n"
          "keep() { cp \"$1\" \"$part\" && mv -f \"$part\" \"$2\"; }\n"
          "# a run of this task that was stopped left what it had committed: resumed\n"
          "resume=\n"
          "if [ -f \"$partial\" ]; then\n"
          "    cp \"$partial\" \"$scratch/shard.db\" || exit 2\n"
          "    resume=--resume\n"
          "fi\n"
          "# the task's cores (--cpus-per-task), at most the 64 workers droptest run takes\n"
          "jobs=${SLURM_CPUS_PER_TASK:-1}\n"
          "[ \"$jobs\" -le 64 ] 2>/dev/null || jobs=64\n"
          "[ -z \"$stopped\" ] || exit \"$stopped\"\n",
          f);
    self_command(f, p, " run ", p->script);
    fputs(" --shard \"$k/$n\" --db \"$scratch/shard.db\" --jobs \"$jobs\" "
          "$resume",
          f);
    run_options(f, a);
    fputs("\n"
          "rc=$?\n"
          "case $rc in\n"
          "0 | 1 | 3) ;; # complete: a criterion that failed, runs that failed are results\n"
          "130 | 143)\n"
          "    # stopped (pre-empted, its time limit, scancel): kept for the task's next run\n"
          "    keep \"$scratch/shard.db\" \"$partial\" &&\n"
          "        printf '%s\\n' \"droptest slurm: shard $k of $n stopped (exit $rc): its next "
          "run resumes $partial\" >&2\n"
          "    exit \"$rc\"\n"
          "    ;;\n"
          "*)\n"
          "    printf '%s\\n' \"droptest slurm: shard $k of $n: droptest run exited $rc: the shard "
          "is not copied\" >&2\n"
          "    exit \"$rc\"\n"
          "    ;;\n"
          "esac\n"
          "if ! keep \"$scratch/shard.db\" \"$final\"; then\n"
          "    printf '%s\\n' \"droptest slurm: shard $k of $n: cannot copy it to $final\" >&2\n"
          "    exit 2\n"
          "fi\n"
          "rm -f \"$partial\"\n"
          "printf '%s\\n' \"droptest slurm: shard $k of $n is in $final\"\n",
          f);
}

/* The merge job's script: every shard there merged into the store. */
static void write_merge_script(FILE *f, const struct slurm_args *a, const struct slurm_paths *p)
{
    fprintf(f,
            "#!/bin/sh\n"
            "# droptest slurm: merges the shards of the job array into the store, once its tasks\n"
            "# all ended well. Written by droptest %s; docs/cluster.md.\n"
            "set -u\n"
            "n=%ld\n"
            "shards=",
            DROPTEST_VERSION, a->shards);
    shell_quote(f, p->shards);
    fputc('\n', f);
    resubmit_variable(f, "resubmit", a, p, 0);
    resubmit_variable(f, "sbatch_options", a, p, 1);
    fputs("set --\n"
          "missing=\n"
          "k=1\n"
          "while [ \"$k\" -le \"$n\" ]; do\n"
          "    if [ -f \"$shards/shard_${k}_of_${n}.db\" ]; then\n"
          "        set -- \"$@\" \"$shards/shard_${k}_of_${n}.db\"\n"
          "    else\n"
          "        missing=\"$missing${missing:+,}$k\"\n"
          "    fi\n"
          "    k=$((k + 1))\n"
          "done\n"
          "if [ -n \"$missing\" ]; then\n"
          "    printf '%s\\n' \"droptest slurm: shards $missing of $n are missing; resubmit them "
          "with:\" \"$resubmit --only $missing$sbatch_options\" >&2\n"
          "fi\n"
          "[ \"$#\" -gt 0 ] || exit 2\n",
          f);
    self_command(f, p, " merge --db ", p->db);
    fputs(" \"$@\"\n"
          "rc=$?\n"
          "# merged: a criterion that failed (1), runs that failed or are missing (3) are results\n"
          "case $rc in\n"
          "0 | 1 | 3) exit 0 ;;\n"
          "*) exit \"$rc\" ;;\n"
          "esac\n",
          f);
}

/* printf into a new malloc'd text, or NULL. */
static char *text_of(const char *format, ...)
{
    char *text = NULL;
    size_t len;
    FILE *m = open_memstream(&text, &len);
    if (!m) return NULL;
    va_list ap;
    va_start(ap, format);
    vfprintf(m, format, ap);
    va_end(ap);
    fclose(m);
    return text;
}

/* The shards folder in an sbatch --output pattern, '%' doubled (sbatch replaces %j, %a...),
 * malloc'd, or NULL. */
static char *output_folder(const char *path)
{
    char *text = malloc(2 * strlen(path) + 1), *t = text;
    for (const char *c = path; text && *c; c++) {
        if (*c == '%') *t++ = '%';
        *t++ = *c;
    }
    if (text) *t = '\0';
    return text;
}

/* A short hash of a path (32-bit FNV-1a, http://www.isthe.com/chongo/tech/comp/fnv/), for a
 * job name that stands for it. */
static unsigned long path_hash(const char *path)
{
    unsigned long h = 2166136261u;
    for (const unsigned char *c = (const unsigned char *)path; *c; c++)
        h = ((h ^ *c) * 16777619u) & 0xffffffffu;
    return h;
}

/* One sbatch command: argv (NULL-ended, malloc'd texts, freed by free_argv) for the array
 * (dependency NULL) or the merge job after it; NULL when out of memory. */
static char **sbatch_argv(const struct slurm_args *a, const struct slurm_paths *p,
                          const char *dependency)
{
    int n = 0, cap = 12 + a->nextra;
    char **v = calloc((size_t)cap, sizeof *v);
    char *folder = output_folder(p->shards), *spec = NULL;
    size_t len;
    FILE *m = open_memstream(&spec, &len);
    if (m) {
        array_spec(m, a);
        fclose(m);
    }
    int ok = v && folder && spec;
    if (ok) {
        v[n++] = text_of("sbatch");
        v[n++] = text_of("--parsable");
        if (dependency) /* one merge into a store at a time: its job name names the store */
            v[n++] = text_of("--job-name=droptest-%s-merge-%08lx", p->name, path_hash(p->db));
        else
            v[n++] = text_of("--job-name=droptest-%s", p->name);
        v[n++] = text_of("--chdir=%s", p->shards);
        if (!dependency) {
            v[n++] = text_of("--array=%s", spec);
            v[n++] = text_of("--output=%s/shard_%%a_of_%ld-job%%A.log", folder, a->shards);
        } else {
            v[n++] = text_of("--dependency=afterok:%s,singleton", dependency);
            v[n++] = text_of("--kill-on-invalid-dep=yes");
            v[n++] = text_of("--output=%s/merge-job%%j.log", folder);
        }
        if (a->partition) v[n++] = text_of("--partition=%s", a->partition);
        if (a->time) v[n++] = text_of("--time=%s", a->time);
        for (int i = 0; i < a->nextra; i++)
            v[n++] = text_of("%s", a->extra[i]);
        v[n++] = text_of("%s/%s", p->shards, dependency ? "merge.sh" : "array.sh");
        for (int i = 0; i < n; i++)
            ok = ok && v[i];
    }
    free(folder);
    free(spec);
    if (ok) return v;
    for (int j = 0; v && j < n; j++)
        free(v[j]);
    free(v);
    return NULL;
}

static void free_argv(char **v)
{
    for (int i = 0; v && v[i]; i++)
        free(v[i]);
    free(v);
}

static void print_command(FILE *f, char **v)
{
    for (int i = 0; v[i]; i++) {
        if (i) fputc(' ', f);
        shell_quote(f, v[i]);
    }
    fputc('\n', f);
}

/* Runs argv (a program found on PATH) with its stdout into out (outlen bytes, NUL-ended) and
 * its stderr into err; stdin from /dev/null. Returns its exit code, 127 when it could not be
 * started (err says why), or -1 when it was ended by a signal. */
static int capture(char **argv, char *out, size_t outlen, char *err, size_t errlen)
{
    int po[2], pe[2];
    out[0] = err[0] = '\0';
    if (pipe(po)) {
        snprintf(err, errlen, "pipe: %s", strerror(errno));
        return 127;
    }
    if (pipe(pe)) {
        snprintf(err, errlen, "pipe: %s", strerror(errno));
        close(po[0]);
        close(po[1]);
        return 127;
    }
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_RDONLY);
        if (null >= 0) dup2(null, STDIN_FILENO);
        dup2(po[1], STDOUT_FILENO);
        dup2(pe[1], STDERR_FILENO);
        close(po[0]);
        close(pe[0]);
        execvp(argv[0], argv);
        fprintf(stderr, "%s: cannot run it: %s", argv[0], strerror(errno));
        _exit(127);
    }
    close(po[1]);
    close(pe[1]);
    if (pid < 0) {
        snprintf(err, errlen, "fork: %s", strerror(errno));
        close(po[0]);
        close(pe[0]);
        return 127;
    }
    /* both pipes read as they fill (one full pipe would stop the child), each kept up to
     * its buffer's size, the rest read and dropped */
    struct pollfd fds[2] = {{po[0], POLLIN, 0}, {pe[0], POLLIN, 0}};
    char *buf[2] = {out, err};
    size_t len[2] = {0, 0}, cap[2] = {outlen, errlen};
    int open_fds = 2;
    while (open_fds > 0) {
        if (poll(fds, 2, -1) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        for (int i = 0; i < 2; i++) {
            if (fds[i].fd < 0 || !fds[i].revents) continue;
            char sink[4096];
            int keep = len[i] + 1 < cap[i];
            ssize_t got = read(fds[i].fd, keep ? buf[i] + len[i] : sink,
                               keep ? cap[i] - len[i] - 1 : sizeof sink);
            if (got > 0 && keep) len[i] += (size_t)got;
            if (got == 0 || (got < 0 && errno != EINTR)) {
                fds[i].fd = -1;
                open_fds--;
            }
        }
    }
    out[len[0]] = '\0';
    err[len[1]] = '\0';
    size_t m = len[1];
    close(po[0]);
    close(pe[0]);
    int status;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
        ;
    while (m > 0 && (err[m - 1] == '\n' || err[m - 1] == ' '))
        err[--m] = '\0';
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* The campaign planned here once, as each shard will (droptest run --dry-run --shard 1/N),
 * so that a script that does not load or a --param it does not ask for is said before
 * anything is submitted. Returns 0, or -1 (said on stderr). */
static int check_plan(const struct slurm_args *a, const struct slurm_paths *p)
{
    char **v = calloc((size_t)(8 + 2 * a->nparams), sizeof *v);
    char shard[64];
    if (!v) return -1;
    int n = 0;
    v[n++] = (char *)p->self;
    v[n++] = (char *)"run";
    v[n++] = (char *)p->script;
    v[n++] = (char *)"--dry-run";
    v[n++] = (char *)"--shard";
    snprintf(shard, sizeof shard, "1/%ld", a->shards);
    v[n++] = shard;
    for (int i = 0; i < a->nparams; i++) {
        v[n++] = (char *)"--param";
        v[n++] = (char *)a->param[i];
    }
    if (a->history) {
        v[n++] = (char *)"--history";
        v[n++] = (char *)a->history;
    }
    char out[256], err[8192];
    int rc = capture(v, out, sizeof out, err, sizeof err);
    free(v);
    if (rc == 0) return 0;
    fprintf(stderr,
            "droptest slurm: the campaign does not plan (droptest run --dry-run exited %d):"
            " nothing submitted\n%s\n",
            rc, err);
    return -1;
}

/* A job script into the shards folder, whole or not at all. Returns 0, or -1. */
static int save_script(const struct slurm_args *a, const struct slurm_paths *p, const char *file,
                       void (*write)(FILE *, const struct slurm_args *, const struct slurm_paths *))
{
    char path[PATH_MAX + 16], err[PATH_MAX + 256];
    snprintf(path, sizeof path, "%s/%s", p->shards, file);
    struct outfile o;
    if (outfile_open(&o, path, err, sizeof err)) {
        fprintf(stderr, "droptest slurm: %s\n", err);
        return -1;
    }
    write(o.f, a, p);
    if (outfile_close(&o, 1, err, sizeof err)) {
        fprintf(stderr, "droptest slurm: %s\n", err);
        return -1;
    }
    chmod(path, 0755);
    return 0;
}

/* The shards folder made, and (without --only) no shard left there by an earlier
 * submission. Returns 0, or -1 (said on stderr). */
static int prepare_folder(const struct slurm_args *a, const struct slurm_paths *p)
{
    if (mkdir(p->shards, 0777) && errno != EEXIST) {
        fprintf(stderr, "droptest slurm: %s: cannot make the shards folder: %s\n", p->shards,
                strerror(errno));
        return -1;
    }
    struct stat st;
    if (stat(p->shards, &st) || !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "droptest slurm: %s: exists and is not a folder\n", p->shards);
        return -1;
    }
    if (a->only) return 0;
    for (long k = 1; k <= a->shards; k++) {
        char path[PATH_MAX + 64];
        snprintf(path, sizeof path, "%s/shard_%ld_of_%ld.db", p->shards, k, a->shards);
        int found = access(path, F_OK) == 0;
        if (!found) {
            snprintf(path, sizeof path, "%s/shard_%ld_of_%ld.partial.db", p->shards, k, a->shards);
            found = access(path, F_OK) == 0;
        }
        if (found) {
            fprintf(stderr,
                    "droptest slurm: %s exists, from an earlier submission: --only resubmits "
                    "the shards that are missing; or remove the folder to start anew\n",
                    path);
            return -1;
        }
    }
    return 0;
}

/* sbatch run with v; its job id into id. Returns 0, or -1 (said on stderr, with sbatch's). */
static int submit(char **v, const char *what, char *id, size_t idlen)
{
    char out[512], err[8192];
    int rc = capture(v, out, sizeof out, err, sizeof err);
    size_t n = strspn(out, "0123456789");
    if (rc == 0 && n > 0 && n < idlen && (out[n] == '\0' || out[n] == ';' || out[n] == '\n')) {
        snprintf(id, idlen, "%.*s", (int)n, out);
        return 0;
    }
    if (rc == 127)
        fprintf(stderr, "droptest slurm: %s: is Slurm installed here (sbatch on PATH)?\n",
                err[0] ? err : "sbatch: cannot run it"); /* err: the child's "sbatch: ..." */
    else if (rc == 0)
        fprintf(stderr, "droptest slurm: sbatch gave no job id for the %s (it printed '%s')\n",
                what, out);
    else
        fprintf(stderr, "droptest slurm: sbatch refused the %s (exit %d): %s\n", what, rc, err);
    return -1;
}

static int slurm_main(struct slurm_args *a)
{
    struct slurm_paths p;
    if (resolve_paths(a, &p) || check_plan(a, &p)) return EXIT_BAD_INPUT;
    char **av = sbatch_argv(a, &p, NULL);
    char **mv = sbatch_argv(a, &p, a->dry_run ? "ARRAY_JOB_ID" : "0");
    int code = EXIT_BAD_INPUT;
    if (!av || !mv) {
        fprintf(stderr, "droptest slurm: out of memory\n");
        goto out;
    }
    if (a->dry_run) {
        printf("# %s/array.sh\n", p.shards);
        write_array_script(stdout, a, &p);
        printf("\n# %s/merge.sh\n", p.shards);
        write_merge_script(stdout, a, &p);
        printf("\n# submitted with\n");
        print_command(stdout, av);
        print_command(stdout, mv);
        code = EXIT_OK;
        goto out;
    }
    if (prepare_folder(a, &p) || save_script(a, &p, "array.sh", write_array_script) ||
        save_script(a, &p, "merge.sh", write_merge_script))
        goto out;
    char array_id[64], merge_id[64];
    if (submit(av, "job array", array_id, sizeof array_id)) goto out;
    free_argv(mv);
    mv = sbatch_argv(a, &p, array_id);
    if (!mv || submit(mv, "merge job", merge_id, sizeof merge_id)) {
        fprintf(stderr,
                "droptest slurm: the job array %s is submitted and runs; its merge is not%s",
                array_id, mv ? ": submit it with\n" : "\n");
        if (mv) print_command(stderr, mv);
        goto out;
    }
    long count = 0;
    for (long k = 1; k <= a->shards; k++)
        count += a->chosen[k];
    printf("array job %s: %ld of %ld shards, logs and shards in %s\n", array_id, count, a->shards,
           p.shards);
    printf("merge job %s: into %s once every task ended well\n", merge_id, p.db);
    code = EXIT_OK;
out:
    free_argv(av);
    free_argv(mv);
    return code;
}

int verb_slurm(int argc, char **argv)
{
    struct slurm_args a = {.db = STORE_DEFAULT_PATH};
    int code = parse_args(argc, argv, &a);
    if (code < 0) code = slurm_main(&a);
    free(a.chosen);
    return code;
}
