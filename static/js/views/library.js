// Cycles and banks: a cycle's speed trace and the API's figures for it; a bank's statistics
// against its seed cycle, the spread of one statistic over its cycles, and any of its cycles'
// speed trace beside the seed's; uploading a cycle (CSV, previewed before it is sent, then the
// API's figures) and generating a bank on a worker (POST /banks, followed to done).
import { api, apiList, ApiError } from '../api.js';
import { h, clear, add, fmt, loading, duration, routeParams, setRouteParams, when, whileShown } from '../ui.js';
import { chart, emptyChart } from '../charts.js';
import { field, numberOf, postForm } from '../form.js';
import { parseCsv } from '../csv.js';

const FIGURES = [
  { key: 'mean_speed_kmh', label: 'mean speed', unit: 'km/h', digits: 2 },
  { key: 'max_speed_kmh', label: 'max speed', unit: 'km/h', digits: 2 },
  { key: 'rms_accel_ms2', label: 'RMS acceleration', unit: 'm/s²', digits: 3 },
  { key: 'idle_fraction', label: 'idle fraction', unit: '', digits: 3 },
  { key: 'pke_ms2', label: 'PKE', unit: 'm/s²', digits: 3 },
  { key: 'freq_distance', label: 'freq. table distance', unit: '', digits: 3 },
  { key: 'distance_km', label: 'distance', unit: 'km', digits: 2 },
  { key: 'duration_s', label: 'duration', unit: 's', digits: 0 },
];
const SEED_COLOR = '#868e96';
const CYCLE_COLOR = '#1c7ed6';

