SELECT candidate_run_id, metric, reference_value, candidate_value,
       round(100 * relative_error, 2) AS pct
  FROM comparison
 ORDER BY candidate_run_id, metric;
