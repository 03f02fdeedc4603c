// Range profile panel: amplitude in dB over range, the detector's threshold
// and its detections.
import { axes } from './plot.js';

export class ProfilePanel {
  constructor(canvas, info) {
    this.canvas = canvas; this.ctx = canvas.getContext('2d'); this.info = info;
    this.frame = null; this.maxRange = null; this.yr = [-10, 70]; this.draws = 0;
  }
  update(frame, maxRangeM) { this.frame = frame; if (maxRangeM) this.maxRange = maxRangeM; }
  draw() {
    const f = this.frame; if (!f) return;
    const ctx = this.ctx, W = this.canvas.width, H = this.canvas.height;
    ctx.clearRect(0, 0, W, H);
    const n = f.profile_db.length;
    const rAt = i => f.range_start_m + i * f.range_bin_m;
    const xmax = Math.max(rAt(n - 1), 1e-3);
    const peak = Math.max(...f.profile_db);
    // Autoscale the top with hysteresis so the axis does not jump every frame.
    const top = Math.max(40, Math.ceil((peak + 8) / 10) * 10);
    if (top > this.yr[1] || top < this.yr[1] - 20) this.yr = [-10, top];
    const box = { x0: 42, y0: 8, x1: W - 8, y1: H - 30 };
    const { sx, sy } = axes(ctx, box, [0, xmax], this.yr, 'range (m)', 'dB');
    ctx.save();
    ctx.beginPath(); ctx.rect(box.x0, box.y0, box.x1 - box.x0, box.y1 - box.y0); ctx.clip();
    if (this.maxRange && this.maxRange < xmax) {
      ctx.fillStyle = 'rgba(255,255,255,0.04)';
      ctx.fillRect(sx(this.maxRange), box.y0, box.x1 - sx(this.maxRange), box.y1 - box.y0);
    }
    // threshold
    ctx.strokeStyle = '#ffb347'; ctx.lineWidth = 1.5; ctx.setLineDash([5, 3]);
    ctx.beginPath(); let pen = false;
    f.threshold_db.forEach((v, i) => {
      if (v === null) { pen = false; return; }
      const x = sx(rAt(i)), y = sy(v);
      if (pen) ctx.lineTo(x, y); else { ctx.moveTo(x, y); pen = true; }
    });
    ctx.stroke(); ctx.setLineDash([]);
    // profile
    ctx.strokeStyle = '#7fd4ff'; ctx.lineWidth = 1.5; ctx.beginPath();
    f.profile_db.forEach((v, i) => { const x = sx(rAt(i)), y = sy(v); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.stroke();
    // detections
    ctx.fillStyle = '#ff4d6d';
    for (const d of f.detections) { ctx.beginPath(); ctx.arc(sx(d.range_m), sy(d.db), 4, 0, 2 * Math.PI); ctx.fill(); }
    ctx.restore();
    const strongest = f.detections.length ? f.detections.reduce((a, b) => (b.db > a.db ? b : a)) : null;
    this.info.textContent = `seq ${f.seq} · t ${f.t_s.toFixed(2)} s · ${f.detections.length} detections` +
      (strongest ? ` · strongest ${strongest.range_m.toFixed(2)} m` : '');
    this.canvas.dataset.seq = f.seq; this.canvas.dataset.draws = ++this.draws;
    this.canvas.dataset.detections = f.detections.length;
  }
}
