// The service's Slurm executor (issue 16) on the real one-node cluster that tests/slurm/run.sh
// brings up (SLURM_CONF points at it): a 64-cell day sweep with its ratio bounds on Slurm equals
// the same sweep on the worker threads cell by cell; a task killed with scancel is resubmitted
// and the sweep still ends with the same cells, as the dashboard shows (executor, task states,
// resubmissions); kill -9 of the server while tasks run, then a restart: every cell stored once,
// the same cells; a task out of attempts fails the study with its stderr tail; cancel and delete
// leave nothing in Slurm's queue, and a delete takes the spool with it; a batch of lifetime runs over bank seeds and a replacement
// study on Slurm equal the local ones; a submission sbatch refuses is retried, shown, cancellable
// and failed after --slurm-give-up; 422 for "executor": "slurm" on a server without Slurm, and
// for an unknown executor. Uses the API tests' helpers (every answer checked against
// server/openapi.json) and the browser tests' Chromium.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFile } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { Server, waitFor, tempDir } from '../api/helpers.mjs';
import { openBrowser, go } from '../browser/harness.mjs';

const DAY = { vehicle: 'lsv-leadacid', cycle: 'nycc', dp: { soc_points: 21, u_points: 4, decision_s: 300 } };
// 2 strategies x 4 H2 prices x 8 battery prices = 64 cells
const SWEEP64 = { ...DAY, strategies: ['ddp', 'cdcs'], axes: { h2: [2, 4, 6, 8], battery: { start: 200, stop: 900, step: 100 } }, bounds: { ratio_lo: 50, ratio_hi: 2000 } };
// lifetime cells of about a second each: tasks that are seen running
const LIFE = { vehicle: 'lsv-leadacid', cycle: 'udds-lsv', strategies: ['sr', 'cdcs'], horizon: 'lifetime', axes: { h2: [2, 6], battery: [200, 800] } };

const servers = [];
after(async () => { for (const s of servers) await s.cleanup().catch(() => {}); });

function run(cmd, args) {
  return new Promise((res) => {
    execFile('timeout', ['20', cmd, ...args], (err, stdout, stderr) => res({ code: err ? err.code || 1 : 0, stdout, stderr }));
  });
}

// The lines squeue prints for the arrays (pending or running tasks).
async function queued(arrays) {
  if (!arrays.length) return 0;
  const r = await run('squeue', ['-h', '-r', '-o', '%i', '-j', arrays.join(',')]);
  assert.equal(r.code, 0, r.stderr);
  return r.stdout.split('\n').filter(Boolean).length;
}

async function slurmServer(dir) {
  const spool = join(dir || tempDir('phevlife-spool-'), 'spool');
  mkdirSync(spool, { recursive: true });
  const srv = new Server({ dir, args: ['--slurm-spool', spool, '--slurm-retries', '2'] });
  servers.push(srv);
  await srv.start();
  srv.spool = spool;
  return srv;
}

async function post(srv, path, body) {
  const r = await srv.post(path, body);
  assert.equal(r.status, 202, r.text);
  return r.json;
}

async function waitStudy(srv, path, id, until = (s) => s.status === 'done', timeoutMs = 240000) {
  let last;
  await waitFor(`${path}/${id}`, async () => {
    last = (await srv.get(`${path}/${id}`)).json;
    if (last.status === 'failed') throw new Error(`${path}/${id} failed: ${last.error}`);
    return until(last);
  }, timeoutMs, 100);
  return last;
}

const cellsOf = async (srv, id) => (await srv.get(`/api/v1/sweeps/${id}/cells`)).json.cells;

