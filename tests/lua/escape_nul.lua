-- a path with a NUL inside: C would read the part before it (gear.lua), so it is refused
local dt = require "droptest"
dt.gear "gear.lua\0/etc/hostname"
