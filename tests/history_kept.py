# A history kept at a lower rate against the full one of the same drop, read by the reader
# docs/database.md gives: sample i of the kept one is sample k i of the full one (its time
# exactly, every channel within the q24 bound of each: 2^-24 of its channel's peak).
# usage: history_kept.py DATABASE.md STORE FULL_RUN KEPT_RUN K
import re, sys

doc = open(sys.argv[1]).read()
code = re.search(r"<!-- history-reader -->\s*```python\n(.*?)```", doc, re.S).group(1)
scope = {}
exec(code, scope)
full = scope["history"](sys.argv[2], int(sys.argv[3]))
kept = scope["history"](sys.argv[2], int(sys.argv[4]))
k = int(sys.argv[5])
checked = 0
for name, have in kept.items():
    want = full[name][::k]
    assert len(have) == len(want), (name, len(have), len(want))
    peak = max(max(abs(v) for v in want), max(abs(v) for v in full[name]))
    for a, b in zip(have, want):
        assert abs(a - b) <= 2 * peak * 2.0 ** -24 + 1e-300, (name, a, b, peak)
        checked += 1
print("kept history: %d channels, %d samples, every %d-th of the full one" % (len(kept), checked, k))
