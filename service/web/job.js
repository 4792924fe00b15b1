// One job: live progress over Server-Sent Events (best cost and proven lower bound over
// time, counts, elapsed against the time limit, cancel); when it has ended, the arm of
// its package in 3D doing the task (play, pause, scrub), the target frames (failing
// ones red, with their reasons), the traced tool path, the bill of materials, the joint
// torques, and the downloads. A job without a design shows its closest partial design
// and the frames it misses.

import { Vector3 } from "./vendor/three/build/three.module.js";
import uPlot from "./vendor/uplot/dist/uPlot.esm.js";
import { ApiError, download, follow, get, post, text } from "./api.js";
import { notify } from "./app.js";
import { seconds, when } from "./jobs.js";
import { Viewer } from "./scene.js";
import { el } from "./dom.js";


const fmt = (v, digits = 4) => (v === null || v === undefined ? "—" : Number(v.toPrecision(digits)).toString());

// motion.csv (or trajectory.csv) → {times: [s, one timeline], q: [[rad]], effort: [[N·m]], joints}
export function parseMotion(csv) {
  const lines = csv.trim().split("\n");
  const header = lines[0].split(",");
  const joints = header.filter((h) => h.startsWith("joint_"));
  const jointAt = joints.map((h) => header.indexOf(h));
  const effortAt = header.map((h, i) => (h.startsWith("effort_") ? i : -1)).filter((i) => i >= 0);
  const tAt = header.indexOf("t");
  const times = [];
  const q = [];
  const effort = [];
  let offset = 0;
  let last = null;
  let previousName = null;
  lines.slice(1).forEach((line, row) => {
    const cells = line.split(",");
    let t = tAt >= 0 && cells[tAt] !== "" ? Number(cells[tAt]) : row;
    if (cells[0] !== previousName && last !== null) offset = last; // trajectories one after another
    previousName = cells[0];
    t += offset;
    if (last !== null && t < last) t = last;
    last = t;
    times.push(t);
    q.push(jointAt.map((i) => Number(cells[i])));
    effort.push(effortAt.map((i) => Number(cells[i])));
  });
  return { times, q, effort, joints: joints.map((h) => h) };
}

// joint values at time t: linear between the samples around it
export function jointsAt(motion, t) {
  const { times, q } = motion;
  if (t <= times[0]) return q[0];
  if (t >= times[times.length - 1]) return q[q.length - 1];
  let lo = 0;
  let hi = times.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  const span = times[hi] - times[lo] || 1;
  const a = (t - times[lo]) / span;
  return q[lo].map((v, k) => v + a * (q[hi][k] - v));
}

