-- droptest results store, schema version 1: what is run, on what, and what came out.
-- SI units in every REAL column; the unit is named in a comment or beside the value.
-- Times are ISO 8601 UTC text ('2026-12-12T16:41:38Z').

-- A campaign: one execution of a campaign script (or of a lone command).
CREATE TABLE campaign (
    campaign_id      INTEGER PRIMARY KEY,
    name             TEXT NOT NULL,
    script           TEXT,                 -- the script's text, as run
    script_sha256    TEXT CHECK (script_sha256 IS NULL OR length(script_sha256) = 64),
    started_at       TEXT NOT NULL,
    ended_at         TEXT,
    status           TEXT NOT NULL DEFAULT 'running'
                     CHECK (status IN ('running', 'completed', 'failed', 'interrupted')),
    message          TEXT,                 -- why it failed or was interrupted
    droptest_version TEXT NOT NULL,
    host             TEXT NOT NULL
) STRICT;
CREATE INDEX campaign_by_name ON campaign (name, started_at);

-- A gear: its full parameter set as canonical JSON (SI units) and that JSON's SHA-256, so that
-- an edited gear is a new row and an unchanged one is found again.
CREATE TABLE gear (
    gear_id      INTEGER PRIMARY KEY,
    name         TEXT NOT NULL,
    content_hash TEXT NOT NULL UNIQUE CHECK (length(content_hash) = 64),
    parameters   TEXT NOT NULL CHECK (json_valid(parameters)),
    origin       TEXT                      -- the file it was read from, or what derived it
) STRICT;
CREATE INDEX gear_by_name ON gear (name);

-- A drop condition: a value, shared by every run made at it.
CREATE TABLE condition (
    condition_id     INTEGER PRIMARY KEY,
    sink_speed       REAL NOT NULL CHECK (sink_speed >= 0),            -- m/s at contact
    lift_ratio       REAL NOT NULL CHECK (lift_ratio BETWEEN 0 AND 1), -- N = L / W
    release_height   REAL NOT NULL CHECK (release_height >= 0),        -- m above contact
    drop_mass        REAL NOT NULL CHECK (drop_mass > 0),              -- kg
    attitude         REAL NOT NULL DEFAULT 0,                          -- rad, 0: level
    horizontal_speed REAL NOT NULL DEFAULT 0 CHECK (horizontal_speed >= 0), -- m/s
    UNIQUE (sink_speed, lift_ratio, release_height, drop_mass, attitude, horizontal_speed)
) STRICT;

-- Where a run's figures come from: a model, a bench driver, measured data typed in or
-- imported, or a published reference. `label` is what a report prints for it.
CREATE TABLE source (
    source_id INTEGER PRIMARY KEY,
    name      TEXT NOT NULL UNIQUE,
    kind      TEXT NOT NULL CHECK (kind IN ('model', 'bench', 'measured', 'reference')),
    label     TEXT NOT NULL
) STRICT;
INSERT INTO source (name, kind, label) VALUES
    ('theoretical', 'model', 'Theoretical simulation'),
    ('reduced-mass', 'model', 'Reduced-mass drop'),
    ('rig', 'model', 'Drop simulation'),
    ('measured', 'measured', 'Drop test');

-- A run: one drop by one source, of one gear at one condition. A failed run is kept with its
-- reason; its metrics and history are absent.
CREATE TABLE run (
    run_id           INTEGER PRIMARY KEY,
    campaign_id      INTEGER REFERENCES campaign (campaign_id) ON DELETE CASCADE,
    gear_id          INTEGER NOT NULL REFERENCES gear (gear_id),
    condition_id     INTEGER NOT NULL REFERENCES condition (condition_id),
    source_id        INTEGER NOT NULL REFERENCES source (source_id),
    label            TEXT,                 -- optional name given by the campaign
    status           TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    message          TEXT,                 -- the failure's reason
    started_at       TEXT NOT NULL,
    wall_time        REAL CHECK (wall_time >= 0),  -- s
    rtol             REAL,                 -- solver relative tolerance
    steps            INTEGER,              -- solver statistics, NULL for data not computed here
    rhs_evals        INTEGER,
    jac_evals        INTEGER,
    root_evals       INTEGER,
    restarts         INTEGER,
    error_test_fails INTEGER,
    nonlin_fails     INTEGER,
    CHECK (status = 'ok' OR message IS NOT NULL)
) STRICT;
CREATE INDEX run_by_campaign ON run (campaign_id);
CREATE INDEX run_by_condition ON run (condition_id, source_id);
CREATE INDEX run_by_gear ON run (gear_id);

