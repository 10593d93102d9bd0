// Sweeps: the team's price-sensitivity sweeps with live progress (GET /sweeps), and the form that
// launches one (POST /sweeps): a base run (vehicle, prices, cycle or bank, DP settings), the
// strategies, axes over prices and component sizes (ranges start:stop:step or lists), the horizon
// and optional battery:H2 ratio bounds; the API's validation errors are shown at their fields.
import { api, apiList } from '../api.js';
import { h, clear, fmt, badge, progressBar, duration, loading, when, actionButton as uiActionButton, whileShown } from '../ui.js';
import { etaTracker } from '../model.js';
import { STRATEGY, strategyColor } from '../charts.js';
import { field, formInputs, numberOf, postForm } from '../form.js';
import { executorSelect } from '../slurm.js';
import { dpParam } from '../params.js';

const POLL_ACTIVE_MS = 1500;
const POLL_IDLE_MS = 15000;

/** The sweepable axes (API keys), with their labels and units (currency filled in later). */
export const AXES = [
  { key: 'h2', label: 'hydrogen price', unit: '$/kg', money: true, per: 'kg', hint: 'e.g. 1:10:0.5 or 2.88, 5, 8' },
  { key: 'battery', label: 'battery price', unit: '$/kWh', money: true, per: 'kWh', hint: 'pack price per kWh, e.g. 100:3000:100' },
  { key: 'grid', label: 'grid price', unit: '$/kWh', money: true, per: 'kWh', hint: 'e.g. 0.10, 0.12' },
  { key: 'fc', label: 'fuel-cell price', unit: '$/kW', money: true, per: 'kW', hint: 'stack price per rated kW' },
  { key: 'cells_parallel', label: 'cells in parallel', unit: 'cells', hint: 'battery size: whole numbers, e.g. 1:4:1' },
  { key: 'fc_power_kw', label: 'fuel-cell rated power', unit: 'kW', hint: 'stack size, e.g. 2:8:2' },
  { key: 'bank_seed', label: 'bank seed', unit: '', hint: 'a cycle bank only: each cell drives the bank regenerated with this seed, e.g. 1:100:1' },
];

export function axisInfo(key) {
  return AXES.find((a) => a.key === key) || { key, label: key, unit: '' };
}

/** "h2 price (CAD/kg)" with the sweep's currency. */
export function axisLabel(key, currency) {
  const a = axisInfo(key);
  const unit = a.money ? `${currency || 'money'}/${a.per}` : a.unit;
  return unit ? `${a.label} (${unit})` : a.label;
}

