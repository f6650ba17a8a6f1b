/* fuzz_campaign: a campaign script as `droptest run --dry-run` runs it (lua/verb_run.c): in
 * the sandbox, the droptest library loaded, require limited to it, then the plan printed.
 * A dry run simulates nothing and opens no bench, and the limits are small (16 MiB, 2 million
 * instructions, 2 s), so that an input costs milliseconds. Gear and rig files are looked up in
 * tests/lua/, where the seeds find theirs. Oracle: no crash, no sanitizer report. */
#include <lauxlib.h>
#include <string.h>

#include "campaign.h"
#include "fuzz.h"
#include "ldroptest.h"
#include "sandbox.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static FILE *devnull;
    if (!devnull && !(devnull = fopen("/dev/null", "w"))) return 0;
    static volatile sig_atomic_t interrupted;
    struct host h = {.jobs = 1, .dry_run = 1, .interrupted = &interrupted};
    snprintf(h.dir, sizeof h.dir, "%s", DROPTEST_SOURCE_DIR "/tests/lua");
    char err[4096];
    struct sandbox_limits lim = {16u << 20, 2000000, 2.0, 0};
    lua_State *L = sandbox_new(&lim, err, sizeof err);
    if (!L) return 0;
    host_open(L, &h);
    struct campaign c = {.L = L,
                         .host = &h,
                         .name = "fuzz",
                         .script_path = "fuzz.lua",
                         .env_ref = LUA_NOREF,
                         .interrupted = &interrupted};
    if (ldroptest_load_library(L, err, sizeof err)) goto out;
    if (campaign_run_script(&c, (const char *)data, size, "@fuzz.lua", err, sizeof err) == 0)
        campaign_print_plan(&c, devnull);
out:
    sandbox_close(L);
    return 0;
}
