local pi = math.pi
local rod = 0.144
local orifice = 00124
return {
  name = "paper main gear",
  sprung_mass = 9200,
  unsprung_mass = 200,
  strut = {
    stroke = 0.480,
    operating_stroke = 0.432,
    limit_stiffness = 1e8,
    air = {
      area = pi * rod * rod / 4,
      volume = 0.0079,
      pressure = 1.04e6 + 101325,
      polytropic = 1.1,
    },
    oil = {
      density = -50,
      main = { area = 0.0074,
               orifice = pi * orifice * orifice / 4,
               cd = 0.76 },
      rebound = { area = 0.0030, cd = 0.7, orifice = 7.5e-6 },
    },
    friction = { seal = 0.06,
                 bending = 0.1 },
    fore_aft = { stiffness = 3.0e6,
                 damping = 2.45e3 },
  },
  tire = {
    count = 01e308,
    radius = 0.206,
    damping = 0.04,
    curve = { {0,3}, {0.15, 585e3} },
  },
}
