#!/usr/bin/env bash
# A campaign in shards (`droptest run --shard K/N`) brought together by `droptest merge`: the
# merged store holds what the campaign run in one process holds (the same runs under the same
# ids, every metric bit for bit, the same histories, comparisons and verdicts); a shard killed
# and resumed; a merge again adding nothing; shards of another script or other --param values
# refused with OUT unchanged; a missing shard said and the campaign not completed; bad --shard
# values refused.
# usage: shards.sh DROPTEST SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
test_dirs "$1" "$2"
cd "$lua" || exit 1

# every stored figure of a store's campaign 'shards', by run id and plan key (%!.17g: the
# value's every digit)
figures() {
  sqlite3 "$1" "
    SELECT 'run', r.run_id, r.plan_key, r.status, r.label, r.tag, s.name, g.content_hash,
           k.sink_speed, k.lift_ratio, r.rtol, r.steps, r.rhs_evals
      FROM run r JOIN source s USING (source_id) JOIN gear g USING (gear_id)
      JOIN condition k USING (condition_id) ORDER BY r.run_id;
    SELECT 'metric', run_id, name, printf('%!.17g', value), unit FROM metric ORDER BY 2, 3;
    SELECT 'history', run_id, samples, rate, channels, encoding, hex(data) FROM history ORDER BY 2;
    SELECT 'comparison', reference_run_id, candidate_run_id, metric, printf('%!.17g', relative_error)
      FROM comparison ORDER BY 2, 3, 4;
    SELECT 'verdict', c.name, v.run_id, printf('%!.17g', v.value), v.passed
      FROM verdict v JOIN criterion c USING (criterion_id) ORDER BY 2, 3;
    SELECT 'campaign', name, status, script_sha256 FROM campaign;"
}

expect merge-help 0 'usage: droptest merge --db OUT.db SHARD.db' -- "$bin" merge --help
expect help-lists-merge 0 'merge +bring the stores' -- "$bin" help
expect run-help-shard 0 '--shard K/N' -- "$bin" run --help

# the whole campaign in one process, then in 3 shards merged
"$bin" run shards.lua --db "$tmp/one.db" >/dev/null 2>&1
expect one-process 0 '^18$' -- q "$tmp/one.db" "SELECT count(*) FROM run"
for k in 1 2 3; do "$bin" run shards.lua --db "$tmp/s$k.db" --shard $k/3 >"$tmp/s$k.out" 2>&1; done
expect shard-says 0 '^shard 2/3: [0-9]+ of the plan.s 16 runs' -- cat "$tmp/s2.out"
expect shards-partition 0 '^16$' -- bash -c "for k in 1 2 3; do sqlite3 '$tmp/s'\$k.db \"SELECT plan_key FROM run WHERE plan_key GLOB 'run#*'\"; done | sort -u | wc -l"
# a shard's dry run lists the shard's runs alone, the very ones the shard carries out
for k in 1 2 3; do
  n=$(sqlite3 "$tmp/s$k.db" "SELECT count(*) FROM run WHERE plan_key GLOB 'run#*'")
  expect "shard-dry-run-$k" 0 "^shard $k/3: $n of the plan.s 16 runs listed" -- "$bin" run shards.lua --dry-run --shard $k/3
  expect "shard-dry-run-rows-$k" 0 "^$n\$" -- bash -c "'$bin' run shards.lua --dry-run --shard $k/3 | grep -Ec '^ +[0-9]+  '"
