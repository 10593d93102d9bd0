// Sweeps and preemptive-replacement studies over the API (issue 7): the API's cells equal the
// CLI's `phevlife sweep --out` cells, identical cells give identical results, ddp's hydrogen use
// is monotone in the H2 and battery prices, the ratio bounds, a sweep interrupted by kill -9
// resumes to the cells of an uninterrupted one (also when two workers shared it), two workers
// sharing a sweep and leaving it for a posted run, the size limits (422 with the pointer), team
// isolation (404), and a replacement study's rows. Tiny problems: lsv-leadacid on nycc with a
// coarse optimiser grid.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { Server, startServer, assertProblem, cli, cliRun, waitFor, tempDir } from './helpers.mjs';

const dirs = [];
after(() => { for (const d of dirs) rmSync(d, { recursive: true, force: true }); });

const BASE = { vehicle: 'lsv-leadacid', cycle: 'nycc', dp: { soc_points: 21, u_points: 4 } };
const BASE_CLI = ['--vehicle', 'lsv-leadacid', '--cycle', 'nycc', '--dp', 'soc_points=21,u_points=4'];

async function cliSweep(args) {
  const dir = tempDir();
  const out = join(dir, 'sweep.json');
  await cli(['sweep', ...BASE_CLI, ...args, '--out', out]);
  return JSON.parse(readFileSync(out, 'utf8'));
}

async function postSweep(srv, body, token = srv.token) {
  const r = await srv.post('/api/v1/sweeps', { ...BASE, ...body }, { token });
  assert.equal(r.status, 202, r.text);
  assert.equal(r.headers.get('location'), `/api/v1/sweeps/${r.json.id}`);
  return r.json;
}

async function waitSweep(srv, id, timeoutMs = 60000) {
  let last;
  await waitFor(`sweep ${id} to finish`, async () => {
    last = (await srv.get(`/api/v1/sweeps/${id}`)).json;
    if (last.status === 'failed') throw new Error(`sweep ${id} failed: ${last.error}`);
    return last.status === 'done';
  }, timeoutMs, 50);
  return last;
}

async function cells(srv, id) {
  const r = await srv.get(`/api/v1/sweeps/${id}/cells`);
  assert.equal(r.status, 200, r.text);
  return r.json.cells;
}

test('a 2x2 sweep of ddp and cdcs: the API cells equal the CLI cells; bounds present and ordered', { timeout: 120000 }, async () => {
  const srv = await startServer();
  try {
    const body = { strategies: ['ddp', 'cdcs'], axes: { h2: [2, 6], battery: { start: 100, stop: 300, step: 200 } }, bounds: { ratio_lo: 50, ratio_hi: 5000 } };
    const s = await postSweep(srv, body);
    assert.equal(s.cells_total, 8);
    assert.deepEqual(s.strategies, ['ddp', 'cdcs']);
    assert.equal(s.horizon, 'day');
    assert.deepEqual(s.axes, [{ name: 'h2', values: [2, 6] }, { name: 'battery', values: [100, 300] }]);
    const done = await waitSweep(srv, s.id);
    assert.equal(done.cells_done, 8);
    assert.equal(done.progress, 1);
    const api = await cells(srv, s.id);
    const ref = await cliSweep(['--strategies', 'ddp,cdcs', '--h2', '2,6', '--battery', '100:300:200', '--bounds', '50:5000']);
    assert.deepStrictEqual(api, ref.cells);
    assert.deepEqual(api.map((c) => c.index), [0, 1, 2, 3, 4, 5, 6, 7]);
    const b = await waitFor('the bounds', async () => {
      const r = await srv.get(`/api/v1/sweeps/${s.id}/bounds`);
      return r.status === 200 && r.json;
    });
    assert.deepStrictEqual(b.bounds, ref.bounds);
    assert.equal(b.bounds.length, 1);
    for (const x of b.bounds) {
      assert.ok(x.ratio_first_fc > 0 && x.ratio_no_discharge > 0, JSON.stringify(x));
      assert.ok(x.ratio_first_fc <= x.ratio_no_discharge, JSON.stringify(x));
    }
    // listed, with what it was run on
    const list = (await srv.get('/api/v1/sweeps')).json.items;
    assert.ok(list.some((x) => x.id === s.id));
    assert.deepEqual(done.base.inputs, { vehicle: 'lsv-leadacid', prices: 'paper1', cycle: 'nycc' });
    assert.equal(done.base.prices.currency, 'CAD');
    assert.equal(done.base.dp.soc_points, 21);
    assert.equal(done.base.strategy, undefined, 'a sweep\'s strategies are its own member');
    assert.equal(done.name, 'sweep of ddp, cdcs on nycc');
  } finally {
    await srv.cleanup();
  }
});