test('no Slurm: "executor": "slurm" is refused with 422 naming /executor; unknown executors too', async () => {
  const srv = new Server();
  servers.push(srv);
  await srv.start();
  for (const [path, body] of [['/api/v1/sweeps', { ...DAY, strategies: ['cdcs'], axes: { h2: [2] } }],
    ['/api/v1/replace-studies', { ...DAY, strategy: 'cdcs', thresholds: [0.8] }]]) {
    const r = await srv.post(path, { ...body, executor: 'slurm' });
    assert.equal(r.status, 422, r.text);
    assert.match(r.headers.get('content-type'), /application\/problem\+json/);
    assert.equal(r.json.pointer, '/executor');
    assert.match(r.json.detail, /no Slurm/);
  }
  const bad = await srv.post('/api/v1/sweeps', { ...DAY, strategies: ['cdcs'], axes: { h2: [2] }, executor: 'cluster' });
  assert.equal(bad.status, 422);
  assert.equal(bad.json.pointer, '/executor');
  const local = await post(srv, '/api/v1/sweeps', { ...DAY, strategies: ['cdcs'], axes: { h2: [2] }, executor: 'local' });
  assert.equal(local.executor, 'local');
  assert.equal(local.slurm, null);
  assert.equal((await srv.get('/healthz')).json.slurm, null);
  assert.deepEqual((await srv.get('/api/v1/presets')).json.executors, ['local']);
});

test('a 64-cell day sweep with bounds on Slurm equals the local sweep, cell by cell', { timeout: 300000 }, async () => {
  const srv = await slurmServer();
  const onSlurm = await post(srv, '/api/v1/sweeps', { ...SWEEP64, executor: 'slurm' });
  assert.equal(onSlurm.executor, 'slurm');
  const local = await post(srv, '/api/v1/sweeps', SWEEP64);
  assert.equal(local.executor, 'local');
  const a = await waitStudy(srv, '/api/v1/sweeps', onSlurm.id);
  await waitStudy(srv, '/api/v1/sweeps', local.id);
  const [ca, cb] = [await cellsOf(srv, onSlurm.id), await cellsOf(srv, local.id)];
  assert.equal(ca.length, 64);
  assert.deepStrictEqual(ca, cb);
  const [ba, bb] = [(await srv.get(`/api/v1/sweeps/${onSlurm.id}/bounds`)).json, (await srv.get(`/api/v1/sweeps/${local.id}/bounds`)).json];
  assert.deepStrictEqual(ba.bounds, bb.bounds);
  assert.ok(Array.isArray(ba.bounds) && ba.bounds.length === 1, JSON.stringify(ba));
  // the record: the spool under --slurm-spool, every task done, one bounds task first
  const s = a.slurm;
  assert.ok(s.spool.startsWith(srv.spool + '/'), s.spool);
  assert.ok(existsSync(join(s.spool, 'job.json')));
  assert.equal(s.lead_tasks, 1);
  assert.equal(s.task_counts.done, s.tasks);
  assert.equal(s.task_states.length, s.tasks);
  assert.ok(s.task_states.every((t) => t === 'done'));
  assert.equal(s.resubmissions, 0);
  assert.equal(readdirSync(join(s.spool, 'results')).length, s.tasks);
  for (const f of readdirSync(join(s.spool, 'logs')))
    assert.doesNotMatch(readFileSync(join(s.spool, 'logs', f), 'utf8'), /Sanitizer|runtime error/, f);
  assert.equal(a.cells_done, 64);
  assert.ok(a.compute_s > 0);
  const health = (await srv.get('/healthz')).json;
  assert.equal(health.status, 'ok');
  assert.deepEqual(health.slurm, { spool_root: srv.spool, studies: 0, error: null });
  // deleting the study removes its spool, which nothing of the API reaches afterwards
  assert.equal((await srv.del(`/api/v1/sweeps/${onSlurm.id}`)).status, 204);
  assert.ok(!existsSync(s.spool), `${s.spool} stayed after the delete`);
  assert.deepEqual(readdirSync(srv.spool), []);
});

