SELECT c.name, c.status, c.evaluations, p.path, p.lower, p.upper, p.start, p.final
  FROM calibration c JOIN calibration_parameter p USING (calibration_id)
 ORDER BY c.calibration_id, p.position;
