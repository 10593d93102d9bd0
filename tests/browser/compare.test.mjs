// The compare view in Debian's Chromium against a real `phevlife serve` (fresh database): four
// short runs (two ddp differing in their DP grid, sr as the baseline, unmanaged, which does not
// fully drive the commute), the difference chart against the table and the API's days, one
// colour per run and dash-style legend keys, the unmanaged run marked everywhere, the inputs that
// differ as columns, one number format per column, the table and picker kept in place when a run
// is picked, a running run picked and followed live (and no longer polled once its pages are
// left), and the PNG and CSV downloads.
import { test, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { waitRun, screenshot, charts, canvasInk, samePrinted, assertCsvRows } from './harness.mjs';
import { browserSuite } from './suite.mjs';

const R = {};
const ctx = browserSuite({
  setup: async ({ call }) => {
    const base = { vehicle: 'sedan-lfp', cycle: 'commute', max_days: 40 };
    const made = await Promise.all([
      call('POST', '/runs', { ...base, name: 'sr baseline', strategy: 'sr' }),
      call('POST', '/runs', { ...base, name: 'ddp fine', strategy: 'ddp' }),
      call('POST', '/runs', { ...base, name: 'ddp coarse', strategy: 'ddp', dp: { decision_s: 400, soc_points: 21, u_points: 4 } }),
      call('POST', '/runs', { ...base, name: 'unmanaged', strategy: 'unmanaged' }),
    ]);
    [R.sr, R.ddp, R.coarse, R.un] = made.map((r) => r.id);
    for (const id of Object.values(R)) await waitRun(call, id, 120000);
  },
});
const go = (hash, ready) => ctx.go(hash, ready);
const call = (...a) => ctx.call(...a);
let page;
beforeEach(() => { page = ctx.page; });
const all = () => [R.sr, R.ddp, R.coarse, R.un].join(',');

/** The cells of the lifetime table's row of a run, by column key. */
function rowCells(id) {
  return page.$$eval(`#table-lifetime tr[data-run="${id}"] td[data-key]`, (tds) => Object.fromEntries(tds.map((td) => [td.dataset.key, td.textContent])));
}

test('the difference chart ends on the table\u2019s difference, which is the API\u2019s days summed', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  assert.equal(await page.inputValue('#baseline'), R.sr, 'the first run picked is the baseline');
  const days = {};
  for (const id of Object.values(R)) days[id] = (await call('GET', `/runs/${id}/days?fields=cost_total`)).days.map((d) => d.cost_total);
  const sum = (a) => a.reduce((s, v) => s + v, 0);
  const cmp = await call('GET', `/compare?runs=${all()}&baseline=${R.sr}`);
  const data = await page.evaluate(() => { const u = window.phevChartData('cmp-difference'); return { series: u.series, data: u.data }; });
  assert.equal(data.data[0].length, 40, 'one point per day');
  for (const id of [R.ddp, R.coarse, R.un]) {
    const i = data.series.findIndex((s) => s.startsWith(cmp.runs.find((r) => r.id === id).name));
    assert.ok(i >= 0, `a difference series for ${id}`);
    const last = data.data[i + 1][39];
    const want = sum(days[id]) - sum(days[R.sr]);
    assert.ok(Math.abs(last - want) < 1e-9 * Math.max(1, Math.abs(want)), `${id}: last point ${last} vs the days summed ${want}`);
    const s = (x) => cmp.runs.find((r) => r.id === x).summary.cost_total;
    assert.ok(Math.abs(last - (s(id) - s(R.sr))) < 1e-6, `${id}: the summaries' difference`);
    const cells = await rowCells(id);
    assert.ok(samePrinted(cells.difference, last), `${id}: table ${cells.difference} vs chart ${last}`);
  }
  assert.ok(await canvasInk(page, '#chart-cmp-difference') > 300, 'the difference chart is drawn');
});

