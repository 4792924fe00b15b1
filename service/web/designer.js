// The task designer: a form that builds a task from primitives (lines, arcs, outlines),
// the same task as JSON beside it (both editable), live validation against the API's
// task schema with each error beside its field, and a 3D preview.

import { ApiError, catalogLabel, get, post } from "./api.js";
import { notify } from "./app.js";
import { arc, line, outline, timed, toolFrame } from "./poses.js";
import { Viewer } from "./scene.js";
import { validate } from "./schema.js";
import { el } from "./dom.js";


const PRIMITIVES = {
  goal: { label: "Reach goal", params: { at: [0.3, 0, 0.15], normal: [0, 0, 1] }, n: 1 },
  line: { label: "Line", params: { a: [0.3, -0.1, 0.1], b: [0.3, 0.1, 0.1], normal: [0, 0, 1] }, n: 8 },
  arc: {
    label: "Arc or circle",
    params: { center: [0.3, 0, 0.1], normal: [0, 0, 1], radius: 0.08, start_deg: 0, end_deg: 180 },
    n: 16,
  },
  outline: {
    label: "Outline",
    params: {
      points: [[0.25, -0.1, 0.1], [0.4, -0.1, 0.1], [0.4, 0.1, 0.1], [0.25, 0.1, 0.1]],
      normal: [0, 0, 1],
      corner_radius: 0.03,
    },
    n: 40,
  },
};

function defaultState() {
  return {
    name: "my-task",
    catalog: "hebi-x",
    end_effector: "welding-torch",
    base: { xyz: [0, 0, 0], rpy: [0, 0, 0] },
    trajectories: [newTrajectory("line", 0)],
    tolerance: { position: 0.002, orientation: 0.035, free_axis: "z" },
    obstacles: [],
    payload: { mass: 0, com: [0, 0, 0] },
    objective: "count",
    cycle_time_s: null,
    clearance_m: 0,
    order: "as_listed",
    home: { mode: "none", pose: { xyz: [0.25, 0, 0.3], rpy: [Math.PI, 0, 0] }, joints: "" },
    options: { time_limit: 60, epsilon: 0 },
  };
}

// a reach goal: one frame at `at`, the tool along -normal (its x along the world's x)
function goal({ at, normal }) {
  return [toolFrame(at, normal.map((v) => -v), [1, 0, 0])];
}

// the designer's lexicographic objectives: fewest parts (or price, mass), then cycle time
const OBJECTIVES = [["count", "fewest parts"], ["price", "lowest price"], ["mass", "lightest"],
  ["count,cycle_time", "fewest parts, then the fastest cycle"],
  ["price,cycle_time", "lowest price, then the fastest cycle"]];

function newTrajectory(kind, index) {
  const p = PRIMITIVES[kind];
  return {
    kind,
    name: `${kind}-${index + 1}`,
    n: p.n,
    params: structuredClone(p.params),
    timing: { mode: "none", value: 5 },
    dwell_s: null,
    wrench: null,
  };
}

const SHAPES = {
  box: { size: [0.2, 0.2, 0.2] },
  cylinder: { radius: 0.05, length: 0.3 },
  sphere: { radius: 0.05 },
};

