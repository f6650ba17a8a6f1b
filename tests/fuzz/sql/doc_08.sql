SELECT run_id, source, sink_speed, round(max_stroke * 1000, 1) AS max_stroke_mm
  FROM run_overview
 WHERE max_stroke > 0.432;
