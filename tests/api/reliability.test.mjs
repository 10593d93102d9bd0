// Reliability and security of the service (issue 15), one test per defect found: slow clients
// and connection limits, banks under the queue limit and fairness and cancellable, bounded work
// on HTTP threads, cancel within one simulated day for every job kind and 503 while stopping,
// HTTP framing, UTF-8 and digits in requests and answers, unguessable ids, /metrics behind a
// token, a shared run's inputs at its owner's choice, and a WAL deleted under the server.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import net from 'node:net';
import { readFileSync, rmSync, statSync, unlinkSync } from 'node:fs';
import { join } from 'node:path';
import { Server, assertProblem, waitFor, tempDir, idPattern } from './helpers.mjs';

const dirs = [];
after(() => { for (const d of dirs) rmSync(d, { recursive: true, force: true }); });

const portOf = (srv) => Number(new URL(srv.url).port);

// Writes `text` on a fresh connection and returns what comes back until the server closes it
// (or `waitMs` passes).
function raw(srv, text, { localAddress, waitMs = 5000 } = {}) {
  return new Promise((resolve, reject) => {
    const s = net.connect({ host: '127.0.0.1', port: portOf(srv), localAddress });
    let got = '';
    const timer = setTimeout(() => { s.destroy(); resolve(got); }, waitMs);
    s.on('connect', () => s.write(text));
    s.on('data', (d) => { got += d; });
    s.on('error', (e) => { clearTimeout(timer); if (got) resolve(got); else reject(e); });
    s.on('close', () => { clearTimeout(timer); resolve(got); });
  });
}

// The status and the JSON body of a raw answer.
function parsed(text) {
  const m = /^HTTP\/1\.1 (\d{3}) /.exec(text);
  const body = text.slice(text.indexOf('\r\n\r\n') + 4);
  let json;
  try { json = JSON.parse(body); } catch { json = undefined; }
  return { status: m ? Number(m[1]) : 0, head: text.slice(0, text.indexOf('\r\n\r\n')), json };
}

function assertRawProblem(text, status) {
  const r = parsed(text);
  assert.equal(r.status, status, text);
  assert.match(r.head, /content-type: application\/problem\+json/i, text);
  assert.equal(r.json.status, status);
  assert.equal(typeof r.json.detail, 'string');
  return r;
}

// GET /healthz answered, from 127.0.0.1, within `ms` (a liveness probe, not a timing figure).
async function healthy(srv, ms = 5000) {
  try {
    const res = await fetch(`${srv.url}/healthz`, { signal: AbortSignal.timeout(ms) });
    return res.status;
  } catch (e) {
    throw new Error(`GET /healthz: ${e.message} (${e.cause && (e.cause.code || e.cause.message)})`);
  }
}

// Connections that send half a request and then nothing, from `localAddress`.
function slowClients(srv, n, localAddress) {
  const socks = [];
  let answered = 0;
  let reset = 0;
  for (let i = 0; i < n; i++) {
    const s = net.connect({ host: '127.0.0.1', port: portOf(srv), localAddress });
    let done = false;
    s.on('connect', () => s.write('GET /healthz HTTP/1.1\r\nHost: x\r\n'));
    s.on('data', (d) => { if (!done && /^HTTP\/1\.1 503 /.test(String(d))) { done = true; answered++; } });
    // The server answers a refused connection as it opens and shuts it at once; a client whose
    // request crossed that answer on the wire gets a reset, and its kernel drops the unread 503.
    // Past libmicrohttpd's own per-address backstop (ours + 64, while refused ones are still being
    // freed) a connection is closed unanswered. Either way it goes long before the header
    // timeout (3 s) closes an admitted one.
    const opened = Date.now();
    const early = () => Date.now() - opened < 2000;
    s.on('error', (e) => { if (!done && e.code === 'ECONNRESET' && early()) { done = true; reset++; } });
    s.on('close', () => { if (!done && early()) { done = true; reset++; } });
    socks.push(s);
  }
  return { socks, refused: () => answered + reset, answered: () => answered, close: () => socks.forEach((s) => s.destroy()) };
}

