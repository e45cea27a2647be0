-- Each run of the daemon (its boot id) and the last time it proved the store writable: GET
-- /healthz writes this row (at most every 2 s), so that a store that takes no write (a full disk,
-- an I/O error) makes the daemon unhealthy instead of "ok" while every job's write fails.
CREATE TABLE daemon_runs (
  boot_id    TEXT PRIMARY KEY,
  started_at REAL NOT NULL,
  written_at REAL NOT NULL
);
