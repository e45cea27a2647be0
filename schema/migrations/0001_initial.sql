-- The study's store: sweeps of points, the jobs that compute them, each try, and the results.
-- Applied once, in order, by orchestrator/store/Migrations.cpp, which records it in
-- schema_migrations. Times are seconds since the Unix epoch (REAL).

CREATE TABLE sweeps (
  id          INTEGER PRIMARY KEY,
  name        TEXT    NOT NULL,
  request     TEXT    NOT NULL,               -- the submitted sweep, canonical JSON
  priority    INTEGER NOT NULL DEFAULT 0,
  created_at  REAL    NOT NULL
);

-- One row per point (a canonical spec); sweeps share points through sweep_jobs.
CREATE TABLE jobs (
  id              INTEGER PRIMARY KEY,
  spec_hash       TEXT    NOT NULL UNIQUE,    -- FNV-1a 64 of the canonical spec
  spec            TEXT    NOT NULL,           -- the canonical spec
  D_over_dp       REAL    NOT NULL,
  mu_s            REAL    NOT NULL,
  e               REAL    NOT NULL,
  Lx_mm           REAL    NOT NULL,
  packing_seed    INTEGER NOT NULL,
  state           TEXT    NOT NULL CHECK (state IN ('queued', 'running', 'done', 'failed', 'lost', 'cancelled')),
  priority        INTEGER NOT NULL DEFAULT 0,
  created_at      REAL    NOT NULL,
  planned_particle_steps REAL NOT NULL,
  lease_owner     TEXT,                       -- the worker running it
  lease_expires_at REAL,
  boot_id         TEXT,                       -- the daemon run that leased it
  heartbeat_at    REAL,
  progress        TEXT,                       -- the last JobProgress, JSON
  sim_time_s      REAL,                       -- simulated time of the last checkpoint
  checkpoint_path TEXT,                       -- relative to the data directory
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  fresh_requested INTEGER NOT NULL DEFAULT 0, -- the next run ignores the checkpoint
  error           TEXT,
  finished_at     REAL
);
CREATE INDEX jobs_claim ON jobs (state, priority DESC, id);
CREATE INDEX jobs_axes ON jobs (D_over_dp, mu_s, e, Lx_mm);

CREATE TABLE sweep_jobs (
  sweep_id INTEGER NOT NULL REFERENCES sweeps (id),
  job_id   INTEGER NOT NULL REFERENCES jobs (id),
  PRIMARY KEY (sweep_id, job_id)
);
CREATE INDEX sweep_jobs_job ON sweep_jobs (job_id);

CREATE TABLE attempts (
  id          INTEGER PRIMARY KEY,
  job_id      INTEGER NOT NULL REFERENCES jobs (id),
  worker      TEXT    NOT NULL,
  boot_id     TEXT    NOT NULL,
  started_at  REAL    NOT NULL,
  ended_at    REAL,
  outcome     TEXT CHECK (outcome IN ('done', 'failed', 'stopped', 'cancelled', 'lost')),
  sim_time_s  REAL,
  error       TEXT
);
CREATE INDEX attempts_job ON attempts (job_id);

-- The scalar figures of a finished job, for the diagram; the documents are files.
CREATE TABLE results (
  job_id          INTEGER PRIMARY KEY REFERENCES jobs (id),
  state           TEXT    NOT NULL CHECK (state IN ('clogged', 'intermittent', 'continuous', 'undecided')),
  alpha           REAL,
  alpha_lo        REAL,
  alpha_hi        REAL,
  n_clogs         INTEGER NOT NULL,
  n_exits         INTEGER NOT NULL,
  mean_avalanche  REAL,
  Fr_m            REAL,
  Q_mean_kg_per_s REAL,
  t_end_s         REAL    NOT NULL,
  result_path     TEXT    NOT NULL,           -- relative to the data directory
  result_hash     TEXT    NOT NULL,           -- FNV-1a 64 of the file
  series_path     TEXT    NOT NULL,
  series_hash     TEXT    NOT NULL,
  stored_at       REAL    NOT NULL
);
CREATE INDEX results_state ON results (state);
