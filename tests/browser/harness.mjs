// Shared by the browser tests and measure.mjs: a real `phevlife serve` on a free loopback port with
// a fresh database, Debian's Chromium driven by playwright-core with a fresh profile, console
// errors collected, screenshots to tests/artifacts/.
import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, rmSync, existsSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import assert from 'node:assert/strict';
import { parseCsv } from '../../static/js/csv.js';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const ARTIFACTS = path.join(ROOT, 'tests', 'artifacts');
export const CHROMIUM = process.env.CHROMIUM_BIN || '/usr/bin/chromium';
const BIN = path.resolve(ROOT, process.env.PHEVLIFE_BIN || 'build/phevlife');
const START_TIMEOUT_MS = 20000;

/** Starts `phevlife serve` on a free port with a fresh database; resolves {url, token, stop()}. */
export async function startServer({ workers = 2 } = {}) {
  if (!existsSync(BIN)) throw new Error(`no phevlife binary at ${BIN} (build it, or set PHEVLIFE_BIN)`);
  const dir = mkdtempSync(path.join(tmpdir(), 'phevlife-browser-'));
  const db = path.join(dir, 'phevlife.db');
  const args = ['serve', '--port', '0', '--bind', '127.0.0.1', '--db', db, '--workers', String(workers), '--root', ROOT];
  const proc = spawn(BIN, args, { cwd: ROOT, stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  const info = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`phevlife serve did not start within ${START_TIMEOUT_MS} ms:\n${log}`)), START_TIMEOUT_MS);
    const onData = (chunk) => {
      log += chunk.toString();
      const m = /(http:\/\/127\.0\.0\.1:\d+)\/#token=([A-Za-z0-9_]+)/.exec(log);
      if (m) { clearTimeout(timer); resolve({ url: m[1], token: m[2] }); }
    };
    proc.stdout.on('data', onData);
    proc.stderr.on('data', onData);
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error(`phevlife serve exited with ${code}:\n${log}`)); });
  });
  proc.removeAllListeners('exit');
  let stopped = false;
  async function stop() {
    if (stopped) return;
    stopped = true;
    if (proc.exitCode === null) {
      const exited = new Promise((r) => proc.once('exit', r));
      proc.kill('SIGTERM');
      const t = setTimeout(() => proc.kill('SIGKILL'), 10000);
      await exited;
      clearTimeout(t);
    }
    rmSync(dir, { recursive: true, force: true });
  }
  return { ...info, dir, proc, stop, log: () => log };
}

/** A small JSON client of the API for setting up and checking tests. */
export function apiClient(url, token) {
  return async function call(method, p, body) {
    const res = await fetch(`${url}/api/v1${p}`, {
      method,
      headers: { Authorization: `Bearer ${token}`, ...(body ? { 'Content-Type': 'application/json' } : {}) },
      body: body ? JSON.stringify(body) : undefined,
    });
    const text = await res.text();
    const json = text ? JSON.parse(text) : null;
    if (!res.ok) throw new Error(`${method} ${p}: ${res.status} ${text}`);
    return json;
  };
}

/** Polls the API until the run is no longer queued or running. */
export async function waitRun(call, id, timeoutMs = 60000) {
  const t0 = Date.now();
  for (;;) {
    const r = await call('GET', `/runs/${id}`);
    if (r.status !== 'queued' && r.status !== 'running') return r;
    if (Date.now() - t0 > timeoutMs) throw new Error(`run ${id} still ${r.status} after ${timeoutMs} ms`);
    await new Promise((res) => setTimeout(res, 100));
  }
}

export const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-quic',
  '--no-first-run', '--disable-component-update', '--disable-sync'];

/**
 * Chromium with a fresh profile; resolves {context, page, errors, allow(re), stop()}. Every console
 * error and uncaught exception goes to `errors`, except messages matching a pattern passed to
 * allow() (a test that provokes a 4xx on purpose allows Chromium's network line for it).
 */
