local dt = require "droptest"
local t = dt.import { file = "/etc/passwd" }
