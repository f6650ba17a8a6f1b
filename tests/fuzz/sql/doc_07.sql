SELECT campaign, sink_speed, candidate, round(100 * system_energy_error, 2) AS pct
  FROM table34_error
 WHERE reference_kind IN ('measured', 'bench') AND system_energy_error > 0.03;
