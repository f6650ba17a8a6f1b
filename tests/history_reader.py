# The Python reader docs/database.md gives for a stored time history, run as a user would: the
# block between its <!-- history-reader --> markers, against the CSV `simulate` wrote of the same
# run. Every sample within 2^-24 of its channel's peak (the q24 bound), plus the CSV's own
# rounding to 10 significant digits. usage: history_reader.py DATABASE.md STORE RUN_ID CSV
import csv, re, sys

doc = open(sys.argv[1]).read()
code = re.search(r"<!-- history-reader -->\s*```python\n(.*?)```", doc, re.S).group(1)
scope = {}
exec(code, scope)
got = scope["history"](sys.argv[2], int(sys.argv[3]))
rows = list(csv.reader(open(sys.argv[4])))
header = [h.split(" [")[0] for h in rows[0]]
columns = list(zip(*[[float(v) for v in r] for r in rows[1:]]))
checked = 0
for name, want in zip(header, columns):
    have = got[name]
    assert len(have) == len(want), (name, len(have), len(want))
    peak = max(abs(v) for v in want)
    for a, b in zip(have, want):
        assert abs(a - b) <= peak * 2.0 ** -24 + 1e-9 * abs(b) + 1e-300, (name, a, b, peak)
        checked += 1
print("history reader: %d channels, %d samples checked" % (len(header), checked))
