-- The paper's carrier-based main landing gear (Tables 1-2), SI units throughout.
-- Given by the paper: masses (Table 2), piston-rod diameter 144 mm (air area), structural and
-- operating stroke, strut inflation pressure 1.04 MPa (gauge), main-orifice diameter 12.4 mm.
-- Chosen by us (the paper leaves them out): air volume, polytropic index, oil areas and
-- discharge coefficients, the rebound chamber, friction and the tire curve. docs/paper-gear.md
-- gives each choice and the figures it yields beside the paper's.
local pi = math.pi
local rod = 0.144                       -- m, piston-rod diameter (Table 1, row 1)
local orifice = 0.0124                  -- m, main-orifice diameter (Table 1, row 6)

return {
  name = "paper main gear",
  sprung_mass = 9200,                   -- kg, M1 (Table 2, row 6)
  unsprung_mass = 200,                  -- kg, M2 (Table 2, row 7)
  strut = {
    stroke = 0.480,                     -- m, structural stroke (Table 1, row 2)
    operating_stroke = 0.432,           -- m, operating stroke (Table 1, row 3)
    limit_stiffness = 1e8,              -- N/m, K_l
    air = {
      area = pi * rod * rod / 4,        -- m2, A_a: the piston rod carries the air pressure
      volume = 0.0079,                  -- m3, V_0 fully extended (chosen)
      pressure = 1.04e6 + 101325,       -- Pa absolute: 1.04 MPa gauge (Table 1, row 5)
      polytropic = 1.1,                 -- n (chosen)
    },
    oil = {
      density = 850,                    -- kg/m3, hydraulic fluid
      main = { area = 0.0074,           -- m2, A_h (chosen)
               orifice = pi * orifice * orifice / 4,  -- m2, A_d (Table 1, row 6)
               cd = 0.76 },             -- C_d (chosen)
      rebound = { area = 0.0030, cd = 0.7, orifice = 7.5e-6 },  -- return chamber (chosen)
    },
    friction = { seal = 0.06,           -- coefficient on |F_a| (chosen)
                 bending = 0.1 },       -- coefficient on the bending load (chosen; drag only)
    -- the gear's fore-aft compliance at the axle (chosen): a 19.5 Hz drag mode of the 200 kg
    -- unsprung mass, 5 % damped. Only the rig model with a horizontal speed or an attitude
    -- uses it.
    fore_aft = { stiffness = 3.0e6,     -- N/m
                 damping = 2.45e3 },    -- N s/m
  },
  tire = {
    count = 1,
    radius = 0.206,                     -- m, unloaded: wheel diameter 412 mm (Table 1, row 4)
    damping = 0.04,                     -- s/m, C_T (Eq. 5, the paper's usual value)
    -- f(delta), m and N (chosen): 3.9 MN/m, the slope the paper's rows imply between
    -- 5 and 6 m/s (max CG displacement minus max stroke against max tire force)
    curve = { {0, 0}, {0.05, 195e3}, {0.10, 390e3}, {0.15, 585e3} },
  },
}
