// The jobs: newest first, filtered by status, refreshed every second and a half; a
// queued or running job can be cancelled from here.

import { get, post } from "./api.js";
import { notify } from "./app.js";
import { el } from "./dom.js";

const STATUSES = ["", "queued", "running", "succeeded", "failed", "cancelled"];


export function when(iso) {
  return iso ? new Date(iso).toLocaleString() : "";
}

export function seconds(s) {
  if (s === null || s === undefined) return "";
  return s < 60 ? `${s.toFixed(1)} s` : `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
}

export async function render(main) {
  const params = new URLSearchParams(location.hash.split("?")[1] || "");
  let status = params.get("status") || "";
  let pages = 1; // pages of 50 shown (each refresh follows the cursors that far)
  const filter = el("select", { id: "status-filter" },
    ...STATUSES.map((s) => el("option", { value: s, selected: s === status }, s || "every status")));
  const body = el("tbody");
  const more = el("button", { type: "button", class: "quiet", hidden: true, onclick: () => { pages += 1; load(); } }, "More");
  main.append(
    el("h2", {}, "Jobs"),
    el("div", { class: "toolbar" }, el("label", {}, "Show ", filter), el("a", { href: "#/designer" }, "New task…")),
    el("table", { id: "jobs-table" },
      el("thead", {}, el("tr", {}, ...["created", "task", "status", "design", "cost", "verdict", "elapsed", ""].map((h) => el("th", {}, h)))),
      body),
    more,
  );
  filter.addEventListener("change", () => {
    status = filter.value;
    load();
  });

  let stopped = false;
  let timer = null;
  async function load() {
    clearTimeout(timer);
    try {
      const items = [];
      let cursor = null;
      for (let k = 0; k < pages; k++) {
        const query = new URLSearchParams({ limit: "50" });
        if (status) query.set("status", status);
        if (cursor) query.set("cursor", cursor);
        const page = await get(`/v1/jobs?${query}`);
        items.push(...page.items);
        cursor = page.next_cursor;
        if (!cursor) break;
      }
      if (stopped) return;
      body.replaceChildren(...items.map(row));
      if (!items.length) body.append(el("tr", {}, el("td", { colspan: 7, class: "muted" }, "No jobs yet.")));
      more.hidden = !cursor;
      notify("");
    } catch (error) {
      notify(error.status === 401 ? "This server needs an API key (top right)." : `Jobs could not load: ${error.message}`);
    }
    if (!stopped) timer = setTimeout(load, 1500);
  }

  function row(job) {
    const p = job.progress || {};
    const r = job.result || {};
    const live = job.status === "queued" || job.status === "running";
    const cancel = live
      ? el("button", { type: "button", class: "danger", "data-cancel": job.id, onclick: async (event) => {
        event.stopPropagation();
        try { await post(`/v1/jobs/${job.id}/cancel`); } catch (error) { notify(error.message); }
        load();
      } }, job.cancel_requested ? "Cancelling…" : "Cancel")
      : null;
    const tr = el("tr", { class: "clickable", "data-job": job.id, onclick: () => { location.hash = `#/jobs/${job.id}`; } },
      el("td", {}, when(job.created_at)),
      el("td", {}, el("a", { href: `#/jobs/${job.id}` }, job.task_name || job.id.slice(0, 8))),
      el("td", {}, el("span", { class: `status ${job.status}` }, job.status)),
      el("td", {}, r.design || p.best_design || ""),
      el("td", { class: "num" }, r.cost ?? p.best_cost ?? ""),
      el("td", { class: "verdict" }, job.verdict || ""),
      el("td", { class: "num" }, seconds(p.elapsed_s)),
      el("td", {}, cancel));
    if (cancel && job.cancel_requested) cancel.disabled = true;
    return tr;
  }

  await load();
  return () => {
    stopped = true;
    clearTimeout(timer);
  };
}
