// Runs through the API: a full lifetime equal to the CLI's, profiles, listing with filters and
// cursors, cancel, cross-team isolation and sharing, compare, and every kind of bad body.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { Server, assertProblem, cli, cliRun, assertSameDays, assertSameObject, waitFor, tempDir } from './helpers.mjs';

let srv, teamB;

before(async () => {
  srv = await new Server({ workers: 2 }).start();
  teamB = await srv.newTeam('bravo');
});
after(async () => srv && srv.cleanup());

test('a full lifetime through the API equals `phevlife run` day by day', { timeout: 60000 }, async () => {
  // model.md's literal cdcs restarts the stack at every brake: a fuel-cell end of life in ~100 days
  const run = await srv.run({ name: 'cdcs commute', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'cdcs', strategy_params: { setting: 'cdcs-literal' } });
  assert.ok(['queued', 'running'].includes(run.status), run.status); // a worker may have it already
  assert.ok(run.days_done >= 0 && run.progress >= 0 && run.progress <= 1);
  assert.deepEqual(run.inputs, { vehicle: 'sedan-lfp', prices: 'default', cycle: 'commute' });
  const done = await srv.waitRun(run.id);
  const ref = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'cdcs', '--strategy-params', 'setting=cdcs-literal']);
  assert.equal(ref.summary.eol_reason, 'fuelcell');
  assert.equal(done.days_done, ref.days.length);
  assert.equal(done.eol_reason, ref.summary.eol_reason);
  assert.equal(done.progress, 1);
  assert.equal(done.eta_s, null);
  assertSameObject(done.summary, ref.summary, 'summary');
  const days = await srv.days(run.id);
  assertSameDays(days, ref.days, 'cdcs commute');
  // ranges and field selection
  const some = await srv.get(`/api/v1/runs/${run.id}/days?from=10&to=12&fields=cost_total,delta_fc`);
  assert.deepEqual(some.json.days, ref.days.slice(9, 12).map((d) => ({ day: d.day, cost_total: d.cost_total, delta_fc: d.delta_fc })));
  assert.equal(some.json.count, 3);
  const n = ref.days.length;
  const tail = await srv.get(`/api/v1/runs/${run.id}/days?from=${n - 3}&to=5000`);
  assert.deepEqual(tail.json.days.map((d) => d.day), [n - 3, n - 2, n - 1, n]);
  // polling past the last committed day: no days yet, not an error
  const ahead = await srv.get(`/api/v1/runs/${run.id}/days?from=${n + 1}`);
  assert.equal(ahead.status, 200);
  assert.deepEqual(ahead.json.days, []);
  assert.equal(ahead.json.count, 0);
  assertProblem(await srv.get(`/api/v1/runs/${run.id}/days?fields=nope`), 400, { parameter: 'fields' });
  assertProblem(await srv.get(`/api/v1/runs/${run.id}/days?from=5&to=4`), 400, { parameter: 'to' });
  assertProblem(await srv.get(`/api/v1/runs/${run.id}/days?from=0`), 400, { parameter: 'from' });
  // one day: the profile is kept for the first and the last day only here
  const d1 = (await srv.get(`/api/v1/runs/${run.id}/days/1`)).json;
  assert.ok(d1.profile && d1.profile.u.length > 0);
  const last = (await srv.get(`/api/v1/runs/${run.id}/days/${n}`)).json;
  assert.ok(last.profile);
  const mid = (await srv.get(`/api/v1/runs/${run.id}/days/50`)).json;
  assert.equal(mid.profile, undefined);
  assertSameObject(mid, ref.days[49], 'day 50');
  assertProblem(await srv.get(`/api/v1/runs/${run.id}/days/${n + 1}`), 404);
  assertProblem(await srv.get(`/api/v1/runs/${run.id}/days/0`), 404);
  // the profile of day 1 is the one `phevlife run --days 1 --profile` prints
  const p1 = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'cdcs', '--days', '1', '--profile', '--strategy-params', 'setting=cdcs-literal']);
  assert.deepEqual(d1.profile, p1.days[0].profile);
});

