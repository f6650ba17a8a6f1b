"""pdf_overlap: the words of a figure's PDF that are printed over one another, for
tests/plot.sh. It reads `pdftotext -bbox` (each word's box, in points) and prints one line per
pair of words whose boxes overlap by more than a sliver and per word off the page, then their
count: a figure whose labels a reader can read prints "overlaps 0". The boxes are the font's full height, taller
than the ink, so each is first shrunk by a quarter of its thinner side; the markers of data
points (symbols only) are left out.
usage: python3 pdf_overlap.py FILE.pdf"""
import re
import subprocess
import sys

html = subprocess.run(["pdftotext", "-bbox", sys.argv[1], "-"], check=True,
                      capture_output=True, text=True).stdout
page = re.search(r'<page width="([\d.]+)" height="([\d.]+)"', html)
pw, ph = float(page.group(1)), float(page.group(2))
words = []
off = 0
for m in re.finditer(r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" '
                     r'yMax="([\d.]+)">([^<]*)</word>', html):
    if not re.search(r"\w", m.group(5)):
        continue  # a data point's marker (two runs' peaks may coincide), not a label
    x0, y0, x1, y1 = (float(v) for v in m.groups()[:4])
    d = min(x1 - x0, y1 - y0) / 4
    if x0 + d < 0 or y0 + d < 0 or x1 - d > pw or y1 - d > ph:
        print("off the page: %s" % m.group(5))
        off += 1
    words.append((x0 + d, y0 + d, x1 - d, y1 - d, m.group(5)))
n = 0
for i, a in enumerate(words):
    for b in words[i + 1:]:
        if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
            print("%s | %s" % (a[4], b[4]))
            n += 1
print("overlaps %d" % (n + off))
