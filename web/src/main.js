// floornav's operator page: wires the event stream, the 2D map, the images and the 3D view.
import {getMap, imageUrl, openEvents, post} from './api.js';
import {MapView} from './map2d.js';
import {View3D} from './view3d.js';

const $ = (id) => document.getElementById(id);
const mapView = new MapView($('map'));
const view3d = new View3D($('view3d'), $('view3d-note'));

// What the tests (and curious operators, from the console) can read.
const stats = {events: 0, eventTimes: [], mapLoads: 0, lastMapVersion: -1, imageLoads: 0};
window.floornav = {mapView, view3d, stats, state: null};

function say(text, kind = 'ok') {
  const m = $('message');
  m.textContent = text;
  m.className = kind;
}

function fmt(v, digits = 2) {
  return Number.isFinite(v) ? v.toFixed(digits) : '–';
}

// ---- drawing, at most once per animation frame ----------------------------------------------
let drawQueued = false;
function requestDraw() {
  if (drawQueued) return;
  drawQueued = true;
  requestAnimationFrame(() => {
    drawQueued = false;
    mapView.draw();
  });
}
mapView.onRequestDraw = requestDraw;
window.addEventListener('resize', () => {
  view3d.resize();
  view3d.render();
  requestDraw();
});

// ---- the map: fetched when its version changes, one request at a time ----------------------
let mapBusy = false;
let mapWanted = 0;
async function loadMap() {
  if (mapBusy) return;
  mapBusy = true;
  try {
    while (mapWanted !== stats.lastMapVersion) {
      const want = mapWanted;
      const map = await getMap('map');
      const grown = mapView.showGrown ? await getMap('grown').catch(() => null) : null;
      mapView.setMap(map, grown);
      view3d.setMap(map);
      stats.mapLoads += 1;
      stats.lastMapVersion = want;
      document.body.dataset.mapCells = String(map.width * map.height);
      $('view3d-note').textContent = view3d.ok ? `3D: ${view3d.runs} wall runs · drag to orbit` : $('view3d-note').textContent;
      requestDraw();
      // A slowly changing map is fetched at most twice a second.
      await new Promise((r) => setTimeout(r, 500));
    }
  } catch (e) {
    say('map: ' + e.message, 'error');
    await new Promise((r) => setTimeout(r, 1000));
  } finally {
    mapBusy = false;
  }
}

// ---- images: the latest frame, one load at a time per image ---------------------------------
function imageLoader(img, name) {
  let busy = false;
  let shown = -1;
  return (version) => {
    if (busy || version === shown) return;
    busy = true;
    const done = () => {
      busy = false;
    };
    img.onload = () => {
      shown = version;
      stats.imageLoads += 1;
      done();
    };
    img.onerror = done;
    img.src = imageUrl(name, version);
  };
}
const loadCamera = imageLoader($('camera'), 'camera.jpg');
const loadMask = imageLoader($('mask'), 'mask.png');

// ---- status ---------------------------------------------------------------------------------
function pageRate() {
  const now = performance.now();
  while (stats.eventTimes.length && stats.eventTimes[0] < now - 2000) stats.eventTimes.shift();
  return stats.eventTimes.length / 2;
}

function showStatus(s) {
  $('st-mode').textContent = s.mode;
  $('st-speed').textContent = `${fmt(s.linear_mps)} m/s, ${fmt(s.angular_radps)} rad/s`;
  $('st-goal').textContent = s.goal ? `(${fmt(s.goal[0])}, ${fmt(s.goal[1])})` : 'none';
  $('st-loc').textContent = !s.reference_map ? 'odometry only'
      : !s.localized ? 'searching…'
      : `${Math.round(100 * s.localization_confidence)} % confident`;
  $('st-cycle').textContent = `${fmt(s.cycle_hz, 1)} Hz`;
  $('st-camera').textContent = `${fmt(s.camera_hz, 1)} Hz`;
  $('st-page').textContent = `${fmt(pageRate(), 1)} updates/s`;
  $('status-line').textContent =
      `pose (${fmt(s.pose.x)}, ${fmt(s.pose.y)}, ${fmt((s.pose.yaw_rad * 180) / Math.PI, 0)}°) · ${s.status}`;
}