-- A run's figures, one row each (docs/metrics.md defines them), SI unit beside the value.
CREATE TABLE metric (
    run_id INTEGER NOT NULL REFERENCES run (run_id) ON DELETE CASCADE,
    name   TEXT NOT NULL,
    value  REAL NOT NULL,
    unit   TEXT NOT NULL,
    PRIMARY KEY (run_id, name)
) STRICT, WITHOUT ROWID;
CREATE INDEX metric_by_name ON metric (name, value);

-- A run's time history: one row per channel, its samples as one BLOB of IEEE-754 binary64
-- little-endian values (8 bytes a sample), read back exactly.
CREATE TABLE history (
    run_id  INTEGER PRIMARY KEY REFERENCES run (run_id) ON DELETE CASCADE,
    samples INTEGER NOT NULL CHECK (samples >= 0),
    rate    REAL CHECK (rate > 0)           -- Hz
) STRICT;
CREATE TABLE history_channel (
    channel_id INTEGER PRIMARY KEY,
    run_id     INTEGER NOT NULL REFERENCES history (run_id) ON DELETE CASCADE,
    position   INTEGER NOT NULL CHECK (position >= 0),
    name       TEXT NOT NULL,
    unit       TEXT NOT NULL,
    data       BLOB NOT NULL CHECK (length(data) % 8 = 0),
    UNIQUE (run_id, name),
    UNIQUE (run_id, position)
) STRICT;

-- A comparison: a candidate run's metric against a reference run's, with the relative error
-- as the paper defines it, |candidate - reference| / |reference| (NULL when reference is 0).
CREATE TABLE comparison (
    comparison_id    INTEGER PRIMARY KEY,
    reference_run_id INTEGER NOT NULL REFERENCES run (run_id) ON DELETE CASCADE,
    candidate_run_id INTEGER NOT NULL REFERENCES run (run_id) ON DELETE CASCADE,
    metric           TEXT NOT NULL,
    reference_value  REAL NOT NULL,
    candidate_value  REAL NOT NULL,
    relative_error   REAL CHECK (relative_error IS NULL OR relative_error >= 0),
    UNIQUE (reference_run_id, candidate_run_id, metric)
) STRICT;
CREATE INDEX comparison_by_candidate ON comparison (candidate_run_id);

-- An acceptance criterion: quantity OP limit, declared once by a campaign.
CREATE TABLE criterion (
    criterion_id INTEGER PRIMARY KEY,
    campaign_id  INTEGER REFERENCES campaign (campaign_id) ON DELETE CASCADE,
    name         TEXT NOT NULL,            -- as written: 'max_stroke <= 0.432'
    quantity     TEXT NOT NULL,            -- a metric, or 'error:<metric>' for a comparison
    operator     TEXT NOT NULL CHECK (operator IN ('<', '<=', '>', '>=')),
    limit_value  REAL NOT NULL,
    unit         TEXT NOT NULL,
    UNIQUE (campaign_id, name)
) STRICT;

-- A verdict: a criterion checked on a run, with the value it found.
CREATE TABLE verdict (
    verdict_id   INTEGER PRIMARY KEY,
    criterion_id INTEGER NOT NULL REFERENCES criterion (criterion_id) ON DELETE CASCADE,
    run_id       INTEGER NOT NULL REFERENCES run (run_id) ON DELETE CASCADE,
    value        REAL,                     -- NULL: the quantity was missing, which fails
    passed       INTEGER NOT NULL CHECK (passed IN (0, 1)),
    UNIQUE (criterion_id, run_id)
) STRICT;
CREATE INDEX verdict_by_run ON verdict (run_id);
