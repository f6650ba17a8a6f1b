#include "campaign.h"

#include <cjson/cJSON.h>
#include <lauxlib.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fields.h"
#include "headline.h"
#include "ldroptest.h"
#include "outfile.h"
#include "plot.h"
#include "pool.h"
#include "report.h"
#include "sandbox.h"
#include "store.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void campaign_plan_list(lua_State *L, const char *list)
{
    lua_getfield(L, LUA_REGISTRYINDEX, LDROPTEST_PLAN);
    lua_getfield(L, -1, list);
    lua_remove(L, -2);
}

struct lgear *campaign_field_gear(lua_State *L, int idx)
{
    ldroptest_rawfield(L, idx, "gear");
    struct lgear *g = ldroptest_checkgear(L, -1);
    lua_pop(L, 1);
    return g;
}

/* ---- walking the planned runs --------------------------------------------------------- */

/* The runs of the plan one after the other: plain entries as they are, lazy products made
 * one run at a time by the Lua half's plan.expand. */
struct run_iter {
    int entry, nentries;
    lua_Integer j, count; /* the next run of the current lazy entry, and its count */
};

int campaign_plan_runs(lua_State *L)
{
    campaign_plan_list(L, "runs");
    int n = (int)lua_rawlen(L, -1), total = 0;
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        ldroptest_rawfield(L, -1, "lazy");
        int lazy = lua_toboolean(L, -1);
        ldroptest_rawfield(L, -2, "count");
        total += lazy ? (int)lua_tointeger(L, -1) : 1;
        lua_pop(L, 3);
    }
    lua_pop(L, 1);
    return total;
}

/* Pushes the next run table. Returns 1, 0 at the end (nothing pushed), or -1 with err. */
static int next_run(lua_State *L, struct run_iter *it, char *err, size_t errlen)
{
    for (;;) {
        if (it->j < it->count) { /* inside a lazy product */
            lua_getfield(L, LUA_REGISTRYINDEX, LDROPTEST_PLAN);
            ldroptest_rawfield(L, -1, "expand");
            ldroptest_rawfield(L, -2, "runs");
            lua_rawgeti(L, -1, it->entry);
            lua_remove(L, -2);
            lua_pushinteger(L, it->j++);
            int rc = sandbox_pcall(L, 2, 1, err, errlen);
            lua_remove(L, rc ? -1 : -2); /* the plan table */
            return rc ? -1 : 1;
        }
        if (it->entry >= it->nentries) return 0;
        campaign_plan_list(L, "runs");
        lua_rawgeti(L, -1, ++it->entry);
        lua_remove(L, -2);
        ldroptest_rawfield(L, -1, "lazy");
        int lazy = lua_toboolean(L, -1);
        lua_pop(L, 1);
        if (!lazy) return 1;
        ldroptest_rawfield(L, -1, "count");
        it->count = lua_tointeger(L, -1);
        it->j = 0;
        lua_pop(L, 2);
    }
}

static struct run_iter runs_begin(lua_State *L)
{
    campaign_plan_list(L, "runs");
    struct run_iter it = {0, (int)lua_rawlen(L, -1), 0, 0};
    lua_pop(L, 1);
    return it;
}

/* ---- the dry run ---------------------------------------------------------------------- */

int campaign_run_script(struct campaign *c, const char *text, size_t len, const char *chunkname,
                        char *err, size_t errlen)
{
    lua_State *L = c->L;
    if (luaL_loadbufferx(L, text, len, chunkname, "t") != LUA_OK) { /* text only, no bytecode */
        snprintf(err, errlen, "%s", lua_tostring(L, -1));
        lua_pop(L, 1);
        return -1;
    }
    sandbox_push_env(L);
    lua_pushcfunction(L, ldroptest_require);
    lua_setfield(L, -2, "require");
    lua_pushvalue(L, -1);
    c->env_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    lua_setupvalue(L, -2, 1); /* the chunk's _ENV */
    return sandbox_pcall(L, 0, 0, err, errlen);
}

/* Prints each entry of the plan's list (item with the entry at t): under "heading: n" when a
 * heading is given, else after a blank line before the first. */
static void print_list(lua_State *L, FILE *out, const char *list, const char *heading,
                       void (*item)(lua_State *L, int t, FILE *out))
{
    campaign_plan_list(L, list);
    int n = (int)lua_rawlen(L, -1);
    if (heading) fprintf(out, "\n%s: %d\n", heading, n);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        if (i == 1 && !heading) fputc('\n', out);
        item(L, t, out);
        lua_settop(L, t - 1);
    }
    lua_pop(L, 1);
}

static void print_measured(lua_State *L, int t, FILE *out)
{
    char label[256], source[128], kind[32], err[1024];
    struct lcondition k;
    ldroptest_rawfield(L, t, "condition");
    ldroptest_condition(L, -1, &k, err, sizeof err);
    lua_pop(L, 1);
    fprintf(out, "  %-20s %-10s %-28s sink %.3f m/s, lift %.3f, height %.4f m:",
            ldroptest_field_string(L, t, "source", source, sizeof source),
            ldroptest_field_string(L, t, "kind", kind, sizeof kind),
            ldroptest_field_string(L, t, "label", label, sizeof label), k.c.sink_speed,
            k.c.lift_ratio, k.c.release_height);
    ldroptest_rawfield(L, t, "figures");
    lua_pushnil(L);
    while (lua_istable(L, -2) && lua_next(L, -2)) {
        fprintf(out, " %s = %g", lua_type(L, -2) == LUA_TSTRING ? lua_tostring(L, -2) : "?",
                lua_tonumber(L, -1));
        lua_pop(L, 1);
    }
    fputc('\n', out);
}

static void print_criterion(lua_State *L, int t, FILE *out)
{
    char name[256], unit[32], src[128], tag[64];
    fprintf(out, "  %s   (limit %g %s%s%s%s%s)\n",
            ldroptest_field_string(L, t, "name", name, sizeof name),
            ldroptest_field_number(L, t, "limit", NAN),
            ldroptest_field_string(L, t, "unit", unit, sizeof unit),
            *ldroptest_field_string(L, t, "source", src, sizeof src) ? ", on " : "", src,
            *ldroptest_field_string(L, t, "tag", tag, sizeof tag) ? ", tag " : "", tag);
}

static void print_metric(lua_State *L, int t, FILE *out)
{
    char name[128], unit[32];
    fprintf(out, "user metric %s (%s)\n", ldroptest_field_string(L, t, "name", name, sizeof name),
            ldroptest_field_string(L, t, "unit", unit, sizeof unit));
}

static void print_report(lua_State *L, int t, FILE *out)
{
    char fmt[16], path[1024];
    fprintf(out, "report %s to %s\n", ldroptest_field_string(L, t, "format", fmt, sizeof fmt),
            *ldroptest_field_string(L, t, "out", path, sizeof path) ? path : "standard output");
}

static void print_calibration(lua_State *L, int t, FILE *out)
{
    char name[128], model[32];
    ldroptest_rawfield(L, t, "design");
    int design = lua_toboolean(L, -1);
    lua_pop(L, 1);
    ldroptest_rawfield(L, t, "parameters");
    int np = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0;
    lua_pop(L, 1);
    ldroptest_field_string(L, t, "name", name, sizeof name);
    ldroptest_field_string(L, t, "model", model, sizeof model);
    if (design)
        fprintf(out, "orifice design %s (%s model)\n", name, model);
    else
        fprintf(out, "calibration %s (%s model, %d parameters)\n", name, model, np);
}