test('defect 2: 3000 slow connections leave the service answering; over-limit ones get 503 at once; idle ones go after the header timeout', { timeout: 120000 }, async () => {
  const srv = await new Server({ workers: 1, args: ['--header-timeout', '3'] }).start();
  try {
    const attackers = [];
    for (let a = 2; a < 12; a++) attackers.push(slowClients(srv, 300, `127.0.0.${a}`));
    // 64 per address are let in (--max-connections-per-ip); the others are told 503 and closed at once
    await waitFor('the over-limit connections refused', () => attackers.every((x) => x.refused() >= 300 - 64), 30000, 50);
    assert.ok(attackers.every((x) => x.answered() > 0), 'refused connections are told 503');
    for (let i = 0; i < 20; i++) assert.equal(await healthy(srv), 200, 'answering while 3000 slow connections are open');
    const r = await srv.get('/api/v1/presets', { token: null });
    assert.equal(r.status, 200);
    // an idle connection goes after --header-timeout, without a word
    const started = Date.now();
    const idle = await raw(srv, 'GET /healthz HTTP/1.1\r\nHost: x\r\n', { waitMs: 20000 });
    assert.equal(idle, '');
    assert.ok(Date.now() - started < 15000, 'closed by the header timeout, not by the test');
    for (const x of attackers) x.close();
    assert.equal(await healthy(srv), 200);
    assert.doesNotMatch(srv.err, /AddressSanitizer/);
  } finally {
    await srv.cleanup();
  }
});

test('defect 2: beyond --max-connections every new client gets a 503 problem at once, and the service recovers when they go', { timeout: 60000 }, async () => {
  const srv = await new Server({ workers: 1, args: ['--max-connections', '40', '--max-connections-per-ip', '30'] }).start();
  try {
    const a = slowClients(srv, 30, '127.0.0.2'), b = slowClients(srv, 30, '127.0.0.3');
    await waitFor('the limit reached', () => a.refused() + b.refused() >= 20, 20000, 20);
    const refused = assertRawProblem(await raw(srv, 'GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'), 503);
    assert.match(refused.head, /retry-after: \d+/i);
    assert.match(refused.json.detail, /too many open connections/);
    a.close();
    b.close();
    await waitFor('recovered', async () => (await healthy(srv)) === 200, 10000, 50);
  } finally {
    await srv.cleanup();
  }
});

// A bank that takes seconds to generate on the sanitizer build.
const BIG_BANK = { seed_cycle: 'hwfet', count: 10000, target_km: 161, seed: 9 };

test('defect 3: banks count against --max-queued, are taken fairly with runs, and a generating bank is cancelled at once', { timeout: 120000 }, async () => {
  const srv = await new Server({ workers: 2, args: ['--max-queued', '2'] }).start();
  try {
    const b = await srv.newTeam('b');
    const running = [];
    for (let i = 0; i < 2; i++) {
      running.push((await srv.post('/api/v1/banks', { ...BIG_BANK, seed: 10 + i })).json);
      await waitFor('a bank generating', async () => (await srv.get(`/api/v1/banks/${running[i].id}`)).json.status === 'running');
    }
    const queued = [];
    for (let i = 0; i < 2; i++) {
      const r = await srv.post('/api/v1/banks', { ...BIG_BANK, seed: 20 + i });
      assert.equal(r.status, 202, r.text);
      queued.push(r.json);
    }
    const over = await srv.post('/api/v1/banks', { ...BIG_BANK, seed: 30 });
    assertProblem(over, 429);
    assert.equal(over.headers.get('retry-after'), '10');
    // another team's run, posted after team default's queued banks, goes before them: default
    // still has a bank generating, b nothing
    const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 3000 }, b);
    // cancelling a generating bank stops it before its next cycle attempt; its worker takes b's run
    const c = await srv.post(`/api/v1/banks/${running[0].id}/cancel`);
    assert.equal(c.status, 200, c.text);
    assert.equal(c.json.status, 'cancelled');
    await srv.waitRun(run.id, ['running', 'done'], 30000, b);
    const statuses = await Promise.all(queued.map(async (q) => (await srv.get(`/api/v1/banks/${q.id}`)).json.status));
    assert.deepEqual(statuses, ['queued', 'queued'], 'the run went before the queued banks');
    assert.equal((await srv.get(`/api/v1/banks/${running[1].id}`)).json.status, 'running');
    assert.equal((await srv.get(`/api/v1/banks/${running[0].id}`)).json.status, 'cancelled');
    assert.equal((await srv.post(`/api/v1/runs/${run.id}/cancel`, undefined, { token: b })).status, 200);
    for (const x of running.slice(1)) await srv.post(`/api/v1/banks/${x.id}/cancel`);
    assertProblem(await srv.post(`/api/v1/banks/${running[0].id}/cancel`), 409);
    // a queued bank is cancelled at once, freeing its place
    const q = await srv.post(`/api/v1/banks/${queued[1].id}/cancel`);
    assert.equal(q.json.status, 'cancelled');
    assert.equal((await srv.post('/api/v1/banks', { ...BIG_BANK, count: 5, seed: 40 })).status, 202);
  } finally {
    await srv.cleanup();
  }
});

