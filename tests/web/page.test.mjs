// poreflowd's page in headless Chromium (Debian's, driven by playwright-core) against a real
// daemon on loopback with a real SQLite file: a sweep submitted through the form runs to its
// results while the page follows it; a job's plots; the phase diagram checked marker by marker
// against the API; validation errors next to their fields; the token's 401 path. Screenshots of
// every view go to $ARTIFACTS (default ./web-artifacts) for a person to look at.
import assert from 'node:assert/strict';
import {mkdirSync, readFileSync} from 'node:fs';
import {join} from 'node:path';
import {after, before, test} from 'node:test';
import {chromium} from 'playwright-core';
import {startDaemon} from './daemon.mjs';

const artifacts = process.env.ARTIFACTS || 'web-artifacts';
mkdirSync(artifacts, {recursive: true});
// The smallest frame the job schema allows (3 cells across), so each job runs in seconds.
const small = {Lx: '3', Ly_mm: '3', Lz_mm: '3', bed_height_mm: '2', t_max_s: '0.1', arrest_s: '0.02'};

let browser, daemon, sweepId;
const pageErrors = [];

async function newPage(width = 1280, height = 800) {
  const page = await browser.newPage({viewport: {width, height}, acceptDownloads: true});
  page.on('pageerror', (e) => pageErrors.push(e.message));
  // Chromium logs every 4xx answer as a console error; the tests check those answers themselves.
  page.on('console', (m) => { if (m.type() === 'error' && !/^Failed to load resource/.test(m.text())) pageErrors.push(m.text()); });
  return page;
}
const shot = (page, name) => page.screenshot({path: join(artifacts, `${name}.png`), fullPage: true});

async function fillSmallSweep(page, name, dOverDp) {
  await page.getByLabel('Name').fill(name);
  await page.getByLabel('D/dp', {exact: true}).fill(dOverDp);
  await page.locator('[data-field="Lx_mm"]').fill(small.Lx);
  await page.locator('[data-field="window.t_max_s"]').fill(small.t_max_s);
  await page.getByText('Advanced parameters').click();
  for (const f of ['Ly_mm', 'Lz_mm', 'bed_height_mm']) await page.locator(`[data-field="${f}"]`).fill(small[f]);
  await page.locator('[data-field="window.arrest_s"]').fill(small.arrest_s);
}

before(async () => {
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-dev-shm-usage'],
  });
  daemon = await startDaemon();
});

after(async () => {
  await browser?.close();
  const status = await daemon?.stop();
  assert.equal(status?.code, 0, 'poreflowd exits 0 on SIGTERM');
});