export function sweepsView() {
  const state = { sweeps: [], error: null, loaded: false };
  const etas = new Map(); // sweep id -> time-left estimator
  const shown = whileShown();
  const count = h('span', { class: 'muted' });
  const tbody = h('tbody');
  const msg = h('div');
  const el = h('section', { class: 'sweeps-view' },
    h('div', { class: 'pagehead' }, h('h1', null, 'Sweeps'), count,
      h('span', { class: 'muted' }, 'optimised days or lifetimes over grids of prices and component sizes'),
      h('span', { class: 'spacer' }), h('a', { class: 'button', href: '#/replace', id: 'replace-studies' }, 'Replacement studies'),
      h('a', { class: 'button primary', href: '#/sweeps/new', id: 'new-sweep' }, 'New sweep')),
    msg,
    h('table', { class: 'grid', id: 'sweeps-table' },
      h('thead', null, h('tr', null,
        h('th', null, 'name'), h('th', { class: 'base-col' }, 'base run'), h('th', null, 'strategies'),
        h('th', null, 'axes'), h('th', null, 'horizon'), h('th', null, 'status'), h('th', { class: 'num' }, 'cells'),
        h('th', null, 'created'), h('th', null, ''))),
      tbody));

  function draw() {
    count.textContent = state.loaded ? `${state.sweeps.length}` : 'loading…';
    clear(msg);
    if (!state.loaded) msg.append(loading('sweeps'));
    else if (state.error) msg.append(h('p', { class: 'error-text' }, `Cannot list sweeps: ${state.error}`));
    else if (state.loaded && !state.sweeps.length) {
      msg.append(h('div', { class: 'empty-state' }, 'No sweeps yet. ', h('a', { href: '#/sweeps/new' }, 'Launch one'), '.'));
    }
    clear(tbody, state.sweeps.map(row));
    // the base run's vehicle and drive, when the service reports them
    const base = state.sweeps.some((s) => sweepVehicle(s) || sweepSource(s).name);
    for (const c of el.querySelectorAll('.base-col')) c.hidden = !base;
  }

  function row(s) {
    const status = h('span', { class: 'status' }, badge(s.status));
    if (isActiveSweep(s)) {
      if (!etas.has(s.id)) etas.set(s.id, etaTracker());
      const left = etas.get(s.id)(s.cells_done || 0, s.cells_total || 0);
      status.append(progressBar(sweepProgress(s)), h('span', { class: 'muted' }, `${fmt(100 * sweepProgress(s), 0)} %${left === null ? '' : ` · ${duration(left) || '0 s'} left`}`));
    }
    else if (s.status === 'failed' && s.error) status.append(h('span', { class: 'error-text', title: s.error }, s.error.slice(0, 60)));
    if (s.executor === 'slurm') status.append(h('span', { class: 'chip executor', title: 'computed as Slurm job arrays' }, 'slurm'));
    const href = `#/sweeps/${encodeURIComponent(s.id)}`;
    const src = sweepSource(s);
    const actions = h('td', { class: 'actions' }, h('a', { class: 'button small', href }, 'Open'));
    if (isActiveSweep(s)) actions.append(actionButton('Cancel', () => api(`/sweeps/${s.id}/cancel`, { method: 'POST' })));
    else actions.append(actionButton('Delete', () => api(`/sweeps/${s.id}`, { method: 'DELETE' }), true));
    return h('tr', { dataset: { id: s.id, status: s.status } },
      h('td', null, h('a', { href }, s.name || s.id), s.name ? h('div', { class: 'muted mono' }, s.id) : null),
      h('td', { class: 'base-col' }, [sweepVehicle(s), src.name ? `${src.kind} ${src.name}` : ''].filter(Boolean).join(' · ') || '–'),
      h('td', null, (s.strategies || []).map((k) => h('span', { class: 'chip' },
        h('span', { class: 'swatch', style: { background: strategyColor(k) } }), k))),
      h('td', null, (s.axes || []).map((a) => `${a.name} × ${(a.values || []).length}`).join(', ')),
      h('td', null, s.horizon || 'day'),
      h('td', null, status),
      h('td', { class: 'num' }, `${fmt(s.cells_done ?? 0, 0)} / ${fmt(s.cells_total ?? 0, 0)}`),
      h('td', null, when(s.created_at)),
      actions);
  }

  function actionButton(label, act, confirmFirst) {
    return uiActionButton(label, act, { confirmFirst, onError: (e) => { state.error = e.message; }, done: refresh });
  }

  async function refresh() {
    shown.cancel('poll');
    try {
      state.sweeps = await apiList('/sweeps');
      state.error = null;
    } catch (e) {
      state.error = e.message;
    }
    state.loaded = true;
    if (!shown.alive) return;
    draw();
    shown.later('poll', refresh, state.sweeps.some(isActiveSweep) ? POLL_ACTIVE_MS : POLL_IDLE_MS);
  }

  draw();
  refresh();
  return { el, destroy: shown.end() };
}

export function isActiveSweep(s) {
  return s.status === 'queued' || s.status === 'running';
}

export function sweepProgress(s) {
  if (s.status === 'done') return 1;
  if (typeof s.progress === 'number') return s.progress;
  return s.cells_total ? (s.cells_done || 0) / s.cells_total : 0;
}

/** What the base run was named on: {vehicle, prices, cycle | bank} (null for old sweeps). */
function inputsOf(s) {
  return (s.base && s.base.inputs) || {};
}

const nameOf = (x) => (typeof x === 'string' ? x : (x && (x.name || x.id)) || '');

export function sweepVehicle(s) {
  return nameOf(inputsOf(s).vehicle);
}

export function sweepPrices(s) {
  return nameOf(inputsOf(s).prices);
}

export function sweepSource(s) {
  const i = inputsOf(s);
  const c = i.cycle;
  const b = i.bank;
  if (c) return { kind: 'cycle', name: nameOf(c) };
  if (b) return { kind: 'bank', name: nameOf(b) };
  return { kind: '', name: '' };
}

/* ------------------------------------------------------------------------------------------ */
/* New sweep                                                                                  */

