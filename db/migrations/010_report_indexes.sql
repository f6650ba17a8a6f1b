-- droptest results store, schema version 10: reports at the scale of a test programme.
-- table34 read every run of the store through run_overview, whose GROUP BY keeps a campaign's
-- and a condition's filter from reaching the run table: a report of 100 000 runs asked it once a
-- condition. It now reads the run table by campaign and condition and each of the five metrics by
-- the metric table's key (run_id, name): the same columns, the same rows. table34_error, built
-- on it, is made again unchanged. The index below finds a campaign's latest run of a source at a
-- condition (the rows of table34 and of the report's summary) without reading the runs of other
-- campaigns at that condition.
DROP VIEW table34_error;
DROP VIEW table34;
CREATE INDEX run_by_campaign_condition ON run (campaign_id, condition_id, source_id, status);

CREATE VIEW table34 AS
SELECT r.campaign_id, c.name AS campaign, r.condition_id, k.sink_speed, k.lift_ratio,
       s.name AS source, s.kind AS source_kind, s.label AS source_label, r.run_id, g.name AS gear,
       (SELECT value FROM metric m WHERE m.run_id = r.run_id AND m.name = 'max_cg_displacement')
                                 AS max_cg_displacement,
       (SELECT value FROM metric m WHERE m.run_id = r.run_id AND m.name = 'max_stroke')
                                 AS max_stroke,
       (SELECT value FROM metric m WHERE m.run_id = r.run_id AND m.name = 'max_tire_force')
                                 AS max_tire_force,
       (SELECT value FROM metric m WHERE m.run_id = r.run_id AND m.name = 'system_energy')
                                 AS system_energy,
       (SELECT value FROM metric m WHERE m.run_id = r.run_id AND m.name = 'strut_energy')
                                 AS strut_energy
  FROM run r
  JOIN gear g          ON g.gear_id = r.gear_id
  JOIN condition k     ON k.condition_id = r.condition_id
  JOIN source s        ON s.source_id = r.source_id
  LEFT JOIN campaign c ON c.campaign_id = r.campaign_id
 WHERE r.status = 'ok'
   AND r.run_id = (SELECT max(r2.run_id)
                     FROM run r2
                    WHERE r2.campaign_id IS r.campaign_id
                      AND r2.condition_id = r.condition_id
                      AND r2.source_id = r.source_id
                      AND r2.status = 'ok');

CREATE VIEW table34_error AS
SELECT ref.campaign_id, ref.campaign, ref.condition_id, ref.sink_speed, ref.lift_ratio,
       ref.source       AS reference,
       ref.source_kind  AS reference_kind,
       ref.source_label AS reference_label,
       ref.run_id       AS reference_run_id,
       cand.source       AS candidate,
       cand.source_kind  AS candidate_kind,
       cand.source_label AS candidate_label,
       cand.run_id       AS candidate_run_id,
       abs(cand.max_cg_displacement - ref.max_cg_displacement) / nullif(abs(ref.max_cg_displacement), 0)
                                 AS max_cg_displacement_error,
       abs(cand.max_stroke - ref.max_stroke) / nullif(abs(ref.max_stroke), 0)
                                 AS max_stroke_error,
       abs(cand.max_tire_force - ref.max_tire_force) / nullif(abs(ref.max_tire_force), 0)
                                 AS max_tire_force_error,
       abs(cand.system_energy - ref.system_energy) / nullif(abs(ref.system_energy), 0)
                                 AS system_energy_error,
       abs(cand.strut_energy - ref.strut_energy) / nullif(abs(ref.strut_energy), 0)
                                 AS strut_energy_error
  FROM table34 ref
  JOIN table34 cand
    ON cand.condition_id = ref.condition_id
   AND cand.campaign_id IS ref.campaign_id
   AND cand.source <> ref.source;
