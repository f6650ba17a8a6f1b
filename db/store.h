/* store: the SQLite results store, the single record of everything droptest computes or
 * measures (docs/database.md).
 *
 * One struct owns the connection and every prepared statement, prepared at open and finalized
 * at close. The file is opened in WAL mode with foreign keys on and a busy timeout; its schema
 * is migrated by PRAGMA user_version in one transaction, and a file newer than this program, or
 * one that is not a droptest database, is refused untouched. Each run is written in one
 * BEGIN IMMEDIATE ... COMMIT: it is all there or not there. */
#ifndef DROPTEST_STORE_H
#define DROPTEST_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "drop.h"
#include "calibrate.h"
#include "orifice.h"
#include "bench.h"
#include "rig.h"

#define STORE_DEFAULT_PATH   "droptest.db"
#define STORE_SCHEMA_VERSION 14
#define STORE_APPLICATION_ID 0x44524f50 /* "DROP" */
#define STORE_BUSY_MS        5000

enum store_mode { STORE_READ_WRITE, STORE_READ_ONLY };

struct store;

/* Opens (creating it when absent and mode is STORE_READ_WRITE) and migrates the database at
 * path. Returns 0 and *out, or -1 with a message naming the file in err; *out is then NULL.
 * STORE_READ_ONLY never writes nor migrates: a WAL file in a folder the user may not write is
 * read as the file alone when its -wal file holds no commit, and refused when one does. */
int store_open(struct store **out, const char *path, enum store_mode mode, int busy_ms, char *err,
               size_t errlen);

/* Closes the store; s may be NULL. */
void store_close(struct store *s);

/* The file's path as opened. */
const char *store_path(const struct store *s);

/* How many SQL statements the store has started on its connection since it was opened (the
 * pragmas and migrations at open too): what the tests bound a run's cost by. */
unsigned long long store_statement_count(const struct store *s);

/* The schema version migration `version` brings a file to, 1..STORE_SCHEMA_VERSION: its SQL,
 * or NULL. Exposed so tests can build an older file. */
const char *store_migration_sql(int version);

/* Starts a campaign row (status 'running'). script and parameters (a JSON object) may be
 * NULL. Returns 0 and *id. */
int store_campaign_begin(struct store *s, const char *name, const char *script,
                         const char *parameters, int64_t *id, char *err, size_t errlen);

/* The latest campaign of that name, script text and parameters (the JSON object
 * store_campaign_begin stored; NULL for none) that did not complete ('running' when its
 * process was killed, 'interrupted', 'failed'): what --resume continues. Returns 1 and *id
 * (its status set back to 'running'); 0 when there is none; 2 when there are only ones run
 * with other parameters, err saying the latest one's first difference ("the campaign 'X'
 * was run with --param rtol=1e-3"); -1 with err. */
int store_campaign_resumable(struct store *s, const char *name, const char *script,
                             const char *parameters, int64_t *id, char *err, size_t errlen);

/* Whether the campaign already holds a run with that plan key. Returns 1 (and *run_id),
 * 0, or -1 with err. */
int store_run_done(struct store *s, int64_t campaign_id, const char *plan_key, int64_t *run_id,
                   char *err, size_t errlen);

/* Whether a stored run failed: 1 failed, 0 ok, -1 with err (no such run too). What --resume
 * counts a kept run by. */
int store_run_failed(struct store *s, int64_t run_id, char *err, size_t errlen);

/* A stored metric of a run. Returns 1 and *value, 0 when the run has none, -1 with err. */
int store_run_metric(struct store *s, int64_t run_id, const char *name, double *value, char *err,
                     size_t errlen);

/* Declares a criterion of a campaign (found again when it exists). op is one of <, <=, >, >=.
 * Returns 0 and *id. */
int store_put_criterion(struct store *s, int64_t campaign_id, const char *name,
                        const char *quantity, const char *op, double limit, const char *unit,
                        int64_t *id, char *err, size_t errlen);

