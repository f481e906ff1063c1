// app.js — the page's controller: examples, the design form and JSON editor kept in sync,
// live validation, submit / progress / cancel, recent jobs, and the drawing of a result.

import * as api from './api.js';
import { createForm } from './form.js';
import { drawFront } from './frontview.js';
import { drawHeat, FIELDS } from './heatmap.js';
import { drawNet, resetView, setDeflectionScale } from './net3d.js';
import { drawHistory, resizePlots } from './plots.js';
import { initSweep } from './sweep.js';
import * as tables from './tables.js';
import { el } from './util.js';

const $ = (id) => document.getElementById(id);
const editor = $('json');
const state = { design: {}, examples: [], job: null, poll: null, seq: 0, timer: null, result: null };

const form = createForm($('design-form'), (design) => {
  state.design = design;
  editor.value = JSON.stringify(design, null, 2);
  $('json-err').textContent = '';
  scheduleValidate();
});

function setDesign(design) {
  state.design = design;
  editor.value = JSON.stringify(design, null, 2);
  $('json-err').textContent = '';
  form.setDesign(design);
  scheduleValidate();
}

editor.addEventListener('input', () => {
  try {
    const d = JSON.parse(editor.value);
    state.design = d;
    $('json-err').textContent = '';
    form.setDesign(d);
    scheduleValidate();
  } catch (e) {
    $('json-err').textContent = `Not valid JSON: ${e.message}`;
    $('validity').textContent = '';
    $('validity').className = 'validity bad';
  }
});

// ---- validation -------------------------------------------------------------------------

function showErrors(errors) {
  const rest = form.showErrors(errors);
  $('other-errors').replaceChildren(...rest.map((e) => el('li', {}, e.path ? el('code', { text: e.path }) : null, e.path ? ': ' : '', e.message)));
  const v = $('validity');
  v.className = errors.length ? 'validity bad' : 'validity ok';
  v.textContent = errors.length ? `${errors.length} error${errors.length > 1 ? 's' : ''} in the design (shown at the fields)` : 'The design is valid.';
}

function scheduleValidate() {
  clearTimeout(state.timer);
  state.timer = setTimeout(validateNow, 300);
}

async function validateNow() {
  const seq = ++state.seq;
  const text = editor.value;
  try {
    const r = await api.validate(text);
    if (seq !== state.seq) return; // a newer edit is being checked
    showErrors(r.status === 200 && r.body && r.body.valid ? [] : api.errorsOf(r.body));
  } catch (e) {
    if (seq === state.seq) $('validity').textContent = `Could not reach the server to validate (${e.message}).`;
  }
}

// ---- examples and recent jobs ------------------------------------------------------------

async function loadExamples() {
  const sel = $('example');
  try {
    state.examples = await api.examples();
  } catch {
    state.examples = [];
  }
  sel.replaceChildren(...state.examples.map((x, i) => el('option', { value: i, text: x.name })));
  if (!state.examples.length) sel.replaceChildren(el('option', { value: '', text: 'no examples' }));
  describeExample();
}

function describeExample() {
  const x = state.examples[Number($('example').value)];
  $('example-desc').textContent = x ? x.description || '' : '';
}

$('example').addEventListener('change', describeExample);
$('load-example').addEventListener('click', () => {
  const x = state.examples[Number($('example').value)];
  if (x) setDesign(structuredClone(x.design));
});

async function loadRecent() {
  let list = [];
  try {
    list = await api.jobs(15);
  } catch {
    return;
  }
  $('recent').replaceChildren(...list.map((j) => {
    const id = j.job ?? j.id;
    const name = j.name || (j.design && j.design.name) || '';
    const when = Number.isFinite(j.created_s) ? new Date(j.created_s * 1000).toLocaleString() : '';
    return el('li', {}, el('button', { type: 'button', class: 'linkish', onclick: () => openJob(id) },
      `Job ${id}`, name ? ` — ${name}` : '', ` (${j.status}${j.cached ? ', cached' : ''})`),
    when ? el('span', { class: 'note', text: ` ${when}` }) : null);
  }));
  if (!list.length) $('recent').replaceChildren(el('li', { class: 'note', text: 'No jobs yet.' }));
}
$('refresh-jobs').addEventListener('click', loadRecent);

