// One sweep: its status and progress, heatmaps of each metric over two chosen axes (the other axes
// fixed by selectors, one strategy selected), the battery:H2 cost-ratio bounds drawn as lines of
// constant pack-price ratio on the H2 x battery-price heatmaps, the figures of a clicked cell for
// every strategy, and that cell's day (power split and SOC over the drive) for the strategy in
// view, recomputed by the service. While the sweep computes it is polled and the cells fill in.
import { api, ApiError } from '../api.js';
import { h, clear, fmt, badge, progressBar, duration, when, routeParams, setRouteParams, whileShown } from '../ui.js';
import { STRATEGY, strategyColor, emptyChart } from '../charts.js';
import { drawDayProfile, hasProfile, profileNote } from '../profile.js';
import { heatmap, tick } from '../heatmap.js';
import { serverCsv } from '../download.js';
import { etaTracker } from '../model.js';
import { slurmStatus } from '../slurm.js';
import { axisInfo, axisLabel, isActiveSweep, sweepProgress, sweepVehicle, sweepPrices, sweepSource } from './sweeps.js';

const POLL_MS = 1500;

/** The metrics drawn, in order; `cur` marks money (per day for a day sweep). */
const METRICS = [
  { key: 'cost_total', label: 'total cost', cur: true, digits: 2 },
  { key: 'h2_kg', label: 'hydrogen used', unit: 'kg', perDay: true, digits: 3 },
  { key: 'delta_b', label: 'battery wear δ_b', unit: '–', perDay: true, digits: 5 },
  { key: 'life_days', label: 'projected battery life', unit: 'days', digits: 0 },
  { key: 'cost_h2', label: 'hydrogen cost', cur: true, digits: 2 },
  { key: 'cost_battery', label: 'battery wear cost', cur: true, digits: 2 },
  { key: 'cost_grid', label: 'grid energy cost', cur: true, digits: 2 },
  { key: 'grid_kwh', label: 'grid energy', unit: 'kWh', perDay: true, digits: 2 },
  { key: 'cost_fc', label: 'fuel-cell wear cost', cur: true, digits: 2 },
  { key: 'fc_hours', label: 'fuel-cell hours', unit: 'h', perDay: true, digits: 2 },
];
/** The cell's other fields, with labels; `lifetime` only for a lifetime sweep (a day cell is one day, no end of life). */
const EXTRA_FIELDS = [
  { key: 'delta_fc', label: 'fuel-cell wear δ_fc', unit: '–', perDay: true },
  { key: 'soc_end_drive', label: 'SOC at the end of the drive', unit: '–' },
  { key: 'soc_min', label: 'lowest SOC', unit: '–' },
  { key: 'battery_net_kwh', label: 'battery energy out − in', unit: 'kWh', perDay: true },
  { key: 'fc_starts', label: 'fuel-cell starts', unit: '', perDay: true },
  { key: 'infeasible_s', label: 'time not driven as asked', unit: 's', perDay: true },
  { key: 'days', label: 'life', unit: 'days', lifetime: true },
  { key: 'eol_reason', label: 'end of life', unit: '', lifetime: true },
];
const BOUND_LINES = [
  { key: 'ratio_first_fc', label: 'fuel cell first used', color: '#e03131', dash: [] },
  { key: 'ratio_no_discharge', label: 'no battery discharge', color: '#111111', dash: [7, 4] },
];

