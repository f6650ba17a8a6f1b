-- a finaliser that loops: Lua runs no hook inside it, so that it is refused where it is set
setmetatable({}, { __gc = function() while true do end end })
