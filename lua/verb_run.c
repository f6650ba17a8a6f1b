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
#include "outfile.h"
#include "sandbox.h"
#include "store.h"
#include "pool.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest run CAMPAIGN.lua [--db FILE] [--dry-run] [--resume] [--param k=v ...]\n"
    "                    [--max-instructions N] [--max-memory MIB] [--max-seconds S]\n"
    "                    [--jobs N]\n"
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
    "  --jobs N               processes for the independent runs of calibrations and\n"
    "                         orifice designs (default: the processors online)\n"
    "  -h, --help             this help\n"
    "\n"
    "Exit codes: 0 every criterion passed, 1 a criterion failed, 2 the script or a gear is\n"
    "wrong (or the database), 3 runs failed, 124 the watchdog ended work that went on 2 s\n"
    "past --max-seconds, 130 interrupted by SIGINT (Ctrl-C), 143 by SIGTERM.\n";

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

/* The command line's parameters as a JSON object, for the campaign row (malloc'd, or NULL). */
static char *params_json(const struct host *h)
{
    cJSON *o = cJSON_CreateObject();
    for (int i = 0; i < h->nparams; i++)
        cJSON_AddStringToObject(o, h->param_name[i], h->param_value[i]);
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
                           const char *status, const char *message)
{
    char err[1024];
    int opened = 0;
    if (!h->store) {
        if (store_open(&h->store, db, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err)) return;
        opened = 1;
    }
    if (h->campaign_id <= 0) { /* with its --param values, which a --resume must match */
        char *params = params_json(h);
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

/* verb_run's work; param_text holds the copies of the --param texts, which the caller frees. */
static int run_campaign(int argc, char **argv, char **param_text)
{
    static const struct option longopts[] = {{"db", required_argument, NULL, 'd'},
                                             {"dry-run", no_argument, NULL, 'n'},
                                             {"resume", no_argument, NULL, 'r'},
                                             {"param", required_argument, NULL, 'p'},
                                             {"max-instructions", required_argument, NULL, 'i'},
                                             {"max-memory", required_argument, NULL, 'm'},
                                             {"max-seconds", required_argument, NULL, 's'},
                                             {"jobs", required_argument, NULL, 'j'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    struct host h;
    memset(&h, 0, sizeof h);
    h.jobs = pool_default_jobs();
    h.interrupted = &interrupted;
    const char *db = STORE_DEFAULT_PATH;
    int resume = 0;
    double instructions = 1e8, memory = 256, seconds = 60;
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': db = optarg; break;
        case 'n': h.dry_run = 1; break;
        case 'r': resume = 1; break;
        case 'p': {
            char *eq = strchr(optarg, '=');
            if (!eq || eq == optarg) {
                fprintf(stderr, "droptest run: --param '%s': expected NAME=VALUE\n", optarg);
                return EXIT_BAD_INPUT;
            }
            if (h.nparams == HOST_MAX_PARAMS) {
                fprintf(stderr, "droptest run: --param '%.*s': more than %d parameters\n",
                        (int)(eq - optarg), optarg, HOST_MAX_PARAMS);
                return EXIT_BAD_INPUT;
            }
            /* a copy of any length: the name ends where '=' was */
            param_text[h.nparams] = malloc(strlen(optarg) + 1);
            if (!param_text[h.nparams]) {
                fprintf(stderr, "droptest run: --param: out of memory\n");
                return EXIT_BAD_INPUT;
            }
            strcpy(param_text[h.nparams], optarg);
            param_text[h.nparams][eq - optarg] = '\0';
            for (int i = 0; i < h.nparams; i++) {
                if (strcmp(h.param_name[i], param_text[h.nparams]) == 0) {
                    fprintf(stderr, "droptest run: --param %s: given twice (%s and %s)\n",
                            param_text[h.nparams], h.param_value[i], eq + 1);
                    return EXIT_BAD_INPUT; /* the caller frees the copies */
                }
            }
            h.param_name[h.nparams] = param_text[h.nparams];
            h.param_value[h.nparams] = param_text[h.nparams] + (eq - optarg) + 1;
            h.nparams++;
            break;
        }
        case 'i':
            if (verb_parse_number("run", "--max-instructions", optarg, "instructions",
                                  &instructions) ||
                instructions < 1e3) {
                fprintf(stderr, "droptest run: --max-instructions: expected at least 1000\n");
                return EXIT_BAD_INPUT;
            }
            break;
        case 'm':
            if (verb_parse_number("run", "--max-memory", optarg, "MiB", &memory) || memory < 8) {
                fprintf(stderr, "droptest run: --max-memory: expected at least 8 MiB\n");
                return EXIT_BAD_INPUT;
            }
            break;
        case 's':
            if (verb_parse_number("run", "--max-seconds", optarg, "s", &seconds) || seconds <= 0) {
                fprintf(stderr, "droptest run: --max-seconds: expected above 0 s\n");
                return EXIT_BAD_INPUT;
            }
            break;
        case 'j': {
            double jobs;
            if (verb_parse_number("run", "--jobs", optarg, "processes", &jobs) || jobs < 1 ||
                jobs > 64 || jobs != (int)jobs) {
                fprintf(stderr, "droptest run: --jobs: expected a whole number from 1 to 64\n");
                return EXIT_BAD_INPUT;
            }
            h.jobs = (int)jobs;
            break;
        }
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default:
            fprintf(stderr, "droptest run: unknown or incomplete option '%s'\n%s", argv[optind - 1],
                    usage);
            return EXIT_BAD_INPUT;
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, "droptest run: expected one campaign script\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    const char *script_path = argv[optind];
    char err[4096];
    char *script = read_text(script_path, err, sizeof err);
    outfile_protect(script_path, "the campaign script"); /* no report of it replaces it */
    if (!script) {
        fprintf(stderr, "droptest run: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    const char *slash = strrchr(script_path, '/');
    if (slash && (size_t)(slash - script_path) >= sizeof h.dir) {
        fprintf(stderr, "droptest run: %s: the script's folder is longer than %zu characters\n",
                script_path, sizeof h.dir - 1);
        free(script);
        return EXIT_BAD_INPUT;
    }
    if (slash)
        snprintf(h.dir, sizeof h.dir, "%.*s", (int)(slash - script_path), script_path);
    else
        snprintf(h.dir, sizeof h.dir, ".");
    char name[256];
    if (strlen(slash ? slash + 1 : script_path) >= sizeof name) {
        fprintf(stderr, "droptest run: %s: the script's name is longer than %zu characters\n",
                script_path, sizeof name - 1);
        free(script);
        return EXIT_BAD_INPUT;
    }
    snprintf(name, sizeof name, "%s", slash ? slash + 1 : script_path);
    char *dot = strrchr(name, '.');
    if (dot && strcmp(dot, ".lua") == 0) *dot = '\0';

    struct sandbox_limits lim = {(size_t)(memory * 1048576.0), (long)instructions, seconds, 0};
    lua_State *L = sandbox_new(&lim, err, sizeof err);
    if (!L) {
        fprintf(stderr, "droptest run: %s\n", err);
        free(script);
        return EXIT_BAD_INPUT;
    }
    host_open(L, &h);
    int code = EXIT_BAD_INPUT;
    struct campaign c = {.L = L,
                         .host = &h,
                         .name = name,
                         .script_path = script_path,
                         .env_ref = LUA_NOREF,
                         .progress = isatty(STDERR_FILENO),
                         .interrupted = &interrupted};
    if (ldroptest_load_library(L, err, sizeof err)) {
        fprintf(stderr, "droptest run: the droptest library: %s\n", err);
        goto out;
    }
    running = L;
    struct sigaction sa; /* not signal(): its System V semantics reset the handler */
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    /* the plan: the script runs once, in the sandbox, with require limited to droptest */
    char chunkname[1100];
    snprintf(chunkname, sizeof chunkname, "@%s", script_path);
    int rc = campaign_run_script(&c, script, strlen(script), chunkname, err, sizeof err);
    lua_pushnil(L); /* the plan's name, read protected (raising when too long) */
    char name_err[512];
    if (sandbox_call(L, read_plan_name, name, name_err, sizeof name_err) && rc == 0) {
        snprintf(err, sizeof err, "%s", name_err);
        rc = -1;
    }
    if (rc) {
        if (!strstr(err, script_path)) { /* a memory error has no line: name the script */
            char named[4096];
            snprintf(named, sizeof named, "%s: %.3900s", script_path, err);
            snprintf(err, sizeof err, "%s", named);
        }
        print_script_error(err, "");
        if (!h.dry_run) record_failure(&h, db, name, script, "failed", err);
        goto out;
    }
    for (int i = 0; i < h.nparams; i++) {
        if (!h.param_used[i]) {
            fprintf(stderr,
                    "droptest run: --param %s: the script asks for no parameter of that "
                    "name (droptest.param)\n",
                    h.param_name[i]);
            goto out;
        }
    }
    if (h.dry_run) {
        lua_pushnil(L);
        if (sandbox_call(L, print_plan, &c, err, sizeof err)) {
            fprintf(stderr, "droptest run: the plan: %s\n", err);
            goto out;
        }
        code = EXIT_OK;
        goto out;
    }

    if (store_open(&h.store, db, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest run: %s\n", err);
        goto out;
    }
    char *params = params_json(&h);
    int found = 0;
    char shown[300];
    if (resume) {
        found = store_campaign_resumable(h.store, name, script, params, &h.campaign_id, err,
                                         sizeof err);
        if (found == 2) { /* one campaign mixing runs at two settings would pass for one */
            fprintf(stderr,
                    "droptest run: --resume: %s; resume with the same parameters, or run it "
                    "anew\n",
                    err);
            cJSON_free(params);
            goto out;
        }
        if (found < 0) {
            fprintf(stderr, "droptest run: %s\n", err);
            cJSON_free(params);
            goto out;
        }
        if (found)
            printf("resuming campaign %lld (%s)\n", (long long)h.campaign_id,
                   fields_term(shown, sizeof shown, name, 0));
        else
            printf("nothing to resume for %s: a new campaign\n",
                   fields_term(shown, sizeof shown, name, 0));
    }
    int begun = found || store_campaign_begin(h.store, name, script, params, &h.campaign_id, err,
                                              sizeof err) == 0;
    cJSON_free(params);
    if (!begun) {
        fprintf(stderr, "droptest run: %s\n", err);
        goto out;
    }
    /* if the watchdog must end the process, its message says how to go on */
    char note[1400];
    snprintf(note, sizeof note,
             "what was committed is kept: droptest run %s --resume (with the same --param "
             "values) continues campaign %lld",
             script_path, (long long)h.campaign_id);
    sandbox_watchdog_note(note);
    code = campaign_execute(&c);
    sandbox_watchdog_note(NULL);
    if (code == CAMPAIGN_SCRIPT_ERROR) {
        print_script_error(c.message, "");
        record_failure(&h, db, name, script, "failed", c.message);
    } else if (code == CAMPAIGN_INTERRUPTED) {
        print_script_error(c.message, "; --resume continues it");
        record_failure(&h, db, name, script, "interrupted", c.message);
        code = 128 + (interrupted ? interrupted : SIGINT); /* 130 by SIGINT, 143 by SIGTERM */
    } else if (store_campaign_end(h.store, h.campaign_id, "completed", NULL, err, sizeof err)) {
        fprintf(stderr, "droptest run: %s\n", err);
        code = EXIT_BAD_INPUT;
    }
out:
    running = NULL;
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    store_close(h.store);
    sandbox_close(L);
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
