// estimate.test.mjs — the summary shows each headline figure with its estimated error
// (numerics.error_estimate, API.md second round) when the result has one, and the figures
// alone when it has none.

import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { launchBrowser, newPage, startDaemon } from './harness.mjs';

let daemon;
let browser;

before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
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
