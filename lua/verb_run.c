/* droptest run: carries out a campaign script (docs/lua-api.md) and stores everything. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <getopt.h>
#include <lauxlib.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "campaign.h"
#include "fields.h"
#include "ldroptest.h"
#include "merge.h"
#include "outfile.h"
#include "sandbox.h"
#include "store.h"
#include "pool.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest run CAMPAIGN.lua [--db FILE] [--dry-run] [--resume] [--param k=v ...]\n"
    "                    [--max-instructions N] [--max-memory MIB] [--max-seconds S]\n"
    "                    [--jobs N] [--history none|full|RATE] [--shard K/N]\n"
    "\n"
    "Carries out a campaign script: its runs, measured data, criteria, comparisons and\n"
    "reports, everything stored in the database (docs/lua-api.md).\n"
    "\n"
    "  --db FILE              the database (default droptest.db)\n"
    "  --dry-run              print the plan; simulate and store nothing\n"
    "  --resume               continue the interrupted campaign of this script and these\n"
    "                         --param values: its finished runs are kept, not redone\n"
    "  --param NAME=VALUE     a value for the script's droptest.param(NAME, ...)\n"
    "  --max-instructions N   Lua instructions one script call may run (default 1e8,\n"
    "                         at least 1000)\n"
    "  --max-memory MIB       memory the script may hold, MiB (default 256, at least 8)\n"
    "  --max-seconds S        wall time one script call, calibration or design may take,\n"
    "                         s (default 60)\n"
    "  --jobs N               worker processes for the campaign's runs and the independent\n"
    "                         runs of calibrations and orifice designs (default: the\n"
    "                         processors online)\n"
    "  --history KEEP         what each run keeps of its time history, over the script's\n"
    "                         history fields: none (metrics, verdicts and condition only),\n"
    "                         full (every sample) or RATE, in Hz, at most the run's rate\n"
    "  --shard K/N            carry out the K-th of N parts of the plan's runs (K from 1 to\n"
    "                         N), by the FNV-1a hash of each run's plan key; droptest merge\n"
    "                         brings the shards' stores together (docs/cli.md)\n"
    "  -h, --help             this help\n"
    "\n"
    "Standard output carries only a report the script prints (dt.report without out) or the\n"
    "--dry-run plan; progress, the summary, failed criteria and print() go to standard error.\n"
    "\n"
    "Exit codes: 0 every run made and every criterion and drop test passed, 1 a criterion or\n"
    "a drop test failed, 2 the script, a gear or rig, an option or the database is wrong,\n"
    "3 runs failed (wins over 1), 124 the watchdog ended work that went on 2 s past\n"
    "--max-seconds, 130 interrupted by SIGINT (Ctrl-C), 143 by SIGTERM.\n";

static volatile sig_atomic_t interrupted; /* the first signal's number, or 0 */
static lua_State *running;

/* As lua.c does: the signal only sets a flag and a hook; the hook raises in the script, and
 * the watchdog ends a script call that does not stop within its grace. A second signal ends
 * the process at once. */
static void on_signal(int sig)
{
    if (interrupted) {
        static const char msg[] = "droptest run: interrupted again: ending now\n";
        ssize_t n = write(STDERR_FILENO, msg, sizeof msg - 1);
        (void)n;
        _exit(128 + sig);
    }
    interrupted = sig;
    if (running) sandbox_interrupt(running);
    sandbox_watchdog_hurry(sig);
}

