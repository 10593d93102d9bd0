// Run detail: degradation, daily cost by component (stacked, moving average), cumulative cost,
// SOC, hydrogen and grid energy against day, and a kept day's power split and SOC against time.
// The days come in one request limited to the plotted fields; while the run computes, the run is
// polled and only the new days are fetched and appended.
import { api, fetchDays, ApiError } from '../api.js';
import { h, clear, fmt, money, badge, progressBar, duration, when, routeParams, setRouteParams, whileShown } from '../ui.js';
import { chart, emptyChart, COMPONENT, movingAverage, cumulative, stack, strategyColor, STRATEGY } from '../charts.js';
import { drawDayProfile, hasProfile, profileNote as dayNote } from '../profile.js';
import { isMine, isActive, runProgress, runVehicle, runSource, runTeam, runInputs, currencyOf, runCaveat } from '../model.js';
import { serverCsv } from '../download.js';

export const DAY_FIELDS = ['cost_h2', 'cost_battery', 'cost_grid', 'cost_fc', 'cost_replacement', 'cost_total',
  'delta_b', 'delta_fc', 'soc_end_drive', 'soc_min', 'h2_kg', 'grid_kwh', 'infeasible_s'];
const STACK = ['h2', 'grid', 'battery', 'fc', 'replacement']; // bottom to top
const POLL_MS = 1000;

