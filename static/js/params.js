// A run's inputs as parameters, MLflow-style: the frozen snapshot (GET /runs/{id}?snapshot=true:
// the vehicle, prices, strategy parameters and DP grid the run was computed with) flattened to
// JSON-pointer paths, the paths whose values differ between runs, their labels and units (the
// vehicle schema of GET /presets), and whether the run's strategy reads them at all.
import { api } from './api.js';

// Strategy parameters (README "Command line"), each read by the strategies in `for`.
export const STRATEGY_PARAMS = [
  { key: 'soc_cs', label: 'SOC_cs', for: ['cdcs'], hint: 'SOC at which sustaining starts, 0–1 (default 0.25)', step: 0.01 },
  { key: 'u_min_cs', label: 'u_min_cs', for: ['cdcs'], hint: 'idle floor of the stack while sustaining, 0–1 (default 0.1; 0: it stops on braking)', step: 0.01 },
  { key: 'cs_tau_s', label: 'CS filter τ', unit: 's', for: ['cdcs'], hint: 'time constant of the demand filter, 0–3600 s (default 30; 0: raw demand)', step: 1 },
  { key: 'cs_band', label: 'CS band', for: ['cdcs'], hint: 'sustaining also ends above SOC_cs + band (default 1: never, until the vehicle parks; 0: model.md\u2019s rule)', step: 0.01 },
  { key: 'soc_on', label: 'SOC_on', for: ['sr'], hint: 'switch-on SOC, 0–1 (default 0.25)', step: 0.01 },
  { key: 'soc_off', label: 'SOC_off', for: ['sr'], hint: 'switch-off SOC (default 0.75; 1 never stops)', step: 0.01 },
  { key: 'u_sr', label: 'u_sr', for: ['sr'], hint: 'constant command while on, 0–1 (default 0.30, paper 3; paper 2 used 1)', step: 0.05 },
  { key: 'fallback_cs', label: 'fallback CS', for: ['unmanaged'] },
];

// DP settings, read by the strategies in `for` (default: ddp, ddp_nodeg). Their limits and
// defaults are the engine's (core/ddp.h), served by GET /presets as `dp_schema`: see dpParams().
export const DP_PARAMS = [
  { key: 'decision_s', label: 'decision interval', unit: 's', step: 1, for: ['ddp', 'ddp_nodeg', 'schedule'] },
  { key: 'soc_points', label: 'SOC grid points', step: 1 },
  { key: 'u_points', label: 'command levels', step: 1 },
  { key: 'soc_grid_min', label: 'SOC grid min', hint: 'default: the battery\u2019s hard minimum', step: 0.01 },
  { key: 'soc_grid_max', label: 'SOC grid max', hint: 'default: the battery\u2019s hard maximum', step: 0.01 },
  { key: 'threads', label: 'optimiser threads', step: 1, note: 'at most what the server allows' },
  { key: 'soft_weight', label: 'soft SOC weight', hint: 'penalty per second at soft_width outside [soc_min, soc_max] (default 0.002)', step: 'any' },
  { key: 'soft_width', label: 'soft SOC width', hint: 'SOC distance at which the penalty reaches that weight (default 0.05)', step: 'any' },
];
const DDP = ['ddp', 'ddp_nodeg'];

/** DP_PARAMS with the served limits and defaults of GET /presets (`dp_schema.params`: name, min,
 *  max, default) as min, max, def and a hint "min–max unit (default d)". */
export function dpParams(presets) {
  const served = new Map(((presets && presets.dp_schema && presets.dp_schema.params) || []).map((x) => [x.name, x]));
  return DP_PARAMS.map((p) => {
    const s = served.get(p.key);
    if (!s) return p;
    const range = `${s.min}–${s.max}${p.unit ? ` ${p.unit}` : ''}`;
    return { ...p, min: s.min, max: s.max, def: s.default, hint: `${range} (default ${s.default})${p.note ? `, ${p.note}` : ''}` };
  });
}

/** A served DP setting (dpParams) by key. */
export function dpParam(presets, key) {
  return dpParams(presets).find((p) => p.key === key);
}

export const PRICE_FIELDS = [
  { key: 'h2_per_kg', label: 'H2 price', per: 'kg' },
  { key: 'battery_per_kwh', label: 'battery price', per: 'kWh' },
  { key: 'grid_per_kwh', label: 'grid price', per: 'kWh' },
  { key: 'fc_per_kw', label: 'fuel-cell price', per: 'kW' },
  { key: 'currency', label: 'currency' },
];

// Inputs that do not change a run's days: not parameters.
const SKIP = new Set(['/format', '/strategy', '/cycle', '/bank', '/profile_days', '/vehicle/name', '/dp/threads']);

const snapshots = new Map(); // run id -> Promise of {run, snapshot} (frozen inputs: fetched once per page)

/**
 * A run with its frozen inputs (GET /runs/{id}?snapshot=true), fetched once: {run, snapshot}.
 * `known`, the run as a list gave it, says whether its inputs can be read: another team's run
 * shared without them (share_snapshot false) is fetched alone, with snapshot null.
 */
