// The dashboard in Debian's Chromium against a real `phevlife serve` (fresh database, loopback
// port): token, runs table, new-run form and its validation errors, live progress, run detail
// charts with data, compare against the API's numbers, shared runs of another team, cancel and
// delete, cycles and banks; no console error anywhere. Screenshots go to tests/artifacts/.
import { test, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { apiClient, waitRun, screenshot, charts, canvasInk, samePrinted } from './harness.mjs';
import { browserSuite } from './suite.mjs';

const ctx = browserSuite({ signIn: false, timeout: 15000 });
let srv;
let page;
let call;
beforeEach(() => { ({ srv, page, call } = ctx); });
const allowStatus = (status) => ctx.allowStatus(status);
const go = (hash, ready) => ctx.go(hash, ready);

/** Numbers as the page prints them ("15,955" -> 15955, "–" -> null). */
function num(text) {
  const t = text.trim().replace(/,/g, '');
  return t === '–' || t === 'n/a' || t === '' ? null : Number(t);
}

async function chartsByName() {
  return Object.fromEntries((await charts(page)).map((c) => [c.name, c]));
}

test('the token comes from the #token= fragment, is kept, and leaves the address bar', async () => {
  await go(`#token=${srv.token}`, '#runs-table');
  assert.equal(await page.textContent('#team'), 'team default');
  assert.ok(!page.url().includes('token='), 'the token is removed from the URL');
  assert.equal(await page.evaluate(() => localStorage.getItem('phevlife.token')), srv.token);
  await page.waitForSelector('.empty-state');
  await page.reload();
  await page.waitForSelector('#runs-table');
  assert.equal(await page.textContent('#team'), 'team default');
});

test('a page changed while the team is still loading shows one view, the newer one', async () => {
  // the team answer held back, then the hash changed twice: each render waits for it
  let release;
  const held = new Promise((r) => { release = r; });
  await page.route('**/api/v1/team', async (route) => { await held; await route.continue(); });
  try {
    await page.goto(`${srv.url}/#token=${srv.token}`);
    await page.evaluate(() => { location.hash = '#/compare'; });
    await page.evaluate(() => { location.hash = '#/sweeps'; });
    await page.waitForTimeout(100);
    release();
    await page.waitForSelector('#sweeps-table');
    await page.waitForTimeout(300);
    assert.equal(await page.locator('#view > *').count(), 1, 'exactly one view');
    assert.equal(await page.locator('#sweeps-table').count(), 1);
  } finally {
    release();
    await page.unroute('**/api/v1/team');
  }
});

test('a refused token gives a clear 401 message and a way to paste another', async () => {
  allowStatus(401);
  await go('#token=phv_000000000000_000000000000000000000000000000000000000000000000', '#token-error');
  const msg = await page.textContent('#token-error');
  assert.match(msg, /401/);
  assert.match(msg, /refused/);
  await screenshot(page, 'token-401');
  await page.fill('#token-input', srv.token);
  await page.click('.token-box button[type=submit]');
  await page.waitForSelector('#runs-table');
  assert.equal(await page.textContent('#team'), 'team default');
});

test('the new-run form shows the API\u2019s validation error next to the field its pointer names', async () => {
  allowStatus(422);
  await go('#/new', '#run-form');
  await page.selectOption('#run-strategy', 'ddp');
  // the grid limits and defaults of the form are the engine's, as GET /presets serves them
  const dpServed = Object.fromEntries((await call('GET', '/presets')).dp_schema.params.map((p) => [p.name, p]));
  for (const k of ['decision_s', 'soc_points', 'u_points']) {
    assert.equal(await page.getAttribute(`#dp-${k}`, 'max'), String(dpServed[k].max), k);
    assert.equal(await page.getAttribute(`#dp-${k}`, 'placeholder'), String(dpServed[k].default), k);
  }
  await page.fill('#dp-soc_points', '5000');
  await screenshot(page, 'new-run');
  await page.click('#run-submit');
  const err = page.locator('[data-error-for="/dp/soc_points"]');
  await err.waitFor({ state: 'visible' });
  assert.match(await err.textContent(), /1001/);
  assert.equal(await page.getAttribute('#dp-soc_points', 'aria-invalid'), 'true');
  assert.equal((await page.textContent('#form-error')).trim(), '', 'no form-level error when a field is named');
  assert.equal((await call('GET', '/runs')).items.length, 0, 'nothing was queued');
  await screenshot(page, 'new-run-error');

  // a strategy parameter out of range lands next to its own field
  await page.selectOption('#run-strategy', 'sr');
  await page.fill('#sp-u_sr', '7');
  await page.click('#run-submit');
  const e2 = page.locator('[data-error-for="/strategy_params/u_sr"]');
  await e2.waitFor({ state: 'visible' });
  assert.ok((await e2.textContent()).length > 3);
  assert.ok(await page.locator('[data-error-for="/dp/soc_points"]').isHidden(), 'the earlier error is cleared');
});

let formRun;

test('a run created from the form is shown progressing live, then finished', async () => {
  await go('#/new', '#run-form');
  await page.fill('#run-name', 'ddp from the form');
  await page.selectOption('#run-vehicle', 'sedan-lfp');
  await page.selectOption('#run-cycle', 'commute');
  await page.selectOption('#run-strategy', 'ddp');
  await page.fill('#run-max_days', '150');
  // a fine grid: 150 days take seconds, so the page polls it running (the default grid's 150
  // days take well under a second since issue 14)
  await page.fill('#dp-soc_points', '401');
  await page.fill('#dp-u_points', '21');
  await page.fill('#run-tags', 'browser, ddp');
  await page.check('#run-shared');
  await page.click('#run-submit');
  await page.waitForFunction(() => /^#\/runs\/run_[A-Za-z0-9_-]+/.test(location.hash));
  formRun = /#\/runs\/(run_[A-Za-z0-9_-]+)/.exec(page.url())[1];
  const created = await call('GET', `/runs/${formRun}`);
  assert.equal(created.name, 'ddp from the form');
  assert.equal(created.strategy, 'ddp');
  assert.equal(created.max_days, 150);
  assert.equal(created.shared, true);
  assert.deepEqual(created.tags, ['browser', 'ddp']);

  // while it computes: a progress bar and a growing number of days in the charts
  await page.waitForSelector('#run-progress .progress');
  const seen = [];
  let shot = false;
  for (let i = 0; i < 600; i++) {
    const c = await chartsByName();
    const n = c.degradation ? c.degradation.points : 0;
    seen.push(n);
    if (n > 0 && n < 150 && !shot) { shot = true; await screenshot(page, 'run-detail-running'); }
    if (await page.$('#run-progress .progress') === null) break;
    await page.waitForTimeout(100);
  }
  const partial = seen.filter((n) => n > 0 && n < 150);
  assert.ok(partial.length > 0, `saw the charts with part of the days while running (${[...new Set(seen)].join(', ')})`);
  await page.waitForFunction(() => document.querySelector('.detail-view .badge')?.textContent === 'done', null, { timeout: 60000 });
  await page.waitForFunction(() => (window.phevCharts().find((c) => c.name === 'degradation') || {}).points === 150);
  const done = await call('GET', `/runs/${formRun}`);
  assert.equal(done.status, 'done');
  assert.equal(done.days_done, 150);
});

test('the run detail draws every chart with data', async () => {
  const run = await call('GET', `/runs/${formRun}`);
  await go(`#/runs/${formRun}`, '.detail-view[data-ready]');
  const c = await chartsByName();
  for (const name of ['daily-cost', 'degradation', 'cumulative-cost', 'soc', 'energy']) {
    assert.ok(c[name], `chart ${name} exists`);
    assert.equal(c[name].points, 150, `${name} has every day`);
    for (const s of c[name].series) {
      if (s.label === 'pack replacement') continue;
      assert.equal(s.nonNull, 150, `${name}: ${s.label} has a value every day`);
    }
    const ink = await canvasInk(page, `#chart-${name}`);
    assert.ok(ink > 500, `${name} has drawn coloured pixels (${ink})`);
  }
  for (const name of ['profile', 'profile-soc']) {
    assert.ok(c[name] && c[name].points > 2, `${name} has the day's intervals`);
    assert.ok(c[name].series.every((s) => s.nonNull > 2), `${name} series have data`);
    assert.ok(await canvasInk(page, `#chart-${name}`) > 200, `${name} is drawn`);
  }
  // the cards agree with the summary
  const cards = await page.$$eval('#run-cards .card', (els) => Object.fromEntries(els.map((e) => [e.querySelector('.k').textContent, e.querySelector('.v').firstChild.textContent])));
  assert.equal(num(cards.life), run.summary.days);
  assert.ok(samePrinted(cards['total cost'], run.summary.cost_total), `total ${cards['total cost']} vs ${run.summary.cost_total}`);
  // day 100 is kept with a profile: choosing it redraws the power split
  await page.selectOption('#profile-day', '100');
  await page.waitForFunction(() => document.querySelector('#profile-note')?.textContent.includes('km'));
  const day100 = await call('GET', `/runs/${formRun}/days/100`);
  assert.equal((await chartsByName()).profile.points, day100.profile.t_s.length + 1);
  await screenshot(page, 'run-detail');
});

let srRun;

test('compare two runs: the lifetime table shows the API\u2019s numbers', async () => {
  const r = await call('POST', '/runs', { name: 'sr 150 d', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 150 });
  srRun = (await waitRun(call, r.id)).id;
  await go('#/runs', `#runs-table tr[data-id="${srRun}"][data-status="done"]`);
  await page.check(`#runs-table tr[data-id="${formRun}"] input[type=checkbox]`);
  await page.check(`#runs-table tr[data-id="${srRun}"] input[type=checkbox]`);
  await screenshot(page, 'runs');
  await page.click('#compare-selected');
  await page.waitForSelector('#table-lifetime tbody tr');
  await page.selectOption('#baseline', srRun);
  await page.waitForSelector(`#table-lifetime tr.baseline[data-run="${srRun}"]`);
  await page.waitForSelector(`#table-same-day tr[data-run="${formRun}"]`);
  const api = await call('GET', `/compare?runs=${formRun},${srRun}&baseline=${srRun}`);
  for (const row of api.runs) {
    const cells = await page.$$eval(`#table-lifetime tr[data-run="${row.id}"] td[data-key]`, (tds) => Object.fromEntries(tds.map((td) => [td.dataset.key, td.textContent])));
    const s = row.summary;
    assert.equal(num(cells.days), s.days);
    const want = { h2: s.cost_h2, battery: s.cost_battery + s.cost_replacement, grid: s.cost_grid, fc: s.cost_fc, total: s.cost_total };
    for (const [k, v] of Object.entries(want)) assert.ok(samePrinted(cells[k], v), `${row.id} ${k}: ${cells[k]} vs ${v}`);
    assert.ok(samePrinted(cells.relative_total, row.relative_total.total), `${row.id} ratio ${cells.relative_total} vs ${row.relative_total.total}`);
  }
  const other = api.runs.find((x) => x.id === formRun);
  const same = await page.$$eval(`#table-same-day tr[data-run="${formRun}"] td[data-key]`, (tds) => Object.fromEntries(tds.map((td) => [td.dataset.key, td.textContent])));
  for (const k of ['h2', 'battery', 'grid', 'fc', 'total']) {
    const v = other.relative_same_day ? other.relative_same_day[k] : null;
    assert.ok(samePrinted(same[`same_day_${k}`], v), `same-day ${k}: ${same[`same_day_${k}`]} vs ${v}`);
  }
  await page.waitForFunction(() => window.phevCharts().filter((c) => c.name.startsWith('cmp-')).length === 6);
  const bars = (await charts(page)).find((x) => x.name === 'cmp-components');
  assert.equal(bars.points, 2, 'one bar per run');
  assert.ok(bars.series.every((x) => x.nonNull === 2), 'every component of both runs');
  for (const c of (await charts(page)).filter((x) => x.name.startsWith('cmp-') && x.name !== 'cmp-components')) {
    assert.equal(c.points, 150);
    assert.deepEqual(c.series.map((s) => s.nonNull), [150, 150], `${c.name} overlays both runs`);
    assert.ok(await canvasInk(page, `#chart-${c.name}`) > 300, `${c.name} is drawn`);
  }
  await screenshot(page, 'compare');
});

test('compare says plainly when a run did not follow its trace', async () => {
  const u = await call('POST', '/runs', { name: 'unmanaged 5 d', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'unmanaged', max_days: 5 });
  const id = (await waitRun(call, u.id)).id;
  await go(`#/compare?runs=${srRun},${id}`, `#table-lifetime tr[data-run="${id}"]`);
  assert.match(await page.textContent('#trace-not-followed'), /unmanaged 5 d did not follow the trace \(on 5 days\)/);
  assert.match(await page.textContent(`#table-lifetime tr[data-run="${id}"] td[data-key="infeasible_days"]`), /^5: trace not followed$/);
  assert.equal(await page.textContent(`#table-lifetime tr[data-run="${srRun}"] td[data-key="infeasible_days"]`), '0');
});

test('another team\u2019s shared run is listed, comparable, and not deletable', async () => {
  const admin = readFileSync(path.join(srv.dir, 'admin.token'), 'utf8').trim();
  const team = await apiClient(srv.url, admin)('POST', '/teams', { name: 'lab-b' });
  const tokenB = team.token;
  assert.ok(tokenB, 'POST /teams returns the token');
  const b = apiClient(srv.url, tokenB);
  const shared = await b('POST', '/runs', { name: 'lab-b cdcs', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'cdcs', max_days: 60, shared: true });
  await b('POST', '/runs', { name: 'lab-b private', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 10 });
  await waitRun(b, shared.id);
  await go('#/runs', `#runs-table tr[data-id="${shared.id}"]`);
  const row = page.locator(`#runs-table tr[data-id="${shared.id}"]`);
  assert.match(await row.textContent(), /lab-b/);
  assert.equal(await row.locator('button', { hasText: 'Delete' }).count(), 0, 'no delete on another team\u2019s run');
  assert.equal(await page.locator('#runs-table tr', { hasText: 'lab-b private' }).count(), 0, 'private runs of other teams are not listed');
  await page.selectOption('#runs-scope', 'others');
  assert.equal(await page.locator('#runs-table tbody tr').count(), 1);
  await go(`#/compare?runs=${srRun},${shared.id}`, `#table-lifetime tr[data-run="${shared.id}"]`);
  assert.match(await page.textContent(`#table-lifetime tr[data-run="${shared.id}"]`), /lab-b/);
});

test('cancel and delete from the runs table', async () => {
  const r = await call('POST', '/runs', { name: 'long ddp', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'ddp', max_days: 5000 });
  await go('#/runs', `#runs-table tr[data-id="${r.id}"] .progress`);
  await screenshot(page, 'runs-live');
  await page.click(`#runs-table tr[data-id="${r.id}"] button:has-text("Cancel")`);
  await page.waitForSelector(`#runs-table tr[data-id="${r.id}"][data-status="cancelled"]`, { timeout: 20000 });
  const del = page.locator(`#runs-table tr[data-id="${r.id}"] button:has-text("Delete")`);
  await del.click();
  assert.equal(await del.textContent(), 'Delete?', 'delete asks for a second click');
  await del.click();
  await page.waitForSelector(`#runs-table tr[data-id="${r.id}"]`, { state: 'detached' });
  allowStatus(404);
  await assert.rejects(call('GET', `/runs/${r.id}`), /404/);
});

test('cycles and banks: speed traces and bank statistics against the seed', async () => {
  await go('#/library?cycle=commute', '#chart-cycle-speed canvas');
  let c = await chartsByName();
  assert.ok(c['cycle-speed'].points > 5000, 'commute trace at 1 Hz');
  assert.ok(await canvasInk(page, '#chart-cycle-speed') > 500);
  await screenshot(page, 'library-cycle');
  await go('#/library?bank=hwfet-161&index=3', '#chart-bank-cycle-speed canvas');
  await page.waitForSelector('#chart-bank-spread canvas');
  c = await chartsByName();
  assert.equal(c['bank-spread'].points, 1000, 'one point per cycle of the bank');
  assert.ok(c['bank-cycle-speed'].series[0].nonNull > 1000, 'cycle 3 trace');
  assert.ok(c['bank-cycle-speed'].series[1].nonNull > 500, 'seed trace overlaid');
  const rows = await page.$$eval('#bank-stats tbody tr', (trs) => trs.map((tr) => tr.firstChild.textContent));
  assert.deepEqual(rows, ['seed', 'bank mean', 'cycle 3']);
  const api = await call('GET', '/banks/hwfet-161/cycles/3');
  const cells = await page.$$eval('#bank-stats tbody tr:nth-child(3) td', (tds) => tds.slice(1).map((td) => td.textContent));
  assert.ok(samePrinted(cells[0], api.stats.mean_speed_kmh), `mean speed ${cells[0]} vs ${api.stats.mean_speed_kmh}`);
  await page.selectOption('#bank-figure', 'rms_accel_ms2');
  await page.waitForFunction(() => window.phevCharts().some((x) => x.name === 'bank-spread'));
  await screenshot(page, 'library-bank');
});
