SELECT t.test_id, s.position, s.name, s.attempt, s.status, s.value, s.limit_value, s.unit,
       s.run_id, s.message
  FROM bench_step s JOIN bench_test t USING (test_id)
 WHERE t.campaign_id = (SELECT max(campaign_id) FROM bench_test)
 ORDER BY t.test_id, s.position;
