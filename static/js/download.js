// Downloads: a chart as a PNG (its canvas with its title and legend drawn under it) and a table's
// or chart's data as CSV. Every control records the API URL its data came from (data-source); the
// CSV is the server's own answer to that URL with `?format=csv` (serverCsv): the API's field
// names and the JSON's very digits, one writer for the dashboard, scripts and curl.
import { h } from './ui.js';
import { api } from './api.js';

/** Saves `blob` as a file named `name` (an <a download> click). */
export function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = h('a', { href: url, download: name, hidden: true });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** The CSV download of an API URL: the server's `?format=csv` answer to it. */
export function serverCsv(url, label = 'CSV') {
  return { label, url, text: () => api(url, { query: { format: 'csv' }, text: true }) };
}

/** A file name from an API path: /runs/run_3/days?fields=.. -> runs-run_3-days.csv. */
export function fileName(url, ext) {
  const path = String(url).replace(/^.*\/api\/v1\//, '').replace(/^\//, '').split('?')[0];
  return `${path.replace(/[^A-Za-z0-9_.-]+/g, '-') || 'phevlife'}.${ext}`;
}

const FONT = '12px system-ui, -apple-system, "Segoe UI", Roboto, Arial, sans-serif';

/**
 * A PNG of `canvas` with `title` above it and `legend` ([{label, color, dash, fill}]) below it,
 * on white, at the canvas's own resolution.
 */
export function canvasPng(canvas, { title = '', legend = [] } = {}) {
  const k = canvas.width / (canvas.clientWidth || canvas.width);
  const pad = 8 * k;
  const line = 18 * k;
  const measure = document.createElement('canvas').getContext('2d');
  measure.font = FONT.replace('12px', `${12 * k}px`);
  // legend entries flow left to right, wrapping at the canvas width
  const items = legend.map((l) => ({ ...l, w: 30 * k + measure.measureText(l.label).width + 14 * k }));
  let rows = items.length ? 1 : 0;
  let x = pad;
  for (const it of items) {
    if (x + it.w > canvas.width - pad && x > pad) { rows++; x = pad; }
    it.row = rows - 1; it.x = x; x += it.w;
  }
  const top = title ? line + pad : pad;
  const out = document.createElement('canvas');
  out.width = canvas.width;
  out.height = top + canvas.height + rows * line + pad;
  const ctx = out.getContext('2d');
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.font = measure.font;
  ctx.textBaseline = 'middle';
  if (title) {
    ctx.fillStyle = '#1f2328';
    ctx.font = `600 ${measure.font}`;
    ctx.fillText(title, pad, pad + line / 2);
    ctx.font = measure.font;
  }
  ctx.drawImage(canvas, 0, top);
  for (const it of items) {
    const y = top + canvas.height + it.row * line + line / 2;
    if (it.fill) {
      ctx.fillStyle = it.fill;
      ctx.fillRect(it.x, y - 5 * k, 24 * k, 10 * k);
    }
    if (it.color) {
      ctx.strokeStyle = it.color;
      ctx.lineWidth = 2 * k;
      ctx.setLineDash((it.dash || []).map((d) => d * k));
      ctx.beginPath();
      ctx.moveTo(it.x, y);
      ctx.lineTo(it.x + 24 * k, y);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.fillStyle = '#1f2328';
    ctx.fillText(it.label, it.x + 30 * k, y);
  }
  return new Promise((resolve) => out.toBlob(resolve, 'image/png'));
}

/**
 * The download row of a chart or table: `png()` -> Promise<Blob> (charts), `csv` a list of
 * {label, url, text()} (text() -> the CSV or a promise of it: built from the rows the page holds,
 * or the server's own CSV where it has one), `sources` the API URLs the data came from, `name`
 * the file name stem.
 */
export function downloadBar({ png, csv = [], sources = [], name = 'phevlife' }) {
  const urls = [...new Set([...sources, ...csv.map((c) => c.url)])];
  const bar = h('span', { class: 'downloads', dataset: { source: urls.join(' ') } });
  if (png) {
    bar.append(h('button', { type: 'button', class: 'link dl-png', title: 'download this chart as a PNG image',
      onclick: async () => saveBlob(await png(), `${name}.png`) }, 'PNG'));
  }
  const item = (c, text) => h('button', { type: 'button', class: 'link dl-csv', title: `the rows of GET ${c.url}`, dataset: { url: c.url },
    onclick: async () => saveBlob(new Blob([await c.text()], { type: 'text/csv' }), fileName(c.url, 'csv')) }, text);
  if (csv.length === 1) bar.append(item(csv[0], 'CSV'));
  else if (csv.length > 1) {
    // one CSV per request the data came from (a run's days each), in a menu
    const menu = h('details', { class: 'dl-menu' }, h('summary', { class: 'dl-csv-menu' }, 'CSV'),
      h('div', { class: 'dl-items' }, csv.map((c) => item(c, c.label))));
    const close = (ev) => { if (!menu.contains(ev.target)) menu.open = false; };
    menu.addEventListener('toggle', () => {
      if (menu.open) document.addEventListener('click', close); else document.removeEventListener('click', close);
    });
    bar.append(menu);
  }
  return bar;
}