static char *read_text(const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *text = malloc(cap);
    size_t got;
    while (text && (got = fread(text + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (n + 1 == cap) {
            char *grown = realloc(text, cap *= 2);
            if (!grown) free(text);
            text = grown;
        }
    }
    fclose(f);
    if (!text) {
        snprintf(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    text[n] = '\0';
    return text;
}

/* The command line's parameters as a JSON object, for the campaign row (malloc'd, or NULL):
 * the --param values, --history when given (a resume must keep what the runs keep), and a
 * shard's --shard with what merge reads of the plan (campaign_judge_plan). */
static char *params_json(const struct host *h, const struct campaign *c)
{
    cJSON *o = cJSON_CreateObject();
    for (int i = 0; i < h->nparams; i++)
        cJSON_AddStringToObject(o, h->param_name[i], h->param_value[i]);
    if (c->history) cJSON_AddStringToObject(o, "--history", c->history);
    if (c->shards) {
        char spec[32];
        snprintf(spec, sizeof spec, "%d/%d", c->shard, c->shards);
        cJSON_AddStringToObject(o, "--shard", spec);
        if (c->shard_plan) cJSON_AddStringToObject(o, "--shard-plan", c->shard_plan);
    }
    char *text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    return text;
}

/* A script's error on stderr, its control characters but newlines and tabs as '?' (an
 * escape sequence in an error message must not act on the terminal); after follows it. */
static void print_script_error(const char *msg, const char *after)
{
    char *shown = malloc(strlen(msg) + 1);
    fprintf(stderr, "droptest run: %s%s\n",
            shown ? fields_term(shown, strlen(msg) + 1, msg, 1) : "(out of memory)", after);
    free(shown);
}

/* Records a script error on a campaign row (opening the store for it when needed). */
static void record_failure(struct host *h, const char *db, const char *name, const char *script,
                           const struct campaign *c, const char *status, const char *message)
{
    char err[1024];
    int opened = 0;
    if (!h->store) {
        if (store_open(&h->store, db, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err)) return;
        opened = 1;
    }
    if (h->campaign_id <= 0) { /* with its --param values, which a --resume must match */
        char *params = params_json(h, c);
        int rc =
            store_campaign_begin(h->store, name, script, params, &h->campaign_id, err, sizeof err);
        cJSON_free(params);
        if (rc) return;
    }
    store_campaign_end(h->store, h->campaign_id, status, message, err, sizeof err);
    if (opened) {
        store_close(h->store);
        h->store = NULL;
    }
}

/* The plan's name (dt.campaign) into the 256-byte buffer ud, when it has one. */
static int read_plan_name(lua_State *L)
{
    char *name = lua_touserdata(L, 1);
    lua_getfield(L, LUA_REGISTRYINDEX, LDROPTEST_PLAN);
    if (ldroptest_rawfield(L, -1, "name") == LUA_TSTRING)
        ldroptest_field_string(L, -2, "name", name, 256);
    return 0;
}

/* The dry run's plan, printed under a protected call (reading it may raise), for a terminal:
 * names, labels and tags come from the script, so that the whole text goes through
 * fields_term (a dry run is how one reads a campaign from elsewhere: an escape sequence in it
 * must not clear the screen). */
static int print_plan(lua_State *L)
{
    char *text = NULL;
    size_t len = 0;
    FILE *mem = open_memstream(&text, &len);
    if (!mem) return luaL_error(L, "out of memory for the plan");
    campaign_print_plan(lua_touserdata(L, 1), mem);
    fclose(mem);
    fputs(fields_term(text, len + 1, text, 1), stdout); /* no NUL inside: plan texts refuse it */
    free(text);
    return 0;
}

/* What the command line sets besides the host's fields. */
struct run_options {
    const char *db;
    int resume;
    double instructions, memory, seconds;
    const char *history; /* --history, or NULL */
    int shard, shards;   /* --shard K/N, or 0 */
};

/* --param NAME=VALUE into the host; param_text keeps the copy, which verb_run frees. Returns
 * -1 to go on, or the exit code. */
static int add_param(struct host *h, char **param_text, const char *arg)
{
    const char *eq = strchr(arg, '=');
    if (!eq || eq == arg) {
        fprintf(stderr, "droptest run: --param '%s': expected NAME=VALUE\n", arg);
        return EXIT_BAD_INPUT;
    }
    if (h->nparams == HOST_MAX_PARAMS) {
        fprintf(stderr, "droptest run: --param '%.*s': more than %d parameters\n", (int)(eq - arg),
                arg, HOST_MAX_PARAMS);
        return EXIT_BAD_INPUT;
    }
    /* a copy of any length: the name ends where '=' was */
    char *text = param_text[h->nparams] = malloc(strlen(arg) + 1);
    if (!text) {
        fprintf(stderr, "droptest run: --param: out of memory\n");
        return EXIT_BAD_INPUT;
    }
    strcpy(text, arg);
    text[eq - arg] = '\0';
    for (int i = 0; i < h->nparams; i++) {
        if (strcmp(h->param_name[i], text) == 0) {
            fprintf(stderr, "droptest run: --param %s: given twice (%s and %s)\n", text,
                    h->param_value[i], eq + 1);
            return EXIT_BAD_INPUT; /* verb_run frees the copies */
        }
    }
    h->param_name[h->nparams] = text;
    h->param_value[h->nparams] = text + (eq - arg) + 1;
    h->nparams++;
    return -1;
}

/* A limit's value that is a number but out of its range: said with the value. */
static int limit_refused(const char *option, const char *arg, const char *expected)
{
    fprintf(stderr, "droptest run: %s '%s': expected %s\n", option, arg, expected);
    return EXIT_BAD_INPUT;
}

/* One option of the limits or --jobs. Returns -1 to go on, or the exit code. */
static int limit_option(int ch, const char *arg, struct host *h, struct run_options *o)
{
    double jobs;
    switch (ch) {
    case 'i':
        if (verb_parse_number("run", "--max-instructions", arg, "instructions", &o->instructions))
            return EXIT_BAD_INPUT;
        if (o->instructions < 1e3)
            return limit_refused("--max-instructions", arg, "at least 1000 instructions");
        return -1;
    case 'm':
        if (verb_parse_number("run", "--max-memory", arg, "MiB", &o->memory)) return EXIT_BAD_INPUT;
        if (o->memory < 8) return limit_refused("--max-memory", arg, "at least 8 MiB");
        return -1;
    case 's':
        if (verb_parse_number("run", "--max-seconds", arg, "s", &o->seconds)) return EXIT_BAD_INPUT;
        if (o->seconds <= 0) return limit_refused("--max-seconds", arg, "above 0 s");
        return -1;
    default: /* 'j' */
        if (verb_parse_number("run", "--jobs", arg, "processes", &jobs)) return EXIT_BAD_INPUT;
        if (jobs < 1 || jobs > 64 || jobs != (int)jobs)
            return limit_refused("--jobs", arg, "a whole number of processes from 1 to 64");
        h->jobs = (int)jobs;
        return -1;
    }
}

/* --history into o. Returns -1 to go on, or the exit code. */
static int history_option(struct run_options *o, const char *arg)
{
    double hz;
    if (campaign_history_parse(arg, &hz)) {
        fprintf(stderr, "droptest run: --history %s: expected none, full or a rate in Hz above 0\n",
                arg);
        return EXIT_BAD_INPUT;
    }
    o->history = arg;
    return -1;
}

/* A whole number of at most 9 digits at *p, moved past it; -1 when there is none. */
static long shard_number(const char **p)
{
    long v = 0;
    int digits = 0;
    for (; **p >= '0' && **p <= '9' && digits < 10; (*p)++, digits++)
        v = v * 10 + (**p - '0');
    return digits == 0 || digits > 9 ? -1 : v;
}

/* --shard K/N into o. Returns -1 to go on, or the exit code. */
static int shard_option(struct run_options *o, const char *arg)
{
    const char *p = arg;
    long k = shard_number(&p), n = -1;
    if (k >= 0 && *p == '/') {
        p++;
        n = shard_number(&p);
    }
    if (k < 1 || n < 1 || *p || k > n || n > 1000000) {
        fprintf(stderr,
                "droptest run: --shard '%s': expected K/N, whole numbers with 1 <= K <= N <= "
                "1000000\n",
                arg);
        return EXIT_BAD_INPUT;
    }
    o->shard = (int)k;
    o->shards = (int)n;
    return -1;
}

/* The command line into h and o. Returns -1 to go on, or the exit code. */
static int parse_run_options(int argc, char **argv, struct host *h, struct run_options *o,
                             char **param_text)
{
    static const struct option longopts[] = {{"db", required_argument, NULL, 'd'},
                                             {"dry-run", no_argument, NULL, 'n'},
                                             {"resume", no_argument, NULL, 'r'},
                                             {"param", required_argument, NULL, 'p'},
                                             {"max-instructions", required_argument, NULL, 'i'},
                                             {"max-memory", required_argument, NULL, 'm'},
                                             {"max-seconds", required_argument, NULL, 's'},
                                             {"jobs", required_argument, NULL, 'j'},
                                             {"history", required_argument, NULL, 'H'},
                                             {"shard", required_argument, NULL, 'S'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    optind = 1;
    opterr = 0;
    int ch, code = -1;
    while (code < 0 && (ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': o->db = optarg; break;
        case 'n': h->dry_run = 1; break;
        case 'r': o->resume = 1; break;
        case 'p': code = add_param(h, param_text, optarg); break;
        case 'i':
        case 'm':
        case 's':
        case 'j': code = limit_option(ch, optarg, h, o); break;
        case 'H': code = history_option(o, optarg); break;
        case 'S': code = shard_option(o, optarg); break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default: return verb_unknown_option("run", argv[optind - 1], longopts, usage);
        }
    }
    if (code < 0 && optind != argc - 1) {
        fprintf(stderr, "droptest run: expected one campaign script\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    return code;
}

/* The script's text (*script, which the caller frees), its folder into h->dir and its name
 * without ".lua" into name. Returns -1 to go on, or the exit code. */
static int read_script(const char *script_path, struct host *h, char *name, size_t namelen,
                       char **script)
{
    char err[4096];
    *script = read_text(script_path, err, sizeof err);
    outfile_protect(script_path, "the campaign script"); /* no report of it replaces it */
    if (!*script) {
        fprintf(stderr, "droptest run: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    const char *slash = strrchr(script_path, '/');
    if (slash && (size_t)(slash - script_path) >= sizeof h->dir) {
        fprintf(stderr, "droptest run: %s: the script's folder is longer than %zu characters\n",
                script_path, sizeof h->dir - 1);
        return EXIT_BAD_INPUT;
    }
    if (slash)
        snprintf(h->dir, sizeof h->dir, "%.*s", (int)(slash - script_path), script_path);
    else
        snprintf(h->dir, sizeof h->dir, ".");
    if (strlen(slash ? slash + 1 : script_path) >= namelen) {
        fprintf(stderr, "droptest run: %s: the script's name is longer than %zu characters\n",
                script_path, namelen - 1);
        return EXIT_BAD_INPUT;
    }
    snprintf(name, namelen, "%s", slash ? slash + 1 : script_path);
    char *dot = strrchr(name, '.');
    if (dot && strcmp(dot, ".lua") == 0) *dot = '\0';
    return -1;
}

/* A shard's campaign_judge_plan into c->shard_plan, read under a protected call. */
static int read_shard_plan(lua_State *L)
{
    struct campaign *c = lua_touserdata(L, 1);
    c->shard_plan = campaign_judge_plan(L);
    return 0;
}

/* What a shard needs of the plan before it is carried out: no drop test on a bench (a bench's
 * tests cannot be split), and what merge reads. Returns -1 to carry it out, or the exit code. */
static int shard_plan(struct campaign *c)
{
    lua_State *L = c->L;
    char err[1024];
    campaign_plan_list(L, "bench_tests");
    int tests = (int)lua_rawlen(L, -1);
    lua_pop(L, 1);
    if (tests > 0) {
        fprintf(stderr,
                "droptest run: --shard %d/%d: the plan holds %d drop tests on a bench, which "
                "cannot be split; run it without --shard\n",
                c->shard, c->shards, tests);
        return EXIT_BAD_INPUT;
    }
    lua_pushnil(L);
    if (sandbox_call(L, read_shard_plan, c, err, sizeof err) || !c->shard_plan) {
        fprintf(stderr, "droptest run: the plan: %s\n", c->shard_plan ? err : "out of memory");
        return EXIT_BAD_INPUT;
    }
    return -1;
}

/* The plan: the script runs once (name, 256 bytes, takes the plan's name), in the sandbox, with
 * require limited to droptest; every
 * --param asked for; a dry run prints it. Returns -1 to carry it out, or the exit code. */
static int make_plan(struct campaign *c, const char *db, char *name, const char *script)
{
    struct host *h = c->host;
    lua_State *L = c->L;
    char err[4096], chunkname[1100];
    snprintf(chunkname, sizeof chunkname, "@%s", c->script_path);
    int rc = campaign_run_script(c, script, strlen(script), chunkname, err, sizeof err);
    lua_pushnil(L); /* the plan's name, read protected (raising when too long) */
    char name_err[512];
    if (sandbox_call(L, read_plan_name, name, name_err, sizeof name_err) && rc == 0) {
        snprintf(err, sizeof err, "%s", name_err);
        rc = -1;
    }
    if (rc) {
        if (!strstr(err, c->script_path)) { /* a memory error has no line: name the script */
            char named[4096];
            snprintf(named, sizeof named, "%s: %.3900s", c->script_path, err);
            snprintf(err, sizeof err, "%s", named);
        }
        print_script_error(err, "");
        if (!h->dry_run) record_failure(h, db, name, script, c, "failed", err);
        return EXIT_BAD_INPUT;
    }
    for (int i = 0; i < h->nparams; i++) {
        if (!h->param_used[i]) {
            fprintf(stderr,
                    "droptest run: --param %s: the script asks for no parameter of that "
                    "name (droptest.param)\n",
                    h->param_name[i]);
            return EXIT_BAD_INPUT;
        }
    }
    if (!h->dry_run && c->shards) return shard_plan(c);
    if (!h->dry_run) return -1;
    lua_pushnil(L);
    if (sandbox_call(L, print_plan, c, err, sizeof err)) {
        fprintf(stderr, "droptest run: the plan: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    return EXIT_OK;
}

/* The campaign's row: the one --resume finds with the same script and parameters, or a new
 * one, into h->campaign_id. Returns 0, or -1 (said on stderr). */
static int open_campaign(struct host *h, const char *name, const char *script, int resume,
                         const struct campaign *c)
{
    char err[4096], shown[300];
    char *params = params_json(h, c); /* freed here, on every way out */
    int found = 0;
    if (c->shards &&
        merge_refuse_other_shard(h->store, name, c->shard, c->shards, err, sizeof err)) {
        fprintf(stderr, "droptest run: %s\n", err);
        cJSON_free(params);
        return -1;
    }
    if (resume)
        found = store_campaign_resumable(h->store, name, script, params, &h->campaign_id, err,
                                         sizeof err);
    if (found == 2) /* one campaign mixing runs at two settings would pass for one */
        fprintf(stderr,
                "droptest run: --resume: %s; resume with the same parameters, or run it anew\n",
                err);
    else if (found < 0)
        fprintf(stderr, "droptest run: %s\n", err);
    else if (found)
        fprintf(stderr, "resuming campaign %lld (%s)\n", (long long)h->campaign_id,
                fields_term(shown, sizeof shown, name, 0));
    else if (resume)
        fprintf(stderr, "nothing to resume for %s: a new campaign\n",
                fields_term(shown, sizeof shown, name, 0));
    int rc = found < 0 || found == 2 ? -1 : 0;
    if (found == 0 &&
        store_campaign_begin(h->store, name, script, params, &h->campaign_id, err, sizeof err)) {
        fprintf(stderr, "droptest run: %s\n", err);
        rc = -1;
    }
    cJSON_free(params);
    return rc;
}

/* Carries the plan out and ends the campaign's row as it went. Returns the exit code. */
static int carry_out(struct campaign *c, const char *db, const char *name, const char *script)
{
    struct host *h = c->host;
    /* if the watchdog must end the process, its message says how to go on */
    char note[1400];
    snprintf(note, sizeof note,
             "what was committed is kept: droptest run %s --resume (with the same --param "
             "values) continues campaign %lld",
             c->script_path, (long long)h->campaign_id);
    sandbox_watchdog_note(note);
    int code = campaign_execute(c);
    sandbox_watchdog_note(NULL);
    if (code == CAMPAIGN_SCRIPT_ERROR) {
        print_script_error(c->message, "");
        record_failure(h, db, name, script, c, "failed", c->message);
    } else if (code == CAMPAIGN_INTERRUPTED) {
        print_script_error(c->message, "; --resume continues it");
        record_failure(h, db, name, script, c, "interrupted", c->message);
        code = 128 + (interrupted ? interrupted : SIGINT); /* 130 by SIGINT, 143 by SIGTERM */
    } /* else campaign_execute ended it, completed, before writing its reports */
    return code;
}

/* The sandbox's run of the script: the plan, then (not a dry run) the store and the plan
 * carried out. Returns the exit code. */
static int run_in_sandbox(struct host *h, const struct run_options *o, const char *script_path,
                          char *name, const char *script)
{
    char err[4096];
    struct sandbox_limits lim = {(size_t)(o->memory * 1048576.0), (long)o->instructions, o->seconds,
                                 0};
    lua_State *L = sandbox_new(&lim, err, sizeof err);
    if (!L) {
        fprintf(stderr, "droptest run: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    host_open(L, h);
    int code = EXIT_BAD_INPUT;
    struct campaign c = {.L = L,
                         .host = h,
                         .name = name,
                         .script_path = script_path,
                         .env_ref = LUA_NOREF,
                         .progress = isatty(STDERR_FILENO),
                         .history = o->history,
                         .shard = o->shard,
                         .shards = o->shards,
                         .interrupted = &interrupted};
    if (ldroptest_load_library(L, err, sizeof err)) {
        fprintf(stderr, "droptest run: the droptest library: %s\n", err);
        goto out;
    }
    running = L;
    verb_catch_signals(on_signal);
    code = make_plan(&c, o->db, name, script);
    if (code >= 0) goto out;
    code = EXIT_BAD_INPUT;
    if (store_open(&h->store, o->db, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest run: %s\n", err);
        goto out;
    }
    if (open_campaign(h, name, script, o->resume, &c) == 0)
        code = carry_out(&c, o->db, name, script);
out:
    running = NULL;
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    store_close(h->store);
    sandbox_close(L);
    cJSON_free(c.shard_plan);
    return code;
}

/* verb_run's work; param_text holds the copies of the --param texts, which the caller frees. */
static int run_campaign(int argc, char **argv, char **param_text)
{
    struct host h;
    memset(&h, 0, sizeof h);
    h.jobs = pool_default_jobs();
    h.interrupted = &interrupted;
    struct run_options o = {STORE_DEFAULT_PATH, 0, 1e8, 256, 60, NULL, 0, 0};
    int code = parse_run_options(argc, argv, &h, &o, param_text);
    if (code >= 0) return code;
    const char *script_path = argv[optind];
    char name[256], *script = NULL;
    code = read_script(script_path, &h, name, sizeof name, &script);
    if (code < 0) code = run_in_sandbox(&h, &o, script_path, name, script);
    free(script);
    return code;
}

int verb_run(int argc, char **argv)
{
    /* line by line, before anything is printed: if the watchdog must end the process, every
     * line printed so far is out (its signal handler cannot flush stdio) */
    setvbuf(stdout, NULL, _IOLBF, 0);
    char *param_text[HOST_MAX_PARAMS] = {NULL};
    int code = run_campaign(argc, argv, param_text);
    for (int i = 0; i < HOST_MAX_PARAMS; i++)
        free(param_text[i]);
    return code;
}
