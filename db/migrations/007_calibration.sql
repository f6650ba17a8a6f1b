-- droptest results store, schema version 7: calibrations against measured figures
-- (docs/calibration.md). A calibration is data like a run: where it started, how it searched,
-- what it found and how sure it is; the calibrated gear is a gear row whose origin says so.
CREATE TABLE calibration (
    calibration_id     INTEGER PRIMARY KEY,
    campaign_id        INTEGER REFERENCES campaign (campaign_id) ON DELETE CASCADE,
    name               TEXT NOT NULL,
    model              TEXT NOT NULL,          -- the model calibrated: theoretical, rig, ...
    method             TEXT NOT NULL,          -- NLopt's method: bobyqa, neldermead, ...
    gear_id            INTEGER NOT NULL REFERENCES gear (gear_id),  -- the starting gear
    calibrated_gear_id INTEGER REFERENCES gear (gear_id),           -- NULL when it failed
    status             TEXT NOT NULL
                       CHECK (status IN ('converged', 'budget', 'stopped', 'failed')),
    message            TEXT NOT NULL,
    evaluations        INTEGER NOT NULL CHECK (evaluations >= 0),   -- of the search
    max_evaluations    INTEGER NOT NULL CHECK (max_evaluations > 0),
    start_objective    REAL,                   -- sum of w ((computed - measured) / measured)^2
    final_objective    REAL,
    started_at         TEXT NOT NULL,
    wall_time          REAL CHECK (wall_time >= 0)                  -- s
) STRICT;
CREATE INDEX calibration_by_campaign ON calibration (campaign_id);

-- The freed parameters, by their gear-file path, in their SI unit.
CREATE TABLE calibration_parameter (
    calibration_id INTEGER NOT NULL REFERENCES calibration (calibration_id) ON DELETE CASCADE,
    position       INTEGER NOT NULL CHECK (position >= 0),
    path           TEXT NOT NULL,
    lower          REAL NOT NULL,
    upper          REAL NOT NULL CHECK (upper > lower),
    start          REAL NOT NULL,
    final          REAL,
    PRIMARY KEY (calibration_id, position)
) STRICT, WITHOUT ROWID;

-- The objective at every evaluation of the search, with the parameters there (a JSON array
-- in the order of calibration_parameter).
CREATE TABLE calibration_iteration (
    calibration_id INTEGER NOT NULL REFERENCES calibration (calibration_id) ON DELETE CASCADE,
    evaluation     INTEGER NOT NULL CHECK (evaluation >= 1),
    objective      REAL NOT NULL,
    parameters     TEXT NOT NULL CHECK (json_valid(parameters)),
    PRIMARY KEY (calibration_id, evaluation)
) STRICT, WITHOUT ROWID;

-- Every matched figure at the optimum: measured, computed by the calibrated gear, its weight
-- and |computed - measured| / |measured|.
CREATE TABLE calibration_residual (
    calibration_id INTEGER NOT NULL REFERENCES calibration (calibration_id) ON DELETE CASCADE,
    condition_id   INTEGER NOT NULL REFERENCES condition (condition_id),
    metric         TEXT NOT NULL,
    measured       REAL NOT NULL,
    computed       REAL,
    weight         REAL NOT NULL CHECK (weight >= 0),
    relative_error REAL,
    PRIMARY KEY (calibration_id, condition_id, metric)
) STRICT, WITHOUT ROWID;

-- d figure / d parameter at the optimum (central differences, SI per SI), and the elasticity
-- (d figure / figure) / (d parameter / parameter), which compares parameters of any unit.
CREATE TABLE calibration_sensitivity (
    calibration_id INTEGER NOT NULL REFERENCES calibration (calibration_id) ON DELETE CASCADE,
    condition_id   INTEGER NOT NULL REFERENCES condition (condition_id),
    metric         TEXT NOT NULL,
    parameter      TEXT NOT NULL,
    derivative     REAL NOT NULL,
    elasticity     REAL,
    PRIMARY KEY (calibration_id, condition_id, metric, parameter)
) STRICT, WITHOUT ROWID;

-- An orifice design (docs/calibration.md): the main (and rebound) orifice chosen to maximise
-- the strut efficiency or to minimise the peak load over a set of conditions, within the
-- stroke, load-factor and rebound limits. Margins are limit minus value (>= 0 within).
CREATE TABLE orifice_design (
    design_id              INTEGER PRIMARY KEY,
    campaign_id            INTEGER REFERENCES campaign (campaign_id) ON DELETE CASCADE,
    name                   TEXT NOT NULL,
    goal                   TEXT NOT NULL CHECK (goal IN ('efficiency', 'peak-load')),
    gear_id                INTEGER NOT NULL REFERENCES gear (gear_id),  -- the starting gear
    designed_gear_id       INTEGER REFERENCES gear (gear_id),  -- NULL: no feasible design
    feasible               INTEGER NOT NULL CHECK (feasible IN (0, 1)),
    converged              INTEGER NOT NULL CHECK (converged IN (0, 1)),
    stopped                INTEGER NOT NULL DEFAULT 0 CHECK (stopped IN (0, 1)),  -- interrupted
    message                TEXT NOT NULL,
    evaluations            INTEGER NOT NULL CHECK (evaluations >= 0),
    start_objective        REAL,  -- mean strut efficiency, or largest load factor
    final_objective        REAL,
    stroke_limit           REAL NOT NULL,  -- m, at the highest sink speed
    load_factor_limit      REAL,           -- NULL: none
    rebound_limit          REAL,           -- NULL: none
    start_stroke_margin    REAL,           -- m
    start_load_factor_margin REAL,
    start_rebound_margin   REAL,
    stroke_margin          REAL,           -- m, of the design
    load_factor_margin     REAL,
    rebound_margin         REAL,
    started_at             TEXT NOT NULL,
    wall_time              REAL CHECK (wall_time >= 0)  -- s
) STRICT;
