-- droptest results store, schema version 14: a run's metrics in one row.
-- A run's built-in metrics were rows of the metric table, each with its name and unit: 23 rows
-- a theoretical drop, 23 B-tree insertions where one would do (storing a run, merging shards)
-- and its name and unit stored again each time (docs/performance.md). They are now the columns of
-- one row a run, run_metric, a REAL each, NULL where the metric is not defined for the run.
-- Each built-in metric's name and SI unit are a row of metric_kind, the one place the store
-- says them, its position the column's (1 the first after run_id). A campaign's own metrics
-- (user metrics: any name, the unit the script gave) are rows of user_metric; their names are
-- rows of metric_kind too, with no unit nor position. The metric view keeps the long form
-- (run_id, name, value, unit) that every query of the metric table read, and takes INSERT,
-- UPDATE and DELETE as the table did.

CREATE TABLE metric_kind (
    name     TEXT PRIMARY KEY,
    unit     TEXT,             -- a built-in metric's SI unit ('1': a pure number)
    position INTEGER UNIQUE,   -- a built-in metric's column of run_metric, 1 the first
    CHECK ((unit IS NULL) = (position IS NULL))
) STRICT, WITHOUT ROWID;

INSERT INTO metric_kind (name, unit, position) VALUES
    ('max_cg_displacement', 'm', 1),
    ('time_max_cg_displacement', 's', 2),
    ('max_stroke', 'm', 3),
    ('time_max_stroke', 's', 4),
    ('max_tire_force', 'N', 5),
    ('time_max_tire_force', 's', 6),
    ('max_strut_force', 'N', 7),
    ('time_max_strut_force', 's', 8),
    ('max_tire_deflection', 'm', 9),
    ('system_energy', 'J', 10),
    ('strut_energy', 'J', 11),
    ('strut_efficiency', '1', 12),
    ('system_efficiency', '1', 13),
    ('load_factor', '1', 14),
    ('energy_residual', '1', 15),
    ('sink_speed_contact', 'm/s', 16),
    ('time_contact', 's', 17),
    ('lift', 'N', 18),
    ('drop_mass', 'kg', 19),
    ('effective_mass', 'kg', 20),
    ('effective_mass_iterations', '1', 21),
    ('settled', '1', 22),
    ('end_time', 's', 23),
    ('lift_work', 'J', 24),
    ('rebound', '1', 25),
    ('history_residual', '1', 26),
    ('release_height', 'm', 27),
    ('lift_contact', 'N', 28),
    ('lift_rise_time', 's', 29),
    ('lift_max_ratio', '1', 30),
    ('lift_min_ratio', '1', 31),
    ('lift_pressure', 'Pa', 32),
    ('lift_setpoint_ratio', '1', 33),
    ('actuator_travel', 'm', 34),
    ('max_drag_load', 'N', 35),
    ('time_max_drag_load', 's', 36),
    ('spin_up_time', 's', 37),
    ('max_aft_deflection', 'm', 38),
    ('max_spring_back', 'm', 39),
    ('platform_friction_work', 'J', 40),
    ('guide_friction_work', 'J', 41),
    ('sink_speed_deviation', '1', 42),
    ('attitude_change', 'rad', 43),
    ('force_deviation', '1', 44),
    ('energy_deviation', '1', 45),
    ('lift_from_energy', 'N', 46);