done
expect shard-dry-run-union 0 '^16$' -- bash -c "for k in 1 2 3; do '$bin' run shards.lua --dry-run --shard \$k/3 | grep -E '^ +[0-9]+  ' | awk '{print \$1}'; done | sort -u | wc -l"
expect shards-no-overlap 0 '^16$' -- bash -c "for k in 1 2 3; do sqlite3 '$tmp/s'\$k.db \"SELECT plan_key FROM run WHERE plan_key GLOB 'run#*'\"; done | wc -l"
expect shard-parameters 0 '^2/3$' -- q "$tmp/s2.db" "SELECT json_extract(parameters, '$.\"--shard\"') FROM campaign"
expect shard-report 0 'Campaign|campaign' -- "$bin" report --db "$tmp/s2.db"
expect shard-sql 0 '^[0-9]+$' -- "$bin" sql --db "$tmp/s3.db" "SELECT count(*) FROM run"
expect merge 1 'campaign shards: 18 runs new in .*: 16 of the plan.s 16 runs \(0 failed\), 2 of 2 measured; criteria: 19 passed, 3 failed' -- "$bin" merge --db "$tmp/m.db" "$tmp/s1.db" "$tmp/s2.db" "$tmp/s3.db"
figures "$tmp/one.db" >"$tmp/one.txt"
figures "$tmp/m.db" >"$tmp/m.txt"
expect merged-figures 0 '^same$' -- bash -c "diff '$tmp/one.txt' '$tmp/m.txt' >&2 && echo same"
expect merged-figures-many 0 '^[0-9]{3}$' -- bash -c "wc -l <'$tmp/one.txt'"
expect merged-comparisons 0 '^8\|22$' -- q "$tmp/m.db" "SELECT (SELECT count(*) FROM comparison), (SELECT count(*) FROM verdict)"
expect merged-completed 0 '^completed\|1-3\|3$' -- q "$tmp/m.db" "SELECT status, json_extract(parameters, '$.\"--merged\"'), json_extract(parameters, '$.\"--shards\"') FROM campaign"
expect merged-report 0 'shards' -- "$bin" report --db "$tmp/m.db" --campaign shards

# in 11 shards: merge_copy takes 8 shards a transaction (MERGE_GROUP), so the 11 go in two
# groups; the merged store is still the one process's, every id and figure (some shards hold no
# planned run)
for k in $(seq 11); do "$bin" run shards.lua --db "$tmp/e$k.db" --shard $k/11 >/dev/null 2>&1; done
expect merge-eleven 1 '18 runs new in .*: 16 of the plan.s 16 runs \(0 failed\), 2 of 2 measured' -- "$bin" merge --db "$tmp/m11.db" $(for k in $(seq 11); do echo "$tmp/e$k.db"; done)
figures "$tmp/m11.db" >"$tmp/m11.txt"
expect merged-eleven-figures 0 '^same$' -- bash -c "diff '$tmp/one.txt' '$tmp/m11.txt' >&2 && echo same"

# merging again, the same shard twice, adds nothing
sum=$(figures "$tmp/m.db" | sha256sum)
expect merge-again 1 '0 runs new' -- "$bin" merge --db "$tmp/m.db" "$tmp/s2.db" "$tmp/s2.db" "$tmp/s1.db" "$tmp/s3.db"
figures_sum() { figures "$tmp/m.db" | sha256sum; }
expect merge-again-same 0 "^$sum\$" -- figures_sum

# shards merged one by one come to the same runs and figures
"$bin" merge --db "$tmp/inc.db" "$tmp/s3.db" >/dev/null 2>&1
expect incremental-missing 3 'shards 1-2 of 3 missing: the campaign is not completed' -- "$bin" merge --db "$tmp/inc.db" "$tmp/s3.db"
expect incremental-status 0 '^interrupted\|merged shards 3 of 3: shards 1-2 missing' -- q "$tmp/inc.db" "SELECT status, message FROM campaign"
"$bin" merge --db "$tmp/inc.db" "$tmp/s1.db" >/dev/null 2>&1
expect incremental-done 1 '16 of the plan.s 16 runs' -- "$bin" merge --db "$tmp/inc.db" "$tmp/s2.db"
by_key() { sqlite3 "$1" "SELECT r.plan_key, m.name, printf('%!.17g', m.value) FROM run r JOIN metric m USING (run_id) ORDER BY 1, 2; SELECT c.name, r.plan_key, v.passed FROM verdict v JOIN criterion c USING (criterion_id) JOIN run r USING (run_id) ORDER BY 1, 2; SELECT status FROM campaign"; }
by_key "$tmp/one.db" >"$tmp/one.key"
by_key "$tmp/inc.db" >"$tmp/inc.key"
expect incremental-same 0 '^same$' -- bash -c "diff '$tmp/one.key' '$tmp/inc.key' >&2 && echo same"

