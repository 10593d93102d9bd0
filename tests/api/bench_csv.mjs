// Figures of the CSV answers (issue 13): the server's peak resident memory (VmHWM) while it
// serves a 20 000-day run's days as CSV and as JSON (both streamed), each in a fresh
// server process on the same database, and the time to serve 2000 days either way (median of
// BENCH_REPEAT requests). Loopback only; about a minute.
// Usage: PHEVLIFE_BIN=build/phevlife node tests/api/bench_csv.mjs
import { readFileSync } from 'node:fs';
import { Server, tempDir } from './helpers.mjs';

const REPEAT = Number(process.env.BENCH_REPEAT || 7);
const dir = tempDir('phevlife-bench-csv-');

const hwmKb = (pid) => Number(/VmHWM:\s+(\d+) kB/.exec(readFileSync(`/proc/${pid}/status`, 'utf8'))[1]);
const median = (a) => a.slice().sort((x, y) => x - y)[Math.floor(a.length / 2)];

async function fetchBody(srv, path) {
  const t0 = process.hrtime.bigint();
  const res = await fetch(srv.url + path, { headers: { authorization: `Bearer ${srv.token}` } });
  const bytes = (await res.arrayBuffer()).byteLength;
  if (res.status !== 200) throw new Error(`${path}: ${res.status}`);
  return { ms: Number(process.hrtime.bigint() - t0) / 1e6, bytes };
}

let srv = await new Server({ dir, workers: 1 }).start();
const speed = [0, ...Array.from({ length: 29 }, (_, i) => 3 * (i + 1)), ...Array(60).fill(87), ...Array.from({ length: 29 }, (_, i) => 87 - 3 * (i + 1))];
const cyc = (await srv.post('/api/v1/cycles', { name: 'blip', speed_kmh: speed })).json.id;
const run = await srv.run({ vehicle: 'sedan-lfp', cycle: cyc, strategy: 'sr', replace_at: 0.9, max_days: 20000 });
await srv.waitRun(run.id, ['done'], 600000);
const short = await srv.run({ vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', replace_at: 0.9, max_days: 2000 });
await srv.waitRun(short.id, ['done'], 600000);
await srv.stop();

console.log('20 000-day run (sr, sedan-lfp, a 2-minute cycle): peak RSS of a fresh server serving its days once');
for (const [label, q] of [['CSV (streamed)', '?format=csv'], ['JSON (streamed)', '']]) {
  srv = await new Server({ dir, workers: 1 }).start();
  const before = hwmKb(srv.proc.pid);
  const r = await fetchBody(srv, `/api/v1/runs/${run.id}/days${q}`);
  const after = hwmKb(srv.proc.pid);
  console.log(`  ${label.padEnd(15)} VmHWM ${(before / 1024).toFixed(1)} MiB at start -> ${(after / 1024).toFixed(1)} MiB (+${((after - before) / 1024).toFixed(1)} MiB); body ${(r.bytes / 1048576).toFixed(1)} MiB in ${r.ms.toFixed(0)} ms`);
  await srv.stop();
}

srv = await new Server({ dir, workers: 1 }).start();
console.log(`2000-day run (sr, sedan-lfp, commute): time to serve all its days, median of ${REPEAT}`);
for (const [label, q] of [['CSV', '?format=csv'], ['JSON', ''], ['CSV, 3 fields', '?format=csv&fields=cost_total,delta_b,delta_fc'], ['JSON, 3 fields', '?fields=cost_total,delta_b,delta_fc']]) {
  const times = [];
  let bytes = 0;
  await fetchBody(srv, `/api/v1/runs/${short.id}/days${q}`); // warm: the pages in SQLite's cache
  for (let i = 0; i < REPEAT; i++) {
    const r = await fetchBody(srv, `/api/v1/runs/${short.id}/days${q}`);
    bytes = r.bytes;
    times.push(r.ms);
  }
  console.log(`  ${label.padEnd(15)} ${median(times).toFixed(1)} ms (${(bytes / 1048576).toFixed(2)} MiB)`);
}
await srv.cleanup();