static void print_plot(lua_State *L, int t, FILE *out)
{
    char kind[32], path[1024];
    fprintf(out, "plot %s to %s\n", ldroptest_field_string(L, t, "kind", kind, sizeof kind),
            ldroptest_field_string(L, t, "out", path, sizeof path));
}

/* What a planned run's table says (read_head, below). */
struct run_head {
    struct lgear *g;
    struct lrig *rig;
    struct lcondition k;
    int cond;
    char model_name[32], label[256], key[1024];
};
static int read_head(lua_State *L, int t, int index, struct run_head *h, char *err, size_t errlen);

void campaign_print_plan(struct campaign *c, FILE *out)
{
    lua_State *L = c->L;
    char label[256], model[64];
    struct lcondition k;
    char err[1024];
    fprintf(out, "campaign %s (%s): dry run, nothing simulated or stored\n", c->name,
            c->script_path);
    for (int i = 0; i < c->host->nparams; i++)
        fprintf(out, "  parameter %s = %s\n", c->host->param_name[i], c->host->param_value[i]);

    int n = campaign_plan_runs(L), listed = 0;
    fprintf(out, "\nruns: %d\n", n);
    if (n)
        fprintf(out, "  %4s  %-12s  %-28s  %9s  %6s  %9s  %9s  %-8s  %s\n", "#", "model", "gear",
                "sink m/s", "lift N", "height m", "mass kg", "tag", "label");
    struct run_iter it = runs_begin(L);
    for (int i = 1; next_run(L, &it, err, sizeof err) == 1; i++) {
        int t = lua_gettop(L);
        if (c->shards > 1) { /* a shard's dry run lists the runs that shard carries out */
            struct run_head h;
            int owned =
                read_head(L, t, i, &h, err, sizeof err) == 0 && campaign_shard_owns(c, h.key);
            lua_settop(L, t);
            if (!owned) {
                lua_pop(L, 1);
                continue;
            }
        }
        listed++;
        struct lgear *g = campaign_field_gear(L, t);
        ldroptest_rawfield(L, t, "condition");
        ldroptest_condition(L, -1, &k, err, sizeof err);
        lua_pop(L, 1);
        /* the gear's whole name, so that two variants ("... [strut.oil.main.orifice=...]")
         * are told apart, and the drop mass a condition may set below the gear's */
        fprintf(out, "  %4d  %-12s  %-28s  %9.3f  %6.3f  %9.4f  %9.1f  %-8s  %s\n", i,
                ldroptest_field_string(L, t, "model", model, sizeof model), g->g.name,
                k.c.sink_speed, k.c.lift_ratio, k.c.release_height,
                drop_condition_mass(&k.c, &g->g), k.tag,
                ldroptest_field_string(L, t, "label", label, sizeof label));
        lua_pop(L, 1);
    }
    if (c->shards > 1)
        fprintf(
            out,
            "shard %d/%d: %d of the plan's %d runs listed (by the hash of each run's plan key)\n",
            c->shard, c->shards, listed, n);

    print_list(L, out, "measured", "measured and reference data", print_measured);
    benchtest_print_plan(c, out);
    print_list(L, out, "criteria", "criteria", print_criterion);
    print_list(L, out, "metrics", NULL, print_metric);
    print_list(L, out, "reports", NULL, print_report);
    print_list(L, out, "calibrations", NULL, print_calibration);
    print_list(L, out, "plots", NULL, print_plot);
}

/* ---- carrying the plan out -------------------------------------------------------------- */

int campaign_script_error(struct campaign *c, const char *what, const char *msg)
{
    snprintf(c->message, sizeof c->message, "%.200s: %.3800s", what, msg);
    return -1;
}

/* A run's key in the plan: what --resume recognises a finished run by. */
void campaign_plan_key(char *out, size_t n, const char *what, const char *source,
                       const struct lgear *g, const struct lrig *rig, const struct lcondition *k,
                       const char *label, int index)
{
    int len = snprintf(out, n, "%s#%d|%s|%s|%.17g|%.17g|%.17g|%.17g|%s|%s", what, index, source,
                       g->hash, k->c.sink_speed, k->c.lift_ratio, k->c.release_height,
                       k->c.drop_mass, k->tag, label);
    /* only what was added later extends the key, so that older plans resume as they were */
    if (len > 0 && (size_t)len < n && (rig || k->c.attitude != 0.0 || k->c.horizontal_speed != 0.0))
        snprintf(out + len, n - (size_t)len, "|%s|%.17g|%.17g", rig ? rig->hash : "", k->c.attitude,
                 k->c.horizontal_speed);
}

static int compare_values(double v, const char *op, double limit)
{
    if (!isfinite(v)) return 0;
    if (strcmp(op, "<") == 0) return v < limit;
    if (strcmp(op, "<=") == 0) return v <= limit;
    if (strcmp(op, ">") == 0) return v > limit;
    return v >= limit;
}

/* The value of a metric or condition criterion for a run. */
static double criterion_value(struct campaign *c, const char *kind, const char *quantity,
                              const struct lcondition *k, int64_t run_id)
{
    lua_State *L = c->L;
    if (strcmp(kind, "condition") == 0) {
        if (strcmp(quantity, "sink_speed") == 0) return k->c.sink_speed;
        if (strcmp(quantity, "lift_ratio") == 0) return k->c.lift_ratio;
        if (strcmp(quantity, "release_height") == 0) return k->c.release_height;
        if (strcmp(quantity, "drop_mass") == 0) return k->c.drop_mass;
        if (strcmp(quantity, "horizontal_speed") == 0) return k->c.horizontal_speed;
        return k->c.attitude;
    }
    double v = NAN;
    char err[512];
    if (store_run_metric(c->host->store, run_id, quantity, &v, err, sizeof err) < 0)
        luaL_error(L, "%s", err);
    return v;
}

