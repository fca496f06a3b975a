// The 2D map: occupancy grid, grown obstacles, robot, path, trajectory, goal, sonar cones and the
// exploration (frontiers, the chosen viewpoint) on a canvas with pan (drag), zoom (wheel) and
// clicks in map coordinates.

const COLORS = {
  unknown: [142, 151, 159],
  free: [245, 245, 239],
  occupied: [32, 36, 42],
  grown: [240, 160, 64],
};

// The exploration layer (the state's "exploration"): open frontier cells opaque, those given up
// fainter, the chosen view as a marker with its heading and the camera's floor footprint.
const EXPLORE = {
  open: 'rgb(0, 200, 230)',
  givenUp: 'rgba(150, 70, 200, 0.45)',
  view: '#d35400',
  footprint: 'rgba(211, 84, 0, 0.12)',
  unreachable: 'rgba(150, 70, 200, 0.8)',
};

export class MapView {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.map = null;  // {width, height, resolution_m, origin, data}
    this.grown = null;
    this.showGrown = false;
    this.showSonar = true;
    this.showTruth = false;
    this.showExploration = true;
    this.state = null;
    this.view = {cx: 0, cy: 0, scale: 40};  // map point at the canvas centre; px per metre
    this.image = document.createElement('canvas');
    this.fitted = false;
    this.poseDrag = null;  // {from: [x,y], to: [x,y]} while setting a pose
    this.draws = 0;
    this.onRequestDraw = () => {};
  }

  // Canvas pixel size follows its CSS size.
  resize() {
    const r = this.canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(r.width * dpr));
    const h = Math.max(1, Math.round(r.height * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    this.dpr = dpr;
  }

  setMap(map, grown) {
    this.map = map;
    this.grown = grown;
    this.rebuildImage();
    if (!this.fitted) this.fit();
  }

  rebuildImage() {
    const m = this.map;
    if (!m) return;
    this.image.width = m.width;
    this.image.height = m.height;
    const ictx = this.image.getContext('2d');
    const img = ictx.createImageData(m.width, m.height);
    const grown = this.showGrown && this.grown && this.grown.width === m.width &&
        this.grown.height === m.height ? this.grown.data : null;
    for (let y = 0; y < m.height; ++y) {
      const row = (m.height - 1 - y) * m.width;  // image row 0 is the top of the map
      for (let x = 0; x < m.width; ++x) {
        const i = y * m.width + x;
        const v = m.data[i];
        let c = v === 2 ? COLORS.occupied : v === 1 ? COLORS.free : COLORS.unknown;
        if (grown && v !== 2 && grown[i] === 2) c = COLORS.grown;
        const o = (row + x) * 4;
        img.data[o] = c[0];
        img.data[o + 1] = c[1];
        img.data[o + 2] = c[2];
        img.data[o + 3] = 255;
      }
    }
    ictx.putImageData(img, 0, 0);
  }

  fit() {
    const m = this.map;
    if (!m) return;
    this.resize();
    const wm = m.width * m.resolution_m;
    const hm = m.height * m.resolution_m;
    this.view.cx = m.origin[0] + wm / 2;
    this.view.cy = m.origin[1] + hm / 2;
    this.view.scale = 0.95 * Math.min(this.canvas.width / wm, this.canvas.height / hm);
    this.fitted = true;
  }

  // Map metres -> canvas pixels (device pixels) and back.
  toCanvas(x, y) {
    const v = this.view;
    return [(x - v.cx) * v.scale + this.canvas.width / 2, this.canvas.height / 2 - (y - v.cy) * v.scale];
  }
  toMap(px, py) {
    const v = this.view;
    return [(px - this.canvas.width / 2) / v.scale + v.cx, (this.canvas.height / 2 - py) / v.scale + v.cy];
  }
  // CSS pixels relative to the canvas (for events and tests).
  toClient(x, y) {
    const [px, py] = this.toCanvas(x, y);
    return [px / this.dpr, py / this.dpr];
  }
  fromEvent(e) {
    const r = this.canvas.getBoundingClientRect();
    return this.toMap((e.clientX - r.left) * this.dpr, (e.clientY - r.top) * this.dpr);
  }

  pan(dxCss, dyCss) {
    this.view.cx -= (dxCss * this.dpr) / this.view.scale;
    this.view.cy += (dyCss * this.dpr) / this.view.scale;
  }
  zoomAt(e, factor) {
    const before = this.fromEvent(e);
    this.view.scale = Math.min(2000, Math.max(2, this.view.scale * factor));
    const after = this.fromEvent(e);
    this.view.cx += before[0] - after[0];
    this.view.cy += before[1] - after[1];
  }

  polyline(points, color, width) {
    if (!points || points.length < 2) return;
    const ctx = this.ctx;
    ctx.strokeStyle = color;
    ctx.lineWidth = width * this.dpr;
    ctx.lineJoin = 'round';
    ctx.beginPath();
    points.forEach(([x, y], i) => {
      const [px, py] = this.toCanvas(x, y);
      if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
    });
    ctx.stroke();
  }

  robot(pose, radius, fill, stroke) {
    const ctx = this.ctx;
    const [px, py] = this.toCanvas(pose.x, pose.y);
    const r = Math.max(4 * this.dpr, radius * this.view.scale);
    ctx.fillStyle = fill;
    ctx.strokeStyle = stroke;
    ctx.lineWidth = 2 * this.dpr;
    ctx.beginPath();
    ctx.arc(px, py, r, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(px, py);
    ctx.lineTo(px + 1.6 * r * Math.cos(pose.yaw_rad), py - 1.6 * r * Math.sin(pose.yaw_rad));
    ctx.stroke();
  }

  sonar(s) {
    const ctx = this.ctx;
    const half = s.sonar.beam_width_rad / 2;
    const c = Math.cos(s.pose.yaw_rad), sn = Math.sin(s.pose.yaw_rad);
    for (const r of s.sonar.readings) {
      const sx = s.pose.x + c * r.x - sn * r.y;
      const sy = s.pose.y + sn * r.x + c * r.y;
      const yaw = s.pose.yaw_rad + r.yaw_rad;
      const [px, py] = this.toCanvas(sx, sy);
      const rr = r.range_m * this.view.scale;
      const echo = r.range_m < s.sonar.max_range_m - 1e-3;
      ctx.fillStyle = echo ? 'rgba(200, 60, 160, 0.18)' : 'rgba(120, 120, 200, 0.08)';
      ctx.strokeStyle = echo ? 'rgba(200, 60, 160, 0.7)' : 'rgba(120, 120, 200, 0.25)';
      ctx.lineWidth = 1 * this.dpr;
      ctx.beginPath();
      ctx.moveTo(px, py);
      // Canvas angles run clockwise (y down): negate.
      ctx.arc(px, py, rr, -(yaw + half), -(yaw - half));
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
    }
  }

  // Frontier cells as squares of one map cell (at least 2 px), the open ones over the others.
  frontiers(e) {
    const ctx = this.ctx;
    const res = this.map ? this.map.resolution_m : 0.05;
    // Whole device pixels, so every cell shows its colour unblended.
    const side = Math.max(2, Math.round(Math.max(2 * this.dpr, res * this.view.scale)));
    for (const open of [false, true]) {
      ctx.fillStyle = open ? EXPLORE.open : EXPLORE.givenUp;
      for (const f of e.frontiers) {
        if ((f.fate === 'open') !== open) continue;
        for (const [x, y] of f.cells) {
          const [px, py] = this.toCanvas(x, y);
          ctx.fillRect(Math.round(px - side / 2), Math.round(py - side / 2), side, side);
        }
      }
    }
    // Viewpoints no plan reached: small crosses.
    const d = 4 * this.dpr;
    ctx.strokeStyle = EXPLORE.unreachable;
    ctx.lineWidth = 1.5 * this.dpr;
    ctx.beginPath();
    for (const [x, y] of e.unreachable) {
      const [px, py] = this.toCanvas(x, y);
      ctx.moveTo(px - d, py - d); ctx.lineTo(px + d, py + d);
      ctx.moveTo(px + d, py - d); ctx.lineTo(px - d, py + d);
    }
    ctx.stroke();
  }

  // The chosen view: its footprint, a line to the frontier it looks at, the viewpoint and heading.
  viewpoint(e) {
    const v = e.view;
    if (!v) return;
    const ctx = this.ctx;
    if (v.outline.length >= 3) {
      ctx.fillStyle = EXPLORE.footprint;
      ctx.strokeStyle = EXPLORE.view;
      ctx.lineWidth = 1 * this.dpr;
      ctx.beginPath();
      v.outline.forEach(([x, y], i) => {
        const [px, py] = this.toCanvas(x, y);
        if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
      });
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
    }
    const [px, py] = this.toCanvas(v.pose.x, v.pose.y);
    const target = e.frontiers[v.frontier];
    if (target) {
      const [tx, ty] = this.toCanvas(target.centroid[0], target.centroid[1]);
      ctx.setLineDash([4 * this.dpr, 4 * this.dpr]);
      ctx.strokeStyle = EXPLORE.view;
      ctx.beginPath();
      ctx.moveTo(px, py);
      ctx.lineTo(tx, ty);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    const r = 6 * this.dpr;
    const yaw = v.pose.yaw_rad;
    ctx.fillStyle = EXPLORE.view;
    ctx.strokeStyle = EXPLORE.view;
    ctx.lineWidth = 2.5 * this.dpr;
    ctx.beginPath();
    ctx.arc(px, py, r, 0, 2 * Math.PI);
    ctx.fill();
    const hx = px + 3.5 * r * Math.cos(yaw), hy = py - 3.5 * r * Math.sin(yaw);
    ctx.beginPath();
    ctx.moveTo(px, py);
    ctx.lineTo(hx, hy);
    ctx.moveTo(hx, hy);
    ctx.lineTo(hx - r * Math.cos(yaw - 0.5), hy + r * Math.sin(yaw - 0.5));
    ctx.moveTo(hx, hy);
    ctx.lineTo(hx - r * Math.cos(yaw + 0.5), hy + r * Math.sin(yaw + 0.5));
    ctx.stroke();
  }

  draw() {
    this.resize();
    const ctx = this.ctx;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#7d8790';
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    const m = this.map;
    if (m) {
      const [x0, y1] = this.toCanvas(m.origin[0], m.origin[1] + m.height * m.resolution_m);
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(this.image, x0, y1, m.width * m.resolution_m * this.view.scale,
          m.height * m.resolution_m * this.view.scale);
    }
    const s = this.state;
    if (s) {
      const explore = this.showExploration ? s.exploration : null;
      if (explore) this.frontiers(explore);
      if (this.showSonar && s.sonar) this.sonar(s);
      this.polyline(s.trajectory, '#1ea35a', 2);
      this.polyline(s.path, '#1f6fd0', 3);
      if (explore) this.viewpoint(explore);
      if (s.goal) {
        const [gx, gy] = this.toCanvas(s.goal[0], s.goal[1]);
        const d = 8 * this.dpr;
        ctx.strokeStyle = '#d0202a';
        ctx.lineWidth = 3 * this.dpr;
        ctx.beginPath();
        ctx.moveTo(gx - d, gy - d); ctx.lineTo(gx + d, gy + d);
        ctx.moveTo(gx + d, gy - d); ctx.lineTo(gx - d, gy + d);
        ctx.stroke();
      }
      if (this.showTruth && s.true_pose) {
        this.robot(s.true_pose, s.robot_radius_m, 'rgba(255,255,255,0.3)', '#777');
      }
      this.robot(s.pose, s.robot_radius_m, 'rgba(255, 196, 0, 0.85)', '#6b4a00');
    }
    if (this.poseDrag) {
      const [ax, ay] = this.toCanvas(...this.poseDrag.from);
      const [bx, by] = this.toCanvas(...this.poseDrag.to);
      ctx.strokeStyle = '#7a20c0';
      ctx.lineWidth = 3 * this.dpr;
      ctx.beginPath();
      ctx.arc(ax, ay, 6 * this.dpr, 0, 2 * Math.PI);
      ctx.moveTo(ax, ay);
      ctx.lineTo(bx, by);
      ctx.stroke();
    }
    this.draws += 1;
  }
}
