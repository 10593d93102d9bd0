// Sweeps and replacement studies computed on Slurm (issue 16): the executor choice of the forms
// (only when the server offers more than one, GET /presets "executors") and, on a study's page,
// where it runs, its array's task states (one square per task: pending, running, done, retried,
// failed) and the resubmissions, from the study's `slurm` record.
import { h, fmt } from './ui.js';

const STATE_LABEL = {
  unsubmitted: 'not yet submitted', pending: 'pending', running: 'running', done: 'done',
  retry: 'ended without a result: resubmitted at the next look', failed: 'failed',
};

/** A select of the server's executors (its default first), or null when it has one only. */
export function executorSelect(presets, id) {
  const list = (presets && presets.executors) || ['local'];
  if (list.length < 2) return null;
  return h('select', { id }, list.map((e) => h('option', { value: e },
    e === 'slurm' ? 'Slurm job arrays' : 'this server\'s workers')));
}

/** The executor line and the task strip of a study (null for a local one). */
export function slurmStatus(s) {
  if (!s || s.executor !== 'slurm') return null;
  const r = s.slurm;
  if (!r) return h('div', { class: 'slurm-status muted', id: 'slurm-status' }, 'on Slurm · not yet submitted');
  const c = r.task_counts || {};
  const waiting = (c.pending || 0) + (c.unsubmitted || 0) + (c.retry || 0);
  const counts = [
    `${fmt(c.done || 0, 0)} done`, `${fmt(c.running || 0, 0)} running`, `${fmt(waiting, 0)} pending`,
    c.failed ? `${fmt(c.failed, 0)} failed` : null,
    `${fmt(r.resubmissions || 0, 0)} resubmission${r.resubmissions === 1 ? '' : 's'}`
      + (r.resubmitted_tasks && r.resubmitted_tasks.length ? ` (task${r.resubmitted_tasks.length > 1 ? 's' : ''} ${r.resubmitted_tasks.join(', ')})` : ''),
  ].filter(Boolean).join(' · ');
  const strip = h('div', { class: 'task-strip', role: 'img', 'aria-label': counts },
    (r.task_states || []).map((st, i) => h('span', {
      class: `task ${st}`, dataset: { task: String(i), state: st },
      title: `task ${i}${i < (r.lead_tasks || 0) ? (s.cells_total !== undefined ? ' (bounds)' : ' (horizon)') : ''}: ${STATE_LABEL[st] || st}`,
    })));
  return h('div', { class: 'slurm-status', id: 'slurm-status' },
    h('div', null, h('strong', null, 'on Slurm'), ` · ${fmt(r.tasks || 0, 0)} array task${r.tasks === 1 ? '' : 's'} of ${fmt(r.items_per_task || 0, 0)}`
      + ` · arrays ${(r.arrays || []).join(', ') || '–'} · `, h('span', { class: 'task-counts' }, counts)),
    strip,
    r.poll_error ? h('div', { class: 'error-text' }, `the last look at the queue failed: ${r.poll_error}`) : null,
    h('div', { class: 'muted mono' }, `spool ${r.spool}`));
}
