// Shared helpers of the API tests: start the real `phevlife serve` on a free loopback port with
// a fresh database in a temporary directory, call it over HTTP, run the CLI for comparisons.
// The binary is $PHEVLIFE_BIN (default build/phevlife, relative to the repository root).
import { spawn, execFile } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, mkdirSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import assert from 'node:assert/strict';
import { OpenApi } from './openapi.mjs';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
export const BIN = resolve(ROOT, process.env.PHEVLIFE_BIN || 'build/phevlife');
// every JSON answer of Server.call is checked against the document (tests/api/openapi.mjs)
export const openapi = new OpenApi(ROOT);

// Temporary directories live until the test file's process exits (servers may still be
// writing to them when a test fails), then go.
const temps = [];
process.on('exit', () => { for (const d of temps) rmSync(d, { recursive: true, force: true }); });

export function tempDir(prefix = 'phevlife-api-') {
  const d = mkdtempSync(join(tmpdir(), prefix));
  temps.push(d);
  return d;
}

// A --root for the server: the repository's migrations and OpenAPI document, and a static/
// directory with the files given ({name: content}).
export function makeRoot(staticFiles) {
  const dir = tempDir('phevlife-root-');
  symlinkSync(join(ROOT, 'migrations'), join(dir, 'migrations'));
  mkdirSync(join(dir, 'server'));
  symlinkSync(join(ROOT, 'server', 'openapi.json'), join(dir, 'server', 'openapi.json'));
  mkdirSync(join(dir, 'static'));
  for (const [name, content] of Object.entries(staticFiles || {})) {
    mkdirSync(dirname(join(dir, 'static', name)), { recursive: true });
    writeFileSync(join(dir, 'static', name), content);
  }
  return dir;
}

export async function waitFor(what, fn, timeoutMs = 30000, everyMs = 25) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}`);
    await new Promise((r) => setTimeout(r, everyMs));
  }
}

// A running server. `dir` holds the database and the token files; reuse it to restart.
export class Server {
  constructor({ dir, workers = 2, args = [], root } = {}) {
    this.dir = dir || tempDir();
    this.workers = workers;
    this.args = args;
    this.root = root || ROOT;
    this.owned = !dir;
  }

  async start() {
    const argv = ['serve', '--port', '0', '--db', join(this.dir, 'phevlife.db'), '--workers',
      String(this.workers), '--root', this.root, ...this.args];
    this.proc = spawn(BIN, argv, { stdio: ['ignore', 'pipe', 'pipe'] });
    this.out = '';
    this.err = '';
    this.proc.stdout.on('data', (d) => { this.out += d; });
    this.proc.stderr.on('data', (d) => { this.err += d; });
    this.exited = new Promise((res) => this.proc.on('exit', (code, signal) => res({ code, signal })));
    const port = await waitFor('the server to listen', () => {
      if (this.proc.exitCode !== null) throw new Error(`server exited: ${this.err}`);
      const m = /listening on http:\/\/127\.0\.0\.1:(\d+)\//.exec(this.out);
      return m && Number(m[1]);
    }, 15000);
    this.url = `http://127.0.0.1:${port}`;
    this.token = readFileSync(join(this.dir, 'default.token'), 'utf8').trim();
    this.admin = readFileSync(join(this.dir, 'admin.token'), 'utf8').trim();
    return this;
  }

  // SIGTERM and wait: running runs are checkpointed.
  async stop() {
    if (!this.proc || this.proc.exitCode !== null || this.proc.signalCode) return this.exited;
    this.proc.kill('SIGTERM');
    const exit = await this.exited;
    this.checkStderr();
    return exit;
  }

  async kill9() {
    this.proc.kill('SIGKILL');
    return this.exited;
  }

  async cleanup() {
    const exit = await this.stop();
    if (this.owned) rmSync(this.dir, { recursive: true, force: true });
    this.checkStderr();
    return exit;
  }

  // Sanitizer builds (ASan, UBSan, LeakSanitizer) report on stderr: any report fails the test.
  checkStderr() {
    if (/AddressSanitizer|LeakSanitizer|runtime error:/.test(this.err))
      throw new Error(`the server reported:\n${this.err}`);
  }

  // fetch with the team token by default; `body` objects are sent as JSON.
  async call(method, path, { token = this.token, body, headers = {}, raw } = {}) {
    const h = { ...headers };
    if (token) h.authorization = `Bearer ${token}`;
    let payload;
    if (raw !== undefined) payload = raw;
    else if (body !== undefined) {
      payload = JSON.stringify(body);
      if (!('content-type' in h)) h['content-type'] = 'application/json';
    }
    const res = await fetch(this.url + path, { method, headers: h, body: payload });
    const text = await res.text();
    let json;
    try { json = text ? JSON.parse(text) : undefined; } catch { json = undefined; }
    const contentType = res.headers.get('content-type');
    const problems = openapi.check(method, new URL(this.url + path).pathname, res.status, contentType,
      /json/.test(contentType || '') ? json : undefined);
    assert.deepEqual(problems, [], `the answer disagrees with server/openapi.json:\n${text.slice(0, 2000)}`);
    return { status: res.status, headers: res.headers, text, json };
  }

  get(path, o) { return this.call('GET', path, o); }
  post(path, body, o = {}) { return this.call('POST', path, { ...o, body }); }
  del(path, o) { return this.call('DELETE', path, o); }
  patch(path, body, o = {}) { return this.call('PATCH', path, { ...o, body }); }

  async newTeam(name) {
    const r = await this.post('/api/v1/teams', { name }, { token: this.admin });
    assert.equal(r.status, 201, r.text);
    return r.json.token;
  }

  async run(body, token = this.token) {
    const r = await this.post('/api/v1/runs', body, { token });
    assert.equal(r.status, 202, r.text);
    return r.json;
  }

  async waitRun(id, statuses = ['done'], timeoutMs = 60000, token = this.token) {
    let last;
    await waitFor(`run ${id} to be ${statuses}`, async () => {
      last = (await this.get(`/api/v1/runs/${id}`, { token })).json;
      if (last && ['failed'].includes(last.status) && !statuses.includes('failed'))
        throw new Error(`run ${id} failed: ${last.error}`);
      return last && statuses.includes(last.status);
    }, timeoutMs, 50);
    return last;
  }

  async days(id, query = '', token = this.token) {
    const r = await this.get(`/api/v1/runs/${id}/days${query}`, { token });
    assert.equal(r.status, 200, r.text);
    return r.json.days;
  }
}

