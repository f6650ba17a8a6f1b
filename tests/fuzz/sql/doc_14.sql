SELECT g.gear_id, g.name, json_extract(g.parameters, '$.strut.air.volume') AS air_volume_m3,
       count(r.run_id) AS runs
  FROM gear g LEFT JOIN run r USING (gear_id)
 GROUP BY g.gear_id;
