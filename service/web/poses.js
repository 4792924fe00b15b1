// Poses and the designer's trajectory primitives. Frames are the API's: {xyz (m),
// quat_xyzw}. A primitive's tool frames point the tool's z axis into the surface (the
// opposite of the surface normal) and its x axis along the direction of travel.

import { Euler, Matrix4, Quaternion, Vector3 } from "./vendor/three/build/three.module.js";

export function poseMatrix(pose = {}) {
  const [x, y, z] = pose.xyz || [0, 0, 0];
  const q = new Quaternion();
  if (pose.quat_xyzw) {
    const [qx, qy, qz, qw] = pose.quat_xyzw;
    q.set(qx, qy, qz, qw).normalize();
  } else if (pose.rpy) {
    const [r, p, yaw] = pose.rpy; // URDF order: R = Rz(yaw) Ry(pitch) Rx(roll)
    q.setFromEuler(new Euler(r, p, yaw, "ZYX"));
  }
  return new Matrix4().compose(new Vector3(x, y, z), q, new Vector3(1, 1, 1));
}

const round = (v, digits = 9) => Number(v.toFixed(digits));

// A frame at `position` whose z axis is `toolZ` and whose x axis is `travel` made
// perpendicular to it (any perpendicular when travel is along toolZ).
export function toolFrame(position, toolZ, travel) {
  const z = new Vector3(...toolZ).normalize();
  let x = new Vector3(...travel);
  x.addScaledVector(z, -x.dot(z));
  if (x.lengthSq() < 1e-12) x = perpendicular(z);
  x.normalize();
  const y = new Vector3().crossVectors(z, x);
  const q = new Quaternion().setFromRotationMatrix(new Matrix4().makeBasis(x, y, z));
  return {
    xyz: position.map((v) => round(v)),
    quat_xyzw: [q.x, q.y, q.z, q.w].map((v) => round(v)),
  };
}

export function perpendicular(n) {
  const axis = Math.abs(n.x) < 0.9 ? new Vector3(1, 0, 0) : new Vector3(0, 1, 0);
  return axis.addScaledVector(n, -axis.dot(n)).normalize();
}

function inPlane(normal) {
  const n = new Vector3(...normal).normalize();
  const u = perpendicular(n);
  const v = new Vector3().crossVectors(n, u);
  return { n, u, v };
}

// A straight line from a to b, `n` frames, the surface's normal `normal`.
export function line({ a, b, normal = [0, 0, 1], n = 10 }) {
  const A = new Vector3(...a);
  const B = new Vector3(...b);
  const travel = new Vector3().subVectors(B, A).toArray();
  const toolZ = new Vector3(...normal).negate().toArray();
  return Array.from({ length: n }, (_, i) => {
    const p = A.clone().lerp(B, n === 1 ? 0 : i / (n - 1));
    return toolFrame(p.toArray(), toolZ, travel);
  });
}

// An arc (or a circle: 0 to 360) about `center` in the plane of `normal`, radius `radius`,
// from `start_deg` to `end_deg` (measured from the plane's first axis), `n` frames.
export function arc({ center, normal = [0, 0, 1], radius, start_deg = 0, end_deg = 360, n = 24 }) {
  const { n: axis, u, v } = inPlane(normal);
  const c = new Vector3(...center);
  const sign = end_deg >= start_deg ? 1 : -1;
  const toolZ = axis.clone().negate().toArray();
  const closed = Math.abs(end_deg - start_deg) >= 360;
  const steps = closed ? n : n - 1;
  return Array.from({ length: n }, (_, i) => {
    const deg = start_deg + ((end_deg - start_deg) * i) / Math.max(steps, 1);
    const t = (deg * Math.PI) / 180;
    const p = c.clone().addScaledVector(u, radius * Math.cos(t)).addScaledVector(v, radius * Math.sin(t));
    const tangent = u.clone().multiplyScalar(-Math.sin(t)).addScaledVector(v, Math.cos(t));
    return toolFrame(p.toArray(), toolZ, tangent.multiplyScalar(sign).toArray());
  });
}

// A closed outline through `points` (on the plane of `normal`), corners rounded to
// `corner_radius`, `n` frames spaced evenly along it.
export function outline({ points, normal = [0, 0, 1], corner_radius = 0, n = 40 }) {
  const P = points.map((p) => new Vector3(...p));
  if (P.length < 3) throw new Error("an outline needs at least 3 points");
  const dense = [];
  for (let i = 0; i < P.length; i++) {
    const prev = P[(i + P.length - 1) % P.length];
    const here = P[i];
    const next = P[(i + 1) % P.length];
    const a = new Vector3().subVectors(prev, here);
    const b = new Vector3().subVectors(next, here);
    const angle = a.angleTo(b);
    const room = Math.min(a.length(), b.length()) / 2;
    const cut = corner_radius > 0 && angle > 1e-6 ? Math.min(corner_radius / Math.tan(angle / 2), room) : 0;
    if (cut <= 0) {
      dense.push(here.clone());
      continue;
    }
    const start = here.clone().addScaledVector(a.normalize(), cut);
    const end = here.clone().addScaledVector(b.normalize(), cut);
    for (let k = 0; k <= 16; k++) { // a quadratic Bézier through the corner: tangent at both ends
      const t = k / 16;
      const p = start.clone().multiplyScalar((1 - t) ** 2)
        .addScaledVector(here, 2 * (1 - t) * t).addScaledVector(end, t * t);
      dense.push(p);
    }
  }
  dense.push(dense[0].clone()); // closed
  const lengths = [0];
  for (let i = 1; i < dense.length; i++) lengths.push(lengths[i - 1] + dense[i].distanceTo(dense[i - 1]));
  const total = lengths[lengths.length - 1];
  const toolZ = new Vector3(...normal).normalize().negate().toArray();
  const frames = [];
  let j = 1;
  for (let i = 0; i < n; i++) {
    const s = (total * i) / n;
    while (j < dense.length - 1 && lengths[j] < s) j++;
    const span = lengths[j] - lengths[j - 1] || 1;
    const p = dense[j - 1].clone().lerp(dense[j], (s - lengths[j - 1]) / span);
    const travel = new Vector3().subVectors(dense[j], dense[j - 1]);
    frames.push(toolFrame(p.toArray(), toolZ, travel.toArray()));
  }
  return frames;
}

// Frame times: t spaced evenly over `duration` seconds.
export function timed(frames, duration) {
  const n = frames.length;
  return frames.map((f, i) => ({ ...f, t: round(n === 1 ? 0 : (duration * i) / (n - 1), 6) }));
}
