// `phevlife serve` without --root reads no file of the source tree (issue 12): the migrations,
// the OpenAPI document and the dashboard are built into the binary. Started with its current
// directory a fresh temporary one (no migrations/, static/ or server/ there), it migrates a new
// database and serves the same bytes as the repository's files.
import { test } from 'node:test';
import http from 'node:http';
import { gunzipSync } from 'node:zlib';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { readFileSync, readdirSync, existsSync } from 'node:fs';
import { join } from 'node:path';
import { spawnSync } from 'node:child_process';
import { BIN, ROOT, tempDir, waitFor } from './helpers.mjs';

test('serve from any directory: /, a static module, the OpenAPI document and a migrated database come from the binary', { timeout: 60000 }, async () => {
  const cwd = tempDir('phevlife-cwd-');
  const proc = spawn(BIN, ['serve', '--port', '0', '--db', 'data/phevlife.db', '--workers', '1'], { cwd, stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '', err = '';
  proc.stdout.on('data', (d) => { out += d; });
  proc.stderr.on('data', (d) => { err += d; });
  const exited = new Promise((res) => proc.on('exit', (code) => res(code)));
  try {
    const port = await waitFor('the server to listen', () => {
      if (proc.exitCode !== null) throw new Error(`server exited: ${err}`);
      const m = /listening on http:\/\/127\.0\.0\.1:(\d+)\//.exec(out);
      return m && Number(m[1]);
    }, 15000);
    const url = `http://127.0.0.1:${port}`;
    for (const [path, file, type] of [['/', 'static/index.html', 'text/html; charset=utf-8'],
      ['/js/main.js', 'static/js/main.js', 'text/javascript; charset=utf-8'],
      ['/vendor/uPlot.min.css', 'static/vendor/uPlot.min.css', 'text/css; charset=utf-8'],
      ['/api/v1/openapi.json', 'server/openapi.json', 'application/json']]) {
      const r = await fetch(url + path);
      assert.equal(r.status, 200, path);
      assert.equal(r.headers.get('content-type'), type, path);
      assert.deepEqual(Buffer.from(await r.arrayBuffer()), readFileSync(join(ROOT, file)), `${path} is ${file}`);
      const etag = r.headers.get('etag');
      if (path !== '/api/v1/openapi.json') {
        assert.match(etag, /^"[0-9a-f]+-[0-9a-f]+(-gz)?"$/);
        assert.equal((await fetch(url + path, { headers: { 'if-none-match': etag } })).status, 304, path);
      }
    }
    assert.equal((await fetch(url + '/js/no-such.js')).status, 404);
    // text files go gzipped to a client that takes gzip (fetch does, and unpacks them above)
    const raw = (path, enc) => new Promise((res, rej) => {
      http.get(url + path, { headers: enc === undefined ? {} : { 'accept-encoding': enc } }, (r) => {
        const parts = [];
        r.on('data', (d) => parts.push(d));
        r.on('end', () => res({ status: r.statusCode, headers: r.headers, body: Buffer.concat(parts) }));
      }).on('error', rej);
    });
    for (const [path, file] of [['/js/main.js', 'static/js/main.js'], ['/', 'static/index.html'], ['/vendor/uPlot.min.css', 'static/vendor/uPlot.min.css']]) {
      const want = readFileSync(join(ROOT, file));
      const z = await raw(path, 'br, gzip;q=0.8');
      assert.equal(z.headers['content-encoding'], 'gzip', path);
      assert.equal(z.headers.vary, 'Accept-Encoding', path);
      assert.ok(z.body.length < want.length, `${path}: ${z.body.length} of ${want.length} bytes`);
      assert.deepEqual(gunzipSync(z.body), want, `${path} unpacks to ${file}`);
      assert.match(z.headers.etag, /-gz"$/);
      for (const enc of [undefined, 'identity', 'gzip;q=0', 'deflate']) {
        const plain = await raw(path, enc);
        assert.equal(plain.headers['content-encoding'], undefined, `${path} with ${enc}`);
        assert.equal(plain.headers.vary, 'Accept-Encoding');
        assert.deepEqual(plain.body, want);
        assert.doesNotMatch(plain.headers.etag, /-gz"$/);
      }
    }
    // the database is at the schema of the repository's last migration, and it works
    const token = readFileSync(join(cwd, 'data', 'default.token'), 'utf8').trim();
    const team = await fetch(url + '/api/v1/team', { headers: { authorization: `Bearer ${token}` } });
    assert.equal(team.status, 200);
    const migrations = readdirSync(join(ROOT, 'migrations')).filter((f) => /^\d{3}_.*\.sql$/.test(f));
    const v = spawnSync('python3', ['-c', 'import sqlite3, sys; print(sqlite3.connect(sys.argv[1]).execute("PRAGMA user_version").fetchone()[0])', join(cwd, 'data', 'phevlife.db')], { encoding: 'utf8' });
    assert.equal(v.status, 0, v.stderr);
    assert.equal(Number(v.stdout), migrations.length);
    // nothing of the source tree was needed or made here
    for (const d of ['migrations', 'static', 'server']) assert.equal(existsSync(join(cwd, d)), false, d);
  } finally {
    proc.kill('SIGTERM');
    assert.equal(await exited, 0, err);
  }
  assert.doesNotMatch(err, /AddressSanitizer|LeakSanitizer|runtime error:/);
});
