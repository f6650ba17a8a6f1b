-- A message handler that loops, given a limit error: Lua calls it inside the count hook,
-- where no hook runs, so that nothing would stop it (before: the watchdog, 2 s past
-- --max-seconds, exit 124). The sandbox's xpcall passes a limit error on without it.
print(xpcall(function() while true do end end, function() while true do end end))