# a missing shard: said, the campaign not completed, exit 3
expect missing-shard 3 'shards 3 of 3 missing: the campaign is not completed' -- "$bin" merge --db "$tmp/miss.db" "$tmp/s1.db" "$tmp/s2.db"
expect missing-runs 3 '[0-9]+ of the plan.s 16 runs missing' -- "$bin" merge --db "$tmp/miss2.db" "$tmp/s1.db"
expect missing-status 0 '^interrupted$' -- q "$tmp/miss.db" "SELECT status FROM campaign"

# a shard killed and resumed: the merge is the same as the whole campaign's (runs are committed
# in groups of a fifth of a second: the shard has to outlast its first group)
"$bin" run series.lua --db "$tmp/series.db" --param n=3000 >/dev/null 2>&1
"$bin" run series.lua --db "$tmp/k1.db" --param n=3000 --shard 1/2 >/dev/null 2>&1 &
pid=$!
wait_runs "$tmp/k1.db" 20 # a commit a fifth of a second: the shard of 1 500 runs is still under way
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
expect killed-shard 0 '^running$' -- q "$tmp/k1.db" "SELECT status FROM campaign"
"$bin" run series.lua --db "$tmp/k2.db" --param n=3000 --shard 2/2 >/dev/null 2>&1
expect killed-shard-merge 3 'of the plan.s 3000 runs missing' -- "$bin" merge --db "$tmp/killed.db" "$tmp/k1.db" "$tmp/k2.db"
expect resume-other-shard 2 'k1.db: holds shard 1/2 of campaign .series. \(campaign 1\), not shard 2/2: a store is one shard.s' -- "$bin" run series.lua --db "$tmp/k1.db" --param n=3000 --shard 2/2 --resume
expect resume-shard 0 'kept from before' -- "$bin" run series.lua --db "$tmp/k1.db" --param n=3000 --shard 1/2 --resume
expect resumed-merge 0 '3000 of the plan.s 3000 runs' -- "$bin" merge --db "$tmp/killed.db" "$tmp/k1.db" "$tmp/k2.db"
# merged again into the same OUT, the runs that came later come after (by plan key the same);
# into a new OUT, under the ids of the whole campaign
series_figures() { sqlite3 "$1" "SELECT r.plan_key, m.name, printf('%!.17g', m.value) FROM run r JOIN metric m USING (run_id) ORDER BY 1, 2; SELECT status FROM campaign"; }
series_figures "$tmp/series.db" >"$tmp/series.txt"
series_figures "$tmp/killed.db" >"$tmp/killed.txt"
expect resumed-figures 0 '^same$' -- bash -c "diff '$tmp/series.txt' '$tmp/killed.txt' >&2 && echo same"
"$bin" merge --db "$tmp/killed2.db" "$tmp/k2.db" "$tmp/k1.db" >/dev/null 2>&1
expect resumed-ids 0 '^same$' -- bash -c "diff <(sqlite3 '$tmp/series.db' \"SELECT r.run_id, r.plan_key, m.name, printf('%!.17g', m.value) FROM run r JOIN metric m USING (run_id) ORDER BY 1, 3\") <(sqlite3 '$tmp/killed2.db' \"SELECT r.run_id, r.plan_key, m.name, printf('%!.17g', m.value) FROM run r JOIN metric m USING (run_id) ORDER BY 1, 3\") >&2 && echo same"

