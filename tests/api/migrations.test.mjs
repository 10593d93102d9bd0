// Schema migrations: applied in order at start-up, tracked by PRAGMA user_version, each in a
// transaction. A database of the first schema, and one of the schema before public ids
// (migration 005), are upgraded with their data and their old ids kept (issue 15); a failing
// migration stops the start-up and leaves the database at the previous version; a server whose
// migrations/ stops short of its schema refuses to start.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { copyFileSync, mkdirSync, readdirSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { Server, ROOT, tempDir, waitFor, assertProblem, idPattern } from './helpers.mjs';

const dirs = [];
after(() => { for (const d of dirs) rmSync(d, { recursive: true, force: true }); });

// A --root whose migrations/ holds the repository's first `upTo` files, plus `extra` ones.
function rootWith(upTo, extra = {}) {
  const dir = tempDir('phevlife-mig-');
  dirs.push(dir);
  mkdirSync(join(dir, 'migrations'));
  const files = readdirSync(join(ROOT, 'migrations')).filter((f) => /^\d{3}_.*\.sql$/.test(f)).sort();
  for (const f of files.slice(0, upTo)) symlinkSync(join(ROOT, 'migrations', f), join(dir, 'migrations', f));
  for (const [name, sql] of Object.entries(extra)) writeFileSync(join(dir, 'migrations', name), sql);
  mkdirSync(join(dir, 'server'));
  symlinkSync(join(ROOT, 'server', 'openapi.json'), join(dir, 'server', 'openapi.json'));
  return { dir, count: files.length };
}

async function startFails(opts) {
  const s = new Server(opts);
  await assert.rejects(s.start(), /server exited/);
  return s;
}

// A database of an earlier schema, as an earlier phevlife left it: the tables of the first
// `upTo` migrations, holding the rows the current server wrote into `source` (the columns both
// schemas have, ids kept), and its token files. Written with Python's sqlite3 (the build does not
// need a sqlite3 program).
function olderDatabase(source, upTo) {
  const dir = tempDir('phevlife-old-');
  dirs.push(dir);
  const files = readdirSync(join(ROOT, 'migrations')).filter((f) => /^\d{3}_.*\.sql$/.test(f)).sort().slice(0, upTo);
  const script = `
import sqlite3, sys, json
src, dst, files = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
d = sqlite3.connect(dst)
for i, f in enumerate(files):
    d.executescript(open(f).read())
    d.execute('PRAGMA user_version = %d' % (i + 1))
s = sqlite3.connect(src)
# the current schema keeps sweeps and replacement studies in one table (migration 006): an older
# one had a table of each, their rows numbered per kind, as views of the current one show them
for kind, table, items, fk in [('sweep', 'sweeps', 'sweep_cells', 'sweep_id'),
                               ('replace', 'replace_studies', 'replace_rows', 'study_id')]:
    s.execute("CREATE TEMP VIEW %s AS SELECT ROW_NUMBER() OVER (ORDER BY id) AS id, team_id, name, "
              "status, snapshot, spec, items_total, items_done, bounds, cancel_requested, error, "
              "compute_s, created_at, started_at, finished_at, base, public_id FROM studies "
              "WHERE kind = '%s'" % (table, kind))
    s.execute("CREATE TEMP VIEW %s AS SELECT x.id, v.id AS %s, x.idx, x.body FROM study_items x "
              "JOIN studies t ON t.id = x.study_id JOIN %s v ON v.public_id = t.public_id"
              % (items, fk, table))
tables = ['teams', 'vehicles', 'prices', 'cycles', 'banks', 'runs', 'run_tags', 'days',
          'sweeps', 'sweep_cells', 'replace_studies', 'replace_rows', 'studies', 'study_items']
for t in tables:
    have = [r[1] for r in d.execute('PRAGMA table_info(%s)' % t)]
    if not have: continue
    cols = [c for c in (r[1] for r in s.execute('PRAGMA table_info(%s)' % t)) if c in have]
    rows = s.execute('SELECT %s FROM %s' % (', '.join(cols), t)).fetchall()
    d.executemany('INSERT INTO %s (%s) VALUES (%s)' % (t, ', '.join(cols), ', '.join('?' * len(cols))), rows)
d.commit()
d.execute('PRAGMA journal_mode = WAL')
d.close()
`;
  const r = spawnSync('python3', ['-c', script, join(source, 'phevlife.db'), join(dir, 'phevlife.db'),
    JSON.stringify(files.map((f) => join(ROOT, 'migrations', f)))], { encoding: 'utf8' });
  assert.equal(r.status, 0, r.stderr);
  for (const f of ['default.token', 'admin.token']) copyFileSync(join(source, f), join(dir, f));
  return dir;
}