test('every run has its own colour, and the legend keys show each run\u2019s dash', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  const rows = await page.$$eval('#table-lifetime tbody tr', (trs) => trs.map((tr) => {
    const s = tr.querySelector('.line-swatch');
    return { id: tr.dataset.run, color: s.dataset.color, dash: s.dataset.dash };
  }));
  assert.equal(rows.length, 4);
  assert.equal(new Set(rows.map((r) => r.color)).size, 4, `four colours: ${rows.map((r) => r.color).join(' ')}`);
  const ddps = rows.filter((r) => r.id === R.ddp || r.id === R.coarse);
  assert.notEqual(ddps[0].color, ddps[1].color, 'the two ddp runs differ in colour');
  assert.notEqual(ddps[0].dash, ddps[1].dash, 'and in dash');
  // the legend keys of a chart carry the same dash patterns as the series
  const markers = await page.$$eval('#chart-cmp-cumulative .u-legend .u-series .u-marker', (ms) => ms.map((m) => ({ dash: m.dataset.dash || '', bg: m.style.backgroundImage })));
  const dashed = markers.filter((m) => m.dash);
  assert.ok(dashed.length >= 1, 'a dashed key');
  for (const m of dashed) assert.match(decodeURIComponent(m.bg), new RegExp(`stroke-dasharray='${m.dash}'`), 'the key draws its dash');
  // the picker shows the same keys
  const picked = await page.$eval(`#compare-picker label[data-run="${R.coarse}"] .line-swatch`, (s) => s.dataset.color);
  assert.equal(picked, rows.find((r) => r.id === R.coarse).color);
});

test('the unmanaged run is marked in both tables and every chart legend, never as cheaper', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  const un = await call('GET', `/runs/${R.un}`);
  assert.ok(un.summary.infeasible_days > 0, 'unmanaged does not fully drive the commute');
  const note = await page.textContent(`#table-lifetime tr[data-run="${R.un}"] .caveat-note`);
  assert.match(note, new RegExp(`${un.summary.infeasible_days} d not fully driven`));
  assert.match(note, /unmanaged/);
  assert.ok(await page.$(`#table-same-day tr[data-run="${R.un}"] .caveat-note`), 'marked in the same-day table');
  assert.equal(await page.$$eval(`#table-lifetime tr[data-run="${R.un}"] .ratio-better`, (e) => e.length), 0, 'its ratio is not shown as better');
  assert.equal(await page.$$eval(`#table-lifetime tr[data-run="${R.un}"] .ratio-caveat`, (e) => e.length), 1);
  for (const c of (await charts(page)).filter((x) => x.name.startsWith('cmp-') && x.name !== 'cmp-components')) {
    const s = c.series.find((x) => x.label.startsWith('unmanaged'));
    assert.ok(s && s.label.includes('\u26a0') && s.label.includes('not fully driven'), `${c.name}: ${s && s.label}`);
  }
  const bars = await page.evaluate(() => window.phevChartData('cmp-components'));
  assert.ok(bars.categories.some((c) => c.startsWith('\u26a0 unmanaged')), `the bar is marked: ${bars.categories}`);
  // the bar chart stacks the API's components: its top is each run's total
  const cmp = await call('GET', `/compare?runs=${all()}&baseline=${R.sr}`);
  bars.categories.forEach((_, i) => {
    const total = cmp.runs[i].summary.cost_total;
    assert.ok(Math.abs(bars.data[1][i] - total) < 1e-6, `bar ${i}: ${bars.data[1][i]} vs total ${total}`);
  });
});

