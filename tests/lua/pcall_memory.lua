-- A memory bomb inside pcall: the memory limit is not an error a script may catch and go on
-- from (as the instruction and time limits are not): pcall and xpcall pass it on.
local t = {}
local caught = 0
for _ = 1, 100 do
  local ok = pcall(function() for i = 1, 1e9 do t[i] = string.rep("x", 1e5) .. i end end)
  if not ok then caught = caught + 1; t = {} end
  xpcall(function() for i = 1, 1e9 do t[i] = string.rep("x", 1e5) .. i end end, function(m) return m end)
  t = {}
end
print("caught " .. caught .. " memory errors and went on")
