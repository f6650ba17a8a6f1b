SELECT run_id, metric, value, unit
  FROM metric_overview
 WHERE source = 'theoretical' AND sink_speed = 5
 ORDER BY run_id, metric;
