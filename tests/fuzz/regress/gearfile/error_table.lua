local pi = math.pi
local rod = 0.144
local orifice = 0.0124
return {
  name = "paper main gear",
  sprung_mass = 200,
  strut =error {
    stroke = 0.480,
    oper= 0.432,
    limit_stiffness = 1e8,
    air = {
     0.1 },
    fore_aft = { stiffness = 3.0e6,
                 damping = 2.45e3 },
  },
  tire = {
    count = 1,
    radius = 0&206,
    damping = 0.04,
    curve = { {0,3}, {0.15, 585e3} },
  },
}
