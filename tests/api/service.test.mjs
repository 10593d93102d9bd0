// The service itself: health, metrics, the OpenAPI document, presets, static files, auth and
// teams, and the generic HTTP errors (404, 405, 413, 415, 400).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { Server, makeRoot, assertProblem, ROOT, idPattern } from './helpers.mjs';

let srv;
const INDEX = '<!doctype html><title>phevlife</title>';
const APP = 'console.log("phevlife");';

before(async () => {
  const root = makeRoot({ 'index.html': INDEX, 'js/app.js': APP });
  srv = await new Server({ root, args: ['--max-body', '64K'] }).start();
});
after(async () => srv && srv.cleanup());

test('GET /healthz needs no token and reports the workers', { timeout: 10000 }, async () => {
  const r = await srv.get('/healthz', { token: null });
  assert.equal(r.status, 200);
  assert.deepEqual(r.json, { status: 'ok', database: true, writable: true, store_error: null, workers: 2, slurm: null });
});

test('token files are private and the dashboard URL carries the team token', async () => {
  for (const f of ['default.token', 'admin.token', 'phevlife.db'])
    assert.equal(statSync(join(srv.dir, f)).mode & 0o777, 0o600, f);
  assert.match(srv.out, new RegExp(`dashboard http://127\\.0\\.0\\.1:\\d+/#token=${srv.token}`));
  assert.match(srv.token, /^phv_[0-9a-f]{12}_[0-9a-f]{48}$/);
});

test('GET /metrics is Prometheus text with runs, queue and request counters', async () => {
  await srv.get('/healthz', { token: null });
  const r = await srv.get('/metrics', { token: srv.admin });
  assert.equal(r.status, 200);
  assert.match(r.headers.get('content-type'), /^text\/plain; version=0\.0\.4/);
  for (const s of ['queued', 'running', 'done', 'failed', 'cancelled'])
    assert.match(r.text, new RegExp(`^phevlife_runs\\{status="${s}"\\} 0$`, 'm'));
  assert.match(r.text, /^phevlife_queue_length 0$/m);
  assert.match(r.text, /^phevlife_workers 2$/m);
  assert.match(r.text, /^phevlife_days_computed_total 0$/m);
  const healthz = /^phevlife_http_requests_total\{route="\/healthz",method="GET",code="200"\} (\d+)$/m.exec(r.text);
  assert.ok(healthz && Number(healthz[1]) >= 2, r.text);
  const count = /^phevlife_http_request_duration_seconds_count (\d+)$/m.exec(r.text);
  const inf = /^phevlife_http_request_duration_seconds_bucket\{le="\+Inf"\} (\d+)$/m.exec(r.text);
  assert.ok(count && inf && count[1] === inf[1]);
});

test('GET /api/v1/openapi.json is OpenAPI 3 and documents every route', async () => {
  const r = await srv.get('/api/v1/openapi.json', { token: null });
  assert.equal(r.status, 200);
  assert.match(r.json.openapi, /^3\./);
  // the routes the server dispatches, read from its table (server/http/routes.c)
  const table = readFileSync(join(ROOT, 'server', 'http', 'routes.c'), 'utf8');
  const routes = {};
  for (const [, method, v1, path] of table.matchAll(/\{"(GET|POST|PATCH|DELETE)",\s*(V1\s*)?"([^"]+)"/g)) {
    const full = (v1 ? '/api/v1' : '') + path;
    (routes[full] = routes[full] || []).push(method.toLowerCase());
  }
  assert.ok(Object.keys(routes).length >= 30, 'the route table was read');
  assert.deepEqual(routes['/api/v1/sweeps/{id}/cells/{index}'], ['get']);

  assert.deepEqual(Object.keys(r.json.paths).sort(), Object.keys(routes).sort());
  for (const [p, methods] of Object.entries(routes))
    assert.deepEqual(Object.keys(r.json.paths[p]).sort(), methods.sort(), p);
  // every $ref resolves
  const refs = JSON.stringify(r.json).match(/"#\/components\/schemas\/[A-Za-z]+"/g);
  for (const ref of refs) assert.ok(r.json.components.schemas[ref.slice(22, -1)], ref);
});

test('GET /api/v1/presets lists the built-ins', { timeout: 20000 }, async () => {
  const r = await srv.get('/api/v1/presets', { token: null });
  assert.equal(r.status, 200);
  assert.deepEqual(r.json.vehicles.map((v) => v.name), ['sedan-lfp', 'lsv-leadacid']);
  assert.equal(r.json.vehicles[0].vehicle.battery.n_series, 96);
  assert.deepEqual(r.json.prices.map((p) => p.name), ['default', 'paper1']);
  assert.equal(r.json.prices[1].prices.grid_per_kwh, 0.1);
  const commute = r.json.cycles.find((c) => c.name === 'commute');
  assert.equal(commute.driving_s, 5134);
  assert.equal(commute.parked_s, 28800);
  assert.ok(Math.abs(commute.distance_km - 53.55) < 0.01);
  assert.deepEqual(r.json.banks.map((b) => [b.name, b.count, b.target_km]), [['hwfet-161', 1000, 161]]);
  assert.deepEqual(r.json.strategies, ['unmanaged', 'cdcs', 'sr', 'schedule', 'ddp', 'ddp_nodeg']);
  assert.ok(r.json.vehicle_schema.some((p) => p.path === '/battery/n_series'));
});