# calibrations and designs: shard 1 carries them out, the others say so; merged, they are the
# whole campaign's, with their uncertainty (sd, correlations, bands: they were left out before)
for c in paper_calibrate orifice_design; do
  "$bin" run "$src/campaigns/$c.lua" --db "$tmp/$c.db" >/dev/null 2>&1
  "$bin" run "$src/campaigns/$c.lua" --db "$tmp/${c}1.db" --shard 1/2 >/dev/null 2>&1
  expect "$c-shard-2-says" 0 'shard 2/2: the plan.s 1 calibrations and designs are carried out by shard 1' -- "$bin" run "$src/campaigns/$c.lua" --db "$tmp/${c}2.db" --shard 2/2
  expect "$c-shard-2-none" 0 '^0\|0$' -- q "$tmp/${c}2.db" "SELECT (SELECT count(*) FROM calibration), (SELECT count(*) FROM orifice_design)"
  "$bin" merge --db "$tmp/${c}m.db" "$tmp/${c}1.db" "$tmp/${c}2.db" >/dev/null 2>&1
  cal() { sqlite3 "$1" "SELECT name, model, method, status, evaluations, printf('%!.17g', final_objective), g.content_hash FROM calibration c JOIN gear g ON g.gear_id = c.calibrated_gear_id ORDER BY 1; SELECT c.name, p.path, printf('%!.17g', p.final), printf('%!.17g', p.sd), p.prior_sd, p.unidentified FROM calibration_parameter p JOIN calibration c USING (calibration_id) ORDER BY 1, 2; SELECT global_method, noise, printf('%!.17g', misfit), unidentified FROM calibration; SELECT count(*), printf('%!.17g', sum(correlation)) FROM calibration_correlation; SELECT b.role, b.metric, k.sink_speed, printf('%!.17g', b.value), printf('%!.17g', b.sd) FROM calibration_band b JOIN condition k USING (condition_id) ORDER BY 1, 2, 3; SELECT count(*) FROM calibration_iteration; SELECT count(*), sum(derivative) FROM calibration_sensitivity; SELECT name, goal, printf('%!.17g', final_objective), printf('%!.17g', stroke_margin), g.content_hash FROM orifice_design d JOIN gear g ON g.gear_id = d.designed_gear_id; SELECT r.run_id, r.plan_key, m.name, printf('%!.17g', m.value) FROM run r JOIN metric m USING (run_id) ORDER BY 1, 3"; }
  expect "$c-merged-one" 0 '^1\|[0-9]+$' -- q "$tmp/${c}m.db" "SELECT (SELECT count(*) FROM calibration) + (SELECT count(*) FROM orifice_design), (SELECT count(*) FROM metric)"
  expect "$c-merged" 0 '^same$' -- bash -c "diff <(cd / && $(declare -f cal); cal '$tmp/$c.db') <(cd / && $(declare -f cal); cal '$tmp/${c}m.db') >&2 && echo same"
done

