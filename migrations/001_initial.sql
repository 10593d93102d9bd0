-- The service's first schema (issue 5). Applied by server/store.c inside one transaction, after
-- which PRAGMA user_version is set to 1. Timestamps are UTC ISO 8601 text; JSON columns hold
-- the exact objects the API serves (reals with 17 significant digits, so they read back
-- bit-exact). Doubles a resumed run depends on (the carry state, the summary accumulators) are
-- 8-byte blobs, never text, so that a restart continues bit-identically.

CREATE TABLE teams (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    -- the public half of the token: the row is found by it, then the SHA-256 of the whole
    -- token is compared in constant time (the secret never reaches an index lookup)
    token_prefix TEXT NOT NULL UNIQUE,
    token_hash BLOB NOT NULL,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

-- Vehicles, price sets and uploaded cycles share one shape: `body` is the resolved object
-- (a complete vehicle, all five prices, the cycle's speeds), `info` the short description
-- listed without the body.
CREATE TABLE vehicles (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    body TEXT NOT NULL,
    info TEXT NOT NULL,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX vehicles_team ON vehicles(team_id, id);

CREATE TABLE prices (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    body TEXT NOT NULL,
    info TEXT NOT NULL,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX prices_team ON prices(team_id, id);

CREATE TABLE cycles (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    body TEXT NOT NULL,
    info TEXT NOT NULL,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX cycles_team ON cycles(team_id, id);

-- Banks are generated on a worker: `params` is the request as resolved (seed cycle embedded),
-- `body` the generated bank (api/bank_json.h, with statistics) once done.
CREATE TABLE banks (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed')),
    params TEXT NOT NULL,
    body TEXT,
    error TEXT,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    finished_at TEXT
);
CREATE INDEX banks_team ON banks(team_id, id);
CREATE INDEX banks_status ON banks(status, id);

CREATE TABLE runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    team_id INTEGER NOT NULL REFERENCES teams(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    shared INTEGER NOT NULL DEFAULT 0,
    strategy TEXT NOT NULL,
    tags TEXT NOT NULL DEFAULT '[]',
    -- what the request named (ids or preset names), for display
    inputs TEXT NOT NULL,
    -- every resolved input, frozen: the worker computes from this alone
    snapshot TEXT NOT NULL,
    -- the team resources the run was made from (for 409 on their deletion while it is active)
    vehicle_id INTEGER,
    prices_id INTEGER,
    cycle_id INTEGER,
    bank_id INTEGER,
    max_days INTEGER NOT NULL,
    -- the carry state after the last committed day (lifetime.h phev_run_carry)
    days_done INTEGER NOT NULL DEFAULT 0,
    carry_soc BLOB,
    carry_delta_b BLOB,
    carry_delta_fc BLOB,
    carry_replacements INTEGER NOT NULL DEFAULT 0,
    -- the summary accumulators (server/run_state.c), and the summary as served
    summary_state BLOB,
    summary TEXT,
    eol_reason TEXT,
    error TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    compute_s REAL NOT NULL DEFAULT 0,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    started_at TEXT,
    finished_at TEXT
);
CREATE INDEX runs_team ON runs(team_id, id);
CREATE INDEX runs_status ON runs(status, id);
CREATE INDEX runs_shared ON runs(shared, id);
CREATE INDEX runs_vehicle ON runs(vehicle_id) WHERE vehicle_id IS NOT NULL;
CREATE INDEX runs_prices ON runs(prices_id) WHERE prices_id IS NOT NULL;
CREATE INDEX runs_cycle ON runs(cycle_id) WHERE cycle_id IS NOT NULL;
CREATE INDEX runs_bank ON runs(bank_id) WHERE bank_id IS NOT NULL;

CREATE TABLE run_tags (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    tag TEXT NOT NULL,
    PRIMARY KEY (run_id, tag)
) WITHOUT ROWID;
CREATE INDEX run_tags_tag ON run_tags(tag, run_id);

-- One row per computed day: `body` is the day object exactly as `phevlife run` prints it;
-- `profile` the per-stage profile object for kept days (first, last, every 100th, asked for).
CREATE TABLE days (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    day INTEGER NOT NULL,
    body TEXT NOT NULL,
    profile TEXT,
    PRIMARY KEY (run_id, day)
) WITHOUT ROWID;
