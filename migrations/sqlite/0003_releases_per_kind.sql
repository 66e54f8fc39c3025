-- A device has one released run per kind of run: its accelerometer comes from a
-- six-position run, its gyroscope scale factor and misalignment from a rate-table
-- run, its noise figures from an Allan run, each released on its own.
-- devices.released_run_id is no longer written (SQLite cannot drop a column that
-- has a foreign key); its releases move here.
CREATE TABLE releases (
  device TEXT NOT NULL REFERENCES devices (serial),
  kind   TEXT NOT NULL,
  run_id INTEGER NOT NULL UNIQUE REFERENCES runs (run_id),
  PRIMARY KEY (device, kind)
);

INSERT INTO releases (device, kind, run_id)
  SELECT d.serial, r.kind, r.run_id FROM devices d JOIN runs r ON r.run_id = d.released_run_id;
UPDATE devices SET released_run_id = NULL;

CREATE INDEX runs_by_device_kind_time ON runs (device, kind, recorded_at DESC, run_id DESC);