test('a clicked cell: its day with the profile is recomputed and equals the cell; bad indices 404', { timeout: 120000 }, async () => {
  const srv = await startServer();
  try {
    const s = await postSweep(srv, { strategies: ['ddp', 'cdcs'], axes: { h2: [2, 6], grid: [0.10, 0.12] } });
    await waitSweep(srv, s.id);
    const all = await cells(srv, s.id);
    for (const c of all) {
      const r = await srv.get(`/api/v1/sweeps/${s.id}/cells/${c.index}`);
      assert.equal(r.status, 200, r.text);
      assert.equal(r.json.sweep, s.id);
      assert.equal(r.json.index, c.index);
      assert.deepStrictEqual(r.json.cell, c);
      const d = r.json.day;
      // the same day, bit for bit, as the cell was computed from
      for (const [k, v] of [['h2_kg', c.h2_kg], ['cost_total', c.cost_total], ['delta_b', c.delta_b], ['soc_min', c.soc_min], ['soc_end_drive', c.soc_end_drive]])
        assert.equal(d[k], v, `cell ${c.index} ${k}`);
      const p = d.profile;
      assert.equal(p.step_s, 200);
      assert.ok(p.t_s.length >= 2);
      for (const k of ['u', 'soc', 'p_batt_w', 'p_fc_w']) assert.equal(p[k].length, p.t_s.length, k);
      assert.equal(p.soc[p.soc.length - 1], d.soc_end_drive);
      if (c.strategy === 'cdcs') assert.ok(p.u.every((u) => u >= 0 && u <= 1));
    }
    // the CLI's day at the same prices is the same day
    const ref = (await cliRun([...BASE_CLI, '--strategy', 'ddp', '--days', '1', '--prices', 'h2=6,grid=0.12', '--profile'])).days[0];
    const mine = (await srv.get(`/api/v1/sweeps/${s.id}/cells/3`)).json;
    assert.equal(mine.cell.h2, 6);
    assert.equal(mine.cell.grid, 0.12);
    assert.equal(mine.day.cost_total, ref.cost_total);
    assert.deepStrictEqual(mine.day.profile, ref.profile);
    for (const bad of ['8', '-1', 'x', '1.5', '99999999999999999999'])
      assertProblem(await srv.get(`/api/v1/sweeps/${s.id}/cells/${bad}`), 404);
    // a lifetime sweep's cell: the lifetime's first day
    const life = await postSweep(srv, { strategies: ['cdcs'], horizon: 'lifetime', max_days: 30, axes: { h2: [2] } });
    const early = (await srv.get(`/api/v1/sweeps/${life.id}/cells/0`)).json;
    assert.equal(early.day.day, 1);
    assert.ok(early.day.profile.t_s.length >= 2);
    await waitSweep(srv, life.id);
    const lc = (await srv.get(`/api/v1/sweeps/${life.id}/cells/0`)).json;
    assert.equal(lc.cell.days, 30);
    const first = (await cliRun([...BASE_CLI, '--strategy', 'cdcs', '--days', '1', '--prices', 'h2=2'])).days[0];
    assert.equal(lc.day.cost_total, first.cost_total);
    const other = await srv.newTeam('other');
    assertProblem(await srv.get(`/api/v1/sweeps/${s.id}/cells/0`, { token: other }), 404);
  } finally {
    await srv.cleanup();
  }
});