/* Stores a verdict (replacing one of the same criterion and run); value NAN is NULL. */
int store_put_verdict(struct store *s, int64_t criterion_id, int64_t run_id, double value,
                      int passed, char *err, size_t errlen);

/* Compares, for every condition of the campaign, the latest run of each candidate source (all
 * others when candidate is NULL) against the latest run of the reference source: one
 * comparison row per shared metric. Returns the number of rows written, or -1 with err. */
int store_compare_campaign(struct store *s, int64_t campaign_id, const char *reference,
                           const char *candidate, char *err, size_t errlen);

/* Verdicts of an error criterion ("error:<metric>", op, limit) on every comparison of the
 * campaign for that metric whose candidate run's source matches (NULL: any) and whose tag
 * matches (NULL: any). Returns the number of verdicts, or -1 with err. */
int store_error_verdicts(struct store *s, int64_t campaign_id, int64_t criterion_id,
                         const char *metric, const char *op, double limit, const char *source,
                         const char *tag, char *err, size_t errlen);

/* The latest campaign of that name, or a new completed one when there is none: where lone
 * `simulate --db` runs go. Returns 0 and *id. */
int store_campaign_for(struct store *s, const char *name, int64_t *id, char *err, size_t errlen);

/* Groups the changes that follow into transactions of at most `runs` changes or `seconds`
 * (whichever comes first), each change a savepoint: a change that fails is undone alone, and
 * a killed process loses only the changes since the group's last commit, never half of one. */
void store_group_begin(struct store *s, int runs, double seconds);

/* Commits the open group and stops grouping (store_campaign_end and store_close do it too). */
int store_group_end(struct store *s, char *err, size_t errlen);

/* Ends a campaign with status 'completed', 'failed' or 'interrupted' and a message (or NULL);
 * commits an open group. */
int store_campaign_end(struct store *s, int64_t id, const char *status, const char *message,
                       char *err, size_t errlen);

/* Adds a source (a bench driver, a reference) if its name is new. kind is 'model', 'bench',
 * 'measured' or 'reference'; label is what reports print. */
int store_source(struct store *s, const char *name, const char *kind, const char *label, char *err,
                 size_t errlen);

struct store_metric {
    const char *name;
    double value; /* SI */
    const char *unit;
};

struct store_run {
    int64_t campaign_id; /* 0: no campaign */
    const struct gear *gear;
    const char *gear_origin; /* the gear file, or what derived the gear */
    const char *gear_hash;   /* its store_gear_json SHA-256 when known, or NULL */
    /* with its drop mass (0: the gear's M1 + M2) */
    const struct drop_condition *condition;
    const char *source;               /* a source name: "theoretical", "measured", ... */
    const char *label;                /* may be NULL */
    const struct drop_result *result; /* its failed flag, message, metrics, history, stats */
    double rate;                      /* Hz of the history; 0 when there is none */
    double rtol;                      /* 0 for data not computed here */
    double wall_time;                 /* s; negative: unknown */
    const char *plan_key;             /* the campaign plan's key, or NULL */
    const char *tag;                  /* the condition's role in the plan, or NULL */
    const struct store_metric *extra; /* further metrics (user metrics), or NULL */
    int nextra;
    const struct rig *rig;  /* the drop rig of a rig-model run, or NULL */
    const char *rig_origin; /* the rig file */
};

/* Stores one run, in one transaction: the gear and condition rows (found again when they
 * exist), the run, its metrics and its time history. A failed result is stored as failed with
 * its message. Returns 0 and *run_id (may be NULL), or -1 with err; nothing is then written. */
int store_put_run(struct store *s, const struct store_run *run, int64_t *run_id, char *err,
                  size_t errlen);

/* Reads a run's time history back into *h, which the caller frees with free(h->data): as it
 * was stored ('f64', bit for bit) or within histcodec's bound of it ('q24'). channels receives
 * the number of channels. Returns 0, or -1 with err. */
int store_get_history(struct store *s, int64_t run_id, struct drop_history *h, int *channels,
                      char *err, size_t errlen);

/* Stores the comparison of every metric two runs share: the candidate's value against the
 * reference's and the relative error |c - r| / |r|. Returns 0, or -1 with err. */
