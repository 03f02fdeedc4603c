// Waterfall panel: one row per measurement (range across, time down, newest
// at the top), every row drawn, scrolled once per message.
import { LUT } from './colormap.js';
import { axes } from './plot.js';

export class WaterfallPanel {
  constructor(canvas) {
    this.canvas = canvas; this.ctx = canvas.getContext('2d');
    this.buf = document.createElement('canvas'); this.bctx = this.buf.getContext('2d');
    this.bins = 0; this.rows = 0; this.pending = []; this.rangeMax = 1; this.rowsTotal = 0;
    this.buf.height = 768;  // 3 s at 256 frames/s
  }
  add(frame) {
    if (!frame.n_rows) return;
    const raw = atob(frame.rows);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    this.pending.push({ bins: frame.row_bins, n: frame.n_rows, bytes });
    this.rangeMax = frame.range_start_m + (frame.row_bins - 1) * frame.range_bin_m;
  }
  flush() {
    for (const p of this.pending) {
      if (p.bins !== this.bins) {  // new configuration: start afresh
        this.bins = p.bins; this.buf.width = p.bins;
        this.bctx.fillStyle = '#0d0f12'; this.bctx.fillRect(0, 0, this.buf.width, this.buf.height);
      }
      const n = Math.min(p.n, this.buf.height);
      // scroll down by n rows, then paint the new rows at the top (newest first)
      this.bctx.drawImage(this.buf, 0, 0, this.bins, this.buf.height - n, 0, n, this.bins, this.buf.height - n);
      const img = this.bctx.createImageData(this.bins, n);
      for (let r = 0; r < n; r++) {
        const src = (p.n - 1 - r) * p.bins;  // newest row of the batch at the top
        for (let b = 0; b < p.bins; b++) img.data.set(LUT.subarray(p.bytes[src + b] * 4, p.bytes[src + b] * 4 + 4), (r * p.bins + b) * 4);
      }
      this.bctx.putImageData(img, 0, 0);
      this.rowsTotal += p.n;
    }
    this.pending = [];
  }
  draw() {
    this.flush();
    const ctx = this.ctx, W = this.canvas.width, H = this.canvas.height;
    ctx.clearRect(0, 0, W, H);
    const box = { x0: 42, y0: 8, x1: W - 8, y1: H - 30 };
    if (this.bins) {
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(this.buf, 0, 0, this.bins, this.buf.height, box.x0, box.y0, box.x1 - box.x0, box.y1 - box.y0);
    }
    axes(ctx, box, [0, this.rangeMax], [-this.buf.height, 0], 'range (m)', 'measurements ago');
    this.canvas.dataset.rows = this.rowsTotal;
  }
}