/* Verdicts of the metric and condition criteria that apply to one stored run. */
void campaign_run_verdicts(struct campaign *c, int64_t run_id, const char *source,
                           const struct lcondition *k)
{
    lua_State *L = c->L;
    char err[1024], kind[32], quantity[128], op[4], src[128], tag[64];
    campaign_plan_list(L, "criteria");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        ldroptest_field_string(L, t, "kind", kind, sizeof kind);
        ldroptest_field_string(L, t, "source", src, sizeof src);
        ldroptest_field_string(L, t, "tag", tag, sizeof tag);
        int applies = strcmp(kind, "error") != 0 && (!*src || strcmp(src, source) == 0) &&
                      (!*tag || strcmp(tag, k->tag) == 0);
        if (applies) {
            double v = criterion_value(
                c, kind, ldroptest_field_string(L, t, "quantity", quantity, sizeof quantity), k,
                run_id);
            int passed = compare_values(v, ldroptest_field_string(L, t, "op", op, sizeof op),
                                        ldroptest_field_number(L, t, "limit", NAN));
            if (store_put_verdict(c->host->store, (int64_t)ldroptest_field_number(L, t, "id", 0),
                                  run_id, v, passed, err, sizeof err))
                luaL_error(L, "%s", err);
        }
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

/* Calls the hook `name` of the script with the value on top of the stack (popped). */
int campaign_call_hook(struct campaign *c, const char *name)
{
    lua_State *L = c->L;
    lua_rawgeti(L, LUA_REGISTRYINDEX, c->env_ref);
    lua_pushstring(L, name);
    lua_rawget(L, -2); /* raw: the environment raises on unknown globals */
    lua_remove(L, -2);
    if (!lua_isfunction(L, -1)) {
        lua_pop(L, 2);
        return 0;
    }
    lua_insert(L, -2);
    char err[4096];
    if (sandbox_pcall(L, 1, 0, err, sizeof err)) return campaign_script_error(c, name, err);
    return 0;
}

/* The runs' progress line (progress.h), from the first run's start t0. */
static void progress(struct campaign *c, int done, int total, double t0)
{
    if (done == 1) progress_begin(&c->bar, c->progress && total > 3, "runs", total);
    c->bar.t0 = t0;
    char failed[32];
    snprintf(failed, sizeof failed, "%d failed", c->failed);
    progress_update(&c->bar, done, failed);
    if (done == total) progress_end(&c->bar);
}

static int put_measured(struct campaign *c)
{
    lua_State *L = c->L;
    char err[1024], source[128], kind[32], label[256], key[1024];
    campaign_plan_list(L, "measured");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        struct lgear *g = campaign_field_gear(L, t);
        struct lcondition k;
        ldroptest_rawfield(L, t, "condition");
        if (ldroptest_condition(L, -1, &k, err, sizeof err))
            return campaign_script_error(c, "measured", err);
        lua_pop(L, 1);
        ldroptest_field_string(L, t, "source", source, sizeof source);
        if (store_source(
                c->host->store, source, ldroptest_field_string(L, t, "kind", kind, sizeof kind),
                ldroptest_field_string(L, t, "label", label, sizeof label), err, sizeof err))
            return campaign_script_error(c, "measured", err);
        campaign_plan_key(key, sizeof key, "measured", source, g, NULL, &k, label, i);
        int64_t run_id;
        int done =
            store_run_done(c->host->store, c->host->campaign_id, key, &run_id, err, sizeof err);
        if (done < 0) return campaign_script_error(c, "measured", err);
        if (!done) {
            struct drop_result r;
            memset(&r, 0, sizeof r);
            metrics_clear(&r.metrics);
            ldroptest_rawfield(L, t, "figures");
            lua_pushnil(L);
            while (lua_istable(L, -2) && lua_next(L, -2)) {
                int m = lua_type(L, -2) == LUA_TSTRING ? metrics_find(lua_tostring(L, -2)) : -1;
                if (m >= 0) r.metrics.v[m] = lua_tonumber(L, -1);
                lua_pop(L, 1);
            }
            lua_pop(L, 1);
            struct store_run sr = {.campaign_id = c->host->campaign_id,
                                   .gear = &g->g,
                                   .gear_origin = g->origin,
                                   .gear_hash = g->hash,
                                   .condition = &k.c,
                                   .source = source,
                                   .label = label,
                                   .result = &r,
                                   .wall_time = -1.0,
                                   .plan_key = key,
                                   .tag = *k.tag ? k.tag : NULL};
            if (store_put_run(c->host->store, &sr, NULL, err, sizeof err))
                return campaign_script_error(c, "measured", err);
        }
        c->measured++;
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return 0;
}

int campaign_user_metrics(struct campaign *c, int res, struct campaign_user_metrics *um)
{
    lua_State *L = c->L;
    char err[4096];
    const struct drop_result *held = ldroptest_result(L, res);
    um->n = 0;
    campaign_plan_list(L, "metrics");
    int nm = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= nm && !held->failed && um->n < CAMPAIGN_MAX_USER_METRICS; i++) {
        lua_rawgeti(L, -1, i);
        int m = lua_gettop(L), k = um->n;
        ldroptest_field_string(L, m, "name", um->names[k], sizeof um->names[k]);
        ldroptest_field_string(L, m, "unit", um->units[k], sizeof um->units[k]);
        ldroptest_rawfield(L, m, "fn");
        lua_pushvalue(L, res);
        char what[128];
        snprintf(what, sizeof what, "user metric %s", um->names[k]);
        if (sandbox_pcall(L, 1, 1, err, sizeof err)) {
            lua_settop(L, res);
            return campaign_script_error(c, what, err);
        }
        int isnum;
        double v = lua_tonumberx(L, -1, &isnum);
        lua_pop(L, 2);
        if (!isnum) {
            lua_settop(L, res);
            return campaign_script_error(c, what, "the function returned no number");
        }
        /* NaN or an infinity: no value, as a built-in metric that does not apply (not stored;
         * a criterion on it then fails as missing) */
        if (!isfinite(v)) continue;
        um->extra[k] = (struct store_metric){um->names[k], v, um->units[k]};
        um->n++;
    }
    lua_pop(L, 1);
    /* the user metrics join the result's metrics, for the hooks */
    lua_getiuservalue(L, res, 1);
    lua_createtable(L, 0, um->n);
    for (int i = 0; i < um->n; i++) {
        lua_pushnumber(L, um->extra[i].value);
        lua_setfield(L, -2, um->extra[i].name);
    }
    lua_setfield(L, -2, "user_metrics");
    lua_pop(L, 1);
    return 0;
}

int campaign_history_parse(const char *text, double *hz)
{
    char *end;
    if (strcmp(text, "full") == 0) return *hz = INFINITY, 0;
    if (strcmp(text, "none") == 0) return *hz = 0.0, 0;
    if (strpbrk(text, "xXpP")) return -1; /* strtod's hexadecimal floats: not a rate in Hz */
    *hz = strtod(text, &end);
    return end != text && *end == '\0' && *hz > 0.0 && isfinite(*hz) ? 0 : -1;
}

/* What run t keeps of its history, sampled at its rate: *stride 0 (none), 1 (every sample) or
 * k, every k-th sample, k = round(rate / kept rate) (at least 1), from --history or the plan's
 * history field; *kept the rate kept (Hz; 0: none). Returns 0, or -1 with err naming the
 * field, its value and what was expected. */
static int history_stride(struct campaign *c, int t, int *stride, double *kept, char *err,
                          size_t errlen)
{
    lua_State *L = c->L;
    struct drop_options defaults;
    drop_options_default(&defaults);
    double rate = ldroptest_field_number(L, t, "rate", defaults.rate), hz = INFINITY;
    const char *from = "--history";
    if (c->history) {
        campaign_history_parse(c->history, &hz); /* checked by the verb */
    } else {
        from = "history";
        ldroptest_rawfield(L, t, "history");
        if (lua_type(L, -1) == LUA_TSTRING)
            campaign_history_parse(lua_tostring(L, -1), &hz);
        else if (lua_type(L, -1) == LUA_TNUMBER)
            hz = lua_tonumber(L, -1);
        lua_pop(L, 1); /* the plan checked its form (droptest.run) */
    }
    if (hz > rate && isfinite(hz)) {
        snprintf(
            err, errlen,
            "%s = %g Hz: above the run's rate of %g Hz; expected a rate from above 0 to %g Hz, "
            "\"full\" or \"none\"",
            from, hz, rate, rate);
        return -1;
    }
    /* every k-th sample; a rate so low that k would not fit keeps the first sample alone */
    double k = hz == 0.0 ? 0.0 : isfinite(hz) ? fmax(1.0, round(rate / hz)) : 1.0;
    *stride = k > INT_MAX ? INT_MAX : (int)k;
    *kept = *stride ? rate / *stride : 0.0;
    return 0;
}

