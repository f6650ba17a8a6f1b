#!/usr/bin/env bash
# Output files and the text in them (docs/security.md): every output written whole or not at
# all through a temporary made with O_EXCL beside it, never through a link planted at its name
# or at the old predictable temporary's; a device or a FIFO written in place, never replaced; a
# full disk exit 2 naming the file, the earlier file untouched and nothing left behind. Names
# and labels from scripts escaped in each report format (TeX, CSV, Markdown, HTML).
# usage: outputs.sh DROPTEST SOURCE_DIR
set -u
bin=$1
src=$2
gear=$src/campaigns/gears/paper_mlg.lua
tmp=$(mktemp -d)
mnt=
trap '[ -n "$mnt" ] && umount "$mnt"; rm -rf "$tmp"' EXIT
. "$(dirname "$0")/lib.sh"
sim() { "$bin" simulate --gear "$gear" --sink 5 --duration 0.1 --rate 500 "$@"; }
# leftovers DIR: the temporaries a failed or finished write left in DIR, or "none"
leftovers() { ls -A "$1" | grep -E '^\.|\.tmp$' || echo none; }

# devices and FIFOs: written in place, still what they were
expect devnull 0 'time limit|settled' -- sim --csv /dev/null
expect devnull-kept 0 '^c$' -- bash -c "[ -c /dev/null ] && echo c"
expect devnull-no-temp 0 '^none$' -- bash -c "ls -A /dev | grep -E '^null\.|^\.null' || echo none"
if mknod "$tmp/null" c 1 3 2>/dev/null && mknod "$tmp/full" c 1 7 2>/dev/null; then
  expect node-null 0 'time limit|settled' -- sim --csv "$tmp/null"
  expect node-null-kept 0 '^c$' -- bash -c "[ -c '$tmp/null' ] && echo c"
  expect node-full 2 "--csv $tmp/full: write failed: No space left on device" -- sim --csv "$tmp/full"
  expect node-full-kept 0 '^c$' -- bash -c "[ -c '$tmp/full' ] && echo c"
  rm "$tmp/null" "$tmp/full"
else
  echo "note: mknod not permitted here; the device nodes are checked on /dev/null and /dev/full only"
fi
expect devfull 2 '--csv /dev/full: write failed: No space left on device' -- sim --csv /dev/full
expect devfull-kept 0 '^c$' -- bash -c "[ -c /dev/full ] && echo c"
mkfifo "$tmp/fifo"
timeout 20 bash -c "wc -l <'$tmp/fifo'" >"$tmp/fifo.lines" & # a writer that never comes
expect fifo 0 'time limit|settled' -- sim --csv "$tmp/fifo"
wait
expect fifo-read 0 '^52$' -- cat "$tmp/fifo.lines"
expect fifo-kept 0 '^p$' -- bash -c "[ -p '$tmp/fifo' ] && echo p"
rm "$tmp/fifo" "$tmp/fifo.lines"

# links: one planted at the old predictable temporary's name is not followed, one at the
# output's own name is refused, and its target is untouched either way
echo "precious" >"$tmp/victim"
ln -s "$tmp/victim" "$tmp/h.csv.tmp"
expect tmp-link 0 'time limit|settled' -- sim --csv "$tmp/h.csv"
expect tmp-link-victim 0 '^precious$' -- cat "$tmp/victim"
expect tmp-link-kept 0 '^l$' -- bash -c "[ -L '$tmp/h.csv.tmp' ] && echo l"
expect tmp-link-written 0 '^time \[s\],' -- head -1 "$tmp/h.csv"
rm "$tmp/h.csv.tmp"
ln -s "$tmp/victim" "$tmp/link.csv"
expect out-link 2 "--csv $tmp/link.csv: cannot write: it is a symbolic link" -- sim --csv "$tmp/link.csv"
expect out-link-victim 0 '^precious$' -- cat "$tmp/victim"
# a link the system owns (/dev/stdout, /proc/self/fd/1) is followed and written in place; one
# planted in a folder under /dev that anyone may write (/dev/shm) is not
expect dev-stdout 0 '^time \[s\],' -- bash -c "'$bin' simulate --gear '$gear' --sink 5 --duration 0.1 --rate 500 --csv /dev/stdout | sed -n '/^time/p'"
expect proc-fd 0 '^time \[s\],' -- bash -c "'$bin' simulate --gear '$gear' --sink 5 --duration 0.1 --rate 500 --csv /proc/self/fd/1 | sed -n '/^time/p'"
expect dev-stdout-file 0 '^1 52 1$' -- bash -c "'$bin' simulate --gear '$gear' --sink 5 --duration 0.1 --rate 500 --csv /dev/stdout >'$tmp/both.txt' && echo \$(grep -c 'sink speed 5.000' '$tmp/both.txt') \$(grep -c '^[0-9t]' '$tmp/both.txt') \$(grep -c 'steps' '$tmp/both.txt')"
if [ -d /dev/shm ] && [ -k /dev/shm ] && ln -s "$tmp/victim" /dev/shm/droptest-test-$$.csv 2>/dev/null; then
  expect shm-link 2 'it is a symbolic link' -- sim --csv /dev/shm/droptest-test-$$.csv
  rm -f /dev/shm/droptest-test-$$.csv
  expect shm-link-victim 0 '^precious$' -- cat "$tmp/victim"
