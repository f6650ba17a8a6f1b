# Shared by the shell tests: expect NAME CODE PATTERN -- COMMAND... runs COMMAND and checks its
# exit code is CODE and its output (stdout and stderr) matches PATTERN (grep -E). The caller
# prints "$pass passed, $fail failed" at the end.
pass=0
fail=0

# test_dirs DROPTEST SOURCE_DIR: bin, src, lua (its tests/lua) and tmp, a fresh folder removed
# at exit; q DB SQL asks the store.
test_dirs() {
  bin=$1
  src=$2
  lua=$src/tests/lua
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
}
q() { sqlite3 "$1" "$2"; }

# metric_columns DB BEFORE AFTER: the built-in metrics' columns of run_metric (schema 14), in
# their order, each between BEFORE and AFTER, comma-separated: for SQL that copies a run's row.
metric_columns() {
  sqlite3 "$1" "SELECT group_concat('${2-}' || name || '${3-}', ', ') FROM (SELECT name FROM metric_kind
                 WHERE position IS NOT NULL ORDER BY position)"
}

expect() {
  local name=$1 code=$2 pattern=$3
  shift 4
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" -eq "$code" ] && grep -Eq -- "$pattern" <<<"$out"; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    printf 'FAIL %s: exit %s (expected %s), output:\n%s\n' "$name" "$rc" "$code" "$out"
  fi
}

# wait_runs DB N: until the campaign writing DB has committed N runs (30 s at most)
wait_runs() {
  local n
  for _ in $(seq 1 3000); do
    n=$(sqlite3 "$1" "SELECT count(*) FROM run" 2>/dev/null || echo 0)
    [ "${n:-0}" -ge "$2" ] && return 0
    sleep 0.01
  done
}
