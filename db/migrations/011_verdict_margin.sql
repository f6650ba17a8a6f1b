-- droptest results store, schema version 11: a verdict with what a reader checks it by.
-- verdict_overview keeps its columns and adds the margin and the run's whole condition: the
-- gear, the run's label and tag, the condition (release height, drop mass, attitude, horizontal
-- speed) and the source's label. It reads the tables, no longer run_overview, whose GROUP BY
-- over every run's metrics kept a campaign's filter from reaching the verdicts.
-- margin: how far the value lies inside the limit, in the criterion's unit (SI): limit - value
-- for < and <=, value - limit for > and >=; negative when the verdict failed by that much,
-- NULL when the run had no value (which fails).
DROP VIEW verdict_overview;
CREATE VIEW verdict_overview AS
SELECT v.verdict_id, k.campaign_id, c.name AS campaign, k.name AS criterion, k.quantity,
       k.operator, k.limit_value, k.unit, v.run_id, s.name AS source, cd.sink_speed,
       cd.lift_ratio, v.value, v.passed,
       CASE WHEN k.operator IN ('<', '<=') THEN k.limit_value - v.value
            ELSE v.value - k.limit_value END AS margin,
       k.criterion_id, g.name AS gear, r.label, r.tag, s.label AS source_label,
       cd.condition_id, cd.release_height, cd.drop_mass, cd.attitude, cd.horizontal_speed
  FROM verdict v
  JOIN criterion k      ON k.criterion_id = v.criterion_id
  JOIN run r            ON r.run_id = v.run_id
  JOIN gear g           ON g.gear_id = r.gear_id
  JOIN source s         ON s.source_id = r.source_id
  JOIN condition cd     ON cd.condition_id = r.condition_id
  LEFT JOIN campaign c  ON c.campaign_id = k.campaign_id;
