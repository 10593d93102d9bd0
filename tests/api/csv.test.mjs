// CSV answers (issue 13): a run's days (streamed), its profile day, compare, a sweep's cells and a
// cell's profile, a replacement study's rows. Each CSV is checked against the JSON of the same
// request: the header is the JSON's field names (nested members as parent.member), every value
// is the JSON's number, boolean, string or null; ?format= and Accept both choose it, with the
// attachment's file name; a 20 000-day run's days stream. And unknown query parameters are a
// 400 naming them, on every route (the route table declares what each takes).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import { Server, assertProblem } from './helpers.mjs';
import { parseCsv } from '../../static/js/csv.js';

let srv;
const R = {};

before(async () => {
  srv = await new Server({ workers: 2 }).start();
  const base = { vehicle: 'sedan-lfp', cycle: 'commute', max_days: 30 };
  R.sr = (await srv.run({ ...base, name: 'sr, "quoted", name', strategy: 'sr', profile_days: [7] })).id;
  R.cdcs = (await srv.run({ ...base, name: '=cdcs+HYPERLINK("x")', strategy: 'cdcs' })).id;
  const sw = await srv.post('/api/v1/sweeps', { vehicle: 'lsv-leadacid', cycle: 'udds-lsv', strategies: ['cdcs', 'sr'], axes: { h2: [2, 3], grid: [0.1, 0.12] }, horizon: 'day' });
  assert.equal(sw.status, 202, sw.text);
  R.sweep = sw.json.id;
  const rs = await srv.post('/api/v1/replace-studies', { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', thresholds: [0.8, 0.9], horizon_days: 200 });
  assert.equal(rs.status, 202, rs.text);
  R.study = rs.json.id;
  await srv.waitRun(R.sr);
  await srv.waitRun(R.cdcs);
});
after(async () => srv && srv.cleanup());

async function waitStudy(path) {
  for (let i = 0; i < 1200; i++) {
    const r = await srv.get(path);
    if (r.json.status === 'done') return r.json;
    assert.notEqual(r.json.status, 'failed', r.text);
    await new Promise((res) => setTimeout(res, 100));
  }
  throw new Error(`${path} did not finish`);
}

/** The CSV answer of `path` (?format=csv added, or the Accept header): its rows of strings. */
async function csvOf(path, { accept = false } = {}) {
  const sep = path.includes('?') ? '&' : '?';
  const r = accept ? await srv.get(path, { headers: { accept: 'text/csv' } }) : await srv.get(`${path}${sep}format=csv`);
  assert.equal(r.status, 200, r.text);
  assert.equal(r.headers.get('content-type'), 'text/csv; charset=utf-8');
  assert.match(r.text, /\r\n$/, 'CRLF line ends (RFC 4180)');
  return { rows: parseCsv(r.text).filter((row) => row.length > 1 || row[0] !== ''), disposition: r.headers.get('content-disposition'), text: r.text };
}

/** A CSV field equals the JSON value it stands for, exactly. */
function sameValue(field, value, label) {
  if (value === null || value === undefined) assert.equal(field, '', label);
  else if (typeof value === 'number') {
    assert.notEqual(field, '', label);
    assert.equal(Number(field), value, label);
  } else if (typeof value === 'boolean') assert.equal(field, String(value), label);
  else if (typeof value === 'string') assert.equal(field, /^[=+\-@\t\r]/.test(value) ? `'${value}` : value, label);
  else assert.deepEqual(JSON.parse(field), value, label);
}

const at = (o, path) => path.split('.').reduce((v, k) => (v && typeof v === 'object' ? v[k] : undefined), o);

/** Every row of the CSV equals its JSON object, column by column (columns are member paths). */
function sameRows(rows, objects, label) {
  const [header, ...body] = rows;
  assert.equal(body.length, objects.length, `${label}: one row per object`);
  body.forEach((row, i) => {
    assert.equal(row.length, header.length, `${label} row ${i}: as many fields as the header`);
    header.forEach((col, j) => sameValue(row[j], at(objects[i], col), `${label} row ${i} ${col}`));
  });
}

/** The leaf member paths of an object, in order (nested objects as parent.member). */
function leaves(o, prefix = '') {
  return Object.entries(o).flatMap(([k, v]) => (v && typeof v === 'object' && !Array.isArray(v) && Object.keys(v).length ? leaves(v, `${prefix}${k}.`) : [`${prefix}${k}`]));
}

test('a run\u2019s days: the JSON\u2019s fields and numbers, by ?format=csv and by Accept, with fields= and a range', { timeout: 60000 }, async () => {
  const json = (await srv.get(`/api/v1/runs/${R.sr}/days`)).json;
  assert.equal(json.days.length, 30);
  for (const accept of [false, true]) {
    const { rows, disposition } = await csvOf(`/api/v1/runs/${R.sr}/days`, { accept });
    assert.deepEqual(rows[0], Object.keys(json.days[0]), 'the header is the day\u2019s field names, in order');
    sameRows(rows, json.days, `days (accept ${accept})`);
    assert.equal(disposition, `attachment; filename="run-${R.sr}-days.csv"`);
  }
  // the numbers are the JSON's own text (17 significant digits), not a re-encoding
  const raw = (await srv.get(`/api/v1/runs/${R.sr}/days?from=3&to=3`)).text;
  const { rows: three } = await csvOf(`/api/v1/runs/${R.sr}/days?from=3&to=3`);
  three[0].forEach((col, j) => {
    const m = new RegExp(`"${col}":(-?[0-9][0-9.eE+-]*)`).exec(raw);
    if (m) assert.equal(three[1][j], m[1], `${col}: the JSON's digits`);
  });
  // fields= selects the columns as it selects the members; day first, each once
  const sel = `/api/v1/runs/${R.sr}/days?from=10&to=12&fields=cost_total,delta_fc,cost_total`;
  const part = (await srv.get(sel)).json;
  const { rows, disposition } = await csvOf(sel);
  assert.deepEqual(rows[0], ['day', 'cost_total', 'delta_fc']);
  assert.deepEqual(rows[0], Object.keys(part.days[0]));
  sameRows(rows, part.days, 'selected days');
  assert.equal(disposition, `attachment; filename="run-${R.sr}-days-10-12.csv"`);
  // format=json is the JSON; an Accept that prefers JSON too; an unknown format is a 400
  const explicit = await srv.get(`/api/v1/runs/${R.sr}/days?format=json&to=2`);
  assert.equal(explicit.headers.get('content-type'), 'application/json');
  assert.equal(explicit.json.days.length, 2);
  const prefers = await srv.get(`/api/v1/runs/${R.sr}/days?to=2`, { headers: { accept: 'text/csv;q=0.5, application/json' } });
  assert.equal(prefers.headers.get('content-type'), 'application/json');
  const csvFirst = await srv.get(`/api/v1/runs/${R.sr}/days?to=2`, { headers: { accept: 'text/csv, application/json;q=0.9' } });
  assert.equal(csvFirst.headers.get('content-type'), 'text/csv; charset=utf-8');
  assertProblem(await srv.get(`/api/v1/runs/${R.sr}/days?format=xml`), 400, { parameter: 'format' });
  assertProblem(await srv.get(`/api/v1/runs/${R.sr}/days?format=csv&fields=nope`), 400, { parameter: 'fields' });
  assertProblem(await srv.get(`/api/v1/runs/run_AAAAAAAAAAAAAAAAAAAAAA/days?format=csv`), 404);
});

test('a run\u2019s profile day: one row per decision interval, the profile\u2019s arrays as columns', { timeout: 30000 }, async () => {
  for (const day of [1, 7]) {
    const json = (await srv.get(`/api/v1/runs/${R.sr}/days/${day}`)).json;
    const p = json.profile;
    const cols = Object.keys(p).filter((k) => Array.isArray(p[k]));
    assert.deepEqual(cols, ['t_s', 'u', 'soc', 'p_batt_w', 'p_fc_w']);
    const { rows, disposition } = await csvOf(`/api/v1/runs/${R.sr}/days/${day}`, { accept: day === 7 });
    assert.deepEqual(rows[0], cols);
    assert.equal(rows.length - 1, p.t_s.length);
    rows.slice(1).forEach((row, i) => cols.forEach((c, j) => sameValue(row[j], p[c][i], `day ${day} ${c}[${i}]`)));
    assert.equal(disposition, `attachment; filename="run-${R.sr}-day-${day}-profile.csv"`);
  }
  // a day without a stored profile has no profile CSV (its JSON has no profile either)
  assert.equal((await srv.get(`/api/v1/runs/${R.sr}/days/2`)).json.profile, undefined);
  assertProblem(await srv.get(`/api/v1/runs/${R.sr}/days/2?format=csv`), 404);
});

test('compare: one row per run, nested members as parent.member, the baseline on every row', { timeout: 30000 }, async () => {
  const q = `/api/v1/compare?runs=${R.sr},${R.cdcs}&baseline=${R.cdcs}`;
  const json = (await srv.get(q)).json;
  for (const accept of [false, true]) {
    const { rows, disposition } = await csvOf(q, { accept });
    assert.deepEqual(rows[0], ['baseline', ...leaves(json.runs[0])], 'the header: every member of a run, in order');
    assert.ok(rows[0].includes('relative_total.total') && rows[0].includes('summary.cost_total'));
    sameRows(rows, json.runs.map((r) => ({ ...r, baseline: json.baseline })), 'compare');
    assert.equal(rows[1][rows[0].indexOf('name')], 'sr, "quoted", name', 'a name with a comma and quotes survives');
    assert.equal(rows[2][rows[0].indexOf('name')], `'=cdcs+HYPERLINK("x")`, 'a name a spreadsheet would evaluate is written after a quote');
    assert.equal(disposition, `attachment; filename="compare-${R.sr}-${R.cdcs}.csv"`);
  }
  assertProblem(await srv.get(`/api/v1/compare?runs=${R.sr}&format=pdf`), 400, { parameter: 'format' });
});

test('a sweep\u2019s cells and a cell\u2019s profile, a replacement study\u2019s rows', { timeout: 120000 }, async () => {
  await waitStudy(`/api/v1/sweeps/${R.sweep}`);
  const cells = (await srv.get(`/api/v1/sweeps/${R.sweep}/cells`)).json.cells;
  assert.equal(cells.length, 8);
  for (const accept of [false, true]) {
    const { rows, disposition } = await csvOf(`/api/v1/sweeps/${R.sweep}/cells`, { accept });
    assert.deepEqual(rows[0], Object.keys(cells[0]));
    assert.ok(rows[0].includes('h2') && rows[0].includes('grid'), 'the axes are columns');
    sameRows(rows, cells, 'cells');
    assert.equal(disposition, `attachment; filename="sweep-${R.sweep}-cells.csv"`);
  }
  const day = (await srv.get(`/api/v1/sweeps/${R.sweep}/cells/5`)).json.day;
  const { rows, disposition } = await csvOf(`/api/v1/sweeps/${R.sweep}/cells/5`);
  assert.deepEqual(rows[0], ['t_s', 'u', 'soc', 'p_batt_w', 'p_fc_w']);
  rows.slice(1).forEach((row, i) => rows[0].forEach((c, j) => sameValue(row[j], day.profile[c][i], `cell 5 ${c}[${i}]`)));
  assert.equal(rows.length - 1, day.profile.t_s.length);
  assert.equal(disposition, `attachment; filename="sweep-${R.sweep}-cell-5-profile.csv"`);

  const study = await waitStudy(`/api/v1/replace-studies/${R.study}`);
  assert.equal(study.rows.length, 2);
  for (const accept of [false, true]) {
    const { rows: rr, disposition: d } = await csvOf(`/api/v1/replace-studies/${R.study}`, { accept });
    assert.deepEqual(rr[0], Object.keys(study.rows[0]));
    sameRows(rr, study.rows, 'study rows');
    assert.equal(d, `attachment; filename="replace-study-${R.study}-rows.csv"`);
  }
});

/** GET path over a raw connection: when each piece of the body came, and the headers. */
function stream(path) {
  return new Promise((resolve, reject) => {
    const req = http.get(`${srv.url}${path}`, { headers: { authorization: `Bearer ${srv.token}` } }, (res) => {
      const pieces = [];
      let firstAt = null;
      res.on('data', (d) => { if (firstAt === null) firstAt = pieces.length; pieces.push(d); });
      res.on('end', () => resolve({ headers: res.headers, status: res.statusCode, pieces, text: Buffer.concat(pieces).toString('utf8') }));
      res.on('error', reject);
    });
    req.on('error', reject);
  });
}

test('a 20 000-day run\u2019s days stream as CSV and as JSON: chunked, in pieces, every day there, the two equal', { timeout: 240000 }, async () => {
  // a two-minute cycle: days of ~0.2 ms, the pack replaced at 0.9, so the run lasts 20 000 days
  const speed = [0, ...Array.from({ length: 29 }, (_, i) => 3 * (i + 1)), ...Array(60).fill(87), ...Array.from({ length: 29 }, (_, i) => 87 - 3 * (i + 1))];
  const cyc = await srv.post('/api/v1/cycles', { name: 'blip', speed_kmh: speed });
  assert.equal(cyc.status, 201, cyc.text);
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: cyc.json.id, strategy: 'sr', replace_at: 0.9, max_days: 20000 });
  const done = await srv.waitRun(run.id, ['done'], 200000);
  assert.equal(done.days_done, 20000);
  const r = await stream(`/api/v1/runs/${run.id}/days?format=csv`);
  assert.equal(r.status, 200);
  assert.equal(r.headers['transfer-encoding'], 'chunked', 'written while it leaves, its length unknown at the start');
  assert.equal(r.headers['content-length'], undefined);
  assert.ok(r.pieces.length > 10, `the body came in ${r.pieces.length} pieces`);
  assert.ok(r.pieces[0].length < r.text.length / 10, 'the first bytes came long before the whole body');
  const lines = r.text.trimEnd().split('\r\n');
  assert.equal(lines.length, 20001, 'the header and every day');
  const header = lines[0].split(',');
  assert.deepEqual(lines.slice(1).map((l) => Number(l.split(',')[0])), Array.from({ length: 20000 }, (_, i) => i + 1), 'days 1 to 20000 in order');
  const tail = (await srv.get(`/api/v1/runs/${run.id}/days?from=19990`)).json.days;
  sameRows([header, ...lines.slice(19990).map((l) => parseCsv(l)[0])], tail, 'the last days');
  const json = (await srv.get(`/api/v1/runs/${run.id}/days?from=1&to=40`)).json.days;
  sameRows([header, ...lines.slice(1, 41).map((l) => parseCsv(l)[0])], json, 'the first days');
  // the JSON streams the same way: chunked, in pieces, the same days, the count at the end
  const j = await stream(`/api/v1/runs/${run.id}/days`);
  assert.equal(j.status, 200);
  assert.equal(j.headers['transfer-encoding'], 'chunked');
  assert.equal(j.headers['content-length'], undefined);
  assert.ok(j.pieces.length > 10, `the JSON came in ${j.pieces.length} pieces`);
  const whole = JSON.parse(j.text);
  assert.equal(whole.count, 20000);
  assert.equal(whole.days.length, 20000);
  assert.deepEqual(whole.days.slice(19989), tail);
  const some = JSON.parse((await stream(`/api/v1/runs/${run.id}/days?fields=cost_total&from=19999`)).text);
  assert.deepEqual(some, { run: run.id, status: 'done', days_done: 20000, from: 19999, to: 20000, days: tail.slice(-2).map((d) => ({ day: d.day, cost_total: d.cost_total })), count: 2 });
});

