// heatmap.js — the snow cross-section as a heat map: one of the snow fields of the result
// (indexed [i2][i3], ground first) over x2 (across) and x3 (normal to the slope).

import { frame } from './canvas2d.js';
import { colour, colourBar, css, fitCanvas, range, uniform } from './util.js';

/** The selectable fields: key in result.snow, label, unit. */
export const FIELDS = [
  ['displacement_m', 'Displacement', 'm'],
  ['velocity_m_s', 'Down-slope velocity', 'm/s'],
  ['bond_fraction', 'Bond fraction', '–'],
];

/** Cell edges from cell centres: midpoints inside, half a spacing outside. */
function edges(c) {
  if (c.length === 1) return [c[0] - 0.5, c[0] + 0.5];
  const e = [c[0] - (c[1] - c[0]) / 2];
  for (let i = 0; i + 1 < c.length; i++) e.push((c[i] + c[i + 1]) / 2);
  e.push(c[c.length - 1] + (c[c.length - 1] - c[c.length - 2]) / 2);
  return e;
}

/** Draw snow[key] into canvas; the colour bar goes into bar. */
export function drawHeat(canvas, bar, snow, key) {
  const [, label, unit] = FIELDS.find((f) => f[0] === key) || FIELDS[0];
  const grid = snow[key] || [];
  const e2 = edges(snow.x2_m);
  const e3 = edges(snow.x3_m);
  const values = grid.flat();
  const [lo, hi] = range(values);
  const same = uniform(values);
  const { ctx, w, h } = fitCanvas(canvas, 220);
  // x3 is exaggerated: the pack is far thinner than it is wide.
  const m = frame(ctx, w, h, [e2[0], e2[e2.length - 1]], [e3[0], e3[e3.length - 1]], 'x2 [m] (across the slope)', 'x3 [m]');
  for (let i = 0; i < grid.length; i++) {
    for (let j = 0; j < grid[i].length; j++) {
      ctx.fillStyle = css(colour(same ? 0.5 : (grid[i][j] - lo) / (hi - lo)));
      const x = m.X(e2[i]);
      const y = m.Y(e3[j + 1]);
      ctx.fillRect(Math.floor(x), Math.floor(y), Math.ceil(m.X(e2[i + 1]) - x) + 1, Math.ceil(m.Y(e3[j]) - y) + 1);
    }
  }
  ctx.strokeStyle = '#5b6473';
  ctx.strokeRect(m.left, m.top, m.right - m.left, m.bottom - m.top);
  colourBar(bar, lo, hi, unit, label, same);
}
