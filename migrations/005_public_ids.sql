-- Issue 15. Unguessable public ids: every resource gets `public_id`, the id the API shows and
-- takes. New rows get a kind prefix and 22 random base64url characters (128 bits from the
-- CSPRNG, server/ids.c); rows made before this migration keep the id they were known by
-- ("run_42"), so links and scripts that hold one still work. The integer `id` stays the internal
-- key (foreign keys, ordering) and is never shown.
--
-- Also: a run's owner chooses whether other teams may read its frozen inputs (share_snapshot);
-- banks can be cancelled (the table is rebuilt for its status constraint; nothing refers to
-- banks by foreign key); a one-row table that /healthz writes to find out whether the store
-- takes writes again after a failure.

ALTER TABLE teams ADD COLUMN public_id TEXT;
UPDATE teams SET public_id = 'team_' || id;
CREATE UNIQUE INDEX teams_public ON teams (public_id);

ALTER TABLE vehicles ADD COLUMN public_id TEXT;
UPDATE vehicles SET public_id = 'veh_' || id;
CREATE UNIQUE INDEX vehicles_public ON vehicles (public_id);

ALTER TABLE prices ADD COLUMN public_id TEXT;
UPDATE prices SET public_id = 'prc_' || id;
CREATE UNIQUE INDEX prices_public ON prices (public_id);

ALTER TABLE cycles ADD COLUMN public_id TEXT;
UPDATE cycles SET public_id = 'cyc_' || id;
CREATE UNIQUE INDEX cycles_public ON cycles (public_id);

ALTER TABLE runs ADD COLUMN public_id TEXT;
UPDATE runs SET public_id = 'run_' || id;
CREATE UNIQUE INDEX runs_public ON runs (public_id);
ALTER TABLE runs ADD COLUMN share_snapshot INTEGER NOT NULL DEFAULT 0;

ALTER TABLE sweeps ADD COLUMN public_id TEXT;
UPDATE sweeps SET public_id = 'swp_' || id;
CREATE UNIQUE INDEX sweeps_public ON sweeps (public_id);

ALTER TABLE replace_studies ADD COLUMN public_id TEXT;
UPDATE replace_studies SET public_id = 'rps_' || id;
CREATE UNIQUE INDEX replace_studies_public ON replace_studies (public_id);

CREATE TABLE banks_new (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    params TEXT NOT NULL,
    body TEXT,
    error TEXT,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    finished_at TEXT,
    public_id TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0
);
INSERT INTO banks_new (id, team_id, name, status, params, body, error, created_at, finished_at,
                       public_id)
    SELECT id, team_id, name, status, params, body, error, created_at, finished_at,
           'bank_' || id
    FROM banks ORDER BY id;
DROP TABLE banks;
ALTER TABLE banks_new RENAME TO banks;
CREATE INDEX banks_team ON banks (team_id, id);
CREATE INDEX banks_status ON banks (status, id);
CREATE UNIQUE INDEX banks_public ON banks (public_id);

CREATE TABLE store_probe (
    id INTEGER PRIMARY KEY,
    at TEXT
);
INSERT INTO store_probe (id, at) VALUES (1, NULL);
