-- droptest results store, schema version 8: the bench. A drop test carried out on a bench
-- (docs/bench.md), every step of its procedure, and every command and reading of the bench
-- logged with the step it belongs to; the drops themselves are runs of a 'bench' source.

-- A bench: its driver and settings (limits, imperfections and faults of a virtual rig, the
-- file of a replay) as canonical JSON (SI units) and that JSON's SHA-256.
CREATE TABLE bench (
    bench_id     INTEGER PRIMARY KEY,
    name         TEXT NOT NULL,
    driver       TEXT NOT NULL,            -- 'sim', 'replay', a rig controller's
    content_hash TEXT NOT NULL UNIQUE CHECK (length(content_hash) = 64),
    parameters   TEXT NOT NULL CHECK (json_valid(parameters))
) STRICT;

-- A drop test: the procedure of Fig. 6 carried out for one gear at one condition. `run_id` is
-- its last drop: the accepted one when it passed.
CREATE TABLE bench_test (
    test_id      INTEGER PRIMARY KEY,
    campaign_id  INTEGER REFERENCES campaign (campaign_id) ON DELETE CASCADE,
    bench_id     INTEGER NOT NULL REFERENCES bench (bench_id),
    gear_id      INTEGER NOT NULL REFERENCES gear (gear_id),
    condition_id INTEGER NOT NULL REFERENCES condition (condition_id),
    label        TEXT,
    plan_key     TEXT,
    status       TEXT NOT NULL DEFAULT 'running'
                 CHECK (status IN ('running', 'passed', 'failed', 'error', 'interrupted')),
    message      TEXT,                     -- why it failed, erred or was interrupted
    run_id       INTEGER REFERENCES run (run_id) ON DELETE SET NULL,
    started_at   TEXT NOT NULL,
    ended_at     TEXT,
    CHECK (status IN ('running', 'passed') OR message IS NOT NULL)
) STRICT;
CREATE INDEX bench_test_by_campaign ON bench_test (campaign_id, plan_key);

-- A step of a test's procedure, in the order it was taken: 'weigh', 'raise', 'drop',
-- 'check_force', ...; a repeated step is a new row with the next attempt. value and
-- limit_value are what the step checked, in unit.
CREATE TABLE bench_step (
    step_id     INTEGER PRIMARY KEY,
    test_id     INTEGER NOT NULL REFERENCES bench_test (test_id) ON DELETE CASCADE,
    position    INTEGER NOT NULL CHECK (position >= 1),
    name        TEXT NOT NULL,
    attempt     INTEGER NOT NULL DEFAULT 1 CHECK (attempt >= 1),
    status      TEXT NOT NULL CHECK (status IN ('ok', 'failed', 'repeat', 'skipped')),
    message     TEXT,
    value       REAL,
    limit_value REAL,
    unit        TEXT,
    run_id      INTEGER REFERENCES run (run_id) ON DELETE SET NULL,  -- the drop it made
    ended_at    TEXT NOT NULL,
    UNIQUE (test_id, position)
) STRICT;
CREATE INDEX bench_step_by_run ON bench_step (run_id) WHERE run_id IS NOT NULL;

-- Every command sent to the bench and every reading taken, in order, on the bench's clock;
-- value in unit (SI), NULL for none. A refused command is here with why.
CREATE TABLE bench_log (
    test_id    INTEGER NOT NULL REFERENCES bench_test (test_id) ON DELETE CASCADE,
    seq        INTEGER NOT NULL CHECK (seq >= 1),
    step_id    INTEGER REFERENCES bench_step (step_id) ON DELETE CASCADE,
    bench_time REAL NOT NULL,              -- s
    kind       TEXT NOT NULL CHECK (kind IN ('command', 'reading')),
    operation  TEXT NOT NULL,
    value      REAL,
    unit       TEXT NOT NULL,
    status     TEXT NOT NULL CHECK (status IN ('ok', 'refused', 'fault', 'timeout', 'stopped')),
    message    TEXT,
    PRIMARY KEY (test_id, seq)
) STRICT, WITHOUT ROWID;
CREATE INDEX bench_log_by_step ON bench_log (step_id);

-- Each test with its bench, gear, condition, its number of drops and of failed steps.
CREATE VIEW bench_test_overview AS
SELECT t.test_id, t.campaign_id, c.name AS campaign, b.name AS bench, b.driver, g.name AS gear,
       k.sink_speed, k.lift_ratio, k.release_height, t.label, t.status, t.message,
       (SELECT count(*) FROM bench_step s WHERE s.test_id = t.test_id AND s.name = 'drop')
           AS drops,
       (SELECT count(*) FROM bench_step s WHERE s.test_id = t.test_id
                                             AND s.status IN ('failed', 'repeat'))
           AS steps_not_ok,
       t.run_id, t.started_at, t.ended_at
  FROM bench_test t
  JOIN bench b          ON b.bench_id = t.bench_id
  JOIN gear g           ON g.gear_id = t.gear_id
  JOIN condition k      ON k.condition_id = t.condition_id
  LEFT JOIN campaign c  ON c.campaign_id = t.campaign_id;
