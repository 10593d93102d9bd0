// A day's power split and SOC over its drive, from a day object with its `profile` (interval
// means of battery and fuel-cell power on the bus, SOC at each interval's end, the fuel-cell
// command u): the run detail's kept days and a sweep cell's recomputed day draw the same charts.
import { fmt } from './ui.js';
import { chart, COMPONENT, stepped } from './charts.js';
import { serverCsv } from './download.js';

/** True when the day carries a profile with at least one interval. */
export function hasProfile(d) {
  const p = d && d.profile;
  return Boolean(p && p.t_s && p.t_s.length);
}

/** One line about the day: cycle, distance, interval, H2, cost. */
export function profileNote(d, currency) {
  const p = d.profile;
  const n = p.t_s.length;
  const step = p.step_s || (n > 1 ? p.t_s[1] - p.t_s[0] : 1);
  return `${d.cycle || ''} · ${fmt(d.distance_km, 1)} km · means over ${step} s intervals · `
    + `H2 ${fmt(d.h2_kg, 3)} kg · cost ${fmt(d.cost_total, 2)}${currency ? ` ${currency}` : ''}`;
}

/**
 * Draws the power chart into `powerEl` and the SOC chart into `socEl`, linked by cursor `group`;
 * `sources` names the API URL the day came from (its CSV download is that URL's CSV: one row per
 * interval); returns the charts (each with phevDestroy()).
 */
export function drawDayProfile(powerEl, socEl, d, group, sources = []) {
  const csv = () => sources.map((u) => serverCsv(u, 'profile'));
  const p = d.profile;
  const n = p.t_s.length;
  const step = p.step_s || (n > 1 ? p.t_s[1] - p.t_s[0] : 1);
  // Interval means held over each interval; SOC at the interval ends, from the day's start SOC.
  const x = [...p.t_s, p.t_s[n - 1] + step];
  const hold = (a) => [...a, a[n - 1]];
  const kw = (a) => a.map((v) => (v === null ? null : v / 1000));
  const soc = [d.soc_start ?? null, ...p.soc];
  const demand = p.p_batt_w.map((b, i) => (b === null || p.p_fc_w[i] === null ? null : (b + p.p_fc_w[i]) / 1000));
  return [
    chart(powerEl, {
      name: 'profile', group, sources, csv, x: { label: 'time in drive (s)' }, height: 230,
      y: { label: 'power on the bus (kW)' },
      series: [
        { label: 'demand (battery + fuel cell)', color: '#adb5bd', width: 1, paths: stepped(), digits: 2, fill: '#adb5bd22' },
        { label: 'battery', color: COMPONENT.battery.color, width: 2, paths: stepped(), digits: 2 },
        { label: 'fuel cell', color: COMPONENT.fc.color, width: 2, paths: stepped(), digits: 2 },
      ],
      data: [x, hold(demand), hold(kw(p.p_batt_w)), hold(kw(p.p_fc_w))],
    }),
    chart(socEl, {
      name: 'profile-soc', group, sources, csv, x: { label: 'time in drive (s)' }, height: 170,
      y: { label: 'SOC, u (–)', min: 0, max: 1, digits: 1 },
      series: [
        { label: 'SOC', color: '#1c7ed6', width: 2, points: n < 60, digits: 3 },
        { label: 'fuel-cell command u', color: COMPONENT.fc.color, width: 1, dash: [4, 2], paths: stepped(), digits: 2 },
      ],
      data: [x, soc, hold(p.u)],
    }),
  ];
}
