// The sweeps: a list with per-state counts, progress, throughput and ETA, and one sweep's jobs.
// Both follow the event stream, refetching at most once a second.
import {coalesce, get, newest, onEvent, post} from './api.js';
import {duration, h, num, states} from './format.js';

function progressBar(s) {
  const bar = h('div', {class: 'bar', role: 'progressbar', 'aria-valuemin': 0, 'aria-valuemax': s.jobs,
    'aria-valuenow': s.finished, 'aria-label': `${s.finished} of ${s.jobs} jobs finished`});
  for (const state of states) {
    const n = s.counts[state];
    if (!n) continue;
    const part = h('span', {class: `part ${state}`, title: `${n} ${state}`});
    part.style.width = `${(100 * n) / Math.max(1, s.jobs)}%`;
    bar.append(part);
  }
  return bar;
}

function counts(s) {
  return states.filter((st) => s.counts[st]).map((st) => `${s.counts[st]} ${st}`).join(', ') || 'no jobs';
}

function actions(s, refresh, status) {
  const act = async (verb) => {
    try {
      const r = await post(`/sweeps/${s.id}/${verb}`);
      status.textContent = verb === 'cancel' ? `Sweep ${s.id}: ${r.cancelled} jobs cancelled` : `Sweep ${s.id}: ${r.retried} jobs queued again`;
      status.className = 'ok';
    } catch (e) {
      status.textContent = `Sweep ${s.id}: ${e.message}`;
      status.className = 'error';
    }
    refresh();
  };
  const open = s.counts.queued + s.counts.running + s.counts.lost;
  const again = s.counts.failed + s.counts.lost + s.counts.cancelled;
  return h('td', {class: 'actions'},
    h('button', {type: 'button', disabled: open === 0, onclick: () => act('cancel'), 'aria-label': `Cancel sweep ${s.id}`}, 'Cancel'),
    h('button', {type: 'button', disabled: again === 0, onclick: () => act('retry'), 'aria-label': `Retry sweep ${s.id}`}, 'Retry'));
}

function sweepRow(s, refresh, status) {
  return h('tr', {'data-sweep': s.id},
    h('td', {}, h('a', {href: `#/sweeps/${s.id}`}, `#${s.id}`)),
    h('td', {}, s.name),
    h('td', {class: 'progress-cell'}, progressBar(s), h('span', {class: 'counts'}, `${s.finished}/${s.jobs} · ${counts(s)}`)),
    h('td', {class: 'num'}, s.particle_steps_per_s ? `${num(s.particle_steps_per_s)}/s` : '–'),
    h('td', {class: 'num eta'}, s.finished === s.jobs ? 'finished' : s.eta_s === null ? 'after its first progress' : duration(s.eta_s)),
    actions(s, refresh, status));
}

const header = () => h('tr', {}, ...['Sweep', 'Name', 'Progress', 'Throughput (particle-steps)', 'ETA', ''].map((t) => h('th', {scope: 'col'}, t)));

export async function sweepsView(main) {
  const status = h('p', {role: 'status', 'aria-live': 'polite'});
  const body = h('tbody');
  main.append(h('h1', {}, 'Sweeps'), h('p', {}, h('a', {href: '#/submit'}, 'Submit a sweep'), ' · ', h('a', {href: '#/diagram'}, 'Phase diagram')),
    status,
    h('table', {class: 'sweeps'},
      h('thead', {}, header()),
      body));
  const start = newest();
  const render = async () => {
    const current = start();
    // The newest 1000: a second page when there are more.
    let {sweeps, total} = await get('/sweeps?limit=1000');
    if (total > sweeps.length) ({sweeps} = await get(`/sweeps?limit=1000&offset=${total - 1000}`));
    if (!current()) return;
    body.replaceChildren(...sweeps.slice().reverse().map((s) => sweepRow(s, refresh, status)));
    if (!sweeps.length) body.append(h('tr', {}, h('td', {colspan: 6}, 'No sweep yet: submit one.')));
  };
  const refresh = coalesce(render, 1000);
  const off = onEvent(() => refresh());
  await render();
  return off;
}

