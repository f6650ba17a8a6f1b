/* benchtest: the drop tests a campaign plans on a bench (dt.drop_test, docs/bench.md), carried
 * out after the model runs. For each: the bench opened, the test stored as running, the
 * procedure (Lua, procedure:run) called with the test, every step stored with the bench's
 * log of it, every drop stored as a run of the bench's source with its metrics, history and
 * verdicts, and the bench returned to its safe state whatever happened: a script error and an
 * interrupt included. */
#include "campaign.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fields.h"
#include "lbench.h"
#include "sandbox.h"
#include "store.h"

/* The test under way, as T:step and T:drop see it (a userdata, so that a T kept past its test
 * finds it over rather than freed; its user value is the Bench). */
struct btest {
    struct campaign *c;
    int active;
    int64_t test_id, last_run;
    int position;
    struct lgear *g;
    struct lcondition k;
    char source[128], label[256];
};

static struct btest *test_of(lua_State *L)
{
    struct btest *t = lua_touserdata(L, lua_upvalueindex(1));
    if (!t->active) luaL_error(L, "the drop test is over");
    return t;
}

/* The test's bench (NULL once closed), from the test userdata at idx. */
static struct bench *bench_of(lua_State *L, int idx)
{
    lua_getiuservalue(L, idx, 1);
    struct bench *b = lbench_get(L, -1);
    lua_pop(L, 1);
    return b;
}

/* Stores a step with the bench's log since the last one; idx is the test userdata's. */
static int put_step(struct btest *t, int idx, const struct store_bench_step *step, char *err,
                    size_t errlen)
{
    struct store_bench_step s = *step;
    struct bench *b = bench_of(t->c->L, idx);
    struct bench_log_entry *log = b ? bench_take_log(b, &s.nlog) : NULL;
    s.log = log;
    s.test_id = t->test_id;
    s.position = ++t->position;
    int rc = store_put_bench_step(t->c->host->store, &s, err, errlen);
    free(log);
    return rc;
}

/* T:step{name, status, message, value, limit, unit, run_id, attempt} */
static int l_step(lua_State *L)
{
    struct btest *t = test_of(L);
    luaL_checktype(L, 1, LUA_TTABLE);
    char name[64], status[16], message[1024], unit[16], err[1024];
    ldroptest_field_string(L, 1, "name", name, sizeof name);
    ldroptest_field_string(L, 1, "status", status, sizeof status);
    static const char *const statuses[] = {"ok", "failed", "repeat", "skipped", NULL};
    int known = 0;
    for (const char *const *s = statuses; *s; s++)
        known |= strcmp(*s, status) == 0;
    if (!*name || !known)
        return luaL_error(L, "step '%s': status '%s': expected ok, failed, repeat or skipped", name,
                          status);
    struct store_bench_step s = {
        .name = name,
        .status = status,
        .message = ldroptest_field_string(L, 1, "message", message, sizeof message),
        .value = ldroptest_field_number(L, 1, "value", NAN),
        .limit = ldroptest_field_number(L, 1, "limit", NAN),
        .unit = ldroptest_field_string(L, 1, "unit", unit, sizeof unit),
        .run_id = (int64_t)ldroptest_field_number(L, 1, "run_id", 0),
        .attempt = (int)ldroptest_field_number(L, 1, "attempt", 1),
    };
    if (put_step(t, lua_upvalueindex(1), &s, err, sizeof err)) return luaL_error(L, "%s", err);
    return 0;
}

/* T:drop(record, {label, low}): the drop analysed and stored as a run of the bench's source;
 * returns its run id and metrics, or nil and why it could not be read. */
