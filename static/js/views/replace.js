// Preemptive-replacement studies (POST /replace-studies): a lifetime run with the pack replaced
// whenever delta_b reaches each threshold; the lifetime cost per component and in total, with and
// without the forfeited remaining life of the packs taken out early, against the threshold.
import { api, apiList, ApiError } from '../api.js';
import { h, clear, fmt, badge, progressBar, duration, loading, columnFormat, when, routeParams, setRouteParams, whileShown } from '../ui.js';
import { downloadBar, serverCsv } from '../download.js';
import { etaTracker } from '../model.js';
import { executorSelect, slurmStatus } from '../slurm.js';
import { chart, emptyChart, COMPONENT, STRATEGY } from '../charts.js';
import { parseAxis } from './sweeps.js';

const POLL_MS = 1500;

export function replaceView() {
  const params = routeParams();
  const state = { studies: [], selected: params.get('id') || '', study: null, presets: null, currency: '' };
  const shown = whileShown();
  let charts = [];

  const list = h('div', { class: 'list', id: 'replace-list' }, loading('studies'));
  const etas = new Map(); // study id -> time-left estimator
  const head = h('div', { class: 'panel-head' }, h('h2', null, 'Lifetime cost against the replacement threshold'));
  const note = h('p', { class: 'muted', id: 'replace-meta' });
  const progress = h('div', { class: 'status', id: 'replace-progress' });
  const chartBody = h('div', { class: 'chart', id: 'chart-replace-total' });
  const compBody = h('div', { class: 'chart', id: 'chart-replace-components' });
  const table = h('div', { class: 'table-wrap' });
  const formBox = h('div', null, h('p', { class: 'muted' }, 'Loading presets…'));
  const el = h('section', { class: 'replace-view' },
    h('div', { class: 'pagehead' }, h('a', { href: '#/sweeps' }, '\u2190 Sweeps'), h('h1', null, 'Replacement studies'),
      h('span', { class: 'muted' }, 'does replacing a worn pack early ever pay? (thesis paper 3, figures 10–11)')),
    h('div', { class: 'layout-2' },
      h('div', null, formBox, h('h3', { class: 'sub-head' }, 'Studies'), list),
      h('div', { class: 'panel', id: 'replace-panel' }, head, progress, note, chartBody, compBody, table)));

  function sync() {
    const p = new URLSearchParams();
    if (state.selected) p.set('id', state.selected);
    setRouteParams('/replace', p);
  }

  function drawList() {
    if (!state.studies.length) { clear(list, h('div', { class: 'item muted' }, 'No studies yet.')); return; }
    clear(list, state.studies.map((s) => h('a', {
      href: `#/replace?id=${encodeURIComponent(s.id)}`, class: s.id === state.selected ? 'selected' : '', dataset: { id: s.id, status: s.status },
      onclick: (ev) => { ev.preventDefault(); select(s.id); },
    }, h('div', null, s.name || s.id, ' ', badge(s.status)),
    h('div', { class: 'sub' }, `${s.id} · ${(s.thresholds || []).length} thresholds · ${when(s.created_at)}`))));
  }

  function select(id) {
    state.selected = id;
    state.study = null;
    sync();
    drawList();
    loadStudy();
  }

  function destroyCharts() {
    for (const u of charts) u.phevDestroy();
    charts = [];
  }

  function drawStudy() {
    destroyCharts();
    const s = state.study;
    clear(progress);
    clear(table);
    if (!s) {
      note.textContent = '';
      emptyChart(chartBody, 'Launch a study, or pick one from the list.');
      clear(compBody);
      return;
    }
    const base = s.base || {};
    const inputs = base.inputs || {};
    note.textContent = [s.name || s.id, s.id, inputs.vehicle ? `vehicle ${inputs.vehicle}` : null,
      inputs.cycle ? `cycle ${inputs.cycle}` : inputs.bank ? `bank ${inputs.bank}` : null, base.strategy ? `strategy ${base.strategy}` : null,
      s.horizon_days ? `horizon ${fmt(s.horizon_days, 0)} days` : 'horizon: twice the pack life',
      s.compute_s ? `computed in ${fmt(s.compute_s, 1)} s` : null].filter(Boolean).join(' · ');
    if (base.prices && base.prices.currency) state.currency = base.prices.currency;
    if (s.status === 'queued' || s.status === 'running') {
      if (!etas.has(s.id)) etas.set(s.id, etaTracker());
      const left = etas.get(s.id)(s.rows_done || 0, s.rows_total || 0);
      progress.append(progressBar(s.progress || 0), h('span', null, `${s.status}: ${s.rows_done || 0} of ${s.rows_total || 0} thresholds`
        + (s.workers > 0 ? ` by ${s.workers} worker${s.workers > 1 ? 's' : ''}` : '')),
      h('span', { class: 'muted' }, left === null ? 'estimating the time left…' : `about ${duration(left) || '0 s'} left`));
    } else if (s.status === 'failed') progress.append(h('span', { class: 'error-text' }, `failed: ${s.error || 'no message'}`));
    const onSlurm = slurmStatus(s);
    if (onSlurm) progress.append(onSlurm);
    const rows = (s.rows || []).slice().sort((a, b) => a.threshold - b.threshold);
    if (!rows.length) { emptyChart(chartBody, 'No threshold computed yet.'); clear(compBody); return; }
    clear(chartBody);
    clear(compBody);
    const cur = state.currency || 'money';
    const x = rows.map((r) => r.threshold);
    const url = `/replace-studies/${encodeURIComponent(s.id)}`;
    const src = { sources: [url], csv: () => [serverCsv(url, 'rows')] };
    charts.push(chart(chartBody, {
      name: 'replace-total', height: 260, ...src, x: { label: 'replace the pack at δ_b (–)' }, y: { label: `lifetime cost (${cur})` },
      series: [
        { label: 'total with forfeited life', color: '#c92a2a', width: 2, points: true, digits: 0 },
        { label: 'total without forfeited life', color: COMPONENT.total.color, width: 2, points: true, digits: 0 },
        { label: 'forfeited pack life', color: COMPONENT.replacement.color, width: 1.5, dash: [5, 3], points: true, digits: 0 },
      ],
      data: [x, rows.map((r) => r.total_with_forfeit), rows.map((r) => r.total_without_forfeit), rows.map((r) => r.cost_forfeit)],
    }));
    const comps = ['h2', 'battery', 'grid', 'fc'].filter((k) => rows.some((r) => (r[`cost_${k}`] || 0) > 0));
    charts.push(chart(compBody, {
      name: 'replace-components', height: 200, ...src, x: { label: 'replace the pack at δ_b (–)' }, y: { label: `lifetime cost (${cur})` },
      series: comps.map((k) => ({ label: COMPONENT[k].label, color: COMPONENT[k].color, width: 2, points: true, digits: 0 })),
      data: [x, ...comps.map((k) => rows.map((r) => r[`cost_${k}`]))],
    }));
    const best = (k) => rows.reduce((b, r) => (r[k] < b[k] ? r : b), rows[0]);
    const bw = best('total_with_forfeit');
    const bo = best('total_without_forfeit');
    const money = columnFormat('money');
    table.append(h('div', { class: 'panel-head' }, h('span', { class: 'spacer' }), downloadBar({ name: 'replace-study', sources: [url], csv: src.csv() })),
      h('table', { class: 'grid compact', id: 'replace-table' },
      h('thead', null, h('tr', null, ['δ_b at replacement', 'days', 'packs replaced', 'hydrogen', 'battery', 'grid', 'fuel cell',
        'forfeited life', 'total without', 'total with'].map((t, i) => h('th', { class: i ? 'num' : '' }, t)))),
      h('tbody', null, rows.map((r) => h('tr', null,
        h('td', null, fmt(r.threshold, 2)), h('td', { class: 'num' }, fmt(r.days, 0)), h('td', { class: 'num' }, fmt(r.replacements, 0)),
        ['cost_h2', 'cost_battery', 'cost_grid', 'cost_fc', 'cost_forfeit'].map((k) => h('td', { class: 'num' }, money(r[k]))),
        h('td', { class: `num${r === bo ? ' best' : ''}` }, money(r.total_without_forfeit)),
        h('td', { class: `num${r === bw ? ' best' : ''}` }, money(r.total_with_forfeit)))))),
    h('p', { class: 'hint' }, `Cheapest: δ_b ${fmt(bo.threshold, 2)} without the forfeited life, δ_b ${fmt(bw.threshold, 2)} once it is charged`
      + ` (${cur}). The thesis found early replacement never pays once the forfeited life is charged.`));
  }

  async function loadStudy() {
    shown.cancel('poll');
    const id = state.selected;
    if (!id) { drawStudy(); return; }
    try {
      const s = await api(`/replace-studies/${encodeURIComponent(id)}`);
      if (!shown.alive || id !== state.selected) return;
      state.study = s;
      drawStudy();
      const i = state.studies.findIndex((x) => x.id === s.id);
      if (i >= 0 && state.studies[i].status !== s.status) { state.studies[i] = { ...state.studies[i], status: s.status }; drawList(); }
      if (s.status === 'queued' || s.status === 'running') shown.later('poll', loadStudy, POLL_MS);
      else el.dataset.ready = '1';
    } catch (e) {
      if (!shown.alive) return;
      state.study = null;
      drawStudy();
      emptyChart(chartBody, e instanceof ApiError && e.status === 404 ? `No study ${id}.` : `Cannot load ${id}: ${e.message}`);
    }
  }

  async function loadList() {
    try {
      state.studies = await apiList('/replace-studies');
    } catch (e) {
      state.studies = [];
      clear(list, h('div', { class: 'item error-text' }, `Cannot list studies: ${e.message}`));
      return;
    }
    if (!shown.alive) return;
    if (!state.selected && state.studies.length) { state.selected = state.studies[0].id; sync(); }
    drawList();
  }

  Promise.all([api('/presets'), apiList('/vehicles').catch(() => []), apiList('/cycles').catch(() => [])]).then(([presets, vehicles, cycles]) => {
    if (!shown.alive) return;
    state.presets = presets;
    const ps = (presets.prices || []).find((p) => p.name === 'default');
    state.currency = (ps && ps.prices && ps.prices.currency) || '';
    clear(formBox, studyForm(presets, vehicles, cycles, (s) => { state.studies.unshift(s); select(s.id); }));
  }).catch((e) => { if (shown.alive) clear(formBox, h('p', { class: 'error-text' }, `Cannot load the presets: ${e.message}`)); });
  loadList().then(loadStudy);
  return { el, destroy: shown.end(destroyCharts) };
}

