-- The checkpoint's FNV-1a 64 beside its path, as the result and series files have, so that the
-- store says which bytes it last recorded (the file may be newer: it is written before its row).
ALTER TABLE jobs ADD COLUMN checkpoint_hash TEXT;
