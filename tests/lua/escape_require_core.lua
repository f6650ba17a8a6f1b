local core = require "droptest.core"
setmetatable(core.plan(), { __index = function() error "the host read the plan through me" end })