test('unknown query parameters are a 400 naming them, on every kind of route; the declared ones work', { timeout: 30000 }, async () => {
  const cases = [
    ['GET', '/healthz?verbose=1', 'verbose'],
    ['GET', '/api/v1/runs?limit=2&stauts=done', 'stauts'],
    ['GET', `/api/v1/runs/${R.sr}/days?form=1`, 'form'],
    ['GET', `/api/v1/runs/${R.sr}?snapshot=true&x=`, 'x'],
    ['GET', `/api/v1/compare?runs=${R.sr}&base=${R.sr}`, 'base'],
    ['GET', `/api/v1/sweeps/${R.sweep}/cells?fields=cost_total`, 'fields'],
    ['GET', '/api/v1/team?limit=1', 'limit'],
    ['DELETE', `/api/v1/runs/${R.cdcs}?force=1`, 'force'],
  ];
  for (const [method, path, parameter] of cases) {
    const r = await srv.call(method, path, { token: path.startsWith('/healthz') ? null : srv.token });
    assertProblem(r, 400, { parameter });
    assert.match(r.json.detail, new RegExp(`'${parameter}'`));
  }
  assert.equal((await srv.get(`/api/v1/runs/${R.cdcs}`)).status, 200, 'the DELETE with a bad parameter deleted nothing');
  // with a body: refused before anything is queued or stored
  const before = (await srv.get('/api/v1/runs?limit=500')).json.items.length;
  assertProblem(await srv.post('/api/v1/runs?dry_run=1', { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 2 }), 400, { parameter: 'dry_run' });
  assertProblem(await srv.patch(`/api/v1/runs/${R.sr}?notify=1`, { name: 'renamed' }), 400, { parameter: 'notify' });
  assertProblem(await srv.call('POST', '/api/v1/cycles?name=t&unit=mph', { raw: 'time_s,speed_kmh\n0,0\n1,2\n', headers: { 'content-type': 'text/csv' } }), 400, { parameter: 'unit' });
  assert.equal((await srv.get('/api/v1/runs?limit=500')).json.items.length, before, 'nothing was queued');
  assert.equal((await srv.get(`/api/v1/runs/${R.sr}`)).json.name, 'sr, "quoted", name', 'nothing was changed');
  // the parameters each route declares still work
  for (const path of ['/api/v1/runs?limit=1&status=done&strategy=sr&shared=false&mine=true&tag=x', '/api/v1/runs?cursor=' + R.sr,
    `/api/v1/runs/${R.sr}?snapshot=1`, '/api/v1/cycles/udds?samples=1', '/api/v1/banks/hwfet-161?cycles=1', '/api/v1/vehicles?limit=5',
    `/api/v1/compare?runs=${R.sr},${R.cdcs}&baseline=${R.sr}&format=json`, `/api/v1/replace-studies/${R.study}?format=json`]) {
    const r = await srv.get(path);
    assert.equal(r.status, 200, `${path}: ${r.text}`);
  }
});
