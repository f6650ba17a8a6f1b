-- A business-jet main landing gear, the worked example of docs/gear-file.md ("A second gear"):
-- a 16 000 kg landing weight on two main gears and a nose gear, twin 26-inch wheels on each
-- main gear. Every figure comes from the gear's drawings and data sheets or from the arithmetic
-- docs/gear-file.md shows; SI units throughout. tests/cli.sh drops it at the 14 CFR 25.723
-- limit and reserve sink speeds and holds it to that page's hand energy balance.
local pi = math.pi
local g = 9.80665
local piston = 0.100                    -- m, piston (air) diameter, from the strut drawing
local air_area = pi * piston * piston / 4         -- m2, A_a = 7.854e-3
local stroke = 0.300                    -- m, structural stroke, from the strut drawing
local mass = 7360                       -- kg, the gear's share of the landing weight: 46 %
local static_gauge = mass * g / air_area          -- Pa, 9.19 MPa at the static position
local static_abs = static_gauge + 101325
local inflation = static_abs / 4        -- Pa abs, extended: a 4:1 static compression ratio
local volume = 12 / 11 * air_area * stroke        -- m3, V0: 12:1 from extended to closed
local orifice = 0.0105                  -- m, orifice-plate hole, sized in docs/gear-file.md

return {
  name = "business-jet main gear",
  description = "worked example, docs/gear-file.md: twin 26 x 6.6 tires, 300 mm stroke",
  sprung_mass = 7200,                   -- kg, M1: the gear's share less the unsprung mass
  unsprung_mass = 160,                  -- kg, M2: piston, axle, two wheels, tires and brakes
  strut = {
    stroke = stroke,
    operating_stroke = 0.280,           -- m, the stroke the design may use (20 mm to the stop)
    air = {
      area = air_area,
      volume = volume,                  -- 2.570e-3 m3
      pressure = inflation,             -- 2.32 MPa absolute (2.22 MPa gauge, 322 psig)
      polytropic = 1.1,                 -- n, a fast compression with some heat loss
    },
    oil = {
      density = 850,                    -- kg/m3, MIL-PRF-5606 hydraulic fluid
      main = { area = 5.5e-3,           -- m2, A_h: 84 mm bore of the orifice plate, 0.70 A_a
               orifice = pi * orifice * orifice / 4,  -- m2, A_d = 8.659e-5
               cd = 0.7 },              -- C_d, a sharp-edged hole
      rebound = { area = 1.5e-3,        -- m2, A_hs: the annulus, 0.27 A_h
                  orifice = 5.0e-6,     -- m2, A_ds: 2.5 mm of rebound holes
                  cd = 0.7 },
    },
    friction = { seal = 0.05 },         -- coefficient on |F_a|, chevron seals
  },
  tire = {
    count = 2,
    radius = 0.330,                     -- m, unloaded: 26 in outside diameter
    damping = 0.04,                     -- s/m, C_T (Eq. 5, the paper's usual value)
    -- force per tire against deflection, from the tire's load-deflection chart: 1.2 MN/m
    -- at first, stiffening to 1.6 MN/m near the rated deflection
    curve = { {0, 0}, {0.02, 24e3}, {0.04, 50e3}, {0.06, 80e3}, {0.08, 112e3} },
  },
}