export function libraryView() {
  const params = routeParams();
  const state = { cycles: [], banks: [], sel: params.get('cycle') ? { kind: 'cycle', id: params.get('cycle') }
    : params.get('bank') ? { kind: 'bank', id: params.get('bank'), index: Number(params.get('index')) || 0 } : null,
  figure: params.get('figure') || 'mean_speed_kmh' };
  const shown = whileShown();
  let charts = [];
  const list = h('div', { class: 'list', id: 'library-list' }, loading('cycles and banks'));
  const detail = h('div', { id: 'library-detail' }, loading());
  if (params.get('new') === 'cycle' || params.get('new') === 'bank') state.sel = { kind: params.get('new') === 'cycle' ? 'upload' : 'generate', id: '' };
  const el = h('section', { class: 'library-view layout-2' }, list, detail);

  function destroyCharts() { for (const u of charts) u.phevDestroy(); charts = []; }

  function sync() {
    const p = new URLSearchParams();
    if (state.sel && (state.sel.kind === 'upload' || state.sel.kind === 'generate')) p.set('new', state.sel.kind === 'upload' ? 'cycle' : 'bank');
    else if (state.sel) {
      p.set(state.sel.kind, state.sel.id);
      if (state.sel.kind === 'bank') { if (state.sel.index) p.set('index', state.sel.index); if (state.figure !== 'mean_speed_kmh') p.set('figure', state.figure); }
    }
    setRouteParams('/library', p);
  }

  function drawList() {
    clear(list);
    const action = (kind, text) => h('button', { type: 'button', class: `small${state.sel && state.sel.kind === kind ? ' primary' : ''}`, id: `library-${kind}`,
      onclick: () => { state.sel = { kind, id: '' }; sync(); drawList(); show(); } }, text);
    list.append(h('div', { class: 'item list-actions' }, action('upload', 'Upload a cycle'), action('generate', 'Generate a bank')));
    list.append(h('h3', null, 'Cycles'));
    for (const c of state.cycles) {
      const id = c.id || c.name;
      list.append(h('a', { href: '#', class: state.sel && state.sel.kind === 'cycle' && state.sel.id === id ? 'selected' : '', dataset: { cycle: id },
        onclick: (e) => { e.preventDefault(); state.sel = { kind: 'cycle', id }; sync(); drawList(); show(); } },
      c.name, h('div', { class: 'sub' }, `${c.builtin === false ? 'team · ' : ''}${fmt(c.distance_km, 1)} km${driving(c) !== undefined ? ` · ${fmt(driving(c), 0)} s` : ''}`)));
    }
    list.append(h('h3', null, 'Banks'));
    if (!state.banks.length) list.append(h('div', { class: 'item muted' }, 'none'));
    for (const b of state.banks) {
      list.append(h('a', { href: '#', class: state.sel && state.sel.kind === 'bank' && state.sel.id === b.id ? 'selected' : '', dataset: { bank: b.id },
        onclick: (e) => { e.preventDefault(); state.sel = { kind: 'bank', id: b.id, index: 0 }; sync(); drawList(); show(); } },
      b.name, h('div', { class: 'sub' }, `${b.builtin ? 'preset' : 'team'} · from ${b.seed_cycle || '?'}${b.params ? ` · ${b.params.count} × ${fmt(b.params.target_km, 0)} km` : ''}${b.status && b.status !== 'done' ? ` · ${b.status}` : ''}`)));
    }
  }

  let req = 0;
  async function show() {
    const mine = ++req;
    destroyCharts();
    clear(detail);
    if (!state.sel) { detail.append(h('div', { class: 'empty-state' }, 'Pick a cycle or a bank.')); return; }
    if (state.sel.kind === 'upload') { detail.append(uploadForm()); return; }
    if (state.sel.kind === 'generate') { detail.append(bankForm()); return; }
    detail.append(loading());
    try {
      if (state.sel.kind === 'cycle') {
        const c = await api(`/cycles/${encodeURIComponent(state.sel.id)}`, { query: { samples: 1 }, signal: shown.signal });
        if (shown.alive && mine === req) showCycle(c);
      } else {
        const b = await api(`/banks/${encodeURIComponent(state.sel.id)}`, { query: { cycles: 1 }, signal: shown.signal });
        if (shown.alive && mine === req) await showBank(b, mine);
      }
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError' || mine !== req) return;
      clear(detail).append(h('p', { class: 'error-text' }, e instanceof ApiError && e.status === 404 ? `Not found: ${state.sel.id}` : e.message));
    }
  }

  function showCycle(c) {
    clear(detail);
    add(detail,
      h('div', { class: 'pagehead' }, h('h1', null, c.name), h('span', { class: 'muted' }, c.builtin ? 'built-in cycle' : `team cycle ${c.id}`)),
      c.description ? h('p', null, c.description) : null,
      cycleCards(c),
      speedPanel('Speed trace', 'cycle-speed', [{ label: c.name, color: CYCLE_COLOR, v: c.speed_kmh || [] }], pausesNote(c),
        { sources: [`/cycles/${encodeURIComponent(c.id || c.name)}?samples=1`] }));
  }

  async function showBank(b, mine) {
    clear(detail);
    const st = b.stats || {};
    const count = (b.params && b.params.count) || b.count || 0;
    const idx = Math.max(0, Math.min(count - 1, state.sel.index || 0));
    state.sel.index = idx;
    const idxInput = h('input', { type: 'number', id: 'bank-index', min: 0, max: Math.max(0, count - 1), step: 1, value: idx, style: { width: '80px' },
      onchange: () => { state.sel.index = Number(idxInput.value) || 0; sync(); loadCycle(); } });
    const step = (dx) => h('button', { type: 'button', class: 'small', onclick: () => {
      idxInput.value = String(Math.max(0, Math.min(count - 1, (Number(idxInput.value) || 0) + dx))); state.sel.index = Number(idxInput.value); sync(); loadCycle();
    } }, dx < 0 ? '\u2190' : '\u2192');
    const figSel = h('select', { id: 'bank-figure', onchange: () => { state.figure = figSel.value; sync(); drawSpread(); } },
      FIGURES.map((f) => h('option', { value: f.key }, `${f.label}${f.unit ? ` (${f.unit})` : ''}`)));
    figSel.value = state.figure;
    const tbody = h('tbody');
    const spreadBody = h('div', { class: 'chart', id: 'chart-bank-spread' });
    let traceBox = h('div');
    const p = b.params || {};
    add(detail,
      h('div', { class: 'pagehead' }, h('h1', null, b.name), h('span', { class: 'muted' }, b.builtin ? 'preset bank' : `team bank ${b.id}`),
        b.status && b.status !== 'done' ? h('span', { class: `badge ${b.status}` }, b.status) : null),
      h('p', { class: 'muted' }, `${fmt(count, 0)} cycles of ${fmt(p.target_km, 1)} km from seed cycle ${b.seed_cycle}, seed ${p.seed ?? '?'}`
        + `${p.speed_bin_kmh ? `, bins ${p.speed_bin_kmh} km/h × ${p.accel_bin_ms2} m/s²` : ''}${st.rejections !== undefined ? `, ${st.rejections} rejected attempts` : ''}`
        + `${b.created_at ? ` · created ${when(b.created_at)}` : ''}`),
      b.error ? h('p', { class: 'error-text' }, b.error) : null,
      h('div', { class: 'panel' }, h('div', { class: 'panel-head' }, h('h2', null, 'Statistics against the seed'),
        h('span', { class: 'note' }, 'each generated cycle is checked against the seed\u2019s figures'), h('span', { class: 'spacer' }),
        h('span', { class: 'inline' }, 'cycle ', step(-1), idxInput, step(1), h('span', { class: 'muted' }, ` of 0–${Math.max(0, count - 1)}`))),
      h('div', { class: 'table-wrap' }, h('table', { class: 'grid compact', id: 'bank-stats' },
        h('thead', null, h('tr', null, h('th', null, ''), FIGURES.map((f) => h('th', { class: 'num' }, `${f.label}${f.unit ? ` (${f.unit})` : ''}`)))),
        tbody))),
      h('div', { class: 'charts', style: { marginTop: '10px' } },
        h('div', { class: 'panel' }, h('div', { class: 'panel-head' }, h('h2', null, 'Spread over the bank\u2019s cycles'), h('span', { class: 'spacer' }), figSel), spreadBody),
        traceBox));

    let cycleStats = null;
    function drawStats() {
      clear(tbody);
      const rows = [['seed', st.seed], ['bank mean', st.mean], [`cycle ${state.sel.index}`, cycleStats]];
      for (const [name, s] of rows) {
        tbody.append(h('tr', null, h('td', null, name), FIGURES.map((f) => h('td', { class: 'num' }, s ? fmt(s[f.key], f.digits) : '–'))));
      }
    }
    let spread = null;
    function drawSpread() {
      if (spread) { spread.phevDestroy(); charts = charts.filter((u) => u !== spread); spread = null; }
      const col = st.cycles && st.cycles[state.figure];
      const f = FIGURES.find((x) => x.key === state.figure);
      if (!col || !col.length) { emptyChart(spreadBody, b.status && b.status !== 'done' ? 'The bank is not generated yet.' : 'No per-cycle statistics.'); return; }
      clear(spreadBody);
      const x = col.map((_, i) => i);
      const seedV = st.seed ? st.seed[state.figure] : null;
      const meanV = st.mean ? st.mean[state.figure] : null;
      spread = chart(spreadBody, {
        name: 'bank-spread', x: { label: 'cycle index' }, y: { label: `${f.label}${f.unit ? ` (${f.unit})` : ''}` },
        series: [
          { label: 'cycle', color: CYCLE_COLOR, width: 0, points: true, paths: () => null, digits: f.digits },
          { label: 'seed', color: SEED_COLOR, width: 1.5, dash: [6, 3], digits: f.digits },
          { label: 'bank mean', color: '#212529', width: 1, digits: f.digits },
        ],
        data: [x, col, x.map(() => seedV), x.map(() => meanV)],
      });
      charts.push(spread);
    }

    let trace = null;
    let seedSpeeds = null;
    let cycleReq = 0;
    async function loadCycle() {
      const my = ++cycleReq;
      if (!count || (b.status && b.status !== 'done')) { clear(traceBox); return; }
      try {
        const [cy, seed] = await Promise.all([
          api(`/banks/${encodeURIComponent(b.id)}/cycles/${state.sel.index}`, { signal: shown.signal }),
          seedSpeeds ? Promise.resolve(null) : api(`/cycles/${encodeURIComponent(b.seed_cycle)}`, { query: { samples: 1 }, signal: shown.signal }).catch(() => null),
        ]);
        if (!shown.alive || my !== cycleReq || mine !== req) return;
        if (seed) seedSpeeds = seed.speed_kmh || null;
        cycleStats = cy.stats || null;
        drawStats();
        if (trace) { trace.phevDestroy(); charts = charts.filter((u) => u !== trace); }
        clear(traceBox);
        const series = [{ label: `cycle ${state.sel.index}`, color: CYCLE_COLOR, v: cy.speed_kmh || [] }];
        if (seedSpeeds) series.push({ label: `seed ${b.seed_cycle}`, color: SEED_COLOR, v: seedSpeeds, dash: [4, 2] });
        const i = state.sel.index;
        const url = `/banks/${encodeURIComponent(b.id)}/cycles/${i}`;
        const p2 = speedPanel(`Speed trace of cycle ${i}`, 'bank-cycle-speed', series, 'the seed cycle overlaid from t = 0', {
          sources: [url], csv: () => [{ label: `cycle ${i}`, url: `${url}?format=csv`, text: () => api(url, { query: { format: 'csv' }, text: true }) }],
        });
        traceBox.replaceWith(p2);
        traceBox = p2;
        trace = charts[charts.length - 1];
      } catch (e) {
        if (!shown.alive || e.name === 'AbortError') return;
        clear(traceBox).append(h('p', { class: 'error-text' }, `cycle ${state.sel.index}: ${e.message}`));
      }
    }
    drawStats();
    drawSpread();
    await loadCycle();
  }

  /**
   * A panel with the speed traces (km/h against s) of one or more cycles, added to `into`;
   * `sources` the API URLs they came from, `csv` the downloads of their data.
   */
  function speedPanel(title, name, traces, note, { sources = [], csv, into = detail } = {}) {
    const body = h('div', { class: 'chart', id: `chart-${name}` });
    const p = h('div', { class: 'panel wide' }, h('div', { class: 'panel-head' }, h('h2', null, title), note ? h('span', { class: 'note' }, note) : null), body);
    into.append(p);
    const n = Math.max(...traces.map((t) => t.v.length));
    const x = Array.from({ length: n }, (_, i) => i);
    const pad = (a) => (a.length >= n ? a : a.concat(new Array(n - a.length).fill(null)));
    charts.push(chart(body, {
      name, x: { label: 'time (s)' }, y: { label: 'speed (km/h)', min: 0 }, height: 240, sources, csv,
      series: traces.map((t) => ({ label: t.label, color: t.color, width: 1.25, dash: t.dash, digits: 1 })),
      data: [x, ...traces.map((t) => pad(t.v))],
    }));
    return p;
  }

  /** Reloads the lists and shows `sel` (after an upload or a generated bank). */
  async function reloadAndShow(sel) {
    await loadLists();
    if (!shown.alive) return;
    state.sel = sel;
    sync();
    drawList();
    show();
  }

  /** Upload a cycle: a CSV file (or pasted text) previewed here, then POST /cycles as text/csv. */
  function uploadForm() {
    const name = h('input', { type: 'text', id: 'upload-name', maxlength: 63, size: 28, placeholder: 'e.g. my-commute' });
    const file = h('input', { type: 'file', id: 'upload-file', accept: '.csv,text/csv' });
    const text = h('textarea', { id: 'upload-csv', rows: 6, cols: 48, spellcheck: 'false', placeholder: 'time_s,speed_kmh\n0,0\n1,1.5\n…' });
    const previewNote = h('span', { class: 'note', id: 'upload-preview-note' });
    const previewBox = h('div', { id: 'upload-preview' });
    const formError = h('div', { class: 'form-error', id: 'upload-form-error', role: 'alert' });
    const submit = h('button', { class: 'primary', type: 'submit', id: 'upload-submit' }, 'Upload');
    const status = h('span', { class: 'muted' });
    let preview = null;
    function drawPreview() {
      if (preview) { preview.phevDestroy(); charts = charts.filter((u) => u !== preview); preview = null; }
      clear(previewBox);
      const rows = parseCsv(text.value.trim()).filter((r) => r.length >= 2 && r.join('').trim());
      const body = rows.length && /time_s/.test(rows[0][0]) ? rows.slice(1) : rows;
      const v = body.map((r) => Number(r[1]));
      if (!v.length || v.some((x) => !Number.isFinite(x))) {
        previewNote.textContent = text.value.trim() ? 'not readable as time_s,speed_kmh rows yet: the upload will say where' : '';
        return;
      }
      previewNote.textContent = `${fmt(v.length, 0)} rows at 1 Hz (not yet uploaded)`;
      speedPanel('Preview', 'upload-preview', [{ label: name.value.trim() || 'upload', color: CYCLE_COLOR, v }], null, { into: previewBox });
      preview = charts[charts.length - 1];
    }
    file.addEventListener('change', async () => {
      const f = file.files && file.files[0];
      if (!f) return;
      text.value = await f.text();
      if (!name.value.trim()) name.value = f.name.replace(/\.csv$/i, '');
      drawPreview();
    });
    text.addEventListener('input', drawPreview);
    const form = h('form', { class: 'compact-form wide-form', id: 'upload-form', novalidate: true },
      h('div', { class: 'pagehead' }, h('h1', null, 'Upload a cycle'),
        h('span', { class: 'muted' }, 'a 1 Hz speed trace: header time_s,speed_kmh, rows from t = 0, speeds 0–250 km/h, at most 86 401 rows')),
      h('fieldset', null, h('legend', null, 'Cycle'),
        field('name', '/name', name, '1 to 63 characters'),
        field('CSV file', '/csv', h('div', { class: 'inline' }, file, h('span', { class: 'muted' }, 'or paste it below')), null),
        field('CSV text', '/csv_text', text),
        formError, h('div', { class: 'form-actions' }, submit, status)),
      h('div', { class: 'panel-head' }, h('span', { class: 'spacer' }), previewNote), previewBox);
    postForm(form, {
      path: () => `/cycles${name.value.trim() ? `?name=${encodeURIComponent(name.value.trim())}` : ''}`,
      body: () => text.value, contentType: 'text/csv', submit, status, formError, busy: 'uploading…',
      onCreated: (res) => reloadAndShow({ kind: 'cycle', id: res.id }),
    });
    return form;
  }

  /** Generate a bank (POST /banks) and follow it on its worker until done. */
  function bankForm() {
    const seedCycles = state.cycles;
    const name = h('input', { type: 'text', id: 'bank-name', maxlength: 63, size: 28, placeholder: 'optional' });
    const seed = h('select', { id: 'bank-seed_cycle' }, seedCycles.map((c) => h('option', { value: c.id || c.name }, `${c.name}${c.builtin ? '' : ` (${c.id})`}`)));
    if (seedCycles.some((c) => c.name === 'hwfet')) seed.value = 'hwfet';
    const num = (id, placeholder, step = 'any') => h('input', { type: 'number', id, step, placeholder });
    const count = num('bank-count', '1000', 1);
    const km = num('bank-target_km', '161');
    const rng = num('bank-seed', '1', 1);
    const speedBin = num('bank-speed_bin_kmh', '2');
    const accelBin = num('bank-accel_bin_ms2', '0.25');
    const formError = h('div', { class: 'form-error', id: 'bank-form-error', role: 'alert' });
    const submit = h('button', { class: 'primary', type: 'submit', id: 'bank-submit' }, 'Generate');
    const status = h('span', { class: 'muted' });
    const progress = h('div', { class: 'status', id: 'bank-progress' });
    const form = h('form', { class: 'compact-form wide-form', id: 'bank-form', novalidate: true },
      h('div', { class: 'pagehead' }, h('h1', null, 'Generate a bank'),
        h('span', { class: 'muted' }, 'Markov cycles from a seed cycle\u2019s speed-acceleration statistics, each checked against the seed (thesis paper 3)')),
      h('fieldset', null, h('legend', null, 'Bank'),
        field('name', '/name', name),
        field('seed cycle', '/seed_cycle', seed, 'a built-in or uploaded cycle'),
        field('cycles', '/count', count, '1 to 10 000'),
        field('target km', '/target_km', km, 'length of each cycle, above 0 and at most 1000 km'),
        field('seed', '/seed', rng, 'random seed, 0 to 2^53 − 1: the same seed gives the same bank'),
        field('speed bin (km/h)', '/speed_bin_kmh', speedBin, 'transition-table bin (default 2)'),
        field('acceleration bin (m/s²)', '/accel_bin_ms2', accelBin, 'transition-table bin (default 0.25)'),
        formError, h('div', { class: 'form-actions' }, submit, status), progress));
    const body = () => {
      const b = { seed_cycle: seed.value };
      if (name.value.trim()) b.name = name.value.trim();
      for (const [k, i] of [['count', count], ['target_km', km], ['seed', rng], ['speed_bin_kmh', speedBin], ['accel_bin_ms2', accelBin]]) {
        if (i.value.trim() !== '') b[k] = numberOf(i);
      }
      return b;
    };
    async function follow(b) {
      const t0 = performance.now();
      for (;;) {
        clear(progress, h('span', { class: 'progress indeterminate' }, h('span')), h('span', null,
          `${b.id}: ${b.status}, ${duration((performance.now() - t0) / 1000) || '0 s'}`));
        if (b.status === 'done') { reloadAndShow({ kind: 'bank', id: b.id, index: 0 }); return; }
        if (b.status === 'failed' || b.status === 'cancelled') { clear(progress, h('span', { class: 'error-text' }, `${b.id} ${b.status}: ${b.error || ''}`)); return; }
        await new Promise((r) => setTimeout(r, 500));
        if (!shown.alive || !form.isConnected) return;
        try { b = await api(`/banks/${encodeURIComponent(b.id)}`); } catch (e) { clear(progress, h('span', { class: 'error-text' }, e.message)); return; }
      }
    }
    postForm(form, { path: '/banks', body, submit, status, formError, busy: 'queueing…', onCreated: (res) => follow(res) });
    return form;
  }

  async function loadLists() {
    const [presets, cycles, banks] = await Promise.all([
      state.presets ? state.presets : api('/presets', { signal: shown.signal }),
      apiList('/cycles').catch(() => []),
      apiList('/banks').catch(() => []),
    ]);
    state.presets = presets;
    const seen = new Set();
    state.cycles = [...cycles, ...(presets.cycles || []).map((c) => ({ ...c, id: c.id || c.name, builtin: true }))]
      .filter((c) => { const k = c.id || c.name; if (seen.has(k)) return false; seen.add(k); return true; });
    const bseen = new Set();
    state.banks = [...banks, ...(presets.banks || []).map((b) => ({ ...b, id: b.id || b.name, builtin: true }))]
      .filter((b) => { if (bseen.has(b.id)) return false; bseen.add(b.id); return true; });
  }

  (async () => {
    try {
      await loadLists();
      if (!shown.alive) return;
      if (!state.sel && state.cycles.length) state.sel = { kind: 'cycle', id: state.cycles[0].id || state.cycles[0].name };
      drawList();
      show();
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      clear(list, h('p', { class: 'error-text' }, e.message));
    }
  })();

  return { el, destroy: shown.end(destroyCharts) };
}

