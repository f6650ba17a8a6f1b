SELECT campaign, criterion, source, sink_speed, value, limit_value, unit
  FROM verdict_overview
 WHERE passed = 0
 ORDER BY campaign, criterion, sink_speed;
