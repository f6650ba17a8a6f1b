-- a memory bomb through a string's methods, past the script's string table
local s = ("x"):rep(1 << 30)