// The API does not give a job's design back, so the preset of each job submitted from this
// browser is remembered locally for the numerics table of a reopened job, with the design's
// key so that a job number reused by a fresh database never borrows a stale preset.
function rememberPreset(id, key, preset) {
  try {
    const m = JSON.parse(localStorage.getItem('avanet.presets') || '{}');
    m[id] = { key, preset };
    const keys = Object.keys(m);
    for (const k of keys.slice(0, Math.max(0, keys.length - 200))) delete m[k];
    localStorage.setItem('avanet.presets', JSON.stringify(m));
  } catch {
    // storage disabled: the table shows no preset
  }
}
function presetOf(id, key) {
  try {
    const p = JSON.parse(localStorage.getItem('avanet.presets') || '{}')[id];
    return p && p.key === key ? p.preset : undefined;
  } catch {
    return undefined;
  }
}

// ---- running a job -----------------------------------------------------------------------

function runUi(running) {
  $('run').hidden = !running;
  $('cancel').disabled = !running;
  $('submit').disabled = running;
}

function eta(s) {
  if (s === null || s === undefined || !Number.isFinite(s)) return '';
  if (s < 60) return `about ${Math.ceil(s)} s left`;
  return `about ${Math.floor(s / 60)} min ${Math.round(s % 60)} s left`;
}

async function openResult(id, preset) {
  const r = await api.result(id);
  if (r.status !== 200) {
    $('run-message').textContent = `Job ${id}: ${api.errorsOf(r.body).map((e) => e.message).join('; ')}`;
    return;
  }
  render(r.body, id, preset || presetOf(id, r.body.design_sha256));
}

function poll(id, preset) {
  clearTimeout(state.poll);
  state.poll = setTimeout(async () => {
    let r;
    try {
      r = await api.job(id);
    } catch (e) {
      $('run-message').textContent = `Lost the server (${e.message}); retrying…`;
      poll(id, preset);
      return;
    }
    if (id !== state.job) return;
    const j = r.body || {};
    $('progress').value = Number(j.progress) || 0;
    const left = eta(j.eta_s);
    $('eta').textContent = `${Math.round(100 * (Number(j.progress) || 0))} %${left ? ` · ${left}` : ''}`;
    $('run-message').textContent = `Job ${id} ${j.status}${j.message ? `: ${j.message}` : ''}.`;
    if (j.status === 'done') {
      runUi(false);
      $('run-message').textContent = `Job ${id} done.`;
      await openResult(id, preset);
      loadRecent();
    } else if (j.status === 'failed' || j.status === 'cancelled') {
      runUi(false);
      $('run-message').textContent = `Job ${id} ${j.status}${j.message ? `: ${j.message}` : ''}.`;
      loadRecent();
    } else {
      poll(id, preset);
    }
  }, 400);
}

async function submit() {
  try {
    JSON.parse(editor.value);
  } catch (e) {
    $('json-err').textContent = `Not valid JSON: ${e.message}`;
    editor.focus();
    return;
  }
  const preset = (state.design.simulation && state.design.simulation.accuracy) || 'standard';
  $('run-message').textContent = 'Submitting…';
  runUi(true);
  $('progress').value = 0;
  $('eta').textContent = '';
  let r;
  try {
    r = await api.submit(editor.value);
  } catch (e) {
    runUi(false);
    $('run-message').textContent = `Could not reach the server (${e.message}).`;
    return;
  }
  const b = r.body || {};
  if (b.job !== undefined && b.key) rememberPreset(b.job, b.key, preset);
  if (r.status === 200 && b.cached) {
    runUi(false);
    state.job = b.job;
    $('run-message').textContent = `Job ${b.job}: this design was solved before; cached result.`;
    if (b.result) render(b.result, b.job, preset);
    else await openResult(b.job, preset);
    loadRecent();
  } else if (r.status === 202 || (r.status === 200 && b.job !== undefined)) {
    state.job = b.job;
    $('run-message').textContent = `Job ${b.job} ${b.status || 'queued'}.`;
    poll(b.job, preset);
    loadRecent();
  } else {
    runUi(false);
    const errs = api.errorsOf(b);
    if (r.status === 422 || r.status === 400) showErrors(errs);
    $('run-message').textContent = `Not submitted (${r.status}): ${errs.map((e) => e.message).join('; ')}`;
  }
}

$('submit').addEventListener('click', submit);
$('cancel').addEventListener('click', async () => {
  if (state.job === null) return;
  $('run-message').textContent = `Cancelling job ${state.job}…`;
  await api.cancel(state.job);
});

