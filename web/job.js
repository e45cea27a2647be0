// One job: its parameters and provenance, live progress, and once done the paper's plots of it:
// Q(t), the CCDF of clog lifetimes with the fitted tail, the avalanche sizes, the kinetic energy
// after clogs, and the exits over time.
import {ApiError, coalesce, get, onEvent, post} from './api.js';
import {duration, h, num} from './format.js';
import {figure} from './export.js';
import {plot} from './plot.js';

function table(rows) {
  return h('table', {class: 'kv'}, h('tbody', {}, ...rows.map(([k, v]) => h('tr', {}, h('th', {scope: 'row'}, k), h('td', {}, v)))));
}

function progressRows(j) {
  const p = j.progress ?? {};
  const rows = [['State', h('span', {class: `state ${j.state}`, 'data-role': 'state'}, j.state)]];
  if (j.error) rows.push(['Error', j.error]);
  if (j.progress) {
    rows.push(['Phase', p.phase], ['Simulated time', `${num(p.sim_time_s)} s`]);
    if (p.flow_time_s !== undefined) rows.push(['Since the release', `${num(p.flow_time_s)} s of ${num(p.target_s)} s`]);
    if (p.exits !== undefined) rows.push(['Exits', p.exits], ['Clogs', p.clogs]);
    if (p.fill && p.fill.method === 'rounds') rows.push(['Fill', `${p.fill.placed} of ${p.fill.target} spheres (round ${p.fill.round})`]);
    else if (p.fill) rows.push(['Fill', `growing in place: ${p.fill.increment} of ${p.fill.increments} increments, radius ${p.fill.radius_fraction.toFixed(3)} of full`]);
    rows.push(['Speed', `${num(p.particle_steps_per_s)} particle-steps/s`]);
    if (j.state === 'running') rows.push(['ETA (the job)', duration(p.eta_s)]);
  } else if (j.checkpoint_sim_time_s !== null) rows.push(['Checkpoint', `${num(j.checkpoint_sim_time_s)} s`]);
  return rows;
}

/// The CCDF of the clog lifetimes: P(T > tau) at each complete lifetime.
function ccdf(durations) {
  const t = [...durations].sort((a, b) => a - b);
  return t.map((v, k) => [v, (t.length - k) / t.length]);
}

/// The fitted tail drawn on the CCDF: P(T > tau) = (n_tail / n) (tau / x_min)^-alpha.
function tailLine(c) {
  if (c.alpha === null || c.x_min_s === null || !c.clog_durations_s.length) return [];
  const n = c.clog_durations_s.length, share = c.n_tail / n;
  const top = Math.max(...c.clog_durations_s);
  return Array.from({length: 21}, (_, k) => c.x_min_s * (top / c.x_min_s) ** (k / 20)).map((t) => [t, share * (t / c.x_min_s) ** -c.alpha]);
}

/// The avalanche sizes over their mean, as a normalised histogram (probability density).
function avalancheHistogram(sizes) {
  if (!sizes.length) return [];
  const mean = sizes.reduce((a, b) => a + b, 0) / sizes.length;
  if (!(mean > 0)) return [];
  const x = sizes.map((s) => s / mean);
  const bins = Math.min(20, Math.max(4, Math.ceil(Math.sqrt(x.length)))), top = Math.max(...x), w = top / bins;
  const counts = new Array(bins).fill(0);
  for (const v of x) counts[Math.min(bins - 1, Math.floor(v / w))]++;
  return counts.map((c, k) => [(k + 0.5) * w, c / (x.length * w)]).filter((p) => p[1] > 0);
}

function thin(points, max = 3000) {
  if (points.length <= max) return points;
  const step = points.length / max;
  const out = [];
  for (let k = 0; k < max; ++k) out.push(points[Math.floor(k * step)]);
  out.push(points[points.length - 1]);
  return out;
}

