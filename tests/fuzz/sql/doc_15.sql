SELECT c.campaign_id, c.name, c.status, c.started_at, c.ended_at, count(r.run_id) AS runs,
       sum(r.status = 'failed') AS failed
  FROM campaign c LEFT JOIN run r USING (campaign_id)
 GROUP BY c.campaign_id
 ORDER BY c.started_at DESC;
