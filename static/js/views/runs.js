// Runs: the team's runs and other teams' shared runs, with live progress; filters by text,
// vehicle, cycle or bank, strategy, status and owner; columns sort; on request, a column per input
// that differs between the listed runs (their frozen snapshots, as the compare view's). The table
// is updated in place: a poll or a tick leaves unchanged rows (and the pointer on them) alone.
import { api, apiList } from '../api.js';
import { h, clear, badge, progressBar, duration, loading, routeParams, setRouteParams, actionButton as uiActionButton, whileShown } from '../ui.js';
import { strategyColor } from '../charts.js';
import { dataTable } from '../table.js';
import { runTeam, isMine, runVehicle, runSource, isActive, runProgress, lifeDays, totalCost, runCaveat } from '../model.js';
import { runSnapshot, flatParams, differingPaths, paramInfo, paramText, paramUsed } from '../params.js';

const POLL_ACTIVE_MS = 1500;
const POLL_IDLE_MS = 15000;
const FILTERS = ['status', 'strategy', 'vehicle', 'source', 'scope'];

export function runsView() {
  const params = routeParams();
  const state = {
    runs: [],
    selected: new Set((params.get('sel') || '').split(',').filter(Boolean)),
    q: params.get('q') || '',
    params: params.get('params') === '1',
    flats: new Map(),
    schema: [],
    error: null,
    loaded: false,
    sort: params.get('sort') ? { key: params.get('sort').replace(/^-/, ''), dir: params.get('sort').startsWith('-') ? -1 : 1 } : null,
  };
  for (const k of FILTERS) state[k] = params.get(k) || '';
  const shown = whileShown();

  const search = h('input', { type: 'search', placeholder: 'Filter name, team, vehicle, cycle, tag…', value: state.q,
    oninput: () => { state.q = search.value; sync(); draw(); } });
  const selects = {};
  const anyLabel = { status: 'any status', strategy: 'any strategy', vehicle: 'any vehicle', source: 'any cycle or bank', scope: 'mine and shared' };
  for (const k of FILTERS) {
    selects[k] = h('select', { id: `runs-${k}`, 'aria-label': anyLabel[k], onchange: () => { state[k] = selects[k].value; sync(); draw(); } });
  }
  const paramsBox = h('input', { type: 'checkbox', id: 'runs-params', checked: state.params,
    onchange: () => { state.params = paramsBox.checked; sync(); draw(); loadParams(); } });
  const compareBtn = h('button', { class: 'primary', id: 'compare-selected', disabled: true,
    onclick: () => { location.hash = `#/compare?runs=${[...state.selected].join(',')}`; } }, 'Compare selected');
  const count = h('span', { class: 'muted', id: 'runs-count' }, 'loading…');
  const msg = h('div', null, loading('runs'));
  const table = dataTable({ id: 'runs-table', className: 'grid', columns: [], key: (r) => r.id, sort: state.sort,
    row: (r) => ({ dataset: { id: r.id, status: r.status } }),
    onSort: (s) => { state.sort = s; sync(); } });

  const el = h('section', { class: 'runs-view' },
    h('div', { class: 'pagehead' }, h('h1', null, 'Runs'), count, h('span', { class: 'spacer' }),
      compareBtn, h('a', { class: 'button', href: '#/new' }, 'New run')),
    h('div', { class: 'filters' }, search, FILTERS.map((k) => selects[k]),
      h('label', { title: 'a column for each input (vehicle field, price, strategy parameter, DP grid) that differs between the runs listed' },
        paramsBox, 'parameter columns')),
    msg,
    h('div', { class: 'table-wrap' }, table.el));

  function sync() {
    const p = new URLSearchParams();
    if (state.q) p.set('q', state.q);
    for (const k of FILTERS) if (state[k]) p.set(k, state[k]);
    if (state.params) p.set('params', '1');
    if (state.sort) p.set('sort', `${state.sort.dir < 0 ? '-' : ''}${state.sort.key}`);
    setRouteParams('/runs', p);
  }

  const sourceKey = (r) => { const s = runSource(r); return s.name ? `${s.kind} ${s.name}` : ''; };
  const valueOf = { status: (r) => r.status, strategy: (r) => r.strategy, vehicle: (r) => runVehicle(r), source: sourceKey };

  /** The filter menus offer the values the listed runs have (and keep a chosen one). */
  function drawFilters() {
    for (const k of FILTERS) {
      const values = k === 'scope' ? ['mine', 'others']
        : [...new Set([...state.runs.map(valueOf[k]).filter(Boolean), state[k]].filter(Boolean))].sort();
      const labels = { mine: 'mine only', others: 'other teams\u2019 shared' };
      const sig = values.join('|');
      if (selects[k].dataset.sig !== sig) {
        selects[k].dataset.sig = sig;
        clear(selects[k], h('option', { value: '' }, anyLabel[k]), values.map((v) => h('option', { value: v }, labels[v] || v)));
      }
      selects[k].value = state[k];
    }
  }

  function visible() {
    const q = state.q.trim().toLowerCase();
    return state.runs.filter((r) => {
      for (const k of ['status', 'strategy', 'vehicle', 'source']) if (state[k] && valueOf[k](r) !== state[k]) return false;
      if (state.scope === 'mine' && !isMine(r)) return false;
      if (state.scope === 'others' && isMine(r)) return false;
      if (!q) return true;
      const hay = [r.id, r.name, runTeam(r), runVehicle(r), runSource(r).name, r.strategy, ...(r.tags || [])].join(' ').toLowerCase();
      return q.split(/\s+/).every((w) => hay.includes(w));
    });
  }

  function statusCell(r) {
    const status = h('span', { class: 'status' }, badge(r.status));
    if (isActive(r)) {
      status.append(progressBar(runProgress(r)),
        h('span', { class: 'muted' }, `${r.days_done || 0} d${r.eta_s > 0 ? ` · ${duration(r.eta_s)} left` : ''}`));
    } else if (r.status === 'failed' && r.error) {
      status.title = r.error;
      status.append(h('span', { class: 'error-text', style: { maxWidth: '220px', overflow: 'hidden', textOverflow: 'ellipsis' } }, r.error));
    }
    return status;
  }

  function actions(r) {
    const mine = isMine(r);
    const td = [h('a', { class: 'button small', href: `#/runs/${encodeURIComponent(r.id)}` }, 'Open')];
    if (mine && isActive(r)) td.push(actionButton('Cancel', () => api(`/runs/${r.id}/cancel`, { method: 'POST' })));
    if (mine) td.push(actionButton('Delete', () => api(`/runs/${r.id}`, { method: 'DELETE' }), true));
    return h('span', { class: 'actions' }, td);
  }

  function paramColumns(rows) {
    if (!state.params) return [];
    const flats = rows.map((r) => state.flats.get(r.id)).filter(Boolean);
    if (flats.length < 2) return [];
    // vehicle, drive, prices and max days have columns of their own
    return differingPaths(flats).filter((p) => !['/inputs/vehicle', '/inputs/drive', '/inputs/prices', '/max_days'].includes(p)).map((p) => {
      const info = paramInfo(p, state.schema, 'currency');
      return {
        key: `param:${p}`, group: 'inputs that differ', label: `${info.label}${info.unit ? ` (${info.unit})` : ''}`, title: info.title,
        value: (r) => { const f = state.flats.get(r.id); return f ? f[p] : null; }, format: paramText,
        cell: (r, text) => (paramUsed(p, r.strategy) ? text : h('span', { class: 'muted', title: `not read by ${r.strategy}` }, text)),
      };
    });
  }

  function columns(rows) {
    return [
      { key: 'select', label: '', sortable: false, title: 'select for comparison', cell: (r) => {
        const check = h('input', { type: 'checkbox', checked: state.selected.has(r.id), title: 'select for comparison', 'aria-label': `select ${r.name}`,
          onchange: () => { if (check.checked) state.selected.add(r.id); else state.selected.delete(r.id); drawCompare(); } });
        return check;
      } },
      { key: 'team', label: 'team', value: (r) => runTeam(r),
        cell: (r, t) => [t, r.shared ? [' ', h('span', { class: 'badge shared', title: 'readable by every team' }, 'shared')] : null] },
      { key: 'name', label: 'name', value: (r) => r.name, cell: (r) => [h('a', { href: `#/runs/${encodeURIComponent(r.id)}` }, r.name),
        (r.tags || []).length ? h('div', { class: 'muted' }, r.tags.join(', ')) : null] },
      { key: 'vehicle', label: 'vehicle', value: (r) => runVehicle(r) },
      { key: 'source', label: 'cycle or bank', value: (r) => runSource(r).name,
        cell: (r, t) => [t, runSource(r).kind === 'bank' ? h('span', { class: 'muted' }, ' (bank)') : null] },
      { key: 'prices', label: 'prices', value: (r) => (r.inputs && r.inputs.prices) || '', cell: (r, t) => t || h('span', { class: 'muted' }, 'vehicle\u2019s') },
      { key: 'strategy', label: 'strategy', value: (r) => r.strategy,
        cell: (r, t) => [h('span', { class: 'swatch', style: { background: strategyColor(r.strategy) } }), t] },
      { key: 'max_days', label: 'max days', num: true, format: 'int', value: (r) => r.max_days || null, title: 'empty: until end of life' },
      { key: 'status', label: 'status', value: (r) => r.status, cell: (r) => statusCell(r) },
      { key: 'life', label: 'life (days)', num: true, format: 'int', value: (r) => lifeDays(r),
        cell: (r, t) => h('span', { title: r.eol_reason ? `end of life: ${r.eol_reason}` : '' }, t, r.eol_reason ? h('span', { class: 'muted' }, ` ${r.eol_reason}`) : null) },
      { key: 'total', label: 'total cost', num: true, format: 'money', value: (r) => totalCost(r),
        cell: (r, t) => { const c = runCaveat(r); return [t, c ? h('div', { class: 'caveat-note', title: c.long }, c.short) : null]; } },
      ...paramColumns(rows),
      { key: 'actions', label: '', sortable: false, cell: (r) => actions(r) },
    ];
  }

  function drawCompare() {
    compareBtn.disabled = state.selected.size < 1;
    compareBtn.textContent = state.selected.size ? `Compare selected (${state.selected.size})` : 'Compare selected';
  }

  function draw() {
    const rows = visible();
    count.textContent = state.loaded ? `${rows.length} of ${state.runs.length}` : 'loading…';
    clear(msg);
    if (!state.loaded) msg.append(loading('runs'));
    else if (state.error) msg.append(h('p', { class: 'error-text' }, `Cannot list runs: ${state.error}`));
    else if (state.runs.length === 0) msg.append(h('div', { class: 'empty-state' }, 'No runs yet. ', h('a', { href: '#/new' }, 'Start one'), '.'));
    if (state.loaded) drawFilters();
    table.update(rows, columns(rows));
    for (const id of [...state.selected]) if (state.loaded && !state.runs.some((r) => r.id === id)) state.selected.delete(id);
    drawCompare();
  }

  function actionButton(label, act, confirmFirst) {
    return uiActionButton(label, act, { confirmFirst, onError: (e) => { state.error = e.message; }, done: refresh });
  }

  /** The snapshots of the listed runs (once each; frozen), for the parameter columns. */
  let paramsReq = 0;
  async function loadParams() {
    if (!state.params) return;
    const mine = ++paramsReq;
    if (!state.schema.length) state.schema = (await api('/presets').catch(() => ({}))).vehicle_schema || [];
    const need = visible().filter((r) => !state.flats.has(r.id));
    for (let i = 0; i < need.length; i += 6) {
      await Promise.all(need.slice(i, i + 6).map((r) => runSnapshot(r.id, r).then((s) => state.flats.set(r.id, flatParams(r, s))).catch(() => null)));
      if (!shown.alive || mine !== paramsReq) return;
    }
    if (need.length) draw();
  }

  async function refresh() {
    shown.cancel('poll');
    try {
      state.runs = await apiList('/runs');
      state.error = null;
    } catch (e) {
      state.error = e.message;
    }
    state.loaded = true;
    if (!shown.alive) return;
    draw();
    loadParams();
    const active = state.runs.some(isActive);
    shown.later('poll', refresh, active ? POLL_ACTIVE_MS : POLL_IDLE_MS);
  }

  draw();
  refresh();
  return { el, destroy: shown.end() };
}
