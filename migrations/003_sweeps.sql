-- Sweeps and preemptive-replacement studies (issue 7). A sweep or a study is computed on a worker
-- item by item (a sweep's cells in index order, a study's thresholds in order) from its frozen run
-- snapshot and its spec; items are committed in batches with items_done in one transaction, so
-- that a restart resumes after the last committed item. Applied in one transaction by
-- server/store.c.

CREATE TABLE sweeps (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    -- the base run, frozen (api/run_json.h), and the sweep's own members (api/sweep_json.h)
    snapshot TEXT NOT NULL,
    spec TEXT NOT NULL,
    items_total INTEGER NOT NULL,
    items_done INTEGER NOT NULL DEFAULT 0,
    -- the ratio bounds (a JSON array) once computed, when asked for
    bounds TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    error TEXT,
    compute_s REAL NOT NULL DEFAULT 0,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    started_at TEXT,
    finished_at TEXT
);
CREATE INDEX sweeps_team ON sweeps (team_id, id);
CREATE INDEX sweeps_status ON sweeps (status, id);

CREATE TABLE sweep_cells (
    id INTEGER PRIMARY KEY,
    sweep_id INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    body TEXT NOT NULL,
    UNIQUE (sweep_id, idx)
);

CREATE TABLE replace_studies (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    snapshot TEXT NOT NULL,
    spec TEXT NOT NULL,
    items_total INTEGER NOT NULL,
    items_done INTEGER NOT NULL DEFAULT 0,
    bounds TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    error TEXT,
    compute_s REAL NOT NULL DEFAULT 0,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    started_at TEXT,
    finished_at TEXT
);
CREATE INDEX replace_studies_team ON replace_studies (team_id, id);
CREATE INDEX replace_studies_status ON replace_studies (status, id);

CREATE TABLE replace_rows (
    id INTEGER PRIMARY KEY,
    study_id INTEGER NOT NULL REFERENCES replace_studies(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    body TEXT NOT NULL,
    UNIQUE (study_id, idx)
);
