// A team's inputs: vehicles, price sets, uploaded cycles (JSON and CSV) and Markov banks, with
// their validation errors, team isolation and the 409 on deleting what an active run uses.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { Server, assertProblem, cli, cliRun, assertSameDays, assertSameObject, tempDir, idPattern } from './helpers.mjs';

let srv, other;

before(async () => {
  srv = await new Server({ workers: 2 }).start();
  other = await srv.newTeam('other');
});
after(async () => srv && srv.cleanup());

test('vehicles: create from a preset base, list, get, isolation, delete', { timeout: 20000 }, async () => {
  const body = { base: 'sedan-lfp', name: 'four strings', battery: { n_parallel: 4 } };
  const r = await srv.post('/api/v1/vehicles', body);
  assert.equal(r.status, 201, r.text);
  assert.match(r.json.id, idPattern('veh'));
  assert.equal(r.headers.get('location'), `/api/v1/vehicles/${r.json.id}`);
  assert.equal(r.json.name, 'four strings');
  assert.equal(r.json.n_parallel, 4);
  assert.equal(r.json.n_series, 96);
  // stored complete: every group and field, as the CLI's encoder writes it
  const full = r.json.vehicle;
  assert.deepEqual(Object.keys(full), ['name', 'drivetrain', 'battery', 'fuelcell', 'charger']);
  assert.equal(full.battery.n_parallel, 4);
  assert.equal(full.fuelcell.power_max_w, 62000);
  const got = await srv.get(`/api/v1/vehicles/${r.json.id}`);
  assert.deepEqual(got.json, r.json);
  const list = await srv.get('/api/v1/vehicles');
  assert.deepEqual(list.json.items.map((v) => v.id), [r.json.id]);
  assert.ok(!('vehicle' in list.json.items[0]), 'lists carry no bodies');
  assertProblem(await srv.get(`/api/v1/vehicles/${r.json.id}`, { token: other }), 404);
  assertProblem(await srv.del(`/api/v1/vehicles/${r.json.id}`, { token: other }), 404);
  assert.deepEqual((await srv.get('/api/v1/vehicles', { token: other })).json.items, []);
  assert.equal((await srv.del(`/api/v1/vehicles/${r.json.id}`)).status, 204);
  assertProblem(await srv.get(`/api/v1/vehicles/${r.json.id}`), 404);
  assertProblem(await srv.del(`/api/v1/vehicles/${r.json.id}`), 404);
});

test('vehicles: every bad body is a 422 naming the field', async () => {
  const cases = [
    [{ base: 'sedan-lfp', battery: { n_series: 0 } }, '/battery/n_series'],
    [{ base: 'sedan-lfp', battery: { n_series: 4.5 } }, '/battery/n_series'],
    [{ base: 'sedan-lfp', battery: { cell_capacity_ah: 'big' } }, '/battery/cell_capacity_ah'],
    [{ base: 'sedan-lfp', battery: { n_parralel: 3 } }, '/battery/n_parralel'],
    [{ base: 'sedan-lfp', charger: { efficiency: { x: [0, 1], y: [0.9] } } }, '/charger/efficiency'],
    [{ base: 'minivan' }, '/base'],
    [{ name: 'incomplete', battery: {} }, undefined],
  ];
  for (const [body, pointer] of cases) {
    const r = await srv.post('/api/v1/vehicles', body);
    assertProblem(r, 422, pointer === undefined ? {} : { pointer });
    assert.ok(r.json.pointer.startsWith('/'), r.text);
  }
  assertProblem(await srv.post('/api/v1/vehicles', [1]), 422);
  assert.deepEqual((await srv.get('/api/v1/vehicles')).json.items, []);
});

test('prices: partial bodies over a base, named by ?name=, validated', async () => {
  const r = await srv.call('POST', '/api/v1/prices?name=euro', { body: { base: 'paper1', currency: 'EUR', h2_per_kg: 9 } });
  assert.equal(r.status, 201, r.text);
  assert.match(r.json.id, idPattern('prc'));
  assert.equal(r.json.name, 'euro');
  assert.deepEqual(r.json.prices, { h2_per_kg: 9, battery_per_kwh: 500, grid_per_kwh: 0.1, fc_per_kw: 55, currency: 'EUR' });
  assertProblem(await srv.post('/api/v1/prices', { h2_per_kg: -1 }), 422, { pointer: '/h2_per_kg' });
  assertProblem(await srv.post('/api/v1/prices', { h2_per_kg: 2e6 }), 422, { pointer: '/h2_per_kg' });
  assertProblem(await srv.post('/api/v1/prices', { grid: 0.1 }), 422, { pointer: '/grid' });
  assertProblem(await srv.post('/api/v1/prices', { currency: 'TOOLONGX' }), 422, { pointer: '/currency' });
  assertProblem(await srv.call('POST', `/api/v1/prices?name=${'n'.repeat(64)}`, { body: {} }), 400, { parameter: 'name' });
  const list = await srv.get('/api/v1/prices');
  assert.deepEqual(list.json.items.map((p) => p.name), ['euro']);
  assertProblem(await srv.get(`/api/v1/prices/${r.json.id}`, { token: other }), 404);
});

