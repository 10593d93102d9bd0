// Schema migrations: applied in order at start-up, tracked by PRAGMA user_version, each in a
// transaction. A database made by the first migration only is upgraded with its data kept; a
// failing migration stops the start-up and leaves the database at the previous version.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readdirSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { Server, ROOT, tempDir, cliRun, assertSameDays } from './helpers.mjs';

const dirs = [];
after(() => { for (const d of dirs) rmSync(d, { recursive: true, force: true }); });

// A --root whose migrations/ holds the repository's first `upTo` files, plus `extra` ones.
function rootWith(upTo, extra = {}) {
  const dir = tempDir('phevlife-mig-');
  dirs.push(dir);
  mkdirSync(join(dir, 'migrations'));
  const files = readdirSync(join(ROOT, 'migrations')).filter((f) => /^\d{3}_.*\.sql$/.test(f)).sort();
  for (const f of files.slice(0, upTo)) symlinkSync(join(ROOT, 'migrations', f), join(dir, 'migrations', f));
  for (const [name, sql] of Object.entries(extra)) writeFileSync(join(dir, 'migrations', name), sql);
  mkdirSync(join(dir, 'server'));
  symlinkSync(join(ROOT, 'server', 'openapi.json'), join(dir, 'server', 'openapi.json'));
  return { dir, count: files.length };
}

async function startFails(opts) {
  const s = new Server(opts);
  await assert.rejects(s.start(), /server exited/);
  return s;
}

test('a database of the first migration is upgraded in order, its runs and days kept', { timeout: 60000 }, async () => {
  const data = tempDir();
  dirs.push(data);
  const first = rootWith(1);
  let srv = await new Server({ dir: data, root: first.dir, workers: 1 }).start();
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'sr', max_days: 30 });
  await srv.waitRun(run.id);
  const before = await srv.days(run.id);
  await srv.stop();

  const all = rootWith(99);
  assert.ok(all.count >= 2, 'there is a later migration to apply');
  srv = await new Server({ dir: data, root: all.dir, workers: 1 }).start();
  assert.deepEqual(await srv.days(run.id), before, 'days survive the upgrade');
  const ref = await cliRun(['--vehicle', 'sedan-lfp', '--cycle', 'udds', '--strategy', 'sr', '--days', '30']);
  assertSameDays(before, ref.days, 'after upgrade');
  // the upgraded store takes new runs
  const again = await srv.run({ vehicle: 'sedan-lfp', cycle: 'udds', strategy: 'sr', max_days: 30 });
  await srv.waitRun(again.id);
  assertSameDays(await srv.days(again.id), ref.days, 'new run');
  await srv.stop();
});

test('a failing migration stops the start and rolls back; a gap in the numbering is refused', { timeout: 60000 }, async () => {
  const data = tempDir();
  dirs.push(data);
  const good = rootWith(99);
  const n = good.count;
  let srv = await new Server({ dir: data, root: good.dir, workers: 1 }).start();
  const run = await srv.run({ vehicle: 'sedan-lfp', cycle: 'nycc', strategy: 'cdcs', max_days: 4 });
  await srv.waitRun(run.id);
  await srv.stop();

  const next = String(n + 1).padStart(3, '0');
  const broken = rootWith(99, { [`${next}_broken.sql`]: 'CREATE TABLE half_done (x INTEGER);\nDROP TABLE runs;\nSELECT * FROM no_such_table;\n' });
  const failed = await startFails({ dir: data, root: broken.dir, workers: 1 });
  assert.match(failed.err, new RegExp(`migration ${next}_broken\\.sql failed: no such table: no_such_table`));

  const gap = rootWith(99, { [`${String(n + 2).padStart(3, '0')}_later.sql`]: 'SELECT 1;' });
  const refused = await startFails({ dir: data, root: gap.dir, workers: 1 });
  assert.match(refused.err, /without gaps or duplicates/);

  // the database is as it was: the runs table is there, the half-done table is not
  srv = await new Server({ dir: data, root: good.dir, workers: 1 }).start();
  const r = await srv.get(`/api/v1/runs/${run.id}`);
  assert.equal(r.status, 200);
  assert.equal(r.json.days_done, 4);
  await srv.stop();

  // a database newer than the program is refused rather than misread
  const older = rootWith(1);
  const newer = await startFails({ dir: data, root: older.dir, workers: 1 });
  assert.match(newer.err, /written by a newer phevlife/);
});