// state → the task JSON the API takes (trajectory primitives become frames)
function toTask(state) {
  const problems = [];
  const trajectories = state.trajectories.map((t, i) => {
    let frames = [];
    try {
      if (t.kind === "frames") frames = t.frames;
      else if (t.kind === "goal") frames = goal(t.params);
      else if (t.kind === "line") frames = line({ ...t.params, n: t.n });
      else if (t.kind === "arc") frames = arc({ ...t.params, n: t.n });
      else frames = outline({ ...t.params, n: t.n });
      if (t.kind !== "frames" && frames.some((f) => f.xyz.some((v) => !Number.isFinite(v)))) {
        throw new Error("a parameter is missing or not a number");
      }
    } catch (error) {
      problems.push({ field: `trajectories.${i}`, problem: error.message });
      frames = [];
    }
    const out = { name: t.name, frames };
    if (t.samples) out.samples = t.samples;
    if (t.timing.mode === "timed") out.frames = timed(frames, t.timing.value);
    if (t.timing.mode === "duration") out.duration_s = t.timing.value;
    if (t.timing.mode === "speed") out.max_tcp_speed_m_s = t.timing.value;
    if (t.dwell_s !== null && t.dwell_s !== undefined) out.dwell_s = t.dwell_s;
    if (t.wrench) out.wrench = t.wrench;
    return out;
  });
  const task = {
    name: state.name,
    base: state.base,
    end_effector: state.end_effector,
    trajectories,
    tolerance: state.tolerance,
    obstacles: state.obstacles.map((o) => {
      const shape = o.kind === "mesh" ? { stl_base64: o.stl_base64, scale: o.scale } : o.shape;
      return { name: o.name, [o.kind]: shape, pose: o.pose };
    }),
    payload: state.payload,
    objective: typeof state.objective === "string" && state.objective.includes(",")
      ? state.objective.split(",") : state.objective,
  };
  if (state.cycle_time_s !== null && state.cycle_time_s !== undefined) task.cycle_time_s = state.cycle_time_s;
  if (state.clearance_m !== 0) task.clearance_m = state.clearance_m;
  if (state.order !== "as_listed") task.order = state.order;
  if (state.home.mode === "pose") task.home = { pose: state.home.pose };
  if (state.home.mode === "joints") {
    const joints = state.home.joints.split(",").map((v) => v.trim()).filter((v) => v !== "").map(Number);
    task.home = { joints };
  }
  return { task, problems };
}

// JSON with one space of indent, lists of numbers on one line
export function pretty(value) {
  return JSON.stringify(value, null, 1).replace(/\[\s*(-?[\d.e+-]+(?:,\s*-?[\d.e+-]+)*)\s*\]/g,
    (_, inner) => `[${inner.split(/,\s*/).join(", ")}]`);
}

const positive = (v) => typeof v === "number" && v > 0;
const finite = (list) => Array.isArray(list) && list.every(Number.isFinite);

// whether an obstacle can be drawn (its sizes set and positive, its pose numbers)
function drawable(o) {
  const pose = o.pose || {};
  if (!finite(pose.xyz || [0, 0, 0]) || !finite(pose.rpy || pose.quat_xyzw || [0, 0, 0])) return false;
  if (o.box) return Array.isArray(o.box.size) && o.box.size.length === 3 && o.box.size.every(positive);
  if (o.sphere) return positive(o.sphere.radius);
  if (o.cylinder) return positive(o.cylinder.radius) && positive(o.cylinder.length);
  return Boolean(o.mesh && o.mesh.stl_base64);
}

// a task JSON → state (its trajectories kept as frames)
function fromTask(task, keep) {
  const state = defaultState();
  state.catalog = keep.catalog;
  state.options = keep.options;
  state.name = task.name ?? "task";
  state.end_effector = task.end_effector ?? "";
  state.base = { xyz: [0, 0, 0], ...(task.base || {}) };
  if (!state.base.rpy && !state.base.quat_xyzw) state.base.rpy = [0, 0, 0];
  state.trajectories = (task.trajectories || []).map((t, i) => {
    const frames = t.frames || [];
    const timing = t.duration_s ? { mode: "duration", value: t.duration_s }
      : t.max_tcp_speed_m_s ? { mode: "speed", value: t.max_tcp_speed_m_s }
      : { mode: "none", value: 5 };
    return { kind: "frames", name: t.name ?? `trajectory-${i + 1}`, frames, samples: t.samples, timing, n: frames.length,
      dwell_s: t.dwell_s ?? null, wrench: t.wrench ?? null };
  });
  state.tolerance = { position: 0.002, orientation: 0.035, free_axis: null, ...(task.tolerance || {}) };
  state.obstacles = (task.obstacles || []).map((o) => {
    const kind = ["box", "cylinder", "sphere", "mesh"].find((k) => o[k]);
    const pose = { xyz: [0, 0, 0], ...(o.pose || {}) };
    if (!pose.rpy && !pose.quat_xyzw) pose.rpy = [0, 0, 0];
    if (kind === "mesh") return { name: o.name, kind, stl_base64: o.mesh.stl_base64, scale: o.mesh.scale ?? 1, pose };
    return { name: o.name, kind: kind || "box", shape: o[kind] || structuredClone(SHAPES.box), pose };
  });
  state.payload = { mass: 0, com: [0, 0, 0], ...(task.payload || {}) };
  state.objective = Array.isArray(task.objective) ? task.objective.join(",") : task.objective ?? "count";
  state.cycle_time_s = task.cycle_time_s ?? null;
  state.clearance_m = task.clearance_m ?? 0;
  state.order = task.order ?? "as_listed";
  if (task.home?.pose) state.home = { ...state.home, mode: "pose", pose: { xyz: [0, 0, 0], ...task.home.pose } };
  else if (task.home?.joints) state.home = { ...state.home, mode: "joints", joints: task.home.joints.join(", ") };
  return state;
}