test('cycles: built-ins listed first, JSON and CSV uploads, samples, errors', { timeout: 20000 }, async () => {
  const list0 = await srv.get('/api/v1/cycles');
  assert.deepEqual(list0.json.items.map((c) => c.id), ['udds', 'hwfet', 'us06', 'nycc', 'la92', 'ftp', 'commute', 'udds-lsv']);
  assert.ok(list0.json.items.every((c) => c.builtin));
  const udds = await srv.get('/api/v1/cycles/udds?samples=1');
  assert.equal(udds.json.samples, 1370);
  assert.equal(udds.json.speed_kmh.length, 1370);
  assert.equal((await srv.get('/api/v1/cycles/udds')).json.speed_kmh, undefined);
  const commute = await srv.get('/api/v1/cycles/commute');
  assert.equal(commute.json.pauses.length, 1);
  assert.equal(commute.json.pauses[0].duration_s, 28800);

  const speeds = [0, 10, 20, 30, 30, 20, 10, 0];
  const j = await srv.post('/api/v1/cycles', { name: 'ramp', speed_kmh: speeds });
  assert.equal(j.status, 201, j.text);
  assert.match(j.json.id, idPattern('cyc'));
  assert.equal(j.json.samples, 8);
  assert.equal(j.json.driving_s, 7);
  // distance by the trapezoid rule: sum of (v_k + v_k+1)/2 over 1 s steps, in km
  assert.ok(Math.abs(j.json.distance_km - 120 / 3.6 / 1000) < 1e-12, String(j.json.distance_km));
  assert.equal(j.json.max_speed_kmh, 30);
  const back = await srv.get(`/api/v1/cycles/${j.json.id}?samples=true`);
  assert.deepEqual(back.json.speed_kmh, speeds);

  const csv = 'time_s,speed_kmh\n0,0\n1,5\n2,12.5\n3,0\n';
  const c = await srv.call('POST', '/api/v1/cycles?name=tiny', { raw: csv, headers: { 'content-type': 'text/csv' } });
  assert.equal(c.status, 201, c.text);
  assert.equal(c.json.name, 'tiny');
  assert.equal(c.json.samples, 4);
  assert.equal(c.json.max_speed_kmh, 12.5);

  assertProblem(await srv.post('/api/v1/cycles', { name: 'fast', speed_kmh: [0, 10, 300] }), 422, { pointer: '/speed_kmh/2' });
  assertProblem(await srv.post('/api/v1/cycles', { name: 'neg', speed_kmh: [0, -1] }), 422, { pointer: '/speed_kmh/1' });
  assertProblem(await srv.post('/api/v1/cycles', { name: 'text', speed_kmh: [0, 'x'] }), 422, { pointer: '/speed_kmh/1' });
  assertProblem(await srv.post('/api/v1/cycles', { name: 'one', speed_kmh: [0] }), 422, { pointer: '/speed_kmh' });
  assertProblem(await srv.post('/api/v1/cycles', { speed_kmh: [0, 1] }), 422, { pointer: '/name' });
  assertProblem(await srv.post('/api/v1/cycles', { name: 'x', speed_kmh: [0, 1], extra: 1 }), 422, { pointer: '/extra' });
  assertProblem(await srv.post('/api/v1/cycles', { name: 'x', builtin: 'udds' }), 422, { pointer: '/builtin' });
  assertProblem(await srv.post('/api/v1/cycles', { name: 'x'.repeat(64), speed_kmh: [0, 1] }), 422, { pointer: '/name' });
  const badCsv = await srv.call('POST', '/api/v1/cycles', { raw: 'time_s,speed_kmh\n0,0\n2,5\n', headers: { 'content-type': 'text/csv' } });
  assertProblem(badCsv, 422);
  assert.match(badCsv.json.detail, /line 3/);

  const list = await srv.get('/api/v1/cycles?limit=1');
  assert.equal(list.json.items.length, 9, '8 built-ins do not count against the page');
  assert.equal(list.json.items[8].id, c.json.id);
  const rest = await srv.get(`/api/v1/cycles?limit=1&next=${list.json.next}`);
  assert.deepEqual(rest.json.items.map((x) => x.id), [j.json.id]);
  assertProblem(await srv.get(`/api/v1/cycles/${j.json.id}`, { token: other }), 404);
  assertProblem(await srv.del('/api/v1/cycles/udds'), 409);
  assert.equal((await srv.del(`/api/v1/cycles/${c.json.id}`)).status, 204);
});

