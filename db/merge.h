/* merge: brings the stores of a campaign's shards (`droptest run --shard K/N`) into one store
 * (docs/database.md, "Merged shards"), by SQL on each shard's file attached to the store's
 * connection: gears, rigs, conditions and sources found again by their content, runs with
 * their metrics, histories and verdicts, calibrations and designs, under new ids.
 *
 * A merge goes in two passes over the shards: merge_stage reads which runs are new (by plan
 * key: a run the merged campaign holds already, or another shard's of the same key, is not
 * taken twice), merge_number gives them their ids in the plan's order, and merge_copy copies
 * them, up to MERGE_GROUP shards a transaction. The caller works on a copy of its output and
 * renames it over the output only when everything went. */
#ifndef DROPTEST_MERGE_H
#define DROPTEST_MERGE_H

#include <stddef.h>
#include <stdint.h>

#include "store.h"

/* What a shard's file says of the campaign it ran. */
struct merge_shard {
    int64_t campaign_id; /* in the shard's file */
    char name[256], sha256[65], status[16];
    char *script, *parameters; /* malloc'd: the script's text, the parameters' JSON */
};

/* Copies the store whole into the file to, which must be absent or empty (VACUUM INTO): what
 * a merge works on. Returns 0, or -1 with err. */
int merge_snapshot(struct store *s, const char *to, char *err, size_t errlen);

/* Gives the empty file at path (a new merged store, before store_open makes its tables) pages
 * of 16 KiB instead of SQLite's 4 KiB: a third less work a copied metric. Returns 0, or -1 with
 * err. */
int merge_new_file(const char *path, char *err, size_t errlen);

/* Reads the latest campaign run with --shard in the store at path (attached for the call).
 * Returns 1 and *sh (merge_shard_free frees it), 0 when the file holds none, -1 with err. */
int merge_read_shard(struct store *s, const char *path, struct merge_shard *sh, char *err,
                     size_t errlen);

/* Refuses shard k of n of campaign name into the store when it holds a campaign of that name
 * run with another --shard (another K or N), or a campaign of another name run with any
 * --shard (merge reads one shard campaign of a store). Returns 0, or -1 with err naming both
 * shards. */
int merge_refuse_other_shard(struct store *s, const char *name, int k, int n, char *err,
                             size_t errlen);

/* Frees what merge_read_shard allocated; sh may be zeroed. */
void merge_shard_free(struct merge_shard *sh);

/* Calls each with the id and parameters of every campaign of s of that name and script made
 * by a merge (its parameters hold "--shards"), latest first, until each returns nonzero.
 * Returns each's last return, or -1 with err. */
int merge_each_merged(struct store *s, const char *name, const char *sha256,
                      int (*each)(void *user, int64_t id, const char *parameters), void *user,
                      char *err, size_t errlen);

/* Sets the store's connection up for a merge into a file of its own (no foreign-key check of
 * each copied row, no journal on disk nor sync), and back as store_open left it. Returns 0, or
 * -1 with err. */
int merge_prepare(struct store *s, char *err, size_t errlen);
int merge_finish(struct store *s, char *err, size_t errlen);

/* Pass 1: the runs of the shard's campaign that campaign_id holds no run of the same plan key
 * of (and no shard staged before), as shard number index. *staged receives how many. Returns
 * 0, or -1 with err. */
int merge_stage(struct store *s, int index, const char *path, int64_t shard_campaign,
                int64_t campaign_id, long long *staged, char *err, size_t errlen);

/* The staged runs' new ids, after the store's last, in the plan's order: the measured data,
 * then the planned runs by their place in the plan, then the others (calibrations' and
 * designs') as their shard stored them. Returns 0, or -1 with err. */
int merge_number(struct store *s, char *err, size_t errlen);

/* The most shards merge_copy takes at once: SQLite attaches at most 10 files to a connection
 * (SQLITE_MAX_ATTACHED, Debian's build), and a merge's own connection may attach others. */
#define MERGE_GROUP 8

/* Pass 2: copies the staged runs of shards first to first + n - 1 (n from 1 to MERGE_GROUP,
 * their files at paths, their campaigns' ids in shard_campaigns): their gears, rigs, conditions,
 * sources, metrics, histories (as they are stored) and verdicts (not those of error criteria,
 * which campaign_judge makes over the whole), the campaign's criteria, and their calibrations
 * and designs that campaign_id does not hold one of the same name of; all n in one transaction
 * (a commit writes the pages its shards touched, most of the run table's when the shards' runs
 * interleave: one commit for 8 shards instead of 8). Returns 0, or -1 with err naming the shard
 * (nothing of the n shards then written). */
int merge_copy(struct store *s, int first, int n, const char *const *paths,
               const int64_t *shard_campaigns, int64_t campaign_id, char *err, size_t errlen);

/* Removes the campaign's comparisons and its error criteria's verdicts, which campaign_judge
 * then makes again over every run. Returns 0, or -1 with err. */
int merge_unjudge(struct store *s, int64_t campaign_id, char *err, size_t errlen);

struct merge_counts {
    long long planned;  /* runs of the plan ("run#" keys) */
    long long measured; /* measured data ("measured#" keys) */
    long long failed;   /* runs that failed */
};

/* What campaign_id holds. Returns 0, or -1 with err. */
int merge_count(struct store *s, int64_t campaign_id, struct merge_counts *c, char *err,
                size_t errlen);

/* Sets the campaign's parameters (a JSON object). Returns 0, or -1 with err. */
int merge_set_parameters(struct store *s, int64_t campaign_id, const char *parameters, char *err,
                         size_t errlen);

#endif
