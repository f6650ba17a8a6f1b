SELECT r.run_id, rig.name AS rig, c.sink_speed,
       json_extract(rig.parameters, '$.actuator.pad.stiffness') AS pad_stiffness,
       (SELECT value FROM metric WHERE run_id = r.run_id AND name = 'lift_pressure') / 1e6
         AS set_point_mpa,
       (SELECT value FROM metric WHERE run_id = r.run_id AND name = 'lift_min_ratio') AS lift_min,
       (SELECT value FROM metric WHERE run_id = r.run_id AND name = 'lift_max_ratio') AS lift_max
  FROM run r
  JOIN rig USING (rig_id)
  JOIN condition c USING (condition_id)
 WHERE r.status = 'ok'
 ORDER BY rig.name, c.sink_speed;