fi
# a name as long as the folder takes: the temporary's is cut short to fit
long=$(printf 'a%.0s' $(seq 248)).csv
expect long-name 0 'time limit|settled' -- sim --csv "$tmp/$long"
expect long-name-written 0 '^time \[s\],' -- head -1 "$tmp/$long"
rm -f "$tmp/$long"
# a new file has the mode the umask gives (mkstemp's own is 0600); a replaced one keeps its own
expect new-mode 0 '^640$' -- bash -c "umask 027; '$bin' simulate --gear '$gear' --sink 5 --duration 0.1 --csv '$tmp/m.csv' >/dev/null && stat -c %a '$tmp/m.csv'"
chmod 604 "$tmp/m.csv"
expect kept-mode 0 '^604$' -- bash -c "'$bin' simulate --gear '$gear' --sink 5 --duration 0.1 --csv '$tmp/m.csv' >/dev/null && stat -c %a '$tmp/m.csv'"
expect no-temporaries 0 '^none$' -- leftovers "$tmp"

# a full disk: exit 2 naming the file, the earlier report untouched, no temporary left
sim --db "$tmp/r.db" >/dev/null
ln -s "$tmp/victim" "$tmp/link.md"
expect report-link 2 "--out $tmp/link.md: cannot write: it is a symbolic link" -- "$bin" report --db "$tmp/r.db" --out "$tmp/link.md"
expect report-link-victim 0 '^precious$' -- cat "$tmp/victim"
mkdir "$tmp/small"
if mount -t tmpfs -o size=64k tmpfs "$tmp/small" 2>/dev/null; then
  mnt=$tmp/small
  echo "earlier report" >"$mnt/r.html"
  dd if=/dev/zero of="$mnt/fill" bs=1k count=1024 2>/dev/null
  expect full-report 2 "$mnt/r.html: write failed: No space left on device" -- "$bin" report --db "$tmp/r.db" --format html --out "$mnt/r.html"
  expect full-report-kept 0 '^earlier report$' -- cat "$mnt/r.html"
  expect full-report-nothing-left 0 '^none$' -- leftovers "$mnt"
  expect full-plot 2 "$mnt/p.svg: write failed: no space left on the device" -- "$bin" plot --db "$tmp/r.db" --kind load-stroke --out "$mnt/p.svg"
  expect full-plot-nothing-left 0 '^none$' -- leftovers "$mnt"
  # room for part of a figure: cairo's failed writes are not told to PLplot, so the file is
  # checked for its format's end (PNG 37 KB, SVG 116 KB here, in 24 KB)
  rm "$mnt/fill"
  head -c 40000 /dev/zero >"$mnt/fill"
  for e in png svg; do
    expect cut-plot-$e 2 "$mnt/p.$e: write failed: the figure is incomplete \(no space left on the device\?\)" -- "$bin" plot --db "$tmp/r.db" --kind load-stroke --out "$mnt/p.$e"
    expect cut-plot-$e-nothing-left 0 '^none$' -- leftovers "$mnt"
  done
  expect cut-figure 2 "$mnt/droptest-plot-.*: write failed: the figure is incomplete" -- env TMPDIR="$mnt" "$bin" report --db "$tmp/r.db" --format html --out "$tmp/cut.html"
  expect cut-figure-no-report 0 '^none$' -- bash -c "ls '$tmp/cut.html' 2>/dev/null || echo none"
  expect cut-figure-nothing-left 0 '^none$' -- leftovers "$mnt"
  umount "$mnt"
  mnt=
else
  echo "note: mount not permitted here; the full disk is checked on /dev/full only"
fi
expect stdout-full 2 'stdout: write failed: No space left on device' -- bash -c "'$bin' report --db '$tmp/r.db' >/dev/full"
expect report-stdout 0 '^### Campaign simulate' -- bash -c "'$bin' report --db '$tmp/r.db' --out /dev/stdout | head -1"
# a store that is not a regular file is refused before SQLite opens it (a FIFO hung for ever)
mkfifo "$tmp/fifo.db"
expect fifo-store 2 'fifo.db: not a regular file: a results store is a SQLite file' -- timeout 20 "$bin" sql --db "$tmp/fifo.db" "SELECT 1"
rm "$tmp/fifo.db"

