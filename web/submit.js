// The sweep form: lists or ranges for the four axes, replicas, run length and the job schema's
// other fields folded away. Each keystroke is checked here against the job schema's bounds and
// then, after a pause, by the daemon's own dry run, whose error lands next to the field it
// names and whose plan (jobs, particle-steps, wall time) shows before anything is submitted.
import {ApiError, get, post, token} from './api.js';
import {axes, clearFieldErrors, duration, errorBox, h, num} from './format.js';

const axisNames = () => Object.keys(axes);
const runFields = ['window.t_max_s', 'window.target_clogs'];
const sweepFields = ['replicas', 'priority'];  // the sweep's own fields; the others are the job's

/// "2, 3, 4" or "2:5:0.5" (start:stop:step, both ends in) or a mix -> numbers; throws with why.
export function parseValues(text) {
  const out = [];
  for (const part of text.split(/[,\s]+/).filter(Boolean)) {
    const bits = part.split(':');
    if (bits.length === 1) {
      const v = Number(part);
      if (!Number.isFinite(v)) throw new Error(`"${part}" is not a number`);
      out.push(v);
      continue;
    }
    if (bits.length !== 3) throw new Error(`"${part}": a range is start:stop:step`);
    const [a, b, step] = bits.map(Number);
    if (![a, b, step].every(Number.isFinite) || step <= 0 || b < a) throw new Error(`"${part}": a range needs start <= stop and a step > 0`);
    const n = Math.floor((b - a) / step + 1e-9);
    if (n >= 1000) throw new Error(`"${part}" has more than 1000 values`);
    for (let k = 0; k <= n; ++k) out.push(Number((a + k * step).toPrecision(12)));
  }
  if (out.length > 1000) throw new Error('more than 1000 values');
  return out;
}

/// The schema's bounds on one number, as the daemon words them.
function checkBounds(v, s) {
  if (s.minimum !== undefined && v < s.minimum) return `must be >= ${s.minimum}`;
  if (s.maximum !== undefined && v > s.maximum) return `must be <= ${s.maximum}`;
  if (s.exclusiveMinimum !== undefined && v <= s.exclusiveMinimum) return `must be > ${s.exclusiveMinimum}`;
  if (s.exclusiveMaximum !== undefined && v >= s.exclusiveMaximum) return `must be < ${s.exclusiveMaximum}`;
  if (s.type === 'integer' && !Number.isInteger(v)) return 'must be an integer';
  return null;
}

/// A text of one field -> its JSON value under its schema s (numbers, a choice, or a oneOf's constant).
function fieldValue(text, s) {
  if (s.enum) return text;
  if (s.type === 'boolean') return text === 'true';
  const consts = (s.oneOf ?? []).filter((o) => o.const !== undefined).map((o) => o.const);
  if (consts.includes(text)) return text;
  const v = Number(text);
  if (!Number.isFinite(v)) throw new Error(consts.length ? `must be a number or "${consts.join('", "')}"` : 'must be a number');
  const numeric = s.oneOf ? s.oneOf.find((o) => o.type) : s;
  const why = checkBounds(v, numeric);
  if (why) throw new Error(why);
  return v;
}

function schemaAt(schema, path) {
  return path.split('.').reduce((s, k) => s.properties[k], schema);
}

function fieldBox(field, label, s, {required = false, list = false} = {}) {
  const id = `f-${field.replace(/\W/g, '-')}`;
  const hint = [s.description ?? '', s.default !== undefined ? `default ${JSON.stringify(s.default)}` : ''].filter(Boolean).join('; ');
  const choices = s.enum ?? (s.type === 'boolean' ? ['true', 'false'] : null);
  const control = choices
    ? h('select', {id, 'data-field': field, 'aria-describedby': `${id}-hint ${id}-error`}, h('option', {value: ''}, `default (${s.default})`), ...choices.map((v) => h('option', {value: v}, v)))
    : h('input', {id, 'data-field': field, type: 'text', inputmode: list ? 'text' : 'decimal', autocomplete: 'off', required,
        placeholder: list ? 'e.g. 2, 3, 4 or 2:5:0.5' : s.default !== undefined ? String(s.default) : '', 'aria-describedby': `${id}-hint ${id}-error`});
  return h('div', {class: 'field'},
    h('label', {for: id}, label),
    control,
    h('small', {id: `${id}-hint`, class: 'hint'}, hint),
    errorBox(field, {id: `${id}-error`}));
}

