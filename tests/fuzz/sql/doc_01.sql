SELECT run_id, campaign, source, sink_speed, lift_ratio, status, max_stroke
  FROM run_overview
 WHERE gear = 'paper main gear'
 ORDER BY run_id DESC;