test('sweeps and studies are listed a page at a time, newest first', { timeout: 60000 }, async () => {
  const srv = await startServer({ workers: 1 });
  try {
    const ids = [];
    for (let i = 0; i < 3; i++) ids.push((await postSweep(srv, { name: `s${i}`, strategies: ['cdcs'], axes: { h2: [1 + i] } })).id);
    const p1 = (await srv.get('/api/v1/sweeps?limit=2')).json;
    assert.deepEqual(p1.items.map((x) => x.id), [ids[2], ids[1]]);
    assert.ok(p1.next);
    const p2 = (await srv.get(`/api/v1/sweeps?limit=2&next=${encodeURIComponent(p1.next)}`)).json;
    assert.deepEqual(p2.items.map((x) => x.id), [ids[0]]);
    assert.equal(p2.next, null);
    assertProblem(await srv.get('/api/v1/sweeps?limit=0'), 400, { parameter: 'limit' });
    assertProblem(await srv.get('/api/v1/replace-studies?next=zz'), 400, { parameter: 'next' });
  } finally {
    await srv.cleanup();
  }
});

test('identical cells give identical results; ddp hydrogen is monotone in the H2 and battery prices', { timeout: 120000 }, async () => {
  const srv = await startServer();
  try {
    const h2 = [1, 3, 3, 10];
    const battery = [50, 300, 2000];
    const s = await postSweep(srv, { strategies: ['ddp'], axes: { h2, battery } });
    await waitSweep(srv, s.id);
    const c = await cells(srv, s.id);
    assert.equal(c.length, 12);
    const at = (i, j) => c[i * battery.length + j];
    const strip = ({ index, ...rest }) => rest;
    for (let j = 0; j < battery.length; j++) assert.deepStrictEqual(strip(at(1, j)), strip(at(2, j)));
    for (let j = 0; j < battery.length; j++)
      for (let i = 1; i < h2.length; i++)
        assert.ok(at(i, j).h2_kg <= at(i - 1, j).h2_kg + 1e-12, `h2 ${h2[i]} battery ${battery[j]}`);
    for (let i = 0; i < h2.length; i++)
      for (let j = 1; j < battery.length; j++)
        assert.ok(at(i, j).h2_kg >= at(i, j - 1).h2_kg - 1e-12, `h2 ${h2[i]} battery ${battery[j]}`);
  } finally {
    await srv.cleanup();
  }
});

test('a sweep killed with kill -9 resumes from its last committed cell to the uninterrupted cells', { timeout: 180000 }, async () => {
  const dir = tempDir();
  dirs.push(dir);
  let srv = await new Server({ dir, workers: 1 }).start();
  const h2 = { start: 1, stop: 40, step: 1 };
  const battery = { start: 100, stop: 1000, step: 100 };
  const s = await postSweep(srv, { strategies: ['ddp'], axes: { h2, battery } });
  assert.equal(s.cells_total, 400);
  const expected = cliSweep(['--strategies', 'ddp', '--h2', '1:40:1', '--battery', '100:1000:100']);
  const seen = await waitFor('some committed cells', async () => {
    const r = (await srv.get(`/api/v1/sweeps/${s.id}`)).json;
    if (r.status === 'done') throw new Error('the sweep finished before the kill');
    return r.cells_done > 0 && r.cells_done;
  }, 60000, 5);
  await srv.kill9();
  srv = await new Server({ dir, workers: 1 }).start();
  try {
    const r = (await srv.get(`/api/v1/sweeps/${s.id}`)).json;
    assert.ok(r.cells_done >= seen, `${r.cells_done} committed cells survive`);
    const committed = await cells(srv, s.id);
    assert.deepEqual(committed.map((x) => x.index).slice(0, seen), Array.from({ length: seen }, (_, i) => i));
    await waitSweep(srv, s.id, 120000);
    const got = await cells(srv, s.id);
    assert.deepStrictEqual(got, (await expected).cells);
  } finally {
    await srv.stop();
  }
});

test('a sweep two workers share, killed with kill -9, resumes with the cells not yet stored', { timeout: 180000 }, async () => {
  const dir = tempDir();
  dirs.push(dir);
  let srv = await new Server({ dir, workers: 2 }).start();
  const s = await postSweep(srv, { strategies: ['ddp'], axes: { h2: { start: 1, stop: 40, step: 1 }, battery: { start: 100, stop: 1000, step: 100 } } });
  const expected = cliSweep(['--strategies', 'ddp', '--h2', '1:40:1', '--battery', '100:1000:100']);
  await waitFor('two workers and some committed cells', async () => {
    const r = (await srv.get(`/api/v1/sweeps/${s.id}`)).json;
    if (r.status === 'done') throw new Error('the sweep finished before the kill');
    return r.workers === 2 && r.cells_done >= 20;
  }, 60000, 5);
  await srv.kill9();
  srv = await new Server({ dir, workers: 2 }).start();
  try {
    await waitSweep(srv, s.id, 120000);
    const got = await cells(srv, s.id);
    assert.deepEqual(got.map((x) => x.index), Array.from({ length: 400 }, (_, i) => i), 'every cell once');
    assert.deepStrictEqual(got, (await expected).cells);
  } finally {
    await srv.stop();
  }
});