function studyForm(presets, vehicles, cycles, onCreated) {
  const option = (v, l) => h('option', { value: v }, l);
  const vehicle = h('select', { id: 'rps-vehicle' },
    (presets.vehicles || []).map((v) => option(v.name, v.name)), vehicles.map((v) => option(v.id, `${v.name} (${v.id})`)));
  const srcSel = h('select', { id: 'rps-source' },
    h('optgroup', { label: 'cycles' }, (presets.cycles || []).map((c) => option(`cycle:${c.id || c.name}`, c.name || c.id)),
      cycles.filter((c) => !c.builtin).map((c) => option(`cycle:${c.id}`, `${c.name} (${c.id})`))),
    h('optgroup', { label: 'banks' }, (presets.banks || []).map((b) => option(`bank:${b.name}`, b.name))));
  const strategy = h('select', { id: 'rps-strategy' }, (presets.strategies || []).filter((s) => s !== 'schedule')
    .map((s) => option(s, STRATEGY[s] ? `${s} — ${STRATEGY[s].label}` : s)));
  strategy.value = 'cdcs';
  const thresholds = h('input', { type: 'text', id: 'rps-thresholds', value: '0.5:0.95:0.05', size: 18 });
  const horizon = h('input', { type: 'number', id: 'rps-horizon_days', min: 0, step: 1, placeholder: '2 × life' });
  const executor = executorSelect(presets, 'rps-executor');
  const errs = {};
  const row = (label, ptr, c) => {
    errs[ptr] = h('div', { class: 'error', 'data-error-for': ptr, hidden: true });
    return h('div', { class: 'field', 'data-pointer': ptr }, h('label', { class: 'label', for: c.id }, label), c, errs[ptr]);
  };
  const formError = h('div', { class: 'form-error', id: 'rps-form-error' });
  const submit = h('button', { class: 'primary', type: 'submit', id: 'rps-submit' }, 'Run study');
  const form = h('form', { class: 'compact-form', id: 'rps-form', novalidate: true },
    h('fieldset', null, h('legend', null, 'New study'),
      row('vehicle', '/vehicle', vehicle), row('drive', '/cycle', srcSel), row('strategy', '/strategy', strategy),
      row('thresholds δ_b', '/thresholds', thresholds), row('horizon (days)', '/horizon_days', horizon),
      executor ? row('compute on', '/executor', executor) : null,
      formError, h('div', { class: 'form-actions' }, submit)));
  if ((presets.vehicles || []).some((v) => v.name === 'sedan-lfp')) vehicle.value = 'sedan-lfp';
  if ((presets.banks || []).some((b) => b.name === 'hwfet-161')) srcSel.value = 'bank:hwfet-161';
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    for (const e of Object.values(errs)) { e.hidden = true; e.textContent = ''; }
    formError.textContent = '';
    const [kind, src] = srcSel.value.split(/:(.*)/s);
    const body = { vehicle: vehicle.value, [kind]: src, strategy: strategy.value };
    const t = parseAxis(thresholds.value);
    if (t !== null) body.thresholds = t;
    if (horizon.value.trim()) body.horizon_days = Number(horizon.value);
    if (executor) body.executor = executor.value;
    submit.disabled = true;
    try {
      onCreated(await api('/replace-studies', { method: 'POST', body }));
    } catch (e) {
      let ptr = e.pointer || '';
      if (ptr === '/bank') ptr = '/cycle';
      const hit = Object.keys(errs).find((p) => ptr === p || ptr.startsWith(`${p}/`));
      if (hit) { errs[hit].textContent = e.message; errs[hit].hidden = false; } else formError.textContent = `${ptr ? `${ptr}: ` : ''}${e.message}`;
    } finally {
      submit.disabled = false;
    }
  });
  return form;
}