export function newSweepView() {
  const el = h('section', { class: 'newsweep-view' },
    h('div', { class: 'pagehead' }, h('a', { href: '#/sweeps' }, '\u2190 Sweeps'), h('h1', null, 'New sweep'),
      h('span', { class: 'muted' }, 'every combination of the axes\u2019 values, for each strategy: one optimised day per cell (projected life = 1 / daily wear), or a full lifetime')));
  const body = h('div', null, h('p', { class: 'muted' }, 'Loading presets and the team\u2019s inputs…'));
  el.append(body);
  const shown = whileShown();
  formInputs().then((inputs) => {
    if (!shown.alive) return;
    clear(body, buildForm(inputs));
  }).catch((e) => {
    if (!shown.alive) return;
    clear(body, h('p', { class: 'error-text' }, `Cannot load the inputs: ${e.message}`));
  });
  return { el, destroy: shown.end() };
}

function num(id, opts = {}) {
  return h('input', { type: 'number', id, name: id, step: opts.step ?? 'any', placeholder: opts.placeholder ?? '', min: opts.min, max: opts.max });
}

const option = (value, label, extra = {}) => h('option', { value, ...extra }, label);

/**
 * "1:10:0.5" -> {start, stop, step}; "0.10, 0.12" -> [0.1, 0.12]; "" -> null. Text it cannot
 * read is passed on as it is, for the API to name.
 */
export function parseAxis(text) {
  const t = text.trim();
  if (!t) return null;
  const r = /^(-?[\d.eE+-]+)\s*:\s*(-?[\d.eE+-]+)\s*:\s*(-?[\d.eE+-]+)$/.exec(t);
  if (r) {
    const [start, stop, step] = r.slice(1).map(Number);
    if ([start, stop, step].every(Number.isFinite)) return { start, stop, step };
    return t;
  }
  const parts = t.split(/[\s,;]+/).filter(Boolean);
  const vals = parts.map(Number);
  return vals.every(Number.isFinite) ? vals : t;
}

/** How many values an axis text gives (null when unreadable). */
function axisCount(v) {
  if (v === null) return 0;
  if (Array.isArray(v)) return v.length;
  if (typeof v === 'object' && v.step > 0 && v.stop >= v.start) return Math.floor((v.stop - v.start) / v.step + 1e-9) + 1;
  return null;
}

