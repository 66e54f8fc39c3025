-- API keys (only a hash of each secret) and the audit trail of who did what.
CREATE TABLE api_keys (
  key_id        TEXT PRIMARY KEY,
  name          TEXT NOT NULL,
  scope         TEXT NOT NULL CHECK (scope IN ('read', 'write', 'admin')),
  secret_sha256 TEXT NOT NULL,
  created_at    REAL NOT NULL,
  revoked_at    REAL
);

CREATE TABLE audit (
  id      INTEGER PRIMARY KEY AUTOINCREMENT,
  at      REAL NOT NULL,
  actor   TEXT NOT NULL,
  action  TEXT NOT NULL,
  device  TEXT,
  run_id  INTEGER,
  detail  TEXT NOT NULL DEFAULT ''
);
CREATE INDEX audit_by_device ON audit (device, at);
