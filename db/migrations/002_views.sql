-- droptest results store, schema version 2: views for the common questions.
-- All values SI (m, N, J, m/s); reports convert to mm and kN at the edge.

-- Every run with its gear, condition, source and headline figures, one row a run.
CREATE VIEW run_overview AS
SELECT r.run_id,
       r.campaign_id,
       c.name        AS campaign,
       g.gear_id,
       g.name        AS gear,
       s.name        AS source,
       s.kind        AS source_kind,
       s.label       AS source_label,
       r.label,
       k.condition_id,
       k.sink_speed,
       k.lift_ratio,
       k.release_height,
       k.drop_mass,
       r.status,
       r.message,
       r.started_at,
       r.wall_time,
       max(CASE WHEN m.name = 'max_cg_displacement' THEN m.value END) AS max_cg_displacement,
       max(CASE WHEN m.name = 'max_stroke' THEN m.value END)          AS max_stroke,
       max(CASE WHEN m.name = 'max_tire_force' THEN m.value END)      AS max_tire_force,
       max(CASE WHEN m.name = 'system_energy' THEN m.value END)       AS system_energy,
       max(CASE WHEN m.name = 'strut_energy' THEN m.value END)        AS strut_energy,
       max(CASE WHEN m.name = 'max_strut_force' THEN m.value END)     AS max_strut_force,
       max(CASE WHEN m.name = 'strut_efficiency' THEN m.value END)    AS strut_efficiency,
       max(CASE WHEN m.name = 'load_factor' THEN m.value END)         AS load_factor,
       max(CASE WHEN m.name = 'energy_residual' THEN m.value END)     AS energy_residual
  FROM run r
  JOIN gear g           ON g.gear_id = r.gear_id
  JOIN condition k      ON k.condition_id = r.condition_id
  JOIN source s         ON s.source_id = r.source_id
  LEFT JOIN campaign c  ON c.campaign_id = r.campaign_id
  LEFT JOIN metric m    ON m.run_id = r.run_id
 GROUP BY r.run_id;

-- The rows of the paper's Tables 3-4: for each campaign and condition, the latest successful
-- run of each source, with the five figures of the tables.
CREATE VIEW table34 AS
SELECT o.campaign_id, o.campaign, o.condition_id, o.sink_speed, o.lift_ratio,
       o.source, o.source_kind, o.source_label, o.run_id, o.gear,
       o.max_cg_displacement, o.max_stroke, o.max_tire_force, o.system_energy, o.strut_energy
  FROM run_overview o
 WHERE o.status = 'ok'
   AND o.run_id = (SELECT max(r2.run_id)
                     FROM run r2
                    WHERE r2.condition_id = o.condition_id
                      AND r2.campaign_id IS o.campaign_id
                      AND r2.source_id = (SELECT source_id FROM source WHERE name = o.source)
                      AND r2.status = 'ok');

-- The error rows of Tables 3-4: every pair of sources of one campaign and condition, the
-- candidate's relative error against the reference, |candidate - reference| / |reference|
-- (the paper's definition; NULL where either value is missing or the reference is 0).
-- The paper's rows are those whose reference_kind is 'measured' or 'bench'.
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

-- Failed runs with their reasons.
CREATE VIEW failed_runs AS
SELECT run_id, campaign, gear, source, sink_speed, lift_ratio, started_at, message
  FROM run_overview
 WHERE status = 'failed';

-- Every metric of every successful run in long form, with its run's context.
CREATE VIEW metric_overview AS
SELECT m.run_id, o.campaign, o.gear, o.source, o.source_kind, o.sink_speed, o.lift_ratio,
       m.name AS metric, m.value, m.unit
  FROM metric m
  JOIN run_overview o ON o.run_id = m.run_id;

-- Verdicts with their criteria; failures are passed = 0 (ORDER BY passed puts them first).
CREATE VIEW verdict_overview AS
SELECT v.verdict_id, k.campaign_id, c.name AS campaign, k.name AS criterion, k.quantity,
       k.operator, k.limit_value, k.unit, v.run_id, o.source, o.sink_speed, o.lift_ratio,
       v.value, v.passed
  FROM verdict v
  JOIN criterion k      ON k.criterion_id = v.criterion_id
  JOIN run_overview o   ON o.run_id = v.run_id
  LEFT JOIN campaign c  ON c.campaign_id = k.campaign_id;
