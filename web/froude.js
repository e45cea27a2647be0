// Fr_m against D/dp, one colour per mu_s: the continuous-flow results, the least-squares fit of
// Eq. 2 and the paper's line beside it.
import {coalesce, get, onEvent} from './api.js';
import {h, num} from './format.js';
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

function draw(d) {
  const groups = new Map();
  for (const p of d.points) groups.set(p.mu_s, [...(groups.get(p.mu_s) ?? []), [p.D_over_dp, p.Fr_m]]);
  const mus = [...groups.keys()].sort((a, b) => a - b);
  const xs = d.points.map((p) => p.D_over_dp);
  const span = xs.length ? [Math.min(...xs) - 0.5, Math.max(...xs) + 0.5] : [2, 6];
  const series = [];
  mus.forEach((mu, k) => {
    const colour = colours[k % colours.length];
    series.push({name: `μs ${num(mu)}`, points: groups.get(mu), mode: 'markers', shape: 'circle', colour, size: 4.5});
    if (d.fit) series.push({name: `fit, μs ${num(mu)}`, points: line(d.fit.Theta, d.fit.chi !== null ? d.fit.chi * mu + d.fit.xi : d.fit.offset, span), mode: 'line', colour});
    series.push({name: `paper, μs ${num(mu)}`, points: line(d.paper.Theta, d.paper.chi * mu + d.paper.xi, span), mode: 'line', colour, dash: '5 4', width: 1.2});
  });
  return plot({title: 'Maximum flow rate', x: {label: 'D/dp'}, y: {label: 'Fr_m', min: 0}, series});
}

export async function froudeView(main, query) {
  const params = new URLSearchParams(query);
  const holder = h('div'), table = h('div'), status = h('p', {role: 'status'});
  main.append(h('h1', {}, 'Maximum flow rate Fr', h('sub', {}, 'm'), ' against D/dp'), status, holder, table);
  const render = async () => {
    const d = await get(`/froude?${params}`);
    status.textContent = `${d.points.length} continuous-flow results${params.toString() ? ` (${params})` : ''}`;
    const rows = d.points.map((p) => [p.job_id, p.D_over_dp, p.mu_s, p.e, p.Lx_mm, p.Fr_m]);
    holder.replaceChildren(figure('froude', 'Points: continuous-flow jobs; solid: the fit of Eq. 2; dashed: the paper’s Θ, χ, ξ.', draw(d),
      () => ({columns: ['job_id', 'D_over_dp', 'mu_s', 'e', 'Lx_mm', 'Fr_m'], rows, json: d})));
    table.replaceChildren(fitTable(d));
  };
  const refresh = coalesce(render, 1000);
  const off = onEvent((type, ev) => { if (type === 'reconnect' || (type === 'job' && ev.state === 'done')) refresh(); });
  await render();
  return off;
}
