// The Sweeps view in Debian's Chromium against a real `phevlife serve` (fresh database): the
// launch form and the API's validation errors at their fields, a tiny day sweep launched from the
// form (lsv-leadacid on nycc, ddp with a coarse grid, 2 x 3 price axes, ratio bounds) followed
// live to done, every metric's heatmap drawn with the right number of cells and coloured pixels,
// a clicked cell's figures against GET /sweeps/{id}/cells and its day's power split and SOC
// against GET /sweeps/{id}/cells/{index}, and the sweeps table. No console error.
import { test, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { screenshot, canvasInk, charts, assertCsvRows } from './harness.mjs';
import { browserSuite } from './suite.mjs';

const ctx = browserSuite({ timeout: 15000 });
let page;
let call;
let sweepId;
beforeEach(() => { ({ page, call } = ctx); });
const allowStatus = (status) => ctx.allowStatus(status);
const go = (hash, ready) => ctx.go(hash, ready);

async function waitSweep(id, timeoutMs = 120000) {
  const t0 = Date.now();
  for (;;) {
    const s = await call('GET', `/sweeps/${id}`);
    if (s.status !== 'queued' && s.status !== 'running' && (!s.bounds_requested || s.bounds_ready || s.status !== 'done')) return s;
    if (Date.now() - t0 > timeoutMs) throw new Error(`sweep ${id} still ${s.status} after ${timeoutMs} ms`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

async function fillTinySweep() {
  await page.fill('#sweep-name', 'tiny lsv sweep');
  await page.selectOption('#sweep-vehicle', 'lsv-leadacid');
  await page.selectOption('#sweep-cycle', 'nycc');
  for (const box of await page.$$('#sweep-strategies input[type=checkbox]')) {
    if ((await box.getAttribute('value')) === 'ddp') await box.check(); else await box.uncheck();
  }
  for (const k of ['h2', 'battery', 'grid', 'fc', 'cells_parallel', 'fc_power_kw']) await page.fill(`#axis-${k}`, '');
  await page.fill('#axis-h2', '2, 6');
  await page.fill('#axis-battery', '100:300:100');
  await page.fill('#sweep-dp-soc_points', '21');
  await page.fill('#sweep-dp-u_points', '4');
}

test('the sweep form shows the API\u2019s validation error at the axis its pointer names', async () => {
  allowStatus(422);
  await go('#/sweeps/new', '#sweep-form');
  assert.equal(await page.getAttribute('[data-nav="sweeps"]', 'class'), 'active');
  await fillTinySweep();
  assert.match(await page.textContent('#sweep-cells'), /6 cells × 1 strategy/);
  await page.fill('#axis-h2', '1:1000:0.01'); // 99 901 values: over the 1000-per-axis limit
  await page.click('#sweep-submit');
  const err = page.locator('[data-error-for="/axes/h2"]');
  await err.waitFor({ state: 'visible' });
  assert.ok((await err.textContent()).length > 5);
  assert.equal(await page.getAttribute('#axis-h2', 'aria-invalid'), 'true');
  assert.equal((await page.textContent('#sweep-form-error')).trim(), '', 'no form-level error when a field is named');
  const list = await call('GET', '/sweeps');
  assert.equal(list.items.length, 0, 'nothing was queued');
  await screenshot(page, 'sweep-form-error');
});

test('a tiny sweep launched from the form is followed to done and drawn as heatmaps', async () => {
  await go('#/sweeps/new', '#sweep-form');
  await fillTinySweep();
  await page.check('#sweep-bounds');
  await page.fill('#sweep-ratio_lo', '20');
  await page.fill('#sweep-ratio_hi', '5000');
  await screenshot(page, 'sweep-form');
  await page.click('#sweep-submit');
  await page.waitForFunction(() => /^#\/sweeps\/swp_/.test(location.hash));
  sweepId = /#\/sweeps\/(swp_[^?]+)/.exec(page.url())[1];
  const created = await call('GET', `/sweeps/${sweepId}`);
  assert.equal(created.cells_total, 6);
  assert.deepEqual(created.strategies, ['ddp']);
  assert.deepEqual(created.axes.map((a) => [a.name, a.values]), [['h2', [2, 6]], ['battery', [100, 200, 300]]]);
  assert.equal(created.bounds_requested, true);

  const done = await waitSweep(sweepId);
  assert.equal(done.status, 'done', `sweep ended ${done.status}: ${done.error || ''}`);
  await page.waitForSelector('.sweep-view[data-ready]', { timeout: 30000 });
  await page.waitForFunction(() => window.phevHeatmaps().length > 0 && window.phevHeatmaps().every((m) => m.drawn > 0));
  // the pack energy shown (and the bounds' ratio lines drawn with) is the engine's, as GET /presets serves it
  const meta = await page.textContent('#sweep-meta');
  const vehicle = /vehicle (\S+)/.exec(meta)[1];
  const served = (await call('GET', '/presets')).vehicles.find((v) => v.name === vehicle);
  assert.equal(typeof served.pack_kwh, 'number');
  const shown = Number(/pack ([\d.,]+) kWh/.exec(meta)[1].replace(/,/g, ''));
  assert.ok(Math.abs(shown - served.pack_kwh) <= 0.005 + 1e-9, `pack ${shown} kWh shown, ${served.pack_kwh} served`);
  const maps = await page.evaluate(() => window.phevHeatmaps());
  const names = maps.map((m) => m.name);
  for (const k of ['cost_total', 'h2_kg', 'delta_b', 'life_days']) assert.ok(names.includes(k), `a heatmap of ${k} (${names.join(', ')})`);
  for (const m of maps) {
    assert.equal(m.nx, 2, `${m.name}: two H2 prices across`);
    assert.equal(m.ny, 3, `${m.name}: three battery prices up`);
  }
  const cost = maps.find((m) => m.name === 'cost_total');
  assert.equal(cost.drawn, 6, 'every cell of the total cost is drawn');
  const ink = await canvasInk(page, '#heatmap-cost_total');
  assert.ok(ink > 5000, `the cost heatmap has coloured pixels (${ink})`);

  // the API's cells: the heatmap's range is theirs
  const res = await call('GET', `/sweeps/${sweepId}/cells`);
  assert.equal(res.cells.length, 6);
  const totals = res.cells.map((c) => c.cost_total);
  assert.ok(Math.abs(cost.min - Math.min(...totals)) < 1e-9 && Math.abs(cost.max - Math.max(...totals)) < 1e-9, 'colour range = the cells\u2019 range');

  // a click on the top-right cell (h2 6, battery 300) shows its figures
  const centre = (i, j) => page.evaluate(([a, b]) => window.phevHeatmapCentre('cost_total', a, b), [i, j]);
  const top = await centre(1, 2);
  await page.mouse.click(top.x, top.y);
  await page.waitForSelector('#sweep-cell-table');
  const cell = res.cells.find((c) => c.h2 === 6 && c.battery === 300 && c.strategy === 'ddp');
  const row = await page.$$eval('#sweep-cell-table tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
  const totalRow = row.find((r) => r[0].startsWith('total cost'));
  assert.ok(totalRow, 'the cell table has the total cost');
  assert.ok(Math.abs(Number(totalRow[1].replace(/,/g, '')) - cell.cost_total) <= 0.005 + 1e-9, `total ${totalRow[1]} vs ${cell.cost_total}`);
  const sel = (await page.evaluate(() => window.phevHeatmaps())).find((m) => m.name === 'cost_total').selected;
  assert.deepEqual(sel, [1, 2]);

  // ... and its day: the power split and SOC the service recomputes for that cell
  await page.waitForSelector(`#sweep-cell-day[data-index="${cell.index}"]`);
  const day = (await call('GET', `/sweeps/${sweepId}/cells/${cell.index}`)).day;
  assert.equal(day.h2_kg, cell.h2_kg);
  const drawn = Object.fromEntries((await charts(page)).map((c) => [c.name, c]));
  for (const name of ['profile', 'profile-soc']) {
    assert.ok(drawn[name], `the cell's ${name} chart is drawn`);
    assert.equal(drawn[name].points, day.profile.t_s.length + 1, `${name}: one point per interval and the end`);
    assert.ok(drawn[name].series.every((x) => x.nonNull > 0), `${name}: every series has values`);
  }
  assert.match(await page.textContent('#cell-day-note'), new RegExp(`cell ${cell.index} .*nycc`));
  assert.ok(await canvasInk(page, '#chart-cell-day') > 1000, 'the power split has coloured pixels');
  assert.match(page.url(), new RegExp(`cell=${cell.index}`), 'the selected cell is in the URL');
  // the URL brings the same cell and day back
  await page.reload();
  await page.waitForSelector(`#sweep-cell-day[data-index="${cell.index}"]`);
  await page.waitForSelector('#sweep-cell-table');

  // ratio bounds: drawn on the H2 x battery heatmaps when the search found them
  const bounds = await call('GET', `/sweeps/${sweepId}/bounds`);
  if ((bounds.bounds || []).some((b) => b.ratio_first_fc > 0 || b.ratio_no_discharge > 0)) {
    await page.waitForSelector('#sweep-bounds-table tbody tr');
    assert.ok(maps.find((m) => m.name === 'cost_total').lines > 0, 'the bound lines are drawn');
  }
  // every field of the selected-cell panel has a readable label; a day cell has no end of life
  const labels = await page.$$eval('#sweep-cell-table tbody tr td:first-child', (tds) => tds.map((td) => td.textContent));
  for (const l of labels) assert.doesNotMatch(l, /[a-z]_[a-z]/, `a label, not a field name: ${l}`);
  assert.ok(labels.some((l) => l.startsWith('SOC at the end of the drive')), labels.join(' | '));
  assert.ok(!labels.some((l) => /end of life|^life/.test(l)), 'no end of life for a one-day cell');
  assert.doesNotMatch(await page.textContent('#sweep-cell'), /max_days/);

  // the heatmap downloads: its cells as CSV (the API's rows) and the map as PNG
  const [csv] = await Promise.all([page.waitForEvent('download'), page.click('#heatmap-cost_total .dl-csv')]);
  assert.equal(csv.suggestedFilename(), `sweeps-${sweepId}-cells.csv`);
  const header = assertCsvRows(readFileSync(await csv.path(), 'utf8'), res.cells, 'cells');
  assert.deepEqual(header, Object.keys(res.cells[0]), 'the header is the cells\u2019 field names');
  // the selected cell's day downloads its profile: one row per interval, the API's numbers
  const [prof] = await Promise.all([page.waitForEvent('download'), page.click('#chart-cell-day .dl-csv')]);
  const cols = ['t_s', 'u', 'soc', 'p_batt_w', 'p_fc_w'];
  const intervals = day.profile.t_s.map((_, i) => Object.fromEntries(cols.map((k) => [k, day.profile[k][i]])));
  assert.deepEqual(assertCsvRows(readFileSync(await prof.path(), 'utf8'), intervals, 'cell profile'), cols);
  const [png] = await Promise.all([page.waitForEvent('download'), page.click('#heatmap-cost_total .dl-png')]);
  assert.equal(readFileSync(await png.path()).toString('latin1', 1, 4), 'PNG');

  const hover = await centre(0, 1);
  await page.mouse.move(hover.x, hover.y);
  await screenshot(page, 'sweep-heatmap');
});

test('a running sweep shows the time it has left', async () => {
  // long enough to be still running when the list is looked at: day cells take about a
  // millisecond now (4800 of them ended in under 2 s), so 80 lifetime cells on a coarse grid
  // (about a minute on two workers); cancelled at the end
  const s = await call('POST', '/sweeps', { name: 'eta sweep', vehicle: 'lsv-leadacid', cycle: 'nycc', strategies: ['ddp'],
    axes: { h2: { start: 1, stop: 20, step: 1 }, battery: { start: 100, stop: 400, step: 100 } }, dp: { soc_points: 21, u_points: 4 }, horizon: 'lifetime' });
  try {
    await go(`#/sweeps/${s.id}`, '#sweep-progress .progress');
    await page.waitForFunction(() => /about .+ left/.test(document.querySelector('#sweep-eta')?.textContent || ''), null, { timeout: 90000 });
    const left = await page.textContent('#sweep-eta');
    assert.match(left, /^about (\d+ s|\d+ min \d+ s|\d+ h \d+ min) left$/);
    await go('#/sweeps', `#sweeps-table tr[data-id="${s.id}"]`);
    await page.waitForFunction((id) => / left/.test(document.querySelector(`#sweeps-table tr[data-id="${id}"]`)?.textContent || ''), s.id, { timeout: 90000 });
  } finally {
    await call('POST', `/sweeps/${s.id}/cancel`).catch(() => null);
  }
});

test('the sweeps table lists the sweep, done, with its cells', async () => {
  await go('#/sweeps', `#sweeps-table tr[data-id="${sweepId}"][data-status="done"]`);
  const text = await page.textContent(`#sweeps-table tr[data-id="${sweepId}"]`);
  assert.match(text, /tiny lsv sweep/);
  assert.match(text, /6 \/ 6/);
  assert.match(text, /h2 × 2/);
  assert.match(text, /battery × 3/);
  await screenshot(page, 'sweeps');
});

test('a replacement study launched from its form draws the cost curves against the threshold', async () => {
  await go('#/replace', '#rps-form');
  await page.selectOption('#rps-vehicle', 'lsv-leadacid');
  await page.selectOption('#rps-source', 'cycle:nycc');
  await page.selectOption('#rps-strategy', 'cdcs');
  await page.fill('#rps-thresholds', '0.5, 0.7, 0.9');
  await page.click('#rps-submit');
  await page.waitForFunction(() => /id=rps_/.test(location.hash));
  const id = /id=(rps_[^&]+)/.exec(page.url())[1];
  await page.waitForSelector('.replace-view[data-ready]', { timeout: 120000 });
  const study = await call('GET', `/replace-studies/${id}`);
  assert.equal(study.status, 'done', `study ended ${study.status}: ${study.error || ''}`);
  assert.equal(study.rows.length, 3);
  const c = Object.fromEntries((await charts(page)).map((x) => [x.name, x]));
  assert.equal(c['replace-total'].points, 3);
  assert.deepEqual(c['replace-total'].series.map((s) => s.nonNull), [3, 3, 3]);
  assert.ok(await canvasInk(page, '#chart-replace-total') > 300, 'the curves are drawn');
  const cells = await page.$$eval('#replace-table tbody tr', (trs) => trs.map((tr) => tr.lastChild.textContent));
  const want = study.rows.slice().sort((a, b) => a.threshold - b.threshold).map((r) => r.total_with_forfeit);
  cells.forEach((t, i) => assert.ok(Math.abs(Number(t.replace(/,/g, '')) - want[i]) <= 0.5 + 1e-9, `total with forfeit ${t} vs ${want[i]}`));
  assert.equal(await page.locator(`#replace-list a[data-id="${id}"]`).count(), 1);
  await screenshot(page, 'replace-study');
});