export function sweepView(id) {
  const params = routeParams();
  const state = {
    sweep: null, cells: [], byIndex: [], presets: null, packKwh: null, nParallel: null, currency: '', bounds: null,
    strategy: params.get('strategy') || '', x: params.get('x') || '', y: params.get('y') || '',
    fixed: {}, selected: null, cellsDone: -1, cellParam: params.has('cell') ? Number(params.get('cell')) : null,
  };
  for (const [k, v] of params) if (k.startsWith('f.')) state.fixed[k.slice(2)] = Number(v);
  const shown = whileShown();
  let maps = [];
  let dayCharts = [];
  let dayKey = '';
  let dayReq = 0;

  const title = h('h1', null, id);
  const headBadges = h('span', { class: 'status' });
  const actions = h('span');
  const progress = h('div', { class: 'status', id: 'sweep-progress' });
  const meta = h('p', { class: 'muted', id: 'sweep-meta' });
  const err = h('div');
  const controls = h('div', { class: 'filters sweep-controls', id: 'sweep-controls' });
  const boundsBox = h('div', { class: 'panel', id: 'sweep-bounds', hidden: true });
  const grid = h('div', { class: 'charts heatmaps', id: 'sweep-heatmaps' });
  const cellBox = h('div', { class: 'panel', id: 'sweep-cell' },
    h('div', { class: 'panel-head' }, h('h2', null, 'Selected cell')),
    h('p', { class: 'muted' }, 'Click a cell of any heatmap to see its figures for every strategy.'));
  const dayNote = h('span', { class: 'note', id: 'cell-day-note' });
  const dayTitle = h('h2', null, 'The selected cell\u2019s day');
  const dayBody = h('div', { class: 'chart', id: 'chart-cell-day' });
  const daySoc = h('div', { class: 'chart', id: 'chart-cell-day-soc' });
  const dayBox = h('div', { class: 'panel wide', id: 'sweep-cell-day' },
    h('div', { class: 'panel-head' }, dayTitle, h('span', { class: 'spacer' }), dayNote), dayBody, daySoc);
  const el = h('section', { class: 'sweep-view' },
    h('div', { class: 'pagehead' }, h('a', { href: '#/sweeps' }, '\u2190 Sweeps'), title, headBadges, h('span', { class: 'spacer' }), actions),
    progress, meta, err, controls,
    h('div', { class: 'sweep-layout' }, grid, h('div', { class: 'sweep-side' }, cellBox, boundsBox)), dayBox);

  const axes = () => (state.sweep && state.sweep.axes) || [];
  const cellsUrl = `/sweeps/${encodeURIComponent(id)}/cells`;
  const eta = etaTracker();
  const axisOf = (name) => axes().find((a) => a.name === name);
  const horizonDay = () => (state.sweep && state.sweep.horizon) !== 'lifetime';

  function syncUrl() {
    const p = new URLSearchParams();
    if (state.strategy) p.set('strategy', state.strategy);
    if (state.x) p.set('x', state.x);
    if (state.y) p.set('y', state.y);
    for (const [k, v] of Object.entries(state.fixed)) p.set(`f.${k}`, v);
    if (state.selected) p.set('cell', axesIndex(state.selected));
    setRouteParams(`/sweeps/${encodeURIComponent(id)}`, p);
  }

  function metricUnit(m) {
    const perDay = horizonDay() ? '/day' : '';
    if (m.cur) return `${state.currency || 'money'}${perDay}`;
    if (m.unit === '–') return horizonDay() && m.perDay ? 'per day' : '–';
    if (!m.unit) return horizonDay() && m.perDay ? 'per day' : '';
    return `${m.unit}${m.perDay ? perDay : ''}`;
  }

  function drawHead() {
    const s = state.sweep;
    title.textContent = s.name || s.id;
    document.title = `${s.name || s.id} · phevlife`;
    clear(headBadges, badge(s.status), h('span', { class: 'muted' }, `${s.horizon || 'day'} horizon`));
    clear(actions);
    if (isActiveSweep(s)) {
      actions.append(h('button', { type: 'button', id: 'cancel-sweep', onclick: async () => {
        try { await api(`/sweeps/${encodeURIComponent(id)}/cancel`, { method: 'POST' }); } catch (e) { showError(e); }
        poll();
      } }, 'Cancel'));
    }
    clear(progress);
    if (isActiveSweep(s)) {
      const left = eta(s.cells_done || 0, s.cells_total || 0);
      progress.append(progressBar(sweepProgress(s)),
        h('span', null, `${s.status}: ${fmt(s.cells_done || 0, 0)} of ${fmt(s.cells_total || 0, 0)} cells computed`
          + (s.workers > 0 ? ` by ${s.workers} worker${s.workers > 1 ? 's' : ''}` : '')),
        h('span', { class: 'muted', id: 'sweep-eta' }, left === null ? 'estimating the time left…' : `about ${duration(left) || '0 s'} left`));
    } else if (s.status === 'failed') {
      progress.append(h('span', { class: 'error-text' }, `failed: ${s.error || 'no message'}`));
    } else {
      progress.append(h('span', { class: 'muted' }, `${fmt(s.cells_done ?? s.cells_total ?? 0, 0)} cells${s.finished_at ? ` · finished ${when(s.finished_at)}` : ''}`));
    }
    const onSlurm = slurmStatus(s);
    if (onSlurm) progress.append(onSlurm);
    const src = sweepSource(s);
    meta.textContent = [
      s.id,
      sweepVehicle(s) ? `vehicle ${sweepVehicle(s)}` : null,
      packKwh() ? `pack ${fmt(packKwh(), 2)} kWh` : null,
      sweepPrices(s) ? `prices ${sweepPrices(s)}` : null,
      src.name ? `${src.kind} ${src.name}` : null,
      `strategies ${(s.strategies || []).join(', ')}`,
      `axes ${axes().map((a) => `${a.name} × ${a.values.length}`).join(', ')}`,
      s.created_at ? `created ${when(s.created_at)}` : null,
    ].filter(Boolean).join(' · ');
  }

  /** Picks defaults for the strategy, the two axes and the fixed values. */
  function settle() {
    const s = state.sweep;
    const names = axes().map((a) => a.name);
    const strategies = s.strategies || [];
    if (!strategies.includes(state.strategy)) state.strategy = strategies.includes('ddp') ? 'ddp' : strategies[0] || '';
    if (!names.includes(state.x)) state.x = names.includes('h2') ? 'h2' : names[0] || '';
    if (!names.includes(state.y) || state.y === state.x) {
      state.y = names.includes('battery') && state.x !== 'battery' ? 'battery' : names.find((n) => n !== state.x) || '';
    }
    for (const a of axes()) {
      if (!a.values.some((v) => v === state.fixed[a.name])) state.fixed[a.name] = a.values[0];
    }
    for (const k of Object.keys(state.fixed)) if (!names.includes(k)) delete state.fixed[k];
  }

  function drawControls() {
    const s = state.sweep;
    const names = axes().map((a) => a.name);
    const sel = (id2, values, current, labels, onchange) => {
      const e = h('select', { id: id2, onchange: () => onchange(e.value) }, values.map((v, i) => h('option', { value: v }, labels[i])));
      e.value = current;
      return e;
    };
    const items = [
      h('label', null, 'strategy ', sel('sweep-strategy', s.strategies || [], state.strategy,
        (s.strategies || []).map((k) => (STRATEGY[k] ? `${k} — ${STRATEGY[k].label}` : k)),
        (v) => { state.strategy = v; changed(); })),
      h('label', null, 'x axis ', sel('sweep-x', names, state.x, names.map((n) => axisInfo(n).label),
        (v) => { if (v === state.y) state.y = state.x; state.x = v; changed(true); })),
    ];
    if (names.length > 1) {
      items.push(h('label', null, 'y axis ', sel('sweep-y', names, state.y, names.map((n) => axisInfo(n).label),
        (v) => { if (v === state.x) state.x = state.y; state.y = v; changed(true); })));
    }
    const others = axes().filter((a) => a.name !== state.x && a.name !== state.y);
    if (others.length) items.push(h('span', { class: 'muted sep' }, 'fixed:'));
    for (const a of others) {
      items.push(h('label', null, `${axisLabel(a.name, state.currency)} `,
        sel(`sweep-fix-${a.name}`, a.values.map(String), String(state.fixed[a.name]), a.values.map(tick),
          (v) => { state.fixed[a.name] = Number(v); changed(); })));
    }
    clear(controls, items);
  }

  function changed(rebuildControls = true) {
    // the selected cell follows the fixed values of the axes not drawn
    if (state.selected) {
      const fixed = fixedIndices();
      for (const a of axes()) if (a.name !== state.x && a.name !== state.y) state.selected[a.name] = fixed[a.name];
    }
    syncUrl();
    if (rebuildControls) drawControls();
    drawMaps();
    drawCell();
    loadCellDay();
  }

  /** The index of axis value indices {axis: k} within one strategy's block (the last axis fastest). */
  function axesIndex(ks) {
    const ax = axes();
    let idx = 0;
    let n = 1;
    for (let a = ax.length - 1; a >= 0; a--) {
      idx += (ks[ax[a].name] ?? 0) * n;
      n *= ax[a].values.length;
    }
    return idx;
  }

  /** The inverse of axesIndex, or null outside the grid. */
  function axesOfIndex(idx) {
    const ax = axes();
    const block = ax.reduce((n, a) => n * a.values.length, 1);
    if (!Number.isInteger(idx) || idx < 0 || idx >= block) return null;
    const ks = {};
    for (let a = ax.length - 1; a >= 0; a--) {
      ks[ax[a].name] = idx % ax[a].values.length;
      idx = Math.floor(idx / ax[a].values.length);
    }
    return ks;
  }

  /** The sweep's cell index of a strategy at axis value indices; -1 for an unknown strategy. */
  function cellIndex(strategy, ks) {
    const si = (state.sweep.strategies || []).indexOf(strategy);
    if (si < 0) return -1;
    return si * axes().reduce((n, a) => n * a.values.length, 1) + axesIndex(ks);
  }

  /** The cell of a strategy at axis value indices {axis: k}; null when not computed. */
  function cellAt(strategy, ks) {
    const i = cellIndex(strategy, ks);
    return i < 0 ? null : state.byIndex[i] || null;
  }

  function fixedIndices() {
    const ks = {};
    for (const a of axes()) ks[a.name] = Math.max(0, a.values.indexOf(state.fixed[a.name]));
    return ks;
  }

  /** The bound entry for the grid price in view. */
  function boundFor() {
    if (!state.bounds || !state.bounds.length) return null;
    const g = axisOf('grid');
    if (g && state.x !== 'grid' && state.y !== 'grid') {
      const v = state.fixed.grid;
      return state.bounds.find((b) => Math.abs((b.grid_per_kwh ?? b.grid) - v) < 1e-9) || null;
    }
    return state.bounds.length === 1 ? state.bounds[0] : null;
  }

  /**
   * Pack kWh of the cells in view: from the cells themselves (battery wear cost = δ_b × battery
   * price × pack kWh), for the fixed cells-in-parallel value when that is an axis; else the vehicle's.
   */
  function packKwh() {
    const cp = axisOf('cells_parallel');
    if (cp && (state.x === 'cells_parallel' || state.y === 'cells_parallel')) return null;
    const est = [];
    for (const c of state.cells) {
      if (cp && c.cells_parallel !== state.fixed.cells_parallel) continue;
      if (c.battery > 0 && c.delta_b > 0 && c.cost_battery > 0) est.push(c.cost_battery / (c.delta_b * c.battery));
      if (est.length >= 25) break;
    }
    if (est.length) return est.sort((a, b) => a - b)[Math.floor(est.length / 2)];
    if (!state.packKwh) return null;
    if (cp && state.nParallel) return state.packKwh * (state.fixed.cells_parallel / state.nParallel);
    return state.packKwh;
  }

  /** Lines of constant battery:H2 pack-price ratio (battery = r × h2 / pack kWh) on the H2 × battery plane. */
  function boundLines() {
    const pair = [state.x, state.y].sort().join(',');
    if (pair !== 'battery,h2') return [];
    const b = boundFor();
    const kwh = packKwh();
    if (!b || !kwh) return [];
    const xs = axisOf(state.x).values;
    const ys = axisOf(state.y).values;
    const lines = [];
    for (const L of BOUND_LINES) {
      const r = b[L.key];
      if (!(r > 0)) continue;
      const pts = [];
      if (state.x === 'h2') {
        const lo = xs[0] - (xs[1] - xs[0] || 1);
        const hi = xs[xs.length - 1] + (xs[xs.length - 1] - xs[xs.length - 2] || 1);
        for (let k = 0; k <= 200; k++) { const x = lo + ((hi - lo) * k) / 200; pts.push([x, (r * x) / kwh]); }
      } else {
        const lo = ys[0] - (ys[1] - ys[0] || 1);
        const hi = ys[ys.length - 1] + (ys[ys.length - 1] - ys[ys.length - 2] || 1);
        for (let k = 0; k <= 200; k++) { const y = lo + ((hi - lo) * k) / 200; pts.push([(r * y) / kwh, y]); }
      }
      lines.push({ label: `${L.label} (${fmt(r, 0)}:1)`, color: L.color, dash: L.dash, points: pts });
    }
    return lines;
  }

  function destroyMaps() {
    for (const m of maps) m.destroy();
    maps = [];
  }

  function drawMaps() {
    destroyMaps();
    clear(grid);
    if (!state.sweep || !axes().length) { grid.append(h('div', { class: 'empty-state' }, 'This sweep has no axes.')); return; }
    const xa = axisOf(state.x);
    const ya = state.y ? axisOf(state.y) : null;
    const yValues = ya ? ya.values : [null];
    const base = fixedIndices();
    const lines = boundLines();
    const present = METRICS.filter((m) => !state.cells.length || state.cells.some((c) => c[m.key] !== undefined));
    for (const m of present) {
      const body = h('div', { class: 'chart heatmap-body', id: `heatmap-${m.key}` });
      const legend = lines.length ? h('div', { class: 'heatmap-legend' }, lines.map((l) => h('span', null,
        h('span', { class: `line-key${l.dash.length ? ' dashed' : ''}`, style: { borderColor: l.color } }), l.label))) : null;
      const p = h('div', { class: 'panel', dataset: { panel: m.key } },
        h('div', { class: 'panel-head' }, h('h2', null, m.label), h('span', { class: 'note' }, metricUnit(m)),
          h('span', { class: 'spacer' }), h('span', { class: 'note' }, h('span', { class: 'swatch', style: { background: strategyColor(state.strategy) } }), state.strategy)),
        body, legend);
      grid.append(p);
      const z = (i, j) => {
        const ks = { ...base, [state.x]: i };
        if (ya) ks[state.y] = j;
        const c = cellAt(state.strategy, ks);
        const v = c ? c[m.key] : null;
        return v === undefined ? null : v;
      };
      const sel = state.selected;
      maps.push(heatmap(body, {
        name: m.key,
        sources: [cellsUrl],
        csv: () => [serverCsv(cellsUrl, 'cells')],
        x: { label: axisLabel(state.x, state.currency), short: axisInfo(state.x).label, values: xa.values },
        y: { label: ya ? axisLabel(state.y, state.currency) : '', short: ya ? axisInfo(state.y).label : '', values: yValues },
        z,
        unit: metricUnit(m),
        format: (v) => fmtMetric(v, m),
        lines,
        selected: sel ? [sel[state.x], ya ? sel[state.y] : 0] : null,
        height: Math.max(200, Math.min(320, 60 + yValues.length * 34)),
        onSelect: (i, j) => {
          state.selected = { ...base, [state.x]: i };
          if (ya) state.selected[state.y] = j;
          for (const mm of maps) mm.redraw({ selected: [i, j] });
          syncUrl();
          drawCell();
          loadCellDay();
        },
      }));
    }
  }

  function fmtMetric(v, m) {
    if (v === null || v === undefined || !Number.isFinite(v)) return '–';
    if (m.key === 'life_days') return Math.abs(v) >= 100000 ? v.toExponential(1) : fmt(v, 0);
    if (m.key === 'delta_b' || m.key === 'delta_fc') return v === 0 ? '0' : v.toExponential(2);
    return tick(v);
  }

  function drawCell() {
    const sel = state.selected;
    const headEl = h('div', { class: 'panel-head' }, h('h2', null, 'Selected cell'));
    if (!sel || !state.sweep) {
      clear(cellBox, headEl, h('p', { class: 'muted' }, 'Click a cell of any heatmap to see its figures for every strategy.'));
      return;
    }
    const where = axes().map((a) => h('div', null, h('span', { class: 'muted' }, `${axisLabel(a.name, state.currency)}: `),
      h('b', null, tick(a.values[sel[a.name]]))));
    const strategies = state.sweep.strategies || [];
    const cells = strategies.map((s) => cellAt(s, sel));
    const rows = [...METRICS.map((m) => [m.label, metricUnit(m), m.key, m]),
      ...EXTRA_FIELDS.filter((f) => !f.lifetime || !horizonDay()).map((f) => [f.label, metricUnit(f), f.key, null])]
      .filter(([, , k]) => cells.some((c) => c && c[k] !== undefined && c[k] !== null));
    const table = h('table', { class: 'grid compact', id: 'sweep-cell-table' },
      h('thead', null, h('tr', null, h('th', null, 'metric'), strategies.map((s) => h('th', { class: 'num' },
        h('span', { class: 'swatch', style: { background: strategyColor(s) } }), s)))),
      h('tbody', null, rows.map(([label, unit, k, m]) => h('tr', null,
        h('td', null, label, unit ? h('span', { class: 'muted' }, ` (${unit})`) : null),
        cells.map((c) => h('td', { class: 'num' }, c ? cellValue(c[k], m) : '–'))))));
    clear(cellBox, headEl, h('div', { class: 'cell-where' }, where), h('div', { class: 'table-wrap' }, table),
      h('button', { type: 'button', class: 'link', id: 'to-cell-day', onclick: () => dayBox.scrollIntoView({ behavior: 'smooth', block: 'start' }) },
        `${state.strategy}\u2019s day at this cell \u2193`));
  }

  function dropDay() {
    for (const c of dayCharts) c.phevDestroy();
    dayCharts = [];
    clear(daySoc);
  }

  /** The selected cell's day for the strategy in view, from a new pack (recomputed by the service). */
  async function loadCellDay() {
    const sel = state.selected;
    const index = sel && state.sweep ? cellIndex(state.strategy, sel) : -1;
    const key = `${state.strategy}:${index}`;
    if (key === dayKey) return;
    dayKey = key;
    const mine = ++dayReq;
    dropDay();
    dayTitle.textContent = 'The selected cell\u2019s day';
    if (index < 0) {
      dayNote.textContent = '';
      emptyChart(dayBody, 'Click a cell of any heatmap to see its day: the power split and SOC over the drive.');
      return;
    }
    dayNote.textContent = 'computing…';
    const where = axes().map((a) => `${axisInfo(a.name).label} ${tick(a.values[sel[a.name]])}`).join(', ');
    try {
      const res = await api(`/sweeps/${encodeURIComponent(id)}/cells/${index}`, { signal: shown.signal });
      if (!shown.alive || mine !== dayReq) return;
      const d = res && res.day;
      dayTitle.textContent = `${state.strategy} day at ${where}`;
      if (!hasProfile(d)) { dayNote.textContent = ''; emptyChart(dayBody, 'This day has no drive to show.'); return; }
      clear(dayBody);
      dayNote.textContent = `cell ${index} · ${horizonDay() ? '' : 'first day of the lifetime · '}${profileNote(d, state.currency)}`;
      dayCharts = drawDayProfile(dayBody, daySoc, d, `cell-day-${id}`, [`/sweeps/${encodeURIComponent(id)}/cells/${index}`]);
      dayBox.dataset.index = String(index);
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError' || mine !== dayReq) return;
      dayKey = '';
      dayNote.textContent = '';
      emptyChart(dayBody, e instanceof ApiError && e.status === 503 ? 'The service is busy computing other cell days; click again in a moment.'
        : `Cannot compute cell ${index}'s day: ${e.message}`);
    }
  }

  function cellValue(v, m) {
    if (v === null || v === undefined) return '–';
    if (typeof v !== 'number') return String(v);
    if (m) return m.key === 'delta_b' ? v.toExponential(3) : fmt(v, m.digits);
    return Math.abs(v) > 0 && Math.abs(v) < 0.01 ? v.toExponential(2) : fmt(v, Number.isInteger(v) ? 0 : 3);
  }

  function drawBounds() {
    if (!state.bounds) { boundsBox.hidden = true; return; }
    boundsBox.hidden = false;
    const kwh = packKwh();
    const cur = state.currency || '';
    const ratio = (r) => (r > 0 ? `${fmt(r, 0)}:1` : '–');
    const baseH2 = state.sweep.base && state.sweep.base.prices ? state.sweep.base.prices.h2_per_kg : null;
    clear(boundsBox,
      h('div', { class: 'panel-head' }, h('h2', null, 'Cost-ratio bounds'), h('span', { class: 'note' }, 'battery:H2 pack-price ratio, ddp')),
      h('div', { class: 'table-wrap' }, h('table', { class: 'grid compact', id: 'sweep-bounds-table' },
        h('thead', null, h('tr', null, h('th', { class: 'num' }, `grid (${cur}/kWh)`),
          h('th', { class: 'num', title: BOUND_LINES[0].label }, 'FC first used'),
          h('th', { class: 'num', title: BOUND_LINES[1].label }, 'no discharge'))),
        h('tbody', null, state.bounds.map((b) => h('tr', null,
          h('td', { class: 'num' }, tick(b.grid_per_kwh ?? b.grid)),
          h('td', { class: 'num' }, ratio(b.ratio_first_fc)),
          h('td', { class: 'num', title: b.evaluations ? `${b.evaluations} evaluations` : '' }, ratio(b.ratio_no_discharge))))))),
      h('p', { class: 'hint' }, `ratio = battery price × pack kWh${kwh ? ` (${fmt(kwh, 2)} kWh)` : ''} / H2 price per kg. `
        + 'Below the first ratio ddp never uses the fuel cell to spare the battery; above the second it stops discharging the battery. '
        + `Searched at the base H2 price${baseH2 > 0 ? ` (${tick(baseH2)} ${cur}/kg)` : ''} with the battery price varied; `
        + 'drawn as lines of constant ratio on the H2 × battery-price heatmaps, exact at that H2 price only: elsewhere the grid price, '
        + 'unchanged, weighs differently against hydrogen. Thesis, lead-acid LSV: 295:1 to 545:1.'));
  }

  function showError(e) {
    clear(err, h('p', { class: 'error-text' }, e.message));
  }

  async function loadCells() {
    const res = await api(`/sweeps/${encodeURIComponent(id)}/cells`, { signal: shown.signal });
    state.cells = (res && res.cells) || [];
    state.byIndex = [];
    for (const c of state.cells) state.byIndex[c.index] = c;
    if (res && res.axes && res.axes.length) state.sweep.axes = res.axes;
  }

  async function loadBounds() {
    try {
      const res = await api(`/sweeps/${encodeURIComponent(id)}/bounds`, { signal: shown.signal });
      state.bounds = (res && res.bounds) || [];
    } catch (e) {
      if (e.name === 'AbortError') throw e;
      if (!(e instanceof ApiError && e.status === 409)) showError(e);
      state.bounds = null;
    }
  }

  async function vehicleInfo() {
    const name = sweepVehicle(state.sweep);
    // the pack's nominal energy as the engine computes it (GET /presets, GET /vehicles/{id})
    let v = null;
    const p = (state.presets.vehicles || []).find((x) => x.name === name);
    if (p) v = p;
    else if (name) {
      try {
        v = await api(`/vehicles/${encodeURIComponent(name)}`, { signal: shown.signal });
      } catch (e) { if (e.name === 'AbortError') throw e; }
    }
    if (v && v.vehicle && v.vehicle.battery) {
      state.packKwh = v.pack_kwh ?? null;
      state.nParallel = v.vehicle.battery.n_parallel;
    }
    // currency: the base run's prices (sweeps queued before they were recorded: the price preset's)
    const base = state.sweep.base && state.sweep.base.prices;
    const ps = (state.presets.prices || []).find((x) => x.name === (sweepPrices(state.sweep) || (p && p.prices)));
    state.currency = (base && base.currency) || (ps && ps.prices && ps.prices.currency) || '';
  }

  async function poll() {
    shown.cancel('poll');
    if (!shown.alive) return;
    try {
      const s = await api(`/sweeps/${encodeURIComponent(id)}`, { signal: shown.signal });
      if (!shown.alive) return;
      const axesBefore = JSON.stringify(axes());
      state.sweep = { ...s, axes: s.axes || axes() };
      if ((s.cells_done || 0) !== state.cellsDone || !isActiveSweep(s)) {
        state.cellsDone = s.cells_done || 0;
        await loadCells();
        if (s.bounds_ready && !state.bounds) { await loadBounds(); drawBounds(); }
        if (!shown.alive) return;
        if (JSON.stringify(axes()) !== axesBefore) { settle(); drawControls(); }
        drawMaps();
        drawCell();
      }
      drawHead();
      if (isActiveSweep(s) || (s.bounds_requested && !s.bounds_ready && s.status === 'done')) shown.later('poll', poll, POLL_MS);
      else el.dataset.ready = '1';
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      showError(e);
      shown.later('poll', poll, POLL_MS * 5);
    }
  }

  async function start() {
    try {
      const [s, presets] = await Promise.all([
        api(`/sweeps/${encodeURIComponent(id)}`, { signal: shown.signal }),
        api('/presets', { signal: shown.signal }),
      ]);
      if (!shown.alive) return;
      state.sweep = s;
      state.presets = presets;
      await vehicleInfo();
      await loadCells();
      state.cellsDone = s.cells_done || 0;
      if (s.bounds_ready) await loadBounds();
      if (!shown.alive) return;
      settle();
      if (state.cellParam !== null) state.selected = axesOfIndex(state.cellParam);
      syncUrl();
      drawHead();
      drawControls();
      drawMaps();
      drawCell();
      drawBounds();
      loadCellDay();
      if (isActiveSweep(s) || (s.bounds_requested && !s.bounds_ready && s.status === 'done')) shown.later('poll', poll, POLL_MS);
      else el.dataset.ready = '1';
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      if (e instanceof ApiError && e.status === 404) {
        clear(el, h('div', { class: 'empty-state' }, `No sweep ${id} (it may have been deleted, or belong to another team). `,
          h('a', { href: '#/sweeps' }, 'Back to sweeps')));
      } else showError(e);
    }
  }

  start();
  return {
    el,
    destroy: shown.end(() => {
      destroyMaps();
      dropDay();
    }),
  };
}
