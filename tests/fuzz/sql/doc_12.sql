SELECT o.sink_speed, round(o.strut_efficiency, 3) AS efficiency, r.steps, r.rhs_evals,
       r.wall_time
  FROM run_overview o JOIN run r ON r.run_id = o.run_id
 WHERE o.source = 'theoretical' AND o.status = 'ok'
 ORDER BY o.sink_speed;
