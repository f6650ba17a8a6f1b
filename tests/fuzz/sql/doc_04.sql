SELECT metric, parameter, max(abs(elasticity)) AS elasticity
  FROM calibration_sensitivity
 GROUP BY calibration_id, condition_id, metric
 ORDER BY metric;
