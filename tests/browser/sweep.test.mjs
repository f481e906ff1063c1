// sweep.test.mjs — the parameter-study panel against the real daemon: a field of the current
// design varied from start to stop, the variants watched to the end, the table equal to the
// API's, the chart drawn, the CSV link, and a variant opened as a normal result.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { ARTIFACTS, canvasInk, newPage, withDaemonAndBrowser } from './harness.mjs';

const ctx = withDaemonAndBrowser(before, after);
const DESIGN = JSON.parse(fs.readFileSync(path.resolve(import.meta.dirname, '../data/designs/two_span.json'), 'utf8'));
const FIELD = '/snowpack/layers/0/thickness_m';

test('a study over snow thickness runs from the panel; table, chart and CSV follow the API', async () => {
  const page = await newPage(ctx.browser);
  await page.goto(`${ctx.daemon.base}/`);
  await page.waitForSelector('body[data-ready]');
  await page.fill('#json', JSON.stringify(DESIGN, null, 2));
  await page.click('#sweep-refresh');
  // Every number of the design is offered, the thickness among them.
  const offered = await page.$$eval('#sweep-field option', (os) => os.map((o) => o.value));
  assert.ok(offered.includes(FIELD) && offered.includes('/structure/net/sag_m'), offered.join(' '));
  await page.selectOption('#sweep-field', '/structure/net/sag_m');
  // A chosen field's values start around its value (sag 0.2 m: 0.1 to 0.3 m).
  assert.deepEqual([await page.inputValue('#sweep-start'), await page.inputValue('#sweep-stop')], ['0.1', '0.3']);
  await page.selectOption('#sweep-field', FIELD);
  await page.selectOption('#sweep-mode', 'range');
  await page.fill('#sweep-start', '0.6');
  await page.fill('#sweep-stop', '1.2');
  await page.fill('#sweep-count', '4');
  await page.click('#sweep-submit');
  await page.waitForFunction(() => /Sweep \d+ done/.test(document.getElementById('sweep-status').textContent), null, { timeout: 60000 });
  const status = await page.textContent('#sweep-status');
  assert.match(status, /4 of 4 variants finished\./);
  const id = Number(status.match(/Sweep (\d+)/)[1]);

  const api = await (await fetch(`${ctx.daemon.base}/api/v1/sweeps/${id}`)).json();
  assert.deepEqual(api.variants.map((v) => v.values[FIELD]), [0.6, 0.8, 1, 1.2]);
  const rows = await page.$$eval('#sweep-rows tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((td) => ({ text: td.textContent, value: td.dataset.value }))));
  assert.equal(rows.length, 4);
  api.variants.forEach((v, i) => {
    assert.equal(Number(rows[i][1].value), v.values[FIELD]);
    assert.equal(rows[i][2].text, 'ok');
    assert.equal(Number(rows[i][3].value), v.summary.structure_force_n);
  });
  const forces = rows.map((r) => Number(r[3].value));
  assert.ok(forces.every((f, i) => i === 0 || f > forces[i - 1]), `force grows with thickness: ${forces}`);

  // The chart (figure against value, S'N alongside) drew, and follows the chosen figure.
  assert.equal(await page.locator('#sweep-plot .uplot').count(), 1);
  const ink = await canvasInk(page, '#sweep-plot canvas');
  assert.ok(ink.ink > 300 && ink.colours >= 2, `the chart drew ${JSON.stringify(ink)}`);
  assert.match(await page.textContent('#sweep-plot'), /S'N/);
  await page.selectOption('#sweep-figure', 'structure_force_n');
  assert.match(await page.textContent('#sweep-plot .u-title'), /Force on the structure/);

  // The CSV link is the API's table.
  const href = await page.getAttribute('#sweep-csv', 'href');
  const csv = await (await fetch(new URL(href, ctx.daemon.base))).text();
  assert.equal(csv.split('\n').filter(Boolean).length, 5);
  assert.match(csv.split('\n')[0], new RegExp(`^index,${FIELD},job,status,structure_force_n,`));
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  await page.locator('#sweep-panel').screenshot({ path: path.join(ARTIFACTS, 'sweep-panel.png') });

  // A variant opens as a normal result.
  await page.click('#sweep-rows tbody tr:nth-child(3) button');
  await page.waitForSelector('#result-body:not([hidden])', { timeout: 30000 });
  assert.match(await page.textContent('#result-status'), new RegExp(`Job ${api.variants[2].job}: status ok`));

  // A bad list is refused before anything is sent.
  await page.selectOption('#sweep-mode', 'list');
  await page.fill('#sweep-values', '0.6, thick');
  await page.click('#sweep-submit');
  assert.match(await page.textContent('#sweep-status'), /"thick" is not a number/);
  assert.deepEqual(page.problems, []);
  await page.close();
});
