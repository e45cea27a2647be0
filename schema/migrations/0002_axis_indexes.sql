-- The phase diagram fixes two of the four axes and spans the other two: an index per axis lets
-- SQLite start from the fixed axis with the fewest jobs instead of scanning every job.
CREATE INDEX jobs_mu_s ON jobs (mu_s);
CREATE INDEX jobs_e ON jobs (e);
CREATE INDEX jobs_Lx_mm ON jobs (Lx_mm);