CREATE TABLE run_metric (
    run_id INTEGER PRIMARY KEY REFERENCES run (run_id) ON DELETE CASCADE,
    max_cg_displacement REAL,        -- m
    time_max_cg_displacement REAL,   -- s
    max_stroke REAL,                 -- m
    time_max_stroke REAL,            -- s
    max_tire_force REAL,             -- N
    time_max_tire_force REAL,        -- s
    max_strut_force REAL,            -- N
    time_max_strut_force REAL,       -- s
    max_tire_deflection REAL,        -- m
    system_energy REAL,              -- J
    strut_energy REAL,               -- J
    strut_efficiency REAL,           -- 1
    system_efficiency REAL,          -- 1
    load_factor REAL,                -- 1
    energy_residual REAL,            -- 1
    sink_speed_contact REAL,         -- m/s
    time_contact REAL,               -- s
    lift REAL,                       -- N
    drop_mass REAL,                  -- kg
    effective_mass REAL,             -- kg
    effective_mass_iterations REAL,  -- 1
    settled REAL,                    -- 1
    end_time REAL,                   -- s
    lift_work REAL,                  -- J
    rebound REAL,                    -- 1
    history_residual REAL,           -- 1
    release_height REAL,             -- m
    lift_contact REAL,               -- N
    lift_rise_time REAL,             -- s
    lift_max_ratio REAL,             -- 1
    lift_min_ratio REAL,             -- 1
    lift_pressure REAL,              -- Pa
    lift_setpoint_ratio REAL,        -- 1
    actuator_travel REAL,            -- m
    max_drag_load REAL,              -- N
    time_max_drag_load REAL,         -- s
    spin_up_time REAL,               -- s
    max_aft_deflection REAL,         -- m
    max_spring_back REAL,            -- m
    platform_friction_work REAL,     -- J
    guide_friction_work REAL,        -- J
    sink_speed_deviation REAL,       -- 1
    attitude_change REAL,            -- rad
    force_deviation REAL,            -- 1
    energy_deviation REAL,           -- 1
    lift_from_energy REAL            -- N
) STRICT;

CREATE TABLE user_metric (
    run_id INTEGER NOT NULL REFERENCES run (run_id) ON DELETE CASCADE,
    name   TEXT NOT NULL REFERENCES metric_kind (name),
    value  REAL NOT NULL,
    unit   TEXT NOT NULL,
    PRIMARY KEY (run_id, name)
) STRICT, WITHOUT ROWID;

-- Always empty: the view's INSERT of a row the run has writes NULL here (metric_insert), so that
-- the statement's conflict policy decides, as it did for the table's key: an error (plain INSERT,
-- OR ABORT, OR FAIL, OR ROLLBACK), the row left out (OR IGNORE) or put in place of the old one
-- (OR REPLACE: the column's default, deleted again by the trigger).
CREATE TABLE metric_once (
    "a run's metric is stored once" INTEGER NOT NULL DEFAULT 1
) STRICT;

-- A row of a built-in metric's name in another unit (a user metric named so before the built-in
-- metric existed, or a row written with sqlite3) has no place: run_metric holds SI values. The
-- migration stops there, naming it (droptest_migration_refuses, store.c), the file untouched.
SELECT droptest_migration_refuses(printf('run %d''s metric %s is in %s, not in its SI unit %s, '
       || 'the one unit schema 14 keeps a built-in metric in: rename the row (UPDATE metric SET '
       || 'name = ...) or convert its value and unit with sqlite3, then open the store again',
       m.run_id, m.name, m.unit, k.unit))
  FROM metric m JOIN metric_kind k ON k.name = m.name
 WHERE k.position IS NOT NULL AND m.unit IS NOT k.unit LIMIT 1;

