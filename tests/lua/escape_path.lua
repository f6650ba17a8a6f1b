local dt = require "droptest"
local g = dt.gear "../../campaigns/gears/paper_mlg.lua"