function plots(id, r, s) {
  const c = r.clogs;
  const Q = s.Q_kg_per_s.map((q, k) => [(k + 1) * s.Q_bin_s, q]);
  const exits = thin(s.exit_times_s.map((t, k) => [t, k + 1]));
  const cc = ccdf(c.clog_durations_s), tail = tailLine(c);
  const av = avalancheHistogram(c.avalanche_sizes);
  const ke = r.ke_after_clog.map((p) => [p.lag_s, p.mean_ke_ratio]);
  const alpha = c.alpha === null ? 'no power-law fit (too few clogs)' : `α = ${num(c.alpha)}${c.alpha_ci ? ` [${num(c.alpha_ci[0])}, ${num(c.alpha_ci[1])}]` : ''}, tail of ${c.n_tail} from ${num(c.x_min_s)} s`;
  const pair = (cols, rows) => ({columns: cols, rows, json: rows.map((row) => Object.fromEntries(cols.map((k, i) => [k, row[i]])))});
  return [
    figure(`job-${id}-flow-rate`, `Q(t), bins of ${num(s.Q_bin_s)} s`,
      plot({title: 'Flow rate', x: {label: 't since the release [s]', min: 0}, y: {label: 'Q [kg/s]', min: 0}, series: [{points: [[0, Q[0]?.[1] ?? 0], ...Q], mode: 'step'}]}),
      () => pair(['t_end_s', 'Q_kg_per_s'], Q)),
    figure(`job-${id}-clog-ccdf`, `CCDF of ${c.clog_durations_s.length} clog lifetimes; ${alpha}`,
      plot({title: 'Clog lifetimes', x: {label: 'τ [s]', log: true}, y: {label: 'P(T > τ)', log: true, max: 1.25},
        series: [{name: 'measured', points: cc, mode: 'markers', shape: 'circle'}, ...(tail.length ? [{name: `α = ${num(c.alpha)}`, points: tail, mode: 'line', colour: '#d62728', dash: '6 3'}] : [])]}),
      () => ({...pair(['tau_s', 'ccdf'], cc), json: {ccdf: cc, alpha: c.alpha, alpha_ci: c.alpha_ci, x_min_s: c.x_min_s, n_tail: c.n_tail}})),
    figure(`job-${id}-avalanches`, `Avalanche sizes over their mean ⟨s⟩ = ${num(c.mean_avalanche_size)}, ${c.avalanche_sizes.length} avalanches`,
      plot({title: 'Avalanche sizes', x: {label: 's / ⟨s⟩', min: 0}, y: {label: 'P(s / ⟨s⟩)', log: true}, series: [{points: av, mode: 'markers', shape: 'square'}]}),
      () => ({...pair(['s_over_mean', 'density'], av), json: {histogram: av, sizes: c.avalanche_sizes}})),
    figure(`job-${id}-ke-after-clog`, 'Mean kinetic energy after a clog over its value at the clog, over the clogs still blocked',
      plot({title: 'Kinetic energy after clogs', x: {label: 'lag since the clog [s]', min: 0}, y: {label: 'KE(lag) / KE(0)', log: true}, series: [{points: ke, mode: 'line'}]}),
      () => pair(['lag_s', 'mean_ke_ratio'], ke)),
    figure(`job-${id}-exits`, `${s.exit_times_s.length} exits`,
      plot({title: 'Exits', x: {label: 't since the release [s]', min: 0}, y: {label: 'exits', min: 0}, series: [{points: [[0, 0], ...exits], mode: 'step'}]}),
      () => pair(['t_s', 'exits'], s.exit_times_s.map((t, k) => [t, k + 1]))),
  ];
}

// The fill's steps and wall time; a kept fill names the job that settled it.
function fillText(f, p) {
  const steps = `${f.method}: ${f.fill_steps} steps, then ${f.settle_steps} of settling`;
  if (p.fill_reused) return `${steps}: kept from ${p.fill_reused.spec_hash}, which took ${duration(p.fill_reused.release_wall_s)}`;
  return p.release_wall_s ? `${steps}, ${duration(p.release_wall_s)}` : steps;
}

