// The paper's virtual model: the map's obstacle cells extruded into walls, the robot and its
// path, in three.js (bundled; z is up, as in the map frame).
import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';

const WALL_HEIGHT_M = 0.8;

export class View3D {
  constructor(container, note) {
    this.container = container;
    this.note = note;
    this.ok = false;
    try {
      this.renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    } catch (e) {
      note.textContent = '3D view unavailable: no WebGL in this browser';
      return;
    }
    this.ok = true;
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xcfd6dc);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.05, 500);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-6, -8, 9);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(5, -8, 12);
    this.scene.add(sun);

    this.floor = null;
    this.walls = null;
    this.wallMaterial = new THREE.MeshLambertMaterial({color: 0xb9a58a});
    this.robot = new THREE.Group();
    const body = new THREE.Mesh(new THREE.CylinderGeometry(1, 1, 0.25, 32),
        new THREE.MeshLambertMaterial({color: 0xffc400}));
    body.rotation.x = Math.PI / 2;
    body.position.z = 0.15;
    const nose = new THREE.Mesh(new THREE.BoxGeometry(0.9, 0.18, 0.1),
        new THREE.MeshLambertMaterial({color: 0x6b4a00}));
    nose.position.set(0.55, 0, 0.3);
    const mast = new THREE.Mesh(new THREE.BoxGeometry(0.12, 0.12, 0.9),
        new THREE.MeshLambertMaterial({color: 0x444444}));
    mast.position.set(0.2, 0, 0.7);
    this.robot.add(body, nose, mast);
    this.scene.add(this.robot);
    this.path = this.makeLine(0x1f6fd0);
    this.trajectory = this.makeLine(0x1ea35a);
    this.goal = new THREE.Mesh(new THREE.ConeGeometry(0.12, 0.4, 16),
        new THREE.MeshLambertMaterial({color: 0xd0202a}));
    this.goal.rotation.x = -Math.PI / 2;
    this.goal.visible = false;
    this.scene.add(this.goal);
    this.frames = 0;
    this.centred = false;
  }

  makeLine(color) {
    const line = new THREE.Line(new THREE.BufferGeometry(),
        new THREE.LineBasicMaterial({color, linewidth: 2}));
    this.scene.add(line);
    return line;
  }

  resize() {
    if (!this.ok) return;
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // Walls: one box per horizontal run of occupied cells (few boxes, not one per cell).
  setMap(map) {
    if (!this.ok || !map) return;
    if (this.walls) {
      this.scene.remove(this.walls);
      this.walls.geometry.dispose();
    }
    if (this.floor) {
      this.scene.remove(this.floor);
      this.floor.geometry.dispose();
    }
    const r = map.resolution_m;
    const [ox, oy] = map.origin;
    const runs = [];
    for (let y = 0; y < map.height; ++y) {
      let start = -1;
      for (let x = 0; x <= map.width; ++x) {
        const occ = x < map.width && map.data[y * map.width + x] === 2;
        if (occ && start < 0) start = x;
        if (!occ && start >= 0) {
          runs.push([start, x, y]);
          start = -1;
        }
      }
    }
    const geometry = new THREE.BoxGeometry(1, 1, 1);
    this.walls = new THREE.InstancedMesh(geometry, this.wallMaterial, Math.max(1, runs.length));
    this.walls.count = runs.length;
    const m = new THREE.Matrix4();
    runs.forEach(([x0, x1, y], i) => {
      const len = (x1 - x0) * r;
      m.makeScale(len, r, WALL_HEIGHT_M);
      m.setPosition(ox + x0 * r + len / 2, oy + (y + 0.5) * r, WALL_HEIGHT_M / 2);
      this.walls.setMatrixAt(i, m);
    });
    this.walls.instanceMatrix.needsUpdate = true;
    this.scene.add(this.walls);

    // The floor: known-free cells light, unknown darker, as a texture.
    const tex = new Uint8Array(map.width * map.height * 4);
    for (let i = 0; i < map.width * map.height; ++i) {
      const v = map.data[i];
      const c = v === 1 ? [235, 235, 228] : v === 2 ? [90, 80, 70] : [150, 158, 166];
      tex.set([c[0], c[1], c[2], 255], i * 4);
    }
    const texture = new THREE.DataTexture(tex, map.width, map.height, THREE.RGBAFormat);
    texture.magFilter = THREE.NearestFilter;
    texture.needsUpdate = true;
    const wm = map.width * r, hm = map.height * r;
    this.floor = new THREE.Mesh(new THREE.PlaneGeometry(wm, hm),
        new THREE.MeshLambertMaterial({map: texture}));
    this.floor.position.set(ox + wm / 2, oy + hm / 2, 0);
    this.scene.add(this.floor);
    this.runs = runs.length;
    this.render();
  }

  setLine(line, points, z) {
    const flat = new Float32Array((points || []).length * 3);
    (points || []).forEach(([x, y], i) => flat.set([x, y, z], i * 3));
    line.geometry.dispose();
    line.geometry = new THREE.BufferGeometry();
    line.geometry.setAttribute('position', new THREE.BufferAttribute(flat, 3));
  }

  setState(s) {
    if (!this.ok || !s) return;
    const radius = s.robot_radius_m || 0.25;
    this.robot.scale.set(radius, radius, 1);
    this.robot.children[0].scale.set(1, 1, 1);
    this.robot.position.set(s.pose.x, s.pose.y, 0);
    this.robot.rotation.z = s.pose.yaw_rad;
    this.setLine(this.path, s.path, 0.05);
    this.setLine(this.trajectory, s.trajectory, 0.03);
    this.goal.visible = !!s.goal;
    if (s.goal) this.goal.position.set(s.goal[0], s.goal[1], 0.2);
    if (!this.centred) {
      this.controls.target.set(s.pose.x, s.pose.y, 0);
      this.camera.position.set(s.pose.x - 5, s.pose.y - 7, 8);
      this.controls.update();
      this.centred = true;
    }
    this.render();
  }

  render() {
    if (!this.ok) return;
    this.renderer.render(this.scene, this.camera);
    this.frames += 1;
  }
}
