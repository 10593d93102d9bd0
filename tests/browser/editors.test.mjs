// The rest of the API in the dashboard, in Debian's Chromium against a real `phevlife serve`
// (fresh database): the vehicle editor (a preset edited, saved, read back from the API, its JSON
// download a complete vehicle that round-trips; the API's 422 at the field), the prices editor,
// a cycle upload (preview, then the API's figures and trace; a bad row's 422 at the CSV field),
// bank generation followed to done, the runs table's sorting, filters and parameter columns, a
// run's days as CSV, and the loading state of every list.
import { test, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { waitRun, screenshot, charts, canvasInk, samePrinted } from './harness.mjs';
import { browserSuite } from './suite.mjs';

const ctx = browserSuite();
let page;
let call;
beforeEach(() => { ({ page, call } = ctx); });
const go = (hash, ready) => ctx.go(hash, ready);
const tmp = mkdtempSync(path.join(tmpdir(), 'phevlife-editors-'));

async function download(click) {
  const [dl] = await Promise.all([page.waitForEvent('download'), click()]);
  return { name: dl.suggestedFilename(), bytes: readFileSync(await dl.path()) };
}

test('the vehicle editor saves an edited preset that the API returns with the edited fields', async () => {
  await go('#/vehicles', '#vehicle-form');
  const preset = (await call('GET', '/presets')).vehicles.find((v) => v.name === 'sedan-lfp').vehicle;
  const schema = (await call('GET', '/presets')).vehicle_schema;
  // every schema field has an input, labelled with its unit
  for (const e of schema) {
    const f = page.locator(`#vehicle-form .field[data-pointer="${e.path}"]`);
    assert.equal(await f.count(), 1, `a field for ${e.path}`);
    if (e.unit) assert.match(await f.locator('.label').textContent(), new RegExp(`\\(${e.unit.replace(/[/]/g, '\\/')}\\)`), `${e.path} shows its unit`);
  }
  assert.equal(await page.inputValue('#veh-drivetrain-drag_coefficient'), String(preset.drivetrain.drag_coefficient), 'shortest exact form');
  await page.fill('#veh-name', 'sedan 4p heavy');
  await page.fill('#veh-battery-n_parallel', '4');
  await page.fill('#veh-drivetrain-mass_kg', '1850.5');
  await page.fill('#veh-fuelcell-efficiency-y', preset.fuelcell.efficiency.y.map((v) => v * 0.9).join(', '));
  assert.match(await page.textContent('#veh-changed'), /^3 fields changed/);
  await page.click('#veh-save');
  await page.waitForFunction(() => /saved as veh_[A-Za-z0-9_-]+/.test(document.querySelector('#veh-status')?.textContent || '')
    || /veh_[A-Za-z0-9_-]+/.test(location.hash));
  const list = await call('GET', '/vehicles');
  assert.equal(list.items.length, 1);
  const saved = await call('GET', `/vehicles/${list.items[0].id}`);
  assert.equal(saved.name, 'sedan 4p heavy');
  assert.equal(saved.vehicle.battery.n_parallel, 4);
  assert.equal(saved.vehicle.drivetrain.mass_kg, 1850.5);
  saved.vehicle.fuelcell.efficiency.y.forEach((v, i) => assert.equal(v, Number(String(preset.fuelcell.efficiency.y[i] * 0.9)), `efficiency y[${i}]`));
  assert.deepEqual(saved.vehicle.charger, preset.charger, 'the fields not edited are the preset\u2019s');
  assert.deepEqual(saved.vehicle.drivetrain.motor_efficiency, preset.drivetrain.motor_efficiency);

  // the editor now starts from the saved vehicle; its JSON download is a complete vehicle file
  await page.waitForSelector(`#vehicles-list [data-vehicle="${saved.id}"].selected`);
  await page.waitForFunction((id) => document.querySelector('#vehicle-form .pagehead')?.textContent.includes(id), saved.id);
  const file = await download(() => page.click('#veh-download'));
  assert.equal(file.name, 'sedan-4p-heavy.json');
  const body = JSON.parse(file.bytes.toString('utf8'));
  assert.deepEqual(body, saved.vehicle, 'the file is the vehicle the API holds');
  const again = await call('POST', '/vehicles', body);
  assert.deepEqual((await call('GET', `/vehicles/${again.id}`)).vehicle, saved.vehicle, 'and reads back to the same vehicle');
  await screenshot(page, 'vehicle-editor', { fullPage: false });
});

test('the vehicle editor shows the API\u2019s 422 at the field its pointer names', async () => {
  ctx.allowStatus(422);
  const before = (await call('GET', '/vehicles')).items.length;
  await go('#/vehicles?from=lsv-leadacid', '#vehicle-form');
  await page.fill('#veh-battery-n_series', '0');
  await page.click('#veh-save');
  const err = page.locator('[data-error-for="/battery/n_series"]');
  await err.waitFor({ state: 'visible' });
  assert.match(await err.textContent(), /1 to 2000/);
  assert.equal(await page.getAttribute('#veh-battery-n_series', 'aria-invalid'), 'true');
  assert.equal((await page.textContent('#veh-form-error')).trim(), '');
  // inside a curve: the error lands at the curve's field, naming the point
  await page.fill('#veh-battery-n_series', '9');
  await page.fill('#veh-battery-ocv_v-y', '1.9, 2.0, x');
  await page.click('#veh-save');
  const curve = page.locator('[data-error-for="/battery/ocv_v"]');
  await curve.waitFor({ state: 'visible' });
  assert.match(await curve.textContent(), /\/battery\/ocv_v/);
  assert.ok(await err.isHidden(), 'the earlier error is cleared');
  assert.equal((await call('GET', '/vehicles')).items.length, before, 'nothing was saved');
  await screenshot(page, 'vehicle-editor-error', { fullPage: false });
});

test('the editor shows a field’s limits when the schema gives them', async () => {
  // GET /presets serves no numeric limits yet (only max_points for curves): a schema that has
  // them, served to the page, shows them at the field and on the input
  await page.route('**/api/v1/presets', async (route) => {
    const res = await route.fetch();
    const body = await res.json();
    const e = body.vehicle_schema.find((x) => x.path === '/battery/n_series');
    Object.assign(e, { min: 1, max: 2000 });
    await route.fulfill({ response: res, json: body });
  });
  try {
    await go('#/vehicles', '#vehicle-form');
    assert.match(await page.textContent('.field[data-pointer="/battery/n_series"] .hint'), /1 to 2000, whole number/);
    assert.deepEqual([await page.getAttribute('#veh-battery-n_series', 'min'), await page.getAttribute('#veh-battery-n_series', 'max')], ['1', '2000']);
    assert.match(await page.textContent('.field[data-pointer="/battery/ocv_v"] .hint'), /1 to 24 points per axis/, 'curves: the schema’s max_points');
  } finally {
    await page.unroute('**/api/v1/presets');
  }
});

test('the prices editor saves a set, and shows a price out of range at its field', async () => {
  ctx.allowStatus(422);
  await go('#/vehicles?prices=paper1', '#prices-form');
  assert.equal(await page.inputValue('#prc-grid_per_kwh'), '0.1');
  await page.fill('#prc-h2_per_kg', '-2');
  await page.click('#prc-save');
  await page.locator('[data-error-for="/h2_per_kg"]').waitFor({ state: 'visible' });
  await page.fill('#prc-h2_per_kg', '9.5');
  await page.fill('#prc-currency', 'EUR');
  await page.fill('#prc-name', 'eu hydrogen');
  assert.match(await page.textContent('#prices-form .field[data-pointer="/h2_per_kg"] .label'), /EUR\/kg/);
  await page.click('#prc-save');
  await page.waitForFunction(() => /saved as prc_[A-Za-z0-9_-]+/.test(document.querySelector('#prc-status')?.textContent || '') || /prices=prc_/.test(location.hash));
  const list = await call('GET', '/prices');
  assert.equal(list.items.length, 1);
  const p = await call('GET', `/prices/${list.items[0].id}`);
  assert.equal(p.name, 'eu hydrogen');
  assert.deepEqual(p.prices, { h2_per_kg: 9.5, battery_per_kwh: 500, grid_per_kwh: 0.1, fc_per_kw: 55, currency: 'EUR' });
});

test('a cycle upload previews its trace, then shows the API\u2019s figures and trace', async () => {
  ctx.allowStatus(422);
  const rows = ['time_s,speed_kmh'];
  for (let t = 0; t <= 600; t++) rows.push(`${t},${(t < 500 ? 60 * Math.sin((Math.PI * t) / 500) ** 2 : 0).toFixed(2)}`);
  const file = path.join(tmp, 'hill.csv');
  writeFileSync(file, `${rows.join('\n')}\n`);
  await go('#/library?new=cycle', '#upload-form');
  await page.setInputFiles('#upload-file', file);
  await page.waitForSelector('#chart-upload-preview canvas');
  assert.equal(await page.inputValue('#upload-name'), 'hill', 'named after the file');
  assert.equal((await charts(page)).find((c) => c.name === 'upload-preview').points, 601, 'the preview has every row');
  assert.match(await page.textContent('#upload-preview-note'), /601 rows/);
  await screenshot(page, 'cycle-upload-preview');

  // a bad row: the API's message at the CSV field, nothing stored
  const good = await page.inputValue('#upload-csv');
  // the text set as one edit (page.fill of 600 lines takes tens of seconds on a loaded machine)
  const paste = (v) => page.$eval('#upload-csv', (el, x) => { el.value = x; el.dispatchEvent(new Event('input', { bubbles: true })); }, v);
  await paste(good.replace('\n3,', '\n4,'));
  await page.click('#upload-submit');
  await page.locator('[data-error-for="/csv"]').waitFor({ state: 'visible' });
  assert.match(await page.textContent('[data-error-for="/csv"]'), /line 5/);
  assert.equal((await call('GET', '/cycles')).items.filter((c) => !c.builtin).length, 0);

  await paste(good);
  await page.click('#upload-submit');
  await page.waitForFunction(() => /cycle=cyc_/.test(location.hash));
  await page.waitForSelector('#chart-cycle-speed canvas');
  const id = /cycle=(cyc_[A-Za-z0-9_-]+)/.exec(page.url())[1];
  const c = await call('GET', `/cycles/${id}`);
  assert.equal(c.name, 'hill');
  const cards = await page.$$eval('#cycle-cards .card', (els) => Object.fromEntries(els.map((e) => [e.dataset.key, e.querySelector('.v').firstChild.textContent])));
  for (const k of ['distance_km', 'driving_s', 'parked_s', 'mean_speed_kmh', 'max_speed_kmh', 'samples']) {
    assert.ok(samePrinted(cards[k], c[k]), `${k}: ${cards[k]} vs the API's ${c[k]}`);
  }
  assert.equal((await charts(page)).find((x) => x.name === 'cycle-speed').points, c.samples);
  assert.ok(await canvasInk(page, '#chart-cycle-speed') > 300);
  assert.equal(await page.locator(`#library-list a[data-cycle="${id}"].selected`).count(), 1, 'listed and selected');
  await screenshot(page, 'cycle-upload');
});

test('a bank generated from the form is followed to done and shown with its statistics', async () => {
  await go('#/library?new=bank', '#bank-form');
  await page.selectOption('#bank-seed_cycle', 'udds');
  await page.fill('#bank-name', 'udds x 12');
  await page.fill('#bank-count', '12');
  await page.fill('#bank-target_km', '24');
  await page.fill('#bank-seed', '7');
  await page.click('#bank-submit');
  await page.waitForSelector('#bank-progress .progress');
  await page.waitForFunction(() => /bank=bank_/.test(location.hash), null, { timeout: 60000 });
  await page.waitForSelector('#chart-bank-spread canvas');
  const id = /bank=(bank_[A-Za-z0-9_-]+)/.exec(page.url())[1];
  const b = await call('GET', `/banks/${id}?cycles=1`);
  assert.equal(b.status, 'done');
  assert.deepEqual([b.params.count, b.params.target_km, b.params.seed, b.seed_cycle], [12, 24, 7, 'udds']);
  assert.equal((await charts(page)).find((c) => c.name === 'bank-spread').points, 12);
  const mean = await page.$$eval('#bank-stats tbody tr:nth-child(2) td', (tds) => tds.slice(1).map((td) => td.textContent));
  assert.ok(samePrinted(mean[0], b.stats.mean.mean_speed_kmh), `bank mean speed ${mean[0]} vs ${b.stats.mean.mean_speed_kmh}`);
  // the cycle's CSV is the server's own (GET /banks/{id}/cycles/{i}?format=csv)
  await page.waitForSelector('#chart-bank-cycle-speed .dl-csv');
  const csv = await download(() => page.click('#chart-bank-cycle-speed .dl-csv'));
  const server = await fetch(`${ctx.srv.url}/api/v1/banks/${id}/cycles/0?format=csv`, { headers: { Authorization: `Bearer ${ctx.srv.token}` } });
  assert.equal(csv.bytes.toString('utf8'), await server.text());
});

test('the runs table sorts, filters by vehicle, cycle, strategy and status, and shows parameter columns', async () => {
  const body = { vehicle: 'sedan-lfp', cycle: 'commute', max_days: 5 };
  const runs = await Promise.all([
    call('POST', '/runs', { ...body, name: 'sr half', strategy: 'sr', strategy_params: { u_sr: 0.5 } }),
    call('POST', '/runs', { ...body, name: 'sr default', strategy: 'sr' }),
    call('POST', '/runs', { ...body, name: 'cdcs hwfet', strategy: 'cdcs', cycle: 'hwfet' }),
    call('POST', '/runs', { ...body, name: 'lsv sr', strategy: 'sr', vehicle: 'lsv-leadacid', cycle: 'udds-lsv' }),
  ]);
  for (const r of runs) await waitRun(call, r.id);
  await go('#/runs', `#runs-table tr[data-id="${runs[3].id}"][data-status="done"]`);
  const names = () => page.$$eval('#runs-table tbody tr', (trs) => trs.map((tr) => tr.querySelector('td[data-key="name"] a').textContent));
  // sort by total cost, descending, then ascending: the API's totals in that order
  const totals = {};
  for (const r of runs) { const x = await call('GET', `/runs/${r.id}`); totals[x.name] = x.summary.cost_total; }
  const shown = () => page.$$eval('#runs-table tbody tr', (trs) => trs.map((tr) => [tr.querySelector('td[data-key="name"] a').textContent,
    tr.querySelector('td[data-key="total"]').firstChild.textContent]));
  for (const dir of [-1, 1]) {
    await page.click('#runs-table th[data-key="total"]');
    const rows = (await shown()).filter(([n]) => n in totals);
    assert.equal(rows.length, 4);
    for (const [n, t] of rows) assert.ok(samePrinted(t, totals[n]), `${n}: ${t} vs ${totals[n]}`);
    for (let i = 1; i < rows.length; i++) assert.ok(dir * (totals[rows[i][0]] - totals[rows[i - 1][0]]) >= 0, `sorted ${dir > 0 ? 'up' : 'down'}: ${rows.map((x) => x[0])}`);
  }
  assert.match(page.url(), /sort=total/);
  // filters
  await page.selectOption('#runs-vehicle', 'lsv-leadacid');
  assert.deepEqual(await names(), ['lsv sr']);
  await page.selectOption('#runs-vehicle', '');
  await page.selectOption('#runs-source', 'cycle hwfet');
  assert.deepEqual(await names(), ['cdcs hwfet']);
  await page.selectOption('#runs-source', '');
  await page.selectOption('#runs-strategy', 'sr');
  await page.selectOption('#runs-status', 'done');
  assert.deepEqual((await names()).sort(), ['lsv sr', 'sr default', 'sr half']);
  // parameter columns: what differs between the listed runs, as MLflow shows them
  await page.check('#runs-params');
  await page.waitForSelector('#runs-table th[data-key="param:/strategy_params/u_sr"]');
  const usr = await page.$$eval('#runs-table tbody tr', (trs) => Object.fromEntries(trs.map((tr) => [tr.querySelector('td[data-key="name"] a').textContent,
    tr.querySelector('td[data-key="param:/strategy_params/u_sr"]').textContent])));
  assert.deepEqual(usr, { 'sr half': '0.5', 'sr default': '0.3', 'lsv sr': '0.3' });
  assert.ok(await page.$('#runs-table th[data-key="param:/vehicle/battery/n_series"]'), 'the two vehicles\u2019 fields differ');
  await screenshot(page, 'runs-params');
});

test('a run\u2019s days download as CSV equal to the API\u2019s rows; charts download as PNG', async () => {
  const r = await call('POST', '/runs', { name: 'cdcs 30', vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'cdcs', max_days: 30 });
  await waitRun(call, r.id);
  await go(`#/runs/${r.id}`, '.detail-view[data-ready]');
  const csv = await download(() => page.click('#chart-soc .dl-csv'));
  const url = await page.getAttribute('#chart-soc .dl-csv', 'data-url');
  const api = await call('GET', url);
  const lines = csv.bytes.toString('utf8').trim().split(/\r?\n/).map((l) => l.split(','));
  const fields = lines[0];
  assert.equal(fields[0], 'day');
  assert.ok(fields.includes('cost_total') && fields.includes('infeasible_s'));
  assert.equal(lines.length - 1, 30);
  api.days.forEach((d, i) => fields.forEach((f, j) => assert.equal(Number(lines[i + 1][j]), d[f], `day ${d.day} ${f}`)));
  for (const name of ['degradation', 'daily-cost', 'profile']) {
    const png = await download(() => page.click(`#chart-${name} .dl-png`));
    assert.equal(png.name, `${name}.png`);
    assert.equal(png.bytes.toString('latin1', 1, 4), 'PNG');
  }
});

test('every list shows a loading state until its first answer', async () => {
  let release;
  const held = new Promise((r) => { release = r; });
  const lists = ['**/api/v1/runs?*', '**/api/v1/cycles?*', '**/api/v1/sweeps?*', '**/api/v1/replace-studies?*', '**/api/v1/vehicles?*'];
  for (const l of lists) await page.route(l, async (route) => { await held; await route.continue(); });
  try {
    for (const [hash, sel] of [['#/runs', '.runs-view .loading'], ['#/library', '#library-list .loading'], ['#/sweeps', '.sweeps-view .loading'],
      ['#/replace', '#replace-list .loading'], ['#/compare', '#compare-picker .loading'], ['#/vehicles', '#vehicles-list .loading']]) {
      await page.goto(`${ctx.srv.url}/${hash}`);
      await page.waitForSelector(sel);
      assert.match(await page.textContent(sel), /loading/);
    }
  } finally {
    release();
    for (const l of lists) await page.unroute(l);
  }
  await go('#/library', '#library-list a[data-cycle]');
  assert.equal(await page.locator('#library-list .loading').count(), 0, 'gone once the list is there');
});
