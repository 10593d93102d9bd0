// Reading run objects of GET /runs and /runs/{id} the same way everywhere. The service always
// sends team_name, mine, inputs ({vehicle, prices, cycle | bank}: names or ids), progress and
// days_done (the Run schema of /api/v1/openapi.json); only what it sends is read.

/** The team a run belongs to (a name). */
export function runTeam(r) {
  return r.team_name || '';
}

/** Whether the caller's team owns the run (so may cancel, delete, change it). */
export function isMine(r) {
  return r.mine === true;
}

export function runInputs(r) {
  return r.inputs || {};
}

export function runVehicle(r) {
  return runInputs(r).vehicle || '';
}

/** "cycle udds" or "bank hwfet-161". */
export function runSource(r) {
  const i = runInputs(r);
  if (i.cycle) return { kind: 'cycle', name: i.cycle };
  if (i.bank) return { kind: 'bank', name: i.bank };
  return { kind: '', name: '' };
}

export function isActive(r) {
  return r.status === 'queued' || r.status === 'running';
}

/** Progress in [0, 1]. */
export function runProgress(r) {
  if (r.status === 'done') return 1;
  return typeof r.progress === 'number' ? r.progress : 0;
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

/**
 * Why a run's costs must not be read as a result to beat: days it did not fully drive
 * (infeasible_s > 0: the trace was not followed, so its energy and cost are too low) and the
 * unmanaged strategy (u = 0, a reference that ignores the fuel cell). null when neither applies.
 * {short (for legends and table cells), long (a tooltip), infeasibleDays}
 */
export function runCaveat(r) {
  const s = r.summary || {};
  const n = s.infeasible_days || 0;
  const parts = [];
  const long = [];
  if (r.strategy === 'unmanaged') {
    parts.push('unmanaged');
    long.push('unmanaged (u = 0): a reference that does not manage the fuel cell');
  }
  if (n > 0) {
    parts.push(`${n} d not fully driven`);
    long.push(`${n} of ${s.days ?? r.days_done} days not fully driven (infeasible_s > 0): the trace was not followed, so the cost is not comparable`);
  }
  if (!parts.length) return null;
  return { short: `\u26a0 ${parts.join(', ')}`, long: long.join('; '), infeasibleDays: n };
}

/**
 * The time left of a sweep or study, which the API does not estimate (runs have eta_s): from the
 * items done between the polls of the last ETA_WINDOW_S seconds. Call with (done, total) at each
 * poll; returns seconds, or null until two polls apart have seen progress.
 */
const ETA_WINDOW_S = 60;
export function etaTracker() {
  const seen = []; // [t_s, done]
  return (done, total) => {
    const t = performance.now() / 1000;
    if (!seen.length || seen[seen.length - 1][1] !== done) seen.push([t, done]);
    while (seen.length > 2 && t - seen[1][0] > ETA_WINDOW_S) seen.shift();
    const [t0, d0] = seen[0];
    const [t1, d1] = seen[seen.length - 1];
    if (d1 <= d0 || t1 <= t0) return null;
    return Math.max(0, ((total - done) * (t1 - t0)) / (d1 - d0));
  };
}