export async function openBrowser({ width = 1440, height = 900 } = {}) {
  const profile = mkdtempSync(path.join(tmpdir(), 'phevlife-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: { width, height },
    deviceScaleFactor: 1,
  });
  const page = context.pages()[0] || await context.newPage();
  const errors = [];
  const allowed = [];
  const note = (text) => { if (!allowed.some((re) => re.test(text))) errors.push(text); };
  page.on('console', (m) => { if (m.type() === 'error') note(`console.error: ${m.text()} (${(m.location() || {}).url || ''})`); });
  page.on('pageerror', (e) => note(`uncaught: ${e.message}\n${e.stack || ''}`));
  page.on('requestfailed', (r) => { if (!/net::ERR_ABORTED/.test(r.failure()?.errorText || '')) note(`request failed: ${r.url()} ${r.failure()?.errorText}`); });
  async function stop() {
    await context.close();
    rmSync(profile, { recursive: true, force: true });
  }
  return { context, page, errors, allow: (re) => allowed.push(re), stop };
}

/** A screenshot to tests/artifacts/NAME.png: the whole page, or with {fullPage: false} what is in view. */
export async function screenshot(page, name, { fullPage = true } = {}) {
  mkdirSync(ARTIFACTS, { recursive: true });
  const file = path.join(ARTIFACTS, `${name}.png`);
  if (fullPage) await page.evaluate(() => window.scrollTo(0, 0)); // the sticky header where it belongs
  await page.screenshot({ path: file, fullPage });
  return file;
}

/** The chart instances on the page (window.phevCharts()): name, points, non-null values per series. */
export function charts(page) {
  return page.evaluate(() => window.phevCharts());
}

/** Whether a chart's canvas has drawn pixels of a series colour (not only axes and grid). */
export function canvasInk(page, selector) {
  return page.evaluate((sel) => {
    const c = document.querySelector(`${sel} canvas`);
    if (!c) return 0;
    const ctx = c.getContext('2d');
    const { data } = ctx.getImageData(0, 0, c.width, c.height);
    let coloured = 0;
    for (let i = 0; i < data.length; i += 4) {
      const [r, g, b, a] = [data[i], data[i + 1], data[i + 2], data[i + 3]];
      if (a > 0 && Math.max(r, g, b) - Math.min(r, g, b) > 40) coloured++; // grid and axes are grey
    }
    return coloured;
  }, selector);
}

export function readJson(p) {
  return JSON.parse(readFileSync(p, 'utf8'));
}

/** Lets a test provoke an HTTP status on purpose: Chromium logs that load as a console error. */
export function allowStatus(br, status) {
  br.allow(new RegExp(`Failed to load resource: the server responded with a status of ${status}`));
}

/** Opens a dashboard route (reloading when already there) and waits for `ready`. */
export async function go(page, baseUrl, hash, ready) {
  const url = `${baseUrl}/${hash}`;
  if (page.url() === url) await page.reload();
  else await page.goto(url);
  if (ready) await page.waitForSelector(ready);
}

/** Whether a number as the page prints it ("15,955.2", "–") is `value` at the printed precision. */
export function samePrinted(text, value) {
  const t = text.trim().replace(/,/g, '').replace('\u2212', '-');
  if (value === null || value === undefined) return t === '–' || t === 'n/a';
  const decimals = (t.split('.')[1] || '').length;
  return Math.abs(Number(t) - value) <= 0.5 * 10 ** -decimals + 1e-9;
}

/**
 * Asserts that a downloaded CSV holds exactly the API's objects: one row per object, each column
 * (a member path, `parent.member` for nested ones) the object's value (numbers equal as numbers,
 * null as an empty field). Returns the header.
 */
export function assertCsvRows(text, objects, label = 'csv') {
  const [header, ...rows] = parseCsv(text).filter((r) => r.length > 1 || r[0] !== '');
  assert.equal(rows.length, objects.length, `${label}: one row per object`);
  const at = (o, p) => p.split('.').reduce((v, k) => (v && typeof v === 'object' ? v[k] : undefined), o);
  rows.forEach((row, i) => header.forEach((col, j) => {
    const v = at(objects[i], col);
    const what = `${label} row ${i} ${col}`;
    if (v === null || v === undefined) assert.equal(row[j], '', what);
    else if (typeof v === 'number') assert.equal(Number(row[j]), v, what);
    else if (typeof v === 'object') assert.deepEqual(JSON.parse(row[j]), v, what);
    else assert.equal(row[j], String(v), what);
  }));
  return header;
}
