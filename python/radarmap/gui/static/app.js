// radarmap GUI: one WebSocket for the data, small JSON POSTs for actions.
// Drawing happens once per animation frame whatever the data rate.
import { ProfilePanel } from './profile.js';
import { WaterfallPanel } from './waterfall.js';
import { MapPanel } from './map.js';
import { ConfigForm } from './config.js';

const $ = id => document.getElementById(id);
const profile = new ProfilePanel($('profile'), $('profile-info'));
const waterfall = new WaterfallPanel($('waterfall'));
const map = new MapPanel($('map'), $('map-info'));
let derivedMaxRange = null;

async function api(path, body) {
  const res = await fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  let data = {};
  try { data = await res.json(); } catch (e) { data = { error: await res.text() }; }
  return { ok: res.ok, status: res.status, data };
}

const form = new ConfigForm($('config-form'), api);

function onStatus(s) {
  $('st-rate').textContent = `${s.rate_hz.toFixed(1)} /s`;
  $('st-frames').textContent = `${s.frames} (${s.integrated} mapped, ${s.laser_scans} scans)`;
  $('st-drops').textContent = `${s.drops} gaps · ${s.server_dropped} server-dropped`;
  $('st-revision').textContent = `${s.revision}`;
  $('st-time').textContent = `${s.t_s.toFixed(2)} s`;
  const srv = s.server || {};
  $('st-server').textContent = s.source.kind === 'live'
    ? `${s.source.address} · ${srv.frontend || ''} ${srv.healthy === false ? '· ' + srv.health : ''}`
    : s.source.name || '';
  // --poses slam: the online SLAM's progress (gui/slam_map.py)
  const slam = s.slam;
  $('st-slam-row').hidden = !slam;
  if (slam) {
    $('st-slam').textContent = `slam (${slam.odometry ? 'odometry + radar' : 'radar alone'}): ${slam.submaps} submaps, `
      + `${slam.loop_closures || 0} loop closures${slam.rebuilding ? ' · rebuilding map' : ''}`
      + `${(slam.gaps || []).length ? ` · ${slam.gaps.length} gaps` : ''}`;
    $('st-slam').dataset.submaps = slam.submaps;
  }
  $('st-error').textContent = s.error || slam?.error || '';
  $('source-label').textContent = s.source.kind === 'live' ? `live: ${s.source.address}` : `replay: ${s.source.name}`;
  $('status').dataset.frames = s.frames; $('status').dataset.rate = s.rate_hz;
  // replay
  const rp = $('replay-panel');
  rp.hidden = s.source.kind !== 'replay';
  if (!rp.hidden) {
    const { t_start, t_end, position, playing, speed } = s.source;
    const seek = $('seek');
    seek.min = t_start; seek.max = t_end;
    if (!seek.matches(':active')) seek.value = position;
    $('replay-pos').textContent = `${position.toFixed(1)} / ${t_end.toFixed(1)} s · ${playing ? 'playing' : 'paused'} · ${speed}×`;
    if (document.activeElement !== $('speed')) $('speed').value = String(speed);
  }
  // recording
  const rec = s.recording || {};
  $('record-start').disabled = !!rec.active; $('record-stop').disabled = !rec.active;
  if (rec.active) { $('record-msg').textContent = `recording ${rec.name}: ${rec.frames} frames, ${rec.seconds} s`; $('record-msg').className = 'msg'; }
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => { $('conn').textContent = 'connected'; $('conn').className = 'pill on'; };
  ws.onclose = () => { $('conn').textContent = 'offline'; $('conn').className = 'pill'; setTimeout(connect, 1000); };
  ws.onmessage = ev => {
    const m = JSON.parse(ev.data);
    switch (m.type) {
      case 'frames': profile.update(m, derivedMaxRange); waterfall.add(m); map.setFrame(m); break;
      case 'status': onStatus(m); break;
      case 'config': derivedMaxRange = m.derived.max_range_m; form.fill(m); break;
      case 'overlay': map.setOverlay(m); break;
      case 'map': map.setMap(m); break;
    }
  };
}

function frame() {
  profile.draw(); waterfall.draw(); map.draw();
  requestAnimationFrame(frame);
}

$('show-laser').addEventListener('change', e => { map.showLaser = e.target.checked; });
$('show-beam').addEventListener('change', e => { map.showBeam = e.target.checked; });
$('follow').addEventListener('change', e => { map.follow = e.target.checked; });
$('play').addEventListener('click', () => api('/api/replay', { action: 'play' }));
$('pause').addEventListener('click', () => api('/api/replay', { action: 'pause' }));
$('speed').addEventListener('change', e => api('/api/replay', { action: 'speed', value: Number(e.target.value) }));
$('seek').addEventListener('change', e => api('/api/replay', { action: 'seek', value: Number(e.target.value) }));
$('record-start').addEventListener('click', async () => {
  const r = await api('/api/record', { action: 'start', name: $('record-name').value.trim() || null });
  $('record-msg').textContent = r.ok ? `recording to ${r.data.name}` : r.data.error;
  $('record-msg').className = r.ok ? 'msg' : 'msg bad';
  if (r.ok) { $('record-start').disabled = true; $('record-stop').disabled = false; }
});
$('record-stop').addEventListener('click', async () => {
  const r = await api('/api/record', { action: 'stop' });
  $('record-msg').textContent = r.ok ? `wrote ${r.data.path} (${r.data.counts['/radar/profile'] || 0} frames, ${(r.data.bytes / 1e6).toFixed(2)} MB)` : r.data.error;
  $('record-msg').className = r.ok ? 'msg ok' : 'msg bad';
  if (r.ok) { $('record-start').disabled = false; $('record-stop').disabled = true; }
});
$('save-map').addEventListener('click', async () => {
  const r = await api('/api/map/save', { name: $('map-name').value.trim() || 'map' });
  $('save-msg').textContent = r.ok ? `saved ${r.data.files.join(', ')} in ${r.data.dir}` : r.data.error;
  $('save-msg').className = r.ok ? 'msg ok' : 'msg bad';
});

connect();
requestAnimationFrame(frame);