let lastView3d = 0;
function onState(s) {
  stats.events += 1;
  stats.eventTimes.push(performance.now());
  window.floornav.state = s;
  mapView.state = s;
  document.body.dataset.pathPoints = String(s.path.length);
  document.body.dataset.frontiers = String(s.exploration ? s.exploration.frontiers.length : 0);
  showStatus(s);
  if (s.map_version !== stats.lastMapVersion) {
    mapWanted = s.map_version;
    loadMap();
  }
  loadCamera(s.image_version);
  loadMask(s.image_version);
  const now = performance.now();
  if (now - lastView3d > 100) {
    lastView3d = now;
    view3d.setState(s);
  }
  requestDraw();
}

openEvents(onState, () => say('live updates interrupted; reconnecting…', 'error'));

// ---- commands -------------------------------------------------------------------------------
async function command(path, body, done) {
  try {
    const r = await post(path, body);
    if (r.ok) {
      say(done(r.body), 'ok');
    } else {
      say(`${r.body?.error?.message || 'failed'} (${r.body?.error?.code || r.status})`, 'error');
    }
    return r;
  } catch (e) {
    say(`${path}: ${e.message}`, 'error');
    return null;
  }
}

$('btn-stop').onclick = () => command('/api/stop', {}, () => 'stopped');
$('btn-resume').onclick = () => command('/api/resume', {}, () => 'resumed');
$('btn-explore').onclick = () => command('/api/explore', {}, () => 'exploring');
$('btn-home').onclick = () => command('/api/home', {}, () => 'returning home');
$('btn-relocalize').onclick = () => command('/api/relocalize', {}, () => 'relocalizing');
$('btn-save').onclick = () =>
  command('/api/map/save', {name: $('map-name').value}, (b) => `map saved to ${b.yaml}`);
$('btn-fit').onclick = () => {
  mapView.fit();
  requestDraw();
};
$('chk-sonar').onchange = (e) => {
  mapView.showSonar = e.target.checked;
  requestDraw();
};
$('chk-truth').onchange = (e) => {
  mapView.showTruth = e.target.checked;
  requestDraw();
};
$('chk-explore').onchange = (e) => {
  mapView.showExploration = e.target.checked;
  requestDraw();
};
$('chk-grown').onchange = (e) => {
  mapView.showGrown = e.target.checked;
  stats.lastMapVersion = -1;  // refetch with the grown layer (or redraw without it)
  loadMap();
};

let settingPose = false;
$('btn-pose').onclick = () => {
  settingPose = !settingPose;
  $('btn-pose').classList.toggle('active', settingPose);
  say(settingPose ? 'set pose: press on the robot\'s position, drag towards its heading' : '');
};

// ---- map interaction: click = goal, drag = pan (or pose), wheel = zoom ------------------------
const canvas = $('map');
let press = null;
canvas.addEventListener('pointerdown', (e) => {
  canvas.setPointerCapture(e.pointerId);
  press = {x: e.clientX, y: e.clientY, moved: false, last: [e.clientX, e.clientY], at: mapView.fromEvent(e)};
  if (settingPose) mapView.poseDrag = {from: press.at, to: press.at};
});
canvas.addEventListener('pointermove', (e) => {
  if (!press) return;
  if (Math.hypot(e.clientX - press.x, e.clientY - press.y) > 4) press.moved = true;
  if (settingPose) {
    mapView.poseDrag.to = mapView.fromEvent(e);
  } else if (press.moved) {
    mapView.pan(e.clientX - press.last[0], e.clientY - press.last[1]);
  }
  press.last = [e.clientX, e.clientY];
  requestDraw();
});
canvas.addEventListener('pointerup', async (e) => {
  if (!press) return;
  const p = press;
  press = null;
  if (settingPose) {
    const [x, y] = p.at;
    const [tx, ty] = mapView.fromEvent(e);
    const yaw = Math.hypot(tx - x, ty - y) > 1e-3 ? Math.atan2(ty - y, tx - x) : (window.floornav.state?.pose.yaw_rad || 0);
    mapView.poseDrag = null;
    settingPose = false;
    $('btn-pose').classList.remove('active');
    await command('/api/pose', {x, y, yaw_rad: yaw}, () => `pose set to (${fmt(x)}, ${fmt(y)}, ${fmt((yaw * 180) / Math.PI, 0)}°)`);
    requestDraw();
    return;
  }
  if (!p.moved) {
    const [x, y] = p.at;
    await command('/api/goal', {x, y}, (b) => `goal (${fmt(x)}, ${fmt(y)}): path of ${fmt(b.length_m)} m`);
  }
});
canvas.addEventListener('wheel', (e) => {
  e.preventDefault();
  mapView.zoomAt(e, Math.exp(-e.deltaY * 0.0015));
  requestDraw();
}, {passive: false});

view3d.resize();
requestDraw();