# the files a run reads or keeps are never outputs: the store (by any name, a hard link, its
# -wal not made yet), the gear file, a campaign's script and store, a replayed record
mkdir "$tmp/keep"
cp "$tmp/r.db" "$tmp/keep/o.db"
cp "$gear" "$tmp/keep/g.lua"
keep() { (cd "$tmp/keep" && "$bin" "$@"); }
store_ok() { "$bin" sql --db "$1" "SELECT count(*) > 0 FROM run"; }
expect keep-report 2 '--out o.db: is the results store this run reads; droptest will not write over it' -- keep report --db o.db --out o.db
expect keep-report-store 0 '^1$' -- store_ok "$tmp/keep/o.db"
ln "$tmp/keep/o.db" "$tmp/keep/hard.md"
expect keep-hard-link 2 '--out hard.md: is the results store this run reads' -- keep report --db o.db --out hard.md
expect keep-csv 2 '--csv ./o.db: is the results store this run reads' -- keep simulate --gear g.lua --sink 5 --duration 0.1 --db o.db --csv ./o.db
expect keep-wal 2 '--csv o.db-wal: is the results store.s write-ahead log this run reads' -- keep simulate --gear g.lua --sink 5 --duration 0.1 --db o.db --csv o.db-wal
expect keep-store 0 '^1$' -- store_ok "$tmp/keep/o.db"
# a store named file:NAME is the file of that name (SQLite would read a URI and open NAME,
# past every check), and a store reached through a link keeps its -wal beside the target
# guarded too (before: a report over the live log lost its commits)
cp "$tmp/keep/o.db" "$tmp/keep/u.db"
expect keep-file-uri 2 '\./file:u\.db: cannot open' -- keep report --db file:u.db --out u.db
expect keep-file-uri-store 0 '^1$' -- store_ok "$tmp/keep/u.db"
mkdir -p "$tmp/keep/real"
cp "$tmp/keep/o.db" "$tmp/keep/real/s.db"
ln -s real/s.db "$tmp/keep/lnk.db"
expect keep-link-wal 2 '--out real/s.db-wal: is the results store.s write-ahead log this run reads' -- keep report --db lnk.db --out real/s.db-wal
expect keep-link-target 2 '--out real/s.db: is the results store this run reads' -- keep report --db lnk.db --out real/s.db
cp "$tmp/keep/o.db" "$tmp/keep/p.svg"
expect keep-plot 2 'p.svg: is the results store this run reads' -- keep plot --db p.svg --kind load-stroke --out p.svg
expect keep-plot-store 0 '^1$' -- store_ok "$tmp/keep/p.svg"
expect keep-gear 2 '--csv g.lua: is the gear file this run reads' -- keep simulate --gear g.lua --sink 5 --duration 0.1 --csv g.lua
expect keep-gear-kept 0 'maximum shock-absorber stroke' -- keep simulate --gear g.lua --sink 5 --duration 0.1
cat >"$tmp/keep/c.lua" <<'EOF'
local dt = require "droptest"
local gear = dt.gear "g.lua"
dt.runs { gear = gear, conditions = { dt.condition { sink_speed = 5 } }, models = { "theoretical" } }
dt.report { format = "md", out = dt.param("out", "droptest.db") }
EOF
expect keep-campaign-store 2 'droptest.db: is the results store this run reads' -- keep run c.lua
expect keep-campaign-store-kept 0 '^1$' -- store_ok "$tmp/keep/droptest.db"
expect keep-campaign-wal 2 'droptest.db-wal: is the results store.s write-ahead log' -- keep run c.lua --param out=droptest.db-wal
expect keep-campaign-script 2 'c.lua: is the campaign script this run reads' -- keep run c.lua --param out=c.lua
expect keep-campaign-gear 2 'g.lua: is the gear file this run reads' -- keep run c.lua --param out=g.lua
expect keep-campaign-kept 0 '^local dt = require' -- head -1 "$tmp/keep/c.lua"
expect keep-no-temporaries 0 '^none$' -- leftovers "$tmp/keep"

# text from scripts in reports: a campaign named \input{/etc/passwd}, a gear named
# =HYPERLINK("x"), labels with ^ ~ | and a leading =
mkdir "$tmp/esc"
sed 's/name = "paper main gear"/name = "=HYPERLINK(\\"x\\")"/' "$gear" >"$tmp/esc/g.lua"
cat >"$tmp/esc/esc.lua" <<'EOF'
local dt = require "droptest"
dt.campaign [[\input{/etc/passwd}]]
local gear = dt.gear "g.lua"
local c = dt.condition { sink_speed = 5, lift_ratio = 1 }
dt.runs { gear = gear, conditions = {c}, models = {"theoretical"} }
dt.measured { gear = gear, condition = c, source = "m1", kind = "measured",
              label = "a^b~c|d \\ 50% #1 $x$ {y} _z & <w>", figures = { max_stroke = "420 mm" } }
