-- The plan's runs replaced by a number: printing the dry run's plan read it outside any
-- protected call, and the Lua panic aborted droptest (found by hand beside the fuzzer).
local core = require "droptest.core"
local p = core.plan()
p.runs = { 5 }