export async function render(main, { id }) {
  const abort = new AbortController();
  const cleanups = [() => abort.abort()];
  const base = `/v1/jobs/${id}`;
  let job;
  try {
    job = await get(base);
  } catch (error) {
    notify(error instanceof ApiError && error.status === 404 ? `There is no job ${id}.` : error.message);
    return null;
  }
  const title = el("h2", {}, job.task_name || id);
  const status = el("span", { class: `status ${job.status}`, id: "job-status" }, job.status);
  const cancel = el("button", { type: "button", class: "danger", id: "cancel" }, "Cancel");
  const figures = el("div", { class: "figures", id: "figures" });
  const elapsedBar = el("progress", { id: "elapsed", max: job.options.time_limit ?? 60, value: 0 });
  const chartBox = el("div", { class: "chart", id: "progress-chart" });
  const result = el("div", { id: "result" });
  main.append(
    el("div", { class: "toolbar" }, title, status, cancel, el("span", { class: "muted" }, `job ${id} · created ${when(job.created_at)}`)),
    figures, el("div", { class: "muted" }, "elapsed of the time limit"), elapsedBar,
    el("h3", {}, "Best cost and proven lower bound"), chartBox, result,
  );
  cancel.addEventListener("click", async () => {
    cancel.disabled = true;
    try {
      await post(`${base}/cancel`);
    } catch (error) {
      notify(error.message);
    }
  });

  const series = { t: [], best: [], bound: [] };
  const chart = new uPlot({
    width: Math.max(chartBox.clientWidth, 400), height: 200,
    scales: { x: { time: false } },
    axes: [{ label: "elapsed (s)" }, { label: "cost" }],
    series: [{ label: "s" }, { label: "best cost", stroke: "#1c64d1", width: 2 },
      { label: "lower bound", stroke: "#e8590c", width: 2, dash: [6, 4] }],
  }, [[], [], []], chartBox);
  cleanups.push(() => chart.destroy());

  function show(j) {
    job = j;
    const p = j.progress || {};
    status.textContent = j.status;
    status.className = `status ${j.status}`;
    cancel.hidden = !(j.status === "queued" || j.status === "running");
    cancel.disabled = j.cancel_requested;
    cancel.textContent = j.cancel_requested ? "Cancelling…" : "Cancel";
    figures.replaceChildren(
      ...[["best cost", fmt(p.best_cost)], ["lower bound", fmt(p.lower_bound)], ["gap", fmt(p.gap)],
        ["expanded", p.expanded ?? 0], ["evaluated", p.evaluations ?? 0],
        ["elapsed", `${seconds(p.elapsed_s ?? 0)} / ${j.options.time_limit} s`], ["best design", p.best_design || "—"]]
        .map(([label, value]) => el("div", { class: label === "best design" ? "figure wide" : "figure" }, el("b", {}, String(value)), el("span", {}, label))),
    );
    elapsedBar.value = Math.min(p.elapsed_s ?? 0, elapsedBar.max);
    if (p.elapsed_s !== undefined && (series.t.length === 0 || p.elapsed_s > series.t[series.t.length - 1])) {
      series.t.push(p.elapsed_s);
      series.best.push(p.best_cost ?? null);
      series.bound.push(p.lower_bound ?? null);
      chart.setData([series.t, series.best, series.bound]);
    }
  }
  show(job);
  window.armsynth = { ...(window.armsynth || {}), job: { status: () => job.status } };

  const terminal = (s) => s === "succeeded" || s === "failed" || s === "cancelled";
  if (!terminal(job.status)) {
    try {
      await follow(`${base}/events`, (name, data) => {
        if (name === "job") show(data);
      }, abort.signal);
    } catch (error) {
      if (!abort.signal.aborted) notify(`Lost the job's events: ${error.message}`);
    }
    if (abort.signal.aborted) return () => cleanups.forEach((c) => c());
    show(await get(base));
  }
  const viewerCleanup = await ended(job, result, base, series, chart);
  if (viewerCleanup) cleanups.push(viewerCleanup);
  return () => cleanups.forEach((c) => c());
}

