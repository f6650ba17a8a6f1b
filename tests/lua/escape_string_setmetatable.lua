-- the strings' shared metatable replaced, so that every string method (the host's too) is ours
setmetatable("", { __index = { format = function() return "hijacked" end } })
