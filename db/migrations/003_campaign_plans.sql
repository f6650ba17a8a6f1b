-- droptest results store, schema version 3: what campaign scripts need.
-- A planned run's key lets `droptest run --resume` find what an interrupted campaign
-- finished; a tag names the role of a run's condition in the plan ('limit', 'reserve');
-- the campaign keeps the parameters it was run with.
ALTER TABLE run ADD COLUMN plan_key TEXT;
ALTER TABLE run ADD COLUMN tag TEXT;
CREATE UNIQUE INDEX run_by_plan_key ON run (campaign_id, plan_key) WHERE plan_key IS NOT NULL;
ALTER TABLE campaign ADD COLUMN parameters TEXT
    CHECK (parameters IS NULL OR json_valid(parameters));
CREATE INDEX campaign_by_script ON campaign (name, script_sha256, status);

DROP VIEW run_overview;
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
       r.tag,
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
