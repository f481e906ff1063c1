// page.test.mjs — the web page against the real daemon: an example submitted and drawn,
// its tables equal to the API's result, the cache and recent jobs, and validation errors
// shown at their fields, each headline figure with its estimated error.

import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { ARTIFACTS, canvasInk, launchBrowser, newPage, startDaemon } from './harness.mjs';

let daemon;
let browser;
let exampleIndex = -1; // the quickest example with a net
let slowIndex = -1; // the longest one, to cancel
let solved = null; // { id, design, result } of the job solved in the first test
const FIXTURE = JSON.parse(fs.readFileSync(path.join(import.meta.dirname, 'fixtures/result.json'), 'utf8'));

/** The key paths of a JSON value's objects (arrays by their first element). */
function shape(v, at = '') {
  if (Array.isArray(v)) return v.length && typeof v[0] === 'object' && v[0] !== null ? shape(v[0], `${at}[]`) : [];
  if (v === null || typeof v !== 'object') return [];
  return Object.keys(v).sort().flatMap((k) => [`${at}/${k}`, ...shape(v[k], `${at}/${k}`)]);
}

before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
  const r = await fetch(`${daemon.base}/api/v1/examples`);
  assert.equal(r.status, 200, 'GET /api/v1/examples');
  const body = await r.json();
  const list = Array.isArray(body) ? body : body.examples;
  const withNet = list.map((x, i) => ({ i, d: x.design })).filter((x) => x.d && x.d.structure && x.d.structure.net)
    .sort((a, b) => a.d.simulation.duration_s - b.d.simulation.duration_s);
  assert.ok(withNet.length >= 2, 'at least two examples with a net');
  exampleIndex = withNet[0].i;
  slowIndex = withNet[withNet.length - 1].i;
});

