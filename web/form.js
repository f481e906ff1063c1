// form.js — the form for a design's common fields, bound to the design object by JSON
// Pointers (each input's data-pointer), and the placing of validation errors next to the
// field they name.

import { el, pointerGet, pointerSet } from './util.js';

const LAYER_FIELDS = [
  ['thickness_m', 'Thickness', 'm'],
  ['density_kg_m3', 'Density', 'kg/m³'],
  ['coordination', 'Coordination', '–'],
  ['grain_diameter_m', 'Grain diameter', 'm'],
];
const POLE_FIELDS = [
  ['x2_m', 'Position x2', 'm'],
  ['width_m', 'Width', 'm'],
  ['height_m', 'Height', 'm'],
];

let uid = 0;

/** One labelled number input bound to ptr, with its error slot. */
function numberField(ptr, label, unit) {
  const id = `f${++uid}`;
  return el('div', { class: 'field' },
    el('label', { for: id }, `${label} `, el('span', { class: 'unit', text: `[${unit}]` })),
    el('input', { id, type: 'number', step: 'any', 'data-pointer': ptr, 'data-type': 'number', 'aria-describedby': `${id}-err` }),
    el('span', { class: 'field-error', id: `${id}-err`, 'aria-live': 'polite' }));
}

/** A list row (layer or pole) with its fields and a remove button. */
function listRow(base, index, fields, what, onRemove) {
  const ptr = `${base}/${index}`;
  return el('fieldset', { class: 'row-item', 'data-pointer': ptr },
    el('legend', { text: `${what} ${index + 1}` }),
    el('div', { class: 'row-fields' }, fields.map(([k, label, unit]) => numberField(`${ptr}/${k}`, label, unit))),
    el('button', { type: 'button', class: 'small', 'aria-label': `Remove ${what.toLowerCase()} ${index + 1}`, onclick: () => onRemove(index) }, 'Remove'),
    el('span', { class: 'field-error', 'aria-live': 'polite' }));
}

/**
 * Bind the form under root to a design. onChange(design) is called after every user edit;
 * setDesign() refreshes the inputs from a design changed elsewhere (the JSON editor).
 */