dt.measured { gear = gear, condition = c, source = "m2", kind = "reference",
              label = '=HYPERLINK("x")', figures = { max_stroke = "430 mm" } }
dt.measured { gear = gear, condition = c, source = "m3", kind = "reference",
              label = "[2pt] bracket", figures = { max_stroke = "431 mm" } }
dt.measured { gear = gear, condition = c, source = "m4", kind = "reference",
              label = "*star", figures = { max_stroke = "432 mm" } }
dt.measured { gear = gear, condition = c, source = "m5", kind = "reference",
              label = "<script>alert(1)</script> [l](javascript:x) ![i](http://e.invalid/i.png) `<b>`",
              figures = { max_stroke = "433 mm" } }
for _, f in ipairs { "tex", "csv", "md", "html" } do dt.report { format = f, out = "r." .. f } end
EOF
expect esc-run 0 'report written to' -- "$bin" run "$tmp/esc/esc.lua" --db "$tmp/esc.db"
tex=$tmp/esc/r.tex
expect tex-campaign 0 'Campaign \\textbackslash\{\}input\\\{/etc/passwd\\\}' -- cat "$tex"
expect tex-label 0 'a\\textasciicircum\{\}b\\textasciitilde\{\}c\$\|\$d \\textbackslash\{\} 50\\% \\#1 \\\$x\\\$ \\\{y\\\} \\_\\allowbreak\{\}z \\& \\textless\{\}w\\textgreater\{\}' -- cat "$tex"
expect tex-no-command 0 '^none$' -- bash -c "grep -E '\\\\input|[^\\\\]\\^|[^{]~' '$tex' || echo none"
# a row after \\ that begins with [ or * would be the \\'s optional argument: {} comes first
expect tex-bracket 0 '^\{\}\[2pt\] bracket & ' -- cat "$tex"
expect tex-star 0 '^\{\}\*star & ' -- cat "$tex"
expect tex-no-row-argument 0 '^none$' -- bash -c "grep -E '^[[*]' '$tex' || echo none"
expect csv-formula 0 "^\"\\\\input\{/etc/passwd\}\",5,1,\"'=HYPERLINK\(\"\"x\"\"\)\"," -- cat "$tmp/esc/r.csv"
expect csv-no-formula-cell 0 '^none$' -- bash -c "grep -E '(^|,)\"[=+@-]' '$tmp/esc/r.csv' || echo none"
expect csv-number 0 '^"\\input\{/etc/passwd\}",5,1,"\|Theoretical simulation - ' -- cat "$tmp/esc/r.csv"
# every row of a Markdown table has the header's seven cell borders, eight fields (escaped |
# do not count)
expect md-cells 0 '^8$' -- bash -c "grep '^| ' '$tmp/esc/r.md' | sed 's/\\\\\\\\//g; s/\\\\|//g' | awk -F'|' '{ print NF }' | sort -u"
expect md-label 0 '\| a\^b~c\\\|d \\\\ 50% #1 \$x\$ \{y\} _z & &lt;w> \|' -- cat "$tmp/esc/r.md"
# no tag, link, image or code span in any renderer: a < that would open a tag is &lt; (Python-
# Markdown, MkDocs' renderer, has no \< escape and passed \<script> on as a tag), a [ and a `
# are escaped
# unescaped FILE: the lines of FILE with a < before a letter, /, ! or ?, or a [ or ` not after a
# backslash, or "none"
unescaped() { grep -E '<[A-Za-z/!?]|(^|[^\\])[[`]' "$1" || echo none; }
expect md-unescaped 0 '^none$' -- unescaped "$tmp/esc/r.md"
expect md-script 0 '&lt;script>alert\(1\)&lt;/script> \\\[l\]\(javascript:x\) !\\\[i\]' -- cat "$tmp/esc/r.md"
for py in python3 /usr/bin/python3; do # rendered by Python-Markdown where it is installed
  if "$py" -c 'import markdown' 2>/dev/null; then
    expect md-rendered 0 '^none$' -- bash -c "'$py' -m markdown -x tables '$tmp/esc/r.md' | grep -E '<(script|a|img|b|code)[ >]' || echo none"
    break
  fi
done
expect html-gear 0 '<b>=HYPERLINK\(&quot;x&quot;\)</b>' -- cat "$tmp/esc/r.html"
expect html-label 0 'a\^b~c\|d \\ 50% #1 \$x\$ \{y\} _z &amp; &lt;w&gt;' -- cat "$tmp/esc/r.html"

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
