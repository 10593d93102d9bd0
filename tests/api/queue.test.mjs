// The queue and the store under load and failure: 20 runs on 2 workers, fairness across teams,
// the per-team queued limit, kill -9 in the middle of a run (twice) and a clean SIGTERM, after
// which every run completes with days identical to an uninterrupted run.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { Server, assertProblem, cliRun, assertSameDays, assertSameObject, waitFor, tempDir } from './helpers.mjs';
import { rmSync } from 'node:fs';

const dirs = [];
after(() => { for (const d of dirs) rmSync(d, { recursive: true, force: true }); });

// A run of a few seconds (about 0.8 ms a day; the fuel cell ends it at day 2925): long enough to
// be caught in the middle.
const LONG = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 3000 };
const LONG_CLI = ['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'sr', '--replace-at', '0.9', '--days', '3000'];
let reference;
async function uninterrupted() {
  reference = reference || await cliRun(LONG_CLI);
  return reference;
}

test('20 runs queued on 2 workers all complete, fairly across two teams', { timeout: 120000 }, async () => {
  const srv = await new Server({ workers: 2 }).start();
  try {
    const b = await srv.newTeam('b');
    const body = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 150 };
    const a = [];
    for (let i = 0; i < 10; i++) a.push(await srv.run({ ...body, name: `a${i}` }));
    const bs = [];
    for (let i = 0; i < 10; i++) bs.push(await srv.run({ ...body, name: `b${i}` }, b));
    const runsA = [], runsB = [];
    for (const r of a) runsA.push(await srv.waitRun(r.id, ['done'], 60000));
    for (const r of bs) runsB.push(await srv.waitRun(r.id, ['done'], 60000, b));
    const ref = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'sr', '--days', '150']);
    for (const r of [...runsA, ...runsB]) {
      assert.equal(r.days_done, 150);
      assert.equal(r.eol_reason, 'max_days');
      assertSameObject(r.summary, ref.summary, r.name);
    }
    assertSameDays(await srv.days(a[7].id), ref.days, 'a7');
    assertSameDays(await srv.days(bs[3].id, '', b), ref.days, 'b3');
    // fairness: team b's first run did not wait for all of team a's ten
    const started = (rs) => rs.map((r) => Date.parse(r.started_at));
    const aStart = started(runsA).sort((x, y) => x - y), bStart = started(runsB).sort((x, y) => x - y);
    assert.ok(bStart[0] < aStart[4], `b's first run started at ${bStart[0]}, a's fifth at ${aStart[4]}`);
    // oldest first within a team
    const aOrder = runsA.map((r) => Date.parse(r.started_at));
    for (let i = 1; i < aOrder.length; i++) assert.ok(aOrder[i] >= aOrder[i - 1], 'a oldest first');
    const m = (await srv.get('/metrics', { token: srv.admin })).text;
    assert.match(m, /^phevlife_runs\{status="done"\} 20$/m);
    assert.match(m, /^phevlife_days_computed_total 3000$/m);
    assert.match(m, /^phevlife_runs_finished_total\{status="done"\} 20$/m);
    assert.match(m, /^phevlife_queue_length 0$/m);
  } finally {
    await srv.cleanup();
  }
});

test('a team with --max-queued runs queued gets 429; other teams do not', { timeout: 60000 }, async () => {
  const srv = await new Server({ workers: 1, args: ['--max-queued', '3'] }).start();
  try {
    const other = await srv.newTeam('other');
    const first = await srv.run({ ...LONG, max_days: 20000 });
    await srv.waitRun(first.id, ['running']);
    const queued = [];
    for (let i = 0; i < 3; i++) queued.push(await srv.run({ ...LONG, max_days: 5 }));
    const r = await srv.post('/api/v1/runs', { ...LONG, max_days: 5 });
    assertProblem(r, 429);
    assert.equal(r.headers.get('retry-after'), '10');
    const o = await srv.post('/api/v1/runs', { ...LONG, max_days: 5 }, { token: other });
    assert.equal(o.status, 202);
    // cancelling frees a place
    assert.equal((await srv.post(`/api/v1/runs/${queued[0].id}/cancel`)).json.status, 'cancelled');
    assert.equal((await srv.post('/api/v1/runs', { ...LONG, max_days: 5 })).status, 202);
    assert.equal((await srv.post(`/api/v1/runs/${first.id}/cancel`)).json.status, 'cancelled');
  } finally {
    await srv.cleanup();
  }
});