function buildForm(ctx) {
  const { presets } = ctx;
  const builtinCycles = presets.cycles || [];
  const teamCycles = ctx.cycles.filter((c) => !c.builtin);
  const strategies = presets.strategies || Object.keys(STRATEGY);

  const name = h('input', { type: 'text', id: 'sweep-name', placeholder: 'optional', maxlength: 128, size: 40 });
  const vehicle = h('select', { id: 'sweep-vehicle' },
    h('optgroup', { label: 'presets' }, (presets.vehicles || []).map((v) => option(v.name, `${v.name} — ${v.description || ''}`))),
    ctx.vehicles.length ? h('optgroup', { label: 'team vehicles' }, ctx.vehicles.map((v) => option(v.id, `${v.name} (${v.id})`))) : null);
  const prices = h('select', { id: 'sweep-prices' },
    option('', 'the vehicle preset\u2019s prices'),
    h('optgroup', { label: 'presets' }, (presets.prices || []).map((p) => option(p.name, `${p.name} — ${p.description || ''}`))),
    ctx.prices.length ? h('optgroup', { label: 'team price sets' }, ctx.prices.map((p) => option(p.id, `${p.name} (${p.id})`))) : null);
  const srcCycle = h('input', { type: 'radio', name: 'sweep-source', value: 'cycle', id: 'sweep-src-cycle', checked: true });
  const srcBank = h('input', { type: 'radio', name: 'sweep-source', value: 'bank', id: 'sweep-src-bank' });
  const cycle = h('select', { id: 'sweep-cycle' },
    h('optgroup', { label: 'built-in' }, builtinCycles.map((c) => option(c.id || c.name, c.name || c.id))),
    teamCycles.length ? h('optgroup', { label: 'team cycles' }, teamCycles.map((c) => option(c.id, `${c.name} (${c.id})`))) : null);
  if (builtinCycles.some((c) => (c.id || c.name) === 'udds-lsv')) cycle.value = 'udds-lsv';
  const bank = h('select', { id: 'sweep-bank' },
    h('optgroup', { label: 'presets' }, (presets.banks || []).map((b) => option(b.name, `${b.name} — ${b.count} × ${fmt(b.target_km, 0)} km`))),
    ctx.banks.length ? h('optgroup', { label: 'team banks' }, ctx.banks.map((b) => option(b.id, `${b.name} (${b.id})`,
      { disabled: b.status && b.status !== 'done' }))) : null);
  vehicle.value = (presets.vehicles || []).some((v) => v.name === 'lsv-leadacid') ? 'lsv-leadacid' : vehicle.value;

  const stratBoxes = strategies.filter((s) => s !== 'schedule').map((s) => {
    const box = h('input', { type: 'checkbox', value: s, id: `sweep-strategy-${s}`, checked: s === 'ddp' });
    return h('label', { class: 'chip-check' }, box, h('span', { class: 'swatch', style: { background: strategyColor(s) } }),
      STRATEGY[s] ? STRATEGY[s].label : s);
  });
  const stratRow = h('div', { class: 'check-grid', id: 'sweep-strategies' }, stratBoxes);

  const axisInputs = {};
  const axisCounts = {};
  const defaultPrices = (presets.prices || []).find((p) => p.name === 'default') || (presets.prices || [])[0];
  const currency = (defaultPrices && defaultPrices.prices && defaultPrices.prices.currency) || '';
  const axisFields = AXES.map((a) => {
    axisInputs[a.key] = h('input', { type: 'text', id: `axis-${a.key}`, size: 24, placeholder: 'not swept', spellcheck: 'false' });
    axisCounts[a.key] = h('b', { class: 'axis-count' });
    const unit = a.money ? `${currency}/${a.per}` : a.unit;
    return field(`${a.label}${unit ? ` (${unit})` : ''}`, `/axes/${a.key}`, axisInputs[a.key], [axisCounts[a.key], a.hint]);
  });
  axisInputs.h2.value = '1:10:1';
  axisInputs.battery.value = '100:1000:100';
  const cellsNote = h('div', { class: 'hint', id: 'sweep-cells' });

  const horizon = h('select', { id: 'sweep-horizon' }, option('day', 'day: one optimised day per cell'),
    option('lifetime', 'lifetime: a full run per cell'));
  const maxDays = num('sweep-max_days', { min: 1, max: 20000, step: 1, placeholder: 'until end of life' });
  const maxDaysField = field('max days', '/max_days', maxDays, 'lifetime horizon only: 1–20000');

  // the DP limits and defaults the API serves (core/ddp.h)
  const dpSoc = dpParam(presets, 'soc_points'), dpU = dpParam(presets, 'u_points'), dpDs = dpParam(presets, 'decision_s');
  const dpNum = (id, p) => num(id, { min: p.min, max: p.max, step: 1, placeholder: p.def !== undefined ? String(p.def) : '' });
  const soc = dpNum('sweep-dp-soc_points', dpSoc);
  const up = dpNum('sweep-dp-u_points', dpU);
  const ds = dpNum('sweep-dp-decision_s', dpDs);

  const boundsOn = h('input', { type: 'checkbox', id: 'sweep-bounds' });
  const ratioLo = num('sweep-ratio_lo', { min: 0, step: 'any', placeholder: '50' });
  const ratioHi = num('sweep-ratio_hi', { min: 0, step: 'any', placeholder: '5000' });
  const ratioFields = [
    field('ratio from', '/bounds/ratio_lo', ratioLo, 'lowest battery:H2 pack-price ratio searched'),
    field('ratio to', '/bounds/ratio_hi', ratioHi, 'highest ratio searched'),
  ];

  const executor = executorSelect(presets, 'sweep-executor');
  const formError = h('div', { class: 'form-error', id: 'sweep-form-error', role: 'alert' });
  const submit = h('button', { class: 'primary', type: 'submit', id: 'sweep-submit' }, 'Launch sweep');
  const status = h('span', { class: 'muted' });
  const cycleField = field('cycle', '/cycle', cycle);
  const bankField = field('bank', '/bank', bank, 'a Markov bank: each day drives one of its cycles');

  const form = h('form', { class: 'run', id: 'sweep-form', novalidate: true },
    h('fieldset', null, h('legend', null, 'Base run'),
      field('name', '/name', name),
      field('vehicle', '/vehicle', vehicle),
      field('prices', '/prices', prices, 'the prices of every axis not swept'),
      h('div', { class: 'field' }, h('span', { class: 'label' }, 'drive'),
        h('div', { class: 'radio-row' }, h('label', null, srcCycle, 'one cycle'), h('label', null, srcBank, 'a cycle bank'))),
      cycleField, bankField,
      field('horizon', '/horizon', horizon), maxDaysField),
    h('fieldset', null, h('legend', null, 'Axes'),
      h('p', { class: 'hint' }, 'A range ', h('code', null, 'start:stop:step'), ' (stop included) or a list ', h('code', null, '0.10, 0.12'),
        '; empty keeps the base value. Axes are ordered as listed.'),
      axisFields, cellsNote),
    h('div', { class: 'col' },
      h('fieldset', null, h('legend', null, 'Strategies'),
        field('strategies', '/strategies', stratRow, 'up to 6; each is solved in every cell'),
        field('SOC grid points', '/dp/soc_points', soc, `DP: ${dpSoc.hint || ''}`),
        field('command levels', '/dp/u_points', up, `DP: ${dpU.hint || ''}`),
        field('decision interval (s)', '/dp/decision_s', ds, `DP: ${dpDs.hint || ''}`)),
      h('fieldset', null, h('legend', null, 'Cost-ratio bounds'),
        field('bounds', '/bounds', h('label', null, boundsOn, 'search the ratios'),
          'per grid price, the battery:H2 pack-price ratios where ddp starts using the fuel cell and stops discharging the battery (bisection); pack price = battery price × pack kWh'),
        ratioFields),
      executor ? h('fieldset', null, h('legend', null, 'Computing'),
        field('compute on', '/executor', executor, 'Slurm: the cells as job arrays on the cluster, imported as they finish')) : null),
    formError,
    h('div', { class: 'form-actions' }, submit, status));

  function update() {
    cycleField.hidden = srcBank.checked;
    bankField.hidden = !srcBank.checked;
    maxDaysField.hidden = horizon.value !== 'lifetime';
    for (const f of ratioFields) f.hidden = !boundsOn.checked;
    let cells = 1;
    let known = true;
    for (const a of AXES) {
      const n = axisCount(parseAxis(axisInputs[a.key].value));
      axisCounts[a.key].textContent = n ? `${fmt(n, 0)} value${n === 1 ? '' : 's'} · ` : '';
      if (n === null) known = false; else if (n) cells *= n;
    }
    const ns = selectedStrategies().length;
    cellsNote.textContent = known ? `${fmt(cells, 0)} cells × ${ns} strateg${ns === 1 ? 'y' : 'ies'} = ${fmt(cells * ns, 0)} solves` : '';
  }
  function selectedStrategies() {
    return [...stratRow.querySelectorAll('input[type=checkbox]')].filter((b) => b.checked).map((b) => b.value);
  }
  form.addEventListener('input', update);
  form.addEventListener('change', update);
  update();

  function body() {
    const b = {};
    if (name.value.trim()) b.name = name.value.trim();
    b.vehicle = vehicle.value;
    if (prices.value) b.prices = prices.value;
    if (srcBank.checked) b.bank = bank.value; else b.cycle = cycle.value;
    b.strategies = selectedStrategies();
    b.axes = {};
    for (const a of AXES) {
      const v = parseAxis(axisInputs[a.key].value);
      if (v !== null) b.axes[a.key] = v;
    }
    b.horizon = horizon.value;
    if (horizon.value === 'lifetime' && maxDays.value.trim()) b.max_days = numberOf(maxDays);
    const dp = {};
    if (soc.value.trim()) dp.soc_points = numberOf(soc);
    if (up.value.trim()) dp.u_points = numberOf(up);
    if (ds.value.trim()) dp.decision_s = numberOf(ds);
    if (Object.keys(dp).length) b.dp = dp;
    if (executor) b.executor = executor.value;
    if (boundsOn.checked) {
      b.bounds = {};
      if (ratioLo.value.trim()) b.bounds.ratio_lo = numberOf(ratioLo);
      if (ratioHi.value.trim()) b.bounds.ratio_hi = numberOf(ratioHi);
    }
    return b;
  }

  postForm(form, {
    path: '/sweeps', body, submit, status, formError,
    onCreated: (res) => { location.hash = `#/sweeps/${encodeURIComponent((res.sweep || res).id)}`; },
  });
  return form;
}
