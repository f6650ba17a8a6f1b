SELECT criterion, sum(passed) AS passed, count(*) - sum(passed) AS failed
  FROM verdict_overview
 GROUP BY criterion;
