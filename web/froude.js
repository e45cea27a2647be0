// Fr_m against D/dp, one colour per mu_s: the continuous-flow results, the least-squares fit of
// Eq. 2 and the paper's line beside it.
import {coalesce, get, newest, onEvent} from './api.js';
import {axes, axisDefaults, clearFieldErrors, errorBox, h, num, setupText, showFieldError} from './format.js';
import {setupOptions} from './diagram.js';
import {figure} from './export.js';
import {colours, plot} from './plot.js';

const line = (Theta, offset, xs) => xs.map((x) => [x, Theta * (x - offset)]);

function fitTable(d) {
  const f = d.fit, p = d.paper;
  const pm = (v, se) => (v === null || v === undefined ? '–' : `${num(v)}${se ? ` ± ${num(se)}` : ''}`);
  const oneMu = f && f.chi === null;  // one mu_s: only the offset chi mu_s + xi is identified
  const rows = [['Θ', pm(f?.Theta, f?.Theta_se), num(p.Theta)],
    ['χ', oneMu ? '–' : pm(f?.chi, f?.chi_se), num(p.chi)], ['ξ', oneMu ? '–' : pm(f?.xi, f?.xi_se), num(p.xi)]];
  if (oneMu) rows.push(['χ μs + ξ', pm(f.offset, f.offset_se), '']);
  if (f) rows.push(['rms residual', num(f.rms_residual), ''], ['points', f.points, '']);
  return h('table', {class: 'fit'}, h('caption', {}, `${d.equation}: least squares (± standard error) and the paper's constants` +
      (f ? '' : '; no fit yet: it needs continuous-flow results at two D/dp or more')),
    h('thead', {}, h('tr', {}, h('th', {scope: 'col'}, ''), h('th', {scope: 'col'}, 'fit'), h('th', {scope: 'col'}, 'paper'))),
    h('tbody', {}, ...rows.map((r) => h('tr', {}, h('th', {scope: 'row'}, r[0]), h('td', {}, r[1]), h('td', {}, r[2])))));
}

function draw(d, query) {
  const groups = new Map();
  for (const p of d.points) groups.set(p.mu_s, [...(groups.get(p.mu_s) ?? []), [p.D_over_dp, p.Fr_m]]);
  const mus = [...groups.keys()].sort((a, b) => a - b);
  const xs = d.points.map((p) => p.D_over_dp);
  const span = xs.length ? [Math.min(...xs) - 0.5, Math.max(...xs) + 0.5] : [2, 8];
  if (!mus.length) mus.push(query.mu_s ?? axisDefaults.mu_s);  // no result yet: the paper's line alone
  const series = [];
  mus.forEach((mu, k) => {
    const colour = colours[k % colours.length];
    if (groups.has(mu)) series.push({name: `μs ${num(mu)}`, points: groups.get(mu), mode: 'markers', shape: 'circle', colour, size: 4.5});
    if (d.fit) series.push({name: `fit, μs ${num(mu)}`, points: line(d.fit.Theta, d.fit.chi !== null ? d.fit.chi * mu + d.fit.xi : d.fit.offset, span), mode: 'line', colour});
    series.push({name: `paper, μs ${num(mu)}`, points: line(d.paper.Theta, d.paper.chi * mu + d.paper.xi, span), mode: 'line', colour, dash: '5 4', width: 1.2});
  });
  return plot({title: 'Maximum flow rate', width: 680, legend: 'outside', x: {label: 'D/dp'}, y: {label: 'Fr_m', min: 0}, series});
}

/// The filters of GET /froude: mu_s, e, Lx_mm (empty: every value) and the sweep.
function controls(params, sweeps, apply) {
  const input = (name, label) => h('label', {}, label, h('input', {name, type: 'text', inputmode: 'decimal', size: 6, value: params.get(name) ?? '', placeholder: 'any', onchange: apply}),
    errorBox(name));
  return h('form', {class: 'diagram-controls', 'aria-label': 'Filters', onsubmit: (e) => { e.preventDefault(); apply(); }},
    input('mu_s', axes.mu_s), input('e', axes.e), input('Lx_mm', axes.Lx_mm),
    h('label', {}, 'sweep', h('select', {name: 'sweep', onchange: apply}, h('option', {value: ''}, 'all jobs'),
      ...sweeps.map((s) => h('option', {value: s.id, selected: String(s.id) === params.get('sweep')}, `#${s.id} ${s.name}`)))),
    h('label', {}, 'setup', h('select', {name: 'setup', onchange: apply}, ...setupOptions([], params.get('setup')))), errorBox('setup'));
}

export async function froudeView(main, query) {
  const params = new URLSearchParams(query);
  const {sweeps} = await get('/sweeps');
  const holder = h('div'), table = h('div'), status = h('p', {role: 'status'});
  const form = controls(params, sweeps, () => {
    for (const el of form.elements) if (el.name) el.value.trim() ? params.set(el.name, el.value.trim()) : params.delete(el.name);
    history.replaceState(null, '', `#/froude?${params}`);
    refresh();
  });
  const pooled = h('p', {class: 'setup'});
  main.append(h('h1', {}, 'Maximum flow rate Fr', h('sub', {}, 'm'), ' against D/dp'), form, status, pooled, h('div', {class: 'columns'}, holder, table));
  const start = newest();
  const render = async () => {
    const current = start();
    let d;
    try {
      d = await get(`/froude?${params}`);
    } catch (e) {
      if (!current()) return;
      clearFieldErrors(form);
      showFieldError(form, e);
      status.textContent = e.message;
      return;
    }
    if (!current()) return;
    clearFieldErrors(form);
    form.elements.setup.replaceChildren(...setupOptions(d.setups, params.get('setup')));
    pooled.textContent = d.setup ? `Setup ${d.setup.hash}: ${setupText(d.setup)}` : '';
    status.textContent = `${d.points.length} continuous-flow results${params.toString() ? ` (${params})` : ''}`;
    const rows = d.points.map((p) => [p.job_id, p.D_over_dp, p.mu_s, p.e, p.Lx_mm, p.Fr_m]);
    holder.replaceChildren(figure('froude', 'Points: continuous-flow jobs; solid: the fit of Eq. 2; dashed: the paper’s Θ, χ, ξ.', draw(d, {mu_s: params.has('mu_s') ? Number(params.get('mu_s')) : undefined}),
      () => ({columns: ['job_id', 'D_over_dp', 'mu_s', 'e', 'Lx_mm', 'Fr_m'], rows, json: d})));
    table.replaceChildren(fitTable(d));
  };
  const refresh = coalesce(render, 1000);
  const off = onEvent((type, ev) => { if (type === 'reconnect' || (type === 'job' && ev.state === 'done')) refresh(); });
  await render();
  return off;
}