test('charts leave headroom: no series on the frame, the top tick labelled', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  for (const name of ['cmp-difference', 'cmp-battery', 'cmp-fuelcell', 'cmp-daily-cost', 'cmp-cumulative']) {
    const c = await page.evaluate((n) => window.phevChartData(n), name);
    const values = c.data.slice(1).flat().filter((v) => v !== null && Number.isFinite(v));
    const lo = Math.min(...values);
    const hi = Math.max(...values);
    assert.ok(c.y.max > hi && c.y.min < lo, `${name}: data ${lo}..${hi} inside the frame ${c.y.min}..${c.y.max}`);
    const top = c.y.ticks[c.y.ticks.length - 1];
    assert.ok(top >= hi, `${name}: the top tick ${top} is above the data (${hi})`);
    assert.ok(c.y.labels[c.y.labels.length - 1] !== '', `${name}: and labelled`);
  }
  // sr, ddp and unmanaged never start the fuel cell on some days: a series at zero stays off the bottom edge
  const fc = await page.evaluate(() => window.phevChartData('cmp-fuelcell'));
  assert.ok(fc.data.slice(1).some((s) => s.every((v) => v === 0)), 'a constant series at zero');
  assert.ok(fc.y.min < 0 && fc.y.ticks[0] === 0 && fc.y.labels[0] === '0', 'zero is the first labelled tick, a little above the frame');
  // the range rule itself, on the cases that used to touch the frame
  const r = await page.evaluate(async () => {
    const { niceRange } = await import('/js/charts.js');
    return [niceRange(5, 5), niceRange(0, 0, { min: 0 }), niceRange(0.08, 1, { min: 0, max: 1 }), niceRange(7, 11000, { min: 0 }), niceRange(-80, 0)];
  });
  assert.ok(r[0].lo < 5 && r[0].hi > 5, `constant 5: ${JSON.stringify(r[0])}`);
  assert.ok(r[1].lo < 0 && r[1].hi > 0 && r[1].first === 0, `constant 0 with a floor: ${JSON.stringify(r[1])}`);
  assert.ok(r[2].hi > 1 && r[2].last === 1 && r[2].lo === 0, `SOC reaching 1: ${JSON.stringify(r[2])}`);
  assert.ok(r[3].last >= 11000 && r[3].hi > 11000 && r[3].first === 0, `costs: ${JSON.stringify(r[3])}`);
  assert.ok(r[4].hi > 0 && r[4].last === 0 && r[4].lo < -80, `a difference below zero: ${JSON.stringify(r[4])}`);
});

test('the runs table marks the unmanaged run beside its total', async () => {
  await go('#/runs', `#runs-table tr[data-id="${R.un}"]`);
  assert.match(await page.textContent(`#runs-table tr[data-id="${R.un}"] td[data-key="total"] .caveat-note`), /not fully driven/);
  assert.equal(await page.locator(`#runs-table tr[data-id="${R.sr}"] .caveat-note`).count(), 0);
});

test('columns for the inputs that differ, greyed where the strategy does not read them', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  const heads = await page.$$eval('#table-lifetime thead tr:last-child th', (ths) => ths.map((t) => t.dataset.key));
  assert.ok(heads.includes('param:/dp/soc_points') && heads.includes('param:/dp/u_points'), `DP columns: ${heads.join(' ')}`);
  assert.ok(!heads.includes('param:/inputs/vehicle'), 'the same vehicle is not a column');
  assert.ok(!heads.some((k) => k.startsWith('param:/vehicle/')), 'no vehicle field differs');
  assert.match(await page.textContent('#table-lifetime thead tr.group-row'), /inputs that differ/);
  const cell = async (id) => page.$eval(`#table-lifetime tr[data-run="${id}"] td[data-key="param:/dp/soc_points"]`, (td) => ({ text: td.textContent, muted: !!td.querySelector('.muted') }));
  assert.deepEqual(await cell(R.coarse), { text: '21', muted: false });
  assert.deepEqual(await cell(R.ddp), { text: '101', muted: false });
  assert.deepEqual(await cell(R.sr), { text: '101', muted: true }, 'sr does not read the DP grid');
});

test('numbers in a column share one format', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  for (const table of ['#table-lifetime', '#table-same-day']) {
    const cols = await page.$$eval(`${table} tbody tr`, (trs) => {
      const out = {};
      for (const tr of trs) for (const td of tr.querySelectorAll('td.num')) (out[td.dataset.key] = out[td.dataset.key] || []).push(td.textContent.trim());
      return out;
    });
    for (const [k, texts] of Object.entries(cols)) {
      const shapes = new Set(texts.filter((t) => /\d/.test(t)).map((t) => (t.split('.')[1] || '').length));
      assert.ok(shapes.size <= 1, `${table} ${k}: ${texts.join(' | ')}`);
    }
  }
});

