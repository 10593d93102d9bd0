// Faults that must leave nothing stuck and lose nothing committed (issue 15):
//   - kill -9 at random instants of each job kind (run, bank, sweep, replacement study), at
//     least KILLS per kind, each job ending identical to an uninterrupted one;
//   - SIGTERM during each job kind: the process exits, and the job resumes identically at the
//     next start;
//   - a full disk (a small tmpfs mounted for the test): the job is marked stalled with the
//     error, /healthz says the store is degraded, and the job resumes when space returns;
//   - a read-only database: refused at start with a clear message, its data untouched.
// The jobs are small (seconds) so that the loops stay within a minute or two per kind. The kill
// instants come from a seeded generator whose seed is printed (PHEVLIFE_FAULT_SEED repeats it).
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdirSync, readFileSync, rmSync, writeFileSync, existsSync, openSync, writeSync, closeSync } from 'node:fs';
import { join } from 'node:path';
import { Server, cli, cliRun, assertSameDays, assertSameObject, assertProblem, waitFor, tempDir } from './helpers.mjs';

const dirs = [];
after(() => { for (const d of dirs) rmSync(d, { recursive: true, force: true }); });

const KILLS = 20;
const SEED = Number(process.env.PHEVLIFE_FAULT_SEED || Date.now() % 1000000);

// mulberry32: small, seeded, good enough to spread kill instants
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// ---- the four job kinds: how to post one, whether it is finished, and its result ----

