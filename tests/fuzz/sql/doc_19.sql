SELECT l.seq, l.bench_time, l.kind, l.operation, l.value, l.unit, l.status, l.message
  FROM bench_log l
 WHERE l.test_id = (SELECT s.test_id FROM bench_step s
                     WHERE s.run_id = (SELECT max(run_id) FROM run_overview
                                        WHERE source_kind = 'bench'))
 ORDER BY l.seq;
