-- A released run's certificate as first served, in both forms: a record, served as
-- the same bytes every time.
ALTER TABLE certificates ADD COLUMN pdf BLOB;
ALTER TABLE certificates ADD COLUMN html TEXT;