export function runWithSnapshot(id, known = null) {
  if (!snapshots.has(id)) {
    const url = `/runs/${encodeURIComponent(id)}`;
    const alone = () => api(url).then((r) => ({ run: r, snapshot: null }));
    const p = known && known.mine === false && !known.share_snapshot ? alone()
      : api(url, { query: { snapshot: 'true' } }).then((r) => {
        const snapshot = r.snapshot || {};
        delete r.snapshot;
        return { run: r, snapshot };
      }, (e) => {
        if (e.status !== 403) throw e;
        return alone();
      });
    p.catch(() => snapshots.delete(id));
    snapshots.set(id, p);
  }
  return snapshots.get(id);
}

/** A run's frozen inputs alone. */
export function runSnapshot(id, known = null) {
  return runWithSnapshot(id, known).then((x) => x.snapshot);
}

const isCurve = (v) => v && typeof v === 'object' && !Array.isArray(v) && Array.isArray(v.x) && Array.isArray(v.y);

function walk(v, path, out) {
  if (SKIP.has(path)) return;
  if (v && typeof v === 'object' && !Array.isArray(v) && !isCurve(v)) {
    for (const [k, x] of Object.entries(v)) walk(x, `${path}/${k}`, out);
  } else out[path] = v;
}

/** {path: value} of a run: the names it was given (vehicle, prices, cycle or bank) and its snapshot's values. */
export function flatParams(run, snap) {
  const out = {};
  const inp = run.inputs || {};
  out['/inputs/vehicle'] = inp.vehicle ?? null;
  out['/inputs/prices'] = inp.prices ?? null;
  out['/inputs/drive'] = inp.cycle ? `cycle ${inp.cycle}` : inp.bank ? `bank ${inp.bank}` : null;
  if (snap) walk(snap, '', out);
  else Object.defineProperty(out, 'unshared', { value: true }); // its inputs are not shared: no parameter differs by it
  return out;
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

// Columns in the order a reader looks for them: what the strategy was told, then the prices, the
// run's limits, and last the vehicle's many fields.
const ORDER = ['/inputs/', '/strategy_params/', '/dp/', '/objective', '/prices/', '/max_days', '/replace_at', '/schedule', '/vehicle/'];
const rank = (p) => { const i = ORDER.findIndex((o) => p.startsWith(o)); return i < 0 ? ORDER.length : i; };

/** The paths whose values differ between the runs' flat parameters (grouped as ORDER, else as first seen). */
export function differingPaths(flats) {
  const paths = [];
  const seen = new Set();
  for (const f of flats) for (const p of Object.keys(f)) if (!seen.has(p)) { seen.add(p); paths.push(p); }
  return paths.filter((p) => {
    const have = flats.filter((f) => !f.unshared || p in f);
    return have.some((f) => !same(f[p], have[0][p]));
  })
    .map((p, i) => [p, i]).sort((a, b) => rank(a[0]) - rank(b[0]) || a[1] - b[1]).map(([p]) => p);
}

/** Whether a run of `strategy` reads the parameter at `path` (DP settings are ddp's, ...). */
export function paramUsed(path, strategy) {
  const m = /^\/(dp|strategy_params)\/(.+)$/.exec(path);
  if (path === '/objective') return DDP.includes(strategy);
  if (!m) return true;
  const list = m[1] === 'dp' ? DP_PARAMS : STRATEGY_PARAMS;
  const p = list.find((x) => x.key === m[2]);
  const users = (p && p.for) || (m[1] === 'dp' ? DDP : null);
  return !users || users.includes(strategy);
}

/** {label, unit, title} of a parameter path; `schema` is the vehicle schema, `currency` the prices'. */
export function paramInfo(path, schema = [], currency = '') {
  const inputs = { '/inputs/vehicle': 'vehicle', '/inputs/prices': 'prices', '/inputs/drive': 'drive' };
  if (inputs[path]) return { label: inputs[path], unit: '', title: `the ${inputs[path]} the run names` };
  let m;
  if ((m = /^\/vehicle(\/.+)$/.exec(path))) {
    const s = schema.find((x) => x.path === m[1]);
    return { label: m[1].slice(1).replace('/', ' '), unit: s ? s.unit : '', title: s ? `${m[1]}: ${s.doc}` : m[1] };
  }
  if ((m = /^\/prices\/(.+)$/.exec(path))) {
    const p = PRICE_FIELDS.find((x) => x.key === m[1]);
    return { label: p ? p.label : m[1], unit: p && p.per ? `${currency || 'money'}/${p.per}` : '', title: path };
  }
  if ((m = /^\/(dp|strategy_params)\/(.+)$/.exec(path))) {
    const p = (m[1] === 'dp' ? DP_PARAMS : STRATEGY_PARAMS).find((x) => x.key === m[2]);
    return { label: `${m[1] === 'dp' ? 'DP ' : ''}${p ? p.label : m[2]}`, unit: (p && p.unit) || '', title: `${path}${p && p.hint ? `: ${p.hint}` : ''}` };
  }
  return { label: path.slice(1).replace(/_/g, ' '), unit: '', title: path };
}

/** A parameter value as text: numbers in their shortest exact form, curves by their points. */
export function paramText(v) {
  if (v === null || v === undefined) return '–';
  if (isCurve(v)) {
    if (v.y.length === 1 && !Array.isArray(v.y[0])) return String(v.y[0]);
    return `${v.z ? 'map' : 'curve'} of ${v.x.length}${v.z ? ` × ${v.y.length}` : ''} points`;
  }
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (Array.isArray(v)) return v.length > 4 ? `${v.length} values` : v.join(', ');
  if (typeof v === 'object') return JSON.stringify(v);
  return String(v);
}