test('a sweep submitted through the form runs to its results while the page follows it', async () => {
  const page = await newPage();
  await page.goto(`${daemon.url}/#/submit`);
  await fillSmallSweep(page, 'web test', '2:3:1');
  await page.getByLabel('μs').fill('0.2, 0.5');
  // the daemon's dry run: 2 x 2 points, planned before anything is stored
  await page.waitForFunction(() => document.querySelector('.plan').dataset.jobs === '4');
  assert.match(await page.textContent('.plan'), /4 jobs, [\d.e]+ particle-steps, about .+ on 1 worker, timed by a calibration of the engine/);
  assert.equal((await daemon.api('/sweeps')).sweeps.length, 0, 'a dry run stores nothing');
  await shot(page, 'submit');
  await page.getByRole('button', {name: 'Submit sweep'}).click();
  await page.waitForURL(/#\/sweeps\/\d+$/);
  sweepId = Number(page.url().match(/sweeps\/(\d+)$/)[1]);
  assert.equal((await daemon.api(`/sweeps/${sweepId}`)).jobs, 4);

  // The phase diagram in a second page, open while the jobs run: it starts pending and fills in.
  const diagram = await newPage();
  await diagram.goto(`${daemon.url}/#/diagram?sweep=${sweepId}`);
  await diagram.waitForSelector('g.cell');
  assert.ok(await diagram.locator('g.cell[data-state="pending"]').count() > 0, 'cells are pending at first');

  const seenProgress = new Set(), seenFinished = new Set();
  let sawRunningShot = false;
  for (let k = 0; k < 1200; ++k) {
    const state = await page.evaluate(() => ({
      finished: Number(document.querySelector('[role="progressbar"]')?.getAttribute('aria-valuenow') ?? -1),
      running: [...document.querySelectorAll('tr[data-state="running"] .job-progress')].map((e) => e.textContent),
      done: document.querySelectorAll('tr[data-state="done"]').length,
    }));
    state.running.forEach((t) => seenProgress.add(t));
    seenFinished.add(state.finished);
    if (state.running.length && !sawRunningShot) {
      await shot(page, 'sweep-running');
      sawRunningShot = true;
    }
    if (state.done === 4 && state.finished === 4) break;
    await page.waitForTimeout(250);
  }
  assert.ok([...seenProgress].some((t) => /exits/.test(t)), `a running job's exits were shown (${[...seenProgress].join(' | ')})`);
  assert.ok(seenProgress.size >= 2, `progress advanced in place (${seenProgress.size} distinct texts)`);
  assert.ok([...seenFinished].some((n) => n > 0 && n < 4), `the bar moved through the sweep (${[...seenFinished]})`);
  assert.equal(await page.locator('tr[data-state="done"]').count(), 4, 'every job ended done');
  await shot(page, 'sweep-done');

  await diagram.waitForFunction(() => document.querySelectorAll('g.cell').length === 4 &&
    !document.querySelector('g.cell[data-state="pending"]'), null, {timeout: 15000});
  await shot(diagram, 'diagram-filled-live');
  await diagram.close();

  await page.goto(`${daemon.url}/#/sweeps`);
  await page.waitForSelector(`tr[data-sweep="${sweepId}"]`);
  assert.match(await page.textContent(`tr[data-sweep="${sweepId}"]`), /4\/4 · 4 done/);
  assert.match(await page.textContent(`tr[data-sweep="${sweepId}"] .eta`), /finished/);
  await shot(page, 'sweeps');
  await page.close();
});

test("a job's page shows its parameters, provenance and the paper's plots, each exportable", async () => {
  assert.ok(sweepId, 'the sweep test ran');
  const {jobs} = await daemon.api(`/jobs?sweep=${sweepId}`);
  // the job with the most clogs: its CCDF and avalanche plots have points
  const job = jobs.reduce((a, b) => ((b.result?.n_clogs ?? -1) > (a.result?.n_clogs ?? -1) ? b : a));
  const result = await daemon.api(`/jobs/${job.id}/result`);
  const series = await daemon.api(`/jobs/${job.id}/series`);
  const page = await newPage();
  await page.goto(`${daemon.url}/#/sweeps/${sweepId}`);
  await page.getByRole('link', {name: `#${job.id}`, exact: true}).click();
  await page.waitForSelector('figure[data-figure]');
  await shot(page, 'job');
  const names = await page.$$eval('figure[data-figure]', (fs) => fs.map((f) => f.dataset.figure.replace(/^job-\d+-/, '')));
  assert.deepEqual(names, ['flow-rate', 'clog-ccdf', 'avalanches', 'ke-after-clog', 'exits']);
  assert.equal(await page.locator('[data-role="provenance"]').getByText(result.spec_hash).count(), 1, 'the spec hash is shown');
  assert.equal(await page.locator('[data-role="provenance"]').getByText(`${result.fill.fill_steps} steps, then ${result.fill.settle_steps} of settling`).count(), 1,
    "the fill's steps are shown");
  const fig = (n) => page.locator(`figure[data-figure="job-${job.id}-${n}"]`);
  assert.equal(await fig('clog-ccdf').locator('g[data-series="measured"] circle').count(), result.clogs.clog_durations_s.length,
    'one CCDF marker per clog lifetime');
  assert.equal(await fig('flow-rate').locator('path').count() >= 1, true);
  if (result.clogs.alpha !== null)
    assert.match(await fig('clog-ccdf').textContent(), /α = /, 'the fitted tail and alpha are drawn');

  // exports: the drawing as SVG and PNG, its data as CSV and JSON
  const download = async (figure, button) => {
    const [d] = await Promise.all([page.waitForEvent('download'), fig(figure).getByRole('button', {name: button, exact: true}).click()]);
    return readFileSync(await d.path());
  };
  const svg = (await download('exits', 'SVG')).toString();
  assert.match(svg, /^<\?xml[^>]*>\n<svg[^>]*xmlns="http:\/\/www.w3.org\/2000\/svg"/);
  const png = await download('exits', 'PNG');
  assert.deepEqual([...png.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'a PNG file');
  const csv = (await download('exits', 'CSV')).toString().trim().split('\n');
  assert.equal(csv[0], 't_s,exits');
  assert.equal(csv.length - 1, series.exit_times_s.length, 'one CSV row per exit');
  assert.equal(Number(csv[1].split(',')[0]), series.exit_times_s[0]);
  const json = JSON.parse((await download('clog-ccdf', 'JSON')).toString());
  assert.equal(json.alpha, result.clogs.alpha);
  await page.close();
});

test('the phase diagram draws each cell as the API answers it', async () => {
  const page = await newPage();
  await page.goto(`${daemon.url}/#/diagram?sweep=${sweepId}`);
  await page.waitForSelector('g.cell');
  // the sweep ran at Lx 3: the page took the fixed value from the sweep's request
  assert.equal(await page.inputValue('input[name="Lx_mm"]'), '3');
  const api = await daemon.api(`/phase-diagram?x=D_over_dp&y=mu_s&Lx_mm=3&sweep=${sweepId}`);
  const shapes = {clogged: 'square', intermittent: 'triangle', continuous: 'diamond', undecided: 'circle', pending: 'circle', failed: 'cross'};
  assert.equal(await page.locator('g.cell').count(), api.cells.length);
  const centres = [];
  for (const c of api.cells) {
    const cell = page.locator(`g.cell[data-x="${c.D_over_dp}"][data-y="${c.mu_s}"]`);
    assert.equal(await cell.count(), 1, `a marker at D/dp ${c.D_over_dp}, mu_s ${c.mu_s}`);
    assert.equal(await cell.getAttribute('data-state'), c.state);
    assert.equal(await cell.getAttribute('data-shape'), shapes[c.state]);
    const box = await cell.boundingBox();
    centres.push({c, x: box.x + box.width / 2, y: box.y + box.height / 2});
  }
  for (const a of centres)
    for (const b of centres) {
      if (a.c.D_over_dp < b.c.D_over_dp) assert.ok(a.x < b.x, 'D/dp grows to the right');
      if (a.c.mu_s < b.c.mu_s) assert.ok(a.y > b.y, 'mu_s grows upwards');
    }
  // a cell's figures on click, and by keyboard
  // the keyboard reaches the cells: Tab from the last control lands on the first cell
  await page.focus('select[name="setup"]');
  await page.keyboard.press('Tab');
  const focused = await page.evaluate(() => ({x: document.activeElement.dataset.x, y: document.activeElement.dataset.y}));
  const c = api.cells.find((cell) => String(cell.D_over_dp) === focused.x && String(cell.mu_s) === focused.y);
  assert.ok(c, `Tab reached a cell (focused ${JSON.stringify(focused)})`);
  await page.keyboard.press('Enter');
  await page.waitForSelector('.cell-details');
  assert.equal(await page.getByRole('button', {name: new RegExp(`^D/dp ${c.D_over_dp}, μs ${c.mu_s}: ${c.state}`)}).count(), 1,
    'each cell is a labelled button');
  const details = await page.textContent('.cell-details');
  assert.match(details, new RegExp(`Clogs${c.n_clogs}`));
  assert.match(details, new RegExp(`Replicas done${c.replicas} of ${c.jobs}`));
  assert.equal(await page.locator('.cell-details a[href^="#/jobs/"]').count(), c.job_ids.length);
  await shot(page, 'diagram');

  // other axes: a fixed axis without a default is named next to its field
  await page.selectOption('select[name="x"]', 'mu_s');
  await page.selectOption('select[name="y"]', 'e');
  await page.waitForFunction(() => document.querySelector('[data-error-for="D_over_dp"]')?.textContent.includes('required'));
  assert.equal(await page.locator('.cell-details').count(), 0, 'the cell shown before belonged to the old axes');
  await page.fill('input[name="D_over_dp"]', '3');
  await page.locator('input[name="D_over_dp"]').press('Enter');
  await page.waitForFunction(() => document.querySelectorAll('g.cell').length === 2);
  await shot(page, 'diagram-mu-e');

  // Another setup at the same points (a taller frame) is listed, not pooled: the page says which
  // setup it draws and draws another one when it is chosen.
  const other = await daemon.post('/sweeps', {name: 'taller frame', priority: -1000, grid: {D_over_dp: [2, 3], mu_s: [0.2]},
    base: {Lx_mm: 3, Ly_mm: 3, Lz_mm: 4, bed_height_mm: 2, window: {t_max_s: 0.1, arrest_s: 0.02}}});
  await daemon.post(`/sweeps/${other.sweep_id}/cancel`, {});
  await page.goto(`${daemon.url}/#/diagram?Lx_mm=3`);
  await page.waitForSelector('g.cell');
  const study = await daemon.api('/phase-diagram?Lx_mm=3');
  const taller = study.setups.find((s) => s.differences.some((d) => d.field === 'Lz_mm' && d.value === 4));
  assert.ok(taller && taller.hash !== study.setup.hash, 'the taller frame is a setup of its own');
  assert.equal(await page.locator('select[name="setup"] option').count(), study.setups.length + 1);
  assert.match(await page.textContent('p.setup'), new RegExp(`^Setup ${study.setup.hash}: `));
  assert.equal(await page.locator('g.cell').count(), study.cells.length);
  await page.selectOption('select[name="setup"]', taller.hash);
  await page.waitForFunction((h) => document.querySelector('p.setup')?.textContent.startsWith(`Setup ${h}: `) && document.querySelector('p.setup').textContent.includes('Lz_mm 4 (paper 20)'), taller.hash);
  await page.waitForFunction(() => document.querySelectorAll('g.cell').length === 2);
  await page.waitForFunction(() => document.querySelectorAll('g.cell[data-state="failed"]').length === 2);  // its cancelled jobs
  await shot(page, 'diagram-setup');

  await page.goto(`${daemon.url}/#/froude?sweep=${sweepId}`);
  await page.waitForSelector('figure[data-figure="froude"]');
  const froude = await daemon.api(`/froude?sweep=${sweepId}`);
  assert.match(await page.textContent('table.fit'), new RegExp(String(froude.paper.Theta)));
  assert.match(await page.textContent('main [role="status"]'), new RegExp(`^${froude.points.length} continuous-flow results`));
  await shot(page, 'froude');
  await page.close();
});

test("a sweep of more jobs than a page holds is paged, and cancelled from the job's page", async () => {
  const grid = {D_over_dp: Array.from({length: 11}, (_, k) => 2 + k / 100), mu_s: Array.from({length: 20}, (_, k) => k / 100)};
  const base = {Lx_mm: 3, Ly_mm: 3, Lz_mm: 3, bed_height_mm: 2, window: {t_max_s: 0.1}};
  const {sweep_id: id, job_ids: ids} = await daemon.post('/sweeps', {name: 'paged', base, grid, priority: -1000});
  assert.equal(ids.length, 220);
  const page = await newPage();
  await page.goto(`${daemon.url}/#/jobs/${ids[219]}`);
  await page.getByRole('button', {name: 'Cancel', exact: true}).click();
  await page.waitForFunction(() => document.querySelector('[data-role="state"]')?.textContent === 'cancelled');
  await daemon.post(`/sweeps/${id}/cancel`, {});
  await page.goto(`${daemon.url}/#/sweeps/${id}`);
  await page.waitForFunction(() => /Jobs 1–200 of 220/.test(document.querySelector('.pager').textContent));
  assert.equal(await page.locator('tr[data-job]').count(), 200);
  await page.getByRole('button', {name: 'Next'}).click();
  await page.waitForFunction(() => /Jobs 201–220 of 220/.test(document.querySelector('.pager').textContent));
  assert.equal(await page.locator('tr[data-job]').count(), 20);
  assert.equal(await page.locator(`tr[data-job="${ids[219]}"][data-state="cancelled"]`).count(), 1);
  await shot(page, 'sweep-paged');
  await page.close();
});

test('a bad field gets its error next to it, from the page and from the daemon', async () => {
  const stored = (await daemon.api('/sweeps')).total;
  const page = await newPage();
  await page.goto(`${daemon.url}/#/submit`);
  await fillSmallSweep(page, 'bad', '2, 0.5');
  const dError = page.locator('[data-error-for="D_over_dp"]');
  await page.waitForFunction(() => document.querySelector('[data-error-for="D_over_dp"]').textContent !== '');
  assert.equal(await dError.textContent(), '0.5: must be >= 1.5');
  assert.ok(await page.getByRole('button', {name: 'Submit sweep'}).isDisabled());
  await page.getByLabel('D/dp', {exact: true}).fill('2:x');
  assert.match(await dError.textContent(), /start:stop:step/);
  // The daemon's own check: replica seeds past the schema's range are known only to it.
  await page.getByLabel('D/dp', {exact: true}).fill('2');
  await page.locator('[data-field="replicas"]').fill('2');
  await page.locator('[data-field="seeds.packing"]').fill('4294967295');
  const seedError = page.locator('[data-error-for="seeds.packing"]');
  await page.waitForFunction(() => document.querySelector('[data-error-for="seeds.packing"]').textContent !== '');
  assert.match(await seedError.textContent(), /seeds\.packing/);
  assert.equal(await dError.textContent(), '');
  await shot(page, 'submit-errors');
  assert.equal((await daemon.api('/sweeps')).total, stored, 'nothing new was stored');
  await page.close();
});

test("the model switches are choices in the form, and the daemon's dry run takes them", async () => {
  const page = await newPage();
  await page.goto(`${daemon.url}/#/submit`);
  await fillSmallSweep(page, 'switched', '2');
  const dry = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/v1/sweeps') && r.postDataJSON()?.dry_run &&
    r.postDataJSON().base?.model?.coulomb_cap === 'spring');
  await page.selectOption('[data-field="model.rolling_guard"]', 'false');
  await page.selectOption('[data-field="model.coulomb_cap"]', 'spring');
  const body = (await dry).postDataJSON();
  assert.deepEqual(body.base.model, {rolling_guard: false, coulomb_cap: 'spring'});
  await page.waitForFunction(() => !document.querySelector('button[type="submit"]').disabled);
  assert.equal(await page.locator('[data-error-for="model.coulomb_cap"]').textContent(), '');
  await page.close();
});

test('with a token set, a POST without it is refused (401) until the token is entered; cancel and retry', async () => {
  const guarded = await startDaemon({token: 'sesame'});
  try {
    const page = await newPage();
    await page.goto(`${guarded.url}/#/submit`);
    await fillSmallSweep(page, 'token test', '2');
    await page.waitForFunction(() => /Authorization/.test(document.querySelector('.plan').textContent));
    assert.match(await page.textContent('.plan'), /enter the API token/);
    await shot(page, 'token-401');
    await page.fill('#token', 'sesame');
    await page.press('#token', 'Enter');
    await page.waitForFunction(() => document.querySelector('.plan').dataset.jobs === '1');
    await page.getByRole('button', {name: 'Submit sweep'}).click();
    await page.waitForURL(/#\/sweeps\/\d+$/);
    const id = Number(page.url().match(/sweeps\/(\d+)$/)[1]);
    await page.goto(`${guarded.url}/#/sweeps`);
    await page.getByRole('button', {name: `Cancel sweep ${id}`}).click();
    await page.waitForFunction(() => /cancelled/.test(document.querySelector('main [role="status"]').textContent));
    await page.waitForFunction((id) => /cancelled/.test(document.querySelector(`tr[data-sweep="${id}"] .counts`).textContent), id);
    await page.getByRole('button', {name: `Retry sweep ${id}`}).click();
    await page.waitForFunction(() => /queued again/.test(document.querySelector('main [role="status"]').textContent));
    const after = await guarded.api(`/sweeps/${id}`);
    assert.equal(after.counts.cancelled, 0, 'the retried job left the cancelled state');
    await shot(page, 'token-sweeps');
    // a wrong token is refused too
    await page.fill('#token', 'wrong');
    await page.press('#token', 'Enter');
    await page.goto(`${guarded.url}/#/submit`);
    await fillSmallSweep(page, 'wrong token', '2');
    await page.waitForFunction(() => /Authorization/.test(document.querySelector('.plan').textContent));
    assert.equal((await guarded.api('/sweeps')).sweeps.length, 1, 'nothing was stored without the right token');
    await page.close();
  } finally {
    await guarded.stop();
  }
});

test('the page raised no script error', () => {
  assert.deepEqual(pageErrors, []);
});
