-- A sweep of the main-orifice diameter of the paper's gear over the sink speeds of Tables
-- 3-4. It picks the orifice with the best mean strut efficiency among those that keep the
-- stroke within the operating stroke at the highest sink speed.
local dt = require "droptest"

dt.campaign "orifice sweep"

local gear = dt.gear "gears/paper_mlg.lua"
local speeds = {4, 5, 6, 7}
local diameters = dt.range(dt.param("from_mm", 9.0), dt.param("to_mm", 14.0),
                           dt.param("step_mm", 0.5))

for _, d_mm in ipairs(diameters) do
  local d = d_mm / 1000
  local variant = gear:with { strut = { oil = { main = { orifice = math.pi * d * d / 4 } } } }
  for _, v in ipairs(speeds) do
    dt.run { gear = variant, condition = dt.condition { sink_speed = v, lift_ratio = 1.0 },
             label = string.format("d = %.1f mm", d_mm) }
  end
end

function on_finish()
  local top = speeds[#speeds]
  local by_label = {}
  for _, r in ipairs(dt.results()) do
    local e = by_label[r.label] or {label = r.label, efficiency = 0, n = 0}
    if r.status == "ok" then
      e.efficiency = e.efficiency + r.metrics.strut_efficiency
      e.n = e.n + 1
      if r.sink_speed == top then e.top_stroke = r.metrics.max_stroke end
    end
    by_label[r.label] = e
  end
  local rows = {}
  for _, e in pairs(by_label) do rows[#rows + 1] = e end
  local function mm(label) return tonumber(label:match("[%d.]+")) end
  table.sort(rows, function(a, b) return mm(a.label) < mm(b.label) end)
  local best
  print(string.format("%-12s %16s %26s", "orifice", "mean efficiency",
                      "stroke at " .. top .. " m/s / mm"))
  for _, e in ipairs(rows) do
    local mean = e.efficiency / e.n
    local fits = e.top_stroke and e.top_stroke <= gear.operating_stroke
    print(string.format("%-12s %16.4f %26.1f%s", e.label, mean, (e.top_stroke or 0) * 1000,
                        fits and "" or "  (past the operating stroke)"))
    if fits and (not best or mean > best.mean) then best = {label = e.label, mean = mean} end
  end
  if best then
    print(string.format("best orifice: %s, mean strut efficiency %.4f, within the %.0f mm "
                        .. "operating stroke at %g m/s", best.label, best.mean,
                        gear.operating_stroke * 1000, top))
  else
    print("no orifice of the sweep keeps the stroke within the operating stroke at " .. top .. " m/s")
  end
end
