// harness.mjs — what the browser tests share: the real daemon on a free port with a fresh
// database, Debian's Chromium through playwright-core, and a page that records every page
// error, console error and request to anywhere but the daemon (the page works offline).

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

export const ARTIFACTS = path.resolve(import.meta.dirname, '../artifacts');

let daemonOrigin = null; // of the daemon started last: the only place a page may reach

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

/**
 * Start `avanet serve` on a free port with a database in a new temporary directory and
 * wait until /api/v1/health answers. Throws (with the daemon's stderr) when it does not
 * come up: a missing daemon is a failure, never a skip.
 */
export async function startDaemon() {
  const bin = process.env.AVANET_BIN || path.resolve('build/avanet');
  const web = process.env.AVANET_WEB || path.resolve('web');
  if (!fs.existsSync(bin)) throw new Error(`no daemon binary at ${bin} (run make first)`);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'avanet-browser-'));
  const port = await freePort();
  const proc = spawn(bin, ['serve', '--listen', '127.0.0.1', '--port', String(port), '--db', path.join(dir, 'avanet.db'), '--web', web, '--workers', '2'], { stdio: ['ignore', 'ignore', 'pipe'] });
  let stderr = '';
  proc.stderr.on('data', (d) => { stderr += d; });
  let exited = null;
  proc.on('exit', (code, sig) => { exited = `exit ${code ?? sig}`; });
  const base = `http://127.0.0.1:${port}`;
  const deadline = Date.now() + 15000;
  for (;;) {
    if (exited) throw new Error(`avanet serve stopped (${exited}): ${stderr.trim()}`);
    try {
      const r = await fetch(`${base}/api/v1/health`);
      if (r.ok) break;
    } catch {
      // not listening yet
    }
    if (Date.now() > deadline) {
      proc.kill('SIGKILL');
      throw new Error(`avanet serve did not answer /api/v1/health within 15 s: ${stderr.trim()}`);
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  daemonOrigin = base;
  return {
    base,
    async stop() {
      if (!exited) {
        proc.kill('SIGTERM');
        await new Promise((r) => {
          const t = setTimeout(() => { proc.kill('SIGKILL'); r(); }, 5000);
          proc.once('exit', () => { clearTimeout(t); r(); });
        });
      }
      fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

/**
 * Start the daemon and the browser in a test file's before() and stop them in its after()
 * (node:test's hooks, passed in). Returns { daemon, browser }, filled once before() ran.
 */
export function withDaemonAndBrowser(before, after) {
  const ctx = { daemon: null, browser: null };
  before(async () => {
    ctx.daemon = await startDaemon();
    ctx.browser = await launchBrowser();
  });
  after(async () => {
    if (ctx.browser) await ctx.browser.close();
    if (ctx.daemon) await ctx.daemon.stop();
  });
  return ctx;
}

export function launchBrowser() {
  return chromium.launch({
    executablePath: '/usr/lib/chromium/chromium',
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--disable-background-networking',
      '--disable-component-update', '--no-first-run', '--enable-unsafe-swiftshader'],
  });
}

/**
 * A new page whose page errors, console errors and requests to anywhere but the daemon
 * (aborted) land in page.problems. allow(msg) may excuse console errors a test provokes on
 * purpose (the 422 of an invalid design). Routes a test adds later run before this one.
 */
export async function newPage(browser, viewport = { width: 1024, height: 768 }, allow = () => false) {
  if (!daemonOrigin) throw new Error('start the daemon before opening a page');
  const page = await browser.newPage({ viewport });
  page.problems = [];
  await page.route(() => true, (r) => {
    const url = r.request().url();
    if (new URL(url).origin === daemonOrigin) return r.fallback();
    page.problems.push(`request not to the daemon: ${url}`);
    return r.abort('blockedbyclient');
  });
  page.on('pageerror', (e) => page.problems.push(`pageerror: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const where = m.location() ? m.location().url : '';
    if (!allow(m.text(), where)) page.problems.push(`console: ${m.text()} (${where})`);
  });
  page.on('requestfailed', (r) => page.problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  return page;
}

/**
 * Count the pixels of a canvas that differ from its background (the corner pixel) and
 * the distinct colours among them, reading the canvas through a 2-D copy.
 */
export function canvasInk(page, selector) {
  return page.$eval(selector, (c) => {
    const copy = document.createElement('canvas');
    copy.width = c.width;
    copy.height = c.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    const bg = [d[0], d[1], d[2]];
    let ink = 0;
    const colours = new Set();
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30) {
        ink++;
        colours.add((d[i] >> 3 << 10) | (d[i + 1] >> 3 << 5) | (d[i + 2] >> 3));
      }
    }
    return { ink, colours: colours.size, pixels: c.width * c.height };
  });
}
