// Compare: pick runs (the team's and other teams' shared ones, finished or still computing), the
// lifetime table with ratios against a chosen baseline (GET /compare: thesis tables 6 and 7), the
// inputs that differ between the runs (their frozen snapshots, MLflow-style), and the curves
// overlaid: degradation, daily and cumulative cost, each run's cumulative cost minus the
// baseline's, and the lifetime cost by component. Running runs are polled and their new days
// appended; every run has its own colour, and a run that did not fully drive its days (or the
// unmanaged reference) is marked in every table row and legend.
import { api, apiList, fetchDays } from '../api.js';
import { h, clear, fmt, ratio, badge, progressBar, routeParams, setRouteParams, whileShown } from '../ui.js';
import { chart, emptyChart, stackedBars, runStyles, lineSwatch, movingAverage, cumulative, COMPONENT } from '../charts.js';
import { downloadBar, serverCsv } from '../download.js';
import { runPicker } from '../picker.js';
import { dataTable } from '../table.js';
import { isMine, isActive, runTeam, runCaveat } from '../model.js';
import { runWithSnapshot, flatParams, differingPaths, paramInfo, paramText, paramUsed } from '../params.js';

const FIELDS = ['delta_b', 'delta_fc', 'cost_total', 'cost_replacement'];
const KEYS = ['h2', 'battery', 'grid', 'fc', 'total'];
const KEY_LABEL = { h2: 'H2', battery: 'battery', grid: 'grid', fc: 'fuel cell', total: 'total' };
const STACK = ['h2', 'grid', 'battery', 'fc', 'replacement']; // bottom to top, as the run detail
const POLL_MS = 1500;
const LIST_POLL_MS = 15000;

const daysUrl = (id) => `/runs/${encodeURIComponent(id)}/days?fields=${['day', ...FIELDS].join(',')}`;

