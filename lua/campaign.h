/* campaign: carries out the plan a campaign script declared (docs/lua-api.md): the measured
 * data and the model runs, each stored in its own transaction, user metrics, verdicts,
 * comparisons, the script's hooks, reports and the summary. Or, for --dry-run, prints the plan
 * and touches nothing. */
#ifndef DROPTEST_CAMPAIGN_H
#define DROPTEST_CAMPAIGN_H

#include <signal.h>
#include <stdio.h>

#include <lua.h>

#include "host.h"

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
    /* filled while running */
    int runs, failed, resumed, measured;
    long long passed_criteria, failed_criteria;
    char message[4096]; /* a script error, with its traceback */
    int code;           /* the CAMPAIGN_ code of the protected execution */
};

/* Prints the plan (runs, measured data, criteria, comparisons, reports, parameters). */
void campaign_print_plan(struct campaign *c, FILE *out);

/* Carries the plan out into host->store and host->campaign_id (both set by the caller).
 * Returns one of the CAMPAIGN_ codes; c->message says why on a script error. */
int campaign_execute(struct campaign *c);

#endif
