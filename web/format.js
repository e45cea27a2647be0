// Numbers, durations and states as the page writes them.

export function num(v, digits = 3) {
  if (v === null || v === undefined || Number.isNaN(v)) return '–';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1).replace('e+', 'e');
  return Number(v.toPrecision(digits)).toString();
}

export function duration(s) {
  if (s === null || s === undefined || !Number.isFinite(s)) return '–';
  if (s < 60) return `${Math.round(s)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
  if (s < 86400) return `${Math.floor(s / 3600)} h ${Math.round((s % 3600) / 60)} min`;
  return `${(s / 86400).toFixed(1)} d`;
}

// The study's axes (name -> label), their defaults and the job states are the daemon's
// (GET /study), read once by loadStudy before any view; only the labels are the page's.
const symbols = {D_over_dp: 'D/dp', mu_s: 'μs', Lx_mm: 'Lx [mm]'};
export let states = [];
export let axes = {};
export let axisDefaults = {};

export function loadStudy(study) {
  states = study.job_states;
  axes = Object.fromEntries(study.axes.map((a) => [a.name, symbols[a.name] ?? a.name]));
  axisDefaults = Object.fromEntries(study.axes.filter((a) => a.default !== null).map((a) => [a.name, a.default]));
}

/// A study setup as the page names it: the paper's protocol, or how it differs from it.
export function setupText(s) {
  if (!s) return 'no setup';
  if (s.paper) return 'the paper’s protocol';
  if (!s.differences) return `setup ${s.hash}`;
  const value = (v) => (v !== null && typeof v === 'object' ? JSON.stringify(v) : typeof v === 'number' ? num(v) : String(v));
  return s.differences.map((d) => `${d.field} ${value(d.value)} (paper ${value(d.paper)})`).join(', ');
}

/// A DOM element: h('td', {class: 'x'}, 'text', child, ...).
export function h(name, attrs = {}, ...children) {
  const e = document.createElement(name);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) e.append(c instanceof Node ? c : String(c));
  return e;
}

/// The place next to a field where the API's error naming it is shown.
export const errorBox = (field, attrs = {}) => h('span', {class: 'field-error', role: 'alert', 'data-error-for': field, ...attrs});
export function clearFieldErrors(form) {
  form.querySelectorAll('.field-error').forEach((e) => { e.textContent = ''; });
}
/// Shows an ApiError next to the field it names; returns that box, or null.
export function showFieldError(form, error) {
  const box = error.field ? form.querySelector(`[data-error-for="${error.field}"]`) : null;
  if (box) box.textContent = error.message;
  return box;
}
