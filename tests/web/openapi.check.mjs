// node openapi.check.mjs SPEC.yaml ROUTES.txt
//
// Checks that SPEC.yaml (schema/openapi.yaml) is a valid OpenAPI document, by the validator
// @seriousme/openapi-schema-validator (the OpenAPI Initiative's JSON Schema for the version, and
// every $ref resolved), that each operation declares exactly the path parameters its path names,
// and that its (method, path) pairs are the routes the daemon serves. ROUTES.txt is what
// `poreflowd --routes` prints: one `METHOD /api/v1/path/{id}` a line (blank lines and # comments
// skipped). A route outside the servers' base path (the page: /, /app.js, ...) is left out
// unless the spec describes it. Path parameters match whatever their names ({id} and {name} are
// alike). Prints what differs and exits 1 if anything does; 2 for bad arguments or input.
import { readFileSync } from "node:fs";
import { Validator } from "@seriousme/openapi-schema-validator";
import { parseDocument } from "yaml";

const kMethods = ["get", "put", "post", "delete", "options", "head", "patch", "trace"];

function fail(code, lines) {
  for (const line of lines) console.error(line);
  process.exit(code);
}

function read(file) {
  try {
    return readFileSync(file, "utf-8");
  } catch (e) {
    fail(2, [`openapi.check: cannot read ${file}: ${e.message}`]);
  }
}

/// The YAML, parsed strictly: a syntax error or a duplicate key is an error with its line.
function parseSpec(file) {
  const doc = parseDocument(read(file), { uniqueKeys: true, prettyErrors: true });
  if (doc.errors.length) fail(1, [`${file}: not valid YAML:`, ...doc.errors.map((e) => `  ${e.message}`)]);
  return doc.toJS();
}

async function validate(file, spec) {
  const validator = new Validator({ allErrors: true });
  // A copy: the validator may add to what it is given.
  const result = await validator.validate(structuredClone(spec));
  if (result.valid) return validator.specificationVersion;
  const errors = typeof result.errors === "string" ? [`  ${result.errors}`]
    : result.errors.map((e) => `  ${e.instancePath || "/"}: ${e.message}` +
        (e.params && Object.keys(e.params).length ? ` ${JSON.stringify(e.params)}` : ""));
  fail(1, [`${file}: not a valid OpenAPI document (${validator.specificationVersion ?? "no openapi version"}):`, ...errors]);
}

/// "/jobs/{id}/result" -> "/jobs/{}/result": parameters match whatever their names.
const shape = (path) => path.replace(/\{[^}/]*\}/g, "{}");

function resolveParameter(spec, p) {
  const prefix = "#/components/parameters/";
  if (p && typeof p.$ref === "string" && p.$ref.startsWith(prefix))
    return spec.components?.parameters?.[p.$ref.slice(prefix.length)];
  return p;
}

/// The base path of the servers (all must agree): "/api/v1" for http://127.0.0.1:8080/api/v1.
function basePath(file, spec) {
  const urls = (spec.servers ?? [{ url: "/" }]).map((s) => s.url);
  const paths = [...new Set(urls.map((u) => new URL(u, "http://localhost").pathname.replace(/\/+$/, "")))];
  if (paths.length !== 1) fail(1, [`${file}: the servers disagree on the base path: ${urls.join(", ")}`]);
  return paths[0];
}

/// The operations as "METHOD /base/path" (keyed by shape), and any path parameter mismatches.
function describedRoutes(spec, base) {
  const routes = new Map();
  const problems = [];
  for (const [path, item] of Object.entries(spec.paths ?? {})) {
    const named = [...path.matchAll(/\{([^}/]*)\}/g)].map((m) => m[1]).sort();
    const shared = (item.parameters ?? []).map((p) => resolveParameter(spec, p));
    for (const method of kMethods) {
      const op = item[method];
      if (!op) continue;
      const route = `${method.toUpperCase()} ${base}${path}`;
      routes.set(`${method.toUpperCase()} ${shape(base + path)}`, route);
      // An operation's parameters override the path's of the same name and place.
      const params = new Map();
      for (const p of [...shared, ...(op.parameters ?? []).map((q) => resolveParameter(spec, q))])
        if (p) params.set(`${p.in}:${p.name}`, p);
      const declared = [...params.values()].filter((p) => p.in === "path").map((p) => p.name).sort();
      if (JSON.stringify(declared) !== JSON.stringify(named))
        problems.push(`  ${route}: the path names {${named.join("}, {")}} but declares the path parameters [${declared.join(", ")}]`);
    }
  }
  return { routes, problems };
}

/// ROUTES.txt: "METHOD /path" a line, keyed by shape.
function servedRoutes(file) {
  const routes = new Map();
  const bad = [];
  read(file).split("\n").forEach((raw, k) => {
    const line = raw.trim();
    if (!line || line.startsWith("#")) return;
    const m = /^([A-Z]+)\s+(\/\S*)$/.exec(line);
    if (!m) return bad.push(`  ${file}:${k + 1}: not "METHOD /path": ${JSON.stringify(raw)}`);
    routes.set(`${m[1]} ${shape(m[2])}`, `${m[1]} ${m[2]}`);
  });
  if (bad.length) fail(2, [`${file}: malformed lines:`, ...bad]);
  return routes;
}

const [specFile, routesFile] = process.argv.slice(2);
if (!specFile || !routesFile) fail(2, ["usage: node openapi.check.mjs SPEC.yaml ROUTES.txt"]);

const spec = parseSpec(specFile);
const version = await validate(specFile, spec);
const base = basePath(specFile, spec);
const described = describedRoutes(spec, base);
const served = servedRoutes(routesFile);
const underBase = (route) => base === "" || route.split(" ")[1] === base || route.split(" ")[1].startsWith(base + "/");

const servedApi = [...served].filter(([key]) => underBase(key) || described.routes.has(key));
if (servedApi.length === 0)
  fail(1, [`${routesFile}: no route under ${base || "/"} (did poreflowd --routes print nothing?)`]);
const undescribed = servedApi.filter(([key]) => !described.routes.has(key)).map(([, route]) => route);
const unserved = [...described.routes].filter(([key]) => !served.has(key)).map(([, route]) => route);

const report = [];
if (described.problems.length) report.push(`${specFile}: path parameters that do not match their paths:`, ...described.problems);
if (undescribed.length) report.push(`served by the daemon but not described in ${specFile}:`, ...undescribed.map((r) => `  ${r}`));
if (unserved.length) report.push(`described in ${specFile} but not served by the daemon:`, ...unserved.map((r) => `  ${r}`));
if (report.length) fail(1, report);
console.log(`${specFile}: valid OpenAPI ${version}; its ${described.routes.size} operations are the ${servedApi.length} routes served under ${base || "/"}` +
            ` (${served.size - servedApi.length} others left out)`);