/* Keeps every stride-th sample of h, in place (the first, then each stride-th after it). */
static void decimate_history(struct drop_history *h, int stride)
{
    if (stride <= 1 || h->n == 0) return;
    size_t kept = (h->n - 1) / (size_t)stride + 1, row = (size_t)h->nch;
    for (size_t i = 1; i < kept; i++)
        memmove(h->data + i * row, h->data + i * (size_t)stride * row, row * sizeof *h->data);
    h->n = kept;
}

/* ---- the runs ahead: simulated in worker processes, carried out here in plan order --------- */

/* The planned runs read ahead of the one carried out: their tables in a Lua table (by plan
 * index) and those whose simulation went to a worker, answered in plan order. */
struct ahead {
    int win;    /* the stack index of the table of run tables (also at window_key) */
    int size;   /* how many runs may be read ahead: 1 without workers */
    int read;   /* the plan's runs read so far */
    int failed; /* reading run read + 1 failed: err says why */
    char err[1024];
    struct pool_stream *stream; /* NULL: every run simulated here */
    unsigned long serial;       /* the last gear or rig the workers hold */
    struct ldroptest_job *sent; /* sent[i % size]: run i's simulation if it went to a worker
                                 * (g NULL if not) */
    double held;   /* bytes of the histories sent and not yet taken (held by the stream) */
    int said_lost; /* a lost worker was said */
};

/* The bytes of histories the runs read ahead may hold at once in this process (answers come
 * back as the workers make them and wait for their turn): beyond it no run is read ahead but
 * the one to carry out, so that 16 runs a worker of full histories at a high rate (megabytes
 * each, 1 024 runs at --jobs 64) are not all held here, uncounted by --max-memory. */
#define AHEAD_BYTES (32.0 * 1048576.0)

/* AHEAD_BYTES, or the memory limit when it is less (--max-memory 8). */
static double ahead_bytes(lua_State *L)
{
    double limit = (double)sandbox_memory_limit(L);
    return limit > 0 && limit < AHEAD_BYTES ? limit : AHEAD_BYTES;
}

/* The bytes of the history a run sent to a worker answers with. */
static double job_history_bytes(const struct ldroptest_job *j)
{
    if (!j->o.keep_history) return 0.0;
    double rows = floor(j->o.duration * j->o.rate + 1e-9) + 1;
    return rows * (j->rig ? DROP_NCH_RIG : DROP_NCH_TWOMASS) * sizeof(double);
}

static const char window_key = 'w'; /* the registry's key of the window's table */

/* What a worker answers for a run: this, then the history's rows when it kept one. */
struct answer {
    struct drop_result r; /* r.history.data: non-NULL when rows follow */
    double wall;
};

/* A worker's run (pool_task): simulated as ldroptest_run_table simulates it. */
static void simulate_task(void *ctx, const void *arg, struct pool_answer *a)
{
    (void)ctx;
    const struct ldroptest_job *j = arg;
    struct answer ans;
    memset(&ans, 0, sizeof ans);
    double t0 = now();
    drop_run(j->g, j->rig, j->model, &j->c, &j->o, &ans.r);
    ans.wall = now() - t0;
    pool_answer(a, &ans, sizeof ans);
    const struct drop_history *h = &ans.r.history;
    if (h->data) pool_answer(a, h->data, h->n * (size_t)h->nch * sizeof(double));
    drop_result_free(&ans.r);
}

/* The oldest answer of the stream into *r (the history allocated as the run made it, so that
 * it counts the same against --max-memory). Returns 0, or -1 (a worker lost: nothing to free). */
static int take_answer(struct pool_stream *s, struct drop_result *r, double *wall)
{
    struct answer ans;
    if (pool_stream_read(s, &ans, sizeof ans)) return -1;
    *r = ans.r;
    *wall = ans.wall;
    struct drop_history *h = &r->history;
    if (h->data) {
        size_t cap = h->cap > h->n ? h->cap : h->n, width = (size_t)h->nch * sizeof(double);
        h->data = malloc(cap * width > 0 ? cap * width : 1);
        if (!h->data || pool_stream_read(s, h->data, h->n * width)) {
            free(h->data);
            h->data = NULL;
            return -1;
        }
    }
    pool_stream_next(s);
    return 0;
}

/* What a planned run's table says: its gear, rig, condition (the table at cond), model name,
 * label and key. Returns 0, or -1 with err (a bad condition). */

static int read_head(lua_State *L, int t, int index, struct run_head *h, char *err, size_t errlen)
{
    h->g = campaign_field_gear(L, t);
    ldroptest_rawfield(L, t, "condition");
    h->cond = lua_gettop(L);
    if (ldroptest_condition(L, h->cond, &h->k, err, errlen)) return -1;
    ldroptest_field_string(L, t, "model", h->model_name, sizeof h->model_name);
    ldroptest_field_string(L, t, "label", h->label, sizeof h->label);
    h->rig = ldroptest_field_rig(L, t);
    campaign_plan_key(h->key, sizeof h->key, "run", h->model_name, h->g, h->rig, &h->k, h->label,
                      index);
    return 0;
}

struct send_call {
    struct campaign *c;
    struct ahead *a;
    int t, index;
    struct ldroptest_job *sent;
};

/* Sends the run table at s->t to a worker when it is to be simulated, by the plan's gears and
 * rigs, without a Lua lift law (under sandbox_protect: what raises is left to the run's turn). */
static int send_run(lua_State *L)
{
    struct send_call *s = lua_touserdata(L, 1);
    lua_rawgetp(L, LUA_REGISTRYINDEX, &window_key);
    lua_rawgeti(L, -1, s->index);
    s->t = lua_gettop(L);
    struct run_head h;
    struct ldroptest_job j;
    char err[1024];
    int64_t run_id;
    if (read_head(L, s->t, s->index, &h, err, sizeof err)) return 0;
    if (!campaign_shard_owns(s->c, h.key)) return 0; /* another shard's */
    if (store_run_done(s->c->host->store, s->c->host->campaign_id, h.key, &run_id, err,
                       sizeof err) != 0)
        return 0; /* done before, or a database error to say in turn */
    int stride;   /* what the run keeps of its history (--history, its plan's history) */
    double kept;
    if (history_stride(s->c, s->t, &stride, &kept, err, sizeof err)) return 0; /* said in turn */
    if (!ldroptest_run_job(L, s->t, stride > 0, &j) || j.serial > s->a->serial) return 0;
    if (pool_stream_send(s->a->stream, &j) == 0) {
        *s->sent = j;
        s->a->held += job_history_bytes(&j);
    } else if (!*s->c->interrupted && !s->a->said_lost) { /* it runs here in its turn */
        s->a->said_lost = 1;
        progress_clear(&s->c->bar);
        fprintf(stderr,
                "droptest run: run %d: a worker process was lost; the run is simulated here\n",
                s->index);
    }
    return 0;
}

/* Reads the plan's runs up to run `upto` into the window (at most a->size ahead of the run
 * carried out), handing their simulations to the workers. */
static void read_ahead(struct campaign *c, struct ahead *a, struct run_iter *it, int upto)
{
    lua_State *L = c->L;
    /* upto - a->size + 1: the run to carry out, always read */
    while (a->read < upto && !a->failed &&
           !(a->read >= upto - a->size + 1 && a->held > ahead_bytes(L))) {
        int got = next_run(L, it, a->err, sizeof a->err);
        if (got < 0) a->failed = 1;
        if (got <= 0) return;
        int i = ++a->read;
        lua_rawseti(L, a->win, i);
        struct send_call s = {c, a, 0, i, &a->sent[i % a->size]};
        char err[1024];
        s.sent->g = NULL;
        if (a->stream && !*c->interrupted) sandbox_protect(L, send_run, &s, err, sizeof err);
    }
}

