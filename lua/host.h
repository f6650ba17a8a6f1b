/* host: what the droptest Lua module needs to know of the `droptest run` that loaded it: the
 * campaign's folder (script paths are relative to it), the command line's parameters, the dry
 * run and resume flags, and the store and campaign once the plan is carried out. */
#ifndef DROPTEST_HOST_H
#define DROPTEST_HOST_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include <lua.h>

#include "store.h"

#define HOST_MAX_PARAMS 64

struct host {
    char dir[1024]; /* the campaign script's folder */
    const char *param_name[HOST_MAX_PARAMS];
    const char *param_value[HOST_MAX_PARAMS];
    int param_used[HOST_MAX_PARAMS];
    int nparams;
    int dry_run;
    int jobs;            /* processes for independent runs (calibrations, designs); 1: this one */
    struct store *store; /* NULL until the plan is carried out */
    int64_t campaign_id;
    volatile sig_atomic_t *interrupted; /* set by SIGINT and SIGTERM; a bench's waits end on it */
};

/* Opens the droptest.core module (luaL_Reg, one luaopen) for the Lua half; a script can
 * require "droptest" alone (ldroptest_require). h must outlive L. */
void host_open(lua_State *L, struct host *h);

/* The host a state was opened with. */
struct host *host_of(lua_State *L);

/* Resolves a path a script gave: relative to the campaign's folder. An absolute path or one
 * with a '..' component is refused unless the command line gave it as a --param value, or it
 * lies (without '..') under a folder the command line gave so; and so is one whose real path
 * (symbolic links followed, of its deepest existing folder for a file to be made) lies
 * outside the campaign's folder and outside whatever the command line gave.
 * Returns 0 with the path in out, or -1 with the reason in out. */
int host_path(const struct host *h, const char *path, char *out, size_t outlen);

/* Whether a path host_path gave lies, symbolic links followed, in the campaign's folder
 * itself (not only under a --param): 1 or 0. */
int host_path_inside(const struct host *h, const char *path);

#endif
