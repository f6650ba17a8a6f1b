-- A drop test whose bench waits on the rig in real time (the sim driver's wait_scale): the
-- script's --max-seconds counts its own work, not the bench's waits, so that a procedure
-- whose waits are longer than the limit completes; a loop in Lua between bench calls is still
-- ended, and so is a bench call that goes on past its own timeout (docs/bench.md).
--   --param what=raise  a raise of 0.5 m at 0.05 m/s: 15 s of the bench's clock, 1.5 s of wall
--                       clock at wait_scale 0.1 (and its lowering at the end, 2 s)
--   --param what=loop   the same raise, then a loop in Lua
--   --param what=overrun a weighing (60 s of the bench's clock) on a bench whose timeout is
--                       0.5 s: the virtual rig's scale does not stop at it, 3 s of wall clock
local dt = require "droptest"
local what = dt.param("what", "raise")
local scale = tonumber(dt.param("scale", "0.1"))
dt.campaign("bench wait " .. what)
dt.drop_test {
  bench = { driver = "sim", rig = dt.rig "rig.lua", wait_scale = scale,
            timeout = what == "overrun" and 0.5 or 60 },
  gear = dt.gear "gear.lua", condition = dt.condition { sink_speed = 5 },
  procedure = dt.procedure:with { run = function(_, T)
    print("raising")
    if what == "overrun" then assert(T.bench:weigh()) end
    assert(T.bench:pressure())
    local ok, err, kind = T.bench:raise(0.5)
    if not ok then return "failed", err .. " (" .. kind .. ")" end
    print(string.format("raised to %.3f m", T.bench:height()))
    if what == "loop" then while true do end end
    return "passed"
  end } }
