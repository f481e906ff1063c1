// tables.js — the result's numbers as tables: summary, reactions at the fixed points, pole
// forces, the five most loaded wires, the classic comparison and the numerics.

import { el, fmt, kN } from './util.js';

function table(caption, head, rows, attrs = {}) {
  if (!rows.length) rows = [el('tr', { class: 'empty' }, el('td', { colspan: head.length, class: 'note', text: 'none' }))];
  return el('div', { class: 'scroll' }, el('table', attrs,
    el('caption', { text: caption }),
    el('thead', {}, el('tr', {}, head.map((h) => el('th', { scope: 'col', text: h })))),
    el('tbody', {}, rows)));
}

/** A number cell that keeps the exact value (in N, m, …) beside the rounded text. */
const num = (text, value) => el('td', { class: 'num', 'data-value': value, text });

// "± 1.2 %": a headline figure's estimated relative error (numerics.error_estimate, from
// the run's companion solve at twice the cell size), '' when the run has none.
function estimated(r, key) {
  const e = ((r.numerics || {}).error_estimate || {})[key];
  if (!e || typeof e.relative !== 'number') return '';
  return ` ± ${fmt(100 * e.relative, 2)} %`;
}

export function summary(r) {
  const s = r.summary || {};
  const c = s.classic || {};
  const items = [
    ['Force on the structure', `${kN(s.structure_force_n)} kN${estimated(r, 'structure_force_n')}`],
    ['Force per metre', `${kN(s.force_per_metre_n_m)} kN/m`],
    ['Classic S′N', c.force_per_metre_n_m !== undefined ? `${kN(c.force_per_metre_n_m)} kN/m` : '—'],
    ['Largest wire tension', `${kN(s.max_wire_tension_n)} kN${estimated(r, 'max_wire_tension_n')}`],
    ['Largest utilisation', fmt(s.max_utilisation)],
    ['Largest deflection', `${fmt(s.max_deflection_m)} m${estimated(r, 'max_deflection_m')}`],
    ['Smallest bond fraction', fmt(s.min_bond_fraction)],
    ['Balance error', r.balance ? fmt(r.balance.relative_error, 2) : '—'],
  ];
  if (s.max_anchor_force_n !== undefined) items.splice(4, 0, ['Largest anchor force', `${kN(s.max_anchor_force_n)} kN${estimated(r, 'max_anchor_force_n')}`]);
  if (s.max_pole_force_n !== undefined) items.splice(5, 0, ['Largest pole force', `${kN(s.max_pole_force_n)} kN${estimated(r, 'max_pole_force_n')}`]);
  return el('dl', { class: 'cards' }, items.map(([k, v]) => el('div', { class: k === 'Largest utilisation' && s.max_utilisation > 1 ? 'card over' : 'card' }, el('dt', { text: k }), el('dd', { text: v }))));
}

export function reactions(r) {
  const rows = (r.fixed_points || []).map((p) => {
    const [f1, f2, f3] = p.force_n;
    return el('tr', { 'data-node': p.node },
      el('td', { class: 'num', 'data-value': p.node, text: p.node }),
      p.position_m.map((x) => num(fmt(x, 4), x)),
      num(kN(f1), f1), num(kN(f2), f2), num(kN(f3), f3),
      num(kN(Math.hypot(f1, f2, f3)), Math.hypot(f1, f2, f3)));
  });
  return table('Reactions at the fixed points', ['node', 'x1 [m]', 'x2 [m]', 'x3 [m]', 'F1 [kN]', 'F2 [kN]', 'F3 [kN]', '|F| [kN]'], rows, { id: 'reactions' });
}

export function poles(r) {
  const rows = (r.poles || []).map((p, i) => el('tr', {},
    el('td', { text: i + 1 }), num(fmt(p.x2_m, 4), p.x2_m), num(kN(p.force_n), p.force_n),
    num(fmt(p.line_of_action_m, 3), p.line_of_action_m)));
  return table('Poles: snow force and its line of action (height above ground)', ['pole', 'x2 [m]', 'force [kN]', 'line of action [m]'], rows, { id: 'poles-table' });
}