# refused, OUT unchanged: another script, other --param values, another split, not a shard
sum=$(sha256sum <"$tmp/m.db")
"$bin" run series.lua --db "$tmp/other.db" --param n=4 --shard 1/3 >/dev/null 2>&1
"$bin" run shards.lua --db "$tmp/param.db" --param n=3 --shard 1/3 >/dev/null 2>&1
"$bin" run shards.lua --db "$tmp/hist.db" --history none --shard 1/3 >/dev/null 2>&1
"$bin" run shards.lua --db "$tmp/split.db" --shard 1/4 >/dev/null 2>&1
expect other-script 2 "other.db: a shard of campaign 'series' .*, not of 'shards' .*; .*m.db is untouched" -- "$bin" merge --db "$tmp/m.db" "$tmp/s1.db" "$tmp/other.db"
expect other-param 2 'param.db: not a shard of the same campaign: .*param.db was run with --param n=3, .*s1.db without it' -- "$bin" merge --db "$tmp/m.db" "$tmp/s1.db" "$tmp/param.db"
expect other-history 2 'hist.db: not a shard of the same campaign: .*hist.db was run with --history none' -- "$bin" merge --db "$tmp/m.db" "$tmp/s1.db" "$tmp/hist.db"
expect other-split 2 'split.db: shard 1/4, where .*s1.db is shard 1/3' -- "$bin" merge --db "$tmp/m.db" "$tmp/s1.db" "$tmp/split.db"
expect other-split-out 2 'merged from 3 shards; these are of 4' -- "$bin" merge --db "$tmp/m.db" "$tmp/split.db"
expect not-a-shard 2 'one.db: holds no campaign run with --shard' -- "$bin" merge --db "$tmp/m.db" "$tmp/one.db"
expect no-such-shard 2 'nope.db' -- "$bin" merge --db "$tmp/m.db" "$tmp/nope.db"
expect no-such-file-made 0 '^none$' -- bash -c "ls '$tmp/nope.db' 2>/dev/null || echo none"
printf 'not sqlite' >"$tmp/junk.db"
expect junk-shard 2 'junk.db' -- "$bin" merge --db "$tmp/m.db" "$tmp/junk.db"
expect shard-is-out 2 'is the output' -- "$bin" merge --db "$tmp/m.db" "$tmp/m.db"
ln -s "$tmp/m.db" "$tmp/link.db"
expect out-link 2 'link.db: not a regular file \(a symbolic link\)' -- "$bin" merge --db "$tmp/link.db" "$tmp/s1.db"
expect out-link-kept 0 '^link$' -- bash -c "[ -L '$tmp/link.db' ] && echo link"
expect out-unchanged 0 "^$sum\$" -- bash -c "sha256sum <'$tmp/m.db'"
expect no-temp-left 0 '^none$' -- bash -c "ls -a '$tmp' | grep -q merge- && ls -a '$tmp' | grep merge- || echo none"
expect no-out-made 0 '^none$' -- bash -c "'$bin' merge --db '$tmp/new.db' '$tmp/s1.db' '$tmp/other.db' 2>/dev/null; ls '$tmp'/new.db* 2>/dev/null || echo none"

