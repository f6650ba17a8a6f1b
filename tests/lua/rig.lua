-- The paper's drop rig (Fig. 5 and 7): a column-type free-drop rig whose basket is pushed up
-- by four pneumatic lift-simulation actuators fed by a large pressure-stabilising tank. SI
-- units throughout. The paper gives the layout (four actuators under the basket, each a
-- quarter of the lift, Section 2.4), the lift law (Eq. 10, 16) and that the actuator pressure
-- stays essentially constant (Fig. 8); every number below is ours, chosen for a rig of this
-- size, and docs/rig-file.md says why.
return {
  name = "paper lift-simulation drop rig",
  basket_mass = 2000,              -- kg, basket and fixture (the rest of M1 is ballast and gear)
  actuator = {
    count = 4,                     -- n of Eq. 16 (Fig. 7)
    radius = 0.100,                -- m, R of Eq. 16: 0.734 MPa gauge lifts 9.4 t at N = 1
    rod_mass = 5,                  -- kg, M_L of Eq. 9, each piston and rod (light alloy)
    stroke = 0.90,                 -- m, piston travel: the drop's ~0.6 m and a margin
    stop_stiffness = 1e8,          -- N/m, bottom stop, each
    volume = 0.0314,               -- m3, each cylinder's air below the piston (R = 0.1 m, 1 m)
    tank_volume = 4.0,             -- m3, the shared pressure-stabilising tank
    polytropic = 1.4,              -- an impact is too quick for heat exchange: adiabatic
    pad = { stiffness = 5.0e5,     -- N/m, K_L of Eq. 8, each rubber pad
            damping = 2.0e3 },     -- N s/m, C_L of Eq. 8, each
    cap_gap = 0.0,                 -- m: the caps meet the basket as the tire meets the platform
  },
  -- lift: no set-point here, the condition's lift ratio N sets the pressure through Eq. 16
  guide = { friction = 500 },      -- N, the basket's guide rails (about 0.5 % of the weight)
  platform = { friction = 0.8 },   -- peak tire-platform friction coefficient, dry steel plate
  wheel = {
    inertia = 1.5,                 -- kg m2, wheel, tire and brake rotor about the axle
    rolling_radius = "R - delta/3",-- Eq. 9 (erratum 5)
    prespin = 0,                   -- no pre-spin: full slip at contact when V_L > 0
  },
}