test('defect 4: a bank whose cycles can only fail after many walks is queued, not walked on the HTTP thread; it fails naming the seed cycle', { timeout: 120000 }, async () => {
  const srv = await new Server({ workers: 1 }).start();
  try {
    const tolerances = { mean_speed_rel: 0, max_speed_rel: 0, rms_accel_rel: 0, idle_fraction_abs: 0, pke_rel: 0, freq_distance_max: 0 };
    const r = await srv.post('/api/v1/banks', { seed_cycle: 'hwfet', count: 3, max_attempts: 1000, tolerances });
    assert.equal(r.status, 202, r.text);
    const bank = await waitFor('the bank to fail', async () => {
      const x = (await srv.get(`/api/v1/banks/${r.json.id}`)).json;
      return x.status === 'failed' && x;
    }, 90000);
    assert.match(bank.error, /cycle 0: none of 1000 attempts passed validation against the seed cycle 'hwfet'/);
    // what needs no walking is still refused at once
    assertProblem(await srv.post('/api/v1/banks', { seed_cycle: 'nycc', target_km: 900 }), 422, { pointer: '/target_km' });
  } finally {
    await srv.cleanup();
  }
});

// Lifetime items of a few seconds each on the sanitizer build.
const LIFE_SWEEP = { vehicle: 'sedan-lfp', cycle: 'commute', strategies: ['sr'], horizon: 'lifetime', axes: { h2: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10] } };
const STUDY = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', thresholds: [0.5, 0.6, 0.7, 0.8, 0.9, 1], horizon_days: 6000 };
// A ddp day of a few seconds: the bounds phase of a sweep.
const BOUNDS_SWEEP = { vehicle: 'lsv-leadacid', cycle: 'udds-lsv', dp: { soc_points: 201, u_points: 21 }, strategies: ['cdcs'], axes: { h2: [2] }, bounds: { ratio_lo: 10, ratio_hi: 5000 } };

test('defect 5: cancel stops a lifetime sweep, a replacement study and a bounds search within a simulated day', { timeout: 180000 }, async () => {
  const srv = await new Server({ workers: 2 }).start();
  try {
    for (const [path, body] of [['sweeps', LIFE_SWEEP], ['replace-studies', STUDY], ['sweeps', BOUNDS_SWEEP]]) {
      const s = (await srv.post(`/api/v1/${path}`, body)).json;
      await waitFor(`${path} running`, async () => (await srv.get(`/api/v1/${path}/${s.id}`)).json.status === 'running', 30000, 10);
      if (body.bounds) await waitFor('the bounds search', async () => (await srv.get(`/api/v1/${path}/${s.id}`)).json.cells_done === 1, 30000, 10);
      const c = await srv.post(`/api/v1/${path}/${s.id}/cancel`);
      assert.equal(c.status, 200, `${path}: ${c.text}`);
      assert.equal(c.json.status, 'cancelled', path);
      assert.equal(c.json.workers, 0, path);
      if (body.bounds) assert.equal(c.json.bounds_ready, false);
      else assert.ok((c.json.cells_done ?? c.json.rows_done) < (c.json.cells_total ?? c.json.rows_total), path);
    }
  } finally {
    await srv.cleanup();
  }
});

