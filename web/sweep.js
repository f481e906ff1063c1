// sweep.js — the parameter-study panel (API.md "Sweeps", docs/sweeps.md): pick a numeric
// field of the current design, give its values (a list, or start / stop / count), submit,
// watch the variants finish, and see a headline figure against the varied value (uPlot,
// with the classic S'N alongside), the table below it and its CSV. Each variant opens as a
// normal result.

import * as api from './api.js';
import { el, fmt } from './util.js';
import uPlot from './vendor/uplot/uPlot.esm.js';

// The headline figures of the table (src/io/sweep.c), with how the page shows them.
const FIGURES = [
  ['structure_force_n', 'Force on the structure', 'kN', 1e-3],
  ['force_per_metre_n_m', 'Force per metre', 'kN/m', 1e-3],
  ['max_wire_tension_n', 'Largest wire tension', 'kN', 1e-3],
  ['max_utilisation', 'Largest utilisation', '–', 1],
  ['max_anchor_force_n', 'Largest anchor force', 'kN', 1e-3],
  ['max_pole_force_n', 'Largest pole force', 'kN', 1e-3],
  ['max_deflection_m', 'Largest deflection', 'm', 1],
  ['min_bond_fraction', 'Smallest bond fraction', '–', 1],
];
const POLL_MS = 500;

const $ = (id) => document.getElementById(id);

/** Every number in a design, as [pointer, value], in document order. */
export function numericFields(value, at = '') {
  if (typeof value === 'number') return [[at, value]];
  if (value === null || typeof value !== 'object') return [];
  const keys = Array.isArray(value) ? value.map((_, i) => String(i)) : Object.keys(value);
  return keys.flatMap((k) => numericFields(value[k], `${at}/${k.replace(/~/g, '~0').replace(/\//g, '~1')}`));
}

/** The values a user typed: a list ("0.6, 0.8 1.0"), or count values from start to stop. */
export function sweepValues(mode, list, start, stop, count) {
  if (mode === 'list') {
    const parts = list.split(/[\s,;]+/).filter((t) => t !== '');
    const values = parts.map(Number);
    const bad = parts.find((t, i) => !Number.isFinite(values[i]));
    if (!parts.length) throw new Error('give at least one value');
    if (bad !== undefined) throw new Error(`"${bad}" is not a number`);
    return values;
  }
  const [a, b, n] = [Number(start), Number(stop), Number(count)];
  if (!Number.isFinite(a) || !Number.isFinite(b)) throw new Error('start and stop must be numbers');
  if (!Number.isInteger(n) || n < 1 || n > 1000) throw new Error('count must be a whole number from 1 to 1000');
  if (n === 1) return [a];
  // Rounded to 12 significant digits, so that 0.1 steps read 0.3 and not 0.30000000000000004.
  return Array.from({ length: n }, (_, i) => Number((a + ((b - a) * i) / (n - 1)).toPrecision(12)));
}

/** s cut to at most n bytes of UTF-8 (a study's name is at most 200, src/io/sweep.c). */
function cutBytes(s, n) {
  const utf8 = new TextEncoder();
  let out = s;
  while (utf8.encode(out).length > n) out = out.slice(0, -1);
  return out;
}

