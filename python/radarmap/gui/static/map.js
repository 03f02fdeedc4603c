// Map panel: the occupancy map image (sent by the backend about once a second),
// the trajectory, the robot, the beam sector and, on demand, the last laser scan.
import { ticks } from './plot.js';

export class MapPanel {
  constructor(canvas, info) {
    this.canvas = canvas; this.ctx = canvas.getContext('2d'); this.info = info;
    this.img = null; this.extent = null; this.traj = []; this.laser = null; this.frame = null;
    this.showLaser = false; this.showBeam = true; this.follow = false; this.view = null; this.maps = 0;
  }
  setMap(msg) {
    const img = new Image();
    img.onload = () => { this.img = img; this.extent = msg.extent_m; this.dirty = true; };
    img.src = `data:image/png;base64,${msg.png}`;
    this.maps++;
    const [h, w] = msg.shape;
    // "two-pass": the map `radarmap map` makes of the stream so far (redrawn in the background);
    // "first-pass": the first pass as the looks came, shown until the first two-pass map is ready.
    const form = msg.form && msg.form !== 'live' ? ` · ${msg.form}` : '';
    this.info.textContent = `${w}×${h} cells of ${(msg.resolution_m * 100).toFixed(0)} cm · ${msg.known_cells} known${form}`;
    this.canvas.dataset.maps = this.maps; this.canvas.dataset.knownCells = msg.known_cells;
  }
  setOverlay(msg) { this.traj = msg.trajectory || this.traj; if (msg.laser) this.laser = msg.laser; }
  setFrame(f) { this.frame = f; }
  bounds() {
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    const add = (x, y) => { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); };
    if (this.extent) { add(this.extent[0], this.extent[2]); add(this.extent[1], this.extent[3]); }
    for (const [x, y] of this.traj) add(x, y);
    if (this.frame) add(this.frame.pose.x_m, this.frame.pose.y_m);
    if (this.showLaser && this.laser) for (const [x, y] of this.laser) add(x, y);
    if (!Number.isFinite(x0)) return [-5, 5, -5, 5];
    if (this.follow && this.frame) {
      const { x_m, y_m } = this.frame.pose; return [x_m - 6, x_m + 6, y_m - 6, y_m + 6];
    }
    const pad = 0.5;
    return [x0 - pad, x1 + pad, y0 - pad, y1 + pad];
  }
  draw() {
    const ctx = this.ctx, W = this.canvas.width, H = this.canvas.height;
    ctx.fillStyle = '#0d0f12'; ctx.fillRect(0, 0, W, H);
    const [bx0, bx1, by0, by1] = this.bounds();
    const m = 28;
    const s = Math.min((W - 2 * m) / (bx1 - bx0), (H - 2 * m) / (by1 - by0));
    const cx = (bx0 + bx1) / 2, cy = (by0 + by1) / 2;
    const X = x => W / 2 + (x - cx) * s, Y = y => H / 2 - (y - cy) * s;
    // unknown background over the visible world, then the map image
    ctx.fillStyle = '#9e9e9e';
    if (this.img && this.extent) {
      const [ex0, ex1, ey0, ey1] = this.extent;
      ctx.fillRect(X(ex0), Y(ey1), (ex1 - ex0) * s, (ey1 - ey0) * s);
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(this.img, X(ex0), Y(ey1), (ex1 - ex0) * s, (ey1 - ey0) * s);
    }
    // metre grid
    ctx.strokeStyle = 'rgba(255,255,255,0.08)'; ctx.fillStyle = '#8a94a3'; ctx.font = '11px system-ui';
    const vis = [cx - W / 2 / s, cx + W / 2 / s, cy - H / 2 / s, cy + H / 2 / s];
    ctx.textAlign = 'center'; ctx.textBaseline = 'bottom';
    for (const t of ticks(vis[0], vis[1], 8)) { const x = Math.round(X(t)) + .5; ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, H); ctx.stroke(); ctx.fillText(`${t}`, x, H - 2); }
    ctx.textAlign = 'left'; ctx.textBaseline = 'middle';
    for (const t of ticks(vis[2], vis[3], 8)) { const y = Math.round(Y(t)) + .5; ctx.beginPath(); ctx.moveTo(0, y); ctx.lineTo(W, y); ctx.stroke(); ctx.fillText(`${t}`, 2, y); }
    // laser
    if (this.showLaser && this.laser) {
      ctx.fillStyle = 'rgba(0,200,240,0.85)';
      for (const [x, y] of this.laser) ctx.fillRect(X(x) - 1.5, Y(y) - 1.5, 3, 3);
    }
    // trajectory
    if (this.traj.length > 1) {
      ctx.strokeStyle = '#3b6cff'; ctx.lineWidth = 2; ctx.beginPath();
      this.traj.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
      ctx.stroke();
    }
    const f = this.frame;
    if (f) {
      // beam sector to the strongest detection (or the profile's max range)
      if (this.showBeam) {
        const [sx, sy] = f.sensor_xy_m;
        const r = f.detections.length ? Math.max(...f.detections.map(d => d.range_m)) : Math.min(f.max_range_m, 8);
        const a0 = f.bearing_rad - f.beamwidth_rad / 2, a1 = f.bearing_rad + f.beamwidth_rad / 2;
        ctx.fillStyle = 'rgba(80,150,255,0.18)'; ctx.strokeStyle = 'rgba(120,180,255,0.8)'; ctx.lineWidth = 1;
        ctx.beginPath(); ctx.moveTo(X(sx), Y(sy));
        ctx.arc(X(sx), Y(sy), r * s, -a1, -a0);  // canvas y is down: angles flip
        ctx.closePath(); ctx.fill(); ctx.stroke();
      }
      // robot: a triangle pointing along θ
      const { x_m, y_m, theta_rad: th } = f.pose;
      const L = Math.max(10, 0.35 * s), Wd = L * 0.6;
      const pt = (fx, fy) => [X(x_m) + (fx * Math.cos(th) - fy * Math.sin(th)), Y(y_m) - (fx * Math.sin(th) + fy * Math.cos(th))];
      ctx.fillStyle = '#ffe14d'; ctx.strokeStyle = '#222'; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.moveTo(...pt(L, 0)); ctx.lineTo(...pt(-L * 0.5, Wd)); ctx.lineTo(...pt(-L * 0.5, -Wd)); ctx.closePath();
      ctx.fill(); ctx.stroke();
    }
    this.canvas.dataset.trajectory = this.traj.length;
  }
}