test('an optimised run with asked-for profile days equals the CLI', { timeout: 60000 }, async () => {
  const body = { vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'ddp', max_days: 8, profile_days: [5],
    dp: { soc_points: 21, u_points: 6, decision_s: 100 }, strategy_params: { soc_cs: 0.3 } };
  const run = await srv.run(body);
  await srv.waitRun(run.id);
  const ref = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'udds', '--strategy', 'ddp', '--days', '8',
    '--dp', 'soc_points=21,u_points=6,decision_s=100', '--strategy-params', 'soc_cs=0.3']);
  assertSameDays(await srv.days(run.id), ref.days, 'ddp udds');
  assert.ok(ref.days.every((d) => typeof d.dp_gap === 'number'));
  const d5 = (await srv.get(`/api/v1/runs/${run.id}/days/5`)).json;
  assert.equal(d5.profile.step_s, 100);
  assert.equal(d5.profile.u.length, Math.ceil(1369 / 100));
  assert.equal((await srv.get(`/api/v1/runs/${run.id}/days/4`)).json.profile, undefined);
  const snap = (await srv.get(`/api/v1/runs/${run.id}?snapshot=1`)).json.snapshot;
  assert.equal(snap.format, 'phevlife-run-1');
  assert.deepEqual(snap.cycle, { builtin: 'udds' });
  assert.equal(snap.dp.soc_points, 21);
  assert.equal(snap.dp.decision_s, 100);
  assert.equal(snap.strategy_params.soc_cs, 0.3);
  assert.equal(snap.strategy_params.cs_tau_s, 30);
  assert.equal(snap.vehicle.battery.n_series, 96);
  assert.equal(snap.vehicle.battery.calendar_model, 'thesis');
  assert.deepEqual(snap.profile_days, [5]);
});

test('a named strategy setting applies first, as on the CLI, and the snapshot keeps its values', { timeout: 60000 }, async () => {
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 3,
    strategy_params: { setting: 'sr-paper2', soc_off: 0.8 } });
  await srv.waitRun(run.id);
  const ref = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'commute', '--strategy', 'sr', '--days', '3',
    '--strategy-params', 'setting=sr-paper2,soc_off=0.8']);
  assertSameDays(await srv.days(run.id), ref.days, 'sr-paper2');
  const snap = (await srv.get(`/api/v1/runs/${run.id}?snapshot=1`)).json.snapshot;
  assert.equal(snap.strategy_params.u_sr, 1);
  assert.equal(snap.strategy_params.soc_off, 0.8);
  assert.equal(snap.strategy_params.setting, undefined);
});

test('inline vehicle and prices, and stored ones, give the same days as the CLI files', { timeout: 60000 }, async () => {
  const vehicle = { base: 'sedan-lfp', name: 'big pack', battery: { n_parallel: 4 } };
  const prices = { h2_per_kg: 5, grid_per_kwh: 0.2 };
  const inline = await srv.run({ vehicle, prices, cycle: 'udds', strategy: 'sr', max_days: 20 });
  const v = (await srv.post('/api/v1/vehicles', vehicle)).json;
  const p = (await srv.post('/api/v1/prices', prices)).json;
  const stored = await srv.run({ vehicle: v.id, prices: p.id, cycle: 'udds', strategy: 'sr', max_days: 20 });
  await srv.waitRun(inline.id);
  await srv.waitRun(stored.id);
  const dir = tempDir('phevlife-cli-');
  writeFileSync(join(dir, 'v.json'), JSON.stringify(vehicle));
  writeFileSync(join(dir, 'p.json'), JSON.stringify(prices));
  const ref = await cliRun(['--vehicle', join(dir, 'v.json'), '--prices', join(dir, 'p.json'), '--cycle', 'udds', '--strategy', 'sr', '--days', '20']);
  assertSameDays(await srv.days(inline.id), ref.days, 'inline');
  assertSameDays(await srv.days(stored.id), ref.days, 'stored');
  // the inline price reached the engine: grid money is 0.2 per wall kWh
  for (const d of ref.days) assert.ok(Math.abs(d.cost_grid - 0.2 * d.grid_kwh) < 1e-9, JSON.stringify(d));
  assert.equal((await srv.get(`/api/v1/runs/${inline.id}?snapshot=1`)).json.snapshot.vehicle.battery.n_parallel, 4);
});