export function initSweep({ design, openJob }) {
  const state = { sweep: null, timer: null, plot: null, last: null };

  function refreshFields() {
    const sel = $('sweep-field');
    const keep = sel.value;
    const fields = numericFields(design());
    sel.replaceChildren(...fields.map(([p, v]) => el('option', { value: p, text: `${p} (now ${fmt(v, 4)})` })));
    if (fields.some(([p]) => p === keep)) sel.value = keep;
    else if (fields.some(([p]) => p === '/snowpack/layers/0/thickness_m')) sel.value = '/snowpack/layers/0/thickness_m';
  }

  function showMode() {
    const list = $('sweep-mode').value === 'list';
    $('sweep-list-box').hidden = !list;
    $('sweep-range-box').hidden = list;
  }

  function say(text) {
    $('sweep-status').textContent = text;
  }

  async function submit() {
    let values;
    try {
      values = sweepValues($('sweep-mode').value, $('sweep-values').value, $('sweep-start').value, $('sweep-stop').value, $('sweep-count').value);
    } catch (e) {
      say(`Not submitted: ${e.message}.`);
      return;
    }
    const path = $('sweep-field').value;
    const base = design();
    const body = { name: cutBytes(`${base.name || 'design'}: ${path}`, 200), base, vary: [{ path, values }] };
    say('Submitting the study…');
    let r;
    try {
      r = await api.submitSweep(body);
    } catch (e) {
      say(`Could not reach the server (${e.message}).`);
      return;
    }
    if (r.status !== 202) {
      const b = r.body || {};
      const where = b.error && b.error.variant !== undefined ? ` (variant ${b.error.variant})` : '';
      say(`Not submitted (${r.status})${where}: ${api.errorsOf(b).map((x) => `${x.path ? `${x.path}: ` : ''}${x.message}`).join('; ')}`);
      return;
    }
    state.sweep = r.body.sweep;
    $('sweep-cancel').disabled = false;
    $('sweep-csv').href = api.sweepTableUrl(state.sweep, 'csv');
    $('sweep-csv').setAttribute('download', `avanet-sweep-${state.sweep}.csv`);
    say(`Sweep ${state.sweep}: ${r.body.variants} variants, ${r.body.cached} from the cache.`);
    poll();
  }

  function poll() {
    clearTimeout(state.timer);
    const id = state.sweep;
    state.timer = setTimeout(async () => {
      let r;
      try {
        r = await api.sweep(id);
      } catch (e) {
        say(`Lost the server (${e.message}); retrying…`);
        poll();
        return;
      }
      if (id !== state.sweep) return;
      if (r.status !== 200) {
        say(`Sweep ${id}: ${api.errorsOf(r.body).map((x) => x.message).join('; ')}`);
        return;
      }
      show(r.body);
      if (r.body.status === 'done' || r.body.status === 'cancelled') $('sweep-cancel').disabled = true;
      else poll();
    }, POLL_MS);
  }

  function show(s) {
    state.last = s;
    $('sweep-result').hidden = false;
    $('sweep-progress').value = s.progress;
    const c = s.counts || {};
    const total = Array.isArray(s.variants) ? s.variants.length : s.variants;
    say(`Sweep ${s.sweep} ${s.status}: ${c.done || 0} of ${total} variants finished${c.failed ? `, ${c.failed} failed` : ''}${c.cancelled ? `, ${c.cancelled} cancelled` : ''}.`);
    drawTable(s);
    drawPlot(s);
  }

  function drawTable(s) {
    const path = s.paths[0];
    const head = ['#', path, 'status', ...FIGURES.map(([, label, unit]) => `${label} [${unit}]`), ''];
    const rows = s.variants.map((v) => el('tr', { 'data-index': v.index },
      el('td', { class: 'num', text: v.index }),
      el('td', { class: 'num', 'data-value': v.values[path], text: fmt(v.values[path], 4) }),
      el('td', { text: v.result_status || v.status }),
      FIGURES.map(([k, , , scale]) => {
        const x = v.summary ? v.summary[k] : undefined;
        return el('td', { class: 'num', 'data-value': x ?? '', text: x === undefined || x === null ? '—' : fmt(x * scale, 4) });
      }),
      el('td', {}, v.status === 'done' ? el('button', { type: 'button', class: 'linkish', onclick: () => openJob(v.job) }, `open job ${v.job}`) : '')));
    $('sweep-table').replaceChildren(el('div', { class: 'scroll' }, el('table', { id: 'sweep-rows' },
      el('caption', { text: `Sweep ${s.sweep}: one row per variant` }),
      el('thead', {}, el('tr', {}, head.map((h) => el('th', { scope: 'col', text: h })))),
      el('tbody', {}, rows))));
  }

  function drawPlot(s) {
    const box = $('sweep-plot');
    if (state.plot) state.plot.destroy();
    state.plot = null;
    box.replaceChildren();
    const path = s.paths[0];
    const [key, label, unit, scale] = FIGURES.find(([k]) => k === $('sweep-figure').value) || FIGURES[0];
    const done = s.variants.filter((v) => v.summary && typeof v.values[path] === 'number')
      .sort((a, b) => a.values[path] - b.values[path]);
    if (!done.length) {
      box.textContent = 'The chart appears as variants finish.';
      return;
    }
    const x = done.map((v) => v.values[path]);
    const y = done.map((v) => (typeof v.summary[key] === 'number' ? v.summary[key] * scale : null));
    const sn = done.map((v) => (v.summary.classic && typeof v.summary.classic.force_per_metre_n_m === 'number' ? v.summary.classic.force_per_metre_n_m * 1e-3 : null));
    const same = key === 'force_per_metre_n_m';
    const opts = {
      title: `${label}, and the classic S'N`,
      width: Math.max(260, box.clientWidth),
      height: 220,
      scales: { x: { time: false } },
      axes: [
        { label: path, stroke: '#2b303a', grid: { stroke: '#e3e7ee' } },
        { label: `${label} [${unit}]`, stroke: '#2b303a', grid: { stroke: '#e3e7ee' }, size: 60 },
        ...(same ? [] : [{ side: 1, scale: 'sn', label: "classic S'N [kN/m]", stroke: '#777', grid: { show: false }, size: 60 }]),
      ],
      series: [
        { label: path },
        { label: `${label} [${unit}]`, stroke: '#1f5fbf', width: 2, points: { show: true, size: 7 } },
        { label: "classic S'N [kN/m]", stroke: '#b5480c', width: 2, dash: [6, 4], points: { show: true, size: 5 }, ...(same ? {} : { scale: 'sn' }) },
      ],
      legend: { show: true },
    };
    state.plot = new uPlot(opts, [x, y, sn], box);
  }

  // A new field starts from its value: half to one and a half times it, in five steps.
  function suggest() {
    const v = numericFields(design()).find(([p]) => p === $('sweep-field').value);
    if (!v || v[1] === 0) return;
    const values = sweepValues('range', '', 0.5 * v[1], 1.5 * v[1], 5);
    $('sweep-start').value = values[0];
    $('sweep-stop').value = values[4];
    $('sweep-count').value = 5;
    $('sweep-values').value = values.join(', ');
  }

  $('sweep-field').addEventListener('change', suggest);
  $('sweep-mode').addEventListener('change', showMode);
  $('sweep-field').addEventListener('focus', refreshFields);
  $('sweep-refresh').addEventListener('click', refreshFields);
  $('sweep-submit').addEventListener('click', submit);
  $('sweep-figure').replaceChildren(...FIGURES.map(([k, label, unit]) => el('option', { value: k, text: `${label} [${unit}]` })));
  $('sweep-figure').value = 'force_per_metre_n_m';
  $('sweep-figure').addEventListener('change', () => state.last && drawPlot(state.last));
  $('sweep-cancel').addEventListener('click', async () => {
    if (state.sweep === null) return;
    const r = await api.cancelSweep(state.sweep);
    say(r.status === 200 ? `Sweep ${state.sweep}: ${r.body.cancelled} queued variants cancelled; running ones finish.` : `Sweep ${state.sweep}: ${api.errorsOf(r.body).map((x) => x.message).join('; ')}`);
    if (r.status === 200) show(r.body);
  });
  showMode();
  refreshFields();
  return { refreshFields };
}