function jobProgress(j) {
  const p = j.progress;
  if (j.state === 'done' && j.result) return `${j.result.state}`;
  if (j.state === 'failed') return j.error ?? 'failed';
  if (!p) return j.checkpoint_sim_time_s ? `checkpoint at ${num(j.checkpoint_sim_time_s)} s` : '';
  const parts = [p.phase, p.flow_time_s !== undefined ? `${num(p.flow_time_s)} of ${num(p.target_s)} s flowing` : `t ${num(p.sim_time_s)} s`];
  if (p.exits !== undefined) parts.push(`${p.exits} exits`, `${p.clogs} clogs`);
  if (p.eta_s !== null && p.eta_s !== undefined && j.state === 'running') parts.push(`ETA ${duration(p.eta_s)}`);
  return parts.join(' · ');
}

function jobRow(j) {
  return h('tr', {'data-job': j.id, 'data-state': j.state},
    h('td', {}, h('a', {href: `#/jobs/${j.id}`}, `#${j.id}`)),
    h('td', {class: 'num'}, num(j.D_over_dp)), h('td', {class: 'num'}, num(j.mu_s)), h('td', {class: 'num'}, num(j.e)),
    h('td', {class: 'num'}, num(j.Lx_mm)), h('td', {class: 'num'}, j.packing_seed),
    h('td', {class: `state ${j.state}`}, j.state),
    h('td', {class: 'job-progress'}, jobProgress(j)),
    h('td', {class: 'num'}, j.result ? num(j.result.alpha) : ''),
    h('td', {class: 'num'}, j.result ? j.result.n_clogs : ''));
}

export async function sweepView(main, id) {
  const head = h('div');
  const body = h('tbody');
  const status = h('p', {role: 'status', 'aria-live': 'polite'});
  main.append(h('h1', {}, `Sweep #${id}`), head, status,
    h('p', {}, h('a', {href: `#/diagram?sweep=${id}`}, 'Its phase diagram'), ' · ', h('a', {href: `#/froude?sweep=${id}`}, 'Its Fr_m'), ' · ', h('a', {href: '#/sweeps'}, 'All sweeps')),
    h('table', {class: 'jobs'},
      h('thead', {}, h('tr', {}, ...['Job', 'D/dp', 'μs', 'e', 'Lx [mm]', 'seed', 'State', 'Progress', 'α', 'clogs'].map((t) => h('th', {scope: 'col'}, t)))),
      body));
  const pageSize = 200;
  let jobs = new Map(), offset = 0;
  const pager = h('p', {class: 'pager'});
  main.append(pager);
  const start = newest();
  const render = async () => {
    const current = start();
    const s = await get(`/sweeps/${id}`);
    if (!current()) return;
    offset = Math.min(offset, Math.max(0, (Math.ceil(s.jobs / pageSize) - 1) * pageSize));
    const list = (await get(`/jobs?sweep=${id}&limit=${pageSize}&offset=${offset}`)).jobs;
    if (!current()) return;
    jobs = new Map(list.map((j) => [j.id, j]));
    const turn = (by) => () => { offset += by; render(); };
    pager.replaceChildren(...(s.jobs > pageSize ? [`Jobs ${offset + 1}–${offset + list.length} of ${s.jobs} `,
      h('button', {type: 'button', disabled: offset === 0, onclick: turn(-pageSize)}, 'Previous'),
      h('button', {type: 'button', disabled: offset + pageSize >= s.jobs, onclick: turn(pageSize)}, 'Next')] : []));
    head.replaceChildren(h('table', {class: 'sweeps'}, h('thead', {}, header()), h('tbody', {}, sweepRow(s, refresh, status))),
      h('p', {class: 'muted'}, `${s.name}: ${s.jobs} jobs, ${num(s.planned_particle_steps)} particle-steps planned, ${num(s.done_particle_steps)} done`));
    body.replaceChildren(...list.map(jobRow));
  };
  const refresh = coalesce(render, 1000);
  const off = onEvent((type, ev) => {
    const j = type === 'job' ? jobs.get(ev.job_id) : null;
    if (j && ev.state === 'running' && ev.progress && j.state === 'running') {
      // a heartbeat: the row changes in place, no refetch
      j.progress = ev.progress;
      body.querySelector(`tr[data-job="${j.id}"] .job-progress`).textContent = jobProgress(j);
      return;
    }
    if (type === 'reconnect' || j || type === 'sweep') refresh();
  });
  await render();
  return off;
}
