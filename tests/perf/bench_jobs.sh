#!/usr/bin/env bash
# bench_jobs.sh DROPTEST SOURCE_DIR WORKDIR [ROUNDS]: issue 16's --jobs figure (make perf).
# 10 000 metrics-only theoretical drops (tests/lua/sweep.lua), ROUNDS times (5) at --jobs 1
# then --jobs 2 in turn: each run's wall and user + sys time, then the best of each and their
# ratio. On a machine shared with other work the best counts; docs/performance.md says why.
set -u
bin=$1 src=$2 dir=$3 rounds=${4:-5}
mkdir -p "$dir"
best1='' best2=''
for _ in $(seq "$rounds"); do
  for j in 1 2; do
    rm -f "$dir/jobs.db" "$dir/jobs.db-wal" "$dir/jobs.db-shm"
    /usr/bin/time -o "$dir/time" -f '%e %U %S' "$bin" run "$src/tests/lua/sweep.lua" \
      --db "$dir/jobs.db" --param n=10000 --param history=none --history none --jobs "$j" \
      >/dev/null 2>&1
    read -r wall user sys <"$dir/time"
    echo "--jobs $j: $wall s wall, $(awk -v u="$user" -v s="$sys" 'BEGIN {print u + s}') s processor (load $(cut -d' ' -f1 /proc/loadavg))"
    if [ "$j" = 1 ]; then best=$best1; else best=$best2; fi
    if [ -z "$best" ] || awk -v w="$wall" -v b="$best" 'BEGIN {exit !(w < b)}'; then best=$wall; fi
    if [ "$j" = 1 ]; then best1=$best; else best2=$best; fi
  done
done
echo "10 000 metrics-only runs, best of $rounds: --jobs 1 $best1 s, --jobs 2 $best2 s: $(awk -v a="$best1" -v b="$best2" 'BEGIN {printf "%.2f", a / b}') x"
