-- Devices, their calibration runs, and everything a run was computed from.
CREATE TABLE devices (
  serial          TEXT PRIMARY KEY,
  created_at      REAL NOT NULL,
  released_run_id INTEGER REFERENCES runs (run_id)
);

CREATE TABLE runs (
  run_id         INTEGER PRIMARY KEY AUTOINCREMENT,
  device         TEXT NOT NULL REFERENCES devices (serial),
  kind           TEXT NOT NULL,
  mode           TEXT NOT NULL,
  content_sha256 TEXT NOT NULL,
  recorded_at    REAL NOT NULL,
  uploaded_at    REAL NOT NULL,
  status         TEXT NOT NULL CHECK (status IN ('accepted', 'rejected')),
  reject_reason  TEXT,
  operator       TEXT NOT NULL DEFAULT '',
  rig            TEXT NOT NULL DEFAULT '',
  notes          TEXT NOT NULL DEFAULT '',
  inputs         TEXT NOT NULL,
  UNIQUE (device, content_sha256)
);
CREATE INDEX runs_by_device_time ON runs (device, recorded_at DESC, run_id DESC);

CREATE TABLE calibrations (
  run_id   INTEGER PRIMARY KEY REFERENCES runs (run_id),
  document TEXT NOT NULL
);

CREATE TABLE positions (
  run_id      INTEGER NOT NULL REFERENCES runs (run_id),
  position    INTEGER NOT NULL,
  file        TEXT NOT NULL,
  orientation TEXT NOT NULL,
  samples     INTEGER NOT NULL,
  statistics  TEXT NOT NULL,
  PRIMARY KEY (run_id, position)
);

CREATE TABLE raw_files (
  run_id INTEGER NOT NULL REFERENCES runs (run_id),
  name   TEXT NOT NULL,
  size   INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  zlib   BLOB NOT NULL
);
CREATE INDEX raw_files_by_run ON raw_files (run_id);
