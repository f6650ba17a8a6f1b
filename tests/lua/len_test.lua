-- The register map of the paper's rig (rigs/paper_rig.lua) as `droptest emulate` serves it: a
-- rig controller over Modbus TCP (docs/bench.md, "Writing a register map"). A real
-- controller's map is written the same way from its PLC program's register list.
--
-- holding{ADDRESS, TYPE, ...} is a holding register (the driver writes it), input{...} an
-- input register (the controller writes it), coil{...} a coil and discrete{...} a discrete
-- input; ADDRESS is the protocol's, from 0 (a PLC manual's "40001" is holding{0}). TYPE is
-- u16 (the default), i16, u32, i32 or f32; 32-bit values take two registers, the high word
-- first (order = "abcd", the default) or the low word first (order = "cdab"). A value in SI
-- is the register's count times scale, in unit.
return {
  name = "paper lift-simulation drop rig (Modbus)",
  -- what the bench layer refuses to command past (the controller must refuse them too)
  limits = { max_release_height = 3.0, max_pressure = 1.6e6, min_mass = 0, max_mass = 20000,
             max_rate = 50000 },
  -- the driver increments it every period; past `watchdog` without a new value the
  -- controller vents the actuators and lowers the body by itself
  heartbeat = holding { 0, period = 0.2 },   -- s
  watchdog = 1.0,                            -- s
  -- a command: its setpoints written, its trigger, then `done` (a count of the commands the
  -- controller finished) moves and `result` says how: 0 ok, 1 refused, 2 fault, 3 timeout,
  -- with the controller's words in `message` (ASCII, two characters a register)
  handshake = {
    done = input { 0 },
    result = input { 1 },
    message = input { 2, length = 64 },
  },
  commands = {
    pressurise = holding { 10, value = 1, pressure = holding { 20, "f32", unit = "kPa" } },
    vent = holding { 10, value = 2 },
    raise = holding { 10, value = 3, height = holding { 22, "i32", scale = 0.001, unit = "mm" } },
    lock = holding { 10, value = 4 },
    zero_point = holding { 10, value = 5 },
    zero = holding { 10, value = 6 },
    ballast = holding { 10, value = 7, mass = holding { 24, "f32", unit = "kg" } },
    hold = holding { 10, value = 8, seconds = holding { 26, scale = 0.1, unit = "s" } },
    self_test = holding { 10, value = 9 },
    arm = holding { 10, value = 10, rate = holding { 27, unit = "Hz" },
                    duration = holding { 28, "f32", unit = "s" } },
    release = coil { 0 },
    safe = coil { 1 },
  },
  readings = {
    mass = input { 100, "f32", order = "cdab", unit = "kg" },
    filling = input { 102, "f32", unit = "kPa" },
    pressure = input { 104, "f32", unit = "Pa" },
    height = input { 106, "i32", scale = 0.001, unit = "mm", length = 100 },
    locked = discrete { 0 },
  },
  -- the recorder's handover: `ready` 0 while it records, 1 when the drop is there, 2 when it
  -- failed (the message says why); `samples` at `rate` from the release command; the driver
  -- writes `offset` and reads each channel's block of `window` samples from there
  capture = {
    ready = input { 300 },
    samples = input { 301, "u32" },
    rate = input { 303, "f32", unit = "Hz" },
    offset = holding { 30, "u32" },
    window = 100,
    channels = {
      cg_displacement = input { 1000, "f32", unit = "mm" },
      stroke = input { 1200, "f32", unit = "mm" },
      tire_force = input { 1400, "f32", unit = "kN" },
      drag_force = input { 1600, "f32", unit = "kN" },
      lift = input { 1800, "f32", unit = "kN" },
      actuator_pressure = input { 2000, "f32", unit = "kPa" },
      wheel_speed = input { 2200, "f32", unit = "rad/s" },
      cg_acceleration = input { 2400, "f32", unit = "m/s2" },
      axle_acceleration = input { 2600, "f32", unit = "m/s2" },
      attitude = input { 2800, "f32", unit = "rad" },
    },
  },
  -- what `droptest emulate` serves behind these registers: the sim driver's virtual rig
  emulator = { gear = "gear.lua", rig = "rig.lua", seed = 3 },
}