/* One planned run: simulated (here, or taken from the worker it went to) or found done, its
 * user metrics, stored, its verdicts, its hook. Returns 0, or -1 on a script error. */
static int carry_out_run(struct campaign *c, int t, int index, struct ahead *a)
{
    lua_State *L = c->L;
    char err[4096];
    int top = t - 1; /* the run table goes too */
    struct run_head h;
    if (read_head(L, t, index, &h, err, sizeof err)) return campaign_script_error(c, "run", err);
    if (!campaign_shard_owns(c, h.key)) { /* another shard's run */
        lua_settop(L, top);
        return 0;
    }
    struct lgear *g = h.g;
    struct lrig *rig = h.rig;
    int cond = h.cond;
    const char *model_name = h.model_name, *label = h.label, *key = h.key;
    struct lcondition k = h.k;

    /* a run sent to a worker was found not done then: none but this one stores it */
    const struct ldroptest_job *sent = a->stream ? &a->sent[index % a->size] : NULL;
    if (sent && !sent->g) sent = NULL;
    int64_t run_id = 0;
    int done =
        sent ? 0
             : store_run_done(c->host->store, c->host->campaign_id, key, &run_id, err, sizeof err);
    if (done < 0) return campaign_script_error(c, "run", err);
    if (done) { /* finished before an interruption: kept, not redone, counted (a failed one
                 * too); its verdicts again */
        int failed = store_run_failed(c->host->store, run_id, err, sizeof err);
        if (failed < 0) return campaign_script_error(c, "run", err);
        c->resumed++;
        c->failed += failed;
        campaign_run_verdicts(c, run_id, model_name, &k);
        lua_settop(L, top);
        return 0;
    }

    int stride;
    double kept_rate;
    if (history_stride(c, t, &stride, &kept_rate, err, sizeof err))
        return campaign_script_error(c, "run", err);
    struct drop_result r;
    enum drop_model model;
    double wall = 0.0;
    int simulated = 0;
    if (sent) { /* its history must fit now, as a run here checks it */
        if (ldroptest_history_fits(L, &sent->o, sent->rig != NULL, err, sizeof err))
            return campaign_script_error(c, "run", err);
        a->held -= job_history_bytes(sent);
        simulated = take_answer(a->stream, &r, &wall) == 0;
        if (!simulated) { /* a worker lost (or the wait stopped): the rest run here */
            pool_stream_close(a->stream);
            a->stream = c->stream = NULL;
            a->held = 0.0;
            if (*c->interrupted) { /* stopped while waiting: not simulated here after all */
                lua_settop(L, top);
                return -1;
            }
            progress_clear(&c->bar);
            fprintf(stderr,
                    "droptest run: run %d: a worker process was lost; the rest of the runs are "
                    "simulated here, one at a time\n",
                    index);
        }
    }
    if (!simulated) {
        double t0 = now();
        if (ldroptest_run_table(L, t, stride > 0, &r, &k, &model, err, sizeof err))
            return campaign_script_error(c, "run", err);
        wall = now() - t0;
    }
    if (r.failed && *c->interrupted) {
        /* the interrupt stopped it (a lift law's Lua call raises it): not a failed run, not
         * stored; --resume makes it */
        drop_result_free(&r);
        lua_settop(L, top);
        return -1;
    }
    if (r.failed) {
        c->failed++;
        progress_clear(&c->bar);      /* the message on a line of its own, not after the progress */
        char shown[sizeof r.message]; /* the message as stored; on the terminal, no escapes */
        fprintf(stderr, "droptest run: run %d (%s, %g m/s) failed: %s\n", index, model_name,
                k.c.sink_speed, fields_term(shown, sizeof shown, r.message, 1));
    }
    ldroptest_push_result(L, &r, model_name, label, k.tag, 0, cond);
    int res = lua_gettop(L);
    struct drop_result *held = ldroptest_result(L, res);
    decimate_history(&held->history, stride); /* the metrics are the full run's */
    if (stride == 0) held->history.n = 0;     /* none kept, whoever simulated it */

    /* user metrics, before the run is stored: all of it goes in one transaction */
    struct campaign_user_metrics um;
    if (campaign_user_metrics(c, res, &um)) {
        ldroptest_close_result(L, res);
        return -1;
    }

    struct drop_options defaults; /* what the run used where its table was silent */
    drop_options_default(&defaults);
    struct store_run sr = {.campaign_id = c->host->campaign_id,
                           .gear = &g->g,
                           .gear_origin = g->origin,
                           .gear_hash = g->hash,
                           .condition = &k.c,
                           .source = model_name,
                           .label = *label ? label : NULL,
                           .result = held,
                           .rate = kept_rate,
                           .rtol = ldroptest_field_number(L, t, "rtol", defaults.rtol),
                           .wall_time = wall,
                           .plan_key = key,
                           .tag = *k.tag ? k.tag : NULL,
                           .extra = um.extra,
                           .nextra = um.n,
                           .rig = rig ? &rig->r : NULL,
                           .rig_origin = rig ? rig->origin : NULL};
    if (store_put_run(c->host->store, &sr, &run_id, err, sizeof err)) {
        ldroptest_close_result(L, res);
        return campaign_script_error(c, "storing the run", err);
    }
    c->runs++;
    campaign_run_verdicts(c, run_id, model_name, &k);
    lua_getiuservalue(L, res, 1);
    lua_pushinteger(L, run_id);
    lua_setfield(L, -2, "run_id");
    lua_pop(L, 1);

    lua_pushvalue(L, res);
    int rc = campaign_call_hook(c, held->failed ? "on_failure" : "on_run");
    ldroptest_close_result(L, res); /* the history goes now, not at the next collection */
    lua_settop(L, top);
    return rc;
}

int campaign_shard_owns(const struct campaign *c, const char *key)
{
    if (c->shards <= 1) return 1;
    /* FNV-1a, 64 bits (Fowler, Noll and Vo; the offset basis and prime of its definition) */
    uint64_t h = 14695981039346656037ULL;
    for (const unsigned char *p = (const unsigned char *)key; *p; p++)
        h = (h ^ *p) * 1099511628211ULL;
    return h % (uint64_t)c->shards == (uint64_t)(c->shard - 1);
}

/* A [reference, candidate] pair (candidate NULL: every other source) into the list. */
static void add_pair(cJSON *list, const char *reference, const char *candidate)
{
    cJSON *p = cJSON_CreateArray();
    cJSON_AddItemToArray(p, cJSON_CreateString(reference));
    cJSON_AddItemToArray(p, candidate ? cJSON_CreateString(candidate) : cJSON_CreateNull());
    cJSON_AddItemToArray(list, p);
}