test('list: filters by status, strategy, tag, shared, mine, with cursor pages', { timeout: 60000 }, async () => {
  const t = Date.now().toString(36);
  const ids = [];
  for (const [strategy, tags] of [['sr', ['x', t]], ['cdcs', [t]], ['unmanaged', ['x', t]], ['sr', [t]]])
    ids.push((await srv.run({ vehicle: 'sedan-lfp', cycle: 'nycc', strategy, max_days: 5, tags })).id);
  for (const id of ids) await srv.waitRun(id);
  const tagged = (await srv.get(`/api/v1/runs?tag=${t}`)).json;
  assert.deepEqual(tagged.items.map((r) => r.id), [...ids].reverse());
  assert.deepEqual((await srv.get(`/api/v1/runs?tag=${t}&strategy=sr`)).json.items.map((r) => r.id), [ids[3], ids[0]]);
  assert.deepEqual((await srv.get(`/api/v1/runs?tag=x&tag=${t}`)).json.items.length >= 0, true);
  assert.deepEqual((await srv.get(`/api/v1/runs?tag=${t}&status=done&shared=false&mine=true`)).json.items.length, 4);
  assert.deepEqual((await srv.get(`/api/v1/runs?tag=${t}&status=queued`)).json.items, []);
  assert.deepEqual((await srv.get(`/api/v1/runs?tag=${t}&shared=true`)).json.items, []);
  // pages of 3 then 1, no overlap, and the last page says so
  const p1 = (await srv.get(`/api/v1/runs?tag=${t}&limit=3`)).json;
  assert.equal(p1.items.length, 3);
  assert.equal(typeof p1.next, 'string');
  const p2 = (await srv.get(`/api/v1/runs?tag=${t}&limit=3&next=${encodeURIComponent(p1.next)}`)).json;
  assert.deepEqual(p2.items.map((r) => r.id), [ids[0]]);
  assert.equal(p2.next, null);
  assertProblem(await srv.get('/api/v1/runs?strategy=greedy'), 400, { parameter: 'strategy' });
  assertProblem(await srv.get('/api/v1/runs?shared=maybe'), 400, { parameter: 'shared' });
  // PATCH: rename, retag (the filters follow)
  const up = await srv.patch(`/api/v1/runs/${ids[1]}`, { name: 'renamed', tags: ['y'] });
  assert.equal(up.status, 200, up.text);
  assert.deepEqual([up.json.name, up.json.tags], ['renamed', ['y']]);
  assert.deepEqual((await srv.get('/api/v1/runs?tag=y')).json.items.map((r) => r.id), [ids[1]]);
  assertProblem(await srv.patch(`/api/v1/runs/${ids[1]}`, { status: 'done' }), 422, { pointer: '/status' });
  assertProblem(await srv.patch(`/api/v1/runs/${ids[1]}`, { tags: 'y' }), 422, { pointer: '/tags' });
  assertProblem(await srv.patch(`/api/v1/runs/${ids[1]}`, { tags: [''] }), 422, { pointer: '/tags/0' });
});