async function ended(job, box, base, series, chart) {
  const viewerCleanups = [];
  const [task, report] = await Promise.all([get(`${base}/task`), get(`${base}/report`)]);
  if (report.history && report.history.length) { // the whole run's best cost, from the start
    const known = new Set(series.t);
    for (const [t, cost] of report.history) {
      if (!known.has(t)) { series.t.push(t); series.best.push(cost); series.bound.push(null); }
    }
    const order = series.t.map((_, i) => i).sort((a, b) => series.t[a] - series.t[b]);
    chart.setData([order.map((i) => series.t[i]), order.map((i) => series.best[i]), order.map((i) => series.bound[i])]);
  }
  const message = el("p", { id: "result-message" }, job.result?.message || report.message || job.error || "");
  const verdict = job.verdict ? el("p", { id: "result-verdict", class: "verdict" }, job.verdict) : null;
  box.append(el("h3", {}, job.status === "succeeded" ? "The design" : "How it ended"), verdict, message);
  const targets = task.trajectories.flatMap((t) => t.frames);
  if (job.status !== "succeeded") return missed(job, box, task, report, targets);

  const [design, files, motionCsv] = await Promise.all([
    get(`${base}/design`), get(`${base}/package/files`),
    text(`${base}/package/files/motion.csv`).catch(() => text(`${base}/package/files/trajectory.csv`)),
  ]);
  const packageReport = JSON.parse(await text(`${base}/package/files/report.json`));
  const urdfPath = files.files.find((f) => f.startsWith("urdf/") && f.endsWith(".urdf"));
  const urdf = await text(`${base}/package/files/${urdfPath}`);
  const motion = parseMotion(motionCsv);
  const duration = motion.times[motion.times.length - 1] || 0;

  const view = el("div", { class: "viewer tall", id: "arm-view" });
  const play = el("button", { type: "button", id: "play" }, "Play");
  const scrub = el("input", { type: "range", id: "scrub", min: 0, max: duration, step: "any", value: 0 });
  const clock = el("span", { id: "clock", class: "muted" }, `0.00 / ${duration.toFixed(2)} s`);
  const reasons = packageReport.evaluation.reasons || [];
  const notes = job.result?.notes || [];
  box.append(...[
    el("p", {}, el("b", {}, design.one_line), el("span", { class: "muted" }, ` · ${design.dof} joints · cost ${fmt(design.cost)} · ${design.total_price} ${design.currency}`)),
    view,
    el("div", { class: "player" }, play, scrub, clock),
    reasons.length ? el("ul", { class: "bad", id: "reasons" }, ...reasons.map((r) => el("li", {}, r.message))) : null,
    notes.length ? el("h3", {}, "Notes on the design") : null,
    notes.length ? el("ul", { id: "design-notes" }, ...notes.map((n) => el("li", { "data-kind": n.kind }, n.message))) : null,
  ].filter(Boolean));
  const viewer = new Viewer(view);
  viewer.setObstacles(task.obstacles);
  viewer.setBase(task.base);
  const failed = new Set();
  let k = 0;
  for (const t of packageReport.evaluation.trajectories || []) {
    for (const f of t.frames) {
      if (!f.reached || f.collisions.length || !f.within_limits) failed.add(k);
      k += 1;
    }
  }
  viewer.setFrames("targets", targets, { size: 0.025, failed, path: false });
  const robot = await viewer.loadRobot(urdf, `${base}/package/files`);
  const names = motion.joints.filter((name) => robot.joints[name]);
  const pose = (t) => {
    const q = jointsAt(motion, t);
    names.forEach((name, i) => robot.setJointValue(name, q[i]));
    robot.updateMatrixWorld(true);
  };
  const tcpNow = () => {
    const p = robot.links.tcp.getWorldPosition(robot.links.tcp.position.clone());
    return [p.x, p.y, p.z];
  };
  const traced = [];
  const stride = Math.max(1, Math.floor(motion.times.length / 1500));
  for (let i = 0; i < motion.times.length; i += stride) {
    pose(motion.times[i]);
    traced.push(new Vector3(...tcpNow()));
  }
  viewer.setPath("tcp-path", traced);
  viewer.fit();

  let time = 0;
  let playing = false;
  let lastNow = null;
  const setTime = (t) => {
    time = Math.min(Math.max(t, 0), duration);
    pose(time);
    scrub.value = String(time);
    clock.textContent = `${time.toFixed(2)} / ${duration.toFixed(2)} s`;
  };
  setTime(0);
  viewer.onFrame = (now) => {
    if (playing && lastNow !== null) {
      const next = time + (now - lastNow) / 1000;
      setTime(next > duration ? 0 : next);
    }
    lastNow = now;
  };
  play.addEventListener("click", () => {
    playing = !playing;
    play.textContent = playing ? "Pause" : "Play";
  });
  scrub.addEventListener("input", () => {
    playing = false;
    play.textContent = "Play";
    setTime(Number(scrub.value));
  });

  // the bill of materials, the dynamics, the downloads
  const bom = el("table", { id: "bom" },
    el("thead", {}, el("tr", {}, ...["part", "name", "kind", "count", "unit price", "price"].map((h) => el("th", {}, h)))),
    el("tbody", {}, ...design.bill_of_materials.map((b) => el("tr", {},
      el("td", {}, b.part), el("td", {}, b.name), el("td", {}, b.kind), el("td", { class: "num" }, b.count),
      el("td", { class: "num" }, b.unit_price), el("td", { class: "num" }, b.price))),
    el("tr", {}, el("td", { colspan: 5 }, el("b", {}, "total")), el("td", { class: "num" }, el("b", {}, `${design.total_price} ${design.currency}`)))));
  box.append(el("h3", {}, "Bill of materials"), bom);
  const m = job.result?.motion;
  if (m) {
    box.append(el("h3", {}, `Joint torques (cycle ${fmt(m.cycle_time_s)} s)`),
      el("table", { id: "joint-loads" },
        el("thead", {}, el("tr", {}, ...["joint", "part", "peak N·m", "envelope at peak", "RMS N·m", "rating", "top speed rad/s", "within"].map((h) => el("th", {}, h)))),
        el("tbody", {}, ...m.joints.map((j) => el("tr", {},
          el("td", {}, j.joint), el("td", {}, j.part), el("td", { class: "num" }, fmt(j.peak_torque_nm)),
          el("td", { class: "num" }, fmt(j.envelope_at_peak_nm)), el("td", { class: "num" }, fmt(j.rms_torque_nm)),
          el("td", { class: "num" }, fmt(j.continuous_torque_nm)), el("td", { class: "num" }, fmt(j.max_speed_rad_s)),
          el("td", { class: j.within_envelope && j.within_rating ? "good" : "bad" }, j.within_envelope && j.within_rating ? "yes" : "no"))))));
    if (motion.effort[0]?.length) {
      const torqueBox = el("div", { class: "chart", id: "torque-chart" });
      box.append(torqueBox);
      const palette = ["#1c64d1", "#e8590c", "#2b8a3e", "#ae3ec9", "#c92a2a", "#0c8599", "#5c940d"];
      const plot = new uPlot({
        width: Math.max(torqueBox.clientWidth, 400), height: 220, scales: { x: { time: false } },
        axes: [{ label: "t (s)" }, { label: "torque (N·m)" }],
        series: [{ label: "t" }, ...motion.effort[0].map((_, j) => ({ label: `joint ${j + 1}`, stroke: palette[j % palette.length] }))],
      }, [motion.times, ...motion.effort[0].map((_, j) => motion.effort.map((row) => row[j]))], torqueBox);
      viewerCleanups.push(() => plot.destroy());
    }
  }
  const stem = (job.task_name || "arm").replace(/[^A-Za-z0-9._-]+/g, "_");
  const downloads = [["package (zip)", `${base}/package`, `${stem}-${job.id.slice(0, 8)}.zip`]];
  for (const f of files.files) {
    if (/^(urdf\/.*\.urdf|hrdf\/.*\.hrdf|mjcf\/.*\.xml)$/.test(f)) downloads.push([f.split("/")[0].toUpperCase(), `${base}/package/files/${f}`, f.split("/").pop()]);
  }
  box.append(el("h3", {}, "Downloads"), el("div", { class: "toolbar", id: "downloads" }, ...downloads.map(([label, path, name]) =>
    el("button", { type: "button", class: "quiet", "data-download": path, onclick: () => download(path, name).catch((e) => notify(e.message)) }, label))));

  window.armsynth = {
    ...(window.armsynth || {}),
    viewer: {
      ready: true,
      joints: Object.values(robot.joints).filter((j) => j.jointType !== "fixed").map((j) => j.name),
      duration,
      setTime,
      time: () => time,
      tcp: tcpNow,
      tcpAt: (t) => { setTime(t); return tcpNow(); },
      fps: () => viewer.fps,
      software: viewer.software,
      play: () => { if (!playing) play.click(); },
    },
  };
  const cleanup = () => {
    viewerCleanups.forEach((c) => c());
    viewer.dispose();
  };
  return cleanup;
}