async function openJob(id) {
  state.job = id;
  const r = await api.job(id);
  const j = r.body || {};
  if (r.status !== 200) {
    $('run-message').textContent = `Job ${id}: ${api.errorsOf(j).map((e) => e.message).join('; ')}`;
    return;
  }
  if (j.status === 'done') {
    $('run-message').textContent = `Job ${id} reopened.`;
    await openResult(id);
  } else if (j.status === 'queued' || j.status === 'running') {
    runUi(true);
    poll(id);
  } else {
    $('run-message').textContent = `Job ${id} ${j.status}${j.message ? `: ${j.message}` : ''}.`;
  }
}

// ---- the result ---------------------------------------------------------------------------

/** Run one drawing; a result that breaks it leaves a note there instead of a blank page. */
function section(box, draw) {
  try {
    draw();
  } catch (e) {
    console.error('avanet: could not draw', box.id, e);
    box.replaceChildren(el('p', { class: 'message', text: `Could not draw this part: ${e.message}` }));
  }
}

function drawHeatSelected() {
  if (state.result && state.result.snow) drawHeat($('heat'), $('heat-bar'), state.result.snow, $('heat-field').value);
}

function render(r, id, preset) {
  state.result = r;
  $('no-result').hidden = true;
  $('result-body').hidden = false;
  const st = $('result-status');
  st.textContent = `Job ${id}: status ${r.status} — ${r.solver || ''}`;
  st.className = `status ${r.status}`;
  $('result-messages').replaceChildren(...(r.messages || []).map((m) => el('li', { text: typeof m === 'string' ? m : JSON.stringify(m) })));
  section($('summary'), () => $('summary').replaceChildren(tables.summary(r)));
  $('dl-json').href = api.downloadUrl(id, '');
  $('dl-json').setAttribute('download', `avanet-job-${id}.json`);
  $('dl-csv').href = api.downloadUrl(id, 'csv');
  $('dl-csv').setAttribute('download', `avanet-job-${id}.csv`);
  $('dl-vtk').href = api.downloadUrl(id, 'vtk');
  $('dl-vtk').setAttribute('download', `avanet-job-${id}.vtk`);
  const hasNet = r.net && Array.isArray(r.net.nodes_m) && r.net.nodes_m.length;
  $('net-views').hidden = !hasNet;
  $('no-net').hidden = !!hasNet;
  if (hasNet) {
    section($('net3d-bar'), () => drawNet($('net3d'), $('net3d-bar'), r.net, Number($('defl-scale').value)));
    section($('front-bar'), () => drawFront($('front'), $('front-bar'), r.net));
  }
  section($('heat-bar'), drawHeatSelected);
  section($('tables'), () => $('tables').replaceChildren(tables.reactions(r), tables.poles(r), tables.wires(r, 'tension_n'), tables.wires(r, 'utilisation')));
  section($('plot-force'), () => drawHistory($('plot-force'), $('plot-defl'), r.history));
  section($('classic'), () => $('classic').replaceChildren(tables.classic(r)));
  section($('numerics'), () => $('numerics').replaceChildren(tables.numerics(r, preset)));
  history.replaceState(null, '', `#job=${encodeURIComponent(id)}`);
}

$('heat-field').replaceChildren(...FIELDS.map(([k, label, unit]) => el('option', { value: k, text: `${label} [${unit}]` })));
$('heat-field').addEventListener('change', () => section($('heat-bar'), drawHeatSelected));
$('reset-view').addEventListener('click', resetView);
$('defl-scale').addEventListener('change', () => section($('net3d-bar'), () => setDeflectionScale(Number($('defl-scale').value))));

let resizeTimer = null;
window.addEventListener('resize', () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => {
    if (!state.result) return;
    if (state.result.net && state.result.net.nodes_m) section($('front-bar'), () => drawFront($('front'), $('front-bar'), state.result.net));
    section($('heat-bar'), drawHeatSelected);
    resizePlots();
  }, 150);
});

// ---- start ----------------------------------------------------------------------------------

async function start() {
  await loadExamples();
  loadRecent();
  const m = /^#job=(.+)$/.exec(location.hash);
  if (m) openJob(decodeURIComponent(m[1]));
  if (!editor.value && state.examples.length) setDesign(structuredClone(state.examples[0].design));
  initSweep({ design: () => state.design, openJob });
  document.body.dataset.ready = '1';
}
start();

