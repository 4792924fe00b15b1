// The 3D view: a three.js scene in the task's world frame (z up, metres), with frames as
// axis triads, obstacles, paths and an arm loaded from its URDF (urdf-loader).

import * as THREE from "./vendor/three/build/three.module.js";
import { OrbitControls } from "./vendor/three/examples/jsm/controls/OrbitControls.js";
import { STLLoader } from "./vendor/three/examples/jsm/loaders/STLLoader.js";
import URDFLoader from "./vendor/urdf-loader/src/URDFLoader.js";
import { bytes } from "./api.js";
import { poseMatrix } from "./poses.js";

const AXES = [new THREE.Color(0xd33c3c), new THREE.Color(0x2f9e44), new THREE.Color(0x2f6fd3)];
const FAILED = new THREE.Color(0xff1f1f);

// Lines every `step` m over [-half, half]² in the xy plane, cut into `step`-long pieces: a
// line that reaches behind the camera is dropped whole by some software renderers
// (SwiftShader), which left only the far floor drawn, as a band at the top of the view.
function floorGrid(half, step, color) {
  const n = Math.round((2 * half) / step);
  const points = [];
  for (let i = 0; i <= n; i += 1) {
    const a = -half + i * step;
    for (let k = 0; k < n; k += 1) {
      const b = -half + k * step;
      points.push(a, b, 0, a, b + step, 0, b, a, 0, b + step, a, 0);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.Float32BufferAttribute(points, 3));
  const grid = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color }));
  grid.name = "floor";
  return grid;
}