test('kill -9 in the middle of a run, twice: it resumes and its days equal an uninterrupted run', { timeout: 120000 }, async () => {
  const dir = tempDir();
  dirs.push(dir);
  let srv = await new Server({ dir, workers: 1 }).start();
  const run = await srv.run(LONG);
  const behind = [await srv.run({ ...LONG, max_days: 20 }), await srv.run({ ...LONG, max_days: 30 })];
  const expected = uninterrupted();
  let seen = 0;
  for (const at of [100, 1200]) {
    await waitFor(`day ${at}`, async () => {
      const r = (await srv.get(`/api/v1/runs/${run.id}`)).json;
      if (r.status === 'done') throw new Error('the run finished before the kill');
      return r.days_done >= at;
    }, 60000, 5);
    await srv.kill9();
    srv = await new Server({ dir, workers: 1 }).start();
    assert.match(srv.out, /1 interrupted run\(s\) resume from their last committed day/);
    const r = (await srv.get(`/api/v1/runs/${run.id}`)).json;
    assert.ok(r.days_done >= at && r.days_done > seen, `${r.days_done} committed days survive`);
    seen = r.days_done;
    // the committed days are whole and gapless
    const days = await srv.days(run.id, `?to=${r.days_done}&fields=day`);
    assert.deepEqual(days.map((d) => d.day), Array.from({ length: r.days_done }, (_, i) => i + 1));
  }
  const done = await srv.waitRun(run.id, ['done'], 60000);
  const ref = await expected;
  assert.equal(done.days_done, ref.days.length);
  assert.equal(done.eol_reason, ref.summary.eol_reason);
  assertSameDays(await srv.days(run.id), ref.days, 'resumed run');
  assertSameObject(done.summary, ref.summary, 'resumed summary');
  // runs queued behind it survived both kills
  for (const [i, b] of behind.entries()) assert.equal((await srv.waitRun(b.id)).days_done, [20, 30][i]);
  await srv.stop();
});

test('SIGTERM checkpoints the running run; a restart resumes it and keeps the queued ones', { timeout: 120000 }, async () => {
  const dir = tempDir();
  dirs.push(dir);
  let srv = await new Server({ dir, workers: 1 }).start();
  const run = await srv.run(LONG);
  const queued = [];
  for (const n of [5, 6, 7]) queued.push(await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'cdcs', max_days: n }));
  await waitFor('day 300', async () => (await srv.get(`/api/v1/runs/${run.id}`)).json.days_done >= 300, 60000, 5);
  const exit = await srv.stop();
  assert.equal(exit.code, 0, srv.err);
  assert.match(srv.out, /SIGTERM: stopping; running runs are checkpointed/);
  assert.match(srv.out, /stopped/);
  srv = await new Server({ dir, workers: 1 }).start();
  const after = (await srv.get(`/api/v1/runs/${run.id}`)).json;
  assert.ok(after.days_done >= 300 && after.days_done < 3000, String(after.days_done));
  assert.doesNotMatch(srv.out, /interrupted run/, 'a clean stop leaves nothing to recover');
  const statuses = await Promise.all(queued.map(async (q) => (await srv.get(`/api/v1/runs/${q.id}`)).json.status));
  assert.ok(statuses.every((s) => s === 'queued'), statuses.join());
  const done = await srv.waitRun(run.id, ['done'], 60000);
  assertSameDays(await srv.days(run.id), (await uninterrupted()).days, 'run resumed after SIGTERM');
  assertSameObject(done.summary, (await uninterrupted()).summary, 'summary');
  for (const [i, q] of queued.entries()) assert.equal((await srv.waitRun(q.id)).days_done, 5 + i);
  // the token files are kept across restarts, and the same tokens work
  assert.equal((await srv.get('/api/v1/team')).json.name, 'default');
  await srv.stop();
});