char *campaign_judge_plan(lua_State *L)
{
    char ref[128], cand[128], kind[32];
    cJSON *root = cJSON_CreateObject();
    cJSON *pairs = cJSON_AddArrayToObject(root, "compare");
    campaign_plan_list(L, "compare");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        ldroptest_field_string(L, -1, "reference", ref, sizeof ref);
        ldroptest_rawfield(L, -1, "candidates");
        int nc = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0;
        if (nc == 0) add_pair(pairs, ref, NULL);
        for (int j = 1; j <= nc; j++) {
            lua_rawgeti(L, -1, j);
            snprintf(cand, sizeof cand, "%s", luaL_optstring(L, -1, ""));
            lua_pop(L, 1);
            add_pair(pairs, ref, cand);
        }
        lua_pop(L, 2);
    }
    lua_pop(L, 1);
    if (n == 0) { /* by default, everything against each measured source */
        campaign_plan_list(L, "measured");
        int nm = (int)lua_rawlen(L, -1);
        for (int i = 1; i <= nm; i++) {
            lua_rawgeti(L, -1, i);
            ldroptest_field_string(L, -1, "kind", kind, sizeof kind);
            ldroptest_field_string(L, -1, "source", ref, sizeof ref);
            if (strcmp(kind, "measured") == 0) add_pair(pairs, ref, NULL);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }

    cJSON_AddNumberToObject(root, "runs", campaign_plan_runs(L));
    campaign_plan_list(L, "measured");
    cJSON_AddNumberToObject(root, "measured", (double)lua_rawlen(L, -1));
    lua_pop(L, 1);
    cJSON *errors = cJSON_AddArrayToObject(root, "errors");
    campaign_plan_list(L, "criteria");
    n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        char text[256];
        if (strcmp(ldroptest_field_string(L, t, "kind", kind, sizeof kind), "error") == 0) {
            cJSON *e = cJSON_CreateObject();
            static const char *const fields[] = {"name", "quantity", "op", "unit", "source", "tag"};
            for (size_t f = 0; f < sizeof fields / sizeof *fields; f++)
                cJSON_AddStringToObject(e, fields[f],
                                        ldroptest_field_string(L, t, fields[f], text, sizeof text));
            cJSON_AddNumberToObject(e, "limit", ldroptest_field_number(L, t, "limit", NAN));
            cJSON_AddItemToArray(errors, e);
        }
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return text;
}

/* A string field of a judge plan's entry ("" when absent). */
static const char *judge_text(const cJSON *o, const char *name)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, name);
    return cJSON_IsString(v) ? v->valuestring : "";
}

int campaign_judge(struct store *s, int64_t campaign_id, const char *plan, char *err, size_t errlen)
{
    cJSON *root = cJSON_Parse(plan);
    if (!root) {
        snprintf(err, errlen, "the campaign's judge plan does not read as JSON (%.60s)", plan);
        return -1;
    }
    int rc = 0;
    const cJSON *p;
    cJSON_ArrayForEach(p, cJSON_GetObjectItemCaseSensitive(root, "compare"))
    {
        const cJSON *ref = cJSON_GetArrayItem(p, 0), *cand = cJSON_GetArrayItem(p, 1);
        if (!cJSON_IsString(ref) ||
            store_compare_campaign(s, campaign_id, ref->valuestring,
                                   cJSON_IsString(cand) ? cand->valuestring : NULL, err,
                                   errlen) < 0) {
            if (!cJSON_IsString(ref)) snprintf(err, errlen, "a comparison without a reference");
            rc = -1;
            break;
        }
    }
    cJSON_ArrayForEach(p, cJSON_GetObjectItemCaseSensitive(root, "errors"))
    {
        if (rc) break;
        const char *quantity = judge_text(p, "quantity"), *src = judge_text(p, "source");
        const char *tag = judge_text(p, "tag");
        double limit = cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(p, "limit"));
        int64_t id;
        if (strncmp(quantity, "error:", 6) != 0) {
            snprintf(err, errlen, "error criterion '%s': quantity '%s' is not error:METRIC",
                     judge_text(p, "name"), quantity);
            rc = -1;
        } else if (store_put_criterion(s, campaign_id, judge_text(p, "name"), quantity,
                                       judge_text(p, "op"), limit, judge_text(p, "unit"), &id, err,
                                       errlen) ||
                   store_error_verdicts(s, campaign_id, id, quantity + strlen("error:"),
                                        judge_text(p, "op"), limit, *src ? src : NULL,
                                        *tag ? tag : NULL, err, errlen) < 0)
            rc = -1;
    }
    cJSON_Delete(root);
    return rc;
}

static int compare_and_judge(struct campaign *c)
{
    char err[1024];
    char *plan = campaign_judge_plan(c->L);
    if (!plan) return campaign_script_error(c, "compare", "out of memory");
    int rc = campaign_judge(c->host->store, c->host->campaign_id, plan, err, sizeof err);
    cJSON_free(plan);
    return rc ? campaign_script_error(c, "compare", err) : 0;
}

static int write_reports(struct campaign *c)
{
    lua_State *L = c->L;
    char err[3000], fmt[16], out_rel[1024], path[2048], ref[128];
    campaign_plan_list(L, "reports");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        struct report_options o = {.campaign = c->name,
                                   .sink = ldroptest_field_number(L, t, "sink", NAN),
                                   .reference = NULL,
                                   .format = REPORT_MD};
        report_format_parse(ldroptest_field_string(L, t, "format", fmt, sizeof fmt), &o.format);
        units_system_parse(ldroptest_field_string(L, t, "units", fmt, sizeof fmt), &o.units);
        if (*ldroptest_field_string(L, t, "reference", ref, sizeof ref)) o.reference = ref;
        const char *target = NULL;
        if (*ldroptest_field_string(L, t, "out", out_rel, sizeof out_rel)) {
            if (host_path(c->host, out_rel, path, sizeof path))
                return campaign_script_error(c, "report", path);
            target = path;
            outfile_make_parents(path);
        }
        struct outfile out;
        if (outfile_open(&out, target, err, sizeof err))
            return campaign_script_error(c, "report", err);
        struct progress bar;
        progress_begin(&bar, c->progress && (target || !isatty(STDOUT_FILENO)), "conditions", 0);
        o.progress = progress_report;
        o.progress_user = &bar;
        int rc = report_write(c->host->store, &o, out.f, err, sizeof err);
        if (outfile_close(&out, rc == 0, err, sizeof err)) rc = -1;
        if (rc == 0 && target)
            fprintf(stderr, "report written to %s\n", fields_term(path, sizeof path, path, 0));
        if (rc) return campaign_script_error(c, "report", err);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return 0;
}

static int write_plots(struct campaign *c)
{
    lua_State *L = c->L;
    char err[3000], kind[32], out_rel[1024], path[2048], channels[512], metric[64], x[64];
    char title[256];
    const char *names[PLOT_MAX_CHANNELS + 1];
    campaign_plan_list(L, "plots");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        struct plot_request rq = {.campaign_id = c->host->campaign_id,
                                  .sink = ldroptest_field_number(L, t, "sink", NAN),
                                  .lift = ldroptest_field_number(L, t, "lift", NAN)};
        plot_kind_parse(ldroptest_field_string(L, t, "kind", kind, sizeof kind), &rq.kind);
        if (*ldroptest_field_string(L, t, "metric", metric, sizeof metric)) rq.metric = metric;
        if (*ldroptest_field_string(L, t, "x", x, sizeof x)) rq.x = x;
        if (*ldroptest_field_string(L, t, "title", title, sizeof title)) rq.title = title;
        if (*ldroptest_field_string(L, t, "channels", channels, sizeof channels)) {
            for (char *tok = strtok(channels, ","); tok && rq.nchannels < PLOT_MAX_CHANNELS;
                 tok = strtok(NULL, ","))
                names[rq.nchannels++] = tok;
            rq.channels = names;
        }
        if (host_path(c->host, ldroptest_field_string(L, t, "out", out_rel, sizeof out_rel), path,
                      sizeof path))
            return campaign_script_error(c, "plot", path);
        outfile_make_parents(path);
        if (plot_write(c->host->store, &rq, path, err, sizeof err))
            return campaign_script_error(c, "plot", err);
        fprintf(stderr, "plot written to %s\n", fields_term(path, sizeof path, path, 0));
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return 0;
}