static int l_drop(lua_State *L)
{
    struct btest *t = test_of(L);
    struct campaign *c = t->c;
    struct bench_record *rec = lbench_record(L, 1);
    luaL_argcheck(L, rec != NULL, 1, "expected a droptest.Record from bench:capture");
    luaL_checktype(L, 2, LUA_TTABLE);
    char label[256], err[1024];
    ldroptest_field_string(L, 2, "label", label, sizeof label);
    lua_getfield(L, 2, "low");
    int low = lua_toboolean(L, -1);
    lua_pop(L, 1);

    struct drop_result r;
    memset(&r, 0, sizeof r);
    if (bench_analyse(rec, &r.metrics, r.message, sizeof r.message)) r.failed = 1;
    /* the result owns a copy of the channels, as a model run's owns its history */
    r.history = rec->h;
    r.history.data = malloc(rec->h.n * BENCH_NCH * sizeof *r.history.data + 1);
    if (!r.history.data) return luaL_error(L, "out of memory for a bench drop's channels");
    memcpy(r.history.data, rec->h.data, rec->h.n * BENCH_NCH * sizeof *r.history.data);
    if (r.failed) r.history.n = 0;

    /* the low-height drop is a condition of its own: its height and its free fall's speed, as
     * the record's setup has them */
    struct lcondition k = t->k;
    if (low) {
        k.c.release_height = rec->setup.release_height;
        k.c.sink_speed = rec->setup.sink_speed;
        snprintf(k.tag, sizeof k.tag, "low-height");
    }
    struct metrics m = r.metrics;
    ldroptest_push_result(L, &r, t->source, label, k.tag, 0, 0);
    int res = lua_gettop(L);
    struct drop_result *held = ldroptest_result(L, res);
    struct campaign_user_metrics um;
    if (campaign_user_metrics(c, res, &um)) return luaL_error(L, "%s", c->message);
    struct store_run sr = {.campaign_id = c->host->campaign_id,
                           .gear = &t->g->g,
                           .gear_origin = t->g->origin,
                           .gear_hash = t->g->hash,
                           .condition = &k.c,
                           .source = t->source,
                           .label = *label ? label : NULL,
                           .result = held,
                           .rate = rec->rate,
                           .wall_time = -1.0,
                           .tag = *k.tag ? k.tag : NULL,
                           .extra = um.extra,
                           .nextra = um.n};
    int64_t run_id;
    if (store_put_run(c->host->store, &sr, &run_id, err, sizeof err))
        return luaL_error(L, "storing the bench drop: %s", err);
    if (held->failed)
        c->failed++;
    else
        c->runs++;
    if (!low) t->last_run = run_id;
    campaign_run_verdicts(c, run_id, t->source, &k);
    lua_getiuservalue(L, res, 1);
    lua_pushinteger(L, run_id);
    lua_setfield(L, -2, "run_id");
    lua_pop(L, 1);
    int failed = held->failed;
    char why[512];
    snprintf(why, sizeof why, "%s", held->message);
    lua_pushvalue(L, res);
    if (campaign_call_hook(c, failed ? "on_failure" : "on_run"))
        return luaL_error(L, "%s", c->message);
    ldroptest_close_result(L, res);
    if (failed) {
        luaL_pushfail(L);
        lua_pushstring(L, why);
        return 2;
    }
    lua_pushinteger(L, run_id);
    ldroptest_push_metrics(L, &m);
    for (int i = 0; i < um.n; i++) {
        lua_pushnumber(L, um.extra[i].value);
        lua_setfield(L, -2, um.extra[i].name);
    }
    return 2;
}

/* The bench back in its safe state, with what that took stored as the test's last step; idx
 * is the test userdata's, bench the Bench's. */
static void make_safe(struct btest *t, int idx, int bench)
{
    struct bench *b = bench_of(t->c->L, idx);
    if (!b) return;
    char err[512] = "", serr[1024];
    int rc = bench_safe(b, err, sizeof err);
    struct store_bench_step s = {.name = "safe_state",
                                 .status = rc ? "failed" : "ok",
                                 .message = rc ? err : "actuators vented, drop body lowered",
                                 .value = NAN,
                                 .limit = NAN};
    if (put_step(t, idx, &s, serr, sizeof serr))
        fprintf(stderr, "droptest run: storing a bench's safe state: %s\n", serr);
    lbench_close(t->c->L, bench);
}

