// khepd's view: draws the frames of /events (map frame, metres, x right,
// y up) on a canvas and sends the controls to /control with the token the
// page's address carries (?token=). Frame fields: host/app/view_frame.hpp.
'use strict';

const token = new URLSearchParams(window.location.search).get('token') || '';
const canvas = document.getElementById('map');
const ctx = canvas.getContext('2d');
const $ = (id) => document.getElementById(id);
let maps = null;   // the last map frame, with its layers drawn into bitmaps
let scene = null;  // the last scene frame
let frames = 0;
let sliderHeld = false;

function layerImage(g, colour) {
  // One pixel per cell: 0..100 occupancy percent, 255 unknown (transparent).
  const bytes = Uint8Array.from(atob(g.cells), (c) => c.charCodeAt(0));
  const img = new ImageData(g.w, g.h);
  for (let row = 0; row < g.h; row++) {
    for (let col = 0; col < g.w; col++) {
      const v = bytes[row * g.w + col];
      // Row 0 is the map's bottom (y = origin); the image's row 0 is its top.
      const o = ((g.h - 1 - row) * g.w + col) * 4;
      if (v === 255) continue;
      const occ = v / 100;
      img.data[o] = colour[0] * occ + 255 * (1 - occ);
      img.data[o + 1] = colour[1] * occ + 255 * (1 - occ);
      img.data[o + 2] = colour[2] * occ + 255 * (1 - occ);
      img.data[o + 3] = colour[3] * (0.25 + 0.75 * occ);
    }
  }
  const c = document.createElement('canvas');
  c.width = g.w;
  c.height = g.h;
  c.getContext('2d').putImageData(img, 0, 0);
  return c;
}

function onMap(m) {
  maps = { frame: m, layers: [] };
  if (m.known) maps.layers.push({ g: m.known, img: layerImage(m.known, [40, 40, 40, 255]), key: 'known' });
  if (m.built) maps.layers.push({ g: m.built, img: layerImage(m.built, [20, 60, 200, 200]), key: 'built' });
  if (m.localisability) {
    maps.layers.push({ g: m.localisability, img: layerImage(m.localisability, [230, 120, 0, 120]), key: 'loc' });
  }
  draw();
}

// World extents: the known map, else the built one, else 1 m around the robot.
function view() {
  const g = maps && (maps.frame.known || maps.frame.built);
  let x0 = -0.5, y0 = -0.5, x1 = 0.5, y1 = 0.5;
  if (g) {
    x0 = g.ox; y0 = g.oy; x1 = g.ox + g.w * g.res; y1 = g.oy + g.h * g.res;
  }
  const s = Math.min((canvas.width - 20) / (x1 - x0), (canvas.height - 20) / (y1 - y0));
  return {
    px: (x) => 10 + (x - x0) * s,
    py: (y) => canvas.height - 10 - (y - y0) * s,
    s,
  };
}

function dot(v, x, y, r, fill) {
  ctx.beginPath();
  ctx.arc(v.px(x), v.py(y), r, 0, 2 * Math.PI);
  ctx.fillStyle = fill;
  ctx.fill();
}

function arrow(v, p, len_m, colour) {
  const x = v.px(p.x), y = v.py(p.y);
  ctx.strokeStyle = colour;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.arc(x, y, 0.035 * v.s, 0, 2 * Math.PI);  // the Khepera II is 70 mm across
  ctx.moveTo(x, y);
  ctx.lineTo(x + Math.cos(p.th) * len_m * v.s, y - Math.sin(p.th) * len_m * v.s);
  ctx.stroke();
}

// The 95 % ellipse of a 2x2 covariance [xx, xy, yy] (m^2).
function ellipse(v, x, y, cov) {
  const a = cov[0], b = cov[1], c = cov[2];
  const tr = (a + c) / 2, d = Math.sqrt(Math.max(0, ((a - c) / 2) ** 2 + b * b));
  const l1 = tr + d, l2 = Math.max(0, tr - d);
  const ang = Math.atan2(l1 - a, b || 1e-12);
  const k = Math.sqrt(5.991);  // chi-square, 2 degrees of freedom, 95 %
  ctx.beginPath();
  ctx.ellipse(v.px(x), v.py(y), Math.max(1, k * Math.sqrt(l1) * v.s), Math.max(1, k * Math.sqrt(l2) * v.s),
    -ang, 0, 2 * Math.PI);
  ctx.strokeStyle = '#d40';
  ctx.lineWidth = 1;
  ctx.stroke();
}

