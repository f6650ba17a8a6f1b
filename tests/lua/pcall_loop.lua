-- pcall cannot swallow the limit
pcall(function() while true do end end)
print("escaped")
