-- One condition, one run: a campaign's condition at 5 m/s, and the same given by its release
-- height, run as `droptest simulate --sink 5` runs it (the cli test stores both in one store:
-- before, simulate stored the condition without its release height, and --height ran a
-- fall from it where a campaign's ran from touchdown).
local dt = require "droptest"
dt.campaign "one condition"
local g = dt.gear "gear.lua"
dt.run { gear = g, condition = dt.condition { sink_speed = 5 }, label = "by speed" }
dt.run { gear = g, condition = dt.condition { release_height = 25 / (2 * dt.g) }, label = "by height" }
