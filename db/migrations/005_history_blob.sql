-- droptest results store, schema version 5: a run's time history in one BLOB.
-- The channels one after the other (channel 0's samples, then channel 1's, ...), each sample
-- an IEEE-754 binary64 little-endian value; `channels` names them, in that order, with their
-- units, as a JSON array of {"name", "unit"}. One row a run instead of one a channel: a
-- campaign stores each run's history with three fewer B-trees to update (docs/performance.md).
-- Channel k of a run: substr(data, 1 + 8 * samples * k, 8 * samples).
ALTER TABLE history ADD COLUMN channels TEXT CHECK (channels IS NULL OR json_valid(channels));
ALTER TABLE history ADD COLUMN data BLOB;

UPDATE history
   SET data = CAST((SELECT group_concat(c.data, '')
                      FROM (SELECT data FROM history_channel
                             WHERE run_id = history.run_id ORDER BY position) AS c) AS BLOB),
       channels = (SELECT json_group_array(json_object('name', c.name, 'unit', c.unit))
                     FROM (SELECT name, unit FROM history_channel
                            WHERE run_id = history.run_id ORDER BY position) AS c);

DROP TABLE history_channel;
