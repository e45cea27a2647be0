-- Every transition of a running job names the attempt that claimed it: the job records its
-- current attempt, and complete / fail / stop / checkpoint / heartbeat change the job only
-- when they come from that attempt, so a stale worker (or a stale batch job) changes nothing.
ALTER TABLE jobs ADD COLUMN attempt_id INTEGER REFERENCES attempts (id);
UPDATE jobs SET attempt_id = (SELECT MAX(id) FROM attempts WHERE attempts.job_id = jobs.id);
-- A job handed back because its directory was busy (an older run still holds it) waits until
-- not_before, doubling with each deferral, instead of being claimed again at once in a loop.
ALTER TABLE jobs ADD COLUMN not_before REAL;
ALTER TABLE jobs ADD COLUMN deferrals INTEGER NOT NULL DEFAULT 0;
