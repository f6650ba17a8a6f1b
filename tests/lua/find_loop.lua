-- Long C calls inside a pcall loop (a backtracking pattern of about 0.3 s each): the hook,
-- every 1000 instructions, came once a minute; at --max-seconds the watchdog asks it at once.
local s, p = ("a"):rep(45), ("a-"):rep(5) .. "b"
while true do pcall(string.find, s, p) end