test('defect 5: while the workers checkpoint at SIGTERM, new work gets 503 and reads are answered', { timeout: 120000 }, async () => {
  // a day of several seconds: the worker finishes it before the process may exit
  const srv = await new Server({ workers: 1 }).start();
  const slowDay = { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'ddp', dp: { soc_points: 1001, u_points: 51, decision_s: 100 }, max_days: 3 };
  const run = await srv.run(slowDay);
  await srv.waitRun(run.id, ['running']);
  srv.proc.kill('SIGTERM');
  await waitFor('stopping', () => /SIGTERM: stopping/.test(srv.out), 10000, 5);
  const post = await srv.post('/api/v1/runs', slowDay);
  assertProblem(post, 503);
  assert.match(post.json.detail, /stopping/);
  const health = await srv.get('/healthz', { token: null });
  assert.equal(health.status, 503);
  assert.equal(health.json.status, 'stopping');
  assert.equal((await srv.get(`/api/v1/runs/${run.id}`)).status, 200);
  const exit = await srv.exited;
  assert.equal(exit.code, 0, srv.err);
  srv.checkStderr();
});

test('defect 7: ambiguous lengths are 400, unknown codings 501, an oversized upload with Expect is 413 before it is sent, long URLs and headers 414 and 431, as problems', { timeout: 30000 }, async () => {
  const srv = await new Server({ workers: 1, args: ['--max-body', '1K'] }).start();
  try {
    const auth = `Authorization: Bearer ${srv.token}\r\n`;
    const head = (extra) => `POST /api/v1/vehicles HTTP/1.1\r\nHost: x\r\n${auth}Content-Type: application/json\r\n${extra}`;
    assertRawProblem(await raw(srv, head('Content-Length: 2\r\nContent-Length: 5\r\n\r\n{}')), 400);
    assertRawProblem(await raw(srv, head('Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n')), 400);
    assertRawProblem(await raw(srv, head('Transfer-Encoding: gzip\r\n\r\n')), 501);
    assertRawProblem(await raw(srv, head('Transfer-Encoding: gzip, chunked\r\n\r\n')), 501);
    const expect = await raw(srv, head('Content-Length: 100000\r\nExpect: 100-continue\r\n\r\n'));
    assert.doesNotMatch(expect, /100 Continue/);
    assertRawProblem(expect, 413);
    // two equal lengths are one length
    const veh = '{"base":"sedan-lfp"}';
    const same = parsed(await raw(srv, head(`Content-Length: ${veh.length}\r\nContent-Length: ${veh.length}\r\n\r\n${veh}`)));
    assert.equal(same.status, 201, same.head);
    assertRawProblem(await raw(srv, `GET /api/v1/presets?x=${'a'.repeat(9000)} HTTP/1.1\r\nHost: x\r\n\r\n`), 414);
    assertRawProblem(await raw(srv, `GET /api/v1/presets HTTP/1.1\r\nHost: x\r\nX-Big: ${'b'.repeat(20000)}\r\n\r\n`), 431);
    // chunked uploads still work, and still count against --max-body
    const chunked = parsed(await raw(srv, head(`Transfer-Encoding: chunked\r\n\r\n${veh.length.toString(16)}\r\n${veh}\r\n0\r\n\r\n`)));
    assert.equal(chunked.status, 201, chunked.head);
    const big = JSON.stringify({ base: 'sedan-lfp', name: 'x'.repeat(2000) });
    assertRawProblem(await raw(srv, head(`Transfer-Encoding: chunked\r\n\r\n${big.length.toString(16)}\r\n${big}\r\n0\r\n\r\n`)), 413);
  } finally {
    await srv.cleanup();
  }
});