test('two workers share one sweep: each takes the next cell; the cells equal the CLI\'s', { timeout: 180000 }, async () => {
  const srv = await startServer({ workers: 2 });
  try {
    // long enough (a few seconds) for the second worker to join even after a missed wake-up (it
    // polls every second)
    const s = await postSweep(srv, { strategies: ['ddp', 'cdcs'], axes: { h2: { start: 1, stop: 60, step: 1 }, battery: [100, 400, 1600] } });
    assert.equal(s.cells_total, 360);
    let most = 0;
    const done = await waitFor('the shared sweep', async () => {
      const x = (await srv.get(`/api/v1/sweeps/${s.id}`)).json;
      if (x.status === 'failed') throw new Error(x.error);
      most = Math.max(most, x.workers);
      return x.status === 'done' && x;
    }, 150000, 20);
    assert.equal(most, 2, 'both workers computed cells of the one sweep');
    assert.equal(done.workers, 0);
    assert.equal(done.cells_done, 360);
    const ref = await cliSweep(['--strategies', 'ddp,cdcs', '--h2', '1:60:1', '--battery', '100,400,1600']);
    assert.deepStrictEqual(await cells(srv, s.id), ref.cells);
  } finally {
    await srv.cleanup();
  }
});

test('a run posted while two workers share a sweep is taken by the helper at once', { timeout: 180000 }, async () => {
  const srv = await startServer({ workers: 2 });
  try {
    const s = await postSweep(srv, { strategies: ['ddp'], axes: { h2: { start: 1, stop: 200, step: 1 } } });
    await waitFor('two workers on the sweep', async () => (await srv.get(`/api/v1/sweeps/${s.id}`)).json.workers === 2, 60000, 10);
    const r = await srv.post('/api/v1/runs', { vehicle: 'lsv-leadacid', cycle: 'nycc', strategy: 'cdcs', max_days: 20 });
    assert.equal(r.status, 202, r.text);
    const run = await waitFor('the run', async () => {
      const x = (await srv.get(`/api/v1/runs/${r.json.id}`)).json;
      return x.status === 'done' && x;
    }, 60000, 20);
    const sweep = (await srv.get(`/api/v1/sweeps/${s.id}`)).json;
    assert.equal(sweep.status, 'running', 'the run finished while the sweep still computed');
    assert.equal(run.days_done, 20);
    // the workers stop within a simulated day (issue 15): the answer is the cancelled sweep
    const c = await srv.post(`/api/v1/sweeps/${s.id}/cancel`);
    assert.equal(c.status, 200, c.text);
    assert.equal(c.json.status, 'cancelled');
    assert.equal(c.json.workers, 0);
  } finally {
    await srv.cleanup();
  }
});

