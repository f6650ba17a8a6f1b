local dt = require "droptest"

local x = {
  1, 2
  3 }
