SELECT h.run_id, h.samples, h.rate, json_array_length(h.channels) AS channels,
       json_extract(h.channels, '$[2].name') AS channel_2,
       length(substr(h.data, 1 + 8 * h.samples * 2, 8 * h.samples)) / 8 AS values_stored
  FROM history h
 ORDER BY h.run_id;