export class Viewer {
  constructor(container) {
    this.container = container;
    this.software = softwareRendering();
    // without a GPU (SwiftShader: VMs, remote desktops, headless) multisampling halves
    // the frame rate; the edges are left jagged there instead
    this.renderer = new THREE.WebGLRenderer({ antialias: !this.software, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(this.software ? 1 : Math.min(window.devicePixelRatio || 1, 2));
    container.append(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf4f6f8);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 200);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(1.4, -1.2, 1.0);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0, 0.3);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);
    // the floor (the world's xy plane): 10 cm lines, each metre darker
    this.scene.add(floorGrid(3, 0.1, 0xb4bcc5), floorGrid(3, 1, 0x6c7680));
    this.scene.add(triads([new THREE.Matrix4()], 0.15));
    this.layers = {};
    this.onFrame = null;
    this.frameTimes = [];
    this.running = true;
    const resize = () => {
      const w = container.clientWidth || 600;
      const h = container.clientHeight || 400;
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    };
    this.resizer = new ResizeObserver(resize);
    this.resizer.observe(container);
    resize();
    const loop = (now) => {
      if (!this.running) return;
      this.frameTimes.push(now);
      while (this.frameTimes.length && now - this.frameTimes[0] > 1000) this.frameTimes.shift();
      if (this.onFrame) this.onFrame(now);
      this.controls.update();
      this.renderer.render(this.scene, this.camera);
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  // Frames drawn in the last second.
  get fps() {
    return this.frameTimes.length;
  }

  set(name, object) {
    if (this.layers[name]) {
      this.scene.remove(this.layers[name]);
      dispose(this.layers[name]);
    }
    this.layers[name] = object;
    if (object) this.scene.add(object);
  }

  // Target frames as triads (`failed`: indices drawn red), with the path through them.
  setFrames(name, frames, { size = 0.03, failed = new Set(), path = true } = {}) {
    const group = new THREE.Group();
    group.add(triads(frames.map((f) => poseMatrix(f)), size, failed));
    if (path && frames.length > 1) {
      group.add(polyline(frames.map((f) => new THREE.Vector3(...f.xyz)), 0x7a8594));
    }
    this.set(name, group);
  }

  setPath(name, points, color = 0xe8590c) {
    this.set(name, points.length > 1 ? polyline(points, color, 2) : null);
  }

  setObstacles(obstacles) {
    const group = new THREE.Group();
    const material = new THREE.MeshStandardMaterial({
      color: 0xb08968, transparent: true, opacity: 0.55, depthWrite: false,
    });
    for (const o of obstacles || []) {
      let geometry = null;
      if (o.box) geometry = new THREE.BoxGeometry(...o.box.size);
      else if (o.sphere) geometry = new THREE.SphereGeometry(o.sphere.radius, 32, 16);
      else if (o.cylinder) {
        geometry = new THREE.CylinderGeometry(o.cylinder.radius, o.cylinder.radius, o.cylinder.length, 32);
        geometry.rotateX(Math.PI / 2); // the task's cylinders stand along their z axis
      } else if (o.mesh) {
        const data = Uint8Array.from(atob(o.mesh.stl_base64), (c) => c.charCodeAt(0));
        geometry = new STLLoader().parse(data.buffer);
        const s = o.mesh.scale ?? 1;
        geometry.scale(s, s, s);
      }
      if (!geometry) continue;
      const mesh = new THREE.Mesh(geometry, material);
      mesh.name = o.name;
      mesh.applyMatrix4(poseMatrix(o.pose || {}));
      group.add(mesh);
    }
    this.set("obstacles", group);
  }

  setBase(pose) {
    this.set("base", triads([poseMatrix(pose || {})], 0.12));
    this.setRegion(pose);
  }

  // A base region (`base.region`): the box of the base origin's positions around its xyz
  // (edges along the world axes) and, for a yaw range, an arc from its least to its most.
  setRegion(base) {
    const region = base && base.region;
    if (!region) {
      this.set("region", null);
      return;
    }
    const group = new THREE.Group();
    group.name = "base region";
    const centre = new THREE.Vector3(...(base.xyz || [0, 0, 0]));
    const [hx, hy, hz] = (region.size_m || [0, 0, 0]).map((s) => (Number.isFinite(s) ? s / 2 : 0));
    const corners = [];
    for (let k = 0; k < 8; k += 1) {
      corners.push(new THREE.Vector3(k & 1 ? hx : -hx, k & 2 ? hy : -hy, k & 4 ? hz : -hz).add(centre));
    }
    const edges = [[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7], [0, 4], [1, 5], [2, 6], [3, 7]];
    const geometry = new THREE.BufferGeometry().setFromPoints(edges.flatMap(([a, b]) => [corners[a], corners[b]]));
    const box = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: 0x1c7ed6 }));
    box.name = "region box";
    box.userData.size = [2 * hx, 2 * hy, 2 * hz];
    group.add(box);
    const [lo, hi] = region.yaw_rad || [0, 0];
    if (Number.isFinite(lo) && Number.isFinite(hi) && hi > lo) {
      const heading = new THREE.Euler().setFromRotationMatrix(poseMatrix(base)).z;
      const points = Array.from({ length: 33 }, (_, i) => {
        const a = heading + lo + ((hi - lo) * i) / 32;
        return new THREE.Vector3(0.18 * Math.cos(a), 0.18 * Math.sin(a), 0).add(centre);
      });
      const arc = polyline([centre, ...points, centre], 0x1c7ed6);
      arc.name = "region yaw";
      arc.userData.yaw = [lo, hi];
      group.add(arc);
    }
    this.set("region", group);
  }

  // What the preview draws of the base region: the box's size (m) and the yaw range (rad).
  region() {
    const group = this.layers.region;
    if (!group) return null;
    const box = group.getObjectByName("region box");
    const arc = group.getObjectByName("region yaw");
    return { size_m: box.userData.size, yaw_rad: arc ? arc.userData.yaw : null };
  }

  // The share (0 to 1) of the corners of everything drawn's bounding box that the camera sees.
  framed() {
    const box = new THREE.Box3();
    for (const object of Object.values(this.layers)) if (object) box.expandByObject(object);
    if (box.isEmpty()) return 1;
    this.camera.updateMatrixWorld();
    let seen = 0;
    for (let k = 0; k < 8; k += 1) {
      const corner = new THREE.Vector3(k & 1 ? box.max.x : box.min.x, k & 2 ? box.max.y : box.min.y, k & 4 ? box.max.z : box.min.z);
      const p = corner.project(this.camera);
      if (Math.abs(p.x) <= 1 && Math.abs(p.y) <= 1 && p.z <= 1) seen += 1;
    }
    return seen / 8;
  }

  // Point the camera at everything drawn.
  fit() {
    const box = new THREE.Box3();
    for (const object of Object.values(this.layers)) if (object) box.expandByObject(object);
    if (box.isEmpty()) return;
    // far enough that the box's bounding sphere fits the narrower of the two view angles
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const vertical = (this.camera.fov * Math.PI) / 180;
    const horizontal = 2 * Math.atan(Math.tan(vertical / 2) * this.camera.aspect);
    const distance = (1.05 * Math.max(sphere.radius, 0.15)) / Math.sin(Math.min(vertical, horizontal) / 2);
    this.controls.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).add(new THREE.Vector3(0.75, -0.65, 0.5).normalize().multiplyScalar(distance));
    this.camera.near = distance / 100;
    this.camera.far = Math.max(distance * 20, 30); // the floor grid too
    this.camera.updateProjectionMatrix();
  }

  // The arm of a package: its URDF (text) and meshes from `base` (the package's files).
  async loadRobot(urdf, base) {
    const loader = new URDFLoader();
    const pending = [];
    loader.packages = (name) => `${base}`; // package://NAME/x → <package files>/x
    loader.loadMeshCb = (path, _manager, material, done) => {
      pending.push(
        bytes(path).then(
          (buffer) => done(new THREE.Mesh(new STLLoader().parse(buffer),
            material || new THREE.MeshStandardMaterial({ color: 0x868e96 }))),
          (error) => done(null, error),
        ),
      );
    };
    const robot = loader.parse(urdf);
    await Promise.all(pending);
    robot.traverse((o) => {
      if (o.isMesh && o.material) o.material.side = THREE.DoubleSide;
    });
    this.set("robot", robot);
    return robot;
  }

  dispose() {
    this.running = false;
    this.resizer.disconnect();
    this.controls.dispose();
    for (const object of Object.values(this.layers)) if (object) dispose(object);
    this.renderer.dispose();
    this.renderer.domElement.remove();
  }
}

