-- droptest results store, schema version 9: compact time histories.
-- `encoding` says how `data` holds the channels: 'f64', as version 5 wrote them (each channel's
-- samples one after the other, IEEE-754 binary64 little-endian: every history stored before
-- this version, read as it is); 'q24', each channel quantised to 2^-24 of its largest magnitude,
-- differenced and written as varints (db/histcodec.h; docs/database.md gives the layout and a
-- reader). Old histories are not rewritten.
ALTER TABLE history ADD COLUMN encoding TEXT NOT NULL DEFAULT 'f64'
    CHECK (encoding IN ('f64', 'q24'));
