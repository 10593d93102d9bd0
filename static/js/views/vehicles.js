// Vehicles and prices: edit a preset or a team vehicle field by field (every field of the
// parameter schema GET /presets serves, with its unit and meaning), save it as a team vehicle
// (POST /vehicles) with the API's validation error shown at the field its JSON pointer names, or
// take it away as a vehicle file for `phevlife --vehicle`; the same for price sets (POST /prices).
import { api, apiList } from '../api.js';
import { h, clear, add, loading, when, routeParams, setRouteParams, actionButton, whileShown } from '../ui.js';
import { field, numberOf, postForm } from '../form.js';
import { saveBlob } from '../download.js';
import { PRICE_FIELDS } from '../params.js';

const GROUPS = [
  ['drivetrain', 'Drivetrain'], ['battery', 'Battery pack and wear'], ['fuelcell', 'Fuel cell and tank'], ['charger', 'Charger'],
];

export function vehiclesView() {
  const params = routeParams();
  const state = { presets: null, vehicles: [], prices: [], from: params.get('from') || '', pricesFrom: params.get('prices') || '' };
  const shown = whileShown();
  const list = h('div', { class: 'list', id: 'vehicles-list' }, loading('vehicles and prices'));
  const editor = h('div', { id: 'vehicle-editor' }, loading('the vehicle schema'));
  const pricesBox = h('div', { id: 'prices-editor' });
  const el = h('section', { class: 'vehicles-view layout-2' }, list, h('div', null, editor, pricesBox));

  function sync() {
    const p = new URLSearchParams();
    if (state.from) p.set('from', state.from);
    if (state.pricesFrom) p.set('prices', state.pricesFrom);
    setRouteParams('/vehicles', p);
  }

  function drawList() {
    const pick = (kind, id) => (ev) => {
      ev.preventDefault();
      if (kind === 'vehicle') { state.from = id; drawEditor(); } else { state.pricesFrom = id; drawPrices(); }
      sync();
      drawList();
    };
    const item = (kind, id, name, sub, selected, del) => h('div', { class: `item row-item${selected ? ' selected' : ''}`, dataset: { [kind]: id } },
      h('a', { href: '#', onclick: pick(kind, id) }, name, h('div', { class: 'sub' }, sub)), del);
    const delBtn = (path) => actionButton('Delete', () => api(path, { method: 'DELETE' }), {
      confirmFirst: true, onError: (e) => { list.prepend(h('p', { class: 'error-text' }, e.message)); }, done: () => reloadLists(),
    });
    clear(list,
      h('h3', null, 'Vehicle presets'),
      (state.presets.vehicles || []).map((v) => item('vehicle', v.name, v.name, v.description || '', state.from === v.name)),
      h('h3', null, `Team vehicles (${state.vehicles.length})`),
      state.vehicles.length ? state.vehicles.map((v) => item('vehicle', v.id, v.name || v.id, `${v.id} · ${when(v.created_at)}`, state.from === v.id,
        delBtn(`/vehicles/${encodeURIComponent(v.id)}`))) : h('div', { class: 'item muted' }, 'none yet: edit a preset and save it'),
      h('h3', null, 'Price presets'),
      (state.presets.prices || []).map((p) => item('prices', p.name, p.name, p.description || '', state.pricesFrom === p.name)),
      h('h3', null, `Team price sets (${state.prices.length})`),
      state.prices.length ? state.prices.map((p) => item('prices', p.id, p.name || p.id, `${p.id} · ${p.currency || ''}`, state.pricesFrom === p.id,
        delBtn(`/prices/${encodeURIComponent(p.id)}`))) : h('div', { class: 'item muted' }, 'none yet'));
  }

  /** The vehicle to start from: a preset's body, or a team vehicle's (GET /vehicles/{id}). */
  async function startVehicle(id) {
    const p = (state.presets.vehicles || []).find((v) => v.name === id);
    if (p) return { vehicle: p.vehicle, base: p.name };
    const v = await api(`/vehicles/${encodeURIComponent(id)}`);
    return { vehicle: v.vehicle, base: null };
  }

  let editReq = 0;
  async function drawEditor() {
    const mine = ++editReq;
    clear(editor, loading('the vehicle'));
    let start;
    try { start = await startVehicle(state.from); } catch (e) {
      if (shown.alive && mine === editReq) clear(editor, h('p', { class: 'error-text' }, `Cannot load ${state.from}: ${e.message}`));
      return;
    }
    if (!shown.alive || mine !== editReq) return;
    clear(editor, vehicleForm(state.presets.vehicle_schema || [], start, state.from, (res) => {
      state.from = res.id;
      sync();
      reloadLists().then(drawEditor);
    }));
  }

  function drawPrices() {
    const p = (state.presets.prices || []).find((x) => x.name === state.pricesFrom);
    const team = state.prices.find((x) => x.id === state.pricesFrom);
    const start = p ? { prices: p.prices, base: p.name } : { prices: team || {}, base: null };
    clear(pricesBox, pricesForm(start, state.pricesFrom, (res) => {
      state.pricesFrom = res.id;
      sync();
      reloadLists().then(drawPrices);
    }));
  }

  async function reloadLists() {
    const [vehicles, prices] = await Promise.all([apiList('/vehicles').catch(() => []), apiList('/prices').catch(() => [])]);
    if (!shown.alive) return;
    state.vehicles = vehicles;
    state.prices = prices;
    drawList();
  }

  (async () => {
    try {
      state.presets = await api('/presets');
      await reloadLists();
    } catch (e) {
      if (shown.alive) clear(list, h('p', { class: 'error-text' }, `Cannot load the presets: ${e.message}`));
      return;
    }
    if (!shown.alive) return;
    if (!state.from) state.from = (state.presets.vehicles || [])[0].name;
    if (!state.pricesFrom) state.pricesFrom = (state.presets.prices || [])[0].name;
    drawList();
    drawEditor();
    drawPrices();
  })();

  return { el, destroy: shown.end() };
}

