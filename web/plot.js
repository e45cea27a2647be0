// Hand-written SVG plots: linear and log axes, lines, steps and the paper's markers. SVG, so a
// plot exports as the vector file the page draws, with presentation attributes only (no CSS).

const NS = 'http://www.w3.org/2000/svg';

export function svg(name, attrs = {}, parent = null) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) e.setAttribute(k, v);
  if (parent) parent.append(e);
  return e;
}

export const colours = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22'];

function niceStep(span, count) {
  const raw = span / Math.max(1, count);
  const mag = 10 ** Math.floor(Math.log10(raw));
  const f = raw / mag;
  return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
}

function linearTicks(lo, hi, count) {
  const step = niceStep(hi - lo, count);
  const ticks = [];
  for (let t = Math.ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return ticks;
}

function logTicks(lo, hi) {
  const ticks = [];
  const decades = Math.log10(hi / lo);
  const mantissas = decades < 1.5 ? [1, 2, 5] : [1];
  for (let k = Math.floor(Math.log10(lo)); k <= Math.ceil(Math.log10(hi)); ++k)
    for (const m of mantissas) {
      const t = m * 10 ** k;
      if (t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9)) ticks.push(t);
    }
  return ticks;
}

function tickLabel(t, log) {
  if (t === 0) return '0';
  const a = Math.abs(t);
  if (log && (a >= 1e4 || a < 1e-3)) {
    const k = Math.round(Math.log10(a));
    if (Math.abs(a - 10 ** k) < 1e-9 * a) return `1e${k}`;
  }
  if (a >= 1e5 || a < 1e-3) return t.toExponential(1).replace('e+', 'e');
  return Number(t.toPrecision(4)).toString();
}

/// The data range of one axis, padded; log axes keep only positive values.
function domain(values, axis) {
  let v = values.filter((x) => Number.isFinite(x) && (!axis.log || x > 0));
  if (axis.min !== undefined) v.push(axis.min);
  if (axis.max !== undefined) v.push(axis.max);
  if (!v.length) v = axis.log ? [1, 10] : [0, 1];
  let lo = Math.min(...v), hi = Math.max(...v);
  if (axis.log) {
    if (hi / lo < 10) {
      const mid = Math.sqrt(hi * lo);
      lo = Math.min(lo, mid / Math.sqrt(10));
      hi = Math.max(hi, mid * Math.sqrt(10));
    }
    return [axis.min ?? lo / 1.25, axis.max ?? hi * 1.25];
  }
  if (hi === lo) {
    lo -= Math.abs(lo) * 0.1 || 1;
    hi += Math.abs(hi) * 0.1 || 1;
  }
  const pad = (hi - lo) * (axis.pad ?? 0.05);
  return [axis.min ?? lo - pad, axis.max ?? hi + pad];
}

function scale(axis, [lo, hi], [a, b]) {
  if (axis.log) {
    const l0 = Math.log10(lo), l1 = Math.log10(hi);
    return (v) => a + ((Math.log10(v) - l0) / (l1 - l0)) * (b - a);
  }
  return (v) => a + ((v - lo) / (hi - lo)) * (b - a);
}

/// A marker centred on (x, y): the paper's shapes (square, triangle, diamond) and a few more.
export function marker(shape, x, y, r, attrs = {}, parent = null) {
  const p = (pts) => svg('polygon', {points: pts.map(([u, v]) => `${(x + u).toFixed(2)},${(y + v).toFixed(2)}`).join(' '), ...attrs}, parent);
  switch (shape) {
    case 'square': return svg('rect', {x: x - r, y: y - r, width: 2 * r, height: 2 * r, ...attrs}, parent);
    case 'triangle': return p([[0, -1.15 * r], [1.1 * r, 0.85 * r], [-1.1 * r, 0.85 * r]]);
    case 'diamond': return p([[0, -1.3 * r], [1.1 * r, 0], [0, 1.3 * r], [-1.1 * r, 0]]);
    case 'cross': {
      const g = svg('g', attrs, parent);
      svg('path', {d: `M${x - r},${y - r}L${x + r},${y + r}M${x - r},${y + r}L${x + r},${y - r}`, stroke: attrs.stroke ?? '#000', 'stroke-width': 2, fill: 'none'}, g);
      svg('rect', {x: x - r, y: y - r, width: 2 * r, height: 2 * r, fill: 'transparent', stroke: 'none'}, g);
      return g;
    }
    default: return svg('circle', {cx: x, cy: y, r, ...attrs}, parent);
  }
}

