-- Lab records: versioned profiles (tolerances, interval, owner) per device model
-- and per device, and the certificate number each released run gets once.
CREATE TABLE profiles (
  subject    TEXT NOT NULL,     -- 'model:<product code>' or 'device:<serial>'
  version    INTEGER NOT NULL,  -- 1, 2, ...: a change is a new version
  document   TEXT NOT NULL,
  actor      TEXT NOT NULL,
  created_at REAL NOT NULL,
  PRIMARY KEY (subject, version)
);

-- AUTOINCREMENT: a number is never handed out twice, whatever is deleted.
CREATE TABLE certificates (
  number      INTEGER PRIMARY KEY AUTOINCREMENT,
  run_id      INTEGER NOT NULL UNIQUE REFERENCES runs (run_id),
  issued_at   REAL NOT NULL,
  released_by TEXT NOT NULL
);