const idOf = (path) => `veh${path.replace(/\//g, '-')}`;
const numbers = (text) => text.split(/[\s,;]+/).filter(Boolean).map((t) => (Number.isFinite(Number(t)) ? Number(t) : t));

/** The input(s) of one schema entry, and how to read them back. */
function control(entry, value) {
  const id = idOf(entry.path);
  if (entry.kind === 'number' || entry.kind === 'integer') {
    const input = h('input', { type: 'number', id, step: entry.kind === 'integer' ? 1 : 'any', value: value ?? '',
      min: entry.min, max: entry.max, inputmode: 'decimal' });
    return { node: input, read: () => numberOf(input) };
  }
  if (entry.kind === 'table') {
    const x = h('input', { type: 'text', id: `${id}-x`, value: (value.x || []).join(', '), spellcheck: 'false', class: 'curve' });
    const y = h('input', { type: 'text', id: `${id}-y`, value: (value.y || []).join(', '), spellcheck: 'false', class: 'curve' });
    return { node: h('div', { class: 'curve-edit', id }, h('label', null, 'x ', x), h('label', null, 'y ', y)), read: () => ({ x: numbers(x.value), y: numbers(y.value) }) };
  }
  const area = h('textarea', { id, rows: 3, spellcheck: 'false', class: 'curve' }, JSON.stringify(value));
  return { node: area, read: () => { try { return JSON.parse(area.value); } catch { return area.value; } } };
}

function hintOf(entry) {
  const limits = [];
  if (entry.min !== undefined && entry.max !== undefined) limits.push(`${entry.min} to ${entry.max}`);
  else if (entry.min !== undefined) limits.push(`at least ${entry.min}`);
  else if (entry.max !== undefined) limits.push(`at most ${entry.max}`);
  if (entry.kind === 'integer') limits.push('whole number');
  if (entry.max_points) limits.push(`1 to ${entry.max_points} points per axis`);
  return `${entry.doc}${limits.length ? ` · ${limits.join(', ')}` : ''}`;
}

/**
 * The vehicle editor: every schema field prefilled from `start.vehicle`; saving posts the preset
 * with only the changed fields (`base`), or a team vehicle's whole edited body.
 */
