-- droptest results store, schema version 6: the drop rig a rig-model run was made on.
-- A rig, like a gear, is its full parameter set as canonical JSON (SI units) and that JSON's
-- SHA-256: an edited rig file is a new row, an unchanged one is found again.
CREATE TABLE rig (
    rig_id       INTEGER PRIMARY KEY,
    name         TEXT NOT NULL,
    content_hash TEXT NOT NULL UNIQUE CHECK (length(content_hash) = 64),
    parameters   TEXT NOT NULL CHECK (json_valid(parameters)),
    origin       TEXT                      -- the file it was read from
) STRICT;
CREATE INDEX rig_by_name ON rig (name);

-- NULL for every run that is not the rig model's (and for all runs stored before version 6).
ALTER TABLE run ADD COLUMN rig_id INTEGER REFERENCES rig (rig_id);
CREATE INDEX run_by_rig ON run (rig_id) WHERE rig_id IS NOT NULL;
