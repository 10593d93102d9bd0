// `make bench`: how long the service takes to stop (SIGTERM to exit) and to cancel, while a job
// of each kind computes (issue 15: within one simulated day, plus the final commit). Release
// build, a fresh database per repeat; medians of BENCH_REPEAT (default 5) repeats, wall clock on
// the shared machine. Usage: PHEVLIFE_BIN=build/phevlife node tests/api/bench_exit.mjs
import { Server, waitFor } from './helpers.mjs';

const REPEAT = Number(process.env.BENCH_REPEAT || 5);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor((xs.length - 1) / 2)];

// Jobs that run for many seconds, whose unit of work (a day, a cycle attempt) is short or long.
const KINDS = [
  ['run (sr, ~1 ms days)', 'runs', { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'sr', max_days: 20000, replace_at: 0.9 }],
  ['run (ddp, ~30 ms days)', 'runs', { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'ddp', max_days: 2000 }],
  ['bank (10000 cycles)', 'banks', { seed_cycle: 'hwfet', count: 10000, target_km: 161, seed: 5 }],
  ['lifetime sweep (sr cells)', 'sweeps', { vehicle: 'sedan-lfp', cycle: 'commute', strategies: ['sr'], horizon: 'lifetime', axes: { h2: [1, 2, 3, 4, 5, 6, 7, 8] } }],
  ['day sweep (ddp cells)', 'sweeps', { vehicle: 'lsv-leadacid', cycle: 'udds-lsv', strategies: ['ddp'], axes: { h2: { start: 1, stop: 50, step: 1 } } }],
  ['replacement study (ddp)', 'replace-studies', { vehicle: 'sedan-lfp', cycle: 'commute', strategy: 'ddp', thresholds: [0.6, 0.8, 1], horizon_days: 2000, dp: { decision_s: 400, soc_points: 51, u_points: 6 } }],
];

async function started(srv, path, body) {
  const r = await srv.post(`/api/v1/${path}`, body);
  if (r.status !== 202) throw new Error(r.text);
  await waitFor('running', async () => (await srv.get(`/api/v1/${path}/${r.json.id}`)).json.status === 'running', 60000, 10);
  await sleep(1500); // well inside its work
  return r.json.id;
}

async function exitTime(path, body) {
  const srv = await new Server({ workers: 2 }).start();
  await started(srv, path, body);
  const t0 = performance.now();
  srv.proc.kill('SIGTERM');
  const exit = await srv.exited;
  if (exit.code !== 0) throw new Error(`exit ${exit.code}: ${srv.err}`);
  return performance.now() - t0;
}

async function cancelTime(path, body) {
  const srv = await new Server({ workers: 2 }).start();
  try {
    const id = await started(srv, path, body);
    const t0 = performance.now();
    const r = await srv.post(`/api/v1/${path}/${id}/cancel`);
    const ms = performance.now() - t0;
    if (r.status !== 200 || r.json.status !== 'cancelled') throw new Error(`cancel: ${r.status} ${r.text}`);
    return ms;
  } finally {
    await srv.cleanup();
  }
}

console.log(`| job kind | SIGTERM to exit (median of ${REPEAT}) | max | cancel to cancelled (median) |`);
console.log('| --- | --- | --- | --- |');
for (const [label, path, body] of KINDS) {
  const exits = [], cancels = [];
  for (let i = 0; i < REPEAT; i++) {
    exits.push(await exitTime(path, body));
    cancels.push(await cancelTime(path, body));
  }
  console.log(`| ${label} | ${median(exits).toFixed(0)} ms | ${Math.max(...exits).toFixed(0)} ms | ${median(cancels).toFixed(0)} ms |`);
}
