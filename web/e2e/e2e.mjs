// The operator page's end-to-end test: starts `floornav serve` on a free loopback port, opens
// the page in headless Chromium (Debian's, driven by playwright-core), waits for the map to be
// drawn, clicks a goal on the map, and checks that the path appears and the robot drives
// towards the goal; then presses Explore and checks that the frontiers and the chosen viewpoint
// reach the page and are drawn (and hidden with their toggle). Also measures the page's live
// update rate.
//
//   node web/e2e/e2e.mjs --floornav build/bin/floornav --web-dir build/web --out build/web-e2e
//        [--screenshot docs/images/web-page.png] [--world office] [--keep-open]
//
// Exit codes: 0 passed, 1 failed, 77 skipped (no Chromium installed).
import {spawn} from 'node:child_process';
import {existsSync, mkdirSync} from 'node:fs';
import {join} from 'node:path';

const args = {floornav: '', webDir: '', out: 'web-e2e', screenshot: '', world: 'office'};
for (let i = 2; i < process.argv.length; ++i) {
  const a = process.argv[i];
  const next = () => process.argv[++i];
  if (a === '--floornav') args.floornav = next();
  else if (a === '--web-dir') args.webDir = next();
  else if (a === '--out') args.out = next();
  else if (a === '--screenshot') args.screenshot = next();
  else if (a === '--world') args.world = next();
  else {
    console.error(`e2e: unknown argument ${a}`);
    process.exit(2);
  }
}

const chromiumPath = process.env.FLOORNAV_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromiumPath)) {
  console.log(`e2e: SKIP: no Chromium at ${chromiumPath} (install Debian's chromium)`);
  process.exit(77);
}
if (!args.floornav || !existsSync(args.floornav)) {
  console.error(`e2e: floornav executable not found: '${args.floornav}'`);
  process.exit(1);
}
const {chromium} = await import('playwright-core');
mkdirSync(args.out, {recursive: true});

const results = [];
function check(name, ok, detail = '') {
  results.push({name, ok});
  console.log(`e2e: ${ok ? 'PASS' : 'FAIL'} ${name}${detail ? ': ' + detail : ''}`);
  return ok;
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

let server = null;
let browser = null;
// The whole test is bounded, whatever hangs.
const hardStop = setTimeout(() => {
  console.error('e2e: FAIL: the test ran out of time (240 s)');
  finish(1);
}, 240000);

async function finish(code) {
  clearTimeout(hardStop);
  try {
    if (browser) await browser.close();
  } catch (e) { /* closing anyway */ }
  if (server && server.exitCode === null) {
    server.kill('SIGTERM');
    await Promise.race([new Promise((r) => server.once('exit', r)), sleep(10000)]);
    if (server.exitCode === null) server.kill('SIGKILL');
  }
  process.exit(code);
}

function startServer() {
  return new Promise((resolve, reject) => {
    const argv = ['--json', 'serve', '--port', '0', '--bind', '127.0.0.1', '--world', args.world,
      '--web-dir', args.webDir, '--map-dir', args.out, '--duration', '230'];
    server = spawn(args.floornav, argv, {stdio: ['ignore', 'pipe', 'pipe']});
    let out = '';
    let err = '';
    const timer = setTimeout(() => reject(new Error('floornav serve printed no address in 60 s: ' + err)), 60000);
    server.stdout.on('data', (d) => {
      out += d;
      const line = out.split('\n').find((l) => l.startsWith('{'));
      if (line) {
        clearTimeout(timer);
        resolve(JSON.parse(line).url);
      }
    });
    server.stderr.on('data', (d) => {
      err += d;
      if (err.length > 20000) err = err.slice(-20000);
    });
    server.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`floornav serve exited with ${code}: ${err}`));
    });
  });
}

// Polls fn in the page until it returns a truthy value or the timeout passes.
async function waitFor(page, fn, arg, timeoutMs, what) {
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    const v = await page.evaluate(fn, arg);
    if (v) return v;
    await sleep(200);
  }
  throw new Error(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
}