function vehicleForm(schema, start, fromId, onSaved) {
  const v = start.vehicle;
  const name = h('input', { type: 'text', id: 'veh-name', maxlength: 63, size: 32,
    value: start.base ? `${start.base} (edited)` : v.name || '' });
  const controls = new Map(); // path -> {entry, read, original}
  const changed = h('span', { class: 'muted', id: 'veh-changed' });
  const groups = GROUPS.map(([g, title]) => h('fieldset', { class: 'vehicle-group', dataset: { group: g } }, h('legend', null, title),
    schema.filter((e) => e.group === g).map((e) => {
      const original = v[g] ? v[g][e.name] : undefined;
      const c = control(e, original);
      controls.set(e.path, { entry: e, read: c.read, original });
      const label = `${e.name}${e.unit ? ` (${e.unit})` : ''}`;
      const f = field(label, e.path, c.node, hintOf(e));
      f.title = e.path;
      return f;
    })));
  const formError = h('div', { class: 'form-error', id: 'veh-form-error', role: 'alert' });
  const submit = h('button', { class: 'primary', type: 'submit', id: 'veh-save' }, 'Save as a team vehicle');
  const status = h('span', { class: 'muted', id: 'veh-status' });
  const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

  function edits() {
    const out = {};
    for (const [path, c] of controls) {
      const val = c.read();
      if (!same(val, c.original)) out[path] = val;
    }
    return out;
  }

  /** The whole vehicle as edited: a complete vehicle file. */
  function whole() {
    const out = { name: name.value.trim() };
    for (const [g] of GROUPS) out[g] = { ...v[g] };
    for (const [path, c] of controls) out[c.entry.group][c.entry.name] = c.read();
    return out;
  }

  function body() {
    if (!start.base) return whole();
    const b = { base: start.base, name: name.value.trim() };
    for (const [path, val] of Object.entries(edits())) {
      const [, g, k] = path.split('/');
      (b[g] = b[g] || {})[k] = val;
    }
    return b;
  }

  function markChanged() {
    const e = edits();
    for (const [path] of controls) {
      const f = form.querySelector(`.field[data-pointer="${path}"]`);
      if (f) f.classList.toggle('changed', path in e);
    }
    const n = Object.keys(e).length;
    changed.textContent = n ? `${n} field${n === 1 ? '' : 's'} changed from ${fromId}` : `as ${fromId}`;
  }

  const download = h('button', { type: 'button', id: 'veh-download', title: 'the edited vehicle as a complete vehicle file (docs/json-formats.md)',
    onclick: () => saveBlob(new Blob([`${JSON.stringify(whole(), null, 2)}\n`], { type: 'application/json' }), `${(name.value.trim() || 'vehicle').replace(/[^A-Za-z0-9_.-]+/g, '-')}.json`) },
  'Download JSON');
  const form = h('form', { class: 'vehicle-form', id: 'vehicle-form', novalidate: true },
    h('div', { class: 'pagehead' }, h('h1', null, 'Vehicle'), h('span', { class: 'muted' }, `starting from ${fromId}${start.base ? ' (preset)' : ''}`), changed),
    h('fieldset', null, h('legend', null, 'Name'), field('name', '/name', name, 'at most 63 characters; tells the variant apart in runs')),
    h('div', { class: 'vehicle-groups' }, groups),
    formError,
    h('div', { class: 'form-actions sticky-actions' }, submit, download, status));
  form.addEventListener('input', markChanged);
  markChanged();
  postForm(form, { path: '/vehicles', body, submit, status, formError, busy: 'saving…',
    onCreated: (res) => { status.textContent = `saved as ${res.id}`; onSaved(res); } });
  return form;
}

/** The prices editor: a preset or team set, its four prices and currency, saved as a team set. */
function pricesForm(start, fromId, onSaved) {
  const p = start.prices || {};
  const cur = h('input', { type: 'text', id: 'prc-currency', value: p.currency || '', maxlength: 7, size: 8 });
  const name = h('input', { type: 'text', id: 'prc-name', size: 24, value: start.base ? `${start.base} (edited)` : p.name || '' });
  const inputs = {};
  const unit = (f) => `${cur.value || 'money'}/${f.per}`;
  const rows = PRICE_FIELDS.filter((f) => f.per).map((f) => {
    inputs[f.key] = h('input', { type: 'number', id: `prc-${f.key}`, step: 'any', min: 0, max: 1e6, value: p[f.key] ?? '' });
    const fl = field(`${f.label} (${unit(f)})`, `/${f.key}`, inputs[f.key], '0 to 1e6');
    fl.dataset.per = f.per;
    return fl;
  });
  const formError = h('div', { class: 'form-error', id: 'prc-form-error', role: 'alert' });
  const submit = h('button', { class: 'primary', type: 'submit', id: 'prc-save' }, 'Save as a team price set');
  const status = h('span', { class: 'muted', id: 'prc-status' });
  const form = h('form', { class: 'vehicle-form', id: 'prices-form', novalidate: true },
    h('div', { class: 'pagehead' }, h('h1', null, 'Prices'), h('span', { class: 'muted' }, `starting from ${fromId}`)),
    h('fieldset', null, h('legend', null, 'Price set'),
      field('name', '/name', name, 'a label for the set'), rows, field('currency', '/currency', cur, '1 to 7 characters; a label, nothing is converted')),
    formError, h('div', { class: 'form-actions' }, submit, status));
  cur.addEventListener('input', () => {
    for (const fl of rows) {
      const f = PRICE_FIELDS.find((x) => x.per === fl.dataset.per);
      fl.querySelector('.label').textContent = `${f.label} (${unit(f)})`;
    }
  });
  postForm(form, {
    path: () => (name.value.trim() ? `/prices?name=${encodeURIComponent(name.value.trim())}` : '/prices'), busy: 'saving…',
    body: () => {
      const b = start.base ? { base: start.base } : {};
      for (const k of Object.keys(inputs)) if (inputs[k].value.trim() !== '') b[k] = numberOf(inputs[k]);
      if (cur.value.trim() !== '') b.currency = cur.value.trim();
      return b;
    },
    submit, status, formError,
    onCreated: (res) => { status.textContent = `saved as ${res.id}`; onSaved(res); },
  });
  return add(h('div', { class: 'panel prices-panel' }), form);
}