test('an uploaded cycle runs like the CLI reading the same CSV', { timeout: 30000 }, async () => {
  const rows = ['time_s,speed_kmh'];
  for (let t = 0; t <= 600; t++) rows.push(`${t},${(50 * Math.sin(Math.PI * t / 600) ** 2).toFixed(3)}`);
  const text = rows.join('\n') + '\n';
  const up = await srv.call('POST', '/api/v1/cycles?name=wave.csv', { raw: text, headers: { 'content-type': 'text/csv' } });
  assert.equal(up.status, 201, up.text);
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: up.json.id, strategy: 'sr', max_days: 15 });
  await srv.waitRun(run.id);
  const dir = tempDir();
  writeFileSync(join(dir, 'wave.csv'), text);
  const ref = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', join(dir, 'wave.csv'), '--strategy', 'sr', '--days', '15']);
  assertSameDays(await srv.days(run.id), ref.days, 'csv cycle');
});

test('deleting a vehicle, price set or cycle an active run uses is a 409', { timeout: 60000 }, async () => {
  const v = (await srv.post('/api/v1/vehicles', { base: 'sedan-lfp', name: 'busy' })).json;
  const p = (await srv.post('/api/v1/prices', {})).json;
  const c = (await srv.post('/api/v1/cycles', { name: 'loop', speed_kmh: Array.from({ length: 400 }, (_, i) => 40 * Math.sin(Math.PI * i / 399)) })).json;
  const run = await srv.run({ vehicle: v.id, prices: p.id, cycle: c.id, strategy: 'sr', max_days: 20000, replace_at: 0.9 });
  assert.deepEqual(run.inputs, { vehicle: v.id, prices: p.id, cycle: c.id });
  await srv.waitRun(run.id, ['running']);
  assertProblem(await srv.del(`/api/v1/vehicles/${v.id}`), 409);
  assertProblem(await srv.del(`/api/v1/prices/${p.id}`), 409);
  assertProblem(await srv.del(`/api/v1/cycles/${c.id}`), 409);
  assert.equal((await srv.post(`/api/v1/runs/${run.id}/cancel`)).json.status, 'cancelled');
  assert.equal((await srv.del(`/api/v1/vehicles/${v.id}`)).status, 204);
  assert.equal((await srv.del(`/api/v1/prices/${p.id}`)).status, 204);
  assert.equal((await srv.del(`/api/v1/cycles/${c.id}`)).status, 204);
  // the run keeps its frozen inputs
  const snap = (await srv.get(`/api/v1/runs/${run.id}?snapshot=1`)).json.snapshot;
  assert.equal(snap.vehicle.name, 'busy');
  assert.equal(snap.cycle.speed_kmh.length, 400);
});

