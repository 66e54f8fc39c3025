-- Raw files are zlib streams already: TOAST's own compression (pglz) of them only
-- spends CPU on every upload. EXTERNAL keeps them out of line, uncompressed.
ALTER TABLE raw_files ALTER COLUMN zlib SET STORAGE EXTERNAL;
