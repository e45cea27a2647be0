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

export const states = ['queued', 'running', 'done', 'failed', 'lost', 'cancelled'];

export const axes = {
  D_over_dp: 'D/dp',
  mu_s: 'μs',
  e: 'e',
  Lx_mm: 'Lx [mm]',
};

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
