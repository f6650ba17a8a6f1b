/* campaign: carries out the plan a campaign script declared (docs/lua-api.md): the measured
 * data and the model runs, each stored in its own transaction, user metrics, verdicts, then
 * the drop tests on a bench (benchtest.c) and the calibrations and designs (calibrun.c), the
 * comparisons, the script's hooks, reports and the summary. Or, for --dry-run, prints the
 * plan and touches nothing. */
#ifndef DROPTEST_CAMPAIGN_H
#define DROPTEST_CAMPAIGN_H

#include <signal.h>
#include <stdint.h>
#include <stdio.h>

#include <lua.h>

#include "host.h"
#include "ldroptest.h"
#include "progress.h"

struct pool_stream;

enum {
    CAMPAIGN_OK = 0,               /* every criterion passed */
    CAMPAIGN_CRITERION_FAILED = 1, /* a criterion failed */
    CAMPAIGN_SCRIPT_ERROR = 2,     /* the script or a gear is wrong */
    CAMPAIGN_RUNS_FAILED = 3,      /* runs failed */
    CAMPAIGN_INTERRUPTED = 130     /* SIGINT or SIGTERM */
};

struct campaign {
    lua_State *L;
    struct host *host;
    const char *name; /* the campaign's name */
    const char *script_path;
    int env_ref;  /* the script's environment, where its hooks live */
    int progress; /* print a progress line on stderr */
    volatile sig_atomic_t *interrupted;
    const char *history; /* --history: none, full or a rate in Hz; NULL: the plan's */
    int shard, shards;   /* --shard K/N: the plan's runs whose key falls in part K of N; 0: all */
    char *shard_plan;    /* a shard's campaign_judge_plan, kept with its parameters, or NULL */
    struct progress bar; /* the runs' progress line */
    /* filled while running */
    int runs, failed, resumed, measured;
    int tests_passed, tests_failed, tests_resumed; /* drop tests on a bench */
    long long passed_criteria, failed_criteria;
    char message[4096];         /* a script error, with its traceback */
    int code;                   /* the CAMPAIGN_ code of the protected execution */
    struct pool_stream *stream; /* the workers simulating the runs (--jobs), while they run */
};

/* Reads a history setting ("full", "none" or a rate in Hz above 0): *hz INFINITY, 0 or the
 * rate. Returns 0, or -1 when text is none of them. */
int campaign_history_parse(const char *text, double *hz);

/* Runs the script's text (chunkname "@FILE") once, as a script call, in a fresh environment
 * whose require finds only droptest, kept as c->env_ref: what builds the plan. Returns 0, or
 * -1 with the Lua error (file, line, traceback) in err. */
int campaign_run_script(struct campaign *c, const char *text, size_t len, const char *chunkname,
                        char *err, size_t errlen);

/* Prints the plan (runs, measured data, criteria, comparisons, reports, parameters). */
void campaign_print_plan(struct campaign *c, FILE *out);

/* ---- the campaign's own parts, which the drop tests on a bench (benchtest.c) share -------- */

/* Pushes plan[list]. */
void campaign_plan_list(lua_State *L, const char *list);

/* Records a script error (what: message) in c->message; returns -1. */
int campaign_script_error(struct campaign *c, const char *what, const char *msg);

/* A run's key in the plan: what --resume recognises a finished run by. */
void campaign_plan_key(char *out, size_t n, const char *what, const char *source,
                       const struct lgear *g, const struct lrig *rig, const struct lcondition *k,
                       const char *label, int index);

/* Whether the run of that plan key is this process's: always without --shard; with it, when
 * the key's FNV-1a 64-bit hash modulo N is K - 1 (the partition of docs/cli.md). */
int campaign_shard_owns(const struct campaign *c, const char *key);

/* How many runs the plan holds (a lazy sweep counted by its size). */
int campaign_plan_runs(lua_State *L);

/* The plan's comparisons and error criteria as the JSON text campaign_judge reads, with the
 * plan's numbers of runs and measured data (malloc'd, freed with cJSON_free), or NULL when out
 * of memory: what a shard keeps for the merge. */
char *campaign_judge_plan(lua_State *L);

/* Carries a judge plan out on a campaign's stored runs: its comparisons in order, then the
 * verdicts of its error criteria. What run does once its runs are stored, and merge once the
 * shards are. Returns 0, or -1 with err. */
int campaign_judge(struct store *s, int64_t campaign_id, const char *plan, char *err,
                   size_t errlen);

/* Verdicts of the metric and condition criteria that apply to one stored run. */
void campaign_run_verdicts(struct campaign *c, int64_t run_id, const char *source,
                           const struct lcondition *k);

/* Calls the script's hook `name` with the value on top of the stack (popped). Returns 0, or -1
 * on a script error. */
int campaign_call_hook(struct campaign *c, const char *name);

#define CAMPAIGN_MAX_USER_METRICS 64

struct campaign_user_metrics {
    struct store_metric extra[CAMPAIGN_MAX_USER_METRICS];
    char names[CAMPAIGN_MAX_USER_METRICS][64], units[CAMPAIGN_MAX_USER_METRICS][16];
    int n;
};

/* The script's user metrics of the result at index res (none for a failed run), which join
 * its metrics for the hooks. Returns 0, or -1 on a script error. */
int campaign_user_metrics(struct campaign *c, int res, struct campaign_user_metrics *um);

/* The gear of the table at idx (raises when it is not a loaded gear). */
struct lgear *campaign_field_gear(lua_State *L, int idx);

/* Carries out the plan's calibrations and orifice designs (calibrun.c). Returns 0, or -1 on a
 * script error. */
int calibrun_carry_out(struct campaign *c);

/* Carries out the plan's drop tests on a bench (benchtest.c). Returns 0, or -1 on a script
 * error or an interrupt. */
int benchtest_carry_out(struct campaign *c);

/* Prints the plan's drop tests, for --dry-run. */
void benchtest_print_plan(struct campaign *c, FILE *out);

/* Carries the plan out into host->store and host->campaign_id (both set by the caller).
 * Returns one of the CAMPAIGN_ codes; c->message says why on a script error. */
int campaign_execute(struct campaign *c);

#endif