export function compareView() {
  const t0 = performance.now();
  const phases = {};
  const phase = (k) => { if (!(k in phases)) phases[k] = Math.round(performance.now() - t0); };
  window.phevTimings = window.phevTimings || {};
  const params = routeParams();
  const state = {
    runs: [],
    picked: (params.get('runs') || '').split(',').filter(Boolean),
    baseline: params.get('baseline') || '',
    ma: Number(params.get('ma')) || 30,
    info: new Map(), // run id -> the latest run object
    days: new Map(), // run id -> columns
    flats: new Map(), // run id -> flat parameters
    ratios: null, // GET /compare of the finished runs, {key, res}
    ratioError: '',
    schema: [],
    currency: '',
  };
  const shown = whileShown();
  let charts = [];
  let chartKey = '';

  const picker = runPicker({ id: 'compare-picker', styleOf: (rid) => (state.picked.includes(rid) ? styleOf(rid) : null), onToggle: (rid, on) => toggle(rid, on) });
  const search = h('input', { type: 'search', placeholder: 'filter runs', style: { width: '100%' }, oninput: () => picker.filter(search.value) });
  const baseSel = h('select', { id: 'baseline', onchange: () => { state.baseline = baseSel.value; sync(); reload(); } });
  const maSel = h('select', { onchange: () => { state.ma = Number(maSel.value); sync(); drawCharts(true); } },
    [7, 30, 90, 180].map((n) => h('option', { value: n }, `${n}-day average`)));
  maSel.value = String(state.ma);
  const note = h('span', { class: 'note', id: 'compare-status' });
  const life = dataTable({ id: 'table-lifetime', columns: [], key: (r) => r.id,
    row: (r) => ({ class: `${r.id === baseId() ? 'baseline' : ''}${r.caveat ? ' caveat' : ''}`, dataset: { run: r.id, status: r.run.status } }) });
  const same = dataTable({ id: 'table-same-day', columns: [], key: (r) => r.id, row: (r) => ({ dataset: { run: r.id } }) });
  const lifeDownloads = h('span');
  const offTrace = h('p', { class: 'warn-text', id: 'trace-not-followed', hidden: true });
  const sameBox = h('div', { class: 'panel', style: { marginTop: '10px' }, hidden: true },
    h('div', { class: 'panel-head' }, h('h2', { id: 'same-day-title' }, 'Each run at its end-of-life day relative to the baseline on that same day'),
      h('span', { class: 'note' }, 'thesis table 7; below 1: cheaper than the baseline by then; n/a: the baseline ended earlier, or a run is still computing')),
    h('div', { class: 'table-wrap' }, same.el));
  const empty = h('div', { class: 'empty-state' }, 'Pick runs on the left (yours, or other teams\u2019 shared runs; finished or still computing) to compare them.');
  const tableBox = h('div', { id: 'compare-table' }, empty,
    h('div', { class: 'panel', id: 'lifetime-panel', hidden: true },
      h('div', { class: 'panel-head' }, h('h2', null, 'Lifetime cost at each run\u2019s own end of life'),
        h('span', { class: 'note', id: 'lifetime-note' }), h('span', { class: 'spacer' }), note, lifeDownloads),
      h('div', { class: 'table-wrap' }, life.el), offTrace),
    sameBox);
  const panels = {
    diff: panel('Cumulative cost minus the baseline\u2019s', 'cmp-difference', 'per day, while both run; below 0: cheaper than the baseline so far'),
    bars: panel('Lifetime cost by component', 'cmp-components', 'at each run\u2019s own end of life (thesis table 6)'),
    batt: panel('Battery degradation', 'cmp-battery'),
    fc: panel('Fuel-cell degradation', 'cmp-fuelcell'),
    cost: panel('Daily cost, moving average', 'cmp-daily-cost', null, maSel),
    cum: panel('Cumulative cost', 'cmp-cumulative'),
  };
  const right = h('div', null,
    h('div', { class: 'pagehead' }, h('h1', null, 'Compare runs'), h('span', { class: 'spacer' }),
      h('label', null, 'baseline ', baseSel)),
    tableBox,
    h('div', { class: 'charts', style: { marginTop: '10px' } }, Object.values(panels).map((p) => p.el)));
  const el = h('section', { class: 'compare-view layout-2' },
    h('div', null, h('div', { style: { marginBottom: '6px' } }, search), picker.el), right);

  function panel(name, key, sub, ...controls) {
    const body = h('div', { class: 'chart', id: `chart-${key}` });
    return { body, el: h('div', { class: 'panel' }, h('div', { class: 'panel-head' }, h('h2', null, name),
      sub ? h('span', { class: 'note' }, sub) : null, h('span', { class: 'spacer' }), controls), body) };
  }

  function sync() {
    const p = new URLSearchParams();
    if (state.picked.length) p.set('runs', state.picked.join(','));
    if (state.baseline && state.baseline !== state.picked[0]) p.set('baseline', state.baseline);
    if (state.ma !== 30) p.set('ma', state.ma);
    setRouteParams('/compare', p);
  }

  const runById = (rid) => state.info.get(rid) || state.runs.find((r) => r.id === rid);
  const baseId = () => (state.picked.includes(state.baseline) ? state.baseline : state.picked[0] || '');
  const label = (r) => `${r.name}${isMine(r) ? '' : ` (${runTeam(r)})`}`;
  const styles = () => runStyles(state.picked.map((rid) => ({ strategy: (runById(rid) || {}).strategy })));
  const styleOf = (rid) => styles()[state.picked.indexOf(rid)];

  function toggle(rid, on) {
    if (on) { if (!state.picked.includes(rid)) state.picked.push(rid); } else state.picked = state.picked.filter((x) => x !== rid);
    if (!state.picked.includes(state.baseline)) state.baseline = state.picked[0] || '';
    sync();
    picker.mark();
    drawBaseline();
    reload();
  }

  function drawBaseline() {
    const key = `${state.picked.join(',')}|${baseId()}`;
    if (baseSel.dataset.key !== key) {
      baseSel.dataset.key = key;
      clear(baseSel, state.picked.map((rid) => {
        const r = runById(rid);
        return h('option', { value: rid }, r ? `${r.name} (${r.strategy})` : rid);
      }));
    }
    if (baseId()) baseSel.value = baseId();
    baseSel.disabled = state.picked.length < 2;
  }

  /* ---------------------------------------------------------------- the table */

  /** The same-day difference: cumulative cost minus the baseline's, per day while both ran. */
  function differences(rid) {
    const a = state.days.get(rid);
    const b = state.days.get(baseId());
    if (!a || !b) return null;
    const ca = cumulative(a.cost_total);
    const cb = cumulative(b.cost_total);
    const n = Math.min(ca.length, cb.length);
    const out = new Array(Math.max(ca.length, cb.length)).fill(null);
    for (let i = 0; i < n; i++) out[i] = ca[i] - cb[i];
    return { values: out, n, last: n ? out[n - 1] : null };
  }

  function rowModel(rid) {
    const r = runById(rid);
    const res = state.ratios && state.ratios.res;
    const cmp = res ? (res.runs || []).find((x) => x.id === rid) : null;
    const s = (cmp && cmp.summary) || r.summary || {};
    const d = differences(rid);
    return {
      id: rid, run: r, style: styleOf(rid), caveat: runCaveat(r), s,
      cost: { h2: s.cost_h2, battery: s.cost_battery !== undefined ? s.cost_battery + (s.cost_replacement || 0) : undefined, grid: s.cost_grid, fc: s.cost_fc, total: s.cost_total },
      relTotal: cmp && cmp.relative_total ? cmp.relative_total.total : null,
      sameDay: cmp ? cmp.relative_same_day || null : null,
      diff: rid === baseId() ? 0 : d ? d.last : null,
      diffDay: d ? d.n : null,
      params: state.flats.get(rid) || null,
    };
  }

  /** A run's key, name (a link in the lifetime table), baseline and progress marks, and caveat. */
  function nameCell(m, full = true) {
    const r = m.run;
    return [lineSwatch(m.style.color, m.style.dash), full ? h('a', { href: `#/runs/${encodeURIComponent(r.id)}` }, r.name || r.id) : r.name || r.id,
      full && m.id === baseId() ? h('span', { class: 'muted' }, ' (baseline)') : null,
      full && isActive(r) ? h('span', { class: 'status inline-status' }, ' ', badge(r.status), progressBar(r.progress || 0)) : null,
      m.caveat ? h('div', { class: 'caveat-note', title: m.caveat.long }, m.caveat.short) : null];
  }

  function ratioCell(m, v) {
    if (v === null || v === undefined) return h('span', { title: isActive(m.run) ? 'the API compares finished runs: shown once the run is done' : '' }, 'n/a');
    const cls = m.caveat ? 'ratio-caveat' : v < 0.9995 ? 'ratio-better' : v > 1.0005 ? 'ratio-worse' : '';
    return h('span', { class: cls, title: m.caveat ? `not comparable: ${m.caveat.long}` : '' }, ratio(v));
  }

  function paramColumns(models) {
    const flats = models.map((m) => m.params).filter(Boolean);
    if (flats.length < 2 || flats.length !== models.length) return [];
    return differingPaths(flats).map((p) => {
      const info = paramInfo(p, state.schema, state.currency);
      return {
        key: `param:${p}`, group: 'inputs that differ', label: `${info.label}${info.unit ? ` (${info.unit})` : ''}`, title: info.title,
        value: (m) => (m.params ? m.params[p] : null), format: paramText, sortable: false,
        cell: (m, text) => (paramUsed(p, m.run.strategy) ? text : h('span', { class: 'muted', title: `not read by ${m.run.strategy}` }, text)),
      };
    });
  }

  function lifetimeColumns(models) {
    const cur = state.currency ? ` (${state.currency})` : '';
    return [
      { key: 'run', label: 'run', value: (m) => m.run.name, cell: (m) => nameCell(m) },
      new Set(models.map((m) => runTeam(m.run))).size > 1 ? { key: 'team', label: 'team', value: (m) => runTeam(m.run) } : null,
      { key: 'strategy', label: 'strategy', value: (m) => m.run.strategy },
      { key: 'days', label: 'days', num: true, format: 'int', value: (m) => m.s.days ?? m.run.days_done ?? null },
      { key: 'eol', label: 'end of life', value: (m) => m.s.eol_reason || m.run.eol_reason || (isActive(m.run) ? m.run.status : null), format: (v) => v || '–' },
      ...KEYS.map((k) => ({ key: k, label: `${KEY_LABEL[k]}${k === 'total' ? cur : ''}`, num: true, format: 'money', value: (m) => m.cost[k] ?? null })),
      { key: 'relative_total', label: 'total / baseline', num: true, value: (m) => m.relTotal, cell: (m) => ratioCell(m, m.relTotal) },
      { key: 'difference', label: `\u0394 vs baseline${cur}`, num: true, format: 'money', value: (m) => m.diff,
        title: 'cumulative cost minus the baseline\u2019s on the last day both ran: the last point of the difference chart',
        cell: (m, text) => (m.diff === null ? text : h('span', { title: `day ${m.diffDay}` }, text)) },
      { key: 'infeasible_days', label: 'not fully driven (d)', num: true, format: 'int', title: 'days with infeasible_s > 0: the trace was not followed',
        value: (m) => m.s.infeasible_days ?? null,
        cell: (m, text) => (m.s.infeasible_days > 0 ? h('span', { class: 'warn-text' }, `${text}: trace not followed`) : text) },
      ...paramColumns(models),
    ].filter(Boolean);
  }

  function sameDayColumns() {
    return [
      { key: 'run', label: 'run', value: (m) => m.run.name, cell: (m) => nameCell(m, false) },
      { key: 'strategy', label: 'strategy', value: (m) => m.run.strategy },
      { key: 'days', label: 'at day', num: true, format: 'int', value: (m) => m.s.days ?? null },
      ...KEYS.map((k) => ({ key: `same_day_${k}`, label: KEY_LABEL[k], num: true, value: (m) => (m.sameDay ? m.sameDay[k] : null),
        cell: (m) => ratioCell(m, m.sameDay ? m.sameDay[k] : null) })),
    ];
  }

  function drawTable() {
    const has = state.picked.length > 0;
    empty.hidden = has;
    tableBox.querySelector('#lifetime-panel').hidden = !has;
    if (!has) { sameBox.hidden = true; return; }
    const models = state.picked.filter((rid) => runById(rid)).map(rowModel);
    life.update(models, lifetimeColumns(models));
    drawOffTrace(models);
    const others = models.filter((m) => m.id !== baseId());
    sameBox.hidden = others.length === 0;
    same.update(others, sameDayColumns());
    const b = runById(baseId());
    sameBox.querySelector('#same-day-title').textContent = `Each run at its end-of-life day relative to ${b ? b.name : 'the baseline'} on that same day`;
    tableBox.querySelector('#lifetime-note').textContent = `thesis table 6; battery includes pack replacements${state.ratioError ? ` · ${state.ratioError}` : ''}`;
    const url = `/compare?runs=${state.picked.join(',')}&baseline=${baseId()}`;
    clear(lifeDownloads, downloadBar({ name: 'compare', sources: [url], csv: compareCsv() }));
  }

  /** Says in words which runs left demand undelivered: their costs are not comparable. */
  function drawOffTrace(models) {
    const off = models.filter((m) => m.s.infeasible_days > 0);
    offTrace.hidden = off.length === 0;
    offTrace.textContent = off.length === 0 ? ''
      : `${off.map((m) => m.run.name || m.id).join(', ')} did not follow the trace (on ${off.map((m) => fmt(m.s.infeasible_days, 0)).join(', ')} days): `
        + 'the demand it could not deliver is missing from its costs, so it is not comparable; run it with fallback_cs to drive the whole trace.';
  }

  /* ---------------------------------------------------------------- the charts */

  function destroyCharts() {
    for (const u of charts) u.phevDestroy();
    charts = [];
    chartKey = '';
  }

  /** The lifetime table's CSV: the API's comparison of the finished runs picked (it compares
   * finished runs only; none while the baseline runs). */
  function compareCsv() {
    if (!state.ratios) return [];
    const [done, base] = state.ratios.key.split('|');
    return [serverCsv(`/compare?runs=${done}&baseline=${base}`, 'lifetime table')];
  }

  function csvOf(runs) {
    return () => runs.map((r) => serverCsv(daysUrl(r.id), r.name));
  }

  function chartData(runs) {
    const n = Math.max(...runs.map((r) => state.days.get(r.id).day.length));
    const x = Array.from({ length: n }, (_, i) => i + 1);
    const pad = (a) => (a.length >= n ? a : a.concat(new Array(n - a.length).fill(null)));
    const col = (k, f = (a) => a) => runs.map((r) => pad(f(state.days.get(r.id)[k])));
    const daily = (r) => {
      const d = state.days.get(r.id);
      return movingAverage(d.cost_total.map((t, i) => (t ?? 0) - (d.cost_replacement[i] ?? 0)), state.ma);
    };
    return {
      batt: [x, ...col('delta_b')],
      fc: [x, ...col('delta_fc')],
      cost: [x, ...runs.map((r) => pad(daily(r)))],
      cum: [x, ...col('cost_total', cumulative)],
      diff: [x, ...runs.map((r) => pad(r.id === baseId() ? state.days.get(r.id).day.map(() => 0) : (differences(r.id) || { values: [] }).values))],
    };
  }

  function barStacks(models) {
    const comp = (m, k) => (k === 'battery' ? m.s.cost_battery : m.s[`cost_${k}`]) ?? 0;
    return STACK.filter((k) => k !== 'replacement' || models.some((m) => (m.s.cost_replacement || 0) > 0))
      .map((k) => ({ label: COMPONENT[k].label, color: COMPONENT[k].color, values: models.map((m) => comp(m, k)), digits: 0 }));
  }

  function drawCharts(force = false) {
    const runs = state.picked.map(runById).filter((r) => r && state.days.has(r.id));
    if (!runs.length) {
      destroyCharts();
      for (const p of Object.values(panels)) emptyChart(p.body, state.picked.length ? 'loading…' : 'No run picked.');
      return;
    }
    const st = styles();
    const models = runs.map((r) => rowModel(r.id));
    const legend = (r) => { const c = runCaveat(r); return `${label(r)}${r.id === baseId() ? ' (baseline)' : ''}${c ? ` ${c.short}` : ''}`; };
    const key = JSON.stringify([runs.map((r) => [r.id, legend(r)]), baseId(), state.ma, state.currency, barStacks(models).map((s) => s.label)]);
    const data = chartData(runs);
    const stacks = barStacks(models);
    const barsCfg = () => ({ name: 'cmp-components', y: { label: `lifetime cost (${state.currency || 'money'})`, min: 0 },
      categories: runs.map((r) => `${runCaveat(r) ? '\u26a0 ' : ''}${shortName(r.name)}`),
      stacks, sources: [`/compare?runs=${state.picked.join(',')}&baseline=${baseId()}`], csv: compareCsv });
    if (!force && key === chartKey && charts.length) {
      // live: the same charts with more days; the bars (one per run) are redrawn
      const by = Object.fromEntries(charts.map((u) => [u.phev.name, u]));
      for (const k of ['batt', 'fc', 'cost', 'cum', 'diff']) by[`cmp-${chartNames[k]}`].setData(data[k]);
      const old = by['cmp-components'];
      old.phevDestroy();
      clear(panels.bars.body);
      charts[charts.indexOf(old)] = stackedBars(panels.bars.body, barsCfg());
      return;
    }
    destroyCharts();
    chartKey = key;
    for (const p of Object.values(panels)) clear(p.body);
    const ser = (digits) => runs.map((r) => ({ label: legend(r), color: st[state.picked.indexOf(r.id)].color, dash: st[state.picked.indexOf(r.id)].dash, width: 1.75, digits }));
    const group = 'compare';
    const cur = state.currency || 'money';
    const csv = csvOf(runs);
    const sources = runs.map((r) => daysUrl(r.id));
    const x = { label: 'day' };
    charts.push(chart(panels.diff.body, { name: 'cmp-difference', group, x, y: { label: `Δ cumulative cost (${cur})` }, series: ser(2), data: data.diff, csv, sources }));
    charts.push(stackedBars(panels.bars.body, barsCfg()));
    charts.push(chart(panels.batt.body, { name: 'cmp-battery', group, x, y: { label: 'battery δ_b (–)', min: 0 }, series: ser(3), data: data.batt, csv, sources }));
    charts.push(chart(panels.fc.body, { name: 'cmp-fuelcell', group, x, y: { label: 'fuel-cell δ_fc (–)', min: 0 }, series: ser(3), data: data.fc, csv, sources }));
    charts.push(chart(panels.cost.body, { name: 'cmp-daily-cost', group, x, y: { label: `daily cost (${cur}/day)`, min: 0 }, series: ser(2), data: data.cost, csv, sources }));
    charts.push(chart(panels.cum.body, { name: 'cmp-cumulative', group, x, y: { label: `cumulative cost (${cur})`, min: 0 }, series: ser(0), data: data.cum, csv, sources }));
  }

  /* ---------------------------------------------------------------- loading */

  const pending = new Map(); // run id -> its days being fetched
  function daysOf(rid) {
    if (!pending.has(rid)) {
      const p = fetchDays(rid, FIELDS, 1, null, shown.signal).then((c) => { if (!state.days.has(rid)) state.days.set(rid, c); return c; });
      p.catch(() => null).finally(() => pending.delete(rid));
      pending.set(rid, p);
    }
    return pending.get(rid);
  }

  let loadReq = 0;
  async function reload() {
    const mine = ++loadReq;
    shown.cancel('poll');
    if (!state.picked.length) { state.ratios = null; drawTable(); drawCharts(); return; }
    note.textContent = 'updating…';
    try {
      // each run's object with its frozen inputs and its days, all at once; GET /compare as soon
      // as the objects say which runs are finished
      const days = Promise.all(state.picked.map((rid) => (state.days.has(rid) ? null : daysOf(rid))));
      await Promise.all(state.picked.map(async (rid) => {
        if (state.flats.has(rid)) return;
        const { run, snapshot } = await runWithSnapshot(rid, state.info.get(rid));
        if (!state.info.has(rid)) state.info.set(rid, run);
        state.flats.set(rid, flatParams(run, snapshot));
      }));
      state.currency = (state.flats.get(baseId()) || {})['/prices/currency'] || '';
      await Promise.all([days.then(() => phase('data')), loadRatios().then(() => phase('compare')), schemaP]);
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      note.textContent = `Cannot load: ${e.message}`;
      return;
    }
    if (!shown.alive || mine !== loadReq) return;
    note.textContent = '';
    drawTable();
    drawCharts();
    phase('drawn');
    await new Promise((res) => requestAnimationFrame(() => res()));
    if (!shown.alive || mine !== loadReq) return;
    if (!el.dataset.ready) window.phevTimings.compare = { ms: performance.now() - t0, t0, phases, runs: state.picked.length, days: state.picked.map((rid) => state.days.get(rid).day.length) };
    el.dataset.ready = '1';
    el.dataset.picked = state.picked.join(',');
    schedule();
  }

  /** The ratios of GET /compare: the API compares finished runs, against a finished baseline. */
  async function loadRatios() {
    const done = state.picked.filter((rid) => (runById(rid) || {}).status === 'done');
    const base = baseId();
    state.ratioError = '';
    if (!done.includes(base)) {
      state.ratios = null;
      if (state.picked.length > 1) state.ratioError = 'ratios once the baseline has finished';
      return;
    }
    const key = `${done.join(',')}|${base}`;
    if (state.ratios && state.ratios.key === key) return;
    try {
      state.ratios = { key, res: await api('/compare', { query: { runs: done.join(','), baseline: base }, signal: shown.signal }) };
    } catch (e) {
      if (e.name === 'AbortError') throw e;
      state.ratios = null;
      state.ratioError = `GET /compare: ${e.message}`;
    }
  }

  /** Running runs: their object and new days, every POLL_MS, the table and charts updated in place. */
  function schedule() {
    shown.cancel('poll');
    if (state.picked.some((rid) => isActive(runById(rid) || {}))) shown.later('poll', poll, POLL_MS);
  }

  async function poll() {
    const mine = loadReq;
    try {
      for (const rid of state.picked.filter((x) => isActive(runById(x) || {}))) {
        const r = await api(`/runs/${encodeURIComponent(rid)}`, { signal: shown.signal });
        state.info.set(rid, r);
        const have = state.days.get(rid);
        const n = have ? have.day.length : 0;
        if ((r.days_done || 0) > n) {
          const more = await fetchDays(rid, FIELDS, n + 1, null, shown.signal);
          const cols = state.days.get(rid);
          if (cols) for (const k of Object.keys(cols)) cols[k].push(...more[k]);
        }
        picker.updateRun(r);
      }
      await loadRatios();
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      note.textContent = `Cannot update: ${e.message}`;
    }
    if (!shown.alive || mine !== loadReq) return;
    drawTable();
    drawCharts();
    schedule();
  }

  async function refreshList() {
    shown.cancel('list');
    try {
      state.runs = await apiList('/runs');
      for (const r of state.runs) if (!state.picked.includes(r.id) || !isActive(state.info.get(r.id) || r)) state.info.set(r.id, r);
      if (shown.alive) picker.update(state.runs);
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      picker.fail(`Cannot list runs: ${e.message}`);
    }
    if (shown.alive) shown.later('list', refreshList, LIST_POLL_MS);
  }

  // The picked runs' data is fetched at once (reload), the list for the picker beside it.
  const schemaP = api('/presets', { signal: shown.signal }).then((p) => { state.schema = p.vehicle_schema || []; }).catch(() => null);
  (async () => {
    const listP = apiList('/runs').then((runs) => { state.runs = runs; for (const r of runs) if (!state.info.has(r.id)) state.info.set(r.id, r); });
    for (const rid of state.picked) daysOf(rid).catch(() => null);
    // runs named in the address that cannot be read (deleted, private) are dropped
    const named = await Promise.all(state.picked.map((rid) => api(`/runs/${encodeURIComponent(rid)}`).then((run) => { state.info.set(rid, run); return rid; }, () => null)));
    if (!shown.alive) return;
    state.picked = named.filter(Boolean);
    if (!state.picked.includes(state.baseline)) state.baseline = state.picked[0] || '';
    drawBaseline();
    reload();
    try {
      await listP;
    } catch (e) {
      if (shown.alive) picker.fail(`Cannot list runs: ${e.message}`);
      return;
    }
    if (!shown.alive) return;
    phase('list');
    picker.update(state.runs);
    shown.later('list', refreshList, LIST_POLL_MS);
  })();

  return { el, destroy: shown.end(destroyCharts) };
}

const chartNames = { batt: 'battery', fc: 'fuelcell', cost: 'daily-cost', cum: 'cumulative', diff: 'difference' };

function shortName(s) {
  return s.length > 26 ? `${s.slice(0, 25)}\u2026` : s;
}
