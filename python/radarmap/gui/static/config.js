// Sensor configuration form: derived quantities as you type (derived.js),
// apply to the server, its validation error beside the offending field.
import { derive, check, fmt } from './derived.js';

export const FIELDS = ['pattern', 'fstart', 'slope', 'nincr', 'bw_mhz', 'divisor', 'samples', 'padding', 'window'];
const TEXT = new Set(['pattern', 'window']);

export class ConfigForm {
  constructor(form, api) {
    this.form = form; this.api = api; this.current = null; this.editing = false;
    this.msg = document.getElementById('cfg-msg');
    form.addEventListener('input', () => { this.editing = true; this.refresh(); });
    form.addEventListener('submit', e => { e.preventDefault(); this.apply(); });
    document.getElementById('revert').addEventListener('click', () => { this.editing = false; this.fill(this.current, true); });
  }
  values() {
    const out = {};
    for (const k of FIELDS) {
      const v = this.form.elements[k].value;
      out[k] = TEXT.has(k) ? v : (v.trim() === '' ? NaN : Number(v));
    }
    return out;
  }
  fill(msg, force = false) {
    if (!msg) return;
    this.current = msg;
    document.getElementById('cfg-revision').textContent = `revision ${msg.revision}`;
    if (this.editing && !force) return;  // do not overwrite what the user is typing
    for (const k of FIELDS) this.form.elements[k].value = msg.config[k];
    this.clearErrors();
    this.refresh();
  }
  refresh() {
    const cfg = this.values(), d = derive(cfg);
    for (const k of ['range_bin_m', 'min_range_m', 'max_range_m', 'max_measurement_rate_hz', 'sweep_duration_s', 'n_bins']) {
      const el = document.getElementById(`d-${k}`); if (el) el.textContent = fmt(k, d[k]);
    }
    const bad = check(cfg);
    document.getElementById('err-local').textContent = bad ? `preview: ${bad.message}` : '';
  }
  clearErrors() {
    for (const k of FIELDS) {
      document.getElementById(`err-${k}`).textContent = '';
      this.form.elements[k].classList.remove('invalid');
    }
  }
  async apply() {
    this.clearErrors();
    const cur = this.current ? this.current.config : {};
    const body = {};
    for (const k of FIELDS) {
      const v = this.form.elements[k].value;
      if (String(cur[k]) !== v) body[k] = TEXT.has(k) ? v : v;  // strings: the backend parses and names bad values
    }
    if (!Object.keys(body).length) { this.msg.textContent = 'no change'; this.msg.className = 'msg'; return; }
    this.msg.textContent = 'applying…'; this.msg.className = 'msg';
    const r = await this.api('/api/config', body);
    if (r.ok) {
      this.editing = false; this.fill(r.data, true);
      this.msg.textContent = `applied (revision ${r.data.revision})`; this.msg.className = 'msg ok';
    } else {
      const field = r.data.field;
      if (field && document.getElementById(`err-${field}`)) {
        document.getElementById(`err-${field}`).textContent = r.data.error;
        this.form.elements[field].classList.add('invalid');
        this.msg.textContent = 'rejected'; 
      } else {
        this.msg.textContent = r.data.error || `failed (${r.status})`;
      }
      this.msg.className = 'msg bad';
    }
  }
}