function polyline(v, pts, colour, width) {
  if (!pts || pts.length < 2) return;
  ctx.beginPath();
  ctx.moveTo(v.px(pts[0][0]), v.py(pts[0][1]));
  for (let i = 1; i < pts.length; i++) ctx.lineTo(v.px(pts[i][0]), v.py(pts[i][1]));
  ctx.strokeStyle = colour;
  ctx.lineWidth = width;
  ctx.stroke();
}

function draw() {
  const v = view();
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (maps) {
    for (const l of maps.layers) {
      if (l.key === 'built' && !$('show-built').checked) continue;
      const g = l.g;
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(l.img, v.px(g.ox), v.py(g.oy + g.h * g.res), g.w * g.res * v.s, g.h * g.res * v.s);
    }
  }
  const s = scene;
  if (!s) return;
  if (s.nest) {
    ctx.beginPath();
    ctx.arc(v.px(s.nest.x), v.py(s.nest.y), s.nest.r * v.s, 0, 2 * Math.PI);
    ctx.fillStyle = 'rgba(60,170,60,0.25)';
    ctx.fill();
    ctx.strokeStyle = '#4a4';
    ctx.stroke();
  }
  if (s.start) {
    ctx.strokeStyle = '#888';
    ctx.strokeRect(v.px(s.start.x) - 4, v.py(s.start.y) - 4, 8, 8);
  }
  for (const f of s.food || []) dot(v, f.x, f.y, 6, f.carried ? '#bbb' : '#eb0');
  for (const d of s.drops || []) {
    ctx.strokeStyle = '#060';
    ctx.beginPath();
    ctx.moveTo(v.px(d.x) - 4, v.py(d.y) - 4); ctx.lineTo(v.px(d.x) + 4, v.py(d.y) + 4);
    ctx.moveTo(v.px(d.x) + 4, v.py(d.y) - 4); ctx.lineTo(v.px(d.x) - 4, v.py(d.y) + 4);
    ctx.stroke();
  }
  for (const f of s.frontiers || []) {
    ctx.fillStyle = 'rgba(200,0,200,0.35)';
    for (let i = 0; i + 1 < f.cells.length; i += 2) ctx.fillRect(v.px(f.cells[i]) - 1, v.py(f.cells[i + 1]) - 1, 2, 2);
    dot(v, f.x, f.y, 4, '#c0c');
  }
  polyline(v, s.path, '#26c', 2);
  // The corners where the follower stops and turns.
  for (const c of s.corners || []) {
    ctx.strokeStyle = '#26c';
    ctx.strokeRect(v.px(c[0]) - 3, v.py(c[1]) - 3, 6, 6);
  }
  if ($('show-particles').checked && s.particles) {
    const p = s.particles;
    ctx.fillStyle = 'rgba(200,40,0,0.45)';
    for (let i = 0; i + 2 < p.length; i += 3) {
      ctx.fillRect(v.px(p[i] / 1000) - 1, v.py(p[i + 1] / 1000) - 1, 2, 2);
    }
  }
  if ($('show-beams').checked) {
    for (const b of s.beams || []) {
      ctx.beginPath();
      ctx.moveTo(v.px(b.x0), v.py(b.y0));
      ctx.lineTo(v.px(b.x1), v.py(b.y1));
      ctx.strokeStyle = b.hit ? 'rgba(220,0,0,0.8)' : 'rgba(120,120,120,0.5)';
      ctx.lineWidth = 1;
      ctx.stroke();
    }
  }
  if (s.est) {
    if (s.est.cov) ellipse(v, s.est.x, s.est.y, s.est.cov);
    arrow(v, s.est, 0.06, '#d40');
  }
  if (s.truth && $('show-truth').checked) arrow(v, s.truth, 0.06, '#0a0');
}

function fixed(x, n) { return x === undefined || x === null ? '-' : Number(x).toFixed(n); }

