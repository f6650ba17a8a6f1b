SELECT source, sink_speed, max_tire_force / 1000.0 AS max_tire_force_kN
  FROM run_overview
 WHERE status = 'ok' AND max_tire_force IS NOT NULL
 ORDER BY source, sink_speed;
