SELECT count(*) FROM run; DELETE FROM run;
