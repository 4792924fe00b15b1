// The catalog: every part with its figures and a 3D preview of its shapes and
// interfaces (the input and output frames as triads); the kits.

import * as THREE from "./vendor/three/build/three.module.js";
import { STLLoader } from "./vendor/three/examples/jsm/loaders/STLLoader.js";
import { bytes, catalogLabel, get } from "./api.js";
import { poseMatrix } from "./poses.js";
import { Viewer } from "./scene.js";
import { el } from "./dom.js";


const n = (v, digits = 3) => (v === null || v === undefined ? "" : Number(v.toPrecision(digits)).toString());

async function shapes(part) {
  const group = new THREE.Group();
  const material = new THREE.MeshStandardMaterial({ color: 0x8f99a3, metalness: 0.1, roughness: 0.7, side: THREE.DoubleSide });
  for (const g of part.geometry) {
    let geometry;
    if (g.shape === "box") geometry = new THREE.BoxGeometry(...g.size_m);
    else if (g.shape === "sphere") geometry = new THREE.SphereGeometry(g.radius_m, 32, 16);
    else if (g.shape === "cylinder") {
      geometry = new THREE.CylinderGeometry(g.radius_m, g.radius_m, g.length_m, 32);
      geometry.rotateX(Math.PI / 2);
    } else {
      geometry = new STLLoader().parse(await bytes(g.url));
      geometry.scale(g.scale, g.scale, g.scale);
    }
    const mesh = new THREE.Mesh(geometry, material);
    mesh.applyMatrix4(poseMatrix({ xyz: g.xyz_m, quat_xyzw: g.quat_xyzw }));
    group.add(mesh);
  }
  return group;
}

export async function render(main) {
  const catalogs = await get("/v1/catalogs");
  const pick = el("select", { id: "catalog-select" }, ...catalogs.map((c) => el("option", { value: c.name }, catalogLabel(c))));
  const about = el("p", { class: "muted" });
  const table = el("tbody");
  const kits = el("tbody");
  const detail = el("div", { id: "part-detail" });
  const view = el("div", { class: "viewer", id: "part-view" });
  main.append(
    el("h2", {}, "Catalog"),
    el("div", { class: "toolbar" }, el("label", {}, "Catalog ", pick)), about,
    el("div", { class: "parts-grid" },
      el("div", {}, el("table", { id: "parts" }, el("thead", {}, el("tr", {},
        ...["part", "kind", "price", "mass kg", "peak N·m", "rated N·m", "speed rad/s"].map((h) => el("th", {}, h)))), table),
      el("h3", {}, "Kits"), el("table", { id: "kits" }, el("thead", {}, el("tr", {}, el("th", {}, "kit"), el("th", {}, "design"))), kits)),
      el("div", { class: "stack" }, view, detail)),
  );
  const viewer = new Viewer(view);
  let selected = null;

  async function showPart(part, row) {
    if (selected) selected.classList.remove("selected");
    selected = row;
    row.classList.add("selected");
    const drawn = await shapes(part);
    if (selected !== row) return; // another part was picked while these meshes loaded
    viewer.set("part", drawn);
    const frames = [part.input, part.output_in_part].filter(Boolean).map((i) => ({ xyz: i.xyz_m, quat_xyzw: i.quat_xyzw }));
    viewer.setFrames("interfaces", frames, { size: 0.05, path: false });
    viewer.fit();
    const a = part.actuator;
    const iface = (name, i) => (i ? el("li", {}, `${name}: ${i.type} (${i.polarity}) at [${i.xyz_m.map((v) => n(v)).join(", ")}] m`) : null);
    detail.replaceChildren(
      el("h3", {}, part.name), el("p", { class: "muted" }, `${part.id} · ${part.kind} · ${part.price} · ${n(part.mass_kg)} kg`),
      el("ul", {}, iface("input", part.input), iface("output", part.output && { ...part.output, ...part.output_in_part }),
        a ? el("li", {}, `peak ${n(a.peak_torque_nm)} N·m, rated ${n(a.continuous_torque_nm)} N·m, ${n(a.max_speed_rad_s)} rad/s` +
          (a.position_limits_rad ? `, limits ${a.position_limits_rad.map((v) => n(v)).join(" to ")} rad` : ", continuous")) : null,
        part.tool_xyz_m ? el("li", {}, `tool point at [${part.tool_xyz_m.map((v) => n(v)).join(", ")}] m`) : null,
        part.cut_to_length ? el("li", { class: "cut" }, `cut to length from ${part.cut_to_length.extension_range_m.map((v) => n(v)).join(" to ")} m` +
          ` (shown at the shortest; +${part.cut_to_length.price_per_m} and +${n(part.cut_to_length.mass_per_m)} kg per m)`) : null),
    );
  }

  async function load() {
    const [c, kitList] = await Promise.all([get(`/v1/catalogs/${pick.value}`), get(`/v1/catalogs/${pick.value}/kits`)]);
    const whose = c.source === "tenant"
      ? `yours, version ${c.version} of ${c.versions}, pushed ${c.created_at}${c.extends ? `, extends ${c.extends}` : ""}`
      : `shipped, version ${c.version}`;
    about.textContent = `${c.description} (${c.part_count} parts, prices in ${c.currency}; ${whose})`;
    table.replaceChildren(...c.parts.map((p) => {
      const row = el("tr", { class: "clickable", "data-part": p.id },
        el("td", {}, p.name, el("br"), el("span", { class: "muted" }, p.id)), el("td", {}, p.kind),
        el("td", { class: "num" }, p.price), el("td", { class: "num" }, n(p.mass_kg)),
        el("td", { class: "num" }, n(p.actuator?.peak_torque_nm)), el("td", { class: "num" }, n(p.actuator?.continuous_torque_nm)),
        el("td", { class: "num" }, n(p.actuator?.max_speed_rad_s)));
      row.addEventListener("click", () => showPart(p, row));
      return row;
    }));
    kits.replaceChildren(...kitList.map((k) => el("tr", {}, el("td", {}, k.name), el("td", {}, k.design))));
    const first = table.querySelector("tr");
    if (first) showPart(c.parts[0], first);
  }
  pick.addEventListener("change", load);
  await load();
  return () => viewer.dispose();
}