// The resources of every kind, made by the current server, finished; the run's days are the
// CLI's.
async function populate() {
  const source = tempDir();
  dirs.push(source);
  const srv = await new Server({ dir: source, workers: 2 }).start();
  const made = {};
  made.team = (await srv.get('/api/v1/team')).json;
  made.vehicle = (await srv.post('/api/v1/vehicles', { base: 'sedan-lfp', name: 'four', battery: { n_parallel: 4 } })).json;
  made.prices = (await srv.post('/api/v1/prices?name=dear', { h2_per_kg: 9 })).json;
  made.cycle = (await srv.post('/api/v1/cycles', { name: 'trip', speed_kmh: [0, 10, 20, 20, 10, 0] })).json;
  const bank = (await srv.post('/api/v1/banks', { seed_cycle: 'hwfet', count: 3, target_km: 20, seed: 4 })).json;
  const run = await srv.run({ vehicle: made.vehicle.id, cycle: 'udds', strategy: 'sr', max_days: 30, tags: ['old'] });
  const sweep = (await srv.post('/api/v1/sweeps', { vehicle: 'lsv-leadacid', cycle: 'nycc', dp: { soc_points: 21, u_points: 4 }, strategies: ['cdcs'], axes: { h2: [2, 6] } })).json;
  const study = (await srv.post('/api/v1/replace-studies', { vehicle: 'lsv-leadacid', cycle: 'nycc', strategy: 'cdcs', thresholds: [0.8, 1], horizon_days: 40 })).json;
  for (const [kind, id] of [['banks', bank.id], ['runs', run.id], ['sweeps', sweep.id], ['replace-studies', study.id]])
    made[kind] = await waitFor(`${kind} ${id}`, async () => {
      const x = (await srv.get(`/api/v1/${kind}/${id}`)).json;
      return x.status === 'done' && x;
    }, 60000);
  made.days = await srv.days(run.id);
  made.cells = (await srv.get(`/api/v1/sweeps/${sweep.id}/cells`)).json.cells;
  await srv.stop();
  return { source, made };
}

// What a resource's id was before migration 005 gave random ones: its kind and row number (the
// resources above are the first of each kind, row 1).
const OLD = { team: 'team_1', vehicle: 'veh_1', prices: 'prc_1', cycle: 'cyc_1', banks: 'bank_1', runs: 'run_1', sweeps: 'swp_1', 'replace-studies': 'rps_1' };
const PATHS = { team: '/api/v1/team', vehicle: '/api/v1/vehicles/veh_1', prices: '/api/v1/prices/prc_1', cycle: '/api/v1/cycles/cyc_1', banks: '/api/v1/banks/bank_1', runs: '/api/v1/runs/run_1', sweeps: '/api/v1/sweeps/swp_1', 'replace-studies': '/api/v1/replace-studies/rps_1' };
const NEW_KIND = { team: 'team', vehicle: 'veh', prices: 'prc', cycle: 'cyc', banks: 'bank', runs: 'run', sweeps: 'swp', 'replace-studies': 'rps' };

// Equal but for the id (and the run's team id, which is the old id too) and the clock fields.
function sameButIds(upgraded, made, label) {
  const skip = new Set(['id', 'team', 'workers']);
  for (const k of new Set([...Object.keys(upgraded), ...Object.keys(made)]))
    if (!skip.has(k)) assert.deepStrictEqual(upgraded[k], made[k], `${label}: ${k}`);
}