test('a task killed with scancel is resubmitted; the sweep ends with the local cells; the dashboard shows it', { timeout: 300000 }, async () => {
  const srv = await slurmServer();
  const local = await post(srv, '/api/v1/sweeps', LIFE);
  const sw = await post(srv, '/api/v1/sweeps', { ...LIFE, executor: 'slurm' });
  let victim;
  const running = await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => {
    const i = s.slurm ? s.slurm.task_states.indexOf('running') : -1;
    if (i >= 0) victim = i;
    return i >= 0;
  }, 120000);
  const array = running.slurm.arrays[0];
  const r = await run('scancel', [`${array}_${victim}`]);
  assert.equal(r.code, 0, r.stderr);
  const done = await waitStudy(srv, '/api/v1/sweeps', sw.id);
  await waitStudy(srv, '/api/v1/sweeps', local.id);
  assert.ok(done.slurm.resubmissions >= 1, JSON.stringify(done.slurm));
  assert.ok(done.slurm.resubmitted_tasks.includes(victim), JSON.stringify(done.slurm));
  assert.deepStrictEqual(await cellsOf(srv, sw.id), await cellsOf(srv, local.id));

  // the dashboard (Debian's Chromium): the executor, one square per task, the resubmission
  const br = await openBrowser();
  try {
    const { page } = br;
    await page.goto(`${srv.url}/#token=${srv.token}`);
    await go(page, srv.url, `#/sweeps/${encodeURIComponent(sw.id)}`, '#slurm-status');
    assert.equal(await page.locator('#slurm-status .task-strip .task').count(), done.slurm.tasks);
    assert.equal(await page.locator('#slurm-status .task-strip .task.done').count(), done.slurm.tasks);
    const text = await page.textContent('#slurm-status');
    assert.match(text, /on Slurm/);
    assert.match(text, new RegExp(`${done.slurm.tasks} done · 0 running · 0 pending · ${done.slurm.resubmissions} resubmissions? \\(task ${victim}\\)`));
    assert.match(text, new RegExp(`arrays ${done.slurm.arrays.join(', ')}`));
    await go(page, srv.url, '#/sweeps', `tr[data-id="${sw.id}"]`);
    assert.equal(await page.textContent(`tr[data-id="${sw.id}"] .chip.executor`), 'slurm');
    assert.equal(await page.locator(`tr[data-id="${local.id}"] .chip.executor`).count(), 0);
    await go(page, srv.url, '#/sweeps/new', '#sweep-form');
    assert.deepStrictEqual(await page.$$eval('#sweep-executor option', (o) => o.map((x) => x.value)), ['local', 'slurm']);
    assert.deepStrictEqual(br.errors, []);
  } finally {
    await br.stop();
  }
});

test('kill -9 of the server while tasks run, and again after an import, then restarts: every cell once, the local cells', { timeout: 300000 }, async () => {
  const dir = tempDir();
  const restart = async () => {
    const s = new Server({ dir, args: ['--slurm-spool', join(dir, 'spool'), '--slurm-retries', '2'] });
    servers.push(s);
    return s.start();
  };
  let srv = await slurmServer(dir);
  const local = await post(srv, '/api/v1/sweeps', LIFE);
  const sw = await post(srv, '/api/v1/sweeps', { ...LIFE, executor: 'slurm' });
  const before = await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => s.slurm && s.slurm.task_counts.running > 0, 120000);
  await srv.kill9();
  srv = await restart();
  // the second time after some cells were imported (unless every task ended meanwhile)
  const part = await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => s.cells_done > 0);
  if (part.status !== 'done') {
    await srv.kill9();
    srv = await restart();
  }
  const done = await waitStudy(srv, '/api/v1/sweeps', sw.id);
  await waitStudy(srv, '/api/v1/sweeps', local.id);
  assert.equal(done.slurm.spool, before.slurm.spool); // the same spool, not a new submission
  assert.deepStrictEqual(done.slurm.arrays, before.slurm.arrays);
  assert.equal(done.slurm.resubmissions, 0);
  const cells = await cellsOf(srv, sw.id);
  assert.equal(cells.length, 8);
  assert.equal(done.cells_done, 8);
  assert.deepStrictEqual(cells.map((c) => c.index), [0, 1, 2, 3, 4, 5, 6, 7]);
  assert.deepStrictEqual(cells, await cellsOf(srv, local.id));
});