-- the metric table's rows, into the new tables; those of a run that is gone (deleted with
-- foreign keys off, the sqlite3 shell's default: no view showed them) are left out, the new
-- tables referring to the run
INSERT INTO run_metric SELECT run_id,
       max(value) FILTER (WHERE name = 'max_cg_displacement'),
       max(value) FILTER (WHERE name = 'time_max_cg_displacement'),
       max(value) FILTER (WHERE name = 'max_stroke'),
       max(value) FILTER (WHERE name = 'time_max_stroke'),
       max(value) FILTER (WHERE name = 'max_tire_force'),
       max(value) FILTER (WHERE name = 'time_max_tire_force'),
       max(value) FILTER (WHERE name = 'max_strut_force'),
       max(value) FILTER (WHERE name = 'time_max_strut_force'),
       max(value) FILTER (WHERE name = 'max_tire_deflection'),
       max(value) FILTER (WHERE name = 'system_energy'),
       max(value) FILTER (WHERE name = 'strut_energy'),
       max(value) FILTER (WHERE name = 'strut_efficiency'),
       max(value) FILTER (WHERE name = 'system_efficiency'),
       max(value) FILTER (WHERE name = 'load_factor'),
       max(value) FILTER (WHERE name = 'energy_residual'),
       max(value) FILTER (WHERE name = 'sink_speed_contact'),
       max(value) FILTER (WHERE name = 'time_contact'),
       max(value) FILTER (WHERE name = 'lift'),
       max(value) FILTER (WHERE name = 'drop_mass'),
       max(value) FILTER (WHERE name = 'effective_mass'),
       max(value) FILTER (WHERE name = 'effective_mass_iterations'),
       max(value) FILTER (WHERE name = 'settled'),
       max(value) FILTER (WHERE name = 'end_time'),
       max(value) FILTER (WHERE name = 'lift_work'),
       max(value) FILTER (WHERE name = 'rebound'),
       max(value) FILTER (WHERE name = 'history_residual'),
       max(value) FILTER (WHERE name = 'release_height'),
       max(value) FILTER (WHERE name = 'lift_contact'),
       max(value) FILTER (WHERE name = 'lift_rise_time'),
       max(value) FILTER (WHERE name = 'lift_max_ratio'),
       max(value) FILTER (WHERE name = 'lift_min_ratio'),
       max(value) FILTER (WHERE name = 'lift_pressure'),
       max(value) FILTER (WHERE name = 'lift_setpoint_ratio'),
       max(value) FILTER (WHERE name = 'actuator_travel'),
       max(value) FILTER (WHERE name = 'max_drag_load'),
       max(value) FILTER (WHERE name = 'time_max_drag_load'),
       max(value) FILTER (WHERE name = 'spin_up_time'),
       max(value) FILTER (WHERE name = 'max_aft_deflection'),
       max(value) FILTER (WHERE name = 'max_spring_back'),
       max(value) FILTER (WHERE name = 'platform_friction_work'),
       max(value) FILTER (WHERE name = 'guide_friction_work'),
       max(value) FILTER (WHERE name = 'sink_speed_deviation'),
       max(value) FILTER (WHERE name = 'attitude_change'),
       max(value) FILTER (WHERE name = 'force_deviation'),
       max(value) FILTER (WHERE name = 'energy_deviation'),
       max(value) FILTER (WHERE name = 'lift_from_energy')
  FROM metric WHERE run_id IN (SELECT run_id FROM run)
 GROUP BY run_id; -- a run with user metrics only too: the view starts from its row
INSERT INTO metric_kind (name) SELECT DISTINCT name FROM metric
 WHERE name NOT IN (SELECT name FROM metric_kind) AND run_id IN (SELECT run_id FROM run)
 ORDER BY name;
INSERT INTO user_metric SELECT run_id, name, value, unit FROM metric
 WHERE name IN (SELECT name FROM metric_kind WHERE position IS NULL)
   AND run_id IN (SELECT run_id FROM run);
DROP VIEW metric_overview;
DROP VIEW table34_error;
DROP VIEW table34;
DROP VIEW failed_runs;
DROP VIEW run_overview;
DROP TABLE metric;