test('static files: index at /, content types, ETag and 304, no escape from static/', async () => {
  const r = await srv.get('/', { token: null });
  assert.equal(r.status, 200);
  assert.equal(r.text, INDEX);
  assert.equal(r.headers.get('content-type'), 'text/html; charset=utf-8');
  assert.equal(r.headers.get('cache-control'), 'no-cache');
  const js = await srv.get('/js/app.js', { token: null });
  assert.equal(js.text, APP);
  assert.equal(js.headers.get('content-type'), 'text/javascript; charset=utf-8');
  assert.equal(js.headers.get('cache-control'), 'no-cache');
  const etag = js.headers.get('etag');
  assert.match(etag, /^"[0-9a-f]+-[0-9a-f]+"$/);
  const again = await srv.get('/js/app.js', { token: null, headers: { 'if-none-match': etag } });
  assert.equal(again.status, 304);
  assert.equal(again.text, '');
  assertProblem(await srv.get('/missing.css', { token: null }), 404);
  assertProblem(await srv.get('/../migrations/001_initial.sql', { token: null }), 404);
  assertProblem(await srv.get('/%2e%2e/migrations/001_initial.sql', { token: null }), 404);
  assertProblem(await srv.get('/.hidden', { token: null }), 404);
  const post = await srv.call('POST', '/index.html', { token: null, body: {} });
  assertProblem(post, 405);
  assert.equal(post.headers.get('allow'), 'GET, HEAD');
});

test('auth: missing, malformed and unknown tokens are 401; the admin token is for teams', async () => {
  const none = await srv.get('/api/v1/runs', { token: null });
  assertProblem(none, 401);
  assert.match(none.headers.get('www-authenticate'), /^Bearer/);
  assertProblem(await srv.get('/api/v1/runs', { token: 'nonsense' }), 401);
  const forged = srv.token.slice(0, -1) + (srv.token.endsWith('0') ? '1' : '0');
  assertProblem(await srv.get('/api/v1/runs', { token: forged }), 401);
  assertProblem(await srv.get('/api/v1/runs', { headers: { authorization: `Basic ${srv.token}` }, token: null }), 401);
  assertProblem(await srv.get('/api/v1/team', { token: srv.admin }), 403);
  assertProblem(await srv.get('/api/v1/teams'), 401); // a team token is not the admin's
  const me = await srv.get('/api/v1/team');
  assert.equal(me.status, 200);
  assert.equal(me.json.name, 'default');
  assert.match(me.json.id, idPattern('team'));
});

test('teams: the admin creates one (token shown once), names are unique and checked', async () => {
  const r = await srv.post('/api/v1/teams', { name: 'alpha' }, { token: srv.admin });
  assert.equal(r.status, 201, r.text);
  assert.equal(r.json.name, 'alpha');
  assert.match(r.json.token, /^phv_[0-9a-f]{12}_[0-9a-f]{48}$/);
  const me = await srv.get('/api/v1/team', { token: r.json.token });
  assert.deepEqual([me.json.id, me.json.name], [r.json.id, 'alpha']);
  assertProblem(await srv.post('/api/v1/teams', { name: 'alpha' }, { token: srv.admin }), 409);
  assertProblem(await srv.post('/api/v1/teams', { name: 'no spaces' }, { token: srv.admin }), 422, { pointer: '/name' });
  assertProblem(await srv.post('/api/v1/teams', { name: 7 }, { token: srv.admin }), 422, { pointer: '/name' });
  assertProblem(await srv.post('/api/v1/teams', {}, { token: srv.admin }), 422, { pointer: '/name' });
  assertProblem(await srv.post('/api/v1/teams', { name: 'b', x: 1 }, { token: srv.admin }), 422, { pointer: '/x' });
  const list = await srv.get('/api/v1/teams', { token: srv.admin });
  assert.deepEqual(list.json.items.map((t) => t.name), ['alpha', 'default']);
  assert.equal(list.json.next, null);
  assert.ok(!('token' in list.json.items[0]));
  const page = await srv.get('/api/v1/teams?limit=1', { token: srv.admin });
  assert.deepEqual(page.json.items.map((t) => t.name), ['alpha']);
  const rest = await srv.get(`/api/v1/teams?limit=1&next=${page.json.next}`, { token: srv.admin });
  assert.deepEqual(rest.json.items.map((t) => t.name), ['default']);
  assert.equal(rest.json.next, null);
});