export function createForm(root, onChange) {
  let design = {};
  const layers = root.querySelector('#layers');
  const poles = root.querySelector('#poles');
  const layout = root.querySelector('#net-layout');

  function renderLists() {
    const ls = pointerGet(design, '/snowpack/layers');
    const ps = pointerGet(design, '/structure/poles');
    const nl = Array.isArray(ls) ? ls.length : 0;
    const np = Array.isArray(ps) ? ps.length : 0;
    if (layers.children.length !== nl) {
      layers.replaceChildren(...Array.from({ length: nl }, (_, i) => listRow('/snowpack/layers', i, LAYER_FIELDS, 'Layer', removeLayer)));
    }
    if (poles.children.length !== np) {
      poles.replaceChildren(...Array.from({ length: np }, (_, i) => listRow('/structure/poles', i, POLE_FIELDS, 'Pole', removePole)));
    }
  }

  function fill() {
    renderLists();
    for (const input of root.querySelectorAll('[data-pointer][data-type]')) {
      if (input === document.activeElement) continue;
      const v = pointerGet(design, input.dataset.pointer);
      input.value = v === undefined || v === null ? '' : String(v);
    }
    const net = pointerGet(design, '/structure/net');
    layout.value = !net ? 'none' : net.panels ? 'panels' : 'row';
  }

  function changed() {
    onChange(design);
  }

  function removeLayer(i) {
    design.snowpack.layers.splice(i, 1);
    layers.replaceChildren();
    fill();
    changed();
  }
  function removePole(i) {
    design.structure.poles.splice(i, 1);
    poles.replaceChildren();
    fill();
    changed();
  }

  root.querySelector('#add-layer').addEventListener('click', () => {
    const ls = pointerGet(design, '/snowpack/layers');
    const last = Array.isArray(ls) && ls.length ? ls[ls.length - 1] : null;
    const layer = last ? structuredClone(last) : {
      thickness_m: 0.5, density_kg_m3: 300, coordination: 3.5, grain_diameter_m: 0.002,
      ice: { young_pa: 9.0e9, viscosity_pa_s: 1.0e11, exponent: 1.0, failure_stress_pa: 2.0e5 },
      fabric: { phi_density: 'uniform' },
    };
    pointerSet(design, `/snowpack/layers/${Array.isArray(ls) ? ls.length : 0}`, layer);
    fill();
    changed();
  });
  root.querySelector('#add-pole').addEventListener('click', () => {
    const ps = pointerGet(design, '/structure/poles');
    const last = Array.isArray(ps) && ps.length ? ps[ps.length - 1] : null;
    const pole = last ? { ...last, x2_m: last.x2_m + 4 } : { x2_m: 2, width_m: 0.15, height_m: 2.5 };
    pointerSet(design, `/structure/poles/${Array.isArray(ps) ? ps.length : 0}`, pole);
    fill();
    changed();
  });

  layout.addEventListener('change', () => {
    const net = pointerGet(design, '/structure/net');
    if (layout.value === 'none') {
      pointerSet(design, '/structure/net', undefined);
    } else if (layout.value === 'row') {
      const n = net || { mesh_m: 0.25, sag_m: 0.3, contact_size_m: 0.08,
        wire: { young_pa: 1.6e11, area_m2: 2.0e-5, breaking_load_n: 3.0e4 },
        perimeter: { young_pa: 1.6e11, area_m2: 1.2e-4, breaking_load_n: 2.0e5 } };
      delete n.panels;
      n.layout = 'row';
      pointerSet(design, '/structure/net', n);
    } else {
      const w = pointerGet(design, '/snowpack/width_m') || 10;
      const n = net || { mesh_m: 0.25, sag_m: 0.3, contact_size_m: 0.08 };
      delete n.layout;
      // One triangle as a starting point; panels are edited in the JSON editor.
      n.panels = n.panels || [{ vertices: [[0.25 * w, 0], [0.75 * w, 0], [0.5 * w, 2]] }];
      pointerSet(design, '/structure/net', n);
    }
    fill();
    changed();
  });

  root.addEventListener('input', (ev) => {
    const input = ev.target;
    if (!input.dataset || !input.dataset.pointer || !input.dataset.type) return;
    let v = input.value;
    if (input.dataset.type === 'number') v = v.trim() === '' ? undefined : Number(v);
    else if (v === '') v = undefined;
    pointerSet(design, input.dataset.pointer, v);
    changed();
  });
  // Selects fire "change" (and "input"); the handler above covers both.

  return {
    setDesign(d) {
      design = d && typeof d === 'object' ? d : {};
      fill();
    },
    /**
     * Show each error at the input its path names, or at the nearest enclosing list row or
     * section. Returns the errors no field could take.
     */
    showErrors(errors) {
      for (const e of root.querySelectorAll('.field-error')) e.textContent = '';
      for (const i of root.querySelectorAll('[aria-invalid]')) i.removeAttribute('aria-invalid');
      const rest = [];
      for (const err of errors) {
        let target = null;
        let p = err.path || '';
        while (p && !target) {
          target = root.querySelector(`[data-pointer="${CSS.escape(p)}"]`);
          if (!target) p = p.slice(0, p.lastIndexOf('/'));
        }
        if (!target) {
          rest.push(err);
          continue;
        }
        const slot = target.matches('input, select, textarea')
          ? target.parentElement.querySelector(':scope > .field-error')
          : target.querySelector(':scope > .field-error');
        if (!slot) {
          rest.push(err);
          continue;
        }
        if (target.matches('input, select, textarea')) target.setAttribute('aria-invalid', 'true');
        const exact = p === err.path ? '' : `${err.path.slice(p.length + 1)}: `;
        slot.textContent = slot.textContent ? `${slot.textContent}; ${exact}${err.message}` : `${exact}${err.message}`;
        slot.dataset.path = err.path;
      }
      return rest;
    },
  };
}
