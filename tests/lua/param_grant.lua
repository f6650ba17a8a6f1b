-- A --param value grants a path outside the campaign's folder only when it names one
-- (absolute, or with '..'), never the root: `--param sep=/` must not open the whole disk, and
-- `--param p=sub` must not move the script's own sub/ paths to the current folder.
local dt = require "droptest"
dt.campaign "param grant"
local what = dt.param("what", "root")
local p = dt.param("p", "sub")
local sep = dt.param("sep", "/") -- a separator, say: no path at all
if what == "root" then
  dt.gear(sep .. "etc/hostname")
else -- `p` also names a folder of the current one
  local g = dt.gear(p .. "/gear.lua")
  print("loaded from the campaign's folder: " .. g.name)
end
