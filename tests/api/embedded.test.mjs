// `phevlife serve` without --root reads no file of the source tree (issue 12): the migrations,
// the OpenAPI document and the dashboard are built into the binary. Started with its current
// directory a fresh temporary one (no migrations/, static/ or server/ there), it migrates a new
// database and serves the same bytes as the repository's files.
import { test } from 'node:test';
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
        assert.match(etag, /^"[0-9a-f]+-[0-9a-f]+"$/);
        assert.equal((await fetch(url + path, { headers: { 'if-none-match': etag } })).status, 304, path);
      }
    }
    assert.equal((await fetch(url + '/js/no-such.js')).status, 404);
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