function missed(job, box, task, report, targets) {
  const closest = report.closest;
  const view = el("div", { class: "viewer", id: "arm-view" });
  const failed = new Set();
  const rows = [];
  if (closest) {
    let k = 0;
    for (const t of closest.evaluation.trajectories || []) {
      t.frames.forEach((f, i) => {
        if (!f.reached || f.collisions.length || !f.within_limits) {
          failed.add(k);
          const why = !f.reached ? `${(f.position_error_m * 1000).toFixed(1)} mm, ${f.orientation_error_rad.toFixed(3)} rad off`
            : f.collisions.length ? `contact: ${f.collisions.join(", ")}` : "beyond a joint limit";
          rows.push(el("tr", {}, el("td", {}, t.name), el("td", { class: "num" }, i), el("td", { class: "bad" }, why)));
        }
        k += 1;
      });
    }
    box.append(el("p", {}, "Closest partial design: ", el("b", { id: "closest" }, closest.design)),
      el("ul", { class: "bad" }, ...(closest.evaluation.reasons || []).map((r) => el("li", {}, r.message))));
  } else {
    box.append(el("p", { class: "muted" }, "No partial design was scored before the job ended."));
  }
  box.append(view);
  if (rows.length) {
    box.append(el("h3", {}, `Frames it misses (${rows.length})`),
      el("table", { id: "missed" }, el("thead", {}, el("tr", {}, el("th", {}, "trajectory"), el("th", { class: "num" }, "frame"), el("th", {}, "why"))),
        el("tbody", {}, ...rows)));
  }
  const viewer = new Viewer(view);
  viewer.setObstacles(task.obstacles);
  viewer.setBase(task.base);
  viewer.setFrames("targets", targets, { size: 0.025, failed });
  viewer.fit();
  return () => viewer.dispose();
}
