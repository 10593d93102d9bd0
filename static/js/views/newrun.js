// New run: a form over the presets and the team's vehicles, prices, cycles and banks; posts to
// POST /runs and shows the API's validation errors next to the field their JSON pointer names.
import { h, clear, fmt, whileShown } from '../ui.js';
import { STRATEGY } from '../charts.js';
import { field, formInputs, numberOf, postForm } from '../form.js';
import { STRATEGY_PARAMS as ALL_STRATEGY_PARAMS, dpParams } from '../params.js';

// The strategy parameters and DP settings a form offers (params.js: also the compare view's
// parameter columns); fallback_cs is a checkbox of its own.
const STRATEGY_PARAMS = ALL_STRATEGY_PARAMS.filter((p) => p.key !== 'fallback_cs');

export function newRunView() {
  const el = h('section', { class: 'newrun-view' },
    h('div', { class: 'pagehead' }, h('h1', null, 'New run'),
      h('span', { class: 'muted' }, 'A lifetime run: days repeated until the battery or the fuel cell reaches end of life, or the day limit.')));
  const body = h('div', null, h('p', { class: 'muted' }, 'Loading presets and the team\u2019s inputs…'));
  el.append(body);
  const shown = whileShown();

  formInputs().then((inputs) => {
    if (!shown.alive) return;
    clear(body);
    body.append(buildForm(inputs));
  }).catch((e) => {
    if (!shown.alive) return;
    clear(body);
    body.append(h('p', { class: 'error-text' }, `Cannot load the inputs: ${e.message}`));
  });

  return { el, destroy: shown.end() };
}

function num(id, opts = {}) {
  return h('input', { type: 'number', id, name: id, step: opts.step ?? 'any', placeholder: opts.def !== undefined ? String(opts.def) : '',
    min: opts.min, max: opts.max, inputmode: 'decimal' });
}

function option(value, label, extra = {}) {
  return h('option', { value, ...extra }, label);
}