/* One verdict counted. */
static int count_verdict(void *user, const struct store_verdict_row *v)
{
    struct campaign *c = user;
    if (v->passed)
        c->passed_criteria++;
    else
        c->failed_criteria++;
    return 0;
}

/* The failed verdicts grouped by criterion, as the walk gives them (failures first, by
 * criterion, the worst margin first): a count each and the worst case with its run. */
struct failures {
    FILE *out;
    int64_t criterion_id;
    long count;      /* the failures of the criterion being read */
    char head[600];  /* the criterion and its limit */
    char worst[900]; /* its worst case */
};

static void failures_flush(struct failures *f)
{
    if (f->count) fprintf(f->out, "  %s: %ld failed; worst: %s\n", f->head, f->count, f->worst);
}

static int failure_row(void *user, const struct store_verdict_row *v)
{
    struct failures *f = user;
    if (v->passed) return 1; /* the failures are read */
    if (f->count && v->criterion_id == f->criterion_id) {
        f->count++;
        return 0;
    }
    failures_flush(f);
    f->criterion_id = v->criterion_id;
    f->count = 1;
    /* names from the script, shown on a terminal */
    char crit[256], quantity[128], src[64], gear[256], label[256], lim[64], value[64], margin[64];
    report_quantity(lim, sizeof lim, v->limit, v->unit, 0);
    report_quantity(margin, sizeof margin, v->margin, v->unit, 1);
    if (isnan(v->value))
        snprintf(value, sizeof value, "no value");
    else
        report_quantity(value, sizeof value, v->value, v->unit, 0);
    /* the limit after the name when the name does not say it so */
    char limit[300];
    snprintf(limit, sizeof limit, "%s %s %s",
             fields_term(quantity, sizeof quantity, v->quantity, 0), v->op, lim);
    fields_term(crit, sizeof crit, v->criterion, 0);
    snprintf(f->head, sizeof f->head, strcmp(crit, limit) ? "%s (%s)" : "%s", crit, limit);
    char tag[64];
    snprintf(f->worst, sizeof f->worst,
             "%s (margin %s), run %lld: %s, gear %s%s%s%s%s; sink %.3f m/s, lift ratio %.3f, "
             "mass %.1f kg, attitude %.2f deg",
             value, margin, (long long)v->run_id, fields_term(src, sizeof src, v->source, 0),
             fields_term(gear, sizeof gear, v->gear, 0), v->label ? ", " : "",
             v->label ? fields_term(label, sizeof label, v->label, 0) : "", v->tag ? ", tag " : "",
             v->tag ? fields_term(tag, sizeof tag, v->tag, 0) : "", v->sink_speed, v->lift_ratio,
             v->drop_mass, v->attitude * 57.29577951308232); /* rad to degrees */
    return 0;
}

/* The failed verdicts on stderr, grouped, and where all of them are listed. */
static int print_failures(struct campaign *c, char *err, size_t errlen)
{
    if (c->failed_criteria == 0) return 0;
    char db[1100], name[600], shown[256]; /* the name from the script, shown on a terminal */
    report_shell_quoted(db, sizeof db, store_path(c->host->store));
    report_shell_quoted(name, sizeof name, fields_term(shown, sizeof shown, c->name, 0));
    fprintf(stderr, "criteria failed: %lld of %lld verdicts\n", c->failed_criteria,
            c->failed_criteria + c->passed_criteria);
    struct failures f = {.out = stderr};
    int rc = store_each_verdict(c->host->store, c->host->campaign_id, failure_row, &f, err, errlen);
    failures_flush(&f);
    fprintf(stderr,
            "  every verdict with its limit, margin and condition: droptest report --db %s "
            "--campaign %s --format html --out report.html; the failures: droptest sql --db %s "
            "\"SELECT * FROM "
            "verdict_overview WHERE campaign_id = %lld AND passed = 0\"\n",
            db, name, db, (long long)c->host->campaign_id);
    return rc < 0 ? -1 : 0;
}

/* Verdict counts of the campaign. 0, or -1 with err. */
static int count_verdicts(struct campaign *c, char *err, size_t errlen)
{
    c->passed_criteria = c->failed_criteria = 0;
    return store_each_verdict(c->host->store, c->host->campaign_id, count_verdict, c, err, errlen);
}

/* The plan's runs, read ahead when there are workers (--jobs above 1): each one's simulation
 * goes to a worker, and the runs are carried out here, in plan order, as their answers come
 * back, so that the store is the same as without. Returns 0 (*interrupted set when a signal
 * stopped it), or a CAMPAIGN_ code. */
static int carry_out_runs(struct campaign *c, struct run_iter *it, int total, int *interrupted)
{
    lua_State *L = c->L;
    char err[1024];
    double t0 = now();
    struct ahead a = {.size = 1, .serial = ldroptest_serial()};
    if (total > 1 && c->host->jobs > 1)
        c->stream =
            pool_stream_open(c->host->jobs, simulate_task, NULL, sizeof(struct ldroptest_job));
    pool_stream_stop_on(c->stream, c->interrupted);
    a.stream = c->stream;
    if (a.stream) a.size = 16 * pool_stream_workers(a.stream);
    a.sent = lua_newuserdatauv(L, (size_t)a.size * sizeof *a.sent, 0);
    memset(a.sent, 0, (size_t)a.size * sizeof *a.sent);
    lua_createtable(L, a.size, 0);
    a.win = lua_gettop(L);
    lua_pushvalue(L, a.win);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &window_key);
    int rc = 0;
    /* a transaction a run cost as much as the run's simulation: the runs go in groups of a
     * fifth of a second at most (docs/database.md, "When a run is committed") */
    store_group_begin(c->host->store, CAMPAIGN_GROUP_RUNS, CAMPAIGN_GROUP_SECONDS);
    for (int i = 1; i <= total; i++) {
        if (*c->interrupted) {
            *interrupted = 1;
            break;
        }
        read_ahead(c, &a, it, i - 1 + a.size);
        if (i > a.read) { /* the end of the plan, or a sweep that could not make run i */
            if (a.failed && *c->interrupted)
                *interrupted = 1;
            else if (a.failed)
                rc = (campaign_script_error(c, "making a run of a sweep", a.err),
                      CAMPAIGN_SCRIPT_ERROR);
            break;
        }
        lua_rawgeti(L, a.win, i);
        lua_pushnil(L);
        lua_rawseti(L, a.win, i);
        if (carry_out_run(c, lua_gettop(L), i, &a)) {
            if (*c->interrupted) *interrupted = 1;
            if (!*interrupted) rc = CAMPAIGN_SCRIPT_ERROR;
            break;
        }
        progress(c, i, total, t0);
        if (i % 64 == 0) lua_gc(L, LUA_GCSTEP, 0);
    }
    if (store_group_end(c->host->store, err, sizeof err) && !rc)
        rc = (campaign_script_error(c, "storing the runs", err), CAMPAIGN_SCRIPT_ERROR);
    lua_pushnil(L);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &window_key);
    lua_settop(L, a.win - 2); /* the window and its record of what was sent */
    return rc;
}

