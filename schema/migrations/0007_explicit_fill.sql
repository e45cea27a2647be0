-- The growth fill became the default (engine/experiment/JobSpec.hpp): a stored spec, setup or
-- sweep without "fill" was filled by rounds, so it names them now. The hashes leave
-- "fill": "rounds" out, so they stay as stored. A row that is not JSON is left as it is (json_valid
-- first: json_extract would fail the whole migration, and with it the daemon's start).
UPDATE jobs SET spec = json_set(spec, '$.fill', 'rounds')
  WHERE json_valid(spec) AND json_extract(spec, '$.fill') IS NULL;
UPDATE study_setups SET setup = json_set(setup, '$.fill', 'rounds')
  WHERE json_valid(setup) AND json_extract(setup, '$.fill') IS NULL;
UPDATE sweeps SET request = json_set(request, '$.base.fill', 'rounds')
  WHERE json_valid(request) AND json_extract(request, '$.base.fill') IS NULL;