const RUN = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 1500 };
const RUN_CLI = ['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'sr', '--replace-at', '0.9', '--days', '1500'];
const BANK = { seed_cycle: 'hwfet', count: 2500, target_km: 161, seed: 11 };
const SWEEP = { vehicle: 'lsv-leadacid', cycle: 'nycc', dp: { soc_points: 21, u_points: 4 }, strategies: ['ddp', 'cdcs'], axes: { h2: { start: 1, stop: 30, step: 1 } } };
const SWEEP_CLI = ['--vehicle', 'lsv-leadacid', '--cycle', 'nycc', '--dp', 'soc_points=21,u_points=4', '--strategies', 'ddp,cdcs', '--h2', '1:30:1'];
const STUDY = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', thresholds: [0.6, 0.8, 0.9, 1], horizon_days: 1200 };

async function finished(srv, path, id) {
  const r = await srv.get(`/api/v1/${path}/${id}`);
  assert.equal(r.status, 200, r.text);
  if (r.json.status === 'failed') throw new Error(`${path} ${id} failed: ${r.json.error}`);
  return r.json.status === 'done' ? r.json : null;
}

const KINDS = {
  run: {
    path: 'runs', workers: 1, body: RUN,
    reference: async () => cliRun(RUN_CLI),
    result: async (srv, id) => ({ days: await srv.days(id), summary: (await srv.get(`/api/v1/runs/${id}`)).json.summary }),
    same: (got, ref, label) => {
      assertSameDays(got.days, ref.days, label);
      assertSameObject(got.summary, ref.summary, `${label} summary`);
    },
  },
  bank: {
    path: 'banks', workers: 1, body: BANK,
    reference: async () => {
      const out = join(tempDir(), 'bank.json');
      await cli(['bank', '--seed-cycle', 'hwfet', '--count', String(BANK.count), '--target-km', String(BANK.target_km), '--seed', String(BANK.seed), '--out', out]);
      return JSON.parse(readFileSync(out, 'utf8')).stats;
    },
    result: async (srv, id) => (await srv.get(`/api/v1/banks/${id}?cycles=true`)).json.stats,
    same: (got, ref, label) => assert.deepStrictEqual(got, ref, label),
  },
  sweep: {
    path: 'sweeps', workers: 2, body: SWEEP,
    reference: async () => {
      const out = join(tempDir(), 'sweep.json');
      await cli(['sweep', ...SWEEP_CLI, '--out', out]);
      return JSON.parse(readFileSync(out, 'utf8')).cells;
    },
    result: async (srv, id) => (await srv.get(`/api/v1/sweeps/${id}/cells`)).json.cells,
    same: (got, ref, label) => assert.deepStrictEqual(got, ref, label),
  },
  study: {
    path: 'replace-studies', workers: 2, body: STUDY,
    // uninterrupted, on a server of its own
    reference: async () => {
      const srv = await new Server({ workers: 2 }).start();
      try {
        const s = (await srv.post('/api/v1/replace-studies', STUDY)).json;
        return (await waitFor('the reference study', () => finished(srv, 'replace-studies', s.id), 180000, 100)).rows;
      } finally {
        await srv.cleanup();
      }
    },
    result: async (srv, id) => (await srv.get(`/api/v1/replace-studies/${id}`)).json.rows,
    same: (got, ref, label) => assert.deepStrictEqual(got, ref, label),
  },
};

async function post(srv, kind) {
  const r = await srv.post(`/api/v1/${KINDS[kind].path}`, KINDS[kind].body);
  assert.equal(r.status, 202, r.text);
  return r.json.id;
}

// Waits for every job, then checks each against the reference.
async function verify(srv, kind, ids, ref) {
  const k = KINDS[kind];
  for (const id of ids) {
    await waitFor(`${kind} ${id} to finish`, () => finished(srv, k.path, id), 300000, 100);
    k.same(await k.result(srv, id), ref, `${kind} ${id}`);
  }
}

for (const kind of Object.keys(KINDS)) {
  test(`kill -9 at ${KILLS} random instants of a ${kind}: it ends identical to an uninterrupted one`, { timeout: 600000 }, async (t) => {
    const k = KINDS[kind];
    const random = rng(SEED + kind.length);
    t.diagnostic(`kill instants from seed ${SEED} (PHEVLIFE_FAULT_SEED)`);
    const reference = k.reference();
    const dir = tempDir();
    dirs.push(dir);
    let srv = await new Server({ dir, workers: k.workers }).start();
    const ids = [await post(srv, kind)];
    const instants = [];
    for (let kill = 0; kill < KILLS; kill++) {
      // a finished job is replaced by a new one, so that every kill lands in some job's life
      if (await finished(srv, k.path, ids[ids.length - 1])) ids.push(await post(srv, kind));
      const at = Math.floor(random() * 1500);
      instants.push(at);
      await sleep(at);
      await srv.kill9();
      srv.checkStderr();
      srv = await new Server({ dir, workers: k.workers }).start();
    }
    t.diagnostic(`killed ${KILLS} times at ${instants.join(', ')} ms after start; ${ids.length} job(s)`);
    try {
      await verify(srv, kind, ids, await reference);
    } finally {
      await srv.stop();
    }
  });
}

for (const kind of Object.keys(KINDS)) {
  test(`SIGTERM during a ${kind}: the process exits, the ${kind} resumes identically at the next start`, { timeout: 300000 }, async () => {
    const k = KINDS[kind];
    const reference = k.reference();
    const dir = tempDir();
    dirs.push(dir);
    let srv = await new Server({ dir, workers: k.workers }).start();
    const id = await post(srv, kind);
    await waitFor(`${kind} running`, async () => (await srv.get(`/api/v1/${k.path}/${id}`)).json.status === 'running', 30000, 5);
    await sleep(300);
    const exit = await srv.stop();
    assert.equal(exit.code, 0, srv.err);
    assert.match(srv.out, /stopped/);
    srv = await new Server({ dir, workers: k.workers }).start();
    assert.doesNotMatch(srv.out, /interrupted/, 'a clean stop leaves nothing to recover');
    const status = (await srv.get(`/api/v1/${k.path}/${id}`)).json.status;
    assert.ok(['queued', 'running', 'done'].includes(status), status);
    try {
      await verify(srv, kind, [id], await reference);
    } finally {
      await srv.stop();
    }
  });
}

// ---- the store's faults: they need root for mount and chattr ----

const root = process.getuid && process.getuid() === 0;

function mountTmpfs(dir, sizeMb) {
  execFileSync('mount', ['-t', 'tmpfs', '-o', `size=${sizeMb}m`, 'tmpfs', dir]);
}
function unmount(dir) {
  spawnSync('umount', ['-l', dir]);
}

// Fills the file system of `dir` (a file of zeroes written until ENOSPC), leaving `leaveKb`.
function fill(dir) {
  const fd = openSync(join(dir, 'filler'), 'w');
  const block = Buffer.alloc(64 << 10);
  try {
    for (;;) writeSync(fd, block);
  } catch (e) {
    if (e.code !== 'ENOSPC') throw e;
  } finally {
    closeSync(fd);
  }
}

test('a full disk: the run is stalled with the error, /healthz reports the store, writes get 503; it resumes when space returns and nothing is lost', { skip: !root && 'needs root (mount)', timeout: 300000 }, async () => {
  const mnt = tempDir('phevlife-full-');
  dirs.push(mnt);
  mountTmpfs(mnt, 48);
  let srv;
  try {
    srv = await new Server({ dir: mnt, workers: 1 }).start();
    const body = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 6000 };
    const ref = cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'sr', '--replace-at', '0.9', '--days', '6000']);
    const run = await srv.run(body);
    await waitFor('days committed', async () => (await srv.get(`/api/v1/runs/${run.id}`)).json.days_done >= 100, 60000, 10);
    fill(mnt);
    const stalled = await waitFor('the run stalled', async () => {
      const r = (await srv.get(`/api/v1/runs/${run.id}`)).json;
      return r.status === 'stalled' && r;
    }, 120000, 50);
    assert.match(stalled.error, /database or disk is full/);
    assert.equal(stalled.eta_s, null);
    const health = await srv.get('/healthz', { token: null });
    assert.equal(health.status, 503);
    assert.equal(health.json.status, 'degraded');
    assert.equal(health.json.writable, false);
    assert.match(health.json.store_error, /database or disk is full/);
    const refused = await srv.post('/api/v1/runs', body);
    assertProblem(refused, 503);
    assert.match(refused.json.detail, /does not take writes: database or disk is full/);
    // reads still work, and show what was committed
    const committed = stalled.days_done;
    assert.equal((await srv.days(run.id, `?to=${committed}&fields=day`)).length, committed);
    // space returns: the worker's next retry commits and the run goes on
    rmSync(join(mnt, 'filler'));
    const done = await srv.waitRun(run.id, ['done'], 240000);
    const expected = await ref;
    assert.equal(done.days_done, expected.days.length);
    assertSameDays(await srv.days(run.id), expected.days, 'run after the full disk');
    assertSameObject(done.summary, expected.summary, 'summary');
    const healthy = await srv.get('/healthz', { token: null });
    assert.equal(healthy.status, 200, healthy.text);
    assert.equal(healthy.json.writable, true);
    await srv.stop();
    srv = null;
  } finally {
    if (srv) await srv.kill9();
    unmount(mnt);
  }
});