test('limits and validation: 422 with the JSON pointer before any work', async () => {
  const srv = await startServer();
  try {
    const many = { start: 1, stop: 1001, step: 1 };
    const cases = [
      [{ strategies: ['ddp'], axes: { h2: many } }, '/axes/h2'],
      [{ strategies: ['ddp'], axes: { h2: Array.from({ length: 1001 }, (_, i) => i) } }, '/axes/h2'],
      [{ strategies: ['ddp'], axes: { h2: { start: 1, stop: 1000, step: 1 }, battery: { start: 0, stop: 100, step: 1 } } }, '/axes'],
      [{ strategies: ['cdcs'], horizon: 'lifetime', axes: { h2: { start: 1, stop: 50, step: 1 }, battery: { start: 0, stop: 40, step: 1 } } }, '/axes'],
      [{ strategies: ['ddp', 'cdcs', 'sr', 'unmanaged', 'ddp_nodeg', 'schedule', 'ddp'], axes: { h2: [1] } }, '/strategies'],
      [{ strategies: [], axes: { h2: [1] } }, '/strategies'],
      [{ strategies: ['nope'], axes: { h2: [1] } }, '/strategies/0'],
      [{ strategies: ['ddp'], axes: { wind: [1] } }, '/axes/wind'],
      [{ strategies: ['ddp'], axes: { h2: [-1] } }, '/axes/h2'],
      [{ strategies: ['ddp'], axes: { h2: { start: 1, stop: 0, step: 1 } } }, '/axes/h2'],
      [{ strategies: ['ddp'], axes: { h2: [1] }, horizon: 'week' }, '/horizon'],
      [{ strategies: ['ddp'], axes: { h2: [1] }, bounds: { ratio_lo: 10, ratio_hi: 5 } }, '/bounds'],
      [{ strategy: 'ddp', strategies: ['ddp'], axes: { h2: [1] } }, '/strategy'],
      [{ strategies: ['ddp'], axes: { h2: [1] }, dp: { soc_points: 2 } }, '/dp/soc_points'],
      [{ strategies: ['ddp'], axes: { h2: [1] }, bogus: 1 }, '/bogus'],
      [{ strategies: ['ddp'], axes: { h2: [1] }, tags: ['a', 5] }, '/tags/1'],
      // a bank seed needs a run on a bank, and whole seeds
      [{ strategies: ['cdcs'], axes: { bank_seed: [1, 2] } }, '/axes/bank_seed'],
      [{ strategies: ['cdcs'], axes: { bank_seed: [1.5] }, cycle: undefined, bank: 'hwfet-161' }, '/axes/bank_seed'],
      [{ strategies: ['cdcs'], axes: { h2: [1] }, executor: 'cluster' }, '/executor'],
    ];
    for (const [body, pointer] of cases) {
      const r = await srv.post('/api/v1/sweeps', { ...BASE, ...body });
      assertProblem(r, 422, { pointer });
    }
    assertProblem(await srv.post('/api/v1/replace-studies', { ...BASE, thresholds: [0.5, 1.5] }), 422, { pointer: '/thresholds/1' });
    assertProblem(await srv.post('/api/v1/replace-studies', { ...BASE, horizon_days: -1 }), 422, { pointer: '/horizon_days' });
    // a valid tag before an invalid one once freed the tags twice and killed the process
    assertProblem(await srv.post('/api/v1/replace-studies', { ...BASE, tags: ['a', ''] }), 422, { pointer: '/tags/1' });
    assert.equal((await srv.get('/healthz')).status, 200);
    // nothing was queued
    assert.deepEqual((await srv.get('/api/v1/sweeps')).json.items, []);
    assert.deepEqual((await srv.get('/api/v1/replace-studies')).json.items, []);
  } finally {
    await srv.cleanup();
  }
});

test('another team sees 404; bounds 409 until asked and computed; cancel and delete', { timeout: 60000 }, async () => {
  const srv = await startServer({ workers: 1 });
  try {
    const other = await srv.newTeam('other');
    const s = await postSweep(srv, { strategies: ['cdcs'], axes: { h2: [1, 2] } });
    for (const path of ['', '/cells', '/bounds'])
      assertProblem(await srv.get(`/api/v1/sweeps/${s.id}${path}`, { token: other }), 404);
    assertProblem(await srv.post(`/api/v1/sweeps/${s.id}/cancel`, undefined, { token: other }), 404);
    assertProblem(await srv.del(`/api/v1/sweeps/${s.id}`, { token: other }), 404);
    assert.deepEqual((await srv.get('/api/v1/sweeps', { token: other })).json.items, []);
    assertProblem(await srv.get('/api/v1/sweeps/swp_999'), 404);
    assertProblem(await srv.get('/api/v1/sweeps/run_1'), 404);
    await waitSweep(srv, s.id);
    assertProblem(await srv.get(`/api/v1/sweeps/${s.id}/bounds`), 409);
    assertProblem(await srv.post(`/api/v1/sweeps/${s.id}/cancel`), 409);
    // a long sweep cancelled while it runs
    const long = await postSweep(srv, { strategies: ['ddp'], axes: { h2: { start: 1, stop: 100, step: 1 } } });
    const c = await srv.post(`/api/v1/sweeps/${long.id}/cancel`);
    assert.ok([200, 202].includes(c.status), c.text);
    const r = await waitFor('cancelled', async () => {
      const x = (await srv.get(`/api/v1/sweeps/${long.id}`)).json;
      return x.status === 'cancelled' && x;
    });
    assert.ok(r.cells_done < 100);
    assert.equal((await srv.del(`/api/v1/sweeps/${long.id}`)).status, 204);
    assertProblem(await srv.get(`/api/v1/sweeps/${long.id}`), 404);
    const rp = await srv.post('/api/v1/replace-studies', { ...BASE, strategy: 'cdcs', thresholds: [0.9], horizon_days: 50 });
    assert.equal(rp.status, 202, rp.text);
    assertProblem(await srv.get(`/api/v1/replace-studies/${rp.json.id}`, { token: other }), 404);
  } finally {
    await srv.cleanup();
  }
});

