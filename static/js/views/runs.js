// Runs: the team's runs and other teams' shared runs, filterable, with live progress.
import { api, apiList } from '../api.js';
import { h, clear, fmt, money, badge, progressBar, duration, routeParams, setRouteParams, actionButton as uiActionButton } from '../ui.js';
import { strategyColor, STRATEGY } from '../charts.js';
import { runTeam, isMine, runVehicle, runSource, isActive, runProgress, lifeDays, totalCost } from '../model.js';

const POLL_ACTIVE_MS = 1500;
const POLL_IDLE_MS = 15000;

export function runsView() {
  const params = routeParams();
  const state = {
    runs: [],
    selected: new Set((params.get('sel') || '').split(',').filter(Boolean)),
    q: params.get('q') || '',
    status: params.get('status') || '',
    strategy: params.get('strategy') || '',
    scope: params.get('scope') || '',
    error: null,
    loaded: false,
  };
  let timer = null;
  let alive = true;

  const search = h('input', { type: 'search', placeholder: 'Filter name, team, vehicle, cycle, tag…', value: state.q,
    oninput: () => { state.q = search.value; sync(); draw(); } });
  const statusSel = select(['', 'queued', 'running', 'done', 'failed', 'cancelled'], state.status, 'any status',
    (v) => { state.status = v; sync(); draw(); });
  const stratSel = select(['', ...Object.keys(STRATEGY)], state.strategy, 'any strategy',
    (v) => { state.strategy = v; sync(); draw(); });
  const scopeSel = h('select', { id: 'runs-scope', onchange: () => { state.scope = scopeSel.value; sync(); draw(); } },
    h('option', { value: '' }, 'mine and shared'),
    h('option', { value: 'mine' }, 'mine only'),
    h('option', { value: 'others' }, 'other teams\u2019 shared'));
  scopeSel.value = state.scope;
  const compareBtn = h('button', { class: 'primary', id: 'compare-selected', disabled: true,
    onclick: () => { location.hash = `#/compare?runs=${[...state.selected].join(',')}`; } }, 'Compare selected');
  const count = h('span', { class: 'muted' });
  const tbody = h('tbody');
  const msg = h('div');

  const el = h('section', { class: 'runs-view' },
    h('div', { class: 'pagehead' }, h('h1', null, 'Runs'), count, h('span', { class: 'spacer' }),
      compareBtn, h('a', { class: 'button', href: '#/new' }, 'New run')),
    h('div', { class: 'filters' }, search, statusSel, stratSel, scopeSel),
    msg,
    h('div', null,
      h('table', { class: 'grid', id: 'runs-table' },
        h('thead', null, h('tr', null,
          h('th', { title: 'select for comparison' }, ''), h('th', null, 'team'), h('th', null, 'name'),
          h('th', null, 'vehicle'), h('th', null, 'cycle or bank'), h('th', null, 'strategy'),
          h('th', null, 'status'), h('th', { class: 'num' }, 'life (days)'), h('th', { class: 'num' }, 'total cost'),
          h('th', null, ''))),
        tbody)));

  function sync() {
    const p = new URLSearchParams();
    if (state.q) p.set('q', state.q);
    if (state.status) p.set('status', state.status);
    if (state.strategy) p.set('strategy', state.strategy);
    if (state.scope) p.set('scope', state.scope);
    setRouteParams('/runs', p);
  }

  function visible() {
    const q = state.q.trim().toLowerCase();
    return state.runs.filter((r) => {
      if (state.status && r.status !== state.status) return false;
      if (state.strategy && r.strategy !== state.strategy) return false;
      if (state.scope === 'mine' && !isMine(r)) return false;
      if (state.scope === 'others' && isMine(r)) return false;
      if (!q) return true;
      const src = runSource(r);
      const hay = [r.id, r.name, runTeam(r), runVehicle(r), src.name, r.strategy, ...(r.tags || [])].join(' ').toLowerCase();
      return q.split(/\s+/).every((w) => hay.includes(w));
    });
  }

  function draw() {
    const rows = visible();
    count.textContent = state.loaded ? `${rows.length} of ${state.runs.length}` : 'loading…';
    clear(msg);
    if (state.error) msg.append(h('p', { class: 'error-text' }, `Cannot list runs: ${state.error}`));
    else if (state.loaded && state.runs.length === 0) {
      msg.append(h('div', { class: 'empty-state' }, 'No runs yet. ', h('a', { href: '#/new' }, 'Start one'), '.'));
    }
    clear(tbody);
    for (const r of rows) tbody.append(row(r));
    for (const id of [...state.selected]) if (!state.runs.some((r) => r.id === id)) state.selected.delete(id);
    compareBtn.disabled = state.selected.size < 1;
    compareBtn.textContent = state.selected.size ? `Compare selected (${state.selected.size})` : 'Compare selected';
  }

  function row(r) {
    const mine = isMine(r);
    const src = runSource(r);
    const check = h('input', { type: 'checkbox', checked: state.selected.has(r.id), title: 'select for comparison',
      'aria-label': `select ${r.name}`,
      onchange: () => { if (check.checked) state.selected.add(r.id); else state.selected.delete(r.id); draw(); } });
    const life = lifeDays(r);
    const status = h('span', { class: 'status' }, badge(r.status));
    if (isActive(r)) {
      status.append(progressBar(runProgress(r)),
        h('span', { class: 'muted' }, `${r.days_done || 0} d${r.eta_s > 0 ? ` · ${duration(r.eta_s)} left` : ''}`));
    } else if (r.status === 'failed' && r.error) {
      status.title = r.error;
      status.append(h('span', { class: 'error-text', style: { maxWidth: '220px', overflow: 'hidden', textOverflow: 'ellipsis' } }, r.error));
    }
    const actions = h('td', { class: 'actions' },
      h('a', { class: 'button small', href: `#/runs/${encodeURIComponent(r.id)}` }, 'Open'));
    if (mine && isActive(r)) actions.append(actionButton('Cancel', () => api(`/runs/${r.id}/cancel`, { method: 'POST' })));
    if (mine) actions.append(actionButton('Delete', () => api(`/runs/${r.id}`, { method: 'DELETE' }), true));
    return h('tr', { dataset: { id: r.id, status: r.status } },
      h('td', null, check),
      h('td', null, runTeam(r), r.shared ? [' ', h('span', { class: 'badge shared', title: 'readable by every team' }, 'shared')] : null),
      h('td', null, h('a', { href: `#/runs/${encodeURIComponent(r.id)}` }, r.name), (r.tags || []).length
        ? h('div', { class: 'muted' }, r.tags.join(', ')) : null),
      h('td', null, runVehicle(r)),
      h('td', null, src.name, src.kind === 'bank' ? h('span', { class: 'muted' }, ' (bank)') : null),
      h('td', null, h('span', { class: 'swatch', style: { background: strategyColor(r.strategy) } }), r.strategy),
      h('td', null, status),
      h('td', { class: 'num', title: r.eol_reason ? `end of life: ${r.eol_reason}` : '' },
        life === null ? '–' : fmt(life, 0), r.eol_reason ? h('span', { class: 'muted' }, ` ${r.eol_reason}`) : null),
      h('td', { class: 'num' }, money(totalCost(r))),
      actions);
  }

  function actionButton(label, act, confirmFirst) {
    return uiActionButton(label, act, { confirmFirst, onError: (e) => { state.error = e.message; }, done: refresh });
  }

  async function refresh() {
    clearTimeout(timer);
    try {
      state.runs = await apiList('/runs');
      state.error = null;
    } catch (e) {
      state.error = e.message;
    }
    state.loaded = true;
    if (!alive) return;
    draw();
    const active = state.runs.some(isActive);
    timer = setTimeout(refresh, active ? POLL_ACTIVE_MS : POLL_IDLE_MS);
  }

  draw();
  refresh();
  return { el, destroy() { alive = false; clearTimeout(timer); } };
}

function select(values, current, anyLabel, onchange) {
  const s = h('select', { onchange: () => onchange(s.value) },
    values.map((v) => h('option', { value: v }, v || anyLabel)));
  s.value = current;
  return s;
}
