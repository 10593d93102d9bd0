-- Issue 12. Sweeps and replacement studies had two tables of the same shape (and two of items):
-- one table `studies` now holds both, told apart by `kind`, and one `study_items` their items.
-- Rows move with everything they had: public ids (old ones such as 'swp_1' and 'rps_1' too),
-- status, progress, items. Sweeps keep their row ids; replacement studies are numbered after
-- them in their old order (row ids are internal: never shown, only ordering within a kind).

CREATE TABLE studies (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    kind TEXT NOT NULL CHECK (kind IN ('sweep', 'replace')),
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    -- the base run, frozen (api/run_json.h), and the study's own members (api/sweep_json.h)
    snapshot TEXT NOT NULL,
    spec TEXT NOT NULL,
    items_total INTEGER NOT NULL,
    items_done INTEGER NOT NULL DEFAULT 0,
    -- a sweep's ratio bounds (a JSON array) once computed, when asked for
    bounds TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    error TEXT,
    compute_s REAL NOT NULL DEFAULT 0,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    started_at TEXT,
    finished_at TEXT,
    base TEXT,
    public_id TEXT
);

CREATE TABLE study_items (
    id INTEGER PRIMARY KEY,
    study_id INTEGER NOT NULL REFERENCES studies(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    body TEXT NOT NULL,
    UNIQUE (study_id, idx)
);

INSERT INTO studies (id, kind, team_id, name, status, snapshot, spec, items_total, items_done,
                     bounds, cancel_requested, error, compute_s, created_at, started_at,
                     finished_at, base, public_id)
    SELECT id, 'sweep', team_id, name, status, snapshot, spec, items_total, items_done, bounds,
           cancel_requested, error, compute_s, created_at, started_at, finished_at, base,
           public_id
    FROM sweeps ORDER BY id;
INSERT INTO study_items (study_id, idx, body)
    SELECT sweep_id, idx, body FROM sweep_cells ORDER BY sweep_id, idx;

CREATE TEMP TABLE replace_ids AS
    SELECT id AS old_id, id + (SELECT COALESCE(MAX(id), 0) FROM sweeps) AS new_id
    FROM replace_studies;
INSERT INTO studies (id, kind, team_id, name, status, snapshot, spec, items_total, items_done,
                     bounds, cancel_requested, error, compute_s, created_at, started_at,
                     finished_at, base, public_id)
    SELECT m.new_id, 'replace', r.team_id, r.name, r.status, r.snapshot, r.spec, r.items_total,
           r.items_done, r.bounds, r.cancel_requested, r.error, r.compute_s, r.created_at,
           r.started_at, r.finished_at, r.base, r.public_id
    FROM replace_studies r JOIN replace_ids m ON m.old_id = r.id ORDER BY r.id;
INSERT INTO study_items (study_id, idx, body)
    SELECT m.new_id, x.idx, x.body FROM replace_rows x JOIN replace_ids m ON m.old_id = x.study_id
    ORDER BY m.new_id, x.idx;
DROP TABLE replace_ids;

DROP TABLE sweep_cells;
DROP TABLE replace_rows;
DROP TABLE sweeps;
DROP TABLE replace_studies;

CREATE INDEX studies_team ON studies (kind, team_id, id);
CREATE INDEX studies_status ON studies (kind, status, id);
CREATE UNIQUE INDEX studies_public ON studies (public_id);
