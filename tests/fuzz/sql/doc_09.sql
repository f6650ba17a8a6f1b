SELECT run_id, campaign, source, sink_speed, message FROM failed_runs;