test('defect 8: problems keep whole UTF-8 characters; bad UTF-8 in a path or query is a 400 naming it; indices are plain digits; a non-UTF-8 charset is 415', { timeout: 60000 }, async () => {
  const srv = await new Server({ workers: 1 }).start();
  try {
    // a member name long enough that the message and the pointer are cut, of 2-byte characters
    const key = 'é'.repeat(300);
    const r = await srv.post('/api/v1/runs', { vehicle: 'sedan-lfp', cycle: 'udds', [key]: 1 });
    assertProblem(r, 422);
    assert.match(r.json.detail, /^unknown field 'é+'?$/);
    assert.match(r.json.pointer, /^\/é+$/);
    assert.ok(!r.text.includes('\ufffd'), 'no character was cut in two');
    // a query parameter echoed back with invalid bytes is never dropped either
    assertProblem(await srv.get('/api/v1/runs?status=%FF'), 400, { parameter: 'status' });
    assertProblem(await srv.get('/api/v1/runs?limit=1&%FFkey=2'), 400, { parameter: '?key' });
    assertProblem(await srv.get('/api/v1/runs/run_%C3'), 400, { parameter: 'id' });
    assertProblem(await srv.get('/api/v1/banks/hwfet-161/cycles/%E2%82'), 400, { parameter: 'index' });
    assertProblem(await srv.get('/static/%FF.js', { token: null }), 400, { parameter: 'path' });
    const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'cdcs', max_days: 2 });
    await srv.waitRun(run.id);
    assert.equal((await srv.get(`/api/v1/runs/${run.id}/days/1`)).status, 200);
    for (const bad of ['+1', '%201', '1%20', '0x1', '1e0', '-1', '01.0'])
      assertProblem(await srv.get(`/api/v1/runs/${run.id}/days/${bad}`), 404);
    for (const bad of ['+0', '%200', '0%20'])
      assertProblem(await srv.get(`/api/v1/banks/hwfet-161/cycles/${bad}`), 404);
    assert.equal((await srv.get('/api/v1/banks/hwfet-161/cycles/0')).status, 200);
    for (const bad of ['+1', '%201'])
      assertProblem(await srv.get(`/api/v1/runs?limit=${bad}`), 400, { parameter: 'limit' });
    const latin = await srv.call('POST', '/api/v1/vehicles', { raw: '{"base":"sedan-lfp"}', headers: { 'content-type': 'application/json; charset=ISO-8859-1' } });
    assertProblem(latin, 415);
    assert.match(latin.json.detail, /iso-8859-1/);
    for (const ok of ['application/json; charset=utf-8', 'application/json; charset="UTF-8"', 'application/json;charset=utf8'])
      assert.equal((await srv.call('POST', '/api/v1/vehicles', { raw: '{"base":"sedan-lfp"}', headers: { 'content-type': ok } })).status, 201, ok);
  } finally {
    await srv.cleanup();
  }
});

