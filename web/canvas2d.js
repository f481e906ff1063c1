// canvas2d.js — plane plots on a 2-D canvas: a frame with ticked, labelled axes mapping a
// data box onto the canvas (used by the front view and the heat maps).

import { fmt } from './util.js';

const PAD = { l: 52, r: 12, t: 10, b: 38 };

function ticks(lo, hi, n) {
  const step0 = (hi - lo) / n;
  const mag = 10 ** Math.floor(Math.log10(step0));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= step0) || step0;
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) out.push(Number(v.toPrecision(10)));
  return out;
}

/**
 * Draw the frame and axes for data box [x0, x1] x [y0, y1] on ctx (CSS size w x h) and
 * return the mapping { X(x), Y(y), left, top, right, bottom }.
 */
export function frame(ctx, w, h, [x0, x1], [y0, y1], xlabel, ylabel) {
  const left = PAD.l;
  const right = w - PAD.r;
  const top = PAD.t;
  const bottom = h - PAD.b;
  const X = (x) => left + ((x - x0) / (x1 - x0)) * (right - left);
  const Y = (y) => bottom - ((y - y0) / (y1 - y0)) * (bottom - top);
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, w, h);
  ctx.strokeStyle = '#5b6473';
  ctx.lineWidth = 1;
  ctx.strokeRect(left, top, right - left, bottom - top);
  ctx.fillStyle = '#2b303a';
  ctx.font = '12px "DejaVu Sans", sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  for (const t of ticks(x0, x1, Math.max(2, Math.floor((right - left) / 70)))) {
    ctx.fillText(fmt(t), X(t), bottom + 4);
    ctx.beginPath();
    ctx.moveTo(X(t), bottom);
    ctx.lineTo(X(t), bottom + 3);
    ctx.stroke();
  }
  ctx.fillText(xlabel, (left + right) / 2, bottom + 20);
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  for (const t of ticks(y0, y1, Math.max(2, Math.floor((bottom - top) / 40)))) {
    ctx.fillText(fmt(t), left - 5, Y(t));
  }
  ctx.save();
  ctx.translate(12, (top + bottom) / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textAlign = 'center';
  ctx.fillText(ylabel, 0, 0);
  ctx.restore();
  return { X, Y, left, top, right, bottom };
}