after(async () => {
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

async function openWithExample(page, index = exampleIndex) {
  await page.goto(`${daemon.base}/`);
  await page.waitForSelector('body[data-ready]');
  await page.selectOption('#example', String(index));
  await page.click('#load-example');
}

test('an example is submitted, solved and drawn; the tables equal the API result', async () => {
  const page = await newPage(browser);
  await openWithExample(page);
  // The form drives the JSON: the draft preset keeps the solve short.
  await page.selectOption('#f-accuracy', 'draft');
  const design = JSON.parse(await page.inputValue('#json'));
  assert.equal(design.simulation.accuracy, 'draft');
  await page.waitForSelector('#validity.ok', { timeout: 10000 });

  await page.click('#submit');
  await page.waitForSelector('#result-body:not([hidden])', { timeout: 90000 });
  const hash = await page.evaluate(() => location.hash);
  const id = decodeURIComponent(hash.replace(/^#job=/, ''));
  assert.ok(id, 'the job id is in the address');
  solved = { id, design };

  const res = await fetch(`${daemon.base}/api/v1/jobs/${id}/result`);
  assert.equal(res.status, 200);
  const result = await res.json();
  assert.equal(result.schema, 'avanet.result/1');
  solved.result = result;
  assert.match(await page.textContent('#result-status'), new RegExp(`status ${result.status}`));

  // The 3-D view, the front view and each heat map drew something.
  const net3d = await canvasInk(page, '#net3d');
  assert.ok(net3d.ink > 1000 && net3d.colours >= 3, `3-D view drew ${JSON.stringify(net3d)}`);
  const front = await canvasInk(page, '#front');
  assert.ok(front.ink > 500, `front view drew ${JSON.stringify(front)}`);
  for (const field of ['displacement_m', 'velocity_m_s', 'bond_fraction']) {
    await page.selectOption('#heat-field', field);
    const heat = await canvasInk(page, '#heat');
    assert.ok(heat.ink > 0.5 * heat.pixels, `heat map ${field} covers ${heat.ink} of ${heat.pixels} pixels`);
    assert.match(await page.textContent('#heat-bar'), /\[(m|m\/s|–)\]/);
  }
  assert.match(await page.textContent('#net3d-bar'), /Wire tension \[kN\]/);
  await page.selectOption('#heat-field', 'displacement_m');

  // The 3-D view turns and zooms from the keyboard.
  const before3d = await page.$eval('#net3d', (c) => c.toDataURL());
  await page.focus('#net3d');
  await page.keyboard.press('Shift+ArrowLeft');
  await page.keyboard.press('+');
  const after3d = await page.$eval('#net3d', (c) => c.toDataURL());
  assert.notEqual(after3d, before3d, 'the keyboard moved the 3-D view');
  await page.click('#reset-view');
  assert.equal(await page.$eval('#net3d', (c) => c.toDataURL()), before3d, 'reset view restores the first view');

  // The deflection scale, from the keyboard: the net is drawn magnified, the tension colours
  // and their bar stay, and true scale gives the first picture back.
  const bar3d = await page.textContent('#net3d-bar');
  await page.focus('#defl-scale');
  await page.keyboard.press('ArrowDown');
  await page.keyboard.press('ArrowDown');
  assert.equal(await page.inputValue('#defl-scale'), '100');
  assert.notEqual(await page.$eval('#net3d', (c) => c.toDataURL()), before3d, 'x100 moved the drawn net');
  assert.equal(await page.textContent('#net3d-bar'), bar3d);
  await page.keyboard.press('Home');
  assert.equal(await page.inputValue('#defl-scale'), '1');
  assert.equal(await page.$eval('#net3d', (c) => c.toDataURL()), before3d, 'x1 is the true-scale picture');

  // The reaction table is the API's fixed_points, row by row, exact values and kN text.
  const rows = await page.$$eval('#reactions tbody tr:not(.empty)', (trs) => trs.map((tr) => [...tr.cells].map((td) => ({ text: td.textContent, value: td.dataset.value }))));
  assert.equal(rows.length, result.fixed_points.length);
  result.fixed_points.forEach((p, i) => {
    const r = rows[i];
    assert.equal(Number(r[0].value), p.node);
    p.position_m.forEach((x, k) => assert.equal(Number(r[1 + k].value), x));
    p.force_n.forEach((f, k) => {
      assert.equal(Number(r[4 + k].value), f);
      assert.equal(r[4 + k].text, (f / 1000).toFixed(2));
    });
  });
  // Pole forces, and the five most loaded wires with over-capacity rows marked.
  const poles = await page.$$eval('#poles-table tbody tr:not(.empty)', (trs) => trs.map((tr) => Number(tr.cells[2].dataset.value)));
  assert.deepEqual(poles, result.poles.map((p) => p.force_n));
  for (const key of ['tension_n', 'utilisation']) {
    const top = [...result.net[key]].sort((a, b) => b - a).slice(0, 5);
    const wires = await page.$$eval(`#wires-${key} tbody tr:not(.empty)`, (trs) => trs.map((tr) => ({ t: Number(tr.cells[3].dataset.value), u: Number(tr.cells[4].dataset.value), over: tr.classList.contains('over') })));
    assert.deepEqual(wires.map((w) => (key === 'utilisation' ? w.u : w.t)), top);
    for (const w of wires) assert.equal(w.over, w.u > 1, 'rows over capacity are marked');
  }

  // Histories (drawn, not only laid out), classic comparison and numerics are there.
  for (const box of ['#plot-force', '#plot-defl']) {
    assert.equal(await page.locator(`${box} .uplot`).count(), 1);
    const plot = await canvasInk(page, `${box} canvas`);
    assert.ok(plot.ink > 1000 && plot.colours >= 2, `${box} drew ${JSON.stringify(plot)}`);
  }
  assert.match(await page.textContent('#classic'), /S′N/);
  assert.match(await page.textContent('#numerics'), /draft/);

  // The downloads answer.
  for (const [sel, fmt] of [['#dl-json', null], ['#dl-csv', 'csv'], ['#dl-vtk', 'vtk']]) {
    const href = await page.getAttribute(sel, 'href');
    assert.equal(href, `/api/v1/jobs/${encodeURIComponent(id)}/result${fmt ? `?format=${fmt}` : ''}`);
    const r = await fetch(daemon.base + href);
    assert.equal(r.status, 200, `${href}`);
    const text = await r.text();
    assert.ok(text.length > 0);
    if (fmt === 'vtk') assert.match(text, /^# vtk DataFile/);
  }

  await page.screenshot({ path: path.join(ARTIFACTS, 'page-1024x768.png'), fullPage: true });
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  await page.screenshot({ path: path.join(ARTIFACTS, 'page-phone.png'), fullPage: true });
  // Nothing wider than a phone: no sideways scrolling of the page.
  const widths = await page.evaluate(() => ({ scroll: document.documentElement.scrollWidth, client: document.documentElement.clientWidth }));
  assert.ok(widths.scroll <= widths.client, `the page is ${widths.scroll} px wide in a ${widths.client} px window`);
  assert.deepEqual(page.problems, []);
  await page.close();
});

test('the same design again comes from the cache at once; recent jobs reopen', async () => {
  assert.ok(solved, 'needs the job of the first test');
  const page = await newPage(browser);
  await page.goto(`${daemon.base}/`);
  await page.waitForSelector('body[data-ready]');
  await page.fill('#json', JSON.stringify(solved.design));
  await page.waitForSelector('#validity.ok', { timeout: 10000 });
  await page.click('#submit');
  await page.waitForFunction(() => /cached/.test(document.getElementById('run-message').textContent), null, { timeout: 5000 });
  await page.waitForSelector('#result-body:not([hidden])', { timeout: 5000 });
  const cachedId = decodeURIComponent((await page.evaluate(() => location.hash)).replace(/^#job=/, ''));
  assert.ok(cachedId);

  await page.goto(`${daemon.base}/`);
  await page.waitForSelector('body[data-ready]');
  assert.equal(await page.locator('#result-body').isHidden(), true);
  for (const id of [solved.id, cachedId]) {
    const entry = page.locator('#recent button', { hasText: new RegExp(`^Job ${id} `) }).first();
    await entry.waitFor({ timeout: 5000 });
    await entry.focus();
    await page.keyboard.press('Enter');
    await page.waitForFunction((want) => document.getElementById('result-status').textContent.startsWith(want), `Job ${id}:`, { timeout: 10000 });
    assert.equal(await page.locator('#result-body').isVisible(), true);
  }
  // This browser submitted the cached job, so it knows that job's preset.
  assert.match(await page.textContent('#numerics'), /accuracy preset\s*draft/);
  assert.deepEqual(page.problems, []);
  await page.close();
});

test('a bad field shows its error next to the field; the JSON editor drives the form', async () => {
  // The validator's 422 answers are expected here; Chromium logs each as a failed load.
  const page = await newPage(browser, undefined, (text, url) => /\/api\/v1\/validate$/.test(url) && /422/.test(text));
  await openWithExample(page);
  await page.waitForSelector('#validity.ok', { timeout: 10000 });

  await page.fill('#f-angle', '95');
  const angleErr = page.locator('#f-angle + .field-error');
  await page.waitForFunction(() => document.querySelector('#f-angle + .field-error').textContent.length > 0, null, { timeout: 10000 });
  assert.equal(await angleErr.getAttribute('data-path'), '/slope/angle_deg');
  assert.equal(await page.getAttribute('#f-angle', 'aria-invalid'), 'true');
  assert.equal(JSON.parse(await page.inputValue('#json')).slope.angle_deg, 95);

  const density = '[data-pointer="/snowpack/layers/0/density_kg_m3"]';
  await page.fill(density, '-5');
  await page.waitForFunction((sel) => document.querySelector(`${sel} + .field-error`).textContent.length > 0, density, { timeout: 10000 });
  assert.equal(await page.getAttribute(`${density} + .field-error`, 'data-path'), '/snowpack/layers/0/density_kg_m3');
  await page.screenshot({ path: path.join(ARTIFACTS, 'page-errors.png') });

  // Mend both through the JSON editor: the form follows and the errors go.
  const d = JSON.parse(await page.inputValue('#json'));
  d.slope.angle_deg = 33;
  d.snowpack.layers[0].density_kg_m3 = 280;
  await page.fill('#json', JSON.stringify(d, null, 2));
  await page.waitForSelector('#validity.ok', { timeout: 10000 });
  assert.equal(await page.inputValue('#f-angle'), '33');
  assert.equal(await page.inputValue(density), '280');
  assert.equal(await angleErr.textContent(), '');
  assert.equal(await page.getAttribute('#f-angle', 'aria-invalid'), null);
  assert.deepEqual(page.problems, []);
  await page.close();
});

test('a running job shows its progress and can be cancelled', async () => {
  const page = await newPage(browser);
  await openWithExample(page, slowIndex);
  /* the standard preset keeps the longest example busy long enough to be cancelled */
  await page.selectOption('#f-accuracy', 'standard');
  await page.waitForSelector('#validity.ok', { timeout: 10000 });
  await page.click('#submit');
  await page.waitForSelector('#run:not([hidden])', { timeout: 5000 });
  // Running: some progress, or an estimate of the time left (from the design's cost
  // before the solver has its own); the wait is a safety limit, not a measurement.
  await page.waitForFunction(() => Number(document.getElementById('progress').value) > 0 || / left$/.test(document.getElementById('eta').textContent), null, { timeout: 120000 });
  assert.equal(await page.isEnabled('#cancel'), true);
  assert.equal(await page.isEnabled('#submit'), false);
  await page.click('#cancel');
  await page.waitForFunction(() => /cancelled/.test(document.getElementById('run-message').textContent), null, { timeout: 60000 });
  assert.equal(await page.locator('#run').isHidden(), true);
  assert.equal(await page.isEnabled('#submit'), true);
  assert.deepEqual(page.problems, []);
  await page.close();
});

// The summary cards' texts, {title: value}, of a result as the page draws it.
async function cards(page, result) {
  return page.evaluate(async (r) => {
    const t = await import('/tables.js');
    const out = {};
    for (const card of t.summary(r).querySelectorAll('.card')) out[card.querySelector('dt').textContent] = card.querySelector('dd').textContent;
    return out;
  }, result);
}

test('each headline figure carries its estimated error; none without an estimate', async () => {
  const root = path.resolve(import.meta.dirname, '../..');
  const design = JSON.parse(fs.readFileSync(path.join(root, 'cases/reference/two_span.json'), 'utf8'));
  design.simulation.accuracy = 'standard';
  const file = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'avanet-estimate-')), 'design.json');
  fs.writeFileSync(file, JSON.stringify(design));
  const result = JSON.parse(execFileSync(process.env.AVANET_BIN, ['run', file, '--quiet'], { encoding: 'utf8' }));
  const est = result.numerics.error_estimate;
  assert.ok(est && typeof est.max_anchor_force_n.relative === 'number');

  const page = await newPage(browser);
  await page.goto(`${daemon.base}/`);
  await page.waitForSelector('body[data-ready]');
  const shown = await cards(page, result);
  const percent = (key) => Number(/± ([0-9.e+-]+) %$/.exec(shown[key])?.[1]);
  const anchor = percent('Largest anchor force');
  // two significant digits: within half a unit of the second
  assert.ok(Math.abs(anchor - 100 * est.max_anchor_force_n.relative) <= 0.05 * anchor, shown['Largest anchor force']);
  for (const key of ['Force on the structure', 'Largest wire tension', 'Largest pole force', 'Largest deflection'])
    assert.match(shown[key], /± [0-9.e+-]+ %$/, key);
  assert.doesNotMatch(shown['Force per metre'], /±/);

  const plain = await cards(page, { ...result, numerics: { ...result.numerics, error_estimate: null } });
  for (const value of Object.values(plain)) assert.doesNotMatch(value, /±/);
  assert.deepEqual(page.problems, []);
  await page.close();
});

test('wires over capacity are highlighted (hand-made result of the same shape as the API)', async () => {
  assert.ok(solved && solved.result, 'needs the result of the first test');
  // The fixture must keep to the contract: the same keys as the daemon's result.
  assert.deepEqual(shape(FIXTURE), shape(solved.result));
  assert.ok(FIXTURE.net.utilisation.some((u) => u > 1));
  const page = await newPage(browser);
  // The page comes from the daemon; only job 'fixture' is answered from the file.
  await page.route('**/api/v1/jobs/fixture', (r) => r.fulfill({ json: { job: 'fixture', status: 'done', progress: 1, eta_s: 0, message: '' } }));
  await page.route('**/api/v1/jobs/fixture/result', (r) => r.fulfill({ json: FIXTURE }));
  await page.goto(`${daemon.base}/#job=fixture`);
  await page.waitForSelector('#result-body:not([hidden])', { timeout: 10000 });
  const rows = await page.$$eval('#wires-utilisation tbody tr', (trs) => trs.map((tr) => ({ u: Number(tr.cells[4].dataset.value), over: tr.classList.contains('over'), text: tr.cells[4].textContent })));
  assert.deepEqual(rows.map((r) => r.u), [...FIXTURE.net.utilisation].sort((a, b) => b - a).slice(0, 5));
  for (const r of rows) {
    assert.equal(r.over, r.u > 1);
    assert.equal(/over capacity/.test(r.text), r.u > 1);
  }
  assert.ok(rows.some((r) => r.over));
  assert.equal(await page.textContent('.card.over dt'), 'Largest utilisation');
  const ink = await canvasInk(page, '#net3d');
  assert.ok(ink.ink > 1000 && ink.colours >= 3, `3-D view drew ${JSON.stringify(ink)}`);
  assert.deepEqual(page.problems, []);
  await page.close();
});