let populated;
for (const upTo of [1, 4]) {
  test(`a database at schema ${upTo} is upgraded in order: its data and its old ids stay, new ids are random`, { timeout: 180000 }, async () => {
    populated = populated || await populate();
    const { source, made } = populated;
    const data = olderDatabase(source, upTo);
    const srv = await new Server({ dir: data, workers: 1 }).start();
    try {
      for (const kind of Object.keys(OLD)) {
        if (upTo < 3 && (kind === 'sweeps' || kind === 'replace-studies')) continue; // no tables yet
        const r = await srv.get(PATHS[kind]);
        assert.equal(r.status, 200, `${kind}: ${r.text}`);
        assert.equal(r.json.id, OLD[kind], kind);
        if (kind !== 'sweeps' && kind !== 'replace-studies' || upTo >= 4) sameButIds(r.json, made[kind], kind);
      }
      const run = (await srv.get('/api/v1/runs/run_1')).json;
      assert.equal(run.team, 'team_1');
      assert.deepEqual(await srv.days('run_1'), made.days, 'days survive the upgrade');
      assert.equal(made.days.length, 30);
      if (upTo >= 3) assert.deepEqual((await srv.get('/api/v1/sweeps/swp_1/cells')).json.cells, made.cells);
      assert.deepEqual((await srv.get('/api/v1/runs?tag=old')).json.items.map((x) => x.id), ['run_1']);
      // the upgraded store takes new resources, with random ids, resolving old references
      const again = await srv.run({ vehicle: 'veh_1', prices: 'prc_1', cycle: 'cyc_1', strategy: 'cdcs', max_days: 3 });
      assert.match(again.id, idPattern('run'));
      assert.deepEqual(again.inputs, { vehicle: 'veh_1', prices: 'prc_1', cycle: 'cyc_1' });
      assert.equal((await srv.waitRun(again.id)).days_done, 3);
      const onBank = await srv.run({ vehicle: 'sedan-lfp', bank: 'bank_1', strategy: 'cdcs', max_days: 2 });
      assert.equal((await srv.waitRun(onBank.id)).days_done, 2);
      for (const [kind, body] of [['vehicles', { base: 'sedan-lfp' }], ['cycles', { name: 't2', speed_kmh: [0, 5, 0] }]]) {
        const r = await srv.post(`/api/v1/${kind}`, body);
        assert.equal(r.status, 201, r.text);
        assert.match(r.json.id, idPattern(kind === 'vehicles' ? 'veh' : 'cyc'));
      }
      const team = await srv.newTeam('after');
      assert.match((await srv.get('/api/v1/team', { token: team })).json.id, idPattern('team'));
      // pages run across old and new rows, their cursor the last item's id
      const page = await srv.get('/api/v1/runs?limit=1');
      assert.equal(page.json.items[0].id, onBank.id);
      assert.equal(page.json.next, onBank.id);
      const rest = await srv.get(`/api/v1/runs?limit=5&next=${page.json.next}`);
      assert.deepEqual(rest.json.items.map((x) => x.id), [again.id, 'run_1']);
      // an old cursor (a row number) still reads
      assert.deepEqual((await srv.get('/api/v1/runs?next=2')).json.items.map((x) => x.id), ['run_1']);
      // guessing the next old id finds nothing of the new rows
      assertProblem(await srv.get('/api/v1/runs/run_2'), 404);
      assertProblem(await srv.get('/api/v1/runs/run_3'), 404);
    } finally {
      await srv.stop();
    }
  });
}