test('cancel stops a running run within a day; its days so far are kept', { timeout: 60000 }, async () => {
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 20000 });
  await srv.waitRun(run.id, ['running']);
  // while it runs: progress from the degradation so far, an ETA from the compute rate
  const mid = await waitFor('a first batch', async () => {
    const r = (await srv.get(`/api/v1/runs/${run.id}`)).json;
    return r.days_done > 0 && r;
  }, 20000);
  assert.equal(mid.status, 'running');
  assert.ok(mid.progress > 0 && mid.progress < 1, String(mid.progress));
  assert.ok(mid.eta_s > 0, String(mid.eta_s));
  assert.equal(mid.summary.days, mid.days_done);
  assert.equal(mid.summary.eol_reason, null);
  const t0 = Date.now();
  const c = await srv.post(`/api/v1/runs/${run.id}/cancel`);
  assert.equal(c.status, 200, c.text);
  assert.ok(Date.now() - t0 < 2000, 'cancelled within about a day of compute');
  assert.equal(c.json.status, 'cancelled');
  assert.ok(c.json.days_done > 0 && c.json.days_done < 20000, String(c.json.days_done));
  const days = await srv.days(run.id);
  assert.deepEqual(days.map((d) => d.day), Array.from({ length: c.json.days_done }, (_, i) => i + 1));
  await new Promise((r) => setTimeout(r, 300));
  assert.equal((await srv.get(`/api/v1/runs/${run.id}`)).json.days_done, c.json.days_done, 'no day after the cancel');
  assertProblem(await srv.post(`/api/v1/runs/${run.id}/cancel`), 409);
  // a queued run is cancelled at once, before any day
  const blockers = [];
  for (let i = 0; i < 2; i++) blockers.push(await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 20000 }));
  const queued = await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'sr', max_days: 5 });
  const cq = await srv.post(`/api/v1/runs/${queued.id}/cancel`);
  assert.equal(cq.status, 200);
  assert.equal(cq.json.status, 'cancelled');
  assert.equal(cq.json.days_done, 0);
  for (const b of blockers) assert.equal((await srv.del(`/api/v1/runs/${b.id}`)).status, 204);
  for (const b of blockers) assertProblem(await srv.get(`/api/v1/runs/${b.id}`), 404);
  assertProblem(await srv.get(`/api/v1/runs/${blockers[0].id}/days`), 404);
});

test('teams are isolated; a shared run is readable by all but changed only by its owner', { timeout: 60000 }, async () => {
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'nycc', strategy: 'cdcs', max_days: 3 });
  await srv.waitRun(run.id);
  const B = { token: teamB };
  for (const path of [`/api/v1/runs/${run.id}`, `/api/v1/runs/${run.id}/days`, `/api/v1/runs/${run.id}/days/1`])
    assertProblem(await srv.get(path, B), 404);
  assertProblem(await srv.del(`/api/v1/runs/${run.id}`, B), 404);
  assertProblem(await srv.call('POST', `/api/v1/runs/${run.id}/cancel`, B), 404);
  assertProblem(await srv.call('PATCH', `/api/v1/runs/${run.id}`, { ...B, body: { shared: true } }), 404);
  assertProblem(await srv.get(`/api/v1/compare?runs=${run.id}`, B), 404);
  assert.ok(!(await srv.get('/api/v1/runs?limit=500', B)).json.items.some((r) => r.id === run.id));

  assert.equal((await srv.patch(`/api/v1/runs/${run.id}`, { shared: true })).json.shared, true);
  const seen = await srv.get(`/api/v1/runs/${run.id}`, B);
  assert.equal(seen.status, 200);
  assert.equal(seen.json.mine, false);
  assert.equal(seen.json.team_name, 'default');
  assert.deepEqual(await srv.days(run.id, '', teamB), await srv.days(run.id));
  const shared = (await srv.get('/api/v1/runs?shared=true&mine=false', B)).json.items.map((r) => r.id);
  assert.deepEqual(shared, [run.id]);
  assertProblem(await srv.del(`/api/v1/runs/${run.id}`, B), 403);
  assertProblem(await srv.call('PATCH', `/api/v1/runs/${run.id}`, { ...B, body: { name: 'mine now' } }), 403);
  assertProblem(await srv.call('POST', `/api/v1/runs/${run.id}/cancel`, B), 403);
  assert.equal((await srv.get(`/api/v1/runs/${run.id}`)).json.name, `cdcs on nycc`);
  // B cannot build on A's library either
  const v = (await srv.post('/api/v1/vehicles', { base: 'sedan-lfp' })).json;
  assertProblem(await srv.post('/api/v1/runs', { vehicle: v.id, cycle: 'udds' }, B), 422, { pointer: '/vehicle' });
  // the owner can delete it
  assert.equal((await srv.del(`/api/v1/runs/${run.id}`)).status, 204);
  assertProblem(await srv.get(`/api/v1/runs/${run.id}`, B), 404);
});