test('picking a run keeps the picker and the table rows in place', async () => {
  await go(`#/compare?runs=${R.sr},${R.ddp}`, '.compare-view[data-ready]');
  await page.evaluate(() => {
    document.querySelector('#compare-picker label.row').phevMark = 1;
    for (const tr of document.querySelectorAll('#table-lifetime tbody tr')) tr.phevMark = 1;
    window.phevEmptied = 0;
    const tbody = document.querySelector('#table-lifetime tbody');
    new MutationObserver(() => { if (!tbody.children.length || !tbody.isConnected) window.phevEmptied++; }).observe(tbody, { childList: true });
  });
  // a run whose inputs add no column: the rows already there stay as they are
  await page.check(`#compare-picker input[data-run="${R.un}"]`);
  await page.waitForSelector(`#table-lifetime tr[data-run="${R.un}"]`);
  await page.waitForFunction((ids) => document.querySelector('.compare-view').dataset.picked === ids, `${R.sr},${R.ddp},${R.un}`);
  const kept = await page.evaluate(() => ({
    picker: [...document.querySelectorAll('#compare-picker label.row')].some((r) => r.phevMark === 1),
    rows: [...document.querySelectorAll('#table-lifetime tbody tr')].filter((tr) => tr.phevMark === 1).map((tr) => tr.dataset.run),
    emptied: window.phevEmptied,
  }));
  assert.ok(kept.picker, 'the picker rows are the same elements');
  assert.equal(kept.emptied, 0, 'the table was never emptied');
  assert.deepEqual(kept.rows, [R.sr, R.ddp], 'the rows already there are the same elements');
  assert.match(decodeURIComponent(page.url()), new RegExp(`runs=${R.sr},${R.ddp},${R.un}`));
});

test('a running run can be picked and is followed live', async () => {
  const live = await call('POST', '/runs', { name: 'ddp live', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'ddp', max_days: 3000 });
  try {
    await page.waitForTimeout(300);
    await go(`#/compare?runs=${R.sr},${live.id}`, `#table-lifetime tr[data-run="${live.id}"]`);
    await page.waitForSelector(`#table-lifetime tr[data-run="${live.id}"] .badge.running`);
    const points = async () => page.evaluate(() => (window.phevChartData('cmp-battery') || { data: [[]] }).data[0].length);
    const seen = [];
    for (let i = 0; i < 80 && new Set(seen).size < 3; i++) {
      seen.push(await points());
      await page.waitForTimeout(250);
    }
    assert.ok(new Set(seen).size >= 3, `the charts grew while the run computed: ${[...new Set(seen)].join(', ')}`);
    const days = Number((await rowCells(live.id)).days.replace(/,/g, ''));
    assert.ok(days > 0, 'the table shows the days so far');
    assert.match((await rowCells(live.id)).relative_total, /n\/a/, 'no ratio until the API can compare it');
    await screenshot(page, 'compare-live');

    // the runs table polls while a run computes: the rows that did not change stay the same
    // elements (a ticked box stays ticked), the live row is redrawn with its progress
    await go('#/runs', `#runs-table tr[data-id="${live.id}"] .progress`);
    await page.check(`#runs-table tr[data-id="${R.sr}"] input[type=checkbox]`);
    await page.evaluate(([id, lid]) => {
      document.querySelector(`#runs-table tr[data-id="${id}"]`).phevMark = 1;
      document.querySelector(`#runs-table tr[data-id="${lid}"] td[data-key="actions"] button`).phevMark = 1;
    }, [R.sr, live.id]);
    const progress = () => page.getAttribute(`#runs-table tr[data-id="${live.id}"] .progress`, 'aria-valuenow');
    const p0 = await progress();
    await page.waitForFunction(([id, p]) => document.querySelector(`#runs-table tr[data-id="${id}"] .progress`)?.getAttribute('aria-valuenow') !== p, [live.id, p0]);
    assert.equal(await page.evaluate((id) => document.querySelector(`#runs-table tr[data-id="${id}"]`).phevMark, R.sr), 1, 'the unchanged row is kept');
    assert.ok(await page.isChecked(`#runs-table tr[data-id="${R.sr}"] input[type=checkbox]`));
    assert.equal(await page.evaluate((lid) => document.querySelector(`#runs-table tr[data-id="${lid}"] td[data-key="actions"] button`).phevMark, live.id), 1,
      'in the live row, the cell of its buttons is kept while its progress changes');
    assert.match(await page.textContent('#compare-selected'), /\(1\)/);

    // a view that is left stops its polls and requests: on the run's page (polled every second
    // while it computes), then on the vehicles page, nothing asks for runs any more
    const asked = [];
    const onRequest = (rq) => { if (new URL(rq.url()).pathname.startsWith('/api/v1/runs')) asked.push(rq.url()); };
    page.on('request', onRequest);
    try {
      await go(`#/runs/${live.id}`, '.detail-view[data-ready]');
      const polls = () => asked.filter((u) => new URL(u).pathname === `/api/v1/runs/${live.id}`).length;
      const first = polls();
      for (let i = 0; i < 50 && polls() === first; i++) await page.waitForTimeout(100);
      assert.ok(polls() > first, 'the run page polls the running run');
      await go('#/vehicles', '#vehicle-form');
      const before = asked.length;
      await page.waitForTimeout(3500);
      assert.deepEqual(asked.slice(before), [], 'no request for runs after the run pages were left');
    } finally {
      page.off('request', onRequest);
    }
  } finally {
    await call('POST', `/runs/${live.id}/cancel`).catch(() => null);
  }
});

