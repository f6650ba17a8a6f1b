local dump = ("").dump
print(#dump(function() end))