# an OUT that may not be written is refused, not replaced by the copy renamed over it (the
# folder is writable: the rename would go); as root, the check is a user's (setpriv)
mkdir "$tmp/ro" && chmod 777 "$tmp/ro" && chmod 755 "$tmp"
cp "$tmp/one.db" "$tmp/ro/out.db" && cp "$tmp/s1.db" "$tmp/ro/s1.db" && chmod 444 "$tmp/ro/out.db"
as_user=()
[ "$(id -u)" = 0 ] && command -v setpriv >/dev/null && as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups)
sum=$(sha256sum <"$tmp/ro/out.db")
if [ "$(id -u)" != 0 ] || [ ${#as_user[@]} -gt 0 ]; then # root without setpriv writes anything
  expect out-read-only 2 'out.db: cannot write it: Permission denied; it is untouched' -- "${as_user[@]}" "$bin" merge --db "$tmp/ro/out.db" "$tmp/ro/s1.db"
  expect out-read-only-kept 0 "^$sum\$" -- bash -c "sha256sum <'$tmp/ro/out.db'"
fi
mkdir "$tmp/dir.db"
expect out-directory 2 'dir.db: not a regular file \(a directory\)' -- "$bin" merge --db "$tmp/dir.db" "$tmp/s1.db"

# what a merge killed outright (SIGKILL) left beside OUT, its hidden copy, goes at the next merge;
# the copy of a merge under way (locked) stays
printf 'left' >"$tmp/.m.db.merge-AbC123"
printf 'left' >"$tmp/.m.db.merge-AbC123-wal"
printf 'busy' >"$tmp/.m.db.merge-Busy12"
flock "$tmp/.m.db.merge-Busy12" sleep 30 &
lock_pid=$!
sleep 0.2
expect leftover-said 1 'removed .*/\.m\.db\.merge-AbC123, the copy a merge that was killed left' -- "$bin" merge --db "$tmp/m.db" "$tmp/s1.db"
expect leftover-gone 0 '^\.m\.db\.merge-Busy12 $' -- bash -c "ls -a '$tmp' | grep merge- | tr '\n' ' '"
kill "$lock_pid" 2>/dev/null
wait "$lock_pid" 2>/dev/null
rm -f "$tmp/.m.db.merge-Busy12"

# OUT written by another process while the merge ran (stopped once its copy is there): refused,
# what the other process wrote kept
cp "$tmp/one.db" "$tmp/w.db"
"$bin" merge --db "$tmp/w.db" "$tmp/k1.db" "$tmp/k2.db" >"$tmp/w.out" 2>&1 &
pid=$!
size=$(($(stat -c %s "$tmp/w.db") * 9 / 10)) # stopped once the copy is (nearly) made
until [ "$(stat -c %s "$tmp"/.w.db.merge-* 2>/dev/null | head -1)" -ge "$size" ] 2>/dev/null ||
  ! kill -0 "$pid" 2>/dev/null; do :; done
kill -STOP "$pid" 2>/dev/null
sqlite3 "$tmp/w.db" "UPDATE campaign SET message = 'written meanwhile'"
kill -CONT "$pid" 2>/dev/null
wait "$pid"
echo "exit $?" >>"$tmp/w.out"
expect out-written-meanwhile 0 'w.db: (changed while the merge ran .*: merge again|another process has it open .*); .*w.db is untouched' -- cat "$tmp/w.out"
expect out-written-kept 0 '^written meanwhile\|1$' -- q "$tmp/w.db" "SELECT message, count(*) FROM campaign"
expect out-written-exit 0 '^exit 2$' -- tail -1 "$tmp/w.out"

# a shard run into a store holding another shard, or a shard of another split, of the same
# campaign: refused at run time, the store as it was
cp "$tmp/s1.db" "$tmp/two.db"
expect run-other-shard 2 "two.db: holds shard 1/3 of campaign 'shards' \(campaign 1\), not shard 2/3: a store is one shard's \(run each shard with its own --db\)" -- "$bin" run shards.lua --db "$tmp/two.db" --shard 2/3
expect run-other-split 2 "two.db: holds shard 1/3 of campaign 'shards' \(campaign 1\), not shard 1/4" -- "$bin" run shards.lua --db "$tmp/two.db" --shard 1/4
expect run-other-shard-kept 0 '^1\|1/3$' -- q "$tmp/two.db" "SELECT count(*), json_extract(parameters, '$.\"--shard\"') FROM campaign"
expect run-same-shard-again 1 'shard 1/3: ' -- "$bin" run shards.lua --db "$tmp/two.db" --shard 1/3
# the campaign renamed (a shard of another campaign in the store): refused too, since merge reads
# one shard campaign of a store, the last, and the other was lost without a word
sed 's/dt.campaign "shards"/dt.campaign "shards renamed"/' shards.lua >"$tmp/renamed.lua"
cp gear.lua "$tmp/"
expect run-renamed-shard 2 "two.db: holds shard 1/3 of campaign 'shards' \(campaign [0-9]+\), not shard 2/3 of 'shards renamed': a store is one shard's" -- "$bin" run "$tmp/renamed.lua" --db "$tmp/two.db" --shard 2/3
expect run-renamed-same-shard 2 "not shard 1/3 of 'shards renamed'" -- "$bin" run "$tmp/renamed.lua" --db "$tmp/two.db" --shard 1/3
expect run-renamed-kept 0 '^shards$' -- q "$tmp/two.db" "SELECT DISTINCT name FROM campaign WHERE json_extract(parameters, '$.\"--shard\"') IS NOT NULL"
expect run-unsharded-beside 1 'campaign shards' -- "$bin" run shards.lua --db "$tmp/two.db"
# one store holding two shards of a split (as a droptest that did not refuse it wrote them):
# refused by merge (only the last was merged, the other said missing though it was given)
cp "$tmp/s1.db" "$tmp/two.db"
sqlite3 "$tmp/two.db" "INSERT INTO campaign (name, script, script_sha256, started_at, ended_at, status, droptest_version, host, parameters) SELECT name, script, script_sha256, started_at, ended_at, status, droptest_version, host, json_set(parameters, '$.\"--shard\"', '2/3') FROM campaign"
expect two-shards-one-store 2 "two.db: holds shard 2/3 of campaign 'shards' \(campaign 2\) and shard 1/3 \(campaign 1\)" -- "$bin" merge --db "$tmp/two-m.db" "$tmp/two.db" "$tmp/s3.db"
expect two-shards-no-out 0 '^none$' -- bash -c "ls '$tmp'/two-m.db* 2>/dev/null || echo none"
# one store holding shards of two campaigns (the campaign renamed, written by a droptest that
# did not refuse it): refused by merge (only the last was read, the other lost without a word)
cp "$tmp/s1.db" "$tmp/two.db"
sqlite3 "$tmp/two.db" "INSERT INTO campaign (name, script, script_sha256, started_at, ended_at, status, droptest_version, host, parameters) SELECT 'renamed', script, script_sha256, started_at, ended_at, status, droptest_version, host, json_set(parameters, '$.\"--shard\"', '2/3') FROM campaign"
expect two-campaigns-one-store 2 "two.db: holds shard 2/3 of campaign 'renamed' \(campaign 2\) and shard 1/3 of campaign 'shards' \(campaign 1\)" -- "$bin" merge --db "$tmp/two-m.db" "$tmp/two.db"
expect two-campaigns-no-out 0 '^none$' -- bash -c "ls '$tmp'/two-m.db* 2>/dev/null || echo none"
"$bin" run shards.lua --db "$tmp/resplit.db" --shard 1/4 >/dev/null 2>&1
sqlite3 "$tmp/resplit.db" "INSERT INTO campaign (name, script, script_sha256, started_at, ended_at, status, droptest_version, host, parameters) SELECT name, script, script_sha256, started_at, ended_at, status, droptest_version, host, json_set(parameters, '$.\"--shard\"', '1/3') FROM campaign"
expect resplit-store-merged 3 'shards 2-3 of 3 missing' -- "$bin" merge --db "$tmp/resplit-m.db" "$tmp/resplit.db"

# a shard edited by hand, a run referring to a condition it does not hold: refused, not merged
# without its run but with its metrics and verdicts (foreign keys broken in OUT)
cp "$tmp/s2.db" "$tmp/damaged.db"
sqlite3 "$tmp/damaged.db" "PRAGMA foreign_keys = OFF; UPDATE run SET condition_id = 9999 WHERE run_id = (SELECT max(run_id) FROM run)"
expect damaged-shard 2 'damaged.db: run [0-9]+ .* refers to a gear, condition or source it does not hold \(gear [0-9]+, condition 9999, source [0-9]+\): the store is damaged' -- "$bin" merge --db "$tmp/damaged-m.db" "$tmp/s1.db" "$tmp/damaged.db" "$tmp/s3.db"
expect damaged-no-out 0 '^none$' -- bash -c "ls '$tmp'/damaged-m.db* 2>/dev/null || echo none"
# a shard's time history cut short, or its channels unreadable: refused naming the shard and
# the run, OUT not made (the reader would refuse the history in OUT later)
cp "$tmp/s2.db" "$tmp/cut.db"
sqlite3 "$tmp/cut.db" "UPDATE history SET data = substr(data, 1, 10) WHERE run_id = (SELECT max(run_id) FROM history)"
expect damaged-history 2 'cut.db: run [0-9]+ \(run#[0-9]+.*\): a damaged time history: 10 bytes \(q24\) cannot hold [0-9]+ samples of 13 channels: the store is damaged; .*cut-m.db is untouched' -- "$bin" merge --db "$tmp/cut-m.db" "$tmp/s1.db" "$tmp/cut.db" "$tmp/s3.db"
# a compact history cut by one byte, or one byte longer: as damaged (the reader refuses it; only
# a blob shorter than a byte a sample was refused)
cp "$tmp/s2.db" "$tmp/cut1.db"
sqlite3 "$tmp/cut1.db" "UPDATE history SET data = substr(data, 1, length(data) - 1) WHERE run_id = (SELECT max(run_id) FROM history)"
expect damaged-history-byte 2 'cut1.db: run [0-9]+ \(run#[0-9]+.*\): a damaged time history: [0-9]+ bytes \(q24\) cannot hold [0-9]+ samples of 13 channels: the store is damaged; .*cut-m.db is untouched' -- "$bin" merge --db "$tmp/cut-m.db" "$tmp/s1.db" "$tmp/cut1.db" "$tmp/s3.db"
cp "$tmp/s2.db" "$tmp/cut1.db"
sqlite3 "$tmp/cut1.db" "UPDATE history SET data = CAST(data || x'00' AS BLOB) WHERE run_id = (SELECT min(run_id) FROM history)"
expect damaged-history-longer 2 'cut1.db: run [0-9]+ .*: a damaged time history: [0-9]+ bytes \(q24\)' -- "$bin" merge --db "$tmp/cut-m.db" "$tmp/cut1.db"
sqlite3 "$tmp/cut.db" "UPDATE history SET data = zeroblob(8 * samples * 13 - 1), encoding = 'f64' WHERE run_id = (SELECT max(run_id) FROM history)"
expect damaged-history-f64 2 'cut.db: run [0-9]+ .*: a damaged time history: [0-9]+ bytes \(f64\) cannot hold [0-9]+ samples of 13 channels' -- "$bin" merge --db "$tmp/cut-m.db" "$tmp/cut.db"
sqlite3 "$tmp/cut.db" "UPDATE history SET data = zeroblob(8 * samples * 13) WHERE run_id = (SELECT max(run_id) FROM history)"
expect whole-history-f64 3 'shards 1,3 of 3 missing' -- "$bin" merge --db "$tmp/cut-m2.db" "$tmp/cut.db"
sqlite3 "$tmp/cut.db" "UPDATE history SET channels = '{}' WHERE run_id = (SELECT max(run_id) FROM history)"
expect damaged-history-channels 2 'cut.db: run [0-9]+ .*: a damaged time history: [0-9]+ bytes \(f64\) cannot hold [0-9]+ samples of 0 channels' -- "$bin" merge --db "$tmp/cut-m.db" "$tmp/cut.db"
expect damaged-history-no-out 0 '^none$' -- bash -c "ls '$tmp'/cut-m.db* 2>/dev/null || echo none"

# the command line
expect merge-no-db 2 'expected --db OUT.db and at least one shard' -- "$bin" merge "$tmp/s1.db"
expect merge-no-shard 2 'expected --db OUT.db and at least one shard' -- "$bin" merge --db "$tmp/x.db"
expect merge-bad-option 2 "unknown or incomplete option '--nope'" -- "$bin" merge --nope --db "$tmp/x.db" "$tmp/s1.db"
for bad in 0/3 4/3 1/0 -1/3 a/3 1/3x 3 /3 1/ '' ' 1/3' 1//3 9999999999/9999999999 1/1000001; do
  expect "shard-bad-[$bad]" 2 "--shard '$bad': expected K/N, whole numbers with 1 <= K <= N" -- "$bin" run shards.lua --db "$tmp/bad.db" --shard "$bad"
done
expect shard-bad-nothing 0 '^none$' -- bash -c "ls '$tmp'/bad.db* 2>/dev/null || echo none"
expect shard-bench-refused 2 'drop tests on a bench, which cannot be split' -- "$bin" run "$src/campaigns/paper_bench.lua" --db "$tmp/bench.db" --shard 1/2

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