int store_put_comparison(struct store *s, int64_t reference_run, int64_t candidate_run, char *err,
                         size_t errlen);

/* The canonical JSON of a gear's parameters (SI units), malloc'd, or NULL. */
char *store_gear_json(const struct gear *g);

struct store_calibration {
    int64_t campaign_id;
    const char *name, *model, *method;
    const struct gear *gear; /* the starting gear, its file and known hash (or NULL) */
    const char *gear_origin, *gear_hash;
    const struct gear *calibrated; /* NULL when it failed */
    const char *calibrated_origin; /* what made it: the calibration, its start, its values */
    const char *status;            /* converged, budget, failed */
    const char *message;
    int evaluations, max_evaluations;
    double start_objective, final_objective, wall_time;
    const struct calibrate_param *params;
    int nparams;
    const double *iterations; /* [k][1 + nparams]: the objective, then the parameters */
    int niterations;
    const struct calibrate_target *targets;
    int ntargets;
    const double *weight;      /* [METRIC_COUNT] */
    const double *computed;    /* [target][metric], or NULL */
    const double *sensitivity; /* [target][metric][param], or NULL */
    /* schema 12: the global phase (NULL: none) and its budget, the figures' relative sd, the
     * predicted conditions, and the result's posterior and bands (NULL when it failed) */
    const char *global;
    int global_evaluations;
    double noise;
    const struct drop_condition *predict;
    int npredict;
    const struct calibrate_result *result;
};

/* Stores a calibration in one transaction: its row, parameters, every evaluation, the
 * residuals and sensitivities at the optimum, and the calibrated gear as a gear row (its id in
 * *calibrated_gear_id when not NULL). Returns 0 and *id, or -1 with err; nothing is then
 * written. */
int store_put_calibration(struct store *s, const struct store_calibration *c, int64_t *id,
                          int64_t *calibrated_gear_id, char *err, size_t errlen);

struct store_design {
    int64_t campaign_id;
    const char *name, *goal; /* goal: efficiency, peak-load */
    const struct gear *gear;
    const char *gear_origin, *gear_hash;
    const struct gear *designed; /* NULL: no feasible design */
    const char *designed_origin;
    const struct orifice_result *result;
    double stroke_limit, load_factor_limit, rebound_limit; /* 0: none */
    double wall_time;
};

/* Stores an orifice design and the designed gear in one transaction. Returns 0 and *id, or -1
 * with err. */
int store_put_design(struct store *s, const struct store_design *d, int64_t *id, char *err,
                     size_t errlen);

/* ---- the bench ------------------------------------------------------------------------------ */

struct store_bench_test {
    int64_t campaign_id;
    const char *bench_name, *driver;
    const char *bench_parameters; /* JSON: the bench's settings, SI */
    const struct gear *gear;
    const char *gear_origin, *gear_hash;
    const struct drop_condition *condition; /* with its drop mass (0: the gear's M1 + M2) */
    const char *label, *plan_key;
};

/* Starts a drop test (status 'running'), its bench, gear and condition rows found again when
 * they exist, in one transaction. Returns 0 and *test_id, or -1 with err. */
int store_bench_test_begin(struct store *s, const struct store_bench_test *t, int64_t *test_id,
                           char *err, size_t errlen);

struct store_bench_step {
    int64_t test_id;
    int position, attempt;
    const char *name, *status; /* status: ok, failed, repeat, skipped */
    const char *message;       /* may be NULL */
    double value, limit;       /* what the step checked (NAN: none), in unit */
    const char *unit;
    int64_t run_id; /* the drop the step made, or 0 */
    const struct bench_log_entry *log;
    size_t nlog;
};

/* Stores a step and the bench's log entries taken during it, in one transaction. Returns 0,
 * or -1 with err. */
int store_put_bench_step(struct store *s, const struct store_bench_step *b, char *err,
                         size_t errlen);

/* Ends a test: status passed, failed, error or interrupted, a message (or NULL) and its last
 * drop (or 0). */
