// uPlot (vendor/uPlot.iife.min.js, the global `uPlot`) wrapped for the dashboard: one colour per
// cost component and per strategy everywhere, labelled axes with units, legends with the hovered
// values, charts that follow their container's width, cursors and x-zoom shared within a group.

export const COMPONENT = {
  h2: { label: 'hydrogen', color: '#1c9ec2' },
  battery: { label: 'battery wear', color: '#f08c00' },
  grid: { label: 'grid energy', color: '#74b816' },
  fc: { label: 'fuel-cell wear', color: '#7048e8' },
  replacement: { label: 'pack replacement', color: '#868e96' },
  total: { label: 'total', color: '#212529' },
};

export const STRATEGY = {
  ddp: { label: 'DDP (optimal)', color: '#1c5fc9' },
  ddp_nodeg: { label: 'DDP, no battery wear', color: '#4dabf7' },
  sr: { label: 'SR', color: '#e8590c' },
  cdcs: { label: 'CD/CS', color: '#2f9e44' },
  unmanaged: { label: 'unmanaged', color: '#495057' },
  schedule: { label: 'schedule', color: '#ae3ec9' },
};
const EXTRA = ['#c2255c', '#0b7285', '#5c940d', '#862e9c', '#d9480f', '#364fc7'];
const DASHES = [[], [6, 3], [2, 2], [10, 3, 2, 3]];

export function strategyColor(s) {
  return (STRATEGY[s] || {}).color || '#495057';
}

/**
 * Colours and dashes for runs being overlaid: runs of one strategy share its colour and differ by
 * dash; strategies without a colour take the next spare one.
 */
export function runStyles(runs) {
  const seen = new Map();
  let spare = 0;
  return runs.map((r) => {
    const n = seen.get(r.strategy) || 0;
    seen.set(r.strategy, n + 1);
    const color = STRATEGY[r.strategy] ? STRATEGY[r.strategy].color : EXTRA[spare++ % EXTRA.length];
    return { color, dash: DASHES[n % DASHES.length] };
  });
}

/** Trailing moving average over `w` points, skipping nulls. */
export function movingAverage(v, w) {
  const out = new Array(v.length);
  let sum = 0;
  let n = 0;
  for (let i = 0; i < v.length; i++) {
    const x = v[i];
    if (x !== null && x !== undefined) { sum += x; n++; }
    const j = i - w;
    if (j >= 0) {
      const y = v[j];
      if (y !== null && y !== undefined) { sum -= y; n--; }
    }
    out[i] = n ? sum / n : null;
  }
  return out;
}

export function cumulative(v) {
  const out = new Array(v.length);
  let s = 0;
  for (let i = 0; i < v.length; i++) {
    if (v[i] !== null && v[i] !== undefined) s += v[i];
    out[i] = s;
  }
  return out;
}

/** Running sums of the columns, bottom first: stacked[i] = cols[0] + ... + cols[i]. */
export function stack(cols) {
  const out = [];
  let acc = null;
  for (const c of cols) {
    acc = c.map((v, i) => (acc ? acc[i] : 0) + (v ?? 0));
    out.push(acc);
  }
  return out;
}

const groups = new Map(); // zoom group -> Set of charts

function axisValues(digits) {
  return (u, splits) => splits.map((v) => (v === null ? '' : formatTick(v, digits)));
}

function formatTick(v, digits) {
  if (digits !== undefined) return v.toFixed(digits);
  const a = Math.abs(v);
  if (a === 0) return '0';
  if (a >= 10000) return `${(v / 1000).toFixed(0)}k`;
  if (a >= 1000) return `${(v / 1000).toFixed(1).replace(/\.0$/, '')}k`;
  if (a >= 100) return v.toFixed(0);
  if (a >= 10) return v.toFixed(a % 1 ? 1 : 0);
  if (a >= 1) return v.toFixed(a % 1 ? 2 : 0).replace(/\.?0+$/, '');
  return v.toPrecision(2).replace(/\.?0+$/, '');
}

function legendValue(digits) {
  return (u, v) => (v === null || v === undefined ? '–' : Number(v).toFixed(digits));
}

/**
 * A chart in `el`.
 * cfg: {name, height, x: {label}, y: {label, min, max, digits}, y2: {label, ...},
 *       series: [{label, color, dash, width, fill, scale: 'y'|'y2', digits, raw, paths, points}],
 *       bands, data: [x, ...ys], group (cursor + zoom sync key), legend: true}
 */