test('a server started without --slurm-spool over Slurm studies says they wait for one; they stay queued and can be cancelled', { timeout: 300000 }, async () => {
  const dir = tempDir();
  let srv = await slurmServer(dir);
  const sw = await post(srv, '/api/v1/sweeps', { ...LIFE, executor: 'slurm' });
  await srv.kill9();
  srv = new Server({ dir });
  servers.push(srv);
  await srv.start();
  assert.match(srv.err, /warning: 1 Slurm study is queued or running: without --slurm-spool this server does not compute it/);
  const held = (await srv.get(`/api/v1/sweeps/${sw.id}`)).json;
  assert.ok(['queued', 'running'].includes(held.status), held.status);
  assert.equal(held.executor, 'slurm');
  const cancel = await srv.post(`/api/v1/sweeps/${sw.id}/cancel`, {});
  assert.ok([200, 202].includes(cancel.status), cancel.text);
  await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => s.status === 'cancelled', 20000);
  // a server over nothing waiting says nothing
  await srv.stop();
  srv = new Server({ dir });
  servers.push(srv);
  await srv.start();
  assert.doesNotMatch(srv.err, /Slurm stud/);
  // this server has no Slurm to cancel with: what the first one submitted goes here
  for (const a of (held.slurm && held.slurm.arrays) || []) await run('scancel', [String(a)]);
});

test('a task out of attempts fails the study with its Slurm state, exit code and stderr tail', { timeout: 300000 }, async () => {
  const dir = tempDir('phevlife-spool-');
  mkdirSync(join(dir, 'spool'));
  const srv = new Server({ args: ['--slurm-spool', join(dir, 'spool'), '--slurm-retries', '1'] });
  servers.push(srv);
  await srv.start();
  const sw = await post(srv, '/api/v1/sweeps', { ...LIFE, executor: 'slurm' });
  const running = await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => s.slurm && s.slurm.task_counts.running > 0, 120000);
  // the tasks cannot write their results: every attempt ends without one
  rmSync(join(running.slurm.spool, 'results'), { recursive: true });
  writeFileSync(join(running.slurm.spool, 'results'), '');
  const failed = await waitFor('the study to fail', async () => {
    const s = (await srv.get(`/api/v1/sweeps/${sw.id}`)).json;
    return s.status === 'failed' && s;
  }, 240000, 250);
  assert.match(failed.error, /^task \d+ \(array task \d+_\d+\) ended FAILED, exit code 1:0, after 2 attempts/);
  assert.match(failed.error, /Not a directory/);
  assert.match(failed.error, /stderr/);
  assert.ok(failed.slurm.resubmissions >= 1);
  await waitFor('nothing of it left in the queue', async () => (await queued(failed.slurm.arrays)) === 0, 30000, 200);
});

test('cancel and delete run scancel: nothing of the study is left in the queue', { timeout: 300000 }, async () => {
  const srv = await slurmServer();
  for (const how of ['cancel', 'delete']) {
    const sw = await post(srv, '/api/v1/sweeps', { ...LIFE, executor: 'slurm' });
    const running = await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => s.slurm && s.slurm.task_counts.running > 0, 120000);
    const arrays = running.slurm.arrays;
    assert.ok(await queued(arrays) > 0);
    if (how === 'cancel') {
      const r = await srv.post(`/api/v1/sweeps/${sw.id}/cancel`);
      assert.equal(r.status, 200, r.text);
      assert.equal(r.json.status, 'cancelled');
      assert.ok(existsSync(join(running.slurm.spool, 'job.json'))); // kept: its logs say what ran
    } else {
      const r = await srv.del(`/api/v1/sweeps/${sw.id}`);
      assert.equal(r.status, 204, r.text);
      assert.equal((await srv.get(`/api/v1/sweeps/${sw.id}`)).status, 404);
      assert.ok(!existsSync(running.slurm.spool), 'the deleted sweep\'s spool is gone');
    }
    await waitFor(`the arrays of the ${how}led sweep to leave the queue`, async () => (await queued(arrays)) === 0, 30000, 200);
  }
});

