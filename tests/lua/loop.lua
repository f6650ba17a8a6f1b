-- a runaway loop
while true do end
