#!/usr/bin/env bash
# What the docs state that an implementation of the models needs, checked against their text
# where no run can check it: the oil law's symbols, one a quantity (docs/model.md, Eq. 3).
# usage: docs.sh SOURCE_DIR
set -u
src=$1
. "$(dirname "$0")/lib.sh"

# Each piston area (A_h, A_hs) and orifice area (A_d, A_ds, A_dsc) is the symbol of exactly one
# gear-file field, and docs/model.md's oil law uses each.
for sym in A_h A_hs A_d A_ds A_dsc; do
  expect "gear-file-$sym" 0 '^1$' -- grep -c "^| \`strut\.oil\.[a-z_.]*\` | m2 | [^|]* | $sym |" "$src/docs/gear-file.md"
  expect "model-$sym" 0 "$sym" -- grep -E "^ +.*= rho.*[ (]$sym[(^]" "$src/docs/model.md"
done

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
