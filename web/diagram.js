// The phase diagram in the plane of any two axes, the others fixed: each cell drawn as the paper
// draws its state (grey squares clogged, orange triangles intermittent, green diamonds
// continuous), undecided, pending and failed cells marked apart; a cell's figures on hover,
// focus or click; it fills in as jobs finish.
import {coalesce, get, newest, onEvent} from './api.js';
import {axes, axisDefaults, clearFieldErrors, errorBox, h, num, setupText, showFieldError} from './format.js';
import {figure} from './export.js';
import {marker, plot, svg} from './plot.js';

export const look = {
  clogged: {shape: 'square', fill: '#7f7f7f', stroke: '#4d4d4d', label: 'clogged'},
  intermittent: {shape: 'triangle', fill: '#ff8c1a', stroke: '#b35900', label: 'intermittent'},
  continuous: {shape: 'diamond', fill: '#2ca02c', stroke: '#1a661a', label: 'continuous'},
  undecided: {shape: 'circle', fill: '#ffffff', stroke: '#000000', label: 'undecided'},
  pending: {shape: 'circle', fill: 'none', stroke: '#999999', dash: '2 2', label: 'pending'},
  failed: {shape: 'cross', fill: 'none', stroke: '#c00000', label: 'failed'},
};

const axisNames = () => Object.keys(axes);
const xOf = (params) => params.get('x') ?? axisNames()[0];
const yOf = (params) => params.get('y') ?? axisNames()[1];

function cellText(c, x, y) {
  const ci = c.alpha_ci ? ` [${num(c.alpha_ci[0])}, ${num(c.alpha_ci[1])}]` : '';
  return `${axes[x]} ${num(c[x])}, ${axes[y]} ${num(c[y])}: ${c.state}` +
    (c.alpha !== null && c.alpha !== undefined ? `, α ${num(c.alpha)}${ci}` : '') +
    `, ${c.n_clogs} clogs, ${c.replicas} of ${c.jobs} replicas done` + (c.pending ? `, ${c.pending} pending` : '') + (c.failed ? `, ${c.failed} failed` : '');
}

function details(c, x, y) {
  const rows = [
    ['State', `${c.state}${c.state_certain === false && c.alpha !== null ? ' (the CI of α straddles 1)' : ''}`],
    ['α', c.alpha === null ? '–' : num(c.alpha)], ['95% CI of α', c.alpha_ci ? `[${num(c.alpha_ci[0])}, ${num(c.alpha_ci[1])}]` : '–'],
    ['P(α > 1)', num(c.p_alpha_gt_1)], ['Clogs', c.n_clogs], ['Replicas done', `${c.replicas} of ${c.jobs}`],
    ['Pending, failed', `${c.pending}, ${c.failed}`], ['Mean avalanche', num(c.mean_avalanche_size)], ['Fr_m', num(c.Fr_m)],
    ['Setup', c.setup],
  ];
  return h('div', {class: 'cell-details', 'data-cell': `${c[x]},${c[y]}`},
    h('h3', {}, `${axes[x]} = ${num(c[x])}, ${axes[y]} = ${num(c[y])}`),
    h('table', {class: 'kv'}, h('tbody', {}, ...rows.map(([k, v]) => h('tr', {}, h('th', {scope: 'row'}, k), h('td', {}, String(v)))))),
    h('p', {}, 'Jobs: ', ...c.job_ids.flatMap((j, k) => [k ? ', ' : '', h('a', {href: `#/jobs/${j}`}, `#${j}`)])));
}

function draw(d, show) {
  const {x, y, cells} = d;
  const distinct = (k) => [...new Set(cells.map((c) => c[k]))].sort((a, b) => a - b);
  const xs = distinct(x), ys = distinct(y);
  const legend = Object.values(look).map((l) => ({name: l.label, points: [], mode: 'markers', shape: l.shape, fill: l.fill === 'none' ? '#fff' : l.fill, stroke: l.stroke}));
  const fixed = Object.entries(d.fixed).map(([k, v]) => `${axes[k]} ${num(v)}`).join(', ');
  const el = plot({title: `Phase diagram (${fixed})`, width: 700, height: 420, legend: 'outside', role: 'group',
    x: {label: axes[x], ticks: xs.length && xs.length <= 12 ? xs : undefined, pad: 0.12},
    y: {label: axes[y], ticks: ys.length && ys.length <= 12 ? ys : undefined, pad: 0.12},
    series: [{points: cells.map((c) => [c[x], c[y]]), mode: 'none'}, ...legend]});
  const {X, Y} = el.scales;
  const layer = svg('g', {}, el);
  for (const c of cells) {
    const l = look[c.state] ?? look.undecided;
    const g = svg('g', {class: 'cell', tabindex: 0, role: 'button', 'data-x': c[x], 'data-y': c[y], 'data-state': c.state, 'data-shape': l.shape, 'aria-label': cellText(c, x, y)}, layer);
    svg('title', {}, g).textContent = cellText(c, x, y);
    marker(l.shape, X(c[x]), Y(c[y]), c.state === 'pending' ? 6 : 8,
      {fill: l.fill, stroke: l.stroke, 'stroke-width': 1.5, 'stroke-dasharray': l.dash, 'fill-opacity': c.state_certain === false && c.alpha !== null ? 0.45 : 1}, g);
    const open = () => show(c);
    g.addEventListener('click', open);
    g.addEventListener('mouseenter', open);
    g.addEventListener('focus', open);
    g.addEventListener('keydown', (ev) => { if (ev.key === 'Enter' || ev.key === ' ') { ev.preventDefault(); open(); } });
  }
  return el;
}

const options = (list, value) => list.map(([v, t]) => h('option', {value: v, selected: String(v) === String(value)}, t));