// Whether WebGL runs on the CPU (no GPU): asked once, of a throwaway context.
let software = null;
function softwareRendering() {
  if (software === null) {
    const gl = document.createElement("canvas").getContext("webgl2");
    const info = gl && gl.getExtension("WEBGL_debug_renderer_info");
    const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
    software = /swiftshader|llvmpipe|software/i.test(name);
    gl?.getExtension("WEBGL_lose_context")?.loseContext();
  }
  return software;
}

function triads(matrices, size, failed = new Set()) {
  const positions = [];
  const colors = [];
  const origin = new THREE.Vector3();
  const tip = new THREE.Vector3();
  matrices.forEach((m, i) => {
    origin.setFromMatrixPosition(m);
    for (let axis = 0; axis < 3; axis++) {
      tip.setFromMatrixColumn(m, axis).normalize().multiplyScalar(size).add(origin);
      positions.push(origin.x, origin.y, origin.z, tip.x, tip.y, tip.z);
      const c = failed.has(i) ? FAILED : AXES[axis];
      colors.push(c.r, c.g, c.b, c.r, c.g, c.b);
    }
  });
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.Float32BufferAttribute(positions, 3));
  geometry.setAttribute("color", new THREE.Float32BufferAttribute(colors, 3));
  const group = new THREE.Group();
  group.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ vertexColors: true })));
  if (failed.size) {
    const dots = matrices.filter((_, i) => failed.has(i)).map((m) => new THREE.Vector3().setFromMatrixPosition(m));
    const points = new THREE.BufferGeometry().setFromPoints(dots);
    group.add(new THREE.Points(points, new THREE.PointsMaterial({ color: FAILED, size: 8, sizeAttenuation: false })));
  }
  return group;
}

function polyline(points, color, width = 1) {
  const geometry = new THREE.BufferGeometry().setFromPoints(points);
  return new THREE.Line(geometry, new THREE.LineBasicMaterial({ color, linewidth: width }));
}

function dispose(object) {
  object.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) [].concat(o.material).forEach((m) => m.dispose());
  });
}
