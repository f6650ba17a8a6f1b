-- a --param value of any length arrives whole
local dt = require "droptest"
print("text length " .. #dt.param("text", ""))