/// The setups with jobs at the fixed values, from the last answer: the one pooled is chosen.
export function setupOptions(setups, chosen) {
  return options([['', 'default: the paper’s protocol, else the setup with most jobs'],
    ...setups.map((s) => [s.hash, `${setupText(s)}: ${s.jobs} jobs`])], chosen ?? '');
}

function controls(params, apply, sweeps, setups) {
  const select = (name, label, list, value) => h('label', {}, label, h('select', {name, onchange: apply}, ...options(list, value)));
  const axisOptions = axisNames().map((a) => [a, axes[a]]);
  const x = xOf(params), y = yOf(params);
  const fixed = axisNames().filter((a) => a !== x && a !== y).map((a) => h('label', {}, `${axes[a]} fixed at`,
    h('input', {name: a, type: 'text', inputmode: 'decimal', size: 6, value: params.get(a) ?? '', placeholder: axisDefaults[a] ?? 'required', onchange: apply}),
    errorBox(a)));
  return h('form', {class: 'diagram-controls', 'aria-label': 'Diagram axes', onsubmit: (e) => { e.preventDefault(); apply(); }},
    select('x', 'x axis', axisOptions, x), select('y', 'y axis', axisOptions, y), ...fixed,
    select('sweep', 'sweep', [['', 'all jobs'], ...sweeps.map((s) => [s.id, `#${s.id} ${s.name}`])], params.get('sweep') ?? ''),
    h('label', {}, 'setup', h('select', {name: 'setup', onchange: apply}, ...setupOptions(setups, params.get('setup')))),
    errorBox('x'), errorBox('y'), errorBox('setup'));
}

/// The fixed axes a sweep ran at, where the URL gives none: its base, or a grid of one value.
async function sweepFixed(params) {
  if (!params.get('sweep')) return;
  const {request} = await get(`/sweeps/${params.get('sweep')}`);
  for (const a of axisNames()) {
    if (params.has(a) || a === xOf(params) || a === yOf(params)) continue;
    const grid = request.grid?.[a];
    const v = grid?.length === 1 ? grid[0] : request.base?.[a];
    if (v !== undefined) params.set(a, v);
  }
}

export async function diagramView(main, query) {
  const params = new URLSearchParams(query);
  await sweepFixed(params);
  const {sweeps} = await get('/sweeps');
  const hint = () => h('p', {class: 'muted'}, 'Hover, focus or click a cell for its figures.');
  const holder = h('div'), side = h('aside', {class: 'details', 'aria-live': 'polite'}, hint());
  const status = h('p', {role: 'status'});
  main.append(h('h1', {}, 'Phase diagram'));
  let form = null, data = null, setups = [];
  const apply = () => {
    const next = new URLSearchParams();
    for (const el of form.elements) if (el.name && el.value.trim()) next.set(el.name, el.value.trim());
    for (const a of axisNames()) if (a === next.get('x') || a === next.get('y')) next.delete(a);
    history.replaceState(null, '', `#/diagram?${next}`);
    params.forEach((_, k) => params.delete(k));
    next.forEach((v, k) => params.set(k, v));
    const fresh = controls(params, apply, sweeps, setups);
    form.replaceWith(fresh);
    form = fresh;
    side.replaceChildren(hint());  // the cell shown belonged to the old axes
    render();
  };
  form = controls(params, apply, sweeps, setups);
  const pooled = h('p', {class: 'setup'});
  main.append(form, status, pooled, h('div', {class: 'columns'}, holder, side));
  const show = (c) => side.replaceChildren(details(c, data.x, data.y));
  const start = newest();
  const render = async () => {
    const current = start();
    let answer;
    try {
      answer = await get(`/phase-diagram?${params}`);
    } catch (e) {
      if (!current()) return;
      clearFieldErrors(form);
      showFieldError(form, e);
      status.textContent = e.message;
      holder.replaceChildren();
      return;
    }
    if (!current()) return;
    clearFieldErrors(form);
    data = answer;
    setups = data.setups;
    form.elements.setup.replaceChildren(...setupOptions(setups, params.get('setup')));
    pooled.textContent = data.setup ? `Setup ${data.setup.hash}: ${setupText(data.setup)}` +
      (data.setups.length > 1 ? ` (${data.setups.length - 1} other setups here; choose one above)` : '') : '';
    const counts = Object.keys(look).map((s) => [s, data.cells.filter((c) => c.state === s).length]).filter(([, n]) => n);
    status.textContent = data.cells.length ? `${data.cells.length} cells: ${counts.map(([s, n]) => `${n} ${s}`).join(', ')}` : 'No job at these fixed values yet.';
    const cols = [data.x, data.y, 'state', 'alpha', 'alpha_lo', 'alpha_hi', 'p_alpha_gt_1', 'state_certain', 'n_clogs', 'replicas', 'jobs', 'pending', 'failed', 'mean_avalanche_size', 'Fr_m', 'job_ids', 'setup'];
    const rows = data.cells.map((c) => cols.map((k) => (k === 'alpha_lo' ? c.alpha_ci?.[0] : k === 'alpha_hi' ? c.alpha_ci?.[1] : k === 'job_ids' ? c.job_ids.join(' ') : c[k])));
    holder.replaceChildren(figure('phase-diagram', 'Grey squares: clogged; orange triangles: intermittent; green diamonds: continuous; pale: the CI of α straddles 1.',
      draw(data, show), () => ({columns: cols, rows, json: data})));
  };
  const refresh = coalesce(render, 1000);
  const off = onEvent((type, ev) => {
    if (type === 'reconnect' || type === 'sweep' || (type === 'job' && ev.state !== 'running')) refresh();
  });
  await render();
  return off;
}