test('a batch of lifetime runs (every strategy over bank seeds) as one array equals the local batch', { timeout: 300000 }, async () => {
  const srv = await slurmServer();
  const body = { vehicle: 'sedan-lfp', bank: 'hwfet-161', strategies: ['sr', 'cdcs'], horizon: 'lifetime', max_days: 200, axes: { bank_seed: [1, 2] } };
  const local = await post(srv, '/api/v1/sweeps', body);
  const sw = await post(srv, '/api/v1/sweeps', { ...body, executor: 'slurm' });
  const done = await waitStudy(srv, '/api/v1/sweeps', sw.id);
  await waitStudy(srv, '/api/v1/sweeps', local.id);
  const cells = await cellsOf(srv, sw.id);
  assert.deepStrictEqual(cells.map((c) => [c.strategy, c.bank_seed, c.days]), [['sr', 1, 200], ['sr', 2, 200], ['cdcs', 1, 200], ['cdcs', 2, 200]]);
  assert.notEqual(cells[0].cost_total, cells[1].cost_total); // each seed its own bank
  assert.deepStrictEqual(cells, await cellsOf(srv, local.id));
  assert.equal(done.slurm.task_counts.done, done.slurm.tasks);
});

test('a submission sbatch refuses is retried at each look, shown in the record, cancellable, and fails the study after --slurm-give-up', { timeout: 120000 }, async () => {
  const dir = tempDir('phevlife-spool-');
  mkdirSync(join(dir, 'spool'));
  const srv = new Server({ args: ['--slurm-spool', join(dir, 'spool'), '--slurm-partition', 'nope'] });
  servers.push(srv);
  await srv.start();
  assert.match(srv.err, /warning: Slurm: sinfo: no CPUs found for partition nope/);
  const sw = await post(srv, '/api/v1/sweeps', { ...DAY, strategies: ['cdcs'], axes: { h2: [2, 3] }, executor: 'slurm' });
  const held = await waitStudy(srv, '/api/v1/sweeps', sw.id, (s) => s.slurm && s.slurm.poll_error, 60000);
  assert.equal(held.status, 'running');
  assert.match(held.slurm.poll_error, /sbatch/);
  assert.equal(held.slurm.task_counts.unsubmitted, held.slurm.tasks);
  await new Promise((r) => setTimeout(r, 1500)); // not failed at once: a controller may come back
  assert.equal((await srv.get(`/api/v1/sweeps/${sw.id}`)).json.status, 'running');
  const health = await srv.get('/healthz');
  assert.equal(health.status, 200, 'Slurm trouble does not degrade the service');
  assert.equal(health.json.slurm.studies, 1);
  assert.match(health.json.slurm.error, /sbatch/);
  const c = await srv.post(`/api/v1/sweeps/${sw.id}/cancel`);
  assert.equal(c.status, 200, c.text);
  assert.equal(c.json.status, 'cancelled');
  // refused for longer than --slurm-give-up: the study fails, saying why
  const quick = new Server({ dir: srv.dir, args: ['--slurm-spool', join(dir, 'spool'), '--slurm-partition', 'nope', '--slurm-give-up', '2'] });
  await srv.stop();
  servers.push(quick);
  await quick.start();
  const doomed = await post(quick, '/api/v1/sweeps', { ...DAY, strategies: ['cdcs'], axes: { h2: [2, 3] }, executor: 'slurm' });
  const failed = await waitFor('the refused study to fail', async () => {
    const s = (await quick.get(`/api/v1/sweeps/${doomed.id}`)).json;
    return s.status === 'failed' && s;
  }, 60000, 200);
  assert.match(failed.error, /Slurm refused the submission for 2 s: .*sbatch/);
});

test('a replacement study on Slurm (horizon task, then the thresholds) equals the local one', { timeout: 300000 }, async () => {
  const srv = await slurmServer();
  const body = { vehicle: 'lsv-leadacid', cycle: 'udds-lsv', strategy: 'cdcs', thresholds: [0.5, 0.75, 1] };
  const local = await post(srv, '/api/v1/replace-studies', body);
  const st = await post(srv, '/api/v1/replace-studies', { ...body, executor: 'slurm' });
  const done = await waitStudy(srv, '/api/v1/replace-studies', st.id);
  await waitStudy(srv, '/api/v1/replace-studies', local.id);
  assert.equal(done.slurm.lead_tasks, 1);
  const study = async (id) => (await srv.get(`/api/v1/replace-studies/${id}`)).json;
  const [a, b] = [await study(st.id), await study(local.id)];
  assert.equal(a.rows_done, 3);
  assert.equal(a.rows.length, 3);
  assert.deepStrictEqual(a.rows, b.rows);
  assert.equal(b.executor, 'local');
});
