// Reading run objects of GET /runs and /runs/{id} the same way everywhere.
import { session } from './session.js';

/** The team a run belongs to (a name). */
export function runTeam(r) {
  return r.team_name || (typeof r.team === 'string' ? r.team : r.team && r.team.name) || '';
}

/** Whether the caller's team owns the run (so may cancel, delete, change it). */
export function isMine(r) {
  if (typeof r.mine === 'boolean') return r.mine;
  if (typeof r.owned === 'boolean') return r.owned;
  const t = session.team;
  if (!t) return false;
  if (r.team_id !== undefined && t.id !== undefined) return String(r.team_id) === String(t.id);
  return runTeam(r) === t.name;
}

export function runInputs(r) {
  return r.inputs || {};
}

export function runVehicle(r) {
  const v = runInputs(r).vehicle ?? r.vehicle;
  return typeof v === 'string' ? v : (v && (v.name || v.id)) || '';
}

/** "cycle udds" or "bank hwfet-161". */
export function runSource(r) {
  const i = runInputs(r);
  const c = i.cycle ?? r.cycle;
  const b = i.bank ?? r.bank;
  const name = (x) => (typeof x === 'string' ? x : (x && (x.name || x.id)) || '');
  if (c) return { kind: 'cycle', name: name(c) };
  if (b) return { kind: 'bank', name: name(b) };
  return { kind: '', name: '' };
}

export function isActive(r) {
  return r.status === 'queued' || r.status === 'running';
}

/** Progress in [0, 1]. */
export function runProgress(r) {
  if (r.status === 'done') return 1;
  if (typeof r.progress === 'number') return r.progress;
  if (r.max_days) return (r.days_done || 0) / r.max_days;
  return 0;
}

export function lifeDays(r) {
  if (r.summary && typeof r.summary.days === 'number') return r.summary.days;
  return r.days_done ?? null;
}

export function totalCost(r) {
  return r.summary && typeof r.summary.cost_total === 'number' ? r.summary.cost_total : null;
}

/** The currency of a run's prices: from its snapshot, else the preset it names. */
export function currencyOf(r, presets) {
  const snap = r.snapshot && r.snapshot.prices;
  if (snap && snap.currency) return snap.currency;
  if (r.currency) return r.currency;
  const name = runInputs(r).prices;
  const p = presets && (presets.prices || []).find((x) => x.name === name);
  if (p && p.prices && p.prices.currency) return p.prices.currency;
  if (presets && !name) {
    const v = (presets.vehicles || []).find((x) => x.name === runInputs(r).vehicle);
    const q = v && (presets.prices || []).find((x) => x.name === v.prices);
    if (q && q.prices && q.prices.currency) return q.prices.currency;
  }
  return '';
}