/// The job schema's fields the form does not show above ("window.arrest_s" for an object's), folded under Advanced.
function advancedFields(schema) {
  return Object.entries(schema.properties).flatMap(([k, s]) =>
    axisNames().includes(k) ? [] : s.type === 'object' ? Object.keys(s.properties).map((sub) => `${k}.${sub}`) : [k])
    .filter((f) => !runFields.includes(f));
}

/// The form's fields: the name, the grid of the four axes, replicas and run length, the advanced ones.
function formFields(schema, fieldSchema) {
  return [
    h('div', {class: 'field'}, h('label', {for: 'f-name'}, 'Name'),
      h('input', {id: 'f-name', 'data-field': 'name', type: 'text', required: true, maxlength: 200, 'aria-describedby': 'f-name-error'}),
      errorBox('name', {id: 'f-name-error'})),
    h('fieldset', {}, h('legend', {}, 'Grid: a list (2, 3, 4) or a range (start:stop:step) per axis; empty keeps the default'),
      ...axisNames().map((a) => fieldBox(a, axes[a], schema.properties[a], {required: schema.required.includes(a), list: true}))),
    h('fieldset', {}, h('legend', {}, 'Replicas and run length'),
      fieldBox('replicas', 'Replicas (packing seeds per point)', fieldSchema('replicas')),
      fieldBox('priority', 'Priority', fieldSchema('priority')),
      fieldBox(runFields[0], 'Run length t_max_s [s]', schemaAt(schema, runFields[0])),
      fieldBox(runFields[1], 'Stop after clogs (target_clogs)', schemaAt(schema, runFields[1]))),
    h('details', {}, h('summary', {}, 'Advanced parameters (the job schema)'),
      h('div', {class: 'advanced'}, ...advancedFields(schema).map((f) => fieldBox(f, f, schemaAt(schema, f)))))];
}

/// One axis's text -> its values, each within the schema's bounds; null when it is empty and optional.
function axisValues(field, text, schema) {
  if (!text) {
    if (schema.required.includes(field)) throw new Error('give at least one value');
    return null;
  }
  const values = parseValues(text);
  for (const v of values) {
    const why = checkBounds(v, schema.properties[field]);
    if (why) throw new Error(`${v}: ${why}`);
  }
  return values;
}

/// Puts one field's value in the sweep: its own fields at the top, the job's under base.
function setField(body, field, v) {
  if (sweepFields.includes(field)) body[field] = v;
  else {
    const [k, sub] = field.split('.');
    if (sub) (body.base[k] ??= {})[sub] = v;
    else body.base[k] = v;
  }
}

/// The form -> the sweep's body and the fields' errors, [field, message] each.
function readForm(form, schema, fieldSchema) {
  const body = {name: form.querySelector('[data-field="name"]').value.trim(), base: {}, grid: {}};
  const errors = [];
  if (!body.name) errors.push(['name', 'give the sweep a name']);
  for (const input of form.querySelectorAll('[data-field]')) {
    const field = input.dataset.field, text = input.value.trim();
    if (field === 'name') continue;
    try {
      if (axisNames().includes(field)) {
        const values = axisValues(field, text, schema);
        if (values) body.grid[field] = values;
      } else if (text) setField(body, field, fieldValue(text, fieldSchema(field)));
    } catch (e) {
      errors.push([field, e.message]);
    }
  }
  return {body, errors};
}

/// The error box next to a field.
function errorFor(form, field) {
  return form.querySelector(`[data-error-for="${field}"]`);
}

/// The input an API field names: "grid.mu_s[2]", "base.D_over_dp" or "base.window.t_max_s".
function inputFor(form, field) {
  const f = field.replace(/\[\d+\]$/, '').replace(/^(grid|base)\./, '');
  return form.querySelector(`[data-field="${f}"]`) ?? form.querySelector(`[data-field="${f.split('.')[0]}"]`);
}

/// The dry run's plan: jobs, particle-steps and the wall time, with what timed it.
function showPlan(plan, r) {
  const by = {finished_jobs: 'timed by the jobs finished here', running_jobs: 'timed by the running jobs',
    calibration: 'timed by a calibration of the engine (no job has run yet)'}[r.speed_source];
  const time = r.estimated_wall_s === null
    ? 'the daemon cannot time it'
    : `about ${duration(r.estimated_wall_s)} on ${r.workers} worker${r.workers > 1 ? 's' : ''}, ${by}`;
  plan.replaceChildren(h('strong', {}, `${r.jobs} job${r.jobs > 1 ? 's' : ''}`), `, ${num(r.planned_particle_steps)} particle-steps, ${time}.`);
  plan.title = r.speed_basis ?? '';
  plan.dataset.jobs = r.jobs;
}