-- The long form: a row a run and metric that has a value. A built-in metric's value is its
-- column of run_metric (the CASE below, by the position metric_kind gives it); a user metric's
-- is its row of user_metric, looked up for a user metric's kind only. A query on a run (run_id =
-- ?) reads one row of run_metric, one on a metric (name = ?) one column of each. The join's order
-- is SQLite's to choose: a GROUP BY name reads the kinds in their order, each over the runs, and
-- sorts nothing (100 000 runs: 1.6 s; the old table 1.35 s; the runs first 8.6 s).
CREATE VIEW metric (run_id, name, value, unit) AS
SELECT run_id, name, value, unit
  FROM (SELECT m.run_id, k.name,
               CASE WHEN k.position IS NULL
                    THEN (SELECT u.unit FROM user_metric u
                           WHERE u.run_id = m.run_id AND u.name = k.name)
                    ELSE k.unit END AS unit,
               CASE WHEN k.position IS NULL
                    THEN (SELECT u.value FROM user_metric u
                           WHERE u.run_id = m.run_id AND u.name = k.name)
                    ELSE CASE k.position
                    WHEN 1 THEN m.max_cg_displacement
                    WHEN 2 THEN m.time_max_cg_displacement
                    WHEN 3 THEN m.max_stroke
                    WHEN 4 THEN m.time_max_stroke
                    WHEN 5 THEN m.max_tire_force
                    WHEN 6 THEN m.time_max_tire_force
                    WHEN 7 THEN m.max_strut_force
                    WHEN 8 THEN m.time_max_strut_force
                    WHEN 9 THEN m.max_tire_deflection
                    WHEN 10 THEN m.system_energy
                    WHEN 11 THEN m.strut_energy
                    WHEN 12 THEN m.strut_efficiency
                    WHEN 13 THEN m.system_efficiency
                    WHEN 14 THEN m.load_factor
                    WHEN 15 THEN m.energy_residual
                    WHEN 16 THEN m.sink_speed_contact
                    WHEN 17 THEN m.time_contact
                    WHEN 18 THEN m.lift
                    WHEN 19 THEN m.drop_mass
                    WHEN 20 THEN m.effective_mass
                    WHEN 21 THEN m.effective_mass_iterations
                    WHEN 22 THEN m.settled
                    WHEN 23 THEN m.end_time
                    WHEN 24 THEN m.lift_work
                    WHEN 25 THEN m.rebound
                    WHEN 26 THEN m.history_residual
                    WHEN 27 THEN m.release_height
                    WHEN 28 THEN m.lift_contact
                    WHEN 29 THEN m.lift_rise_time
                    WHEN 30 THEN m.lift_max_ratio
                    WHEN 31 THEN m.lift_min_ratio
                    WHEN 32 THEN m.lift_pressure
                    WHEN 33 THEN m.lift_setpoint_ratio
                    WHEN 34 THEN m.actuator_travel
                    WHEN 35 THEN m.max_drag_load
                    WHEN 36 THEN m.time_max_drag_load
                    WHEN 37 THEN m.spin_up_time
                    WHEN 38 THEN m.max_aft_deflection
                    WHEN 39 THEN m.max_spring_back
                    WHEN 40 THEN m.platform_friction_work
                    WHEN 41 THEN m.guide_friction_work
                    WHEN 42 THEN m.sink_speed_deviation
                    WHEN 43 THEN m.attitude_change
                    WHEN 44 THEN m.force_deviation
                    WHEN 45 THEN m.energy_deviation
                    WHEN 46 THEN m.lift_from_energy
                    END END AS value
          FROM run_metric m JOIN metric_kind k)
 WHERE value IS NOT NULL;

-- A built-in metric's cell of a run's row of run_metric, as a row: what the metric view's
-- triggers below write a built-in metric's value through (NULL clears it), the one place that
-- names each column's name in a write.
CREATE VIEW metric_slot (run_id, name, value) AS
SELECT m.run_id, k.name, NULL
  FROM run_metric m JOIN metric_kind k ON k.position IS NOT NULL;

