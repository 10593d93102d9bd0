-- Days as a rowid table with a unique (run_id, day) index instead of a WITHOUT ROWID table: the
-- rows are large (a day object is about 1.2 kB, a kept profile several kB), which a WITHOUT ROWID
-- b-tree handles badly (few rows per page, overflow chains, splits on every batch). Appending to
-- a rowid table and to a small index makes a batch commit about five times cheaper, which is most
-- of the service's overhead over the bare CLI on cheap days. Applied in one transaction by
-- server/store.c; existing days are kept.

CREATE TABLE days_new (
    id INTEGER PRIMARY KEY,
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    day INTEGER NOT NULL,
    body TEXT NOT NULL,
    profile TEXT,
    UNIQUE (run_id, day)
);
INSERT INTO days_new (run_id, day, body, profile)
    SELECT run_id, day, body, profile FROM days ORDER BY run_id, day;
DROP TABLE days;
ALTER TABLE days_new RENAME TO days;
