SELECT test_id, campaign, bench, driver, sink_speed, status, message, drops
  FROM bench_test_overview
 WHERE status <> 'passed'
 ORDER BY test_id;