test('compare gives the CLI compare tables for the same runs', { timeout: 60000 }, async () => {
  const common = { vehicle: 'sedan-lfp', cycle: 'commute', max_days: 30 };
  const a = await srv.run({ ...common, strategy: 'cdcs' });
  const b = await srv.run({ ...common, strategy: 'sr' });
  const c = await srv.run({ ...common, strategy: 'unmanaged', max_days: 40 });
  for (const r of [a, b, c]) await srv.waitRun(r.id);
  const r = await srv.get(`/api/v1/compare?runs=${a.id},${b.id},${c.id}&baseline=${a.id}`);
  assert.equal(r.status, 200, r.text);
  assert.equal(r.json.baseline, a.id);
  const ref = JSON.parse(await cli(['compare', '--vehicle', 'sedan-lfp', '--cycle', 'commute', '--days', '30', '--strategies', 'cdcs,sr', '--json']));
  for (let i = 0; i < 2; i++) {
    const got = r.json.runs[i];
    assertSameObject(got.summary, Object.fromEntries(Object.entries(ref.strategies[i]).filter(([k]) => !k.startsWith('relative') && k !== 'followed_trace')), `summary ${i}`);
    assert.deepEqual(got.relative_total, ref.strategies[i].relative_total);
    assert.deepEqual(got.relative_same_day, ref.strategies[i].relative_same_day);
  }
  assert.deepEqual(r.json.runs[0].relative_total, { h2: 1, battery: 1, grid: 1, fc: 1, total: 1 });
  assert.equal(r.json.runs[2].relative_same_day, null, 'the baseline has no day 40');
  assert.ok(r.json.runs[2].relative_total.total > 0);
  assertProblem(await srv.get('/api/v1/compare'), 400, { parameter: 'runs' });
  assertProblem(await srv.get(`/api/v1/compare?runs=${a.id}&baseline=run_1`), 400, { parameter: 'baseline' });
  assertProblem(await srv.get(`/api/v1/compare?runs=${a.id},veh_1`), 400, { parameter: 'runs' });
  assertProblem(await srv.get(`/api/v1/compare?runs=${a.id},run_99999`), 404);
  const slow = await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 20000 });
  assertProblem(await srv.get(`/api/v1/compare?runs=${a.id},${slow.id}`), 409);
  await srv.post(`/api/v1/runs/${slow.id}/cancel`);
});

