-- droptest: the campaign library, the Lua half (docs/lua-api.md).
--
-- A campaign script declares its plan with these functions: gears, conditions, runs of a
-- model, measured and reference data, criteria, comparisons, reports and user metrics.
-- `droptest run` then carries the plan out (or prints it with --dry-run), storing everything,
-- and calls the script's optional hooks on_run(result), on_failure(result) and
-- on_finish(summary). SI units throughout; strings with a unit ("489.36 mm") are converted
-- where figures are typed in or imported.
local core = require "droptest.core"
local bench = require "droptest.bench"
local procedure = require "droptest.procedure"

local M = {}
local plan = core.plan()   -- the plan the host carries out, built by the calls below
local g = core.g           -- standard gravity, m/s2

M.g = g
M.version = core.version

local function fail(level, fmt, ...)
  error(string.format(fmt, ...), level + 1)
end

-- Calls a core function; its error becomes the script's, at the line that called the API.
local function call(f, ...)
  local ok, a, b = pcall(f, ...)
  if not ok then error(a, 3) end
  return a, b
end

-- "unknown <noun> 'word' (known: a, b, ...); did you mean 'x'?": what a misspelt name is told,
-- the known names from a set (name = true) or a list.
local function unknown(noun, word, known)
  local names = {}
  if #known > 0 then
    for i, v in ipairs(known) do names[i] = v end
  else
    for k in pairs(known) do names[#names + 1] = tostring(k) end
  end
  table.sort(names)
  return string.format("unknown %s '%s' (known: %s)%s", noun, tostring(word),
                       table.concat(names, ", "), core.did_you_mean(tostring(word), names))
end

-- A number, or a string "value unit": the SI value and its SI unit, through the host's one
-- parser (core/units.c, the command line's and the gear files' too). kind is the SI unit the
-- value must measure ("m/s"): a unit of another kind is refused (nil: any unit).
function M.si(v, what, kind)
  if type(v) == "number" then return v end
  if type(v) ~= "string" then
    fail(2, "%s: expected a number or a string like '489.36 mm', got a %s", what or "value", type(v))
  end
  local ok, x, unit = pcall(core.units_parse, v, what or "value", kind)
  if not ok then error(x, 2) end
  return x, unit
end

local function deep_copy(t)
  if type(t) ~= "table" then return t end
  local c = {}
  for k, v in pairs(t) do c[k] = deep_copy(v) end
  return c
end

-- Merges over into base: tables into tables, except lists (curves, metering pins), which
-- replace whole, like every other value. changes collects "path=value" of what was replaced.
local function merge(base, over, path, changes)
  for k, v in pairs(over) do
    local p = path == "" and tostring(k) or (path .. "." .. tostring(k))
    if type(v) == "table" and type(base[k]) == "table" and #v == 0 and #base[k] == 0 then
      merge(base[k], v, p, changes)
    else
      base[k] = deep_copy(v)
      if k ~= "name" then
        changes[#changes + 1] = p .. "=" .. (type(v) == "table" and "{...}" or tostring(v))
      end
    end
  end
end

-- gear:with{strut = {air = {pressure = 1.2e6}}}: a variant of the gear, the given fields
-- replaced and every other kept, checked as a gear file is. Its name says what changed,
-- unless the table gives one. rig:with{...} likewise for a rig.
-- x:params(): a copy of the table, in the file's layout.
local function variants(methods, what, source, from_table)
  methods.with = function(self, over)
    if type(over) ~= "table" then fail(2, "%s:with: expected a table of the fields to change", what) end
    local t, changes = deep_copy(source(self)), {}
    merge(t, over, "", changes)
    table.sort(changes)
    if over.name == nil then t.name = self.name .. " [" .. table.concat(changes, ", ") .. "]" end
    local made = call(from_table, t, self.origin)
    return made
  end
  methods.params = function(self)
    return deep_copy(source(self))
  end
end
variants(core.gear_methods, "gear", core.gear_source, core.gear_from_table)
variants(core.rig_methods, "rig", core.rig_source, core.rig_from_table)

-- A gear: load a gear file (relative to the campaign's folder). gear:with{...} derives one.
function M.gear(path)
  if type(path) ~= "string" then fail(2, "droptest.gear: expected a file path, got a %s", type(path)) end
  local gear = call(core.load_gear, path)  -- not a tail call: the error names the script's line
  return gear
end

-- A drop rig for the rig model: load a rig file (relative to the campaign's folder).
-- rig:with{...} derives one.
function M.rig(path)
  if type(path) ~= "string" then fail(2, "droptest.rig: expected a file path, got a %s", type(path)) end
  local rig = call(core.load_rig, path)
  return rig
end

-- A campaign parameter: the --param name=value given on the command line, or the default.
function M.param(name, default)
  return core.param(name, default)
end

-- The campaign's name (default: the script's file name).
function M.campaign(t)
  if type(t) == "string" then t = {name = t} end
  if type(t) ~= "table" or type(t.name) ~= "string" then
    fail(2, "droptest.campaign: expected {name = '...'}")
  end
  plan.name = t.name
end

-- the SI units of a condition's fields (lift_ratio, guide_friction: ratios)
local condition_units = {sink_speed = "m/s", release_height = "m", drop_mass = "kg",
                         horizontal_speed = "m/s", attitude = "rad", lift_ratio = "1",
                         guide_friction = "1"}
local condition_fields = {sink_speed = true, lift_ratio = true, release_height = true,
                          guide_friction = true, drop_mass = true, attitude = true,
                          horizontal_speed = true, tag = true}

-- One metatable for every condition: a plan of 10 000 of them must stay small.
local condition_mt = {__name = "droptest.Condition",
  __tostring = function(x)
    return string.format("V = %.3f m/s, N = %.2f, h = %.3f m%s", x.sink_speed, x.lift_ratio,
                         x.release_height, x.tag and (" [" .. x.tag .. "]") or "")
  end}

-- A drop condition. The release height comes from the sink speed, h = V^2 / (2 g (1 - mu))
-- with mu the guide friction as a fraction of the drop weight, or the sink speed from a given
-- height. Lift ratio N defaults to 1 and may not exceed it (Eq. 10).
function M.condition(t)
  if type(t) ~= "table" then fail(2, "droptest.condition: expected a table") end
  for k in pairs(t) do
    if not condition_fields[k] then fail(2, "droptest.condition: %s", unknown("field", k, condition_fields)) end
  end
  local c = {}
  for k, v in pairs(t) do c[k] = v end
  local mu = c.guide_friction or 0
  if type(mu) ~= "number" or mu < 0 or mu >= 1 then
    fail(2, "guide_friction = %s: expected a fraction of the drop weight, 0 to below 1", tostring(mu))
  end
  c.guide_friction = mu
  c.lift_ratio = c.lift_ratio == nil and 1.0 or c.lift_ratio
  if type(c.lift_ratio) ~= "number" then
    fail(2, "lift_ratio = %s: expected 0 to 1 (Eq. 10: N <= 1)", tostring(c.lift_ratio))
  end
  if c.sink_speed ~= nil then c.sink_speed = M.si(c.sink_speed, "sink_speed", "m/s") end
  if c.release_height ~= nil then c.release_height = M.si(c.release_height, "release_height", "m") end
  if c.sink_speed == nil and c.release_height == nil then
    fail(2, "droptest.condition: give sink_speed (m/s) or release_height (m)")
  end
  if c.drop_mass ~= nil then c.drop_mass = M.si(c.drop_mass, "drop_mass", "kg") end
  for _, k in ipairs {"attitude", "horizontal_speed"} do
    if type(c[k]) == "string" then c[k] = M.si(c[k], k, condition_units[k]) end  -- "3 deg"
    if c[k] ~= nil and type(c[k]) ~= "number" then fail(2, "%s = %s: expected a number", k, tostring(c[k])) end
  end
  -- the ranges: core's one check (drop_condition_check), on what was given, then on what follows
  local why = core.check_condition(c)
  if why then fail(2, "%s", why) end
  local from = c.release_height == nil and "sink_speed" or "release_height"
  if c.release_height == nil then
    c.release_height = c.sink_speed ^ 2 / (2 * g * (1 - mu))
  elseif c.sink_speed == nil then
    c.sink_speed = math.sqrt(2 * g * c.release_height * (1 - mu))
  end
  why = core.check_condition(c)
  if why then fail(2, "%s, from the %s and guide_friction given", why, from) end
  c.attitude = c.attitude or 0
  c.horizontal_speed = c.horizontal_speed or 0
  return setmetatable(c, condition_mt)
end

-- Numbers from a to b by step, ends included (to a part in 1e9 of the step).
function M.range(a, b, step)
  step = step or 1
  if step <= 0 then fail(2, "droptest.range: step must be above 0") end
  local t, n = {}, math.floor((b - a) / step + 1e-9)
  for i = 0, n do t[#t + 1] = a + i * step end
  return t
end

-- Conditions: the product of the listed values ({sink_speed = {4, 5}, lift_ratio = {0.8, 1}})
-- or, given a list of tables, one condition each.
function M.sweep(t)
  if type(t) ~= "table" then fail(2, "droptest.sweep: expected a table") end
  if #t > 0 then
    local out = {}
    for i, c in ipairs(t) do out[i] = M.condition(c) end
    return out
  end
  local keys = {}
  for k in pairs(t) do keys[#keys + 1] = k end
  table.sort(keys)
  local out = {{}}
  for _, k in ipairs(keys) do
    local values = type(t[k]) == "table" and t[k] or {t[k]}
    local grown = {}
    for _, partial in ipairs(out) do
      for _, v in ipairs(values) do
        local c = {}
        for kk, vv in pairs(partial) do c[kk] = vv end
        c[k] = v
        grown[#grown + 1] = c
      end
    end
    out = grown
  end
  for i, c in ipairs(out) do out[i] = M.condition(c) end
  return out
end

local function check_condition(c, what)
  if getmetatable(c) == nil or getmetatable(c).__name ~= "droptest.Condition" then
    fail(3, "%s: expected a droptest.condition (or one from droptest.sweep)", what)
  end
end

local run_fields = {gear = true, rig = true, condition = true, model = true, label = true,
                    rtol = true, duration = true, rate = true, lift = true, history = true}

-- What a run keeps of its time history: "full" (the default), "none" (metrics, verdicts and
-- condition only) or a rate in Hz, positive; the host refuses one above the run's own rate.
local function check_history(h, what)
  if h == nil or h == "full" or h == "none" then return end
  if type(h) ~= "number" or not (h > 0) or h == math.huge then
    fail(3, "%s: history = %s: expected \"full\", \"none\" or a rate in Hz above 0",
         what, type(h) == "string" and string.format("%q", h) or tostring(h))
  end
end

-- A model that takes a rig needs one, and only such a model takes one; only a model that
-- takes an attitude drops at one (the core's registry says which). The error names the line
-- `level` calls up (default 3: the caller of the API function that asks).
local function check_rig(model, rig, condition, what, level)
  level = level or 3
  local _, takes_rig, takes_attitude = core.is_model(model)
  if takes_rig and not core.is_rig(rig) then
    fail(level, "%s: model '%s' needs rig = droptest.rig(file)", what, model)
  end
  if not takes_attitude and condition and condition.attitude ~= 0 then
    fail(level, "%s: attitude = %g rad: the %s model drops vertically (the rig model takes an attitude)",
         what, condition.attitude, model)
  end
end

-- Plans one drop by a model: {gear = g, condition = c, model = "theoretical", label = ...,
-- rtol = 1e-6, duration = 1, rate = 1000, lift = function(t) return N end,
-- history = "full" | "none" | Hz}.
-- Runs are planned before the campaign is carried out: once the host has begun (plan.closed),
-- a run planned by a hook would never be made, so it is refused.
local function check_open(what)
  if rawget(plan, "closed") then
    fail(3, "%s: the plan is closed: runs are planned by the script before the campaign is "
         .. "carried out, not by its hooks", what)
  end
end

function M.run(t)
  check_open("droptest.run")
  if type(t) ~= "table" then fail(2, "droptest.run: expected a table") end
  for k in pairs(t) do
    if not run_fields[k] then fail(2, "droptest.run: %s", unknown("field", k, run_fields)) end
  end
  if not core.is_gear(t.gear) then fail(2, "droptest.run: gear must be a droptest.gear") end
  check_condition(t.condition, "droptest.run")
  local model = t.model or "theoretical"
  if not core.is_model(model) then
    fail(2, "droptest.run: model '%s': expected %s", tostring(model), core.model_list())
  end
  if t.rig ~= nil and not select(2, core.is_model(model)) then
    fail(2, "droptest.run: a rig is for the rig model, not model = '%s'", model)
  end
  check_rig(model, t.rig, t.condition, "droptest.run")
  if t.lift ~= nil and type(t.lift) ~= "function" then
    fail(2, "droptest.run: lift must be a function of the time since touchdown")
  end
  if t.lift ~= nil and not select(4, core.is_model(model)) then
    fail(2, "droptest.run: lift is for the theoretical model: the %s model's lift is its own", model)
  end
  check_history(t.history, "droptest.run")
  local r = {gear = t.gear, rig = t.rig, condition = t.condition, model = model, label = t.label,
             rtol = t.rtol, duration = t.duration, rate = t.rate, lift = t.lift, history = t.history}
  plan.runs[#plan.runs + 1] = r
  return r
end

local function axes_of(sweep)
  local keys, count = {}, 1
  for k, v in pairs(sweep) do
    if not condition_fields[k] then fail(3, "droptest.runs: sweep: %s", unknown("field", k, condition_fields)) end
    keys[#keys + 1] = k
    count = count * (type(v) == "table" and #v or 1)
  end
  table.sort(keys)
  return keys, count
end

-- Plans the product of gears x conditions x models: {gears = {...}, conditions = {...},
-- models = {...}, label = function(gear, condition, model) ... end or a string}. With
-- sweep = {sink_speed = {...}, lift_ratio = ...} in place of conditions, the product is kept
-- as it is and each run made when its turn comes, so that a plan of many thousands of runs
-- costs the memory of its lists, not of its runs.
-- What a droptest.runs table may hold: a lift law is one run's (droptest.run), not a sweep's.
local runs_fields = {gear = true, gears = true, rig = true, model = true, models = true,
                     conditions = true, sweep = true, label = true, rtol = true, duration = true,
                     rate = true, history = true}

function M.runs(t)
  check_open("droptest.runs")
  if type(t) ~= "table" then fail(2, "droptest.runs: expected a table") end
  for k in pairs(t) do
    if not runs_fields[k] then
      fail(2, "droptest.runs: %s", k == "lift"
           and "unknown field 'lift' (a lift law is one run's: droptest.run{lift = ...})"
           or unknown("field", k, runs_fields))
    end
  end
  local gears, models = t.gears or {t.gear}, t.models or {t.model or "theoretical"}
  for _, gear in ipairs(gears) do
    if not core.is_gear(gear) then fail(2, "droptest.runs: gears must be droptest.gear") end
  end
  for _, model in ipairs(models) do
    if not core.is_model(model) then
      fail(2, "droptest.runs: model '%s': expected %s", tostring(model), core.model_list())
    end
    check_rig(model, t.rig, nil, "droptest.runs")
  end
  check_history(t.history, "droptest.runs")
  if t.sweep then
    local keys, count = axes_of(t.sweep)
    local first = {}
    for _, k in ipairs(keys) do
      local v = t.sweep[k]
      first[k] = type(v) == "table" and v[1] or v
    end
    local ok, e = pcall(M.condition, first)  -- checked now: a bad sweep fails at its line
    if not ok then error((tostring(e):gsub("^droptest:%d+: ", "")), 2) end
    for _, model in ipairs(models) do check_rig(model, t.rig, M.condition(first), "droptest.runs") end
    local lazy = {lazy = true, gears = gears, rig = t.rig, models = models, sweep = t.sweep, keys = keys,
                  count = count * #gears * #models, label = t.label, rtol = t.rtol,
                  duration = t.duration, rate = t.rate, history = t.history}
    plan.runs[#plan.runs + 1] = lazy
    return lazy
  end
  local planned = {}
  for _, gear in ipairs(gears) do
    for _, c in ipairs(t.conditions or {}) do
      for _, model in ipairs(models) do
        local label = type(t.label) == "function" and t.label(gear, c, model) or t.label
        planned[#planned + 1] = M.run{gear = gear, condition = c, model = model, label = label,
                                     rig = select(2, core.is_model(model)) and t.rig or nil,
                                     rtol = t.rtol, duration = t.duration, rate = t.rate,
                                     history = t.history}
      end
    end
  end
  return planned
end

-- The j-th run (0-based) of a lazy product, made when the host needs it. The sweep's axes
-- in the order of their sorted names, the last varying fastest; then the models; then the
-- gears, slowest.
function plan.expand(lazy, j)
  local c = {}
  for i = #lazy.keys, 1, -1 do
    local k = lazy.keys[i]
    local v = lazy.sweep[k]
    if type(v) == "table" then
      c[k] = v[j % #v + 1]
      j = j // #v
    else
      c[k] = v
    end
  end
  local model = lazy.models[j % #lazy.models + 1]
  j = j // #lazy.models
  local gear = lazy.gears[j + 1]
  local cond = M.condition(c)
  local label = type(lazy.label) == "function" and lazy.label(gear, cond, model) or lazy.label
  return {gear = gear, rig = select(2, core.is_model(model)) and lazy.rig or nil, condition = cond,
          model = model, label = label, rtol = lazy.rtol, duration = lazy.duration,
          rate = lazy.rate, history = lazy.history}
end

-- Measured (or reference) figures typed in: {gear = g, condition = c, source = "measured",
-- kind = "measured" | "reference" | "bench", label = "Drop test", figures = {max_stroke =
-- "423.60 mm", ...}}. Values are SI numbers or strings with a unit.
function M.measured(t)
  if type(t) ~= "table" then fail(2, "droptest.measured: expected a table") end
  if not core.is_gear(t.gear) then fail(2, "droptest.measured: gear must be a droptest.gear") end
  check_condition(t.condition, "droptest.measured")
  local source = t.source or "measured"
  local kind = t.kind or (source == "measured" and "measured" or "reference")
  if kind ~= "measured" and kind ~= "reference" and kind ~= "bench" then
    fail(2, "droptest.measured: kind '%s': expected measured, reference or bench", tostring(kind))
  end
  local figures = {}
  for name, v in pairs(t.figures or {}) do
    if not core.is_metric(name) then fail(2, "droptest.measured: %s", unknown("metric", name, core.metric_names())) end
    figures[name] = M.si(v, name, core.metric_unit(name))
  end
  local m = {gear = t.gear, condition = t.condition, source = source, kind = kind,
             label = t.label or (kind == "measured" and "Drop test" or source),
             figures = figures}
  plan.measured[#plan.measured + 1] = m
  return m
end

-- Splits one CSV line (RFC 4180 quoting).
local function csv_fields(line)
  local out, i, n = {}, 1, #line
  while i <= n + 1 do
    if line:sub(i, i) == '"' then
      local j, buf = i + 1, {}
      while j <= n do
        local ch = line:sub(j, j)
        if ch == '"' and line:sub(j + 1, j + 1) == '"' then buf[#buf + 1] = '"'; j = j + 2
        elseif ch == '"' then j = j + 1; break
        else buf[#buf + 1] = ch; j = j + 1 end
      end
      out[#out + 1] = table.concat(buf)
      i = j + 1
    else
      local j = line:find(",", i, true) or n + 1
      out[#out + 1] = line:sub(i, j - 1)
      i = j + 1
    end
  end
  return out
end

-- Measured figures imported from a CSV file (relative to the campaign's folder): a header of
-- columns "name [unit]" (sink_speed [m/s], lift_ratio, release_height [m], tag, and metrics
-- such as max_stroke [mm]), one row per condition. {file = ..., gear = g, source = ...,
-- kind = ..., label = ...}. Returns the measured rows planned.
function M.import(t)
  if type(t) ~= "table" or type(t.file) ~= "string" then
    fail(2, "droptest.import: expected {file = 'data.csv', gear = g, ...}")
  end
  local text, inside = call(core.read_file, t.file)
  -- the file's own text in a message only when it lies in the campaign's folder: a file the
  -- command line gave may be anything the user can read
  local function bad(lineno, quoted, plain)
    fail(3, "%s:%d: %s", t.file, lineno,
         inside and quoted or plain .. " (the text is not quoted: the file lies outside the campaign's folder)")
  end
  local header, rows = nil, {}
  local lineno = 0
  for line in (text .. "\n"):gmatch("([^\n]*)\n") do
    lineno = lineno + 1
    line = line:gsub("\r$", "")
    if line:match("^%s*$") or line:match("^#") then
      -- blank or comment
    elseif not header then
      header = {}
      for i, h in ipairs(csv_fields(line)) do
        local name, unit = h:match("^%s*([%w_]+)%s*%[(.-)%]%s*$")
        name = name or h:match("^%s*([%w_]+)%s*$")
        if not name then
          bad(lineno, string.format("column %d '%s': expected 'name [unit]'", i, h),
              string.format("column %d: expected 'name [unit]'", i))
        end
        local factor, si = 1, nil
        if unit then
          factor, si = core.unit(unit)
          if not factor then
            bad(lineno, string.format("column %s: unknown unit '%s' (known units: %s)%s", name, unit,
                                      core.units_list(), core.did_you_mean(unit, core.unit_names())),
                string.format("column %d: unknown unit", i))
          end
          local expected = condition_units[name] or core.metric_unit(name)
          if expected and core.units_known(expected) and si ~= expected then
            bad(lineno, string.format("column %s [%s]: %s is %s (%s), expected %s (%s)", name, unit,
                                      unit, core.units_kind(si), si, core.units_kind(expected), expected),
                string.format("column %d: a unit of another kind", i))
          end
        end
        header[i] = {name = name, unit = unit, factor = factor}
      end
    else
      local f = csv_fields(line)
      if #f ~= #header then
        fail(2, "%s:%d: %d fields, the header has %d", t.file, lineno, #f, #header)
      end
      local cond, figures = {}, {}
      for i, col in ipairs(header) do
        local v = f[i]
        if col.name == "tag" then
          cond.tag = v ~= "" and v or nil
        elseif v ~= "" and v ~= "-" then
          local x = tonumber(v)
          if not x then
            bad(lineno, string.format("%s = '%s': not a number", col.name, v),
                string.format("column %d: not a number", i))
          end
          if col.unit then x = x * col.factor end
          if condition_fields[col.name] then cond[col.name] = x
          elseif core.is_metric(col.name) then figures[col.name] = x
          else bad(lineno, string.format("unknown column '%s'", col.name),
                   string.format("unknown column %d", i)) end
        end
      end
      rows[#rows + 1] = M.measured{gear = t.gear, condition = M.condition(cond), source = t.source,
                                   kind = t.kind, label = t.label, figures = figures}
    end
  end
  if not header then fail(2, "%s: no header line", t.file) end
  return rows
end

local ops = {["<="] = true, ["<"] = true, [">="] = true, [">"] = true}

-- An acceptance criterion, declared once and checked on every run it applies to:
-- "max_stroke <= 0.432", "load_factor <= 2.5", "energy_error <= 0.03" (the relative error of
-- a metric against the reference; energy_error is system_energy's), "lift_ratio <= 1" (a
-- condition field), with an optional unit ("max_stroke <= 432 mm"). A table form adds
-- filters: {"...", source = "theoretical", tag = "limit"}, and a name other than the text.
function M.criterion(t)
  if type(t) == "string" then t = {t} end
  if type(t) ~= "table" or type(t[1]) ~= "string" then
    fail(2, "droptest.criterion: expected 'quantity <= limit' or {'quantity <= limit', tag = ...}")
  end
  local text = t[1]
  local q, op, rest = text:match("^%s*([%w_]+)%s*([<>]=?)%s*(.-)%s*$")
  if not q or not ops[op] then
    fail(2, "criterion '%s': expected 'quantity OP limit', OP one of <, <=, >, >=", text)
  end
  local quantity, kind, expected = q, "metric", nil
  local metric = q:match("^(.+)_error$")
  if q == "energy_error" then metric = "system_energy" end
  if metric then
    if not core.is_metric(metric) then fail(2, "criterion '%s': unknown metric '%s'", text, metric) end
    quantity, kind, expected = "error:" .. metric, "error", "1"
  elseif condition_fields[q] then
    kind = "condition"
    expected = condition_units[q] or "1"
  elseif core.is_metric(q) or plan.metric_names[q] then
    expected = core.metric_unit(q) or plan.metric_names[q]
  else
    local names = core.metric_names()
    for k in pairs(condition_fields) do names[#names + 1] = k end
    for k in pairs(plan.metric_names) do names[#names + 1] = k end
    fail(2, "criterion '%s': unknown quantity '%s' (a metric, <metric>_error, or a condition field)%s",
         text, q, core.did_you_mean(q, names))
  end
  -- a limit typed with a unit must measure what the quantity does: "max_stroke <= 5 kN" is
  -- refused, naming both kinds (a user metric's unit the table does not know is not checked)
  local checked = expected and core.units_known(expected) and expected or nil
  local limit, unit = M.si(rest, "criterion '" .. text .. "' limit", checked)
  unit = kind == "error" and "1" or unit or expected or "1"
  local c = {name = t.name or text, quantity = quantity, kind = kind, op = op, limit = limit,
             unit = unit or "1", source = t.source, tag = t.tag}
  plan.criteria[#plan.criteria + 1] = c
  return c
end

-- Comparisons stored at the end: {reference = "measured", candidates = {"theoretical", ...}}
-- (all other sources when candidates is absent). Without any, every source is compared with
-- each measured source present.
function M.compare(t)
  if type(t) ~= "table" or type(t.reference) ~= "string" then
    fail(2, "droptest.compare: expected {reference = 'source', candidates = {...}}")
  end
  plan.compare[#plan.compare + 1] = {reference = t.reference, candidates = t.candidates}
end

-- A report printed (or written, relative to the campaign's folder) at the end:
-- {format = "md" | "csv" | "tex" | "html", out = "file", sink = V, reference = "source"}.
function M.report(t)
  t = t or {}
  if t.format and not ({md = true, csv = true, tex = true, html = true})[t.format] then
    fail(2, "droptest.report: format '%s': expected md, csv, tex or html", tostring(t.format))
  end
  if t.out ~= nil then call(core.check_path, t.out) end
  -- the printed units: "si" (mm, kN, J; the default) or "imperial" (in, lbf, ft-lbf, ft/s, lb)
  if t.units ~= nil and t.units ~= "si" and t.units ~= "imperial" then
    fail(2, "droptest.report: units '%s': expected si or imperial", tostring(t.units))
  end
  plan.reports[#plan.reports + 1] = {format = t.format or "md", out = t.out,
                                     sink = t.sink and M.si(t.sink, "droptest.report: sink", "m/s"),
                                     reference = t.reference, units = t.units or "si"}
end

-- Refuses a field of t not in fields, at the script's line (level: the caller's caller's).
local function known_fields(t, fields, what, level)
  for k in pairs(t) do
    if not fields[k] then fail(level + 1, "%s: %s", what, unknown("field", k, fields)) end
  end
end

-- What a calibration and an orifice design both check first: the table and its fields, the
-- name, the gear, the model and its rig. Returns the model.
local function derivation(t, fields, what)
  if type(t) ~= "table" then fail(3, "%s: expected a table", what) end
  known_fields(t, fields, what, 3)
  if type(t.name) ~= "string" or #t.name == 0 or #t.name > 60 then
    fail(3, "%s: name must be a string of 1 to 60 characters", what)
  end
  if not core.is_gear(t.gear) then fail(3, "%s: gear must be a droptest.gear", what) end
  local model = t.model or "theoretical"
  if not core.is_model(model) then
    fail(3, "%s: model '%s': expected %s", what, tostring(model), core.model_list())
  end
  check_rig(model, t.rig, nil, what, 4)
  return model
end

-- A diagram drawn from the store once the runs are done: {kind = "load-stroke" | "time" |
-- "sweep", out = "file.svg" | ".png" | ".pdf", sink = V, lift = N, channels = {...},
-- metric = "...", x = "sink_speed", title = "..."}.
local plot_fields = {kind = true, out = true, sink = true, lift = true, channels = true,
                     metric = true, x = true, title = true}
function M.plot(t)
  if type(t) ~= "table" then fail(2, "droptest.plot: expected a table") end
  known_fields(t, plot_fields, "droptest.plot", 2)
  if not ({["load-stroke"] = true, time = true, sweep = true})[t.kind] then
    fail(2, "droptest.plot: kind '%s': expected load-stroke, time or sweep", tostring(t.kind))
  end
  if type(t.out) ~= "string" or not (t.out:match("%.svg$") or t.out:match("%.png$") or t.out:match("%.pdf$")) then
    fail(2, "droptest.plot: out '%s': expected a file ending in .svg, .png or .pdf", tostring(t.out))
  end
  call(core.check_path, t.out)
  if t.metric ~= nil and not core.is_metric(t.metric) then
    fail(2, "droptest.plot: %s", unknown("metric", t.metric, core.metric_names()))
  end
  local channels
  if t.channels ~= nil then
    if type(t.channels) ~= "table" or #t.channels == 0 then
      fail(2, "droptest.plot: channels must be a list of channel names")
    end
    channels = table.concat(t.channels, ",")
  end
  plan.plots[#plan.plots + 1] = {kind = t.kind, out = t.out, sink = t.sink and M.si(t.sink, "sink", "m/s"),
                                 lift = t.lift, channels = channels, metric = t.metric, x = t.x,
                                 title = t.title}
end

-- A calibration (docs/calibration.md): the gear's parameters that make the model match
-- measured figures, then the calibrated gear run at the calibration's conditions and at the
-- ones it predicts. {name, gear, model = "theoretical", rig = r, parameters = {{path, lower,
-- upper}, ...}, measured = "source" | targets = {{condition = c, figures = {...}}, ...},
-- metrics = {name = weight, ...} (default the Tables 3-4 five, weight 1), method = "bobyqa",
-- max_evaluations = 200, xtol = 1e-4, predict = {conditions}, label = "...", rtol = 1e-6,
-- global = "mlsl" | "crs2" | "isres", global_evaluations = n, noise = 0.01}; a parameter may
-- carry a prior, {path, lower, upper, sd = s, mean = m} (mean: the gear's value).
local calibrate_fields = {name = true, gear = true, model = true, rig = true, parameters = true,
                          measured = true, tag = true, histories = true, targets = true,
                          metrics = true, method = true, max_evaluations = true, xtol = true,
                          predict = true, label = true, rtol = true, global = true,
                          global_evaluations = true, noise = true}
local tables34 = {"max_cg_displacement", "max_stroke", "max_tire_force", "system_energy",
                  "strut_energy"}
function M.calibrate(t)
  local model = derivation(t, calibrate_fields, "droptest.calibrate")
  if type(t.parameters) ~= "table" or #t.parameters == 0 then
    fail(2, "droptest.calibrate: parameters must list {path, lower, upper}")
  end
  local params = {}
  for i, p in ipairs(t.parameters) do
    if type(p) ~= "table" or type(p[1]) ~= "string" then
      fail(2, "droptest.calibrate: parameters[%d]: expected {path, lower, upper}", i)
    end
    local rig_path = p[1]:match("^rig%.(.+)$")
    local unit = rig_path and core.field_unit(rig_path, "rig") or core.field_unit(p[1], "gear")
    params[i] = {path = p[1], lower = M.si(p[2], p[1] .. " lower bound", unit),
                 upper = M.si(p[3], p[1] .. " upper bound", unit),
                 prior_sd = p.sd ~= nil and M.si(p.sd, p[1] .. " prior sd", unit) or nil,
                 prior_mean = p.mean ~= nil and M.si(p.mean, p[1] .. " prior mean", unit) or nil}
    for k in pairs(p) do
      if type(k) ~= "number" and k ~= "sd" and k ~= "mean" then
        fail(2, "droptest.calibrate: parameters[%d]: unknown field '%s' (expected {path, lower, upper, sd = s, mean = m})", i, tostring(k))
      end
    end
    -- sd = 0 (or NaN) was taken silently for no prior, a NaN mean for the gear's value
    local sd, mean = params[i].prior_sd, params[i].prior_mean
    if sd ~= nil and not (sd > 0) then
      fail(2, "droptest.calibrate: parameters[%d]: prior sd %s: expected above 0 (for no prior, leave sd out; to hold the parameter, leave it out of parameters)", i, tostring(sd))
    end
    if mean ~= nil and mean ~= mean then
      fail(2, "droptest.calibrate: parameters[%d]: prior mean nan: expected a number", i)
    end
    if p.mean ~= nil and p.sd == nil then
      fail(2, "droptest.calibrate: parameters[%d]: a prior mean without sd: give sd = s too", i)
    end
  end
  call(core.check_parameters, t.gear, params, t.rig)  -- bounds that hold no valid gear: refused now
  -- the search's names and budgets, refused at this line (before: after the campaign's runs,
  -- with no line, and a misspelt name without a suggestion)
  local methods, globals = {"bobyqa", "cobyla", "neldermead", "sbplx"}, {"crs2", "isres", "mlsl"}
  local function one_of(word, list)
    for _, v in ipairs(list) do if v == word then return true end end
    return false
  end
  if t.method ~= nil and not one_of(t.method, methods) then
    fail(2, "droptest.calibrate: method: %s", unknown("method", t.method, methods))
  end
  if t.global ~= nil and not one_of(t.global, globals) then
    fail(2, "droptest.calibrate: global: %s", unknown("global method", t.global, globals))
  end
  if t.global_evaluations ~= nil and t.global == nil then
    fail(2, "droptest.calibrate: global_evaluations without global: give global = 'mlsl', 'crs2' or 'isres' too")
  end
  -- the budgets' own ranges, here too (a budget of 1.5 or 1e400, or one of 1 with a global
  -- phase, was refused after the campaign's runs, or blamed on global_evaluations)
  local counts = {}
  for _, name in ipairs {"max_evaluations", "global_evaluations"} do
    local v = t[name]
    local x = tonumber(v)
    if v ~= nil and not (x and x == math.floor(x) and x >= 1 and x <= 10000000) then
      fail(2, "droptest.calibrate: %s = %s: expected a whole number from 1 to 10000000", name,
           type(v) == "number" and string.format("%g", v) or tostring(v))
    end
    counts[name] = x and math.tointeger(x)
  end
  local budget = counts.max_evaluations or 200
  if t.global ~= nil and budget < 2 then
    fail(2, "droptest.calibrate: max_evaluations = %d: expected 2 or more with a global phase (global = '%s' takes 1 to max_evaluations - 1, the local phase the rest)",
         budget, tostring(t.global))
  end
  if t.global ~= nil and math.type(budget) == "integer" then
    local ge = t.global_evaluations == nil and budget // 2 or t.global_evaluations
    if type(ge) == "number" and not (ge >= 1 and ge < budget) then
      fail(2, "droptest.calibrate: global_evaluations = %s%s: expected 1 to max_evaluations - 1 = %d (the local phase takes the rest of the budget)",
           tostring(ge), t.global_evaluations == nil and " (half of max_evaluations)" or "", budget - 1)
    end
  end
  if (t.measured == nil) == (t.targets == nil) then
    fail(2, "droptest.calibrate: give measured = 'source' or targets = {...}, one of them")
  end
  local targets
  if t.targets then
    targets = {}
    for i, x in ipairs(t.targets) do
      check_condition(x.condition, "droptest.calibrate: targets[" .. i .. "]")
      local figures = {}
      for k, v in pairs(x.figures or {}) do
        if not core.is_metric(k) then fail(2, "droptest.calibrate: targets[%d]: %s", i, unknown("metric", k, core.metric_names())) end
        figures[k] = M.si(v, k, core.metric_unit(k))
      end
      targets[i] = {condition = x.condition, figures = figures}
    end
  end
  local metrics = {}
  if t.metrics then
    for k, v in pairs(t.metrics) do
      local name, w = k, v
      if type(k) == "number" then name, w = v, 1 end
      if not core.is_metric(name) then fail(2, "droptest.calibrate: metrics: %s", unknown("metric", name, core.metric_names())) end
      if type(w) ~= "number" or w < 0 then fail(2, "droptest.calibrate: metrics.%s: a weight of 0 or more", name) end
      metrics[name] = w
    end
  else
    for _, name in ipairs(tables34) do metrics[name] = 1 end
  end
  for i, c in ipairs(t.predict or {}) do check_condition(c, "droptest.calibrate: predict[" .. i .. "]") end
  if t.histories ~= nil then
    if t.measured == nil then fail(2, "droptest.calibrate: histories are of the measured runs: give measured = 'source'") end
    if type(t.histories) ~= "table" or #t.histories == 0 then
      fail(2, "droptest.calibrate: histories = {'channel', ..., weight = w}")
    end
    for _, ch in ipairs(t.histories) do
      if not core.is_channel(ch) then fail(2, "droptest.calibrate: histories: unknown channel '%s'", tostring(ch)) end
    end
  end
  plan.calibrations[#plan.calibrations + 1] = {
    name = t.name, gear = t.gear, rig = t.rig, model = model, parameters = params,
    measured = t.measured, tag = t.tag, histories = t.histories, targets = targets,
    metrics = metrics, method = t.method,
    max_evaluations = t.max_evaluations, xtol = t.xtol, predict = t.predict, label = t.label,
    rtol = t.rtol, global = t.global, global_evaluations = t.global_evaluations,
    noise = t.noise}
end

-- An orifice design (docs/calibration.md): {name, gear, model = "theoretical", rig = r,
-- goal = "efficiency" | "peak-load", pin_points = 0 (a constant orifice) or 2 to 8 (a metering
-- pin), area = {lower, upper} (m2, the main orifice), rebound = {lower, upper} (m2, optional),
-- conditions = {...}, max_stroke = m (default the gear's operating stroke), max_load_factor,
-- max_rebound, max_evaluations = 300, xtol = 1e-4, label = "..."}.
local design_fields = {name = true, gear = true, model = true, rig = true, goal = true,
                       pin_points = true, area = true, rebound = true, conditions = true,
                       max_stroke = true, max_load_factor = true, max_rebound = true,
                       max_evaluations = true, xtol = true, label = true}
function M.design_orifice(t)
  local model = derivation(t, design_fields, "droptest.design_orifice")
  local goal = t.goal or "efficiency"
  if goal ~= "efficiency" and goal ~= "peak-load" then
    fail(2, "droptest.design_orifice: goal '%s': expected efficiency or peak-load", tostring(goal))
  end
  if type(t.area) ~= "table" then fail(2, "droptest.design_orifice: area = {lower, upper} (m2) is required") end
  if type(t.conditions) ~= "table" or #t.conditions == 0 then
    fail(2, "droptest.design_orifice: conditions must list the conditions to design over")
  end
  for i, c in ipairs(t.conditions) do check_condition(c, "droptest.design_orifice: conditions[" .. i .. "]") end
  local r = t.rebound or {}
  plan.calibrations[#plan.calibrations + 1] = {
    design = true, name = t.name, gear = t.gear, rig = t.rig, model = model, goal = goal,
    pin_points = t.pin_points or 0, area_lower = M.si(t.area[1], "area lower bound", "m2"),
    area_upper = M.si(t.area[2], "area upper bound", "m2"),
    rebound_lower = r[1] and M.si(r[1], "rebound lower bound", "m2"),
    rebound_upper = r[2] and M.si(r[2], "rebound upper bound", "m2"),
    conditions = t.conditions, max_stroke = t.max_stroke and M.si(t.max_stroke, "max_stroke", "m") or t.gear.operating_stroke,
    max_load_factor = t.max_load_factor, max_rebound = t.max_rebound,
    max_evaluations = t.max_evaluations, xtol = t.xtol, label = t.label}
end

-- A user metric: fn(result) returns a number (SI), stored as metric `name` with `unit`.
function M.metric(name, unit, fn)
  if type(unit) == "function" then unit, fn = "1", unit end
  if type(name) ~= "string" or not name:match("^[%a_][%w_]*$") or #name > 63 then
    fail(2, "droptest.metric: name must be an identifier of at most 63 characters, got %s",
         tostring(name))
  end
  if #plan.metrics >= 64 then fail(2, "droptest.metric: at most 64 user metrics") end
  if type(unit) == "string" and #unit > 15 then
    fail(2, "droptest.metric: unit '%s': at most 15 characters", unit)
  end
  if core.is_metric(name) then fail(2, "droptest.metric: '%s' is a built-in metric", name) end
  if type(fn) ~= "function" then fail(2, "droptest.metric: expected a function of a result") end
  plan.metrics[#plan.metrics + 1] = {name = name, unit = unit or "1", fn = fn}
  plan.metric_names[name] = unit or "1"
end

-- Runs a model now, outside the plan (nothing stored): a droptest.Result, or nil and the
-- reason (a failed run, or a dry run, which simulates nothing).
function M.simulate(t)
  if type(t) ~= "table" or not core.is_gear(t.gear) then
    fail(2, "droptest.simulate: expected {gear = g, condition = c, model = ...}")
  end
  check_condition(t.condition, "droptest.simulate")
  local result, why = call(core.simulate, t)
  return result, why
end

-- ---- drop tests on a bench (docs/bench.md) ------------------------------------------------

M.bench = bench          -- droptest.bench.open{driver = "sim" | "replay", ...}
M.procedure = procedure  -- the procedure of Fig. 6, step by step

-- Section 2.3's lift-loading criteria, checked on every drop of a bench source: the lift
-- constant through the impact, the sink speed at contact as the condition's, the landing
-- attitude unchanged. The tolerances are the campaign's (these are the defaults).
local lift_criteria = {lift = 0.25, sink_speed = 0.02, attitude = 0.5 * math.pi / 180}
local declared = {}

local test_fields = {bench = true, gear = true, condition = true, conditions = true, label = true,
                     source = true, procedure = true, tolerances = true, max_repeats = true,
                     rate = true, impact = true, record = true}

-- The bench's settings as canonical JSON (sorted keys, SI numbers to 17 digits; a gear or a
-- rig by its hash): what the database keys a bench by.
local function spec_json(v)
  local t = type(v)
  if t == "number" then
    if v ~= v or v == math.huge or v == -math.huge then return "null" end
    return math.type(v) == "integer" and tostring(v) or string.format("%.17g", v)
  elseif t == "string" then
    return '"' .. v:gsub('[%c"\\]', function(ch) return string.format("\\u%04x", ch:byte()) end) .. '"'
  elseif t == "boolean" then
    return tostring(v)
  elseif t == "table" then
    local keys = {}
    for k in pairs(v) do keys[#keys + 1] = tostring(k) end
    table.sort(keys)
    local out = {}
    for _, k in ipairs(keys) do out[#out + 1] = spec_json(k) .. ":" .. spec_json(v[k]) end
    return "{" .. table.concat(out, ",") .. "}"
  elseif core.is_gear(v) or core.is_rig(v) then
    return spec_json(v.hash)
  end
  return "null"
end

-- Plans drop tests on a bench: {bench = {driver = "sim", rig = r, ...} (droptest.bench.open's
-- table; its gear is the test's), gear = g, condition = c | conditions = {...}, label,
-- source = "bench", procedure = dt.procedure (or a variant), tolerances = {...} (the
-- procedure's and Section 2.3's), max_repeats, rate = 2000 (Hz), impact = 0.8 (s recorded
-- after the fall), record = "folder" (each drop's record written there as
-- bench_<test>_<drop>.csv, replay's file)}. Returns the tests planned.
function M.drop_test(t)
  if type(t) ~= "table" then fail(2, "droptest.drop_test: expected a table") end
  for k in pairs(t) do
    if not test_fields[k] then fail(2, "droptest.drop_test: %s", unknown("field", k, test_fields)) end
  end
  if not core.is_gear(t.gear) then fail(2, "droptest.drop_test: gear must be a droptest.gear") end
  if type(t.bench) ~= "table" then
    fail(2, "droptest.drop_test: bench must be droptest.bench.open's table {driver = 'sim', ...}")
  end
  local conditions = t.conditions or {t.condition}
  if #conditions == 0 then fail(2, "droptest.drop_test: give condition = c or conditions = {...}") end
  local proc = t.procedure or procedure
  if type(proc) ~= "table" or type(proc.run) ~= "function" then
    fail(2, "droptest.drop_test: procedure must be droptest.procedure or a variant (procedure:with{...})")
  end
  local tol = setmetatable({}, {__index = function(_, k) return proc.tolerances[k] or lift_criteria[k] end})
  for k, v in pairs(t.tolerances or {}) do
    if proc.tolerances[k] == nil and lift_criteria[k] == nil then
      fail(2, "droptest.drop_test: unknown tolerance '%s'", tostring(k))
    end
    tol[k] = M.si(v, "tolerances." .. tostring(k))
  end
  local source = t.source or "bench"
  if type(source) ~= "string" then fail(2, "droptest.drop_test: source must be a name") end
  if t.record ~= nil then
    if type(t.record) ~= "string" then
      fail(2, "droptest.drop_test: record = %s: expected the folder the records go to", tostring(t.record))
    end
    call(core.check_path, t.record)
  end
  local rate = t.rate and M.si(t.rate, "rate", "Hz") or 2000
  local impact = t.impact and M.si(t.impact, "impact") or 0.8
  local tests = {}
  for _, c in ipairs(conditions) do
    check_condition(c, "droptest.drop_test")
    -- copied whole now, in the script's call: the host reads it when the test runs, and a
    -- table of the script's (limits, faults) must not run its metamethods then, unbounded
    local spec = deep_copy(t.bench)
    if spec.driver == "sim" then
      spec.gear = spec.gear or t.gear
      spec.attitude = spec.attitude or c.attitude
      spec.horizontal_speed = spec.horizontal_speed or c.horizontal_speed
      if not core.is_rig(spec.rig) then
        fail(2, "droptest.drop_test: the sim driver needs bench.rig = droptest.rig(file)")
      end
    end
    local _, opened_as = call(bench.check, spec)
    local test = {bench = spec, gear = t.gear, condition = c, label = t.label, source = source,
                  procedure = proc, tolerances = tol, max_repeats = t.max_repeats,
                  rate = rate, impact = impact, record = t.record,
                  bench_name = spec.name or opened_as or
                               (spec.driver == "sim" and "virtual rig" or
                                "replay of " .. tostring(spec.file)),
                  bench_json = spec_json(spec)}
    plan.bench_tests[#plan.bench_tests + 1] = test
    test.index = #plan.bench_tests
    tests[#tests + 1] = test
  end
  for _, text in ipairs {
    string.format("lift_max_ratio <= %.6g", 1 + tol.lift),
    string.format("lift_min_ratio >= %.6g", 1 - tol.lift),
    string.format("sink_speed_deviation <= %.6g", tol.sink_speed),
    string.format("attitude_change <= %.6g", tol.attitude),
  } do
    if not declared[source .. "|" .. text] then
      declared[source .. "|" .. text] = true
      M.criterion {text, source = source, name = text .. " [" .. source .. "]"}
    end
  end
  return tests
end

-- Carries out one planned test (the host calls it): the test T the procedure works on, its
-- bench opened and step and drop the host's.
function plan.carry_out_test(test, b, step, drop)
  local gear, c = test.gear, test.condition
  local params = gear:params()
  local mass = c.drop_mass or (gear.sprung_mass + gear.unsprung_mass)
  local area = test.bench.rig and test.bench.rig.piston_area or 0
  local T = {
    bench = b, gear = gear, condition = c, tolerances = test.tolerances, label = test.label,
    g = g, rate = test.rate, impact = test.impact, index = test.index,
    record = test.record and (test.record .. "/bench_" .. test.index .. "_%d.csv"),
    release_height = c.release_height, filling = params.strut.air.pressure,
    lift = c.lift_ratio * mass * g,
    setup = {drop_mass = mass, unsprung_mass = gear.unsprung_mass, piston_area = area,
             sink_speed = c.sink_speed, lift_ratio = c.lift_ratio, attitude = c.attitude,
             horizontal_speed = c.horizontal_speed, tire_radius = params.tire.radius},
  }
  -- Eq. 16 solved for p: the set-point whose lift n p pi R^2 is N times the weight
  T.pressure = area > 0 and T.lift / area or 0
  function T.step(_, s) step(s) end
  function T.drop(_, record, o) return drop(record, o) end
  local proc = test.procedure
  if test.max_repeats then proc = proc:with {max_repeats = test.max_repeats} end
  return proc:run(T)
end

-- The results of this campaign so far, from the database: a list of {run_id, label, tag,
-- source, sink_speed, lift_ratio, status, message, metrics = {name = value}}.
function M.results()
  return core.results()
end

return M
