-- What summaries over many runs (the fleet, drift) read of a calibration document:
-- its product code, verdicts and drift parameters (domain/run_digest.h), a few
-- hundred bytes beside the document's kilobytes. Runs stored before this get theirs
-- when imucald next opens the store (FillDigests): SQL cannot compute them.
ALTER TABLE calibrations ADD COLUMN digest text;
-- Runs still to be given theirs, found without reading the documents; empty once
-- they all have one.
CREATE INDEX calibrations_without_digest ON calibrations (run_id) WHERE digest IS NULL;