/** The five most loaded wires by key ("tension_n" or "utilisation"); over 1 is marked. */
export function wires(r, key) {
  const n = r.net || {};
  const v = n[key] || [];
  const order = v.map((t, i) => i).sort((a, b) => v[b] - v[a]).slice(0, 5);
  const rows = order.map((i) => {
    const u = n.utilisation[i];
    const over = u > 1;
    return el('tr', { class: over ? 'over' : null },
      el('td', { text: i }), el('td', { text: n.wire_kind[i] }),
      el('td', { text: n.wires[i].join('–') }),
      num(kN(n.tension_n[i]), n.tension_n[i]),
      el('td', { class: 'num', 'data-value': u }, fmt(u), over ? el('span', { class: 'badge', text: ' over capacity' }) : null));
  });
  const what = key === 'utilisation' ? 'utilisations' : 'tensions';
  return table(`The five largest wire ${what}`, ['wire', 'kind', 'nodes', 'tension [kN]', 'utilisation'], rows, { id: `wires-${key}` });
}

export function classic(r) {
  const s = r.summary || {};
  const c = s.classic;
  if (!c) return el('p', { text: 'No classic comparison in this result.' });
  return el('div', {},
    table(`avanet against the classic method (${c.method})`, ['', 'force per metre [kN/m]'], [
      el('tr', {}, el('th', { scope: 'row', text: 'avanet' }), num(kN(s.force_per_metre_n_m), s.force_per_metre_n_m)),
      el('tr', {}, el('th', { scope: 'row', text: 'S′N = ρ g Hv² / 2 · K N' }), num(kN(c.force_per_metre_n_m), c.force_per_metre_n_m)),
      el('tr', {}, el('th', { scope: 'row', text: 'ratio avanet / S′N' }), num(fmt(c.ratio), c.ratio)),
    ], { id: 'classic-table' }),
    el('p', { class: 'note', text: `creep factor K = ${fmt(c.creep_factor_k)}, glide factor N = ${fmt(c.glide_factor_n)}` }));
}

// The result names its preset; `preset` (what this browser remembered) is for results
// written before it did.
export function numerics(r, preset) {
  const n = r.numerics || {};
  const kv = [
    ['accuracy preset', n.accuracy || preset || '—'],
    ['cells (x2 × x3)', Array.isArray(n.cells) ? n.cells.join(' × ') : fmt(n.cells)],
    ['faces', fmt(n.faces, 6)],
    ['quadrature (θ × μ)', Array.isArray(n.quadrature) ? n.quadrature.join(' × ') : '—'],
    ['time step', `${fmt(n.time_step_s)} s`],
    ['steps', fmt(n.steps, 6)],
    ['iterations', fmt(n.iterations, 6)],
    ['largest residual', fmt(n.max_residual, 2)],
    ['wall time', `${fmt(n.wall_s)} s`],
    ['error estimate', n.error_estimate ? `companion at ${fmt(n.error_estimate.companion_cell_m)} m, ${fmt(n.error_estimate.companion_s)} s` : 'off'],
    ['solver', r.solver],
  ];
  const b = r.balance;
  if (b) kv.push(['balance: driving / held', `${kN(b.driving_n)} / ${kN(b.held_n)} kN (error ${fmt(b.relative_error, 2)})`]);
  const effects = (r.effects || []).map((e) => el('tr', {}, el('td', { text: e.name }), num(fmt(e.time_s), e.time_s)));
  return el('div', { class: 'two' },
    table('Numerics', ['quantity', 'value'], kv.map(([k, v]) => el('tr', {}, el('th', { scope: 'row', text: k }), el('td', { text: v })))),
    table('Effects that ran', ['effect', 'time [s]'], effects));
}