export function chart(el, cfg) {
  const height = cfg.height || 220;
  const scales = { x: { time: false }, y: { auto: true } };
  if (cfg.y && (cfg.y.min !== undefined || cfg.y.max !== undefined)) scales.y = { auto: true, range: yRange(cfg.y) };
  const axes = [
    { label: cfg.x.label, labelSize: 18, size: 36, grid: { stroke: '#eceff1' }, ticks: { stroke: '#ced4da' } },
    { scale: 'y', label: cfg.y.label, labelSize: 18, size: 54, values: axisValues(cfg.y.digits),
      grid: { stroke: '#eceff1' }, ticks: { stroke: '#ced4da' } },
  ];
  if (cfg.y2) {
    scales.y2 = cfg.y2.min !== undefined || cfg.y2.max !== undefined ? { auto: true, range: yRange(cfg.y2) } : { auto: true };
    axes.push({ scale: 'y2', side: 1, label: cfg.y2.label, labelSize: 18, size: 54, values: axisValues(cfg.y2.digits),
      grid: { show: false }, ticks: { stroke: '#ced4da' } });
  }
  const series = [{ label: cfg.x.label, value: (u, v) => (v === null ? '–' : String(v)) }];
  for (const s of cfg.series) {
    const digits = s.digits ?? 3;
    series.push({
      label: s.label,
      scale: s.scale || 'y',
      stroke: s.color,
      width: s.width ?? 1.5,
      dash: s.dash && s.dash.length ? s.dash : undefined,
      fill: s.fill,
      show: s.show ?? true,
      spanGaps: s.spanGaps ?? false,
      paths: s.paths,
      points: { show: s.points ?? false, size: 4 },
      value: s.raw
        ? (u, v, si, i) => (i === null || s.raw[i] === null || s.raw[i] === undefined ? '–' : Number(s.raw[i]).toFixed(digits))
        : legendValue(digits),
    });
  }
  const opts = {
    width: Math.max(300, el.clientWidth || 600),
    height,
    scales,
    axes,
    series,
    bands: cfg.bands,
    legend: { show: cfg.legend ?? true, live: true },
    cursor: { sync: cfg.group ? { key: cfg.group, setSeries: false } : undefined, drag: { x: true, y: false },
      points: { size: 6 } },
    hooks: { setScale: [(u, key) => key === 'x' && propagateZoom(u)] },
    padding: [8, cfg.y2 ? 4 : 18, 0, 0],
  };
  const u = new window.uPlot(opts, cfg.data, el);
  u.phev = { name: cfg.name, group: cfg.group, cfg };
  el.dataset.chart = cfg.name || '';
  registry.add(u);
  if (cfg.group) {
    if (!groups.has(cfg.group)) groups.set(cfg.group, new Set());
    groups.get(cfg.group).add(u);
  }
  const ro = new ResizeObserver(() => {
    const w = el.clientWidth;
    if (w > 0 && Math.abs(w - u.width) > 1) u.setSize({ width: w, height });
  });
  ro.observe(el);
  u.phevDestroy = () => {
    ro.disconnect();
    registry.delete(u);
    if (cfg.group && groups.has(cfg.group)) groups.get(cfg.group).delete(u);
    u.destroy();
  };
  return u;
}

function yRange(y) {
  return (u, dmin, dmax) => {
    const lo = y.min !== undefined ? y.min : dmin;
    let hi = y.max !== undefined ? Math.max(y.max, y.fitMax ? dmax : y.max) : dmax + 0.05 * (dmax - lo);
    if (!(hi > lo)) hi = lo + (Math.abs(lo) || 1);
    return [lo, hi];
  };
}

let propagating = false;
function propagateZoom(u) {
  if (propagating || !u.phev || !u.phev.group) return;
  const peers = groups.get(u.phev.group);
  if (!peers) return;
  propagating = true;
  const { min, max } = u.scales.x;
  for (const p of peers) {
    if (p !== u && (p.scales.x.min !== min || p.scales.x.max !== max)) p.setScale('x', { min, max });
  }
  propagating = false;
}

// Every live chart, for the browser tests (window.phevCharts()).
const registry = new Set();
window.phevCharts = () => [...registry].map((u) => ({
  name: u.phev.name,
  width: u.width,
  points: u.data[0] ? u.data[0].length : 0,
  series: u.series.slice(1).map((s, i) => ({
    label: s.label,
    nonNull: (u.data[i + 1] || []).reduce((n, v) => n + (v !== null && v !== undefined && Number.isFinite(v) ? 1 : 0), 0),
  })),
}));

/** A message in place of a chart. */
export function emptyChart(el, text) {
  el.replaceChildren();
  const d = document.createElement('div');
  d.className = 'empty';
  d.textContent = text;
  el.append(d);
}

/** Stepped paths (a value held over its interval), for profiles. */
export function stepped() {
  return window.uPlot.paths.stepped({ align: 1 });
}