test('HTTP errors: 404, 405 with Allow, 415, 413 and 400 as problem documents', async () => {
  assertProblem(await srv.get('/api/v1/nothing'), 404);
  assertProblem(await srv.get('/api/v1/runs/run_999'), 404);
  assertProblem(await srv.get('/api/v1/runs/xyz'), 404);
  const put = await srv.call('PUT', '/api/v1/runs');
  assertProblem(put, 405);
  assert.equal(put.headers.get('allow'), 'POST, GET, HEAD');
  const del = await srv.call('DELETE', '/api/v1/team');
  assertProblem(del, 405);
  assert.equal(del.headers.get('allow'), 'GET, HEAD');
  assertProblem(await srv.call('POST', '/api/v1/vehicles', { raw: '{}', headers: { 'content-type': 'text/plain' } }), 415);
  assertProblem(await srv.call('POST', '/api/v1/vehicles', { raw: '{}' }), 415);
  assertProblem(await srv.call('POST', '/api/v1/vehicles', { raw: 'a,b', headers: { 'content-type': 'text/csv' } }), 415);
  const big = 'x'.repeat(64 * 1024 + 1);
  const r413 = await srv.call('POST', '/api/v1/vehicles', { raw: `{"name":"${big}"}`, headers: { 'content-type': 'application/json' } });
  assertProblem(r413, 413);
  assert.match(r413.json.detail, /65536 bytes/);
  // exactly at the limit is read (and then judged on its content)
  const at = '{"name":"' + 'y'.repeat(64 * 1024 - 11) + '"}';
  assert.equal(Buffer.byteLength(at), 64 * 1024);
  assertProblem(await srv.call('POST', '/api/v1/vehicles', { raw: at, headers: { 'content-type': 'application/json' } }), 422, { pointer: '/name' });
  const bad = await srv.call('POST', '/api/v1/runs', { raw: '{"vehicle": ', headers: { 'content-type': 'application/json; charset=utf-8' } });
  assertProblem(bad, 400);
  assert.match(bad.json.detail, /malformed JSON at line 1/);
  assertProblem(await srv.call('POST', '/api/v1/runs', { raw: '{"a":1,"a":2}', headers: { 'content-type': 'application/json' } }), 400);
  assertProblem(await srv.call('POST', '/api/v1/runs', { raw: '', headers: { 'content-type': 'application/json' } }), 400);
  assertProblem(await srv.call('POST', '/api/v1/runs', { raw: '[1,2]', headers: { 'content-type': 'application/json' } }), 422, { pointer: '' });
  assertProblem(await srv.get('/api/v1/runs?limit=0'), 400, { parameter: 'limit' });
  assertProblem(await srv.get('/api/v1/runs?limit=501'), 400, { parameter: 'limit' });
  assertProblem(await srv.get('/api/v1/runs?next=abc'), 400, { parameter: 'next' });
  assertProblem(await srv.get('/api/v1/runs?status=finished'), 400, { parameter: 'status' });
  // the server is still fine after all of that
  assert.equal((await srv.get('/healthz', { token: null })).status, 200);
});

test('junk bodies on every endpoint that takes one: always a 4xx problem, never a crash', { timeout: 30000 }, async () => {
  const targets = [['POST', '/api/v1/teams', srv.admin], ['POST', '/api/v1/vehicles'], ['POST', '/api/v1/prices'],
    ['POST', '/api/v1/cycles'], ['POST', '/api/v1/banks'], ['POST', '/api/v1/runs'], ['PATCH', '/api/v1/runs/run_1']];
  const junk = ['null', 'true', '0', '"x"', '[]', '{"":1}', '{"name":null}', '{"vehicle":{}}', '{"vehicle":[],"cycle":{}}',
    '{"seed_cycle":{"speed_kmh":"x"}}', '{"dp":[]}', '{"strategy_params":1}', '{"speed_kmh":[1e400]}',
    '['.repeat(5000) + ']'.repeat(5000), '{"a":' + '{"a":'.repeat(3000) + '1' + '}'.repeat(3001),
    '"\\ud800"', '{"name":"\\u0000"}', '\u00ff\u00fe', '{"tags":[' + '"t",'.repeat(1000) + '"t"]}',
    JSON.stringify({ vehicle: 'sedan-lfp', cycle: { name: 'x', speed_kmh: new Array(86402).fill(1) } })];
  for (const [method, path, token] of targets) {
    for (const body of junk) {
      const r = await srv.call(method, path, { token: token || srv.token, raw: body, headers: { 'content-type': 'application/json' } });
      assert.ok(r.status >= 400 && r.status < 500, `${method} ${path} ${body.slice(0, 40)}: ${r.status} ${r.text}`);
      assert.equal(r.json.status, r.status);
    }
  }
  assert.equal((await srv.get('/healthz', { token: null })).status, 200);
});

test('a second server on the same database refuses to start', { timeout: 20000 }, async () => {
  const twin = new Server({ dir: srv.dir, workers: 1 });
  await assert.rejects(twin.start(), /in use by another phevlife serve/);
  assert.equal((await srv.get('/healthz', { token: null })).status, 200);
});
