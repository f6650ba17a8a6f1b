-- droptest results store, schema version 13: Tables 3-4 a row per gear.
-- table34 kept the latest successful run of each source at a condition whatever its gear, so
-- that a campaign that drops two gear variants at one condition showed (and compared, and
-- judged its error criteria on) the one run last only. It now keeps a row per gear, source and
-- condition: the latest successful run of each, with the gear's and the source's ids after
-- the columns it had. table34_error pairs each candidate row with the reference rows of
-- another source: the reference's row of the candidate's gear where the reference source has
-- one at that condition, else each of its rows (a measured drop of one gear against every
-- variant); it gains each side's gear. The index below finds those runs by gear as well; its
-- first four columns are version 10's index's, which goes, so that a query that names no
-- gear (the plots' latest run of a source and label) still finds its latest run at the end of
-- an index range.
DROP VIEW table34_error;
DROP VIEW table34;
DROP INDEX run_by_campaign_condition;
CREATE INDEX run_by_campaign_condition_gear
    ON run (campaign_id, condition_id, source_id, status, gear_id);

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
                                 AS strut_energy,
       r.gear_id, r.source_id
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
                      AND r2.gear_id = r.gear_id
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
                                 AS strut_energy_error,
       ref.gear AS reference_gear, cand.gear AS candidate_gear
  FROM table34 ref
  JOIN table34 cand
    ON cand.condition_id = ref.condition_id
   AND cand.campaign_id IS ref.campaign_id
   AND cand.source <> ref.source
 WHERE cand.gear_id = ref.gear_id
    OR NOT EXISTS (SELECT 1 FROM run r3
                    WHERE r3.campaign_id IS ref.campaign_id AND r3.condition_id = ref.condition_id
                      AND r3.source_id = ref.source_id AND r3.gear_id = cand.gear_id
                      AND r3.status = 'ok');
