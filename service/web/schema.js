// A JSON Schema (2020-12) checker for the subset the API's schemas use (pydantic's
// output: $ref, type, properties, required, additionalProperties, items, prefixItems,
// min/maxItems, minimum, maximum, exclusive bounds, min/maxLength, enum, anyOf).
// validate(schema, value) gives [{field, problem}], each field a dotted path like the
// API's own ("trajectories.0.frames.3.xyz.1").

function typeOf(value) {
  if (value === null) return "null";
  if (Array.isArray(value)) return "array";
  if (typeof value === "number") return Number.isInteger(value) ? "integer" : "number";
  return typeof value; // string, boolean, object
}

function typeMatches(expected, value) {
  const actual = typeOf(value);
  if (expected === "number") return actual === "number" || actual === "integer";
  return expected === actual;
}

function resolve(root, schema) {
  let s = schema;
  while (s && s.$ref) {
    const path = s.$ref.replace(/^#\//, "").split("/");
    s = path.reduce((node, key) => node[key], root);
  }
  return s;
}

function check(root, schema, value, path, errors) {
  const s = resolve(root, schema);
  if (!s || s === true) return;
  const at = path.join(".");
  const fail = (problem) => errors.push({ field: at, problem });
  if (s.anyOf) {
    const branches = s.anyOf.map((b) => {
      const found = [];
      check(root, b, value, path, found);
      return { branch: resolve(root, b), found };
    });
    if (branches.some((b) => b.found.length === 0)) return;
    const typed = branches.find((b) => b.branch.type && typeMatches(b.branch.type, value));
    const shown = typed || branches.find((b) => b.branch.type !== "null") || branches[0];
    errors.push(...shown.found);
    return;
  }
  if (s.type && !typeMatches(s.type, value)) {
    const names = { integer: "a whole number", number: "a number", string: "text",
      array: "a list", object: "an object", boolean: "true or false", null: "null" };
    fail(`must be ${names[s.type] || s.type}`);
    return;
  }
  if (s.enum && !s.enum.some((e) => e === value)) {
    fail(`must be one of ${s.enum.map((e) => JSON.stringify(e)).join(", ")}`);
    return;
  }
  if (typeof value === "number") {
    if (!Number.isFinite(value)) fail("must be finite");
    if (s.minimum !== undefined && value < s.minimum) fail(`must be ≥ ${s.minimum}`);
    if (s.maximum !== undefined && value > s.maximum) fail(`must be ≤ ${s.maximum}`);
    if (s.exclusiveMinimum !== undefined && value <= s.exclusiveMinimum) {
      fail(`must be > ${s.exclusiveMinimum}`);
    }
    if (s.exclusiveMaximum !== undefined && value >= s.exclusiveMaximum) {
      fail(`must be < ${s.exclusiveMaximum}`);
    }
  }
  if (typeof value === "string") {
    if (s.minLength !== undefined && value.length < s.minLength) {
      fail(s.minLength === 1 ? "must not be empty" : `needs at least ${s.minLength} characters`);
    }
    if (s.maxLength !== undefined && value.length > s.maxLength) {
      fail(`must be at most ${s.maxLength} characters`);
    }
  }
  if (Array.isArray(value)) {
    if (s.minItems !== undefined && value.length < s.minItems) {
      fail(`needs at least ${s.minItems} item${s.minItems === 1 ? "" : "s"}`);
    }
    if (s.maxItems !== undefined && value.length > s.maxItems) {
      fail(`takes at most ${s.maxItems} items`);
    }
    value.forEach((item, i) => {
      const itemSchema = s.prefixItems && i < s.prefixItems.length ? s.prefixItems[i] : s.items;
      if (itemSchema) check(root, itemSchema, item, [...path, i], errors);
    });
  }
  if (typeOf(value) === "object") {
    const properties = s.properties || {};
    for (const name of s.required || []) {
      if (!(name in value)) errors.push({ field: [...path, name].join("."), problem: "is required" });
    }
    for (const [name, item] of Object.entries(value)) {
      if (name in properties) check(root, properties[name], item, [...path, name], errors);
      else if (s.additionalProperties === false) {
        errors.push({ field: [...path, name].join("."), problem: "is not a field of this object" });
      } else if (s.additionalProperties && typeof s.additionalProperties === "object") {
        check(root, s.additionalProperties, item, [...path, name], errors);
      }
    }
  }
}

export function validate(schema, value) {
  const errors = [];
  check(schema, schema, value, [], errors);
  return errors;
}
