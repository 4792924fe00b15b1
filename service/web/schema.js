// The task's JSON Schema (the API's own, /v1/schemas/task) checked in the browser by a
// vetted validator, @cfworker/json-schema (vendored; it compiles no code at run time, so
// it runs under the app's Content-Security-Policy). validate(schema, value) gives
// [{field, problem}], each field a dotted path like the API's ("trajectories.0.frames.3.xyz.1"),
// the deepest problems only, each said in the app's words from the keyword that failed
// and its value in the schema. The server's validation (POST /v1/tasks/validate) is the
// truth; this one answers as the user types.

import { Validator } from "./vendor/@cfworker/json-schema/dist/esm/index.js";

const validators = new WeakMap();
const TYPES = { integer: "a whole number", number: "a number", string: "text",
  array: "a list", object: "an object", boolean: "true or false", null: "null" };

const unescape = (p) => decodeURIComponent(p).replace(/~1/g, "/").replace(/~0/g, "~");

function dotted(instanceLocation) {
  return instanceLocation.replace(/^#\/?/, "").split("/").filter((p) => p !== "").map(unescape).join(".");
}

// the value a keywordLocation ("#/properties/tolerance/$ref/properties/position/exclusiveMinimum") points at
function keywordValue(root, keywordLocation) {
  let node = root;
  for (const part of keywordLocation.replace(/^#\/?/, "").split("/").filter((p) => p !== "").map(unescape)) {
    if (node === undefined || node === null) return undefined;
    if (part === "$ref" && typeof node.$ref === "string") {
      node = node.$ref.replace(/^#\/?/, "").split("/").map(unescape).reduce((n, key) => n?.[key], root);
    } else {
      node = node[part];
    }
  }
  return node;
}

function say(root, e) {
  const v = keywordValue(root, e.keywordLocation);
  const field = dotted(e.instanceLocation);
  const named = /"([^"]+)"/.exec(e.error)?.[1];
  const child = named !== undefined ? (field ? `${field}.${named}` : named) : field;
  switch (e.keyword) {
    case "exclusiveMinimum": return { field, problem: `must be > ${v}` };
    case "minimum": return { field, problem: `must be ≥ ${v}` };
    case "exclusiveMaximum": return { field, problem: `must be < ${v}` };
    case "maximum": return { field, problem: `must be ≤ ${v}` };
    case "type": return { field, problem: `must be ${[].concat(v).map((t) => TYPES[t] || t).join(" or ")}`, types: [].concat(v) };
    case "enum": return { field, problem: `must be one of ${(v || []).map((x) => JSON.stringify(x)).join(", ")}` };
    case "const": return { field, problem: `must be ${JSON.stringify(v)}` };
    case "minItems": return { field, problem: `needs at least ${v} item${v === 1 ? "" : "s"}` };
    case "maxItems": return { field, problem: `takes at most ${v} items` };
    case "minLength": return { field, problem: v === 1 ? "must not be empty" : `needs at least ${v} characters` };
    case "maxLength": return { field, problem: `must be at most ${v} characters` };
    case "required": return { field: child, problem: "is required" };
    case "additionalProperties": return { field: child, problem: "is not a field of this object" };
    default: return { field, problem: e.error };
  }
}

// keywords that only say a part below them failed (that part's own problem is kept)
const WRAPPERS = new Set(["properties", "items", "prefixItems", "$ref", "allOf", "anyOf", "oneOf", "additionalItems", "unevaluatedProperties", "unevaluatedItems"]);

export function validate(schema, value) {
  let validator = validators.get(schema);
  if (!validator) {
    validator = new Validator(schema, "2020-12", false);
    validators.set(schema, validator);
  }
  const { valid, errors } = validator.validate(value);
  if (valid) return [];
  const found = errors.filter((e) => !WRAPPERS.has(e.keyword) || e.keyword === "additionalProperties").map((e) => say(schema, e));
  // of the problems at a field and below it, the deepest: an anyOf's branches each
  // complain; the one that reaches furthest into the value is the one meant
  const deepest = found.filter((e) => !found.some((o) => o.field.startsWith(e.field ? `${e.field}.` : "") && o.field !== e.field));
  // at one field, an anyOf's type complaints give way to a real problem (a number out
  // of range is not "must be null"), else they are one: "must be a number or null"
  const out = [];
  for (const field of [...new Set(deepest.map((e) => e.field))]) {
    const here = deepest.filter((e) => e.field === field);
    const real = here.filter((e) => !e.types);
    if (real.length) {
      for (const problem of [...new Set(real.map((e) => e.problem))]) out.push({ field, problem });
    } else {
      const types = [...new Set(here.flatMap((e) => e.types))];
      out.push({ field, problem: `must be ${types.map((t) => TYPES[t] || t).join(" or ")}` });
    }
  }
  return out;
}
