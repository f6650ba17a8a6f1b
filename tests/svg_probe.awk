# svg_probe: what an SVG that droptest's plot drew (PLplot's cairo driver) holds, for
# tests/plot.sh. Text is drawn as glyphs, lines as paths; it prints one "name value" a line:
#   curves  colours of the data lines (neither black, white nor the grid's grey)
#   points  the fewest vertices the lines of one of those colours have together
#   legend  the legend's samples: colours with a two-point horizontal line as long as the last
#   glyphs  characters drawn: the title, the axis labels and ticks, the legend's text
#   closed  1 when the file ends with </svg> (not cut short)
#   usage: awk -f svg_probe.awk FILE.svg
/<path style="fill:none;/ {
  c = $0
  sub(/.*stroke:rgb\(/, "", c)
  sub(/\).*/, "", c)
  if (c == "0%,0%,0%" || c == "100%,100%,100%" || c == "82.352941%,82.352941%,82.352941%") next
  d = $0
  sub(/.* d="/, "", d)
  sub(/".*/, "", d)
  pts[c] += gsub(/[ML] /, "&", d)
  n = split(d, w, " ")
  if (n == 6 && w[1] == "M" && w[4] == "L" && w[3] == w[6]) {
    len = sprintf("%.1f", w[5] - w[2]) # the columns differ in the last digits
    flat[c, len] = 1
    last = len
  }
}
{ glyphs += gsub(/<use /, "") }
/<\/svg>/ { closed = 1 }
END {
  # the legend, drawn last, gives every series one sample of the same length
  legend = 0
  for (c in pts)
    if ((c, last) in flat) {
      legend++
      pts[c] -= 2
    }
  curves = 0
  points = 0
  for (c in pts) {
    if (pts[c] == 0) continue
    curves++
    if (points == 0 || pts[c] < points) points = pts[c]
  }
  printf "curves %d\npoints %d\nlegend %d\nglyphs %d\nclosed %d\n", curves, points, legend, glyphs, closed
}
