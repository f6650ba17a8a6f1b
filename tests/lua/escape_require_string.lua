local string = require "string"
print(string.dump(function() end))
