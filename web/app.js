// The page's router: #/sweeps, #/sweeps/ID, #/submit, #/jobs/ID, #/diagram?..., #/froude?...
// Each view renders into <main> and returns a function that unsubscribes it.
import {connectEvents, get, setToken, token} from './api.js';
import {diagramView} from './diagram.js';
import {h, loadStudy} from './format.js';
import {froudeView} from './froude.js';
import {jobView} from './job.js';
import {submitView} from './submit.js';
import {sweepView, sweepsView} from './sweeps.js';

const routes = [
  [/^#\/sweeps\/(\d+)$/, (main, m) => sweepView(main, Number(m[1]))],
  [/^#\/jobs\/(\d+)$/, (main, m) => jobView(main, Number(m[1]))],
  [/^#\/submit$/, (main) => submitView(main)],
  [/^#\/diagram$/, (main, m, query) => diagramView(main, query)],
  [/^#\/froude$/, (main, m, query) => froudeView(main, query)],
  [/^#\/sweeps$/, (main) => sweepsView(main)],
];

let leave = null;

async function route() {
  const main = document.getElementById('view');
  if (leave) leave();
  leave = null;
  const [path, search] = (location.hash || '#/sweeps').split('?');
  const query = new URLSearchParams(search ?? '');
  for (const a of document.querySelectorAll('nav a')) {
    const current = path.startsWith(a.getAttribute('href'));
    if (current) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
  const found = routes.find(([re]) => re.test(path));
  main.replaceChildren();
  if (!found) {
    main.append(h('p', {role: 'alert'}, `No view ${path}. `, h('a', {href: '#/sweeps'}, 'Sweeps')));
    return;
  }
  try {
    leave = (await found[1](main, path.match(found[0]), query)) ?? null;
  } catch (e) {
    main.append(h('p', {class: 'error', role: 'alert'}, e.message));
  }
}

const tokenInput = document.getElementById('token');
tokenInput.value = token();
tokenInput.addEventListener('change', () => setToken(tokenInput.value.trim()));
document.getElementById('token-form').addEventListener('submit', (ev) => {
  ev.preventDefault();
  setToken(tokenInput.value.trim());
  tokenInput.dispatchEvent(new Event('change'));
});
connectEvents(document.getElementById('live'));
window.addEventListener('hashchange', route);
try {
  loadStudy(await get('/study'));
  route();
} catch (e) {
  document.getElementById('view').append(h('p', {class: 'error', role: 'alert'}, `Cannot read the study's axes: ${e.message}`));
}