/// The daemon's refusal: next to the field it names (opening the advanced ones), else in the plan.
function showApiError({form, plan}, e) {
  const input = e instanceof ApiError && e.field ? inputFor(form, e.field) : null;
  const box = input ? errorFor(form, input.dataset.field) : null;
  if (box) box.textContent = e.message;
  plan.textContent = e.status === 401 ? `${e.message}: enter the API token at the top of the page.` : box ? 'The daemon refused a field (marked).' : e.message;
  if (input?.closest('details')) input.closest('details').open = true;
}

/// On each edit: the fields' own errors at once, then, after a pause, the daemon's dry run.
function checkForm(view, state) {
  const {form, plan, submit} = view;
  // A change event repeats the last input event (on blur, as the submit button takes the
  // click): only a different form, or token, is checked again.
  const {body, errors} = readForm(form, view.schema, view.fieldSchema);
  const key = JSON.stringify([body, errors, token()]);
  if (key === state.checked) return;
  state.checked = key;
  clearTimeout(state.timer);
  clearFieldErrors(form);
  submit.disabled = true;
  state.good = null;
  for (const [field, message] of errors) errorFor(form, field).textContent = message;
  if (errors.length) {
    plan.textContent = `${errors.length} field${errors.length > 1 ? 's' : ''} to correct`;
    return;
  }
  plan.textContent = 'Asking the daemon for the plan…';
  const mine = ++state.sequence;
  state.timer = setTimeout(async () => {
    try {
      const r = await post('/sweeps', {...body, dry_run: true});
      if (mine !== state.sequence) return;
      showPlan(plan, r);
      state.good = body;
      submit.disabled = false;
    } catch (e) {
      if (mine !== state.sequence) return;
      showApiError(view, e);
    }
  }, 350);
}

/// Submits the sweep the dry run priced and goes to its page.
async function submitSweep(view, state, ev) {
  const {submit, outcome} = view;
  ev.preventDefault();
  if (!state.good) return;
  submit.disabled = true;
  try {
    const r = await post('/sweeps', state.good);
    outcome.className = 'ok';
    outcome.textContent = `Sweep #${r.sweep_id}: ${r.job_ids.length} jobs (${r.created} new, ${r.attached} already queued, ${r.reused} already done).`;
    location.hash = `#/sweeps/${r.sweep_id}`;
  } catch (e) {
    outcome.className = 'error';
    outcome.textContent = e.message;
    showApiError(view, e);
    state.checked = '';  // the next edit asks the daemon again
    submit.disabled = false;
  }
}

export async function submitView(main) {
  // The form's bounds and defaults are the daemon's: the job schema, and the sweep's own fields.
  const [schema, sweepSchema] = await Promise.all([get('/schemas/job'), get('/schemas/sweep')]);
  const fieldSchema = (field) => (sweepFields.includes(field) ? sweepSchema.properties[field] : schemaAt(schema, field));
  const view = {
    schema, fieldSchema,
    form: h('form', {class: 'submit', novalidate: true, 'aria-label': 'Submit a sweep'}),
    plan: h('div', {class: 'plan', role: 'status', 'aria-live': 'polite'}, 'Fill in D/dp to see the plan.'),
    outcome: h('p', {role: 'status', 'aria-live': 'polite'}),
    submit: h('button', {type: 'submit', disabled: true}, 'Submit sweep'),
  };
  const {form} = view;
  form.append(...formFields(schema, fieldSchema), view.plan, view.submit, view.outcome);
  main.append(h('h1', {}, 'Submit a sweep'), form);

  // The dry run's state: its sequence number, its pending timer, the body it priced, the last form checked.
  const state = {sequence: 0, timer: null, good: null, checked: ''};
  const check = () => checkForm(view, state);
  form.addEventListener('input', check);
  form.addEventListener('change', check);
  document.getElementById('token').addEventListener('change', check);
  form.addEventListener('submit', (ev) => submitSweep(view, state, ev));
  return () => {
    clearTimeout(state.timer);
    document.getElementById('token').removeEventListener('change', check);
  };
}