test('defect 9: ids are random and unrelated; /metrics needs the admin or metrics token; a shared run shows its inputs only if its owner says so', { timeout: 60000 }, async () => {
  const token = 'metrics-reader-0123456789';
  const srv = await new Server({ workers: 1, args: ['--metrics-token', token] }).start();
  try {
    const b = await srv.newTeam('b');
    const runs = [];
    for (let i = 0; i < 3; i++) runs.push(await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'cdcs', max_days: 2, shared: true }));
    for (const r of runs) assert.match(r.id, idPattern('run'));
    assert.equal(new Set(runs.map((r) => r.id.slice(4, 8))).size, 3, 'no common sequence');
    assert.doesNotMatch(readFileSync(`/proc/${srv.proc.pid}/cmdline`, 'utf8'), /metrics-reader/, 'the token is not left on the command line');
    assertProblem(await srv.get('/metrics', { token: null }), 401);
    assertProblem(await srv.get('/metrics'), 401);
    assertProblem(await srv.get('/metrics', { token: b }), 401);
    assert.equal((await srv.get('/metrics', { token: srv.admin })).status, 200);
    const m = await srv.get('/metrics', { token });
    assert.equal(m.status, 200);
    assert.match(m.text, /^phevlife_workers 1$/m);
    // shared: another team reads the run but not its inputs, until the owner shares them
    const id = runs[0].id;
    await srv.waitRun(id);
    assert.equal((await srv.get(`/api/v1/runs/${id}`, { token: b })).status, 200);
    const hidden = await srv.get(`/api/v1/runs/${id}?snapshot=true`, { token: b });
    assertProblem(hidden, 403);
    assert.ok(!hidden.text.includes('n_series'));
    assert.ok((await srv.get(`/api/v1/runs/${id}?snapshot=true`)).json.snapshot.vehicle, 'the owner always sees them');
    assert.equal((await srv.patch(`/api/v1/runs/${id}`, { share_snapshot: true })).json.share_snapshot, true);
    const seen = await srv.get(`/api/v1/runs/${id}?snapshot=true`, { token: b });
    assert.equal(seen.status, 200);
    assert.ok(seen.json.snapshot.vehicle.battery);
    assertProblem(await srv.patch(`/api/v1/runs/${id}`, { share_snapshot: false }, { token: b }), 403);
    const shared = await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'cdcs', max_days: 1, shared: true, share_snapshot: true });
    await srv.waitRun(shared.id);
    assert.equal((await srv.get(`/api/v1/runs/${shared.id}?snapshot=true`, { token: b })).status, 200);
    assertProblem(await srv.post('/api/v1/runs', { vehicle: 'sedan-lfp', cycle: 'udds', share_snapshot: 1 }), 422, { pointer: '/share_snapshot' });
  } finally {
    await srv.cleanup();
  }
});

test('defect 10: a WAL deleted under the running server is found at the next batch; writes are refused with a clear error and nothing committed is lost', { timeout: 120000 }, async () => {
  const dir = tempDir();
  dirs.push(dir);
  let srv = await new Server({ dir, workers: 1 }).start();
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 20000, replace_at: 0.9 });
  await waitFor('days committed', async () => (await srv.get(`/api/v1/runs/${run.id}`)).json.days_done >= 200, 60000, 10);
  const wal = join(dir, 'phevlife.db-wal');
  assert.ok(statSync(wal).size > 0);
  unlinkSync(wal);
  const stalled = await waitFor('the run stalled', async () => {
    const r = (await srv.get(`/api/v1/runs/${run.id}`)).json;
    return r.status === 'stalled' && r;
  }, 30000, 20);
  assert.match(stalled.error, /write-ahead log .*phevlife\.db-wal was deleted or replaced/);
  assert.equal(stalled.eta_s, null);
  const refused = await srv.post('/api/v1/vehicles', { base: 'sedan-lfp' });
  assertProblem(refused, 503);
  assert.match(refused.json.detail, /write-ahead log/);
  const health = await srv.get('/healthz', { token: null });
  assert.equal(health.status, 503);
  assert.equal(health.json.writable, false);
  assert.match(health.json.store_error, /write-ahead log/);
  assert.match(srv.err, /committed WAL frames copied to/);
  // what was committed before is in the database file: a crash now loses none of it
  const committed = stalled.days_done;
  await srv.kill9();
  srv = await new Server({ dir, workers: 1 }).start();
  const after = (await srv.get(`/api/v1/runs/${run.id}`)).json;
  assert.ok(after.days_done >= committed, `${after.days_done} >= ${committed}`);
  const days = await srv.days(run.id, `?to=${committed}&fields=day`);
  assert.deepEqual(days.map((d) => d.day), Array.from({ length: committed }, (_, i) => i + 1));
  await srv.post(`/api/v1/runs/${run.id}/cancel`);
  await srv.stop();
});
