-- droptest results store, schema version 4: no index on metric (name, value).
-- Each run inserts some twenty metrics, which that index scattered over as many pages of its
-- own: a fifth of the time a campaign spends storing (docs/performance.md). Queries by metric
-- name scan the metric table instead, by its primary key (run_id, name): at a million rows,
-- well under a second.
DROP INDEX metric_by_name;