int store_bench_test_end(struct store *s, int64_t test_id, const char *status, const char *message,
                         int64_t run_id, char *err, size_t errlen);

/* Whether the campaign holds a test of that plan key that ended passed or failed: 1 and its
 * status, 0, or -1 with err. */
int store_bench_test_done(struct store *s, int64_t campaign_id, const char *plan_key, char *status,
                          size_t n, char *err, size_t errlen);

/* ---- what a campaign asks of its own rows --------------------------------------------------- */

struct store_measured_run {
    int64_t run_id;
    struct drop_condition condition; /* as stored, its release height too */
    double metrics[METRIC_COUNT];    /* NAN where the run has none */
};

/* The successful runs of source in the campaign (those of tag; NULL or "": any), by sink speed
 * then run, with their metrics: at most max into out[]. Returns how many, or -1 with err. */
int store_measured_runs(struct store *s, int64_t campaign_id, const char *source, const char *tag,
                        struct store_measured_run *out, int max, char *err, size_t errlen);

/* The names of the sources of the campaign's successful runs (those of tag; NULL or "": any),
 * quoted and comma-separated into out (cut with "..." past len), measured before model
 * sources: what a calibration's measured = ... may name. Returns how many, or -1 with err. */
int store_run_sources(struct store *s, int64_t campaign_id, const char *tag, char *out, size_t len,
                      char *err, size_t errlen);

/* Whether the campaign holds a calibration (a design) of that name that was not stopped: 1 and
 * *gear_json, the latest one's derived gear parameters (malloc'd, NULL when it made none), 0
 * when it holds none, -1 with err. What --resume keeps. */
int store_kept_calibration(struct store *s, int64_t campaign_id, const char *name, char **gear_json,
                           char *err, size_t errlen);
int store_kept_design(struct store *s, int64_t campaign_id, const char *name, char **gear_json,
                      char *err, size_t errlen);

struct store_verdict_row {
    int passed;
    int64_t criterion_id, run_id;
    const char *criterion, *quantity, *op, *source, *unit; /* op: <, <=, > or >= */
    const char *gear, *label, *tag; /* label, tag: NULL when the run has none */
    double limit;                   /* in unit */
    double value;                   /* in unit; NAN: the run had none */
    double margin; /* in unit, verdict_overview's: inside the limit by (negative: failed by); NAN
                      without a value */
    double sink_speed, lift_ratio, drop_mass, attitude; /* the run's condition: m/s, 1, kg, rad */
};

/* Calls each with every verdict of the campaign (verdict_overview's rows): failures first,
 * then by criterion (in declaration order), the worst margin (no value) first, run id. A nonzero
 * return of each ends the walk and is returned; 0 at the end, -1 with err. */
int store_each_verdict(struct store *s, int64_t campaign_id,
                       int (*each)(void *user, const struct store_verdict_row *v), void *user,
                       char *err, size_t errlen);

/* The SQL store_each_verdict steps, for the test that reads the reports' query plans (the
 * report's verdicts are this walk's). */
const char *store_verdicts_sql(void);

struct store_result_run {
    int64_t run_id;
    const char *label, *tag, *message; /* NULL: none */
    const char *source, *status;
    double sink_speed, lift_ratio;
};

/* What store_each_result calls: run at each run, then metric at each of its metrics. */
struct store_results_walk {
    int (*run)(void *user, const struct store_result_run *r);
    int (*metric)(void *user, const char *name, double value);
    void *user;
};

/* Walks the campaign's runs by run id, each with its metrics (the texts valid during the call).
 * A nonzero return of a call ends the walk and is returned; 0 at the end, -1 with err. */
int store_each_result(struct store *s, int64_t campaign_id, const struct store_results_walk *w,
                      char *err, size_t errlen);

/* The canonical JSON of a rig's parameters (SI units), malloc'd, or NULL. */
char *store_rig_json(const struct rig *r);

/* Lowercase hex SHA-256 of data into hex[65]. */
void store_sha256(const void *data, size_t len, char hex[65]);

#endif