/* One planned test of total. Returns 0, or -1 on a script error or an interrupt. */
static int carry_out_test(struct campaign *c, int e, int index, int total)
{
    lua_State *L = c->L;
    char err[4096], key[1024], status[32], name[128], driver[16], json[8192];
    struct btest *t = lua_newuserdatauv(L, sizeof *t, 1);
    memset(t, 0, sizeof *t);
    t->c = c;
    int tidx = lua_gettop(L);
    t->g = campaign_field_gear(L, e);
    ldroptest_rawfield(L, e, "condition");
    if (ldroptest_condition(L, -1, &t->k, err, sizeof err))
        return campaign_script_error(c, "drop test", err);
    lua_pop(L, 1);
    ldroptest_field_string(L, e, "source", t->source, sizeof t->source);
    ldroptest_field_string(L, e, "label", t->label, sizeof t->label);
    campaign_plan_key(key, sizeof key, "bench", t->source, t->g, NULL, &t->k, t->label, index);

    struct store *st = c->host->store;
    int done = store_bench_test_done(st, c->host->campaign_id, key, status, sizeof status, err,
                                     sizeof err);
    if (done < 0) return campaign_script_error(c, "drop test", err);
    if (done) { /* ended before an interruption: kept, with its drops and verdicts */
        c->tests_resumed++;
        *(strcmp(status, "passed") == 0 ? &c->tests_passed : &c->tests_failed) += 1;
        lua_settop(L, tidx - 1);
        return 0;
    }
    ldroptest_field_string(L, e, "bench_name", name, sizeof name);
    ldroptest_field_string(L, e, "bench_json", json, sizeof json);
    ldroptest_rawfield(L, e, "bench");
    int spec = lua_gettop(L);
    ldroptest_field_string(L, spec, "driver", driver, sizeof driver);
    char source_label[256];
    /* what the Tables print: the bench's name for the usual source, else the source's */
    snprintf(source_label, sizeof source_label, "Drop test (%s)",
             strcmp(t->source, "bench") == 0 ? name : t->source);
    if (store_source(st, t->source, "bench", source_label, err, sizeof err))
        return campaign_script_error(c, "drop test", err);
    struct store_bench_test bt = {.campaign_id = c->host->campaign_id,
                                  .bench_name = name,
                                  .driver = driver,
                                  .bench_parameters = json,
                                  .gear = &t->g->g,
                                  .gear_origin = t->g->origin,
                                  .gear_hash = t->g->hash,
                                  .condition = &t->k.c,
                                  .label = *t->label ? t->label : NULL,
                                  .plan_key = key};
    if (store_bench_test_begin(st, &bt, &t->test_id, err, sizeof err))
        return campaign_script_error(c, "drop test", err);

    struct lbench_spec s;
    if (lbench_spec(L, spec, &s, err, sizeof err) || lbench_open(L, &s, err, sizeof err)) {
        char msg[4200];
        snprintf(msg, sizeof msg, "the bench did not open: %s", err);
        char shown[sizeof msg];
        fprintf(stderr, "droptest run: drop test %d (%g m/s): %s\n", index, t->k.c.sink_speed,
                fields_term(shown, sizeof shown, msg, 1));
        c->tests_failed++;
        if (store_bench_test_end(st, t->test_id, "failed", msg, 0, err, sizeof err))
            return campaign_script_error(c, "drop test", err);
        lua_settop(L, tidx - 1);
        return 0;
    }
    int bench = lua_gettop(L);
    lbench_hold(L, bench, 1);
    struct progress bar; /* the bench's waits on the terminal, erased when the test ends */
    char prefix[64];
    snprintf(prefix, sizeof prefix, "drop test %d / %d", index, total);
    progress_begin(&bar, c->progress, NULL, 0);
    lbench_progress(L, bench, &bar, prefix);
    lua_pushvalue(L, bench);
    lua_setiuservalue(L, tidx, 1);
    t->active = 1;

    /* plan.carry_out_test(test, bench, step, drop) -> status, message */
    campaign_plan_list(L, "carry_out_test");
    lua_pushvalue(L, e);
    lua_pushvalue(L, bench);
    lua_pushvalue(L, tidx);
    lua_pushcclosure(L, l_step, 1);
    lua_pushvalue(L, tidx);
    lua_pushcclosure(L, l_drop, 1);
    int rc = sandbox_pcall(L, 4, 2, err, sizeof err);
    make_safe(t, tidx, bench); /* whatever happened */
    progress_clear(&bar);      /* the bench closed: no more lines */
    t->active = 0;
    const char *outcome = "error", *message = err;
    char msg[1024] = "";
    if (rc == 0) {
        outcome = lua_tostring(L, -2);
        snprintf(msg, sizeof msg, "%s", lua_isstring(L, -1) ? lua_tostring(L, -1) : "");
        message = msg;
        if (!outcome || (strcmp(outcome, "passed") != 0 && strcmp(outcome, "failed") != 0)) {
            rc = -1;
            snprintf(err, sizeof err, "procedure:run returned '%s': expected 'passed' or 'failed'",
                     outcome ? outcome : "nil");
            outcome = "error";
            message = err;
        }
    } else if (*c->interrupted) {
        outcome = "interrupted";
    }
    char serr[1024];
    if (store_bench_test_end(st, t->test_id, outcome, message, t->last_run, serr, sizeof serr))
        return campaign_script_error(c, "drop test", serr);
    if (rc) return campaign_script_error(c, "drop test procedure", err);
    if (strcmp(outcome, "passed") == 0) {
        c->tests_passed++;
    } else {
        c->tests_failed++;
        char sname[sizeof name], smsg[sizeof err];
        fprintf(stderr, "droptest run: drop test %d (%s, %g m/s) failed: %s\n", index,
                fields_term(sname, sizeof sname, name, 0), t->k.c.sink_speed,
                fields_term(smsg, sizeof smsg, message, 1));
    }
    lua_settop(L, tidx - 1);
    return 0;
}