export function detailView(id) {
  const t0 = performance.now();
  const phases = {};
  const mark = (k) => { phases[k] = Math.round(performance.now() - t0); };
  window.phevTimings = window.phevTimings || {};
  const params = routeParams();
  const state = { run: null, cols: null, ma: Number(params.get('ma')) || 30, profileDay: Number(params.get('day')) || null, currency: '' };
  const shown = whileShown();
  let charts = [];
  let profileCharts = [];

  const title = h('h1', null, id);
  const headBadges = h('span', { class: 'status' });
  const actions = h('span');
  const progress = h('div', { class: 'status', id: 'run-progress' });
  const meta = h('p', { class: 'muted', id: 'run-meta' });
  const cards = h('div', { class: 'cards', id: 'run-cards' });
  const err = h('div');
  const maSel = h('select', { title: 'moving-average window', onchange: () => { state.ma = Number(maSel.value); syncUrl(); drawDays(); } },
    [7, 30, 90, 180].map((n) => h('option', { value: n }, `${n}-day average`)));
  maSel.value = String(state.ma);

  const panels = {
    cost: panel('Daily cost by component', 'daily-cost', 'stacked; drag across any chart to zoom all, double-click to reset', maSel),
    degradation: panel('Degradation', 'degradation', 'end of life at δ = 1'),
    cumulative: panel('Cumulative cost', 'cumulative-cost'),
    soc: panel('State of charge', 'soc', 'end of drive and minimum of each day'),
    energy: panel('Hydrogen and grid energy per day', 'energy', 'grid energy at the wall'),
  };
  const daySel = h('select', { id: 'profile-day', onchange: () => { state.profileDay = Number(daySel.value); syncUrl(); loadProfile(); } });
  const dayInput = h('input', { type: 'number', min: 1, step: 1, placeholder: 'day', style: { width: '80px' }, title: 'any day kept with a profile',
    onchange: () => { const d = Number(dayInput.value); if (d >= 1) { state.profileDay = d; syncUrl(); loadProfile(); } } });
  const profileNote = h('span', { class: 'note', id: 'profile-note' });
  panels.profile = panel('Power split and SOC over the day\u2019s drive', 'profile', null, profileNote, h('span', { class: 'inline' }, 'day ', daySel, ' or ', dayInput));
  panels.profile.el.classList.add('wide');
  panels.cost.el.classList.add('wide');
  const socBody = h('div', { class: 'chart', id: 'chart-profile-soc' });
  panels.profile.el.append(socBody);

  const el = h('section', { class: 'detail-view' },
    h('div', { class: 'pagehead' }, h('a', { href: '#/runs' }, '\u2190 Runs'), title, headBadges, h('span', { class: 'spacer' }), actions),
    progress, meta, err, cards,
    h('div', { class: 'charts' }, Object.values(panels).map((p) => p.el)));

  function panel(name, key, note, ...controls) {
    const body = h('div', { class: 'chart', id: `chart-${key}` });
    const p = h('div', { class: 'panel', dataset: { panel: key } },
      h('div', { class: 'panel-head' }, h('h2', null, name), note ? h('span', { class: 'note' }, note) : null,
        h('span', { class: 'spacer' }), controls),
      body);
    return { el: p, body, key };
  }

  function syncUrl() {
    const p = new URLSearchParams();
    if (state.ma !== 30) p.set('ma', state.ma);
    if (state.profileDay) p.set('day', state.profileDay);
    setRouteParams(`/runs/${encodeURIComponent(id)}`, p);
  }

  function drawHead() {
    const r = state.run;
    title.textContent = r.name;
    document.title = `${r.name} · phevlife`;
    clear(headBadges, badge(r.status), r.shared ? h('span', { class: 'badge shared' }, 'shared') : null,
      h('span', null, h('span', { class: 'swatch', style: { background: strategyColor(r.strategy) } }), r.strategy,
        STRATEGY[r.strategy] ? h('span', { class: 'muted' }, ` (${STRATEGY[r.strategy].label})`) : null),
      runCaveat(r) ? h('span', { class: 'caveat-note', id: 'run-caveat', title: runCaveat(r).long }, runCaveat(r).short) : null);
    clear(actions).append(h('a', { class: 'button', href: `#/compare?runs=${encodeURIComponent(r.id)}` }, 'Compare with…'));
    if (isMine(r) && isActive(r)) {
      actions.append(' ', h('button', { type: 'button', id: 'cancel-run', onclick: async () => {
        try { await api(`/runs/${r.id}/cancel`, { method: 'POST' }); } catch (e) { showError(e); }
        poll();
      } }, 'Cancel'));
    }
    clear(progress);
    if (isActive(r)) {
      progress.append(progressBar(runProgress(r)), h('span', null, `${r.status}: ${r.days_done || 0} days computed`
        + `${r.max_days ? ` of at most ${r.max_days}` : ''}${r.eta_s > 0 ? `, about ${duration(r.eta_s)} left` : ''}`));
    } else if (r.status === 'failed') {
      progress.append(h('span', { class: 'error-text' }, `failed: ${r.error || 'no message'}`));
    }
    const src = runSource(r);
    const inp = runInputs(r);
    meta.textContent = [
      `${runTeam(r)} · ${r.id}`,
      `vehicle ${runVehicle(r)}`,
      inp.prices ? `prices ${inp.prices}` : null,
      `${src.kind} ${src.name}`,
      r.max_days ? `max ${r.max_days} days` : 'until end of life',
      r.created_at ? `created ${when(r.created_at)}` : null,
      (r.tags || []).length ? `tags ${r.tags.join(', ')}` : null,
    ].filter(Boolean).join(' · ');
    drawCards();
  }

  function drawCards() {
    const r = state.run;
    const s = r.summary || {};
    const c = state.cols;
    const n = c ? c.day.length : 0;
    const last = (k) => (n ? c[k][n - 1] : null);
    const cur = state.currency ? ` ${state.currency}` : '';
    const total = s.cost_total ?? (c ? c.cost_total.reduce((a, b) => a + (b || 0), 0) : null);
    const days = s.days ?? n;
    const items = [
      ['life', days ? `${fmt(days, 0)}` : '–', ` days${r.eol_reason || s.eol_reason ? ` · ${r.eol_reason || s.eol_reason}` : ''}`],
      ['total cost', money(total), cur],
      ['mean daily cost', days ? fmt(total / days, 2) : '–', `${cur}/day`],
      ['hydrogen', fmt(s.h2_kg ?? sum(c, 'h2_kg'), 1), ' kg'],
      ['grid energy', fmt(s.grid_kwh ?? sum(c, 'grid_kwh'), 0), ' kWh'],
      ['battery δ', fmt(s.delta_b ?? last('delta_b'), 3), ''],
      ['fuel-cell δ', fmt(s.delta_fc ?? last('delta_fc'), 3), ''],
      ['infeasible days', fmt(s.infeasible_days ?? (c ? c.infeasible_s.filter((x) => x > 0).length : null), 0), ''],
    ];
    if (s.replacements) items.push(['pack replacements', fmt(s.replacements, 0), '']);
    if (s.compute_ms !== undefined) items.push(['compute', duration(s.compute_ms / 1000) || '0 s', '']);
    clear(cards, items.map(([k, v, unit]) => h('div', { class: 'card' }, h('div', { class: 'k' }, k),
      h('div', { class: 'v' }, v, h('small', null, unit)))));
  }

  function destroyCharts() {
    for (const u of charts) u.phevDestroy();
    charts = [];
  }

  /** Builds the day charts' data from the columns. */
  function dayData() {
    const c = state.cols;
    const x = c.day;
    const comp = { h2: c.cost_h2, battery: c.cost_battery, grid: c.cost_grid, fc: c.cost_fc, replacement: c.cost_replacement };
    const stacked = stack(STACK.map((k) => comp[k]));
    const running = c.cost_total.map((t, i) => (t ?? 0) - (c.cost_replacement[i] ?? 0));
    const ma = movingAverage(running, state.ma);
    const cum = { total: cumulative(c.cost_total) };
    for (const k of STACK) cum[k] = cumulative(comp[k]);
    return { x, comp, stacked, ma, cum };
  }

  function drawDays() {
    destroyCharts();
    const c = state.cols;
    if (!c || c.day.length === 0) {
      const msg = state.run && isActive(state.run) ? 'No day computed yet; the charts fill in as the run computes.' : 'This run has no days.';
      for (const k of ['degradation', 'cost', 'cumulative', 'soc', 'energy']) emptyChart(panels[k].body, msg);
      return;
    }
    for (const k of ['degradation', 'cost', 'cumulative', 'soc', 'energy']) clear(panels[k].body);
    const d = dayData();
    const cur = state.currency ? `${state.currency}` : 'money';
    const hasRepl = c.cost_replacement.some((v) => v > 0);
    const group = `run-${id}`;
    const x = { label: 'day' };
    const url = `/runs/${encodeURIComponent(id)}/days?fields=${['day', ...DAY_FIELDS].join(',')}`;
    const csv = () => [serverCsv(url, 'days')];
    const src = { csv, sources: [url] };

    charts.push(chart(panels.degradation.body, {
      name: 'degradation', group, x, ...src, y: { label: 'degradation δ (–)', min: 0 },
      series: [
        { label: 'battery δ_b', color: COMPONENT.battery.color, width: 2 },
        { label: 'fuel cell δ_fc', color: COMPONENT.fc.color, width: 2 },
      ],
      data: [d.x, c.delta_b, c.delta_fc],
    }));

    // Stacked daily cost: the y range follows the running cost, so a pack replacement shows as a
    // bar running off the top instead of flattening every other day.
    const running = d.stacked[STACK.indexOf('fc')];
    let top = 0;
    for (const v of running) if (v > top) top = v;
    const series = STACK.map((k, i) => ({
      label: COMPONENT[k].label, color: COMPONENT[k].color, width: 0.5, fill: `${COMPONENT[k].color}b0`, raw: d.comp[k], digits: 2,
      show: k !== 'replacement' || hasRepl,
    }));
    series.push({ label: `${state.ma}-day moving average${hasRepl ? ' (excl. replacement)' : ''}`, color: '#212529', width: 2, digits: 2 });
    charts.push(chart(panels.cost.body, {
      name: 'daily-cost', group, x, ...src, y: { label: `daily cost (${cur}/day)`, min: 0, clip: top || 1 },
      series,
      bands: STACK.slice(1).map((k, i) => ({ series: [i + 2, i + 1] })),
      data: [d.x, ...d.stacked, d.ma],
    }));

    charts.push(chart(panels.cumulative.body, {
      name: 'cumulative-cost', group, x, ...src, y: { label: `cumulative cost (${cur})` },
      series: [
        { label: 'total', color: COMPONENT.total.color, width: 2, digits: 0 },
        ...STACK.filter((k) => k !== 'replacement' || hasRepl).map((k) => ({ label: COMPONENT[k].label, color: COMPONENT[k].color, digits: 0 })),
      ],
      data: [d.x, d.cum.total, ...STACK.filter((k) => k !== 'replacement' || hasRepl).map((k) => d.cum[k])],
    }));

    charts.push(chart(panels.soc.body, {
      name: 'soc', group, x, ...src, y: { label: 'SOC (–)', min: 0, max: 1, digits: 1 },
      series: [
        { label: 'end of drive', color: '#1c7ed6', width: 1.5 },
        { label: 'minimum', color: '#e8590c', width: 1, dash: [4, 2] },
      ],
      data: [d.x, c.soc_end_drive, c.soc_min],
    }));

    charts.push(chart(panels.energy.body, {
      name: 'energy', group, x, ...src, y: { label: 'hydrogen (kg/day)', min: 0 }, y2: { label: 'grid (kWh/day)', min: 0 },
      series: [
        { label: 'hydrogen', color: COMPONENT.h2.color, digits: 3 },
        { label: 'grid at the wall', color: COMPONENT.grid.color, scale: 'y2', digits: 2 },
      ],
      data: [d.x, c.h2_kg, c.grid_kwh],
    }));

    // A click on any day chart opens the nearest kept profile.
    for (const u of charts) {
      u.over.addEventListener('click', () => {
        const i = u.cursor.idx;
        if (i === null || i === undefined) return;
        const day = u.data[0][i];
        const kept = profileDays();
        const near = kept.reduce((b, k) => (Math.abs(k - day) < Math.abs(b - day) ? k : b), kept[0]);
        if (near && near !== state.profileDay) { state.profileDay = near; syncUrl(); fillDaySelect(); loadProfile(); }
      });
    }
  }

  /** Updates the day charts in place with new data (live runs). */
  function updateDays() {
    if (!charts.length) { drawDays(); return; }
    const d = dayData();
    const c = state.cols;
    const byName = Object.fromEntries(charts.map((u) => [u.phev.name, u]));
    const hasRepl = c.cost_replacement.some((v) => v > 0);
    if (hasRepl && !byName['cumulative-cost'].series.some((s) => s.label === COMPONENT.replacement.label)) { drawDays(); return; }
    byName.degradation.setData([d.x, c.delta_b, c.delta_fc]);
    const cost = byName['daily-cost'];
    const raw = STACK.map((k) => d.comp[k]);
    cost.series.slice(1, 1 + STACK.length).forEach((s, i) => { s.value = rawValue(raw[i]); });
    let top = 0;
    for (const v of d.stacked[STACK.indexOf('fc')]) if (v > top) top = v;
    cost.phev.cfg.y.clip = top || 1;
    cost.setData([d.x, ...d.stacked, d.ma]);
    byName['cumulative-cost'].setData([d.x, d.cum.total, ...STACK.filter((k) => k !== 'replacement' || hasRepl).map((k) => d.cum[k])]);
    byName.soc.setData([d.x, c.soc_end_drive, c.soc_min]);
    byName.energy.setData([d.x, c.h2_kg, c.grid_kwh]);
  }

  function rawValue(raw) {
    return (u, v, si, i) => (i === null || raw[i] === null || raw[i] === undefined ? '–' : Number(raw[i]).toFixed(2));
  }

  /** Days kept with a profile: the first, every 100th, the last and the run's profile_days. */
  function profileDays() {
    const r = state.run;
    const n = state.cols ? state.cols.day.length : r.days_done || 0;
    if (Array.isArray(r.profile_days_kept)) return r.profile_days_kept;
    const set = new Set();
    if (n >= 1) set.add(1);
    for (let d = 100; d <= n; d += 100) set.add(d);
    if (!isActive(r) && n >= 1) set.add(n);
    for (const d of state.keptExtra || []) if (d <= n) set.add(d);
    return [...set].sort((a, b) => a - b);
  }

  let daySelKey = '';
  function fillDaySelect() {
    const kept = profileDays();
    const cur = state.profileDay;
    const key = `${kept.join(',')}|${cur}`;
    if (key === daySelKey) return;
    daySelKey = key;
    clear(daySel, kept.map((d) => h('option', { value: d }, `day ${d}`)));
    if (cur && !kept.includes(cur)) daySel.append(h('option', { value: cur }, `day ${cur}`));
    if (cur) daySel.value = String(cur);
  }

  let profileReq = 0;
  async function loadProfile() {
    const day = state.profileDay;
    const mine = ++profileReq;
    if (!day) { emptyChart(panels.profile.body, 'No kept day yet.'); return; }
    profileNote.textContent = 'loading…';
    try {
      const res = await api(`/runs/${encodeURIComponent(id)}/days/${day}`, { signal: shown.signal });
      if (!shown.alive || mine !== profileReq) return;
      drawProfile(res && (res.day !== undefined ? res : res.item || res));
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError' || mine !== profileReq) return;
      dropProfile();
      emptyChart(panels.profile.body, e instanceof ApiError && e.status === 404 ? `Day ${day} has not been computed.` : `Cannot load day ${day}: ${e.message}`);
      profileNote.textContent = '';
    }
  }

  function dropProfile() {
    for (const u of profileCharts) u.phevDestroy();
    profileCharts = [];
    clear(socBody);
  }

  function drawProfile(d) {
    dropProfile();
    if (!hasProfile(d)) {
      emptyChart(panels.profile.body, `Day ${d ? d.day : state.profileDay} has no stored profile (profiles are kept for the first day, every 100th, the last and the run\u2019s profile_days).`);
      profileNote.textContent = '';
      return;
    }
    clear(panels.profile.body);
    profileNote.textContent = dayNote(d, state.currency);
    profileCharts = drawDayProfile(panels.profile.body, socBody, d, `profile-${id}`, [`/runs/${encodeURIComponent(id)}/days/${d.day}`]);
  }

  function showError(e) {
    clear(err).append(h('p', { class: 'error-text' }, e.message));
  }

  async function loadDays(from) {
    const cols = await fetchDays(id, DAY_FIELDS, from, null, shown.signal);
    if (!state.cols || from === 1) { state.cols = cols; return cols.day.length; }
    for (const k of Object.keys(state.cols)) state.cols[k].push(...cols[k]);
    return cols.day.length;
  }

  async function poll() {
    shown.cancel('poll');
    if (!shown.alive) return;
    try {
      const r = await api(`/runs/${encodeURIComponent(id)}`, { signal: shown.signal });
      if (!shown.alive) return;
      const had = state.cols ? state.cols.day.length : 0;
      state.run = r;
      if ((r.days_done || 0) > had) {
        const got = await loadDays(had + 1);
        if (!shown.alive) return;
        if (got > 0) {
          updateDays();
          if (!state.profileDay) state.profileDay = profileDays()[0] || null;
          if (!profileCharts.length && state.profileDay && state.profileDay <= state.cols.day.length) loadProfile();
        }
      }
      fillDaySelect();
      drawHead();
      if (isActive(r)) shown.later('poll', poll, POLL_MS);
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      showError(e);
      shown.later('poll', poll, POLL_MS * 5);
    }
  }

  async function start() {
    try {
      // The run (with its frozen inputs, for the currency and the kept days), its days and the
      // first kept day's profile, in parallel.
      const r = await api(`/runs/${encodeURIComponent(id)}`, { query: { snapshot: 1 }, signal: shown.signal });
      if (!shown.alive) return;
      const hasDays = (r.days_done || 0) >= 1;
      if (!state.profileDay && hasDays) state.profileDay = 1;
      if (state.profileDay > (r.days_done || 0)) state.profileDay = hasDays ? 1 : null;
      const profP = hasDays ? loadProfile() : Promise.resolve();
      if (hasDays) await loadDays(1);
      else state.cols = emptyCols();
      if (!shown.alive) return;
      mark('data');
      state.run = r;
      state.currency = currencyOf(r, null);
      if (r.snapshot) {
        state.keptExtra = r.snapshot.profile_days || [];
        delete r.snapshot;
      }
      const kept = () => profileDays();
      drawHead();
      drawDays();
      drawCards();
      fillDaySelect();
      if (!state.profileDay && kept().length) { state.profileDay = kept()[0]; fillDaySelect(); loadProfile(); }
      else if (!state.profileDay) emptyChart(panels.profile.body, 'No kept day yet.');
      mark('charts');
      await profP;
      mark('profile');
      await new Promise((res) => requestAnimationFrame(() => res()));
      if (!shown.alive) return;
      window.phevTimings.detail = { ms: performance.now() - t0, t0, days: state.cols.day.length, id, phases };
      el.dataset.ready = '1';
      if (isActive(r)) shown.later('poll', poll, POLL_MS);
    } catch (e) {
      if (!shown.alive || e.name === 'AbortError') return;
      if (e instanceof ApiError && e.status === 404) {
        clear(el).append(h('div', { class: 'empty-state' }, `No run ${id} (it may have been deleted, or belong to another team and not be shared). `,
          h('a', { href: '#/runs' }, 'Back to runs')));
      } else showError(e);
    }
  }

  start();
  return {
    el,
    destroy: shown.end(() => {
      destroyCharts();
      dropProfile();
    }),
  };
}

function emptyCols() {
  const c = { day: [] };
  for (const f of DAY_FIELDS) c[f] = [];
  return c;
}

function sum(c, k) {
  return c ? c[k].reduce((a, b) => a + (b || 0), 0) : null;
}
