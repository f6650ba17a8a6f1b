-- a field set through a string value, into the shared string library the methods come from
("").format = function() return "hijacked" end