static int execute(struct campaign *c);

/* The plan carried out under a protected call, so that a Lua error raised by the host's own
 * work (a closed gear, a database error) is an error to report, never a panic. */
static int protected_execute(lua_State *L)
{
    struct campaign *c = lua_touserdata(L, 1);
    c->code = execute(c);
    return 0;
}

int campaign_execute(struct campaign *c)
{
    char err[4096];
    c->code = CAMPAIGN_SCRIPT_ERROR;
    int rc = sandbox_protect(c->L, protected_execute, c, err, sizeof err);
    pool_stream_close(c->stream); /* workers left by an error raised among the runs */
    c->stream = NULL;
    if (rc) {
        if (*c->interrupted) {
            snprintf(c->message, sizeof c->message, "interrupted after %d runs", c->runs);
            return CAMPAIGN_INTERRUPTED;
        }
        snprintf(c->message, sizeof c->message, "%s", err);
        return CAMPAIGN_SCRIPT_ERROR;
    }
    return c->code;
}

static int execute(struct campaign *c)
{
    lua_State *L = c->L;
    char err[1024];
    int interrupted = 0;

    /* the criteria, declared once for the campaign */
    campaign_plan_list(L, "criteria");
    int n = (int)lua_rawlen(L, -1);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        char name[256], quantity[128], op[4], unit[32];
        int64_t id;
        if (store_put_criterion(c->host->store, c->host->campaign_id,
                                ldroptest_field_string(L, t, "name", name, sizeof name),
                                ldroptest_field_string(L, t, "quantity", quantity, sizeof quantity),
                                ldroptest_field_string(L, t, "op", op, sizeof op),
                                ldroptest_field_number(L, t, "limit", NAN),
                                ldroptest_field_string(L, t, "unit", unit, sizeof unit), &id, err,
                                sizeof err))
            return campaign_script_error(c, "criterion", err), CAMPAIGN_SCRIPT_ERROR;
        lua_pushinteger(L, id);
        lua_setfield(L, t, "id");
        lua_pop(L, 1);
    }
    lua_pop(L, 1);

    if (put_measured(c)) return CAMPAIGN_SCRIPT_ERROR;

    /* the plan is carried out as it stands: a hook's droptest.run would not be (init.lua) */
    lua_getfield(L, LUA_REGISTRYINDEX, LDROPTEST_PLAN);
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, "closed");
    lua_pop(L, 1);
    int total = campaign_plan_runs(L);
    struct run_iter it = runs_begin(L);
    int rc = carry_out_runs(c, &it, total, &interrupted);
    pool_stream_close(c->stream);
    c->stream = NULL;
    if (rc) return rc;
    if (interrupted) {
        if (c->progress) fputc('\n', stderr);
        snprintf(c->message, sizeof c->message, "interrupted after %d of %d runs", c->runs, total);
        return CAMPAIGN_INTERRUPTED;
    }
    if (benchtest_carry_out(c)) {
        if (!*c->interrupted) return CAMPAIGN_SCRIPT_ERROR;
        snprintf(c->message, sizeof c->message, "interrupted in a drop test on a bench");
        return CAMPAIGN_INTERRUPTED;
    }
    campaign_plan_list(L, "calibrations");
    int ncal = (int)lua_rawlen(L, -1);
    lua_pop(L, 1);
    if (c->shard > 1 && ncal > 0) /* they do not split: shard 1 carries them out */
        fprintf(stderr,
                "droptest run: shard %d/%d: the plan's %d calibrations and designs are carried "
                "out by shard 1\n",
                c->shard, c->shards, ncal);
    else if (calibrun_carry_out(c))
        return CAMPAIGN_SCRIPT_ERROR;
    if (*c->interrupted) {
        snprintf(c->message, sizeof c->message, "interrupted in a calibration or design");
        return CAMPAIGN_INTERRUPTED;
    }
    if (compare_and_judge(c)) return CAMPAIGN_SCRIPT_ERROR;

    /* on_finish(summary) */
    if (count_verdicts(c, err, sizeof err)) return campaign_script_error(c, "criteria", err);
    lua_createtable(L, 0, 8);
    lua_pushstring(L, c->name);
    lua_setfield(L, -2, "name");
    lua_pushinteger(L, c->host->campaign_id);
    lua_setfield(L, -2, "campaign_id");
    lua_pushinteger(L, c->runs + c->resumed);
    lua_setfield(L, -2, "runs");
    lua_pushinteger(L, c->failed);
    lua_setfield(L, -2, "failed");
    lua_pushinteger(L, c->measured);
    lua_setfield(L, -2, "measured");
    lua_pushinteger(L, c->passed_criteria);
    lua_setfield(L, -2, "criteria_passed");
    lua_pushinteger(L, c->failed_criteria);
    lua_setfield(L, -2, "criteria_failed");
    if (campaign_call_hook(c, "on_finish")) return CAMPAIGN_SCRIPT_ERROR;
    /* ended before its reports, so that they show it as it ended (status and end time); a
     * report that then fails ends it again, failed */
    if (store_campaign_end(c->host->store, c->host->campaign_id, "completed", NULL, err,
                           sizeof err))
        return campaign_script_error(c, "ending the campaign", err), CAMPAIGN_SCRIPT_ERROR;
    campaign_plan_list(L, "reports");
    int nout = (int)lua_rawlen(L, -1);
    lua_pop(L, 1);
    campaign_plan_list(L, "plots");
    nout += (int)lua_rawlen(L, -1);
    lua_pop(L, 1);
    if (c->shards > 1 && nout > 0) /* a shard's would be of its part, each over the other's */
        fprintf(stderr,
                "droptest run: shard %d/%d: the plan's reports and plots are not written by a "
                "shard; droptest report and plot read the merged store\n",
                c->shard, c->shards);
    else if (write_reports(c) || write_plots(c))
        return CAMPAIGN_SCRIPT_ERROR;

    if (print_failures(c, err, sizeof err)) return campaign_script_error(c, "criteria", err);
    char shown[256];
    fprintf(stderr,
            "campaign %s: %d runs (%d failed, %d kept from before), %d measured; criteria: "
            "%lld passed, %lld failed; ",
            fields_term(shown, sizeof shown, c->name, 0), c->runs + c->resumed, c->failed,
            c->resumed, c->measured, c->passed_criteria, c->failed_criteria);
    if (c->tests_passed + c->tests_failed)
        fprintf(stderr, "drop tests: %d passed, %d failed (%d kept from before); ", c->tests_passed,
                c->tests_failed, c->tests_resumed);
    fprintf(stderr, "campaign %lld in %s\n", (long long)c->host->campaign_id,
            store_path(c->host->store));
    if (c->shards > 1)
        fprintf(stderr,
                "shard %d/%d: %d of the plan's %d runs; droptest merge brings the shards "
                "together\n",
                c->shard, c->shards, c->runs + c->resumed, total);
    struct headline hl; /* beside the verdict count, the largest model-measured disagreement */
    if (headline_find(c->host->store, c->host->campaign_id, &hl, err, sizeof err) == 0 && hl.found)
        fprintf(stderr, "  %s\n", headline_text(&hl, 0, UNITS_SI, err, sizeof err));
    if (c->failed) return CAMPAIGN_RUNS_FAILED;
    if (c->failed_criteria || c->tests_failed) return CAMPAIGN_CRITERION_FAILED;
    return CAMPAIGN_OK;
}
