// The API from the browser: JSON calls with the API key (when one is set), problem+json
// errors as ApiError, and Server-Sent Events read over fetch (EventSource cannot send
// the Authorization header).

const KEY = "armsynth.apiKey";

export function apiKey() {
  return localStorage.getItem(KEY) || "";
}

export function setApiKey(key) {
  if (key) localStorage.setItem(KEY, key);
  else localStorage.removeItem(KEY);
}

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem?.detail || problem?.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem || {};
    this.errors = this.problem.errors || [];
  }
}

function headers(extra = {}) {
  const h = { ...extra };
  const key = apiKey();
  if (key) h.Authorization = `Bearer ${key}`;
  return h;
}

export async function raw(path, options = {}) {
  const response = await fetch(path, { ...options, headers: headers(options.headers) });
  if (!response.ok) {
    let problem = null;
    try {
      problem = await response.json();
    } catch {
      problem = { title: response.statusText };
    }
    throw new ApiError(response.status, problem);
  }
  return response;
}

// a catalog as a picker lists it: a tenant's own marked so
export const catalogLabel = (c) => (c.source === "tenant" ? `${c.name} (yours)` : c.name);

export async function get(path) {
  return (await raw(path)).json();
}

export async function text(path) {
  return (await raw(path)).text();
}

export async function bytes(path) {
  return (await raw(path)).arrayBuffer();
}

export async function post(path, body) {
  const response = await raw(path, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  return response.status === 204 ? null : response.json();
}

// Follow a job's event stream: onEvent(name, data) for each event until the stream
// ends or `signal` aborts; reconnects (after 1 s) when the connection drops early.
export async function follow(path, onEvent, signal) {
  while (!signal.aborted) {
    let ended = false;
    try {
      const response = await raw(path, { signal, headers: { Accept: "text/event-stream" } });
      const reader = response.body.getReader();
      const decoder = new TextDecoder();
      let buffer = "";
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += decoder.decode(value, { stream: true });
        let cut;
        while ((cut = buffer.indexOf("\n\n")) >= 0) {
          const block = buffer.slice(0, cut);
          buffer = buffer.slice(cut + 2);
          let name = "message";
          const data = [];
          for (const line of block.split("\n")) {
            if (line.startsWith("event:")) name = line.slice(6).trim();
            else if (line.startsWith("data:")) data.push(line.slice(5).trimStart());
          }
          if (!data.length) continue;
          const parsed = JSON.parse(data.join("\n"));
          onEvent(name, parsed);
          if (name === "end") ended = true;
        }
      }
    } catch (error) {
      if (signal.aborted) return;
      if (error instanceof ApiError && error.status !== 503) throw error;
    }
    if (ended) return;
    await new Promise((resolve) => setTimeout(resolve, 1000));
  }
}

// Save bytes the API gave as a file of the user's (a blob: URL, no second request).
export async function download(path, filename) {
  const blob = await (await raw(path)).blob();
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}
