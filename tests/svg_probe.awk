# svg_probe: what an SVG that droptest's plot drew (PLplot's cairo driver) holds, for
# tests/plot.sh. Text is drawn as glyphs, lines as paths (a dashed line as one path a dash);
# the legend comes after its white background, drawn after the panels. It prints one
# "name value" a line:
#   curves  colours of the data lines (neither black, white nor the grid's grey)
#   points  the fewest vertices the lines of one of those colours have together in the panels
#   legend  the legend's samples: colours drawn after the legend's background
#   glyphs  characters drawn: the title, the axis labels and ticks, the legend's text
#   closed  1 when the file ends with </svg> (not cut short)
#   dashed  colours drawn dashed in the panels (most of their paths single dashes)
#   widths  the different line widths of the data lines
#   limits  the black dashed limit lines (1.2 wide) in the panels, each counted once
#   bands   a calibrated source's shaded bands in the panels (quarter-opaque fills) and each
#           one's vertices ("bands 1 8": one polygon over four points), then the bars
#           (0.6-opaque lines) that stand for a band at a point whose neighbours have none
#   usage: awk -f svg_probe.awk FILE.svg
/<path style="fill-rule:nonzero;fill:rgb\(100%,100%,100%\)/ { if (data) legend_on = 1 }
/<path style="fill-rule:nonzero;fill:rgb\([^)]*\);fill-opacity:0.25;/ {
  if (!legend_on) {
    b = $0
    sub(/.* d="/, "", b)
    sub(/".*/, "", b)
    bandv = bandv " " gsub(/[ML] /, "&", b)
    nbands++
  }
  next
}
/<path style="fill:none;.*stroke-opacity:0.6;/ { if (!legend_on) bars++; next }
/<path style="fill:none;/ {
  c = $0
  sub(/.*stroke:rgb\(/, "", c)
  sub(/\).*/, "", c)
  w = $0
  sub(/.*stroke-width:/, "", w)
  sub(/;.*/, "", w)
  d = $0
  sub(/.* d="/, "", d)
  sub(/".*/, "", d)
  n = split(d, v, " ")
  if (c == "0%,0%,0%") {
    if (w == "1.2" && !legend_on && n == 6 && v[1] == "M" && v[4] == "L") {
      if (v[2] == v[5]) lim["x" v[2]] = 1
      else if (v[3] == v[6]) lim["y" v[3]] = 1
    }
    next
  }
  if (c == "100%,100%,100%" || c == "82.352941%,82.352941%,82.352941%") next
  if (legend_on) {
    sample[c] = 1
    next
  }
  data = 1
  k = gsub(/[ML] /, "&", d)
  pts[c] += k
  paths[c]++
  if (k == 2) dashes[c]++
  width[w] = 1
}
{ glyphs += gsub(/<use /, "") }
/<\/svg>/ { closed = 1 }
END {
  curves = 0
  points = 0
  dashed = 0
  for (c in pts) {
    curves++
    if (points == 0 || pts[c] < points) points = pts[c]
    if (paths[c] >= 20 && dashes[c] * 10 >= paths[c] * 9) dashed++
  }
  legend = 0
  for (c in sample) legend++
  widths = 0
  for (w in width) widths++
  limits = 0
  for (l in lim) limits++
  printf "curves %d\npoints %d\nlegend %d\nglyphs %d\nclosed %d\n", curves, points, legend, glyphs, closed
  printf "bands %d%s bars %d\n", nbands, bandv, bars
  printf "dashed %d\nwidths %d\nlimits %d\n", dashed, widths, limits
}