CREATE TRIGGER metric_slot_update INSTEAD OF UPDATE OF value ON metric_slot
BEGIN
    UPDATE run_metric SET
                max_cg_displacement = iif(OLD.name = 'max_cg_displacement', NEW.value, max_cg_displacement),
                time_max_cg_displacement = iif(OLD.name = 'time_max_cg_displacement', NEW.value, time_max_cg_displacement),
                max_stroke = iif(OLD.name = 'max_stroke', NEW.value, max_stroke),
                time_max_stroke = iif(OLD.name = 'time_max_stroke', NEW.value, time_max_stroke),
                max_tire_force = iif(OLD.name = 'max_tire_force', NEW.value, max_tire_force),
                time_max_tire_force = iif(OLD.name = 'time_max_tire_force', NEW.value, time_max_tire_force),
                max_strut_force = iif(OLD.name = 'max_strut_force', NEW.value, max_strut_force),
                time_max_strut_force = iif(OLD.name = 'time_max_strut_force', NEW.value, time_max_strut_force),
                max_tire_deflection = iif(OLD.name = 'max_tire_deflection', NEW.value, max_tire_deflection),
                system_energy = iif(OLD.name = 'system_energy', NEW.value, system_energy),
                strut_energy = iif(OLD.name = 'strut_energy', NEW.value, strut_energy),
                strut_efficiency = iif(OLD.name = 'strut_efficiency', NEW.value, strut_efficiency),
                system_efficiency = iif(OLD.name = 'system_efficiency', NEW.value, system_efficiency),
                load_factor = iif(OLD.name = 'load_factor', NEW.value, load_factor),
                energy_residual = iif(OLD.name = 'energy_residual', NEW.value, energy_residual),
                sink_speed_contact = iif(OLD.name = 'sink_speed_contact', NEW.value, sink_speed_contact),
                time_contact = iif(OLD.name = 'time_contact', NEW.value, time_contact),
                lift = iif(OLD.name = 'lift', NEW.value, lift),
                drop_mass = iif(OLD.name = 'drop_mass', NEW.value, drop_mass),
                effective_mass = iif(OLD.name = 'effective_mass', NEW.value, effective_mass),
                effective_mass_iterations = iif(OLD.name = 'effective_mass_iterations', NEW.value, effective_mass_iterations),
                settled = iif(OLD.name = 'settled', NEW.value, settled),
                end_time = iif(OLD.name = 'end_time', NEW.value, end_time),
                lift_work = iif(OLD.name = 'lift_work', NEW.value, lift_work),
                rebound = iif(OLD.name = 'rebound', NEW.value, rebound),
                history_residual = iif(OLD.name = 'history_residual', NEW.value, history_residual),
                release_height = iif(OLD.name = 'release_height', NEW.value, release_height),
                lift_contact = iif(OLD.name = 'lift_contact', NEW.value, lift_contact),
                lift_rise_time = iif(OLD.name = 'lift_rise_time', NEW.value, lift_rise_time),
                lift_max_ratio = iif(OLD.name = 'lift_max_ratio', NEW.value, lift_max_ratio),
                lift_min_ratio = iif(OLD.name = 'lift_min_ratio', NEW.value, lift_min_ratio),
                lift_pressure = iif(OLD.name = 'lift_pressure', NEW.value, lift_pressure),
                lift_setpoint_ratio = iif(OLD.name = 'lift_setpoint_ratio', NEW.value, lift_setpoint_ratio),
                actuator_travel = iif(OLD.name = 'actuator_travel', NEW.value, actuator_travel),
                max_drag_load = iif(OLD.name = 'max_drag_load', NEW.value, max_drag_load),
                time_max_drag_load = iif(OLD.name = 'time_max_drag_load', NEW.value, time_max_drag_load),
                spin_up_time = iif(OLD.name = 'spin_up_time', NEW.value, spin_up_time),
                max_aft_deflection = iif(OLD.name = 'max_aft_deflection', NEW.value, max_aft_deflection),
                max_spring_back = iif(OLD.name = 'max_spring_back', NEW.value, max_spring_back),
                platform_friction_work = iif(OLD.name = 'platform_friction_work', NEW.value, platform_friction_work),
                guide_friction_work = iif(OLD.name = 'guide_friction_work', NEW.value, guide_friction_work),
                sink_speed_deviation = iif(OLD.name = 'sink_speed_deviation', NEW.value, sink_speed_deviation),
                attitude_change = iif(OLD.name = 'attitude_change', NEW.value, attitude_change),
                force_deviation = iif(OLD.name = 'force_deviation', NEW.value, force_deviation),
                energy_deviation = iif(OLD.name = 'energy_deviation', NEW.value, energy_deviation),
                lift_from_energy = iif(OLD.name = 'lift_from_energy', NEW.value, lift_from_energy)
     WHERE run_id = OLD.run_id;
END;