export async function render(main) {
  const [schema, catalogs, examples] = await Promise.all([
    get("/v1/schemas/task"), get("/v1/catalogs"), get("/v1/examples"),
  ]);
  const effectors = {};
  let state = defaultState();
  let errors = [];
  let editingJson = false;
  // the preview re-frames everything drawn at the next preview (New, a load) and, after a
  // new trajectory or obstacle, once more at its first edit (its size is set then)
  let firstPreview = true;
  let fitAtNextEdit = false;
  const reframe = (again = false) => { firstPreview = true; fitAtNextEdit = again; };

  const form = el("div", { class: "stack", id: "task-form" });
  const json = el("textarea", { class: "json", id: "task-json", spellcheck: "false", "data-path": "" });
  const jsonErrors = el("ul", { class: "error", id: "json-errors" });
  const view = el("div", { class: "viewer", id: "preview" });
  const submit = el("button", { id: "submit", type: "button" }, "Submit job");
  const fitButton = el("button", { type: "button", class: "quiet fit", id: "fit-view", title: "Frame everything drawn" }, "Fit view");
  const exampleButtons = examples.map((x) =>
    el("button", { type: "button", class: "quiet", "data-example": x.name, onclick: () => loadExample(x.name) }, x.name));
  const fileInput = el("input", { type: "file", accept: ".json,application/json", hidden: true });
  main.append(
    el("h2", {}, "Task designer"),
    el("div", { class: "toolbar" }, el("span", { class: "muted" }, "Examples:"), ...exampleButtons,
      el("span", { class: "muted" }, " · "),
      el("button", { type: "button", class: "quiet", onclick: () => fileInput.click() }, "Load JSON…"),
      el("button", { type: "button", class: "quiet", id: "save-json", onclick: saveJson }, "Save JSON"),
      el("button", { type: "button", class: "quiet", id: "new-task", onclick: () => { state = defaultState(); reframe(); build(); } }, "New"),
      fileInput),
    el("div", { class: "columns" },
      form,
      el("div", { class: "stack" },
        el("div", { class: "preview" }, view, fitButton),
        el("div", {}, el("h3", {}, "Task as JSON ", el("span", { class: "muted" }, "(editable)")), json, jsonErrors),
      )),
  );
  const viewer = new Viewer(view);
  fitButton.addEventListener("click", () => viewer.fit());

  fileInput.addEventListener("change", async () => {
    const file = fileInput.files[0];
    if (!file) return;
    try {
      state = fromTask(JSON.parse(await file.text()), state);
      reframe();
      build();
    } catch (error) {
      notify(`${file.name} is not a task: ${error.message}`);
    }
    fileInput.value = "";
  });

  json.addEventListener("focus", () => { editingJson = true; });
  json.addEventListener("blur", () => { editingJson = false; refresh(); });
  let jsonTimer = null;
  json.addEventListener("input", () => {
    clearTimeout(jsonTimer);
    jsonTimer = setTimeout(() => {
      let task;
      try {
        task = JSON.parse(json.value);
      } catch (error) {
        showJsonErrors([{ field: "", problem: `not JSON: ${error.message}` }]);
        return;
      }
      state = fromTask(task, state);
      build(false);
    }, 300);
  });

  async function loadExample(name) {
    state = fromTask(await get(`/v1/examples/${name}`), state);
    reframe();
    build();
  }

  function saveJson() {
    const { task } = toTask(state);
    const blob = new Blob([pretty(task) + "\n"], { type: "application/json" });
    const a = el("a", { href: URL.createObjectURL(blob), download: `${state.name || "task"}.json` });
    document.body.append(a);
    a.click();
    a.remove();
  }

  // -- the form -------------------------------------------------------------------------
  const num = (path, get_, set, attrs = {}) => {
    const input = el("input", { type: "number", step: attrs.step ?? "any", "data-path": path, ...attrs });
    const v = get_();
    input.value = v === null || v === undefined ? "" : String(v);
    input.addEventListener("input", () => {
      set(input.value.trim() === "" ? null : Number(input.value));
      if (fitAtNextEdit) reframe();
      refresh();
    });
    return input;
  };
  const vec = (path, array, n = array.length) => el("span", { class: "vec" },
    ...Array.from({ length: n }, (_, i) => num(`${path}.${i}`, () => array[i], (v) => { array[i] = v; })));
  const field = (label, control, path) => el("label", { class: "field", "data-field": path ?? control.dataset?.path },
    el("span", { class: "label" }, label), control, el("span", { class: "error" }));
  const textField = (label, path, obj, key) => {
    const input = el("input", { type: "text", "data-path": path, value: obj[key] ?? "" });
    input.addEventListener("input", () => { obj[key] = input.value; refresh(); });
    return field(label, input, path);
  };
  const select = (path, options, value, onchange) => {
    const s = el("select", { "data-path": path }, ...options.map(([v, label]) => el("option", { value: v, selected: v === value }, label)));
    s.addEventListener("change", () => { onchange(s.value); refresh(); });
    return s;
  };

  async function effectorOptions() {
    if (!effectors[state.catalog]) {
      const detail = await get(`/v1/catalogs/${state.catalog}`);
      effectors[state.catalog] = detail.parts.filter((p) => p.kind === "end_effector").map((p) => [p.id, p.name]);
    }
    const known = effectors[state.catalog];
    if (state.end_effector && !known.some(([id]) => id === state.end_effector)) {
      return [...known, [state.end_effector, `${state.end_effector} (not in this catalog)`]];
    }
    return known;
  }

  // the base's region (`base.region`): off, or a box of positions, a yaw range and a grid
  function regionFields() {
    const on = el("input", { type: "checkbox", "data-path": "base.region", checked: Boolean(state.base.region) });
    on.addEventListener("change", () => {
      if (on.checked) state.base.region = { size_m: [0.4, 0.4, 0], yaw_rad: [0, 0] };
      else delete state.base.region;
      reframe(true);
      build();
    });
    const rows = [field("the search places the base within a region", on, "base.region")];
    const region = state.base.region;
    if (region) {
      region.size_m = region.size_m || [0, 0, 0];
      region.yaw_rad = region.yaw_rad || [0, 0];
      rows.push(
        field("region size xyz (m)", vec("base.region.size_m", region.size_m), "base.region.size_m"),
        field("yaw from, to (rad)", vec("base.region.yaw_rad", region.yaw_rad), "base.region.yaw_rad"),
        field("grid step (m, empty: none)", num("base.region.step_m", () => region.step_m, (v) => {
          if (v === null) delete region.step_m;
          else region.step_m = v;
        }), "base.region.step_m"),
      );
    }
    return el("div", { class: "row" }, ...rows);
  }

  function poseFields(path, pose) {
    const rows = [field("position xyz (m)", vec(`${path}.xyz`, pose.xyz), `${path}.xyz`)];
    if (pose.quat_xyzw) {
      rows.push(field("orientation quat xyzw", vec(`${path}.quat_xyzw`, pose.quat_xyzw), `${path}.quat_xyzw`));
    } else {
      pose.rpy = pose.rpy || [0, 0, 0];
      rows.push(field("orientation rpy (rad)", vec(`${path}.rpy`, pose.rpy), `${path}.rpy`));
    }
    return el("div", { class: "row" }, ...rows);
  }

  function trajectoryItem(t, i) {
    const path = `trajectories.${i}`;
    const remove = el("button", { type: "button", class: "quiet remove", title: "remove",
      onclick: () => { state.trajectories.splice(i, 1); build(); } }, "×");
    const body = [];
    if (t.kind === "frames") {
      body.push(el("p", { class: "muted" }, `${t.frames.length} frames (from JSON; edit them there)`));
    } else {
      const p = t.params;
      if (t.kind !== "goal") {
        body.push(field("frames", num(`${path}.n`, () => t.n, (v) => { t.n = v; }, { min: 1, step: 1 }), `${path}.frames`));
      }
      if (t.kind === "goal") {
        body.push(field("at (m)", vec(`${path}.at`, p.at)));
      } else if (t.kind === "line") {
        body.push(field("from A (m)", vec(`${path}.a`, p.a)), field("to B (m)", vec(`${path}.b`, p.b)));
      } else if (t.kind === "arc") {
        body.push(field("centre (m)", vec(`${path}.center`, p.center)),
          field("radius (m)", num(`${path}.radius`, () => p.radius, (v) => { p.radius = v; })),
          field("from (°)", num(`${path}.start_deg`, () => p.start_deg, (v) => { p.start_deg = v; })),
          field("to (°)", num(`${path}.end_deg`, () => p.end_deg, (v) => { p.end_deg = v; })));
      } else {
        const points = el("div", { class: "stack" }, ...p.points.map((pt, k) => el("div", { class: "row" },
          field(`point ${k + 1} (m)`, vec(`${path}.points.${k}`, pt)),
          el("button", { type: "button", class: "quiet", onclick: () => { p.points.splice(k, 1); build(); } }, "−"))));
        body.push(points,
          el("button", { type: "button", class: "quiet", onclick: () => { p.points.push([...p.points[p.points.length - 1]]); build(); } }, "Add point"),
          field("corner radius (m)", num(`${path}.corner_radius`, () => p.corner_radius, (v) => { p.corner_radius = v; })));
      }
      body.push(field("surface normal", vec(`${path}.normal`, p.normal)));
    }
    const timingValue = num(`${path}.timing`, () => t.timing.value, (v) => { t.timing.value = v; });
    const timing = el("div", { class: "row" },
      field("timing", select(`${path}.timing_mode`, [["none", "as fast as it can"], ["duration", "within a duration (s)"],
        ["speed", "tool speed at most (m/s)"], ["timed", "timed frames over (s)"]], t.timing.mode,
      (v) => { t.timing.mode = v; build(); })),
      t.timing.mode === "none" ? null : field("value", timingValue,
        t.timing.mode === "duration" ? `${path}.duration_s` : t.timing.mode === "speed" ? `${path}.max_tcp_speed_m_s` : `${path}.frames`),
      field("dwell at the end (s)", num(`${path}.dwell_s`, () => t.dwell_s, (v) => { t.dwell_s = v; }), `${path}.dwell_s`));
    const pushing = el("input", { type: "checkbox", "data-path": `${path}.wrench`, checked: Boolean(t.wrench) });
    pushing.addEventListener("change", () => {
      t.wrench = pushing.checked ? { force_n: [0, 0, 0], torque_nm: [0, 0, 0], frame: "tcp" } : null;
      build();
    });
    const load = el("div", { class: "row" }, field("process load on the tool", pushing, `${path}.wrench`),
      ...(t.wrench ? [
        field("force (N)", vec(`${path}.wrench.force_n`, t.wrench.force_n), `${path}.wrench.force_n`),
        field("torque (N·m)", vec(`${path}.wrench.torque_nm`, t.wrench.torque_nm), `${path}.wrench.torque_nm`),
        field("along the axes of", select(`${path}.wrench.frame`, [["tcp", "the tool point"], ["world", "the world"]],
          t.wrench.frame, (v) => { t.wrench.frame = v; refresh(); }), `${path}.wrench.frame`),
      ] : []));
    return el("div", { class: "item", "data-field": path },
      remove,
      el("div", { class: "row" }, el("b", {}, PRIMITIVES[t.kind]?.label ?? "Frames"),
        textField("name", `${path}.name`, t, "name")),
      el("div", { class: "row" }, ...body),
      timing,
      load,
      el("span", { class: "error" }));
  }

  function obstacleItem(o, i) {
    const path = `obstacles.${i}`;
    let shape;
    if (o.kind === "box") shape = field("size xyz (m)", vec(`${path}.box.size`, o.shape.size));
    else if (o.kind === "sphere") shape = field("radius (m)", num(`${path}.sphere.radius`, () => o.shape.radius, (v) => { o.shape.radius = v; }));
    else if (o.kind === "cylinder") {
      shape = el("span", { class: "row" },
        field("radius (m)", num(`${path}.cylinder.radius`, () => o.shape.radius, (v) => { o.shape.radius = v; })),
        field("length (m, along z)", num(`${path}.cylinder.length`, () => o.shape.length, (v) => { o.shape.length = v; })));
    } else {
      shape = el("span", { class: "row" }, el("span", { class: "muted" }, `STL mesh, ${Math.round((o.stl_base64.length * 3) / 4 / 1024)} kB`),
        field("scale", num(`${path}.mesh.scale`, () => o.scale, (v) => { o.scale = v; })));
    }
    return el("div", { class: "item", "data-field": path },
      el("button", { type: "button", class: "quiet remove", onclick: () => { state.obstacles.splice(i, 1); build(); } }, "×"),
      el("div", { class: "row" }, el("b", {}, o.kind), textField("name", `${path}.name`, o, "name"), shape),
      poseFields(`${path}.pose`, o.pose),
      el("span", { class: "error" }));
  }

  async function build(rewriteJson = true) {
    const options = await effectorOptions();
    const stl = el("input", { type: "file", accept: ".stl", hidden: true });
    stl.addEventListener("change", async () => {
      const file = stl.files[0];
      if (!file) return;
      const data = new Uint8Array(await file.arrayBuffer());
      let binary = "";
      for (let k = 0; k < data.length; k += 0x8000) binary += String.fromCharCode(...data.subarray(k, k + 0x8000));
      state.obstacles.push({ name: file.name.replace(/\.stl$/i, ""), kind: "mesh", stl_base64: btoa(binary), scale: 1, pose: { xyz: [0, 0, 0], rpy: [0, 0, 0] } });
      reframe();
      build();
    });
    const objective = typeof state.objective === "string" ? state.objective : "custom";
    const homeFields = [field("home", select("home.mode", [["none", "none: start at the first trajectory"],
      ["pose", "a tool pose"], ["joints", "joint values"]], state.home.mode, (v) => { state.home.mode = v; build(); }), "home")];
    if (state.home.mode === "pose") homeFields.push(poseFields("home.pose", state.home.pose));
    if (state.home.mode === "joints") {
      const joints = el("input", { type: "text", "data-path": "home.joints", value: state.home.joints, placeholder: "0, 0.5, 1.2, 0" });
      joints.addEventListener("input", () => { state.home.joints = joints.value; refresh(); });
      homeFields.push(field("joint values (rad, joint 1 first)", joints, "home.joints"));
    }
    form.replaceChildren(
      el("fieldset", {}, el("legend", {}, "Task"),
        el("div", { class: "row" },
          textField("name", "name", state, "name"),
          field("catalog", select("catalog", catalogs.map((c) => [c.name, catalogLabel(c)]), state.catalog, (v) => { state.catalog = v; build(); })),
          field("end effector", select("end_effector", options, state.end_effector, (v) => { state.end_effector = v; }), "end_effector"),
          field("objective", objective === "custom"
            ? el("span", { class: "muted" }, "part weights (from JSON)")
            : select("objective", OBJECTIVES, objective, (v) => { state.objective = v; }), "objective"))),
      el("fieldset", {}, el("legend", {}, "Base"), poseFields("base", state.base), regionFields()),
      el("fieldset", { "data-field": "trajectories" }, el("legend", {}, "Trajectories"),
        ...state.trajectories.map(trajectoryItem),
        el("div", { class: "toolbar" }, ...Object.entries(PRIMITIVES).map(([kind, p]) =>
          el("button", { type: "button", class: "quiet", "data-add": kind,
            onclick: () => { state.trajectories.push(newTrajectory(kind, state.trajectories.length)); reframe(true); build(); } }, `Add ${p.label.toLowerCase()}`))),
        el("div", { class: "row" },
          field("order", select("order", [["as_listed", "as listed"], ["any", "any (the planner picks the shortest)"]],
            state.order, (v) => { state.order = v; refresh(); }), "order")),
        el("span", { class: "error" })),
      el("fieldset", { "data-field": "home" }, el("legend", {}, "Home (where the cycle starts and ends)"),
        el("div", { class: "row" }, ...homeFields), el("span", { class: "error" })),
      el("fieldset", {}, el("legend", {}, "Tolerances and timing"),
        el("div", { class: "row" },
          field("position (m)", num("tolerance.position", () => state.tolerance.position, (v) => { state.tolerance.position = v; })),
          field("orientation (rad)", num("tolerance.orientation", () => state.tolerance.orientation, (v) => { state.tolerance.orientation = v; })),
          field("tool axis free (rotation about the tool's z)", (() => {
            const box = el("input", { type: "checkbox", "data-path": "tolerance.free_axis", checked: state.tolerance.free_axis === "z" });
            box.addEventListener("change", () => { state.tolerance.free_axis = box.checked ? "z" : null; refresh(); });
            return box;
          })(), "tolerance.free_axis"),
          field("cycle time at most (s)", num("cycle_time_s", () => state.cycle_time_s, (v) => { state.cycle_time_s = v; })))),
      el("fieldset", { "data-field": "obstacles" }, el("legend", {}, "Obstacles"),
        ...state.obstacles.map(obstacleItem),
        el("div", { class: "toolbar" }, ...Object.keys(SHAPES).map((kind) => el("button", { type: "button", class: "quiet", "data-add-obstacle": kind,
          onclick: () => { state.obstacles.push({ name: `${kind}-${state.obstacles.length + 1}`, kind, shape: structuredClone(SHAPES[kind]), pose: { xyz: [0.3, 0.3, 0.1], rpy: [0, 0, 0] } }); reframe(true); build(); } }, `Add ${kind}`)),
          el("button", { type: "button", class: "quiet", onclick: () => stl.click() }, "Add STL…"), stl),
        el("div", { class: "row" },
          field("clearance (m): the least distance from the moving arm but its tool to any obstacle",
            num("clearance_m", () => state.clearance_m, (v) => { state.clearance_m = v ?? 0; }), "clearance_m"))),
      el("fieldset", {}, el("legend", {}, "Payload"),
        el("div", { class: "row" },
          field("mass (kg)", num("payload.mass", () => state.payload.mass, (v) => { state.payload.mass = v; })),
          field("centre of mass in the tool frame (m)", vec("payload.com", state.payload.com), "payload.com"))),
      el("fieldset", {}, el("legend", {}, "Search"),
        el("div", { class: "row" },
          field("time limit (s)", num("options.time_limit", () => state.options.time_limit, (v) => { state.options.time_limit = v; })),
          field("ε (accept within 1 + ε of the optimum)", num("options.epsilon", () => state.options.epsilon, (v) => { state.options.epsilon = v; }))),
        el("div", { class: "toolbar" }, submit, el("span", { class: "error", id: "submit-error" }))),
    );
    refresh(rewriteJson);
  }

  // -- validation, JSON and preview --------------------------------------------------
  function placeErrors(list) {
    for (const node of form.querySelectorAll(".error")) node.textContent = "";
    for (const node of form.querySelectorAll(".invalid")) node.classList.remove("invalid");
    const holders = [...form.querySelectorAll("[data-field]")];
    const inputs = [...form.querySelectorAll("[data-path]")];
    for (const e of list) {
      const input = inputs.find((n) => n.dataset.path === e.field);
      if (input) input.classList.add("invalid");
      // the deepest field whose path is the error's or a prefix of it
      let best = null;
      for (const h of holders) {
        const p = h.dataset.field;
        if (p === undefined) continue;
        if ((e.field === p || e.field.startsWith(`${p}.`) || p === "") && (!best || p.length > best.dataset.field.length)) best = h;
      }
      const holder = best || form.querySelector("#submit-error")?.parentElement;
      const slot = holder?.querySelector(":scope > .error") || form.querySelector("#submit-error");
      if (slot && !slot.textContent.includes(e.problem)) {
        slot.textContent += `${slot.textContent ? "; " : ""}${best && e.field !== best.dataset.field ? `${e.field.slice(best.dataset.field.length + 1)}: ` : ""}${e.problem}`;
      }
    }
  }

  function showJsonErrors(list) {
    jsonErrors.replaceChildren(...list.map((e) => el("li", {}, `${e.field || "task"}: ${e.problem}`)));
    json.classList.toggle("invalid", list.length > 0);
  }

  function check() {
    const { task, problems } = toTask(state);
    errors = [...problems, ...validate(schema, task)];
    const options = state.options;
    if (!(options.time_limit > 0)) errors.push({ field: "options.time_limit", problem: "must be > 0" });
    if (!(options.epsilon >= 0)) errors.push({ field: "options.epsilon", problem: "must be ≥ 0" });
    return task;
  }

  // the server's own check of what the form would submit (POST /v1/tasks/validate): its
  // 422s placed beside their inputs as the browser's are; the latest answer only
  let serverTimer = null;
  let asked = 0;
  let answered = 0;
  let serverErrors = [];
  function askServer() {
    clearTimeout(serverTimer);
    const mine = ++asked;
    const body = { task: toTask(state).task, catalog: state.catalog, options: structuredClone(state.options) };
    serverTimer = setTimeout(async () => {
      let found = [];
      try {
        await post("/v1/tasks/validate", body);
      } catch (error) {
        if (error instanceof ApiError && error.errors.length) {
          found = error.errors.map((e) => ({ field: e.field.replace(/^task\./, ""), problem: e.problem }));
        } // (else offline, or refused for another reason: the browser's check stands)
      }
      if (mine !== asked) return; // a newer question is out
      answered = mine;
      if (errors.length) return;
      serverErrors = found;
      placeErrors(serverErrors);
      if (serverErrors.length) showJsonErrors(serverErrors.filter((e) => !e.field.startsWith("options")));
      submit.disabled = serverErrors.length > 0;
    }, 350);
  }

  let previewTimer = null;
  function refresh(rewriteJson = true) {
    const task = check();
    serverErrors = [];
    placeErrors(errors);
    showJsonErrors(errors.filter((e) => !e.field.startsWith("options")));
    if (rewriteJson && !editingJson) json.value = pretty(task);
    submit.disabled = errors.length > 0;
    if (!errors.length) askServer();
    else { clearTimeout(serverTimer); answered = ++asked; } // the browser's own problems first
    clearTimeout(previewTimer);
    previewTimer = setTimeout(() => preview(task), 60);
  }

  function preview(task) {
    const frames = (task.trajectories || []).flatMap((t) => t.frames || []).filter((f) => Array.isArray(f.xyz) && f.xyz.every(Number.isFinite));
    viewer.setBase(task.base);
    viewer.setFrames("targets", frames, { size: 0.025 });
    viewer.setObstacles((task.obstacles || []).filter(drawable));
    if (firstPreview && (frames.length || (task.obstacles || []).length)) {
      viewer.fit();
      firstPreview = false;
    }
  }

  submit.addEventListener("click", async () => {
    const { task } = toTask(state);
    submit.disabled = true;
    try {
      const job = await post("/v1/jobs", { task, catalog: state.catalog, options: state.options });
      location.hash = `#/jobs/${job.id}`;
    } catch (error) {
      submit.disabled = false;
      if (error instanceof ApiError && error.errors.length) {
        placeErrors(error.errors.map((e) => ({ field: e.field.replace(/^task\./, ""), problem: e.problem })));
      } else {
        form.querySelector("#submit-error").textContent = error.message;
      }
    }
  });

  window.armsynth = {
    ...(window.armsynth || {}),
    designer: {
      task: () => toTask(state).task,
      errors: () => errors,
      serverErrors: () => serverErrors,
      settled: () => answered === asked, // the server's answer to the latest form is in
      // how much of what is drawn the camera sees: the share of its bounding box's corners in view
      framed: () => viewer.framed(),
      // the base region the preview draws ({size_m, yaw_rad}), or null
      region: () => viewer.region(),
    },
  };
  await build();
  return () => {
    clearTimeout(previewTimer);
    clearTimeout(serverTimer);
    viewer.dispose();
  };
}