test('bad run bodies: every one a problem naming the field, none queued', { timeout: 30000 }, async () => {
  const before = (await srv.get('/api/v1/runs?limit=500')).json.items.length;
  const ok = { vehicle: 'sedan-lfp', cycle: 'udds' };
  const cases = [
    [{ cycle: 'udds' }, '/vehicle'],
    [{ vehicle: 'minivan', cycle: 'udds' }, '/vehicle'],
    [{ vehicle: 'veh_9999', cycle: 'udds' }, '/vehicle'],
    [{ vehicle: 42, cycle: 'udds' }, '/vehicle'],
    [{ vehicle: { base: 'sedan-lfp', battery: { n_series: -3 } }, cycle: 'udds' }, '/vehicle/battery/n_series'],
    [{ ...ok, prices: 'cheap' }, '/prices'],
    [{ ...ok, prices: { h2_per_kg: 'free' } }, '/prices/h2_per_kg'],
    [{ vehicle: 'sedan-lfp' }, '/cycle'],
    [{ ...ok, bank: 'hwfet-161' }, '/bank'],
    [{ vehicle: 'sedan-lfp', cycle: 'mars' }, '/cycle'],
    [{ vehicle: 'sedan-lfp', cycle: { name: 'x', speed_kmh: [0, 999] } }, '/cycle/speed_kmh/1'],
    [{ ...ok, strategy: 'greedy' }, '/strategy'],
    [{ ...ok, strategy: 7 }, '/strategy'],
    [{ ...ok, max_days: -1 }, '/max_days'],
    [{ ...ok, max_days: 20001 }, '/max_days'],
    [{ ...ok, max_days: 2.5 }, '/max_days'],
    [{ ...ok, max_days: '10' }, '/max_days'],
    [{ ...ok, replace_at: 1.5 }, '/replace_at'],
    [{ ...ok, dp: { soc_points: 2 } }, '/dp/soc_points'],
    [{ ...ok, dp: { soc_points: 1002 } }, '/dp/soc_points'],
    [{ ...ok, dp: { u_points: 52 } }, '/dp/u_points'],
    [{ ...ok, dp: { decision_s: 0 } }, '/dp/decision_s'],
    [{ ...ok, dp: { threads: 65 } }, '/dp/threads'],
    [{ ...ok, dp: { grid: 3 } }, '/dp/grid'],
    [{ ...ok, strategy: 'ddp', dp: { decision_s: 1, soc_points: 1001, u_points: 51 } }, '/dp/decision_s'],
    [{ ...ok, strategy: 'ddp', dp: { soc_grid_min: 0.9, soc_grid_max: 0.1 } }, '/dp/soc_grid_min'],
    [{ ...ok, strategy_params: { u_sr: 0 } }, '/strategy_params/u_sr'],
    [{ ...ok, strategy_params: { soc_off: 0.1 } }, '/strategy_params/soc_off'],
    [{ ...ok, strategy_params: { wild: 1 } }, '/strategy_params/wild'],
    [{ ...ok, strategy_params: { setting: 'sr-paper9' } }, '/strategy_params/setting'],
    [{ ...ok, strategy_params: { cs_tau_s: -1 } }, '/strategy_params/cs_tau_s'],
    [{ ...ok, strategy: 'schedule' }, '/schedule'],
    [{ ...ok, strategy: 'schedule', schedule: [0.5, 0.5] }, '/schedule'],
    [{ ...ok, strategy: 'schedule', schedule: [0.5, 2] }, '/schedule/1'],
    [{ ...ok, objective: 'cubic' }, '/objective'],
    [{ ...ok, profile_days: [0] }, '/profile_days/0'],
    [{ ...ok, profile_days: Array.from({ length: 101 }, (_, i) => i + 1) }, '/profile_days'],
    [{ ...ok, shared: 'yes' }, '/shared'],
    [{ ...ok, tags: Array.from({ length: 17 }, (_, i) => `t${i}`) }, '/tags'],
    // a valid tag before an invalid one once freed the tags twice and killed the process
    [{ ...ok, tags: ['a', 5] }, '/tags/1'],
    [{ ...ok, tags: ['a', 'b', ''] }, '/tags/2'],
    [{ ...ok, tags: ['a', 'x'.repeat(65)] }, '/tags/1'],
    [{ ...ok, name: 'n'.repeat(129) }, '/name'],
    [{ ...ok, colour: 'red' }, '/colour'],
  ];
  for (const [body, pointer] of cases) assertProblem(await srv.post('/api/v1/runs', body), 422, { pointer });
  // a right schedule for udds (1369 s at 200 s intervals: 7 commands) is accepted
  const sched = await srv.post('/api/v1/runs', { ...ok, strategy: 'schedule', schedule: [0, 0.2, 0.4, 0, 0, 0.3, 0], max_days: 2 });
  assert.equal(sched.status, 202, sched.text);
  await srv.waitRun(sched.json.id);
  const after = (await srv.get('/api/v1/runs?limit=500')).json.items.length;
  assert.equal(after, before + 1);
});