test('banks: generated on a worker, equal to `phevlife bank`, cycles as JSON and CSV', { timeout: 60000 }, async () => {
  const params = { name: 'small', seed_cycle: 'hwfet', count: 6, target_km: 40, seed: 7 };
  const r = await srv.post('/api/v1/banks', params);
  assert.equal(r.status, 202, r.text);
  assert.match(r.json.id, idPattern('bank'));
  assert.equal(r.headers.get('location'), `/api/v1/banks/${r.json.id}`);
  assert.ok(['queued', 'running', 'done'].includes(r.json.status));
  let bank;
  const deadline = Date.now() + 30000;
  do {
    bank = (await srv.get(`/api/v1/banks/${r.json.id}`)).json;
    if (bank.status !== 'done') await new Promise((res) => setTimeout(res, 50));
  } while (bank.status !== 'done' && bank.status !== 'failed' && Date.now() < deadline);
  assert.equal(bank.status, 'done', JSON.stringify(bank));
  assert.equal(bank.params.count, 6);
  assert.equal(bank.seed_cycle, 'hwfet');
  assert.ok(bank.stats.mean.distance_km > 39.5 && bank.stats.mean.distance_km < 40.5, JSON.stringify(bank.stats));
  assert.equal(bank.stats.cycles, undefined);
  const withCycles = (await srv.get(`/api/v1/banks/${r.json.id}?cycles=1`)).json;
  assert.equal(withCycles.stats.cycles.distance_km.length, 6);

  const dir = tempDir();
  const file = join(dir, 'small.json');
  await cli(['bank', '--seed-cycle', 'hwfet', '--count', '6', '--target-km', '40', '--seed', '7', '--out', file]);
  const csvCli = await cli(['bank', '--show', file, '--index', '3', '--csv']);
  const csvApi = await srv.get(`/api/v1/banks/${r.json.id}/cycles/3?format=csv`);
  assert.equal(csvApi.status, 200);
  assert.match(csvApi.headers.get('content-type'), /^text\/csv/);
  assert.equal(csvApi.text, csvCli);
  const viaAccept = await srv.get(`/api/v1/banks/${r.json.id}/cycles/3`, { headers: { accept: 'text/csv' } });
  assert.equal(viaAccept.text, csvCli);
  const one = (await srv.get(`/api/v1/banks/${r.json.id}/cycles/3`)).json;
  assert.equal(one.index, 3);
  assert.equal(one.speed_kmh.length, csvCli.trim().split('\n').length - 1);
  assert.equal(one.stats.distance_km, withCycles.stats.cycles.distance_km[3]);
  assertProblem(await srv.get(`/api/v1/banks/${r.json.id}/cycles/6`), 404);
  assertProblem(await srv.get(`/api/v1/banks/${r.json.id}/cycles/-1`), 404);
  assertProblem(await srv.get(`/api/v1/banks/${r.json.id}`, { token: other }), 404);

  // a run on the bank equals the CLI's run on the same bank file
  const run = await srv.run({ vehicle: 'sedan-lfp', bank: r.json.id, strategy: 'cdcs', max_days: 12 });
  assert.equal(run.inputs.bank, r.json.id);
  await srv.waitRun(run.id);
  const ref = await cliRun(['--vehicle', 'sedan-lfp', '--bank', file, '--strategy', 'cdcs', '--days', '12']);
  assertSameDays(await srv.days(run.id), ref.days, 'bank run');
  assert.ok(ref.days.every((d) => /^hwfet-40#\d$/.test(d.cycle)), ref.days[0].cycle);

  const list = await srv.get('/api/v1/banks');
  assert.deepEqual(list.json.items.map((b) => b.id), ['hwfet-161', r.json.id]);
  const preset = (await srv.get('/api/v1/banks/hwfet-161')).json;
  assert.equal(preset.params.count, 1000);
  assert.ok(preset.stats.rejections >= 0);
  assertProblem(await srv.del('/api/v1/banks/hwfet-161'), 409);
  assert.equal((await srv.del(`/api/v1/banks/${r.json.id}`)).status, 204);
  assertProblem(await srv.get(`/api/v1/banks/${r.json.id}`), 404);
});

test('banks: bad parameters are refused with 422 before any work', async () => {
  const cases = [
    [{ seed_cycle: 'hwfet', count: 0 }, '/count'],
    [{ seed_cycle: 'hwfet', count: 10001 }, '/count'],
    [{ seed_cycle: 'hwfet', count: 2.5 }, '/count'],
    [{ seed_cycle: 'hwfet', target_km: 0 }, '/target_km'],
    [{ seed_cycle: 'hwfet', target_km: 1001 }, '/target_km'],
    [{ seed_cycle: 'hwfet', seed: -1 }, '/seed'],
    [{ seed_cycle: 'hwfet', max_attempts: 0 }, '/max_attempts'],
    [{ seed_cycle: 'hwfet', tolerances: { pke_rel: -1 } }, '/tolerances/pke_rel'],
    [{ seed_cycle: 'hwfet', tolerances: { nope: 1 } }, '/tolerances/nope'],
    [{ seed_cycle: 'nowhere' }, '/seed_cycle'],
    [{ seed_cycle: 'cyc_999' }, '/seed_cycle'],
    [{ seed_cycle: { name: 'flat', speed_kmh: [0, 0, 0, 0] } }, '/seed_cycle'],
    [{ count: 5 }, '/seed_cycle'],
    [{ seed_cycle: 'hwfet', colour: 'red' }, '/colour'],
  ];
  for (const [body, pointer] of cases) assertProblem(await srv.post('/api/v1/banks', body), 422, { pointer });
  const list = await srv.get('/api/v1/banks');
  assert.deepEqual(list.json.items.map((b) => b.id), ['hwfet-161']);
});

test('a run on a bank that is not done yet is a 409', { timeout: 30000 }, async () => {
  const big = await srv.post('/api/v1/banks', { seed_cycle: 'hwfet', count: 3000, target_km: 300, seed: 3 });
  assert.equal(big.status, 202);
  // 3000 cycles of 300 km take seconds to generate; the run is posted at once
  const r = await srv.post('/api/v1/runs', { vehicle: 'sedan-lfp', bank: big.json.id });
  assertProblem(r, 409, { pointer: '/bank' });
  assert.match(r.json.detail, /is (queued|running), not done/);
  assert.equal((await srv.del(`/api/v1/banks/${big.json.id}`)).status, 204);
  assertProblem(await srv.post('/api/v1/runs', { vehicle: 'sedan-lfp', bank: 'bank_424242' }), 422, { pointer: '/bank' });
  assertProblem(await srv.post('/api/v1/runs', { vehicle: 'sedan-lfp', bank: 'nonesuch' }), 422, { pointer: '/bank' });
});