try {
  const url = await startServer();
  console.log(`e2e: floornav serve at ${url}`);
  browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  const page = await browser.newPage({viewport: {width: 1400, height: 860}});
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => {
    if (m.type() === 'error') pageErrors.push('console: ' + m.text());
  });
  await page.goto(url, {waitUntil: 'load', timeout: 30000});

  // 1. The map is drawn: cells loaded and the canvas shows more than its background.
  await waitFor(page, () => Number(document.body.dataset.mapCells || 0) > 0, null, 30000, 'the map');
  // ... and it holds floor the camera has seen.
  const freeCells = await waitFor(page, () => {
    const m = window.floornav.mapView.map;
    let n = 0;
    for (let i = 0; m && i < m.data.length; ++i) n += m.data[i] === 1;
    return n >= 50 ? n : false;
  }, null, 60000, 'free cells in the map').catch(() => 0);
  check('map holds seen floor', freeCells >= 50, `${freeCells} free cells`);
  await sleep(500);
  const colours = await page.evaluate(() => {
    const c = document.getElementById('map');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const seen = new Set();
    for (let i = 0; i < d.length; i += 4 * 97) seen.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
    return seen.size;
  });
  check('map drawn', colours >= 3, `${colours} distinct colours on the map canvas`);

  // 2. Click a goal: a free cell 1.5-3 m from the robot, preferably ahead, clear around it.
  const candidates = await page.evaluate(() => {
    const {mapView, state} = window.floornav;
    const m = mapView.map;
    const out = [];
    const free = (x, y) => x >= 0 && y >= 0 && x < m.width && y < m.height && m.data[y * m.width + x] === 1;
    const clear = Math.ceil(0.3 / m.resolution_m);
    for (let y = 0; y < m.height; y += 2) {
      for (let x = 0; x < m.width; x += 2) {
        if (!free(x, y)) continue;
        const px = m.origin[0] + (x + 0.5) * m.resolution_m;
        const py = m.origin[1] + (y + 0.5) * m.resolution_m;
        const d = Math.hypot(px - state.pose.x, py - state.pose.y);
        if (d < 1.2 || d > 3.0) continue;
        let ok = true;
        for (let dy = -clear; dy <= clear && ok; dy += 2) {
          for (let dx = -clear; dx <= clear && ok; dx += 2) ok = free(x + dx, y + dy);
        }
        if (!ok) continue;
        const ahead = Math.cos(Math.atan2(py - state.pose.y, px - state.pose.x) - state.pose.yaw_rad);
        out.push({x: px, y: py, score: ahead + 0.2 * d});
      }
    }
    out.sort((a, b) => b.score - a.score);
    const picked = out.filter((_, i) => i % 7 === 0).slice(0, 6);
    // The camera may not have seen enough floor yet: then 1.5 m straight ahead.
    picked.push({x: state.pose.x + 1.5 * Math.cos(state.pose.yaw_rad),
      y: state.pose.y + 1.5 * Math.sin(state.pose.yaw_rad), score: 0});
    return picked;
  });
  if (!check('goal candidates found', candidates.length > 0, `${candidates.length - 1} clear free points 1.2-3 m away, and 1.5 m ahead`)) {
    throw new Error('no goal to click');
  }
  const box = await page.locator('#map').boundingBox();
  let goal = null;
  let startDistance = 0;
  for (const c of candidates) {
    const [cx, cy] = await page.evaluate(([x, y]) => window.floornav.mapView.toClient(x, y), [c.x, c.y]);
    await page.mouse.click(box.x + cx, box.y + cy);
    // The goal is accepted when the next state carries it and a path.
    const accepted = await waitFor(page, ([x, y]) => {
      const s = window.floornav.state;
      const msg = document.getElementById('message');
      if (msg.className === 'error' && msg.textContent) return 'refused: ' + msg.textContent;
      if (s && s.goal && Math.hypot(s.goal[0] - x, s.goal[1] - y) < 0.1 && s.path.length >= 2) return 'ok';
      return false;
    }, [c.x, c.y], 20000, 'the goal and its path').catch((e) => 'timeout: ' + e.message);
    if (accepted === 'ok') {
      goal = c;
      startDistance = await page.evaluate(([x, y]) => {
        const p = window.floornav.state.pose;
        return Math.hypot(p.x - x, p.y - y);
      }, [c.x, c.y]);
      break;
    }
    console.log(`e2e: goal (${c.x.toFixed(2)}, ${c.y.toFixed(2)}) ${accepted}; trying another`);
    await page.evaluate(() => { document.getElementById('message').textContent = ''; document.getElementById('message').className = ''; });
  }
  if (!check('click sets a goal and the path appears', goal !== null,
      goal ? `goal (${goal.x.toFixed(2)}, ${goal.y.toFixed(2)}), ${startDistance.toFixed(2)} m away` : 'every candidate refused')) {
    throw new Error('no goal accepted');
  }
  const pathPixels = await page.evaluate(() => {
    const c = document.getElementById('map');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] === 31 && d[i + 1] === 111 && d[i + 2] === 208) n++;
    return n;
  });
  check('path drawn on the map', pathPixels > 20, `${pathPixels} path-coloured pixels`);

  // 3. The robot drives towards the goal.
  const t0 = Date.now();
  const progress = await waitFor(page, ([x, y, d0]) => {
    const p = window.floornav.state.pose;
    const d = Math.hypot(p.x - x, p.y - y);
    return d < d0 - Math.min(0.5, 0.4 * d0) ? d : false;
  }, [goal.x, goal.y, startDistance], 90000, 'the robot to approach the goal').catch(() => null);
  check('robot moves toward the goal', progress !== null,
      progress !== null ? `${startDistance.toFixed(2)} m -> ${progress.toFixed(2)} m in ${((Date.now() - t0) / 1000).toFixed(1)} s` : 'no progress in 90 s');

  // 4. Explore: the frontiers and the chosen view reach the page's state and are drawn.
  await page.click('#btn-explore');
  const explored = await waitFor(page, () => {
    const e = window.floornav.state && window.floornav.state.exploration;
    if (!e || !e.view || !e.frontiers.some((f) => f.fate === 'open')) return false;
    return {frontiers: e.frontiers.length, cells: e.frontiers.reduce((n, f) => n + f.cells.length, 0),
      view: e.view.pose};
  }, null, 30000, 'the exploration\'s frontiers and view').catch(() => null);
  check('exploration frontiers and view reach the page', explored !== null,
      explored ? `${explored.frontiers} frontiers, ${explored.cells} cells sent, view at (${explored.view.x.toFixed(2)}, ${explored.view.y.toFixed(2)})` : 'none in 30 s');
  // Counted after a redraw: open-frontier cells and the viewpoint marker, in their exact colours.
  const explorePixels = async () => page.evaluate(() => new Promise((resolve) => {
    window.floornav.mapView.draw();
    const c = document.getElementById('map');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let frontier = 0, view = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i] === 0 && d[i + 1] === 200 && d[i + 2] === 230) frontier++;
      if (d[i] === 211 && d[i + 1] === 84 && d[i + 2] === 0) view++;
    }
    resolve({frontier, view});
  }));
  if (explored) {
    const shown = await explorePixels();
    check('frontiers and viewpoint drawn on the map', shown.frontier > 0 && shown.view > 0,
        `${shown.frontier} frontier-coloured and ${shown.view} viewpoint-coloured pixels`);
    await page.click('#chk-explore');
    const hidden = await explorePixels();
    check('the frontiers toggle hides them', hidden.frontier === 0 && hidden.view === 0,
        `${hidden.frontier} frontier-coloured, ${hidden.view} viewpoint-coloured pixels left`);
    await page.click('#chk-explore');
  }

  // 5. The page's update rate over 4 s, and the 3D view.
  const before = await page.evaluate(() => ({e: window.floornav.stats.events, d: window.floornav.mapView.draws, t: performance.now()}));
  await sleep(4000);
  const after = await page.evaluate(() => ({e: window.floornav.stats.events, d: window.floornav.mapView.draws, t: performance.now(),
    v3: window.floornav.view3d.ok, runs: window.floornav.view3d.runs || 0, images: window.floornav.stats.imageLoads}));
  const secs = (after.t - before.t) / 1000;
  const rate = (after.e - before.e) / secs;
  console.log(`e2e: page update rate ${rate.toFixed(1)} state events/s, ${((after.d - before.d) / secs).toFixed(1)} map draws/s, ${after.images} images loaded`);
  check('live updates at >= 2 per second', rate >= 2, `${rate.toFixed(1)} /s`);
  check('3D view renders the walls', after.v3 && after.runs > 0, `${after.runs} wall runs`);
  check('no errors in the page', pageErrors.length === 0, pageErrors.slice(0, 3).join(' | '));

  const shot = join(args.out, 'web-e2e.png');
  await page.screenshot({path: shot});
  if (args.screenshot) await page.screenshot({path: args.screenshot});
  console.log(`e2e: screenshot ${shot}`);
} catch (e) {
  check('end-to-end run', false, e.message);
}

const failed = results.filter((r) => !r.ok).length;
console.log(`${results.length - failed} passed, ${failed} failed`);
await finish(failed ? 1 : 0);