-- Writes to the long form, as the table took them: a row of a built-in metric sets (or clears)
-- its column, in its SI unit only; another name is a user metric. A run's row of run_metric
-- exists when it has a metric (a user metric's row needs it, for the view to show it).
CREATE TRIGGER metric_insert INSTEAD OF INSERT ON metric
BEGIN
    SELECT RAISE(ABORT, 'metric: a value of NULL (a metric that has no value is not stored)')
     WHERE NEW.value IS NULL;
    SELECT RAISE(ABORT, 'metric: a built-in metric is stored in its SI unit, the unit metric_kind gives it')
      FROM metric_kind k WHERE k.name = NEW.name AND k.position IS NOT NULL AND k.unit IS NOT NEW.unit;
    INSERT INTO run_metric (run_id) VALUES (NEW.run_id) ON CONFLICT (run_id) DO NOTHING;
    -- a row the run has: refused, left out (changes() 0 below) or replaced (1), as said above
    INSERT INTO metric_once SELECT NULL
     WHERE EXISTS (SELECT 1 FROM metric WHERE run_id = NEW.run_id AND name = NEW.name);
    UPDATE metric_slot SET value = NEW.value
     WHERE run_id = NEW.run_id AND name = NEW.name
       AND (changes() = 1 OR NOT EXISTS (SELECT 1 FROM metric WHERE run_id = NEW.run_id AND name = NEW.name));
    DELETE FROM metric_once;
    INSERT INTO metric_kind (name) VALUES (NEW.name) ON CONFLICT (name) DO NOTHING;
    INSERT INTO user_metric (run_id, name, value, unit)
    SELECT NEW.run_id, NEW.name, NEW.value, NEW.unit
     WHERE EXISTS (SELECT 1 FROM metric_kind k WHERE k.name = NEW.name AND k.position IS NULL);
END;

CREATE TRIGGER metric_delete INSTEAD OF DELETE ON metric
BEGIN
    UPDATE metric_slot SET value = NULL WHERE run_id = OLD.run_id AND name = OLD.name;
    DELETE FROM user_metric WHERE run_id = OLD.run_id AND name = OLD.name;
END;

-- An UPDATE of a row's run, name or unit moves the row, as a DELETE of the old row and an INSERT
-- of the new would (through the same checks); one of its value alone sets it in place.
CREATE TRIGGER metric_move INSTEAD OF UPDATE ON metric
  WHEN NEW.run_id IS NOT OLD.run_id OR NEW.name IS NOT OLD.name OR NEW.unit IS NOT OLD.unit
BEGIN
    DELETE FROM metric WHERE run_id = OLD.run_id AND name = OLD.name;
    INSERT INTO metric (run_id, name, value, unit) VALUES (NEW.run_id, NEW.name, NEW.value, NEW.unit);
END;

CREATE TRIGGER metric_update INSTEAD OF UPDATE ON metric
  WHEN NEW.run_id IS OLD.run_id AND NEW.name IS OLD.name AND NEW.unit IS OLD.unit
BEGIN
    SELECT RAISE(ABORT, 'metric: a value of NULL (delete the row instead)') WHERE NEW.value IS NULL;
    UPDATE metric_slot SET value = NEW.value WHERE run_id = OLD.run_id AND name = OLD.name;
    UPDATE user_metric SET value = NEW.value WHERE run_id = OLD.run_id AND name = OLD.name;
END;
-- The views that read the metric table, again: run_overview and table34 take their columns of
-- run_metric (one row a run, no grouping of its metric rows); the others as they were.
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
       m.max_cg_displacement,
       m.max_stroke,
       m.max_tire_force,
       m.system_energy,
       m.strut_energy,
       m.max_strut_force,
       m.strut_efficiency,
       m.load_factor,
       m.energy_residual
  FROM run r
  JOIN gear g              ON g.gear_id = r.gear_id
  JOIN condition k         ON k.condition_id = r.condition_id
  JOIN source s            ON s.source_id = r.source_id
  LEFT JOIN campaign c     ON c.campaign_id = r.campaign_id
  LEFT JOIN run_metric m   ON m.run_id = r.run_id;

CREATE VIEW failed_runs AS
SELECT run_id, campaign, gear, source, sink_speed, lift_ratio, started_at, message
  FROM run_overview
 WHERE status = 'failed';

CREATE VIEW metric_overview AS
SELECT m.run_id, o.campaign, o.gear, o.source, o.source_kind, o.sink_speed, o.lift_ratio,
       m.name AS metric, m.value, m.unit
  FROM metric m
  JOIN run_overview o ON o.run_id = m.run_id;

CREATE VIEW table34 AS
SELECT r.campaign_id, c.name AS campaign, r.condition_id, k.sink_speed, k.lift_ratio,
       s.name AS source, s.kind AS source_kind, s.label AS source_label, r.run_id, g.name AS gear,
       m.max_cg_displacement, m.max_stroke, m.max_tire_force, m.system_energy, m.strut_energy,
       r.gear_id, r.source_id
  FROM run r
  JOIN gear g            ON g.gear_id = r.gear_id
  JOIN condition k       ON k.condition_id = r.condition_id
  JOIN source s          ON s.source_id = r.source_id
  LEFT JOIN campaign c   ON c.campaign_id = r.campaign_id
  LEFT JOIN run_metric m ON m.run_id = r.run_id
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