function card(k, v, unit, key) {
  return h('div', { class: 'card', dataset: { key } }, h('div', { class: 'k' }, k), h('div', { class: 'v' }, v, h('small', null, unit)));
}

/** A cycle's figures as the API computes them (GET /cycles/{id}). */
function cycleCards(c) {
  return h('div', { class: 'cards', id: 'cycle-cards' },
    card('distance', fmt(c.distance_km, 2), ' km', 'distance_km'),
    card('driving', fmt(driving(c), 0), ' s', 'driving_s'),
    card('parked (pauses)', fmt(parked(c), 0), ' s', 'parked_s'),
    card('mean speed', fmt(c.mean_speed_kmh, 2), ' km/h', 'mean_speed_kmh'),
    card('max speed', fmt(c.max_speed_kmh, 2), ' km/h', 'max_speed_kmh'),
    card('samples', fmt(c.samples, 0), ' at 1 Hz', 'samples'));
}

function driving(c) { return c.driving_s ?? c.drive_s ?? c.duration_s; }

function parked(c) {
  if (typeof c.parked_s === 'number') return c.parked_s;
  if (typeof c.pause_s === 'number') return c.pause_s;
  return (c.pauses || []).reduce((a, p) => a + (p.duration_s ?? p.seconds ?? 0), 0);
}

function pausesNote(c) {
  const p = c.pauses || [];
  return p.length ? `${p.length} parked pause${p.length > 1 ? 's' : ''} (compressed out of the trace)` : null;
}
