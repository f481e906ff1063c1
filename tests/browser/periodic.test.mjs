// periodic.test.mjs — a periodic row as the page draws it: a wire across the seam ends at
// its node's image (net.wire_wrap, net.period_m), so no wire is drawn across the period.

import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { newPage, withDaemonAndBrowser } from './harness.mjs';

const ctx = withDaemonAndBrowser(before, after);

test('a periodic row is drawn with each wire between neighbours, across the seam to the image', async () => {
  const root = path.resolve(import.meta.dirname, '../..');
  const design = JSON.parse(fs.readFileSync(path.join(root, 'cases/hard/slack_net_sag_1m.json'), 'utf8'));
  design.simulation.cell_m = 0.1;
  const file = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'avanet-periodic-')), 'design.json');
  fs.writeFileSync(file, JSON.stringify(design));
  const result = JSON.parse(execFileSync(process.env.AVANET_BIN, ['run', file, '--quiet'], { encoding: 'utf8' }));
  const net = result.net;
  const width = design.snowpack.width_m;
  assert.equal(result.status, 'ok');
  assert.equal(net.period_m, width);
  assert.equal(net.wire_wrap.length, net.wires.length);
  assert.ok(net.wire_wrap.some((k) => k !== 0), 'some wires cross the seam');

  const page = await newPage(ctx.browser);
  await page.goto(`${ctx.daemon.base}/`);
  await page.waitForSelector('body[data-ready]');
  // in-plane (x2, x3) lengths of the wires as listed and as drawn
  const spans = await page.evaluate(async (n) => {
    const u = await import('/util.js');
    const across = (p, q) => Math.hypot(q[1] - p[1], q[2] - p[2]);
    return n.wires.map(([a, b], k) => [
      across(n.initial_nodes_m[a], n.initial_nodes_m[b]),
      across(n.initial_nodes_m[a], u.imageOf(n, k, n.initial_nodes_m[b])),
    ]);
  }, net);
  const mesh = design.structure.net.mesh_m;
  assert.ok(Math.max(...spans.map((s) => s[0])) > width / 2, 'as listed, a seam wire spans the period');
  for (const [, drawn] of spans) assert.ok(drawn <= 1.001 * mesh, `a wire drawn ${drawn} m long (mesh ${mesh} m)`);
  assert.deepEqual(page.problems, []);
  await page.close();
});
