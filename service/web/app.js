// The web app: one page, a view per route after '#' (#/designer, #/jobs, #/jobs/ID,
// #/catalog). Each view module exports render(main, params) and may return a cleanup.

import { apiKey, setApiKey } from "./api.js";

const views = {
  designer: () => import("./designer.js"),
  jobs: () => import("./jobs.js"),
  job: () => import("./job.js"),
  catalog: () => import("./catalog.js"),
};

let cleanup = null;
let generation = 0;

export function notify(message) {
  const box = document.getElementById("notice");
  box.textContent = message || "";
  box.hidden = !message;
}

function route() {
  const [, name = "designer", id] = (location.hash || "#/designer").split("/");
  if (name === "jobs" && id) return { view: "job", id };
  return { view: views[name] ? name : "designer", id };
}

async function show() {
  const mine = ++generation;
  if (cleanup) {
    cleanup();
    cleanup = null;
  }
  notify("");
  const { view, id } = route();
  for (const a of document.querySelectorAll("header nav a")) {
    a.classList.toggle("active", a.dataset.view === (view === "job" ? "jobs" : view));
  }
  const main = document.getElementById("page");
  main.replaceChildren();
  try {
    const module = await views[view]();
    if (mine !== generation) return;
    cleanup = (await module.render(main, { id })) || null;
  } catch (error) {
    notify(`This page could not load: ${error.message}`);
  }
}

function keyDialog() {
  const dialog = document.getElementById("key-dialog");
  const input = document.getElementById("key-input");
  document.getElementById("key-button").addEventListener("click", () => {
    input.value = apiKey();
    dialog.showModal();
  });
  dialog.addEventListener("close", () => {
    if (dialog.returnValue === "save") {
      setApiKey(input.value.trim());
      show();
    }
  });
}

window.addEventListener("hashchange", show);
keyDialog();
show();