test('downloads: a chart as PNG, a run\u2019s days as CSV equal to the API\u2019s rows', async () => {
  await go(`#/compare?runs=${all()}`, '.compare-view[data-ready]');
  const [png] = await Promise.all([page.waitForEvent('download'), page.click('#chart-cmp-difference .dl-png')]);
  assert.equal(png.suggestedFilename(), 'cmp-difference.png');
  const bytes = readFileSync(await png.path());
  assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'a PNG file');
  const width = bytes.readUInt32BE(16);
  const chartWidth = await page.evaluate(() => document.querySelector('#chart-cmp-difference canvas').width);
  assert.equal(width, chartWidth, 'the chart at its own resolution');
  assert.ok(bytes.readUInt32BE(20) > (await page.evaluate(() => document.querySelector('#chart-cmp-difference canvas').height)), 'with title and legend');

  await page.click('#chart-cmp-cumulative .dl-csv-menu');
  const item = page.locator(`#chart-cmp-cumulative .dl-csv[data-url^="/runs/${R.coarse}/days"]`);
  const url = await item.getAttribute('data-url');
  const [csv] = await Promise.all([page.waitForEvent('download'), item.click()]);
  assert.equal(csv.suggestedFilename(), `runs-${R.coarse}-days.csv`);
  const lines = readFileSync(await csv.path(), 'utf8').trim().split(/\r?\n/).map((l) => l.split(','));
  const api = await call('GET', url);
  const fields = new URL(url, 'http://x').searchParams.get('fields').split(',');
  assert.deepEqual(lines[0], fields, 'the header is the API\u2019s field names');
  assert.equal(lines.length - 1, api.days.length, 'one row per day');
  api.days.forEach((d, i) => fields.forEach((f, j) => assert.equal(Number(lines[i + 1][j]), d[f], `day ${d.day} ${f}`)));
  // the lifetime table and the cost bars download the API's comparison (GET /compare?format=csv)
  const cmp = await call('GET', `/compare?runs=${all()}&baseline=${R.sr}`);
  const want = cmp.runs.map((r) => ({ ...r, baseline: cmp.baseline }));
  for (const sel of ['#lifetime-panel .dl-csv', '#chart-cmp-components .dl-csv']) {
    await page.waitForSelector(sel);
    const [file] = await Promise.all([page.waitForEvent('download'), page.click(sel)]);
    const header = assertCsvRows(readFileSync(await file.path(), 'utf8'), want, sel);
    for (const col of ['baseline', 'id', 'name', 'summary.cost_total', 'relative_total.total', 'relative_same_day.total'])
      assert.ok(header.includes(col), `${sel}: a ${col} column`);
  }
  const source = await page.getAttribute('#lifetime-panel .downloads', 'data-source');
  assert.match(source, new RegExp(`^/compare\\?runs=${all()}&baseline=${R.sr}$`), 'the table knows its API URL');
  await screenshot(page, 'compare-four-runs');
});
