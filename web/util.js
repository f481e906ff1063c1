// util.js — small helpers shared by the page's modules: JSON Pointers (RFC 6901), number
// formatting, the colour map and colour bars, DOM shortcuts.

/** Split a JSON Pointer into its unescaped tokens ("" -> []). */
export function pointerTokens(ptr) {
  if (!ptr) return [];
  return ptr.split('/').slice(1).map((t) => t.replace(/~1/g, '/').replace(/~0/g, '~'));
}

export function pointerGet(obj, ptr) {
  let cur = obj;
  for (const t of pointerTokens(ptr)) {
    if (cur === null || typeof cur !== 'object') return undefined;
    cur = cur[t];
  }
  return cur;
}

/**
 * Set the value at ptr, creating objects on the way. undefined deletes the key, so that an
 * emptied field becomes a missing key the validator names.
 */
export function pointerSet(obj, ptr, value) {
  const tokens = pointerTokens(ptr);
  let cur = obj;
  for (let i = 0; i < tokens.length - 1; i++) {
    const t = tokens[i];
    if (cur[t] === null || typeof cur[t] !== 'object') cur[t] = /^\d+$/.test(tokens[i + 1]) ? [] : {};
    cur = cur[t];
  }
  const last = tokens[tokens.length - 1];
  if (value === undefined) {
    if (Array.isArray(cur)) cur.splice(Number(last), 1);
    else delete cur[last];
  } else {
    cur[last] = value;
  }
}

/** Number with a fixed count of significant digits, without exponent for everyday sizes. */
export function fmt(v, digits = 3) {
  if (v === null || v === undefined) return '—';
  if (typeof v !== 'number') return String(v);
  if (!Number.isFinite(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e7)) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}

/** kN with two decimals: how forces appear in the tables. */
export const kN = (n) => (n / 1000).toFixed(2);

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

// Viridis, sampled at 9 stops: perceptually even and readable for colour-blind viewers.
const VIRIDIS = [
  [68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
  [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37],
];

/** Colour of t in [0, 1] as [r, g, b] bytes. */
export function colour(t) {
  if (!Number.isFinite(t)) t = 0;
  t = Math.min(1, Math.max(0, t));
  const x = t * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  const f = x - i;
  return VIRIDIS[i].map((c, k) => Math.round(c + f * (VIRIDIS[i + 1][k] - c)));
}

export const css = (rgb) => `rgb(${rgb[0]}, ${rgb[1]}, ${rgb[2]})`;

/** Range [min, max] of an array of numbers (a degenerate range is widened). */
export function range(values) {
  const r = rawRange(values);
  const [lo, hi] = r;
  if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) return [lo, lo + Math.max(1e-12, Math.abs(lo) * 1e-6)];
  return r;
}

/** True when every finite value is the same (within round-off). */
export function uniform(values) {
  const [lo, hi] = rawRange(values);
  return hi - lo < 1e-12 * Math.max(1, Math.abs(hi));
}

function rawRange(values) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    if (!Number.isFinite(v)) continue;
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  if (lo === Infinity) return [0, 1];
  return [lo, hi];
}

/** Fill a colour-bar element: a gradient strip with its end labels and unit. */
export function colourBar(container, lo, hi, unit, label, same = false) {
  container.replaceChildren();
  if (same) {
    container.append(el('span', { class: 'cb-label', text: `${label} [${unit}]` }),
      el('span', { class: 'cb-swatch', style: `background: ${css(colour(0.5))}` }),
      el('span', { text: `uniform: ${fmt(lo)}` }));
    return;
  }
  const stops = [];
  for (let i = 0; i <= 8; i++) stops.push(`${css(colour(i / 8))} ${i * 12.5}%`);
  container.append(
    el('span', { class: 'cb-label', text: `${label} [${unit}]` }),
    el('span', { class: 'cb-end', text: fmt(lo) }),
    el('span', { class: 'cb-strip', style: `background: linear-gradient(to right, ${stops.join(', ')})`, role: 'img', 'aria-label': `colour scale from ${fmt(lo)} to ${fmt(hi)} ${unit}` }),
    el('span', { class: 'cb-end', text: fmt(hi) }),
  );
}

/** Size a canvas's backing store to its CSS box and the device pixel ratio. */
export function fitCanvas(canvas, cssHeight) {
  const w = Math.max(200, canvas.parentElement.clientWidth);
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = `${w}px`;
  canvas.style.height = `${cssHeight}px`;
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(cssHeight * dpr);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, w, h: cssHeight };
}

/** End 1 of wire k at p: on a periodic row a wire across the seam ends at its node's image. */
export function imageOf(net, k, p) {
  const wrap = net.wire_wrap ? net.wire_wrap[k] : 0;
  return wrap ? [p[0], p[1] + wrap * net.period_m, p[2]] : p;
}
