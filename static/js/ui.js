// Small DOM and formatting helpers shared by the views.

/** h('div', {class: 'x', onclick: fn}, child, 'text', [more]) -> Element */
export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v === undefined || v === null || v === false) continue;
      if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
      else if (k === 'class') el.className = v;
      else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
      else if (k === 'dataset') Object.assign(el.dataset, v);
      else if (k in el && typeof v !== 'string') el[k] = v;
      else el.setAttribute(k, v === true ? '' : String(v));
    }
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : String(c));
  }
}

/** Empties el, then adds the children (arrays flattened, null and false skipped). */
export function clear(el, ...children) {
  while (el.firstChild) el.firstChild.remove();
  append(el, children);
  return el;
}

/** Adds children to el (arrays flattened, null and false skipped). */
export function add(el, ...children) {
  append(el, children);
  return el;
}

const nf = new Map();
function numberFormat(digits) {
  let f = nf.get(digits);
  if (!f) {
    f = new Intl.NumberFormat('en-US', { minimumFractionDigits: digits, maximumFractionDigits: digits });
    nf.set(digits, f);
  }
  return f;
}

/** A number with a fixed count of decimals, '–' when absent. */
export function fmt(v, digits = 2) {
  if (v === null || v === undefined || Number.isNaN(v)) return '–';
  return numberFormat(digits).format(v);
}

/** Money: whole units above 1000, cents below. */
export function money(v) {
  if (v === null || v === undefined || Number.isNaN(v)) return '–';
  return fmt(v, Math.abs(v) >= 1000 ? 0 : 2);
}

/** A ratio against a baseline, 3 decimals. */
export function ratio(v) {
  return v === null || v === undefined || Number.isNaN(v) ? '–' : numberFormat(3).format(v);
}

export function pct(v, digits = 1) {
  return v === null || v === undefined || Number.isNaN(v) ? '–' : `${fmt(100 * v, digits)} %`;
}

export function duration(s) {
  if (s === null || s === undefined || s < 0 || !Number.isFinite(s)) return '';
  if (s < 60) return `${Math.round(s)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
  return `${Math.floor(s / 3600)} h ${Math.round((s % 3600) / 60)} min`;
}

export function when(iso) {
  if (!iso) return '';
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return iso;
  return d.toLocaleString('en-GB', { year: 'numeric', month: '2-digit', day: '2-digit', hour: '2-digit', minute: '2-digit' });
}

export function badge(status) {
  return h('span', { class: `badge ${status}` }, status);
}

export function progressBar(frac) {
  const p = Math.max(0, Math.min(1, Number(frac) || 0));
  return h('span', { class: 'progress', title: `${fmt(100 * p, 1)} %`, role: 'progressbar',
    'aria-valuemin': '0', 'aria-valuemax': '100', 'aria-valuenow': fmt(100 * p, 0) },
  h('span', { style: { width: `${(100 * p).toFixed(1)}%` } }));
}

/**
 * A table row's action button: awaits `act()`, then calls `done()`; a failure goes to
 * `onError(e)`. With `confirmFirst` (a delete) the first click only arms it, for 3 s.
 */
export function actionButton(label, act, { confirmFirst = false, onError, done }) {
  const b = h('button', { class: `small${confirmFirst ? ' danger' : ''}`, type: 'button' }, label);
  let armed = false;
  b.addEventListener('click', async () => {
    if (confirmFirst && !armed) {
      armed = true;
      b.textContent = `${label}?`;
      b.title = 'click again to confirm';
      setTimeout(() => { armed = false; b.textContent = label; }, 3000);
      return;
    }
    b.disabled = true;
    try { await act(); } catch (e) { onError(e); }
    done();
  });
  return b;
}

/** The hash route's query parameters. */
export function routeParams() {
  const i = location.hash.indexOf('?');
  return new URLSearchParams(i >= 0 ? location.hash.slice(i + 1) : '');
}

/** Replaces the hash's query without a navigation. */
export function setRouteParams(path, params) {
  const q = params.toString();
  history.replaceState(null, '', `#${path}${q ? `?${q}` : ''}`);
}

/** The placeholder a list or table shows until its first answer arrives. */
export function loading(what = '') {
  return h('div', { class: 'loading', role: 'status', 'aria-live': 'polite' }, h('span', { class: 'spinner' }), `loading${what ? ` ${what}` : ''}…`);
}

/**
 * One format for every number of a table column: 'money' (cents), 'int', 'ratio' (3 decimals), or
 * a number of decimals. The format depends on the column's kind only, never on the values in it,
 * so that a row whose numbers did not change is not redrawn when another row's grow (live runs).
 */
export function columnFormat(kind) {
  if (typeof kind === 'function') return kind;
  let digits = kind;
  if (kind === 'money') digits = 2;
  else if (kind === 'int') digits = 0;
  else if (kind === 'ratio') digits = 3;
  return (v) => (typeof v === 'number' ? fmt(v, digits) : v === null || v === undefined ? '–' : String(v));
}

/**
 * What a view holds while it is shown, ended at once when it goes: `alive` (false after end, so
 * that an answer arriving late draws nothing), `signal` (aborts its requests), and named timers
 * (`later('poll', fn, ms)` replaces the pending one of that name; nothing is scheduled once
 * ended). `end(then)` returns a view's destroy, which also runs `then` (its charts' teardown).
 */
export function whileShown() {
  const ctrl = new AbortController();
  const timers = new Map();
  const shown = {
    alive: true,
    signal: ctrl.signal,
    later(name, fn, ms) {
      clearTimeout(timers.get(name));
      if (shown.alive) timers.set(name, setTimeout(fn, ms));
    },
    cancel(name) {
      clearTimeout(timers.get(name));
      timers.delete(name);
    },
    end(then = () => {}) {
      return () => {
        shown.alive = false;
        ctrl.abort();
        for (const t of timers.values()) clearTimeout(t);
        timers.clear();
        then();
      };
    },
  };
  return shown;
}