test('a replacement study: forfeit cost falls as the threshold rises; with - without = forfeit', { timeout: 120000 }, async () => {
  const srv = await startServer();
  try {
    const r = await srv.post('/api/v1/replace-studies', { vehicle: 'lsv-leadacid', cycle: 'nycc', strategy: 'cdcs', thresholds: { start: 0.6, stop: 1.0, step: 0.2 }, horizon_days: 1500 });
    assert.equal(r.status, 202, r.text);
    assert.equal(r.headers.get('location'), `/api/v1/replace-studies/${r.json.id}`);
    assert.equal(r.json.rows_total, 3);
    const done = await waitFor('the study', async () => {
      const x = (await srv.get(`/api/v1/replace-studies/${r.json.id}`)).json;
      if (x.status === 'failed') throw new Error(x.error);
      return x.status === 'done' && x;
    }, 100000, 50);
    assert.equal(done.rows.length, 3);
    const keys = ['threshold', 'days', 'replacements', 'cost_h2', 'cost_battery', 'cost_grid', 'cost_fc', 'cost_forfeit', 'total_with_forfeit', 'total_without_forfeit'];
    for (const row of done.rows) {
      assert.deepEqual(Object.keys(row), keys);
      assert.equal(row.days, 1500);
      const diff = row.total_with_forfeit - row.total_without_forfeit;
      assert.ok(Math.abs(diff - row.cost_forfeit) <= 1e-6 * Math.max(1, row.total_with_forfeit), JSON.stringify(row));
    }
    for (let i = 1; i < done.rows.length; i++) {
      assert.ok(done.rows[i].threshold > done.rows[i - 1].threshold);
      assert.ok(done.rows[i].cost_forfeit <= done.rows[i - 1].cost_forfeit + 1e-9, 'forfeit non-increasing');
    }
    assert.equal(done.rows[2].cost_forfeit, 0);

    // horizon 0 is twice the life without replacement, resolved once for all the thresholds
    // (and both workers): the rows of an explicit horizon of twice that life
    const run = await srv.post('/api/v1/runs', { vehicle: 'lsv-leadacid', cycle: 'nycc', strategy: 'cdcs' });
    assert.equal(run.status, 202, run.text);
    const life = (await waitFor('the lifetime', async () => {
      const x = (await srv.get(`/api/v1/runs/${run.json.id}`)).json;
      return x.status === 'done' && x;
    }, 100000, 50)).days_done;
    const study = async (horizon) => {
      const q = await srv.post('/api/v1/replace-studies', { vehicle: 'lsv-leadacid', cycle: 'nycc', strategy: 'cdcs', thresholds: [0.5, 0.8, 1.0], horizon_days: horizon });
      assert.equal(q.status, 202, q.text);
      return waitFor('the study', async () => {
        const x = (await srv.get(`/api/v1/replace-studies/${q.json.id}`)).json;
        if (x.status === 'failed') throw new Error(x.error);
        return x.status === 'done' && x;
      }, 100000, 50);
    };
    const twice = await study(0);
    assert.ok(twice.rows.every((row) => row.days === 2 * life), `every row over ${2 * life} days`);
    assert.deepStrictEqual(twice.rows, (await study(2 * life)).rows);
  } finally {
    await srv.cleanup();
  }
});