function buildForm(ctx) {
  const { presets } = ctx;
  const builtinCycles = presets.cycles || [];
  const teamCycles = ctx.cycles.filter((c) => !c.builtin);
  const allCycles = [...builtinCycles.map((c) => ({ ...c, id: c.id || c.name })), ...teamCycles];
  const strategies = presets.strategies || Object.keys(STRATEGY);

  const name = h('input', { type: 'text', id: 'run-name', placeholder: 'default: "<strategy> on <cycle>"', maxlength: 128, size: 40 });

  const vehicle = h('select', { id: 'run-vehicle' },
    h('optgroup', { label: 'presets' }, (presets.vehicles || []).map((v) => option(v.name, `${v.name} — ${v.description || ''}`))),
    ctx.vehicles.length ? h('optgroup', { label: 'team vehicles' }, ctx.vehicles.map((v) => option(v.id, `${v.name} (${v.id})`))) : null);

  const prices = h('select', { id: 'run-prices' },
    option('', 'the vehicle preset\u2019s prices'),
    h('optgroup', { label: 'presets' }, (presets.prices || []).map((p) => option(p.name, `${p.name} — ${p.description || priceText(p.prices)}`))),
    ctx.prices.length ? h('optgroup', { label: 'team price sets' }, ctx.prices.map((p) => option(p.id, `${p.name} (${p.id})`))) : null);

  const srcCycle = h('input', { type: 'radio', name: 'source', value: 'cycle', id: 'src-cycle', checked: true });
  const srcBank = h('input', { type: 'radio', name: 'source', value: 'bank', id: 'src-bank' });
  const cycle = h('select', { id: 'run-cycle' },
    h('optgroup', { label: 'built-in' }, builtinCycles.map((c) => option(c.id || c.name, cycleLabel(c)))),
    teamCycles.length ? h('optgroup', { label: 'team cycles' }, teamCycles.map((c) => option(c.id, cycleLabel(c)))) : null);
  if (builtinCycles.some((c) => (c.id || c.name) === 'commute')) cycle.value = 'commute';
  const bankPresets = presets.banks || [];
  const bank = h('select', { id: 'run-bank' },
    h('optgroup', { label: 'presets' }, bankPresets.map((b) => option(b.name, `${b.name} — ${b.count} × ${fmt(b.target_km, 0)} km from ${b.seed_cycle}`))),
    ctx.banks.length ? h('optgroup', { label: 'team banks' }, ctx.banks.map((b) => option(b.id,
      `${b.name} (${b.id})${b.status && b.status !== 'done' ? ` — ${b.status}` : ''}`, { disabled: b.status && b.status !== 'done' }))) : null);

  const strategy = h('select', { id: 'run-strategy' },
    strategies.map((s) => option(s, STRATEGY[s] ? `${s} — ${STRATEGY[s].label}` : s)));
  strategy.value = strategies.includes('sr') ? 'sr' : strategies[0];

  const sp = {};
  const spFields = STRATEGY_PARAMS.map((p) => {
    sp[p.key] = num(`sp-${p.key}`, p);
    const f = field(`${p.label}${p.unit ? ` (${p.unit})` : ''}`, `/strategy_params/${p.key}`, sp[p.key], p.hint);
    f.dataset.for = p.for.join(' ');
    return f;
  });
  const fallback = h('input', { type: 'checkbox', id: 'sp-fallback_cs' });
  const fallbackField = field('fallback CS', '/strategy_params/fallback_cs',
    h('label', null, fallback, 'the fuel cell holds the SOC floor instead of failing the day'));
  fallbackField.dataset.for = 'unmanaged';
  const schedule = h('textarea', { id: 'sp-schedule', rows: 2, cols: 40, placeholder: 'u per decision interval, e.g. 0, 0, 0.3, 0.5, …' });
  const scheduleField = field('schedule', '/schedule', schedule, 'one command in [0, 1] per decision interval, exactly as many as the drive has');
  scheduleField.dataset.for = 'schedule';

  const dp = {};
  const dpList = dpParams(presets);
  // the grid limits of core/ddp.h, as GET /presets serves them
  const limits = presets.dp_schema || {};
  const maxCells = limits.max_cells;
  const maxStateSeconds = limits.max_state_seconds;
  const dpFields = dpList.map((p) => {
    dp[p.key] = num(`dp-${p.key}`, p);
    const f = field(`${p.label}${p.unit ? ` (${p.unit})` : ''}`, `/dp/${p.key}`, dp[p.key], p.hint);
    f.dataset.for = (p.for || ['ddp', 'ddp_nodeg']).join(' ');
    return f;
  });
  const dpBudget = h('div', { class: 'hint', id: 'dp-budget' });
  const objective = h('select', { id: 'run-objective' }, option('', 'linear (money, default)'), option('linear', 'linear'), option('quadratic', 'quadratic (paper 1)'));
  const objField = field('objective', '/objective', objective, 'what the optimiser minimises; results always report money');
  objField.dataset.for = 'ddp ddp_nodeg';

  const maxDays = num('run-max_days', { min: 1, max: 20000, step: 1 });
  maxDays.placeholder = 'until end of life';
  const replaceAt = num('run-replace_at', { min: 0, max: 1, step: 0.05 });
  replaceAt.placeholder = 'never';
  const profileDays = h('input', { type: 'text', id: 'run-profile_days', placeholder: 'e.g. 500, 1000', size: 24 });
  const shared = h('input', { type: 'checkbox', id: 'run-shared' });
  const tags = h('input', { type: 'text', id: 'run-tags', placeholder: 'comma separated', size: 30 });

  const formError = h('div', { class: 'form-error', id: 'form-error', role: 'alert' });
  const submit = h('button', { class: 'primary', type: 'submit', id: 'run-submit' }, 'Queue run');
  const status = h('span', { class: 'muted' });

  const cycleField = field('cycle', '/cycle', cycle);
  const bankField = field('bank', '/bank', bank, 'a Markov bank: each day drives one of its cycles');

  const form = h('form', { class: 'run', id: 'run-form', novalidate: true },
    h('div', { class: 'col' }, h('fieldset', null, h('legend', null, 'Inputs'),
      field('name', '/name', name),
      field('vehicle', '/vehicle', vehicle),
      field('prices', '/prices', prices),
      h('div', { class: 'field' }, h('span', { class: 'label' }, 'drive'),
        h('div', { class: 'radio-row' }, h('label', null, srcCycle, 'one cycle every day'), h('label', null, srcBank, 'a cycle bank'))),
      cycleField, bankField),
    h('fieldset', null, h('legend', null, 'Run'),
      field('max days', '/max_days', maxDays, '1–20000; empty: until end of life (stops at 20000)'),
      field('replace pack at', '/replace_at', replaceAt, 'replace the battery when delta_b reaches this (0–1); empty: never'),
      field('profile days', '/profile_days', profileDays, 'days whose power split is kept, besides the first, every 100th and the last'),
      field('shared', '/shared', h('label', null, shared, 'every team may read this run (only yours may change it)')),
      field('tags', '/tags', tags))),
    h('fieldset', null, h('legend', null, 'Strategy'),
      field('strategy', '/strategy', strategy),
      spFields, fallbackField, scheduleField,
      h('div', { class: 'hint', id: 'no-params', hidden: true }, 'This strategy has no parameters of its own.')),
    h('fieldset', { id: 'dp-fieldset' }, h('legend', null, 'Optimiser (DP)'),
      dpFields, objField, dpBudget),
    formError,
    h('div', { class: 'form-actions' }, submit, status));

  function update() {
    const s = strategy.value;
    const any = [...spFields, fallbackField, scheduleField].filter((f) => {
      const on = f.dataset.for.split(' ').includes(s);
      f.hidden = !on;
      return on;
    }).length;
    form.querySelector('#no-params').hidden = any > 0;
    let dpAny = 0;
    for (const f of [...dpFields, objField]) {
      f.hidden = !f.dataset.for.split(' ').includes(s);
      if (!f.hidden) dpAny++;
    }
    form.querySelector('#dp-fieldset').hidden = dpAny === 0;
    const useBank = srcBank.checked;
    cycleField.hidden = useBank;
    bankField.hidden = !useBank;
    budget();
  }

  // The grid's size against the optimiser's limits, for the chosen cycle.
  function budget() {
    const s = strategy.value;
    if (s !== 'ddp' && s !== 'ddp_nodeg') { dpBudget.textContent = ''; return; }
    let drive = null;
    if (!srcBank.checked) {
      const c = allCycles.find((x) => String(x.id || x.name) === cycle.value);
      drive = c ? (c.driving_s ?? c.drive_s ?? c.duration_s ?? null) : null;
    }
    const def = (key) => dpList.find((p) => p.key === key).def;
    const ds = Number(dp.decision_s.value) || def('decision_s');
    const ns = Number(dp.soc_points.value) || def('soc_points');
    const nu = Number(dp.u_points.value) || def('u_points');
    if (!drive) {
      dpBudget.textContent = `Limits: stages × levels × SOC points ≤ ${fmt(maxCells, 0)}; driving s × levels × SOC points ≤ ${maxStateSeconds.toExponential(0)} per day.`;
      return;
    }
    const stages = Math.ceil(drive / ds);
    const cells = stages * nu * ns;
    const ss = drive * nu * ns;
    dpBudget.textContent = `This cycle: ${stages} stages; ${fmt(cells, 0)} cells (limit ${fmt(maxCells, 0)}); `
      + `${ss.toExponential(2)} state-seconds per day (limit ${maxStateSeconds.toExponential(0)}).`;
    dpBudget.classList.toggle('error-text', cells > maxCells || ss > maxStateSeconds);
  }

  for (const c of [strategy, srcCycle, srcBank, cycle, dp.decision_s, dp.soc_points, dp.u_points]) {
    c.addEventListener('change', update);
    c.addEventListener('input', update);
  }
  update();

  function body() {
    const b = {};
    const s = strategy.value;
    if (name.value.trim()) b.name = name.value.trim();
    b.vehicle = vehicle.value;
    if (prices.value) b.prices = prices.value;
    if (srcBank.checked) b.bank = bank.value; else b.cycle = cycle.value;
    b.strategy = s;
    const params = {};
    for (const p of STRATEGY_PARAMS) {
      if (p.for.includes(s) && sp[p.key].value.trim() !== '') params[p.key] = numberOf(sp[p.key]);
    }
    if (s === 'unmanaged' && fallback.checked) params.fallback_cs = true;
    if (Object.keys(params).length) b.strategy_params = params;
    if (s === 'schedule' && schedule.value.trim()) {
      b.schedule = schedule.value.split(/[\s,;]+/).filter(Boolean).map(Number);
    }
    const d = {};
    for (const p of dpList) {
      const f = (p.for || ['ddp', 'ddp_nodeg']);
      if (f.includes(s) && dp[p.key].value.trim() !== '') d[p.key] = numberOf(dp[p.key]);
    }
    if (Object.keys(d).length) b.dp = d;
    if ((s === 'ddp' || s === 'ddp_nodeg') && objective.value) b.objective = objective.value;
    if (maxDays.value.trim() !== '') b.max_days = numberOf(maxDays);
    if (replaceAt.value.trim() !== '') b.replace_at = numberOf(replaceAt);
    if (profileDays.value.trim()) b.profile_days = profileDays.value.split(/[\s,;]+/).filter(Boolean).map(Number);
    if (shared.checked) b.shared = true;
    const t = tags.value.split(',').map((x) => x.trim()).filter(Boolean);
    if (t.length) b.tags = t;
    return b;
  }

  postForm(form, {
    path: '/runs', body, submit, status, formError,
    onCreated: (res) => { location.hash = `#/runs/${encodeURIComponent((res.run || res).id)}`; },
  });
  return form;
}

function cycleLabel(c) {
  const km = c.distance_km ?? c.km;
  const s = c.driving_s ?? c.drive_s ?? c.duration_s;
  return `${c.name}${km !== undefined ? ` — ${fmt(km, 1)} km` : ''}${s !== undefined ? `, ${fmt(s, 0)} s` : ''}${c.builtin === false ? ` (${c.id})` : ''}`;
}

function priceText(p) {
  if (!p) return '';
  return `H2 ${p.h2_per_kg}/kg, battery ${p.battery_per_kwh}/kWh, grid ${p.grid_per_kwh}/kWh, FC ${p.fc_per_kw}/kW`;
}
