// plots.js — the time histories of a result with uPlot: force on the structure and the
// largest deflection of the net, both against time in hours.

import uPlot from './vendor/uplot/uPlot.esm.js';

const plots = [];

function plot(container, title, t, y, label, stroke) {
  const width = Math.max(260, container.clientWidth);
  const opts = {
    title,
    width,
    height: 200,
    scales: { x: { time: false } },
    axes: [
      { label: 'time [h]', stroke: '#2b303a', grid: { stroke: '#e3e7ee' } },
      { label, stroke: '#2b303a', grid: { stroke: '#e3e7ee' }, size: 60 },
    ],
    series: [{ label: 't [h]' }, { label, stroke, width: 2, fill: `${stroke}22` }],
    legend: { show: true },
  };
  const u = new uPlot(opts, [t, y], container);
  plots.push({ u, container });
}

/** Replace the plots in the two containers with those of result.history. */
export function drawHistory(forceBox, deflBox, history) {
  for (const p of plots.splice(0)) p.u.destroy();
  forceBox.replaceChildren();
  deflBox.replaceChildren();
  if (!history || !Array.isArray(history.time_s) || !history.time_s.length) {
    forceBox.textContent = 'No history in this result.';
    return;
  }
  const t = history.time_s.map((s) => s / 3600);
  plot(forceBox, 'Force on the structure', t, history.structure_force_n.map((f) => f / 1000), 'force [kN]', '#1f5fbf');
  plot(deflBox, 'Largest deflection of the net', t, history.max_deflection_m, 'deflection [m]', '#b5480c');
}

/** Follow the containers' widths (phone rotation, window resize). */
export function resizePlots() {
  for (const p of plots) p.u.setSize({ width: Math.max(260, p.container.clientWidth), height: 200 });
}
