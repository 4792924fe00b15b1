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

// axis labels with as many decimals as the ticks' spacing needs (no 0.714, 0.714, …)
export function ticks(_, splits) {
  const step = splits.length > 1 ? Math.abs(splits[1] - splits[0]) : 1;
  let decimals = 0; // the fewest that write the step exactly (0.25: 2)
  while (decimals < 6 && Math.abs(step * 10 ** decimals - Math.round(step * 10 ** decimals)) > 1e-6 * 10 ** decimals) decimals += 1;
  return splits.map((v) => v.toFixed(decimals));
}

// motion.csv (or trajectory.csv) → {times: [s, one timeline], q: [[rad]], effort: [[N·m]],
// envelope: [[N·m]] (what each actuator can give at that speed), joints}
export function parseMotion(csv) {
  const lines = csv.trim().split("\n");
  const header = lines[0].split(",");
  const joints = header.filter((h) => h.startsWith("joint_"));
  const jointAt = joints.map((h) => header.indexOf(h));
  const effortAt = header.map((h, i) => (h.startsWith("effort_") ? i : -1)).filter((i) => i >= 0);
  const envelopeAt = header.map((h, i) => (h.startsWith("envelope_") ? i : -1)).filter((i) => i >= 0);
  const tAt = header.indexOf("t");
  const times = [];
  const q = [];
  const effort = [];
  const envelope = [];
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
    envelope.push(envelopeAt.map((i) => Number(cells[i])));
  });
  return { times, q, effort, envelope, joints: joints.map((h) => h) };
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
  const hero = el("div", { id: "hero" }); // the arm and its key figures, once the job has ended
  main.append(
    el("div", { class: "toolbar" }, title, status, cancel, el("span", { class: "muted" }, `job ${id} · created ${when(job.created_at)}`)),
    hero, el("h3", {}, "The search"),
    figures, el("div", { class: "muted" }, "elapsed of the time limit"), elapsedBar,
    el("h4", {}, "Best cost and proven lower bound"), chartBox, result,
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
  const stepped = uPlot.paths.stepped({ align: 1 });
  const chart = new uPlot({
    width: Math.max(chartBox.clientWidth, 400), height: 200,
    scales: { x: { time: false } },
    legend: { live: false },
    axes: [{ label: "elapsed (s)", values: ticks }, { label: "cost", values: ticks }],
    series: [{ label: "s" },
      { label: "best cost", stroke: "#1c64d1", width: 2, paths: stepped, spanGaps: true, points: { show: false } },
      { label: "lower bound", stroke: "#e8590c", width: 2, paths: stepped, spanGaps: true, points: { show: false } }],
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
  const viewerCleanup = await ended(job, result, hero, base, series, chart);
  if (viewerCleanup) cleanups.push(viewerCleanup);
  return () => cleanups.forEach((c) => c());
}

const figure = (label, value, id) => el("div", { class: "figure", id }, el("b", {}, String(value)), el("span", {}, label));

async function ended(job, box, hero, base, series, chart) {
  const viewerCleanups = [];
  document.querySelector("#figures .figure.wide")?.remove(); // the hero names the design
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
  const targets = task.trajectories.flatMap((t) => t.frames);
  if (job.status !== "succeeded") return missed(job, box, hero, task, report, targets, verdict, message);
  box.append(el("h4", {}, "How the search ended"), message);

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
  const cycle = job.result?.motion?.cycle_time_s;
  const side = el("div", { class: "stack", id: "key-figures" }, ...[
    el("p", { id: "design-line" }, el("b", {}, design.one_line)),
    verdict,
    el("div", { class: "figures" },
      figure("cost", fmt(design.cost), "figure-cost"), figure("joints", design.dof, "figure-joints"),
      figure(`price (${design.currency}, placeholder)`, design.total_price, "figure-price"),
      figure("cycle time (s)", fmt(cycle), "figure-cycle")),
    job.result?.base ? el("p", { id: "base-placement" }, `Placed by the search: ${job.result.base.message}.`) : null,
    reasons.length ? el("ul", { class: "bad", id: "reasons" }, ...reasons.map((r) => el("li", {}, r.message))) : null,
    notes.length ? el("h4", {}, "Notes on the design") : null,
    notes.length ? el("ul", { id: "design-notes" }, ...notes.map((n) => el("li", { "data-kind": n.kind }, n.message))) : null,
  ].filter(Boolean));
  hero.className = "hero";
  hero.replaceChildren(el("div", {}, view, el("div", { class: "player" }, play, scrub, clock)), side);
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
  // headers over numbers are right-aligned as the numbers are (`numeric`: those columns)
  const header = (names, numeric) => el("thead", {}, el("tr", {}, ...names.map((h, i) => el("th", numeric.includes(i) ? { class: "num" } : {}, h))));
  const bom = el("table", { id: "bom" },
    header(["part", "name", "kind", "count", "unit price", "price"], [3, 4, 5]),
    el("tbody", {}, ...design.bill_of_materials.map((b) => el("tr", {},
      el("td", {}, b.part), el("td", {}, b.name), el("td", {}, b.kind), el("td", { class: "num" }, b.count),
      el("td", { class: "num" }, b.unit_price), el("td", { class: "num" }, b.price))),
    el("tr", {}, el("td", { colspan: 5 }, el("b", {}, "total")), el("td", { class: "num" }, el("b", {}, `${design.total_price} ${design.currency}`)))));
  box.append(el("h3", {}, "Bill of materials"), bom,
    el("p", { class: "muted", id: "bom-caveat" }, "Prices are the catalog's placeholders, not quotes: set your own in your catalog."));
  const m = job.result?.motion;
  if (m) {
    box.append(el("h3", {}, `Joint torques (cycle ${fmt(m.cycle_time_s)} s)`),
      el("table", { id: "joint-loads" },
        header(["joint", "part", "peak N·m", "envelope at peak", "RMS N·m", "rating", "top speed rad/s", "within"], [2, 3, 4, 5, 6]),
        el("tbody", {}, ...m.joints.map((j) => el("tr", {},
          el("td", {}, j.joint), el("td", {}, j.part), el("td", { class: "num" }, fmt(j.peak_torque_nm)),
          el("td", { class: "num" }, fmt(j.envelope_at_peak_nm)), el("td", { class: "num" }, fmt(j.rms_torque_nm)),
          el("td", { class: "num" }, fmt(j.continuous_torque_nm)), el("td", { class: "num" }, fmt(j.max_speed_rad_s)),
          el("td", { class: j.within_envelope && j.within_rating ? "good" : "bad" }, j.within_envelope && j.within_rating ? "yes" : "no"))))));
    if ((m.segments || []).length > 1) {
      // the cycle in order: trajectories, the transitions planned between them, dwells
      box.append(el("h3", {}, "The cycle"),
        el("table", { id: "cycle-segments" },
          header(["segment", "kind", "from s", "takes s"], [2, 3]),
          el("tbody", {}, ...m.segments.map((s) => el("tr", {},
            el("td", {}, s.name), el("td", {}, s.kind),
            el("td", { class: "num" }, fmt(s.start_s)), el("td", { class: "num" }, fmt(s.duration_s)))))));
    }
    if (motion.effort[0]?.length) {
      // as plots/torque.png: per joint |torque|, the envelope at that speed, the rating
      const torqueBox = el("div", { id: "torque-chart" });
      box.append(el("p", { class: "muted" }, "|torque| (blue) against the envelope at that speed (red) and the continuous rating (dashed)"), torqueBox);
      motion.effort[0].forEach((_, j) => {
        const rating = m.joints[j]?.continuous_torque_nm ?? null;
        const cell = el("div", { class: "chart small", "data-joint": j + 1 });
        torqueBox.append(cell);
        const plot = new uPlot({
          width: Math.max(torqueBox.clientWidth, 400), height: 140, scales: { x: { time: false } },
          legend: { live: false },
          axes: [{ values: ticks }, { label: `joint_${j + 1} N·m`, values: ticks }],
          series: [{ label: "t" },
            { label: "|torque|", stroke: "#1c64d1", width: 1.5 },
            { label: "envelope", stroke: "#c92a2a", width: 1 },
            { label: "rating", stroke: "#868e96", width: 1, dash: [5, 4] }],
        }, [motion.times, motion.effort.map((row) => Math.abs(row[j])),
          motion.envelope.map((row) => (row.length ? row[j] : null)), motion.times.map(() => rating)], cell);
        viewerCleanups.push(() => plot.destroy());
      });
    }
  }
  const stem = (job.task_name || "arm").replace(/[^A-Za-z0-9._-]+/g, "_");
  const downloads = [["package (zip)", `${base}/package`, `${stem}-${job.id.slice(0, 8)}.zip`]];
  for (const f of files.files) {
    if (/^(urdf\/.*\.urdf|hrdf\/.*\.hrdf|mjcf\/.*\.xml)$/.test(f)) {
      const [kind, name] = f.split("/");
      const label = kind === "mjcf" ? `MJCF ${name === "scene.xml" ? "scene" : "arm"}` : kind.toUpperCase();
      downloads.push([label, `${base}/package/files/${f}`, name]);
    }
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
      region: () => viewer.region(), // the base region drawn ({size_m, yaw_rad}), or null
    },
  };
  const cleanup = () => {
    viewerCleanups.forEach((c) => c());
    viewer.dispose();
  };
  return cleanup;
}

// a frame's failure in words, and its kind (frames of one kind in a row are one range)
function failure(f) {
  if (!f.reached) return ["off", `${(f.position_error_m * 1000).toFixed(1)} mm, ${f.orientation_error_rad.toFixed(3)} rad off`];
  if (f.collisions.length) return ["contact", `contact: ${f.collisions.join(", ")}`];
  return ["limit", "beyond a joint limit"];
}

// per trajectory, runs of consecutive frames failing the same way: {name, first, last, kind, worst}
export function missedRanges(trajectories) {
  const ranges = [];
  for (const t of trajectories) {
    let run = null;
    t.frames.forEach((f, i) => {
      const bad = !f.reached || f.collisions.length || !f.within_limits;
      const [kind, why] = bad ? failure(f) : [null, null];
      if (run && (!bad || kind !== run.kind || i !== run.last + 1)) { ranges.push(run); run = null; }
      if (!bad) return;
      const size = kind === "off" ? f.position_error_m : 0;
      if (!run) run = { name: t.name, first: i, last: i, kind, worst: why, size };
      else {
        run.last = i;
        if (size > run.size) { run.size = size; run.worst = why; }
      }
    });
    if (run) ranges.push(run);
  }
  return ranges;
}

async function missed(job, box, hero, task, report, targets, verdict, message) {
  const closest = report.closest;
  const view = el("div", { class: "viewer tall", id: "arm-view" });
  const failed = new Set();
  // the verdict, then the closest design and what it misses (the message says the same
  // in one sentence: shown when there is no closest design to show instead)
  const side = el("div", { class: "stack", id: "key-figures" }, verdict, closest ? null : message);
  if (closest) {
    let k = 0;
    for (const t of closest.evaluation.trajectories || []) {
      t.frames.forEach((f) => {
        if (!f.reached || f.collisions.length || !f.within_limits) failed.add(k);
        k += 1;
      });
    }
    const ranges = missedRanges(closest.evaluation.trajectories || []);
    side.append(el("p", {}, "Closest partial design: ", el("b", { id: "closest" }, closest.design)),
      el("ul", { class: "bad" }, ...(closest.evaluation.reasons || []).filter((r) => r.code !== "incomplete").map((r) => el("li", {}, r.message))));
    if (ranges.length) {
      side.append(el("h4", {}, `Frames it misses (${failed.size} of ${k}, red in the view)`),
        el("table", { id: "missed" },
          el("thead", {}, el("tr", {}, el("th", {}, "trajectory"), el("th", { class: "num" }, "frames"), el("th", {}, "why (the worst)"))),
          el("tbody", {}, ...ranges.map((r) => el("tr", {}, el("td", {}, r.name),
            el("td", { class: "num" }, r.first === r.last ? String(r.first) : `${r.first}–${r.last}`),
            el("td", { class: "bad" }, r.worst))))));
    }
  } else {
    const found = report.cost !== null && report.cost !== undefined; // (the job record has no result when cancelled)
    side.append(el("p", { class: "muted", id: "no-closest" }, job.status !== "cancelled"
      ? "No partial design was scored before the job ended."
      : found ? "It was cancelled: the design it had found is not packaged (a cancelled job keeps no package)."
        : "It was cancelled before a partial design was scored: there is none to show."));
  }
  // the closest arm as far as it goes, posed at one frame at a time (a slider)
  const frames = (closest?.evaluation.trajectories || []).flatMap((t) => t.frames.map((f, i) => ({ name: t.name, i, f })));
  const step = el("input", { type: "range", id: "closest-frame", min: 0, max: Math.max(frames.length - 1, 0), step: 1, value: 0 });
  const shown = el("span", { class: "muted", id: "closest-frame-label" });
  hero.className = "hero";
  hero.replaceChildren(el("div", {}, view, closest?.urdf && frames.length ? el("div", { class: "player" }, el("span", {}, "frame"), step, shown) : null), side);
  const viewer = new Viewer(view);
  viewer.setObstacles(task.obstacles);
  viewer.setBase(task.base);
  viewer.setFrames("targets", targets, { size: 0.025, failed });
  let robot = null;
  if (closest?.urdf && frames.length) {
    robot = await viewer.loadRobot(closest.urdf, `/v1/jobs/${job.id}/package/files`);
    const names = Object.values(robot.joints).filter((j) => j.jointType !== "fixed").map((j) => j.name)
      .sort((a, b) => Number(a.split("_")[1]) - Number(b.split("_")[1]));
    const pose = (k) => {
      const { name, i, f } = frames[k];
      names.forEach((joint, j) => robot.setJointValue(joint, f.q_rad[j] ?? 0));
      robot.updateMatrixWorld(true);
      shown.textContent = `${name} ${i}${failed.has(k) ? " (missed)" : ""}`;
    };
    step.addEventListener("input", () => pose(Number(step.value)));
    pose(0);
  }
  viewer.fit();
  window.armsynth = {
    ...(window.armsynth || {}),
    closest: { shown: Boolean(robot), joints: robot ? Object.values(robot.joints).filter((j) => j.jointType !== "fixed").length : 0 },
  };
  return () => viewer.dispose();
}
