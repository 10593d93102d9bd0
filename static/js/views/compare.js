// Compare: pick runs (the team's and other teams' shared ones), the lifetime table with ratios
// against a chosen baseline (GET /compare: thesis tables 6 and 7), and overlaid degradation and
// cost curves (one days request per run, limited to the plotted fields).
import { api, apiList, fetchDays } from '../api.js';
import { h, clear, add, fmt, money, ratio, badge, routeParams, setRouteParams } from '../ui.js';
import { chart, emptyChart, runStyles, movingAverage, cumulative, STRATEGY } from '../charts.js';
import { isMine, runTeam, runVehicle, runSource, currencyOf } from '../model.js';

const FIELDS = ['delta_b', 'delta_fc', 'cost_total', 'cost_replacement'];
const KEYS = ['h2', 'battery', 'grid', 'fc', 'total'];
const KEY_LABEL = { h2: 'H2', battery: 'battery', grid: 'grid', fc: 'fuel cell', total: 'total' };

export function compareView() {
  const params = routeParams();
  const state = {
    runs: [],
    picked: (params.get('runs') || '').split(',').filter(Boolean),
    baseline: params.get('baseline') || '',
    ma: Number(params.get('ma')) || 30,
    q: '',
    days: new Map(), // run id -> columns
    table: null,
    currency: null, // of the baseline's prices, once known
  };
  let alive = true;
  let charts = [];
  const ctrl = new AbortController();

  const picker = h('div', { class: 'picker', id: 'compare-picker' });
  const search = h('input', { type: 'search', placeholder: 'filter runs', style: { width: '100%' },
    oninput: () => { state.q = search.value.toLowerCase(); drawPicker(); } });
  const baseSel = h('select', { id: 'baseline', onchange: () => { state.baseline = baseSel.value; sync(); loadTable(); } });
  const maSel = h('select', { onchange: () => { state.ma = Number(maSel.value); sync(); drawCharts(); } },
    [7, 30, 90, 180].map((n) => h('option', { value: n }, `${n}-day average`)));
  maSel.value = String(state.ma);
  const tableBox = h('div', { id: 'compare-table' });
  const panels = {
    batt: panel('Battery degradation', 'cmp-battery'),
    fc: panel('Fuel-cell degradation', 'cmp-fuelcell'),
    cost: panel('Daily cost, moving average', 'cmp-daily-cost', maSel),
    cum: panel('Cumulative cost', 'cmp-cumulative'),
  };
  const right = h('div', null,
    h('div', { class: 'pagehead' }, h('h1', null, 'Compare runs'), h('span', { class: 'spacer' }),
      h('label', null, 'baseline ', baseSel)),
    tableBox,
    h('div', { class: 'charts', style: { marginTop: '10px' } }, Object.values(panels).map((p) => p.el)));
  const el = h('section', { class: 'compare-view layout-2' },
    h('div', null, h('div', { style: { marginBottom: '6px' } }, search), picker), right);

  function panel(name, key, ...controls) {
    const body = h('div', { class: 'chart', id: `chart-${key}` });
    return { body, el: h('div', { class: 'panel' }, h('div', { class: 'panel-head' }, h('h2', null, name), h('span', { class: 'spacer' }), controls), body) };
  }

  function sync() {
    const p = new URLSearchParams();
    if (state.picked.length) p.set('runs', state.picked.join(','));
    if (state.baseline && state.baseline !== state.picked[0]) p.set('baseline', state.baseline);
    if (state.ma !== 30) p.set('ma', state.ma);
    setRouteParams('/compare', p);
  }

  function runById(rid) { return state.runs.find((r) => r.id === rid); }

  function drawPicker() {
    clear(picker);
    const match = (r) => !state.q || [r.name, r.id, r.strategy, runTeam(r), runVehicle(r), runSource(r).name].join(' ').toLowerCase().includes(state.q);
    const groups = [
      ['This team', state.runs.filter((r) => isMine(r))],
      ['Shared by other teams', state.runs.filter((r) => !isMine(r))],
    ];
    for (const [title, list] of groups) {
      picker.append(h('h3', null, `${title} (${list.length})`));
      const shown = list.filter(match);
      if (!shown.length) picker.append(h('div', { class: 'row muted' }, 'none'));
      for (const r of shown) {
        const cb = h('input', { type: 'checkbox', checked: state.picked.includes(r.id), disabled: r.status !== 'done' && !state.picked.includes(r.id),
          'aria-label': `compare ${r.name}`, dataset: { run: r.id },
          onchange: () => {
            if (cb.checked) state.picked.push(r.id); else state.picked = state.picked.filter((x) => x !== r.id);
            if (!state.picked.includes(state.baseline)) state.baseline = state.picked[0] || '';
            sync(); refresh();
          } });
        picker.append(h('label', { class: 'row', title: r.status !== 'done' ? 'only finished runs can be compared' : '' }, cb,
          h('span', { class: 'swatch', style: { background: (STRATEGY[r.strategy] || {}).color || '#495057' } }),
          h('span', { class: 'grow' }, r.name, h('div', { class: 'sub' }, `${r.strategy} · ${runSource(r).name} · ${isMine(r) ? '' : `${runTeam(r)} · `}${r.summary ? `${r.summary.days} d` : r.status}`)),
          r.status !== 'done' ? badge(r.status) : null));
      }
    }
  }

  function drawBaseline() {
    clear(baseSel, state.picked.map((rid) => {
      const r = runById(rid);
      return h('option', { value: rid }, r ? `${r.name} (${r.strategy})` : rid);
    }));
    if (state.baseline) baseSel.value = state.baseline;
    baseSel.disabled = state.picked.length < 2;
  }

  /** Rows of the API's comparison, in the order picked. */
  function tableRows(res) {
    const list = res.runs || res.items || res.strategies || [];
    return list;
  }

  function drawTable() {
    clear(tableBox);
    const res = state.table;
    if (!state.picked.length) {
      tableBox.append(h('div', { class: 'empty-state' }, 'Pick finished runs on the left (yours, or other teams\u2019 shared runs) to compare them.'));
      return;
    }
    if (!res) { tableBox.append(h('p', { class: 'muted' }, 'loading…')); return; }
    if (res.error) { tableBox.append(h('p', { class: 'error-text' }, res.error)); return; }
    const rows = tableRows(res);
    const base = res.baseline && typeof res.baseline === 'object' ? res.baseline.id : res.baseline;
    const styles = runStyles(rows.map((r) => ({ strategy: r.strategy })));
    const cur = state.currency ? ` in ${state.currency}` : '';
    const costOf = (r, k) => {
      const c = r.summary || r;
      if (k === 'battery') return c.cost_battery !== undefined ? c.cost_battery + (c.cost_replacement || 0) : c.battery;
      return c[`cost_${k}`] ?? c[k];
    };
    const t6 = h('table', { class: 'grid compact', id: 'table-lifetime' },
      h('thead', null,
        h('tr', null, h('th', null, 'run'), h('th', null, 'team'), h('th', null, 'strategy'), h('th', { class: 'num' }, 'days'), h('th', null, 'end of life'),
          KEYS.map((k) => h('th', { class: 'num' }, KEY_LABEL[k])), h('th', { class: 'num' }, 'total / baseline'),
          h('th', { class: 'num', title: 'days on which the trace could not be fully driven' }, 'infeasible d'))),
      h('tbody', null, rows.map((r, i) => h('tr', { class: r.id === base ? 'baseline' : '', dataset: { run: r.id } },
        h('td', null, h('span', { class: 'swatch', style: { background: styles[i].color } }), h('a', { href: `#/runs/${encodeURIComponent(r.id)}` }, r.name || r.id),
          r.id === base ? h('span', { class: 'muted' }, ' (baseline)') : null),
        h('td', null, runTeam(r)),
        h('td', null, r.strategy),
        h('td', { class: 'num', dataset: { key: 'days' } }, fmt(daysOf(r), 0)),
        h('td', null, r.eol_reason || (r.summary && r.summary.eol_reason) || '–'),
        KEYS.map((k) => h('td', { class: 'num', dataset: { key: k } }, money(costOf(r, k)))),
        ratioCell(r.relative_total && r.relative_total.total, 'relative_total'),
        infeasibleCell(r)))));
    const t7rows = rows.filter((r) => r.id !== base);
    const baseRow = rows.find((r) => r.id === base);
    const t7 = h('table', { class: 'grid compact', id: 'table-same-day' },
      h('thead', null, h('tr', null, h('th', null, 'run'), h('th', null, 'strategy'), h('th', { class: 'num' }, 'at day'),
        KEYS.map((k) => h('th', { class: 'num' }, KEY_LABEL[k])))),
      h('tbody', null, t7rows.map((r) => h('tr', { dataset: { run: r.id } },
        h('td', null, r.name || r.id), h('td', null, r.strategy), h('td', { class: 'num' }, fmt(daysOf(r), 0)),
        KEYS.map((k) => ratioCell(r.relative_same_day ? r.relative_same_day[k] : null, `same_day_${k}`))))));
    const offTrace = rows.filter((r) => infeasibleDays(r) > 0);
    add(tableBox,
      h('div', { class: 'panel' },
        h('div', { class: 'panel-head' }, h('h2', null, 'Lifetime cost at each run\u2019s own end of life'), h('span', { class: 'note' }, `thesis table 6; costs${cur}; battery includes pack replacements`)),
        h('div', { class: 'table-wrap' }, t6),
        offTrace.length ? h('p', { class: 'warn-text', id: 'trace-not-followed' },
          `${offTrace.map((r) => r.name || r.id).join(', ')} did not follow the trace (on ${offTrace.map((r) => fmt(infeasibleDays(r), 0)).join(', ')} days): `
          + 'the demand it could not deliver is missing from its costs, so it is not comparable; run it with fallback_cs to drive the whole trace.') : null),
      t7rows.length ? h('div', { class: 'panel', style: { marginTop: '10px' } },
        h('div', { class: 'panel-head' }, h('h2', null, `Each run at its end-of-life day relative to ${baseRow ? baseRow.name : 'the baseline'} on that same day`),
          h('span', { class: 'note' }, 'thesis table 7; below 1: cheaper than the baseline by then; n/a: the baseline ended earlier')),
        h('div', { class: 'table-wrap' }, t7)) : null);
  }

  function infeasibleDays(r) { return r.summary ? r.summary.infeasible_days : r.infeasible_days; }

  function infeasibleCell(r) {
    const n = infeasibleDays(r);
    return h('td', { class: n > 0 ? 'num warn-text' : 'num', dataset: { key: 'infeasible_days' } },
      n > 0 ? `${fmt(n, 0)}: trace not followed` : fmt(n, 0));
  }

  function ratioCell(v, key) {
    const cls = v === null || v === undefined ? 'num' : `num ${v < 0.9995 ? 'ratio-better' : v > 1.0005 ? 'ratio-worse' : ''}`;
    return h('td', { class: cls, dataset: { key } }, v === null || v === undefined ? 'n/a' : ratio(v));
  }

  function destroyCharts() {
    for (const u of charts) u.phevDestroy();
    charts = [];
  }

  function drawCharts() {
    destroyCharts();
    const runs = state.picked.map(runById).filter(Boolean).filter((r) => state.days.has(r.id));
    if (!runs.length) {
      for (const p of Object.values(panels)) emptyChart(p.body, state.picked.length ? 'loading…' : 'No run picked.');
      return;
    }
    for (const p of Object.values(panels)) clear(p.body);
    const n = Math.max(...runs.map((r) => state.days.get(r.id).day.length));
    const x = Array.from({ length: n }, (_, i) => i + 1);
    const pad = (a) => (a.length >= n ? a : a.concat(new Array(n - a.length).fill(null)));
    const styles = runStyles(runs);
    const label = (r) => `${r.name}${isMine(r) ? '' : ` (${runTeam(r)})`}`;
    const ser = (digits) => runs.map((r, i) => ({ label: label(r), color: styles[i].color, dash: styles[i].dash, width: 1.75, digits }));
    const col = (k, f = (a) => a) => runs.map((r) => pad(f(state.days.get(r.id)[k])));
    const group = 'compare';
    charts.push(chart(panels.batt.body, { name: 'cmp-battery', group, x: { label: 'day' }, y: { label: 'battery δ_b (–)', min: 0 }, series: ser(3), data: [x, ...col('delta_b')] }));
    charts.push(chart(panels.fc.body, { name: 'cmp-fuelcell', group, x: { label: 'day' }, y: { label: 'fuel-cell δ_fc (–)', min: 0 }, series: ser(3), data: [x, ...col('delta_fc')] }));
    const running = (r) => {
      const d = state.days.get(r.id);
      return movingAverage(d.cost_total.map((t, i) => (t ?? 0) - (d.cost_replacement[i] ?? 0)), state.ma);
    };
    const cur = state.currency || 'money';
    charts.push(chart(panels.cost.body, { name: 'cmp-daily-cost', group, x: { label: 'day' }, y: { label: `daily cost (${cur}/day)` },
      series: ser(2), data: [x, ...runs.map((r) => pad(running(r)))] }));
    charts.push(chart(panels.cum.body, { name: 'cmp-cumulative', group, x: { label: 'day' }, y: { label: `cumulative cost (${cur})`, min: 0 },
      series: ser(0), data: [x, ...col('cost_total', cumulative)] }));
  }

  let tableReq = 0;
  async function loadTable() {
    const mine = ++tableReq;
    if (!state.picked.length) { state.table = null; drawTable(); return; }
    state.table = null;
    drawTable();
    try {
      const base = state.baseline || state.picked[0];
      const [res, snap] = await Promise.all([
        api('/compare', { query: { runs: state.picked.join(','), baseline: base }, signal: ctrl.signal }),
        state.currency === null ? api(`/runs/${encodeURIComponent(base)}`, { query: { snapshot: 1 }, signal: ctrl.signal }).catch(() => null) : null,
      ]);
      if (!alive || mine !== tableReq) return;
      if (snap) state.currency = currencyOf(snap, null);
      state.table = res;
      if (snap && charts.length) drawCharts();
    } catch (e) {
      if (!alive || e.name === 'AbortError' || mine !== tableReq) return;
      state.table = { error: `Cannot compare: ${e.message}${e.parameter ? ` (${e.parameter})` : ''}` };
    }
    drawTable();
  }

  async function loadDays() {
    const need = state.picked.filter((rid) => !state.days.has(rid));
    await Promise.all(need.map(async (rid) => {
      try { state.days.set(rid, await fetchDays(rid, FIELDS, 1, null, ctrl.signal)); } catch (e) { if (e.name !== 'AbortError') console.warn(`days of ${rid}: ${e.message}`); }
    }));
    if (alive) drawCharts();
  }

  function refresh() {
    drawPicker();
    drawBaseline();
    loadTable();
    loadDays();
  }

  (async () => {
    try {
      state.runs = await apiList('/runs');
    } catch (e) {
      if (!alive) return;
      picker.append(h('p', { class: 'error-text' }, `Cannot list runs: ${e.message}`));
      return;
    }
    if (!alive) return;
    // runs named in the address that the list did not return (e.g. beyond the first pages)
    for (const rid of state.picked) {
      if (!runById(rid)) {
        try { state.runs.push(await api(`/runs/${encodeURIComponent(rid)}`)); } catch { state.picked = state.picked.filter((x) => x !== rid); }
      }
    }
    if (!state.picked.includes(state.baseline)) state.baseline = state.picked[0] || '';
    refresh();
  })();

  return { el, destroy() { alive = false; ctrl.abort(); destroyCharts(); } };
}

function daysOf(r) {
  return r.summary && typeof r.summary.days === 'number' ? r.summary.days : r.days_done ?? r.days;
}