int benchtest_carry_out(struct campaign *c)
{
    lua_State *L = c->L;
    campaign_plan_list(L, "bench_tests");
    int list = lua_gettop(L), n = (int)lua_rawlen(L, list);
    for (int i = 1; i <= n && !*c->interrupted; i++) {
        lua_rawgeti(L, list, i);
        if (carry_out_test(c, lua_gettop(L), i, n)) return -1;
        lua_settop(L, list);
    }
    lua_pop(L, 1);
    return *c->interrupted ? -1 : 0;
}

void benchtest_print_plan(struct campaign *c, FILE *out)
{
    lua_State *L = c->L;
    char name[128], source[128], label[256], err[512];
    campaign_plan_list(L, "bench_tests");
    int n = (int)lua_rawlen(L, -1);
    fprintf(out, "\ndrop tests on a bench: %d\n", n);
    for (int i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        int t = lua_gettop(L);
        struct lcondition k;
        ldroptest_rawfield(L, t, "condition");
        ldroptest_condition(L, -1, &k, err, sizeof err);
        lua_pop(L, 1);
        fprintf(out, "  %4d  %-24.24s  source %-10s  sink %.3f m/s, lift %.3f, height %.4f m  %s\n",
                i, ldroptest_field_string(L, t, "bench_name", name, sizeof name),
                ldroptest_field_string(L, t, "source", source, sizeof source), k.c.sink_speed,
                k.c.lift_ratio, k.c.release_height,
                ldroptest_field_string(L, t, "label", label, sizeof label));
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}
