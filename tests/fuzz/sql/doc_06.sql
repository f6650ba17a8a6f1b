SELECT candidate_label, reference_label,
       round(100 * max_cg_displacement_error, 2) AS cg_pct,
       round(100 * max_stroke_error, 2)          AS stroke_pct,
       round(100 * max_tire_force_error, 2)      AS tire_pct,
       round(100 * system_energy_error, 2)       AS system_energy_pct
  FROM table34_error
 WHERE sink_speed = 5 AND reference_kind IN ('measured', 'bench');