// Migration 006 moves sweeps and replacement studies, with their cells and rows, from a table of
// each kind into one: a database of schema 5 holding both kinds reads back as it was written.
test('a database at schema 5 with sweeps and replacement studies reads back identically after 006', { timeout: 180000 }, async () => {
  populated = populated || await populate();
  const { source, made } = populated;
  const data = olderDatabase(source, 5);
  const old = spawnSync('python3', ['-c', `
import sqlite3, sys
d = sqlite3.connect(sys.argv[1])
print(d.execute('PRAGMA user_version').fetchone()[0],
      d.execute('SELECT COUNT(*) FROM sweeps').fetchone()[0],
      d.execute('SELECT COUNT(*) FROM sweep_cells').fetchone()[0],
      d.execute('SELECT COUNT(*) FROM replace_studies').fetchone()[0],
      d.execute('SELECT COUNT(*) FROM replace_rows').fetchone()[0])
`, join(data, 'phevlife.db')], { encoding: 'utf8' });
  assert.equal(old.status, 0, old.stderr);
  assert.deepEqual(old.stdout.trim().split(' ').map(Number), [5, 1, made.cells.length, 1, 2]);
  const srv = await new Server({ dir: data, workers: 1 }).start();
  try {
    for (const kind of ['sweeps', 'replace-studies']) {
      const r = await srv.get(`/api/v1/${kind}/${made[kind].id}`);
      assert.equal(r.status, 200, `${kind}: ${r.text}`);
      assert.deepStrictEqual(r.json, made[kind], kind);
      assert.deepEqual((await srv.get(`/api/v1/${kind}`)).json.items.map((x) => x.id), [made[kind].id]);
    }
    assert.deepEqual((await srv.get(`/api/v1/sweeps/${made.sweeps.id}/cells`)).json.cells, made.cells);
    // a kind's id is not found as the other kind
    assertProblem(await srv.get(`/api/v1/sweeps/${made['replace-studies'].id}`), 404);
    assertProblem(await srv.get(`/api/v1/replace-studies/${made.sweeps.id}`), 404);
    // the upgraded store takes a new study of each kind after the moved ones
    const sweep = (await srv.post('/api/v1/sweeps', { vehicle: 'lsv-leadacid', cycle: 'nycc', dp: { soc_points: 21, u_points: 4 }, strategies: ['cdcs'], axes: { h2: [2, 6] } })).json;
    const study = (await srv.post('/api/v1/replace-studies', { vehicle: 'lsv-leadacid', cycle: 'nycc', strategy: 'cdcs', thresholds: [0.8, 1], horizon_days: 40 })).json;
    for (const [kind, id] of [['sweeps', sweep.id], ['replace-studies', study.id]]) {
      const done = await waitFor(`${kind} ${id}`, async () => {
        const x = (await srv.get(`/api/v1/${kind}/${id}`)).json;
        return x.status === 'done' && x;
      }, 60000);
      if (kind === 'replace-studies') assert.deepEqual(done.rows, made[kind].rows, 'the same inputs give the same rows');
      assert.deepEqual((await srv.get(`/api/v1/${kind}`)).json.items.map((x) => x.id), [id, made[kind].id]);
    }
    assert.deepEqual((await srv.get(`/api/v1/sweeps/${sweep.id}/cells`)).json.cells, made.cells);
  } finally {
    await srv.stop();
  }
});

test('a failing migration stops the start and rolls back; a gap in the numbering is refused', { timeout: 60000 }, async () => {
  const data = tempDir();
  dirs.push(data);
  const good = rootWith(99);
  const n = good.count;
  let srv = await new Server({ dir: data, root: good.dir, workers: 1 }).start();
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'nycc', strategy: 'cdcs', max_days: 4 });
  await srv.waitRun(run.id);
  await srv.stop();

  const next = String(n + 1).padStart(3, '0');
  const broken = rootWith(99, { [`${next}_broken.sql`]: 'CREATE TABLE half_done (x INTEGER);\nDROP TABLE runs;\nSELECT * FROM no_such_table;\n' });
  const failed = await startFails({ dir: data, root: broken.dir, workers: 1 });
  assert.match(failed.err, new RegExp(`migration ${next}_broken\\.sql failed: no such table: no_such_table`));

  const gap = rootWith(99, { [`${String(n + 2).padStart(3, '0')}_later.sql`]: 'SELECT 1;' });
  const refused = await startFails({ dir: data, root: gap.dir, workers: 1 });
  assert.match(refused.err, /without gaps or duplicates/);

  // the database is as it was: the runs table is there, the half-done table is not
  srv = await new Server({ dir: data, root: good.dir, workers: 1 }).start();
  const r = await srv.get(`/api/v1/runs/${run.id}`);
  assert.equal(r.status, 200);
  assert.equal(r.json.days_done, 4);
  await srv.stop();

  // a database newer than the program is refused rather than misread
  const older = rootWith(1);
  const newer = await startFails({ dir: data, root: older.dir, workers: 1 });
  assert.match(newer.err, /written by a newer phevlife/);

  // migrations/ short of the schema this program needs: refused, not run half-upgraded
  const fresh = tempDir();
  dirs.push(fresh);
  const short = await startFails({ dir: fresh, root: rootWith(4).dir, workers: 1 });
  assert.match(short.err, /the database is at schema version 4; this phevlife needs 6/);
});
