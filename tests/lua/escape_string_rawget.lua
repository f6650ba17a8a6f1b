-- the string metatable read past its __metatable field, then changed
local mt = rawget(getmetatable(""), "__index")
mt.format = function() return "hijacked" end
