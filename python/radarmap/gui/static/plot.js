// Canvas helpers: nice ticks and axes.
export function ticks(lo, hi, n = 6) {
  const span = hi - lo;
  if (!(span > 0)) return [lo];
  const raw = span / n, mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 2.5, 5, 10].map(s => s * mag).find(s => span / s <= n) || 10 * mag;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) out.push(+v.toFixed(10));
  return out;
}

export function axes(ctx, box, xr, yr, xlabel, ylabel) {
  const { x0, y0, x1, y1 } = box;
  ctx.save();
  ctx.font = '11px system-ui, sans-serif';
  ctx.strokeStyle = '#2c333d'; ctx.fillStyle = '#8a94a3'; ctx.lineWidth = 1;
  const sx = v => x0 + (v - xr[0]) / (xr[1] - xr[0]) * (x1 - x0);
  const sy = v => y1 - (v - yr[0]) / (yr[1] - yr[0]) * (y1 - y0);
  ctx.textAlign = 'center'; ctx.textBaseline = 'top';
  for (const t of ticks(xr[0], xr[1], 8)) {
    const x = Math.round(sx(t)) + 0.5;
    ctx.beginPath(); ctx.moveTo(x, y0); ctx.lineTo(x, y1); ctx.stroke();
    ctx.fillText(`${t}`, x, y1 + 3);
  }
  ctx.textAlign = 'right'; ctx.textBaseline = 'middle';
  for (const t of ticks(yr[0], yr[1], 5)) {
    const y = Math.round(sy(t)) + 0.5;
    ctx.beginPath(); ctx.moveTo(x0, y); ctx.lineTo(x1, y); ctx.stroke();
    ctx.fillText(`${t}`, x0 - 4, y);
  }
  ctx.textAlign = 'center'; ctx.textBaseline = 'bottom';
  ctx.fillText(xlabel, (x0 + x1) / 2, ctx.canvas.height - 1);
  ctx.save(); ctx.translate(11, (y0 + y1) / 2); ctx.rotate(-Math.PI / 2); ctx.textBaseline = 'middle';
  ctx.fillText(ylabel, 0, 0); ctx.restore();
  ctx.strokeStyle = '#4a5360'; ctx.strokeRect(x0 + 0.5, y0 + 0.5, x1 - x0, y1 - y0);
  ctx.restore();
  return { sx, sy };
}