function onScene(s) {
  scene = s;
  frames++;
  $('t').textContent = fixed(s.t_s, 2);
  $('state').textContent = (s.paused ? 'PAUSED ' : '') + (s.state || '-') +
      (s.detail ? ` (${s.detail})` : '');
  $('mode').textContent = s.mode || '-';
  if (s.est) {
    const p = $('pose');
    p.textContent = `${fixed(s.est.x * 1000, 0)}, ${fixed(s.est.y * 1000, 0)}, ${fixed(s.est.th * 180 / Math.PI, 1)}`;
    p.dataset.x = s.est.x;
    p.dataset.y = s.est.y;
    $('sd').textContent = s.est.filter ? `${fixed(s.est.sd_xy * 1000, 1)}, ${fixed(s.est.sd_th * 180 / Math.PI, 1)}`
      : '(odometry)';
  }
  $('food').textContent = `${s.rounds} / ${s.food_delivered} delivered, ${s.food_found} sites (keys ${s.keys})`;
  const l = s.link;
  if (l) {
    $('link').textContent = `${l.up ? 'up' : 'DOWN'} ${fixed(l.rate_hz, 1)} Hz`;
    $('link').className = l.up ? 'ok' : 'bad';
    $('errors').textContent = `${l.errors} (crc ${l.crc_errors}, lost ${l.drops}, garbage ${l.garbage_bytes} B)`;
    $('rtt').textContent = l.rtt_ms === null || l.rtt_ms === undefined ? '-' : `${fixed(l.rtt_ms, 2)} ms`;
  }
  $('cpu').textContent = s.cpu_pct === undefined ? '-' : `${fixed(s.cpu_pct, 1)} %`;
  $('frames').textContent = frames;
  document.body.dataset.frames = frames;
  if (s.truth === undefined || s.truth === null) $('show-truth').disabled = true;
  else $('show-truth').disabled = false;
  if (s.replay) {
    $('replay').hidden = false;
    $('controls').hidden = true;
    $('title').textContent = 'khepd view (replay)';
    const sl = $('slider');
    sl.max = s.replay.end_s.toFixed(1);
    if (!sliderHeld) sl.value = s.t_s;
    $('slider-t').textContent = `${fixed(s.t_s, 1)} / ${fixed(s.replay.end_s, 1)} s`;
    $('play').textContent = s.replay.playing ? 'Pause' : 'Play';
  }
  draw();
}

async function control(action, value) {
  let url = `/control?action=${encodeURIComponent(action)}`;
  if (value !== undefined) url += `&value=${encodeURIComponent(value)}`;
  const msg = $('control-msg');
  try {
    const r = await fetch(url, { method: 'POST', headers: { 'X-View-Token': token } });
    if (r.ok) {
      msg.textContent = `${action}: sent`;
      msg.className = 'ok';
    } else {
      msg.textContent = `${action}: ${r.status} ${(await r.text()).trim()}`;
      msg.className = 'bad';
    }
  } catch (e) {
    msg.textContent = `${action}: khepd unreachable`;
    msg.className = 'bad';
  }
}

$('btn-food').addEventListener('click', () => control('food'));
$('btn-pause').addEventListener('click', () => control('pause'));
$('btn-resume').addEventListener('click', () => control('resume'));
$('btn-stop').addEventListener('click', () => control('stop'));
$('play').addEventListener('click', () => control(scene && scene.replay && scene.replay.playing ? 'pause' : 'play'));
$('speed').addEventListener('change', (e) => control('speed', e.target.value));
$('slider').addEventListener('input', () => { sliderHeld = true; });
$('slider').addEventListener('change', (e) => { sliderHeld = false; control('seek', e.target.value); });
for (const id of ['show-truth', 'show-particles', 'show-built', 'show-beams']) $(id).addEventListener('change', draw);
if (!token) $('control-msg').textContent = 'no ?token= in this address: controls are refused';

// The stream; a refusal (503: too many viewers) closes an EventSource for
// good, so the page asks again itself every 2 s.
function connect() {
  const events = new EventSource(`/events?token=${encodeURIComponent(token)}`);
  events.addEventListener('open', () => { $('conn').textContent = 'live'; $('conn').className = 'ok'; });
  events.addEventListener('error', () => {
    $('conn').className = 'bad';
    if (events.readyState === EventSource.CLOSED) {
      $('conn').textContent = 'refused or gone (retrying in 2 s)';
      setTimeout(connect, 2000);
    } else {
      $('conn').textContent = 'disconnected (retrying)';
    }
  });
  events.addEventListener('end', () => {
    events.close();
    $('conn').textContent = 'ended (khepd stopped)';
    $('conn').className = 'bad';
  });
  events.addEventListener('map', (e) => onMap(JSON.parse(e.data)));
  events.addEventListener('scene', (e) => onScene(JSON.parse(e.data)));
}
connect();
