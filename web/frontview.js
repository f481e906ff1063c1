// frontview.js — the net seen from down the slope (x2 across, x3 up), each wire coloured by
// the deflection of its ends from the initial shape.

import { frame } from './canvas2d.js';
import { colour, colourBar, css, fitCanvas, imageOf, range, uniform } from './util.js';

function deflection(net) {
  const init = net.initial_nodes_m || net.nodes_m;
  return net.nodes_m.map((p, i) => Math.hypot(p[0] - init[i][0], p[1] - init[i][1], p[2] - init[i][2]));
}

/** Draw result.net into canvas; the colour bar (deflection in m) goes into bar. */
export function drawFront(canvas, bar, net) {
  const d = deflection(net);
  const [dlo, dhi] = range(d);
  const same = uniform(d);
  const [x2lo, x2hi] = range(net.nodes_m.map((p) => p[1]));
  const [x3lo, x3hi] = range(net.nodes_m.map((p) => p[2]).concat([0]));
  const w = Math.max(200, canvas.parentElement.clientWidth);
  // Keep the aspect ratio true so the net's shape reads right.
  const aspect = (x3hi - x3lo) / (x2hi - x2lo);
  const h = Math.round(Math.min(420, Math.max(160, (w - 64) * aspect + 48)));
  const g = fitCanvas(canvas, h);
  const padx = 0.03 * (x2hi - x2lo);
  const pady = 0.05 * (x3hi - x3lo);
  const m = frame(g.ctx, g.w, g.h, [x2lo - padx, x2hi + padx], [x3lo - pady, x3hi + pady], 'x2 [m] (across the slope)', 'x3 [m]');
  g.ctx.lineWidth = 2;
  net.wires.forEach(([a, b], k) => {
    const pa = net.nodes_m[a];
    const pb = imageOf(net, k, net.nodes_m[b]);
    g.ctx.strokeStyle = css(colour(same ? 0.5 : ((d[a] + d[b]) / 2 - dlo) / (dhi - dlo)));
    g.ctx.beginPath();
    g.ctx.moveTo(m.X(pa[1]), m.Y(pa[2]));
    g.ctx.lineTo(m.X(pb[1]), m.Y(pb[2]));
    g.ctx.stroke();
  });
  g.ctx.fillStyle = '#d62728';
  for (const i of net.fixed || []) {
    const p = net.nodes_m[i];
    g.ctx.beginPath();
    g.ctx.arc(m.X(p[1]), m.Y(p[2]), 4, 0, 2 * Math.PI);
    g.ctx.fill();
  }
  colourBar(bar, dlo, dhi, 'm', 'Deflection', same);
}
