// Figures the dashboard reads from the API instead of computing them itself (issue 12): each
// vehicle's nominal pack energy and the optimiser's grid limits and defaults, checked against
// the engine as the CLI runs it.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFile } from 'node:child_process';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { Server, cliRun, tempDir } from './helpers.mjs';

const BIN = process.env.PHEVLIFE_BIN || 'build/phevlife';
let srv;

before(async () => { srv = await new Server({ workers: 1 }).start(); });
after(async () => srv && srv.cleanup());

// `phevlife ARGS...` expected to fail: its exit code and stderr.
function cliError(args) {
  return new Promise((res) => {
    execFile(BIN, args, { timeout: 60000 }, (err, stdout, stderr) => res({ code: err ? err.code : 0, stderr }));
  });
}

// The day's wear is priced at battery_per_kwh x the nominal pack energy per unit of delta_b
// (model.md 8), so the pack energy the engine used is cost_battery / (delta_b x price) on day 1.
async function enginePackKwh(vehicle) {
  const price = 1000;
  const { days } = await cliRun(['--vehicle', vehicle, '--cycle', 'udds', '--strategy', 'cdcs', '--days', '1', '--prices', `battery=${price}`]);
  return days[0].cost_battery / (days[0].delta_b * price);
}

function assertClose(a, b, rel, label) {
  assert.ok(Math.abs(a - b) <= rel * Math.abs(b), `${label}: served ${a}, engine ${b}`);
}

test('every preset and team vehicle carries the pack energy the engine prices its wear with', { timeout: 60000 }, async () => {
  const presets = (await srv.get('/api/v1/presets', { token: null })).json;
  assert.ok(presets.vehicles.length >= 2);
  for (const v of presets.vehicles) {
    assert.equal(typeof v.pack_kwh, 'number', v.name);
    assertClose(v.pack_kwh, await enginePackKwh(v.name), 1e-12, v.name);
  }
  const sedan = presets.vehicles.find((v) => v.name === 'sedan-lfp');
  // a team vehicle with twice the strings in parallel: twice the energy, served on create, get, list
  const created = await srv.post('/api/v1/vehicles', { base: 'sedan-lfp', battery: { n_parallel: 2 * sedan.vehicle.battery.n_parallel } });
  assert.equal(created.status, 201, created.text);
  assertClose(created.json.pack_kwh, 2 * sedan.pack_kwh, 1e-12, 'created');
  const dir = tempDir();
  const file = join(dir, 'v.json');
  writeFileSync(file, JSON.stringify(created.json.vehicle));
  assertClose(created.json.pack_kwh, await enginePackKwh(file), 1e-12, 'the same vehicle in the CLI');
  const got = await srv.get(`/api/v1/vehicles/${created.json.id}`);
  assert.equal(got.json.pack_kwh, created.json.pack_kwh);
  const listed = (await srv.get('/api/v1/vehicles')).json.items.find((x) => x.id === created.json.id);
  assert.equal(listed.pack_kwh, created.json.pack_kwh);
});

test('the DP grid limits and defaults of GET /presets are those the engine enforces', { timeout: 60000 }, async () => {
  const schema = (await srv.get('/api/v1/presets', { token: null })).json.dp_schema;
  const byName = Object.fromEntries(schema.params.map((p) => [p.name, p]));
  assert.deepEqual(Object.keys(byName).sort(), ['decision_s', 'soc_points', 'threads', 'u_points']);
  const base = ['run', '--vehicle', 'sedan-lfp', '--cycle', 'udds', '--strategy', 'ddp', '--days', '1'];
  for (const p of schema.params) {
    for (const bad of [p.min - 1, p.max + 1]) {
      const r = await cliError([...base, ...(p.name === 'threads' ? ['--threads', `${bad}`] : ['--dp', `${p.name}=${bad}`])]);
      assert.equal(r.code, 2, `${p.name}=${bad}: ${r.stderr}`);
      assert.match(r.stderr, new RegExp(`/dp/${p.name}: must be ${p.min} to ${p.max}\\b`), `${p.name}=${bad}`);
    }
  }
  // the grid-size limits: stages x levels x points, and driving seconds x levels x points
  const cells = await cliError([...base, '--dp', 'decision_s=1,soc_points=1001,u_points=51']);
  assert.match(cells.stderr, new RegExp(`exceeds the limit ${schema.max_cells}\\b`));
  const dir = tempDir();
  const csv = join(dir, 'long.csv');
  writeFileSync(csv, 'time_s,speed_kmh\n' + Array.from({ length: 20000 }, (_, t) => `${t},${t % 600 < 300 ? 40 : 0}`).join('\n') + '\n');
  const work = await cliError(['run', '--vehicle', 'sedan-lfp', '--cycle', csv, '--strategy', 'ddp', '--days', '1', '--dp', 'decision_s=3600,soc_points=1001,u_points=51']);
  assert.match(work.stderr, /exceeds the limit (\S+)/);
  assert.equal(Number(/exceeds the limit (\S+)/.exec(work.stderr)[1]), schema.max_state_seconds);
  // the defaults: what a ddp run given no dp settings is frozen with
  const run = await srv.post('/api/v1/runs', { vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'ddp', max_days: 1 });
  assert.equal(run.status, 202, run.text);
  const snap = (await srv.get(`/api/v1/runs/${run.json.id}?snapshot=true`)).json.snapshot;
  for (const k of ['decision_s', 'soc_points', 'u_points']) assert.equal(snap.dp[k], byName[k].default, k);
});