/// plot({title, x: {label, log}, y: {label, log}, series: [{name, points: [[x, y]...], mode:
/// 'line' | 'step' | 'markers', shape, colour, dash}]}) -> an <svg> element.
export function plot(spec) {
  const width = spec.width ?? 560, height = spec.height ?? 340;
  const outside = spec.legend === 'outside';  // a column right of the axes, clear of the data
  const m = {left: 64, right: outside ? 132 : 16, top: spec.title ? 30 : 12, bottom: 46};
  // role img hides the children from assistive technology: a plot with focusable parts is a group
  const root = svg('svg', {xmlns: NS, viewBox: `0 0 ${width} ${height}`, width, height, role: spec.role ?? 'img', 'aria-label': spec.title,
    'font-family': 'DejaVu Sans, Arial, sans-serif', 'font-size': 12, class: 'plot'});
  svg('title', {}, root).textContent = spec.title ?? '';
  svg('rect', {x: 0, y: 0, width, height, fill: '#fff'}, root);
  const all = spec.series.flatMap((s) => s.points);
  const xd = domain(all.map((p) => p[0]), spec.x), yd = domain(all.map((p) => p[1]), spec.y);
  const X = scale(spec.x, xd, [m.left, width - m.right]), Y = scale(spec.y, yd, [height - m.bottom, m.top]);
  axes(root, spec, {X, Y, xd, yd, m, width, height});
  const clip = `clip${Math.random().toString(36).slice(2, 8)}`;
  svg('rect', {x: m.left, y: m.top, width: width - m.left - m.right, height: height - m.top - m.bottom}, svg('clipPath', {id: clip}, root));
  const area = svg('g', {'clip-path': `url(#${clip})`}, root);
  spec.series.forEach((s, k) => drawSeries(svg('g', {'data-series': s.name ?? k}, area), s, s.colour ?? colours[k % colours.length], X, Y, spec));
  if (spec.series.some((s) => s.name)) legend(root, spec.series, outside ? width - 4 : width - m.right, m.top);
  root.scales = {X, Y};
  return root;
}

function axes(root, spec, {X, Y, xd, yd, m, width, height}) {
  const g = svg('g', {fill: '#222'}, root);
  const bottom = height - m.bottom;
  svg('rect', {x: m.left, y: m.top, width: width - m.left - m.right, height: bottom - m.top, fill: 'none', stroke: '#444'}, g);
  const xt = spec.x.ticks ?? (spec.x.log ? logTicks(...xd) : linearTicks(...xd, 6));
  for (const t of xt) {
    const x = X(t);
    svg('line', {x1: x, x2: x, y1: m.top, y2: bottom, stroke: '#e4e4e4'}, g);
    svg('line', {x1: x, x2: x, y1: bottom, y2: bottom + 5, stroke: '#444'}, g);
    svg('text', {x, y: bottom + 18, 'text-anchor': 'middle'}, g).textContent = tickLabel(t, spec.x.log);
  }
  const yt = spec.y.ticks ?? (spec.y.log ? logTicks(...yd) : linearTicks(...yd, 5));
  for (const t of yt) {
    const y = Y(t);
    svg('line', {x1: m.left, x2: width - m.right, y1: y, y2: y, stroke: '#e4e4e4'}, g);
    svg('line', {x1: m.left - 5, x2: m.left, y1: y, y2: y, stroke: '#444'}, g);
    svg('text', {x: m.left - 8, y: y + 4, 'text-anchor': 'end'}, g).textContent = tickLabel(t, spec.y.log);
  }
  svg('text', {x: (m.left + width - m.right) / 2, y: height - 8, 'text-anchor': 'middle'}, g).textContent = spec.x.label;
  svg('text', {x: 14, y: (m.top + bottom) / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${(m.top + bottom) / 2})`}, g).textContent = spec.y.label;
  if (spec.title) svg('text', {x: m.left, y: 18, 'font-weight': 'bold'}, g).textContent = spec.title;
}

function drawSeries(area, s, colour, X, Y, spec) {
  const ok = (p) => Number.isFinite(p[0]) && Number.isFinite(p[1]) && (!spec.x.log || p[0] > 0) && (!spec.y.log || p[1] > 0);
  const pts = s.points.filter(ok);
  if (s.mode === 'none') return;  // sets the axes' ranges only
  if (s.mode === 'markers') {
    for (const p of pts) marker(s.shape ?? 'circle', X(p[0]), Y(p[1]), s.size ?? 3.5, {fill: s.fill ?? colour, stroke: s.stroke ?? colour}, area);
    return;
  }
  if (pts.length < 2 && s.mode !== 'step') return;
  let d = '';
  pts.forEach((p, k) => {
    const x = X(p[0]).toFixed(2), y = Y(p[1]).toFixed(2);
    if (k === 0) d += `M${x},${y}`;
    else if (s.mode === 'step') d += `H${x}V${y}`;
    else d += `L${x},${y}`;
  });
  svg('path', {d, fill: 'none', stroke: colour, 'stroke-width': s.width ?? 1.6, 'stroke-dasharray': s.dash}, area);
}

function legend(root, series, right, top) {
  const named = series.map((s, k) => ({...s, colour: s.colour ?? colours[k % colours.length]})).filter((s) => s.name);
  const g = svg('g', {}, root);
  const w = 12 + 7 * Math.max(...named.map((s) => s.name.length)) + 28;
  svg('rect', {x: right - w - 6, y: top + 6, width: w, height: 18 * named.length + 8, fill: '#fff', 'fill-opacity': 0.85, stroke: '#bbb'}, g);
  named.forEach((s, k) => {
    const y = top + 20 + 18 * k, x = right - w + 4;
    if (s.mode === 'markers') marker(s.shape ?? 'circle', x + 8, y - 4, 4, {fill: s.fill ?? s.colour, stroke: s.stroke ?? s.colour}, g);
    else svg('line', {x1: x, x2: x + 18, y1: y - 4, y2: y - 4, stroke: s.colour, 'stroke-width': 2, 'stroke-dasharray': s.dash}, g);
    svg('text', {x: x + 24, y}, g).textContent = s.name;
  });
}
