-- A study point is its four axes under one setup: the canonical spec without the axes and the
-- seeds (engine/experiment/JobSpec.hpp, study_setup). Each setup is stored once; each job names
-- its own, and the phase diagram and the Froude fit pool only the jobs of one setup. The jobs
-- stored before this migration get theirs when the daemon opens the store
-- (JobQueue::backfillStudySetups), since the hash is computed by the engine, not by SQL.
CREATE TABLE study_setups (
  hash  TEXT PRIMARY KEY,                     -- FNV-1a 64 of the setup's canonical text
  setup TEXT NOT NULL                         -- the setup, canonical JSON
);
ALTER TABLE jobs ADD COLUMN study_setup_hash TEXT REFERENCES study_setups (hash);
CREATE INDEX jobs_study_setup ON jobs (study_setup_hash);