test('a read-only database is refused at start with a clear message and left as it was; once writable it serves its data', { skip: !root && 'needs root (mount, chattr)', timeout: 120000 }, async () => {
  const mnt = tempDir('phevlife-ro-');
  dirs.push(mnt);
  mountTmpfs(mnt, 64);
  try {
    let srv = await new Server({ dir: mnt, workers: 1 }).start();
    const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'cdcs', max_days: 5 });
    await srv.waitRun(run.id);
    const days = await srv.days(run.id);
    await srv.stop();
    const db = join(mnt, 'phevlife.db');
    const before = readFileSync(db);
    // the file system read-only, then the file itself immutable
    for (const [make, undo] of [[['mount', '-o', 'remount,ro', mnt], ['mount', '-o', 'remount,rw', mnt]], [['chattr', '+i', db], ['chattr', '-i', db]]]) {
      execFileSync(make[0], make.slice(1));
      try {
        const s = new Server({ dir: mnt, workers: 1 });
        await assert.rejects(s.start(), /server exited/);
        assert.match(s.err, /the database .*phevlife\.db is read-only .*: the service needs to write it/);
        assert.equal((await s.exited).code, 1);
      } finally {
        execFileSync(undo[0], undo.slice(1));
      }
      assert.ok(readFileSync(db).equals(before), 'the database is untouched');
    }
    srv = await new Server({ dir: mnt, workers: 1 }).start();
    assert.deepEqual(await srv.days(run.id), days);
    await srv.stop();
  } finally {
    unmount(mnt);
  }
});