export async function startServer(opts) {
  return new Server(opts).start();
}

// `phevlife ARGS...`: its stdout lines parsed as JSON (day objects, then {"summary": ...}).
export function cli(args, timeoutMs = 120000) {
  return new Promise((res, rej) => {
    execFile(BIN, args, { maxBuffer: 1 << 30, timeout: timeoutMs }, (err, stdout, stderr) => {
      if (err) return rej(new Error(`${BIN} ${args.join(' ')}: ${err.message} ${stderr}`));
      res(stdout);
    });
  });
}

export async function cliRun(args) {
  const lines = (await cli(['run', ...args])).trim().split('\n').map((l) => JSON.parse(l));
  const summary = lines.pop().summary;
  return { days: lines, summary };
}

// Field-by-field equality of day objects (or summaries), except the wall-clock compute_ms.
export function assertSameDays(api, expected, label = '') {
  assert.equal(api.length, expected.length, `${label}: number of days`);
  for (let i = 0; i < expected.length; i++) assertSameObject(api[i], expected[i], `${label} day ${i + 1}`);
}

export function assertSameObject(a, b, label = '') {
  const skip = new Set(['compute_ms']);
  const keys = new Set([...Object.keys(a), ...Object.keys(b)]);
  for (const k of keys) {
    if (skip.has(k)) continue;
    assert.deepStrictEqual(a[k], b[k], `${label}: field ${k}`);
  }
}

// A problem document of the expected status, and optionally its pointer / parameter.
export function assertProblem(r, status, { pointer, parameter } = {}) {
  assert.equal(r.status, status, r.text);
  assert.match(r.headers.get('content-type') || '', /^application\/problem\+json/);
  assert.equal(r.json.status, status);
  assert.equal(typeof r.json.title, 'string');
  assert.equal(typeof r.json.detail, 'string');
  if (pointer !== undefined) assert.equal(r.json.pointer, pointer, r.text);
  if (parameter !== undefined) assert.equal(r.json.parameter, parameter, r.text);
}

// A public id of that kind (issue 15): the prefix and 22 random base64url characters.
export function idPattern(prefix) {
  return new RegExp(`^${prefix}_[A-Za-z0-9_-]{22}$`);
}