function provenance(r) {
  const p = r.provenance;
  return table([
    ['State', `${r.state} (ended by ${r.window.ended_by} at ${num(r.window.t_end_s)} s)`],
    ['α', r.clogs.alpha === null ? '–' : `${num(r.clogs.alpha)}${r.clogs.alpha_ci ? ` [${num(r.clogs.alpha_ci[0])}, ${num(r.clogs.alpha_ci[1])}]` : ''}`],
    ['Exits, clogs', `${r.exits.count}, ${r.clogs.n_clogs}`],
    ['Q mean', `${num(r.flow_rate.Q_mean_kg_per_s)} kg/s`], ['Fr_m', num(r.flow_rate.Fr_m)],
    ['D, dp', `${num(r.D_mm)} mm, ${num(r.dp_mm)} mm`], ['Particles', r.particles], ['Bed φ', num(r.flow_rate.bed_phi)],
    ...(r.fill ? [['Fill', fillText(r.fill, p)]] : []),
    ['Spec hash', r.spec_hash], ['Seeds', `frame ${p.seeds.frame}, packing ${p.seeds.packing}`],
    ['poreflow', `${p.poreflow_version}, ${p.threads} thread(s), ${duration(p.wall_s)}, ${num(p.particle_steps_per_s)} particle-steps/s`],
  ]);
}

export async function jobView(main, id) {
  const status = h('p', {role: 'status', 'aria-live': 'polite'});
  const progress = h('section', {'aria-label': 'Progress'});
  const detail = h('div', {class: 'columns'});
  const figures = h('section', {class: 'figures', 'aria-label': 'Plots'});
  const buttons = h('p');
  main.append(h('h1', {}, `Job #${id}`), buttons, status, progress, detail, figures);
  let job = null, shownResult = false;
  const act = async (verb, body) => {
    try {
      await post(`/jobs/${id}/${verb}`, body);
      status.textContent = verb === 'cancel' ? 'Cancel requested' : 'Queued again';
    } catch (e) {
      status.textContent = e.message;
    }
  };
  const render = async () => {
    job = await get(`/jobs/${id}`);
    progress.replaceChildren(h('h2', {}, 'Progress'), table(progressRows(job)));
    buttons.replaceChildren(
      ...job.sweeps.map((s) => h('a', {href: `#/sweeps/${s}`, class: 'pill'}, `sweep #${s}`)),
      h('button', {type: 'button', disabled: !['queued', 'running', 'lost'].includes(job.state), onclick: () => act('cancel')}, 'Cancel'),
      h('button', {type: 'button', disabled: !['failed', 'lost', 'cancelled'].includes(job.state), onclick: () => act('retry', {})}, 'Retry'),
      h('button', {type: 'button', disabled: !['failed', 'lost', 'cancelled'].includes(job.state), onclick: () => act('retry', {fresh: true})}, 'Retry from the start'));
    const spec = Object.entries(job.spec).flatMap(([k, v]) =>
      v !== null && typeof v === 'object' ? Object.entries(v).map(([sub, w]) => [`${k}.${sub}`, String(w)]) : [[k, String(v)]]);
    const attempts = job.attempts.map((a) => [`attempt ${a.id}`, `${a.worker}: ${a.outcome ?? 'running'}${a.sim_time_s !== null ? ` at ${num(a.sim_time_s)} s` : ''}${a.error ? ` (${a.error})` : ''}`]);
    detail.replaceChildren(h('section', {}, h('h2', {}, 'Parameters'), table(spec)),
      h('section', {'data-role': 'provenance'}, h('h2', {}, 'Provenance'), table([['Spec hash', job.spec_hash], ...attempts])));
    if (job.state === 'done' && !shownResult) {
      shownResult = true;
      try {
        const [r, s] = await Promise.all([get(`/jobs/${id}/result`), get(`/jobs/${id}/series`)]);
        detail.lastChild.replaceChildren(h('h2', {}, 'Result and provenance'), provenance(r), table(attempts));
        figures.replaceChildren(h('h2', {}, 'Plots'), ...plots(id, r, s));
      } catch (e) {
        shownResult = false;
        figures.replaceChildren(h('p', {class: 'error'}, e instanceof ApiError ? e.message : String(e)));
      }
    }
  };
  const refresh = coalesce(render, 500);
  const off = onEvent((type, ev) => {
    if (type === 'reconnect') return refresh();
    if (type !== 'job' || ev.job_id !== id) return;
    if (ev.progress && job && ev.state === 'running' && job.state === 'running') {
      job.progress = ev.progress;  // a heartbeat: redraw the progress only
      progress.replaceChildren(h('h2', {}, 'Progress'), table(progressRows(job)));
    } else refresh();
  });
  await render();
  return off;
}
