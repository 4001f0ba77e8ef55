#!/usr/bin/env node
// npm run check:core: the core's size and layering rules, and the C++/TypeScript contract,
// checked without a compiler (plain Node, no dependencies). Fails with the list of what breaks
// them. The rules are written down here; docs/architecture.md describes the layers.
import { readFileSync, readdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = join(dirname(fileURLToPath(import.meta.url)), '..');
const SRC = join(ROOT, 'wasm-core/src');
const MAX_FUNCTION_LINES = 150;
const MAX_FILE_LINES = 700;

// Layering of the core, top to bottom:
//   boundary.cpp            the C API (the only file that knows Emscripten or extern "C")
//   fit.{h,cpp}, report.*   the Fitter session: runs the stages in order and caches them
//   stage files             weld, tet_volume, skeleton_*, local_adjust, girth, drape, metrics, ...
//   shared utilities        types.h, mesh_utils, laplacian, bvh, inside_test, surface_constraint
// A file includes only files of its own layer or below; fit.h is included only by the session's
// own files, local_adjust.h only by the session and the adjuster's own files (no other stage builds
// on the adjuster), adjust_state.h (the adjuster's iteration state) only by the adjuster, and
// triangle_geometry.h only by the BVH and the inside test.
const BOUNDARY = new Set(['boundary.cpp']);
const SESSION = new Set(['fit.h', 'fit.cpp', 'fit_drape.cpp', 'report.h', 'report.cpp']);
const INCLUDERS_OF = {
  'fit.h': new Set(['boundary.cpp', 'fit.cpp', 'fit_drape.cpp', 'report.cpp']),
  'report.h': new Set(['fit.h', 'fit.cpp', 'report.cpp']),
  'local_adjust.h': new Set(['fit.h', 'local_adjust.cpp', 'adjust_state.h']),
  'adjust_state.h': new Set(['local_adjust.cpp', 'penetration.cpp', 'edge_contact.cpp']),
  'triangle_geometry.h': new Set(['bvh.cpp', 'inside_test.cpp']),   // the BVH's leaf tests, inlined
};
const BOUNDARY_ONLY = [/^emscripten\//];   // system headers only the boundary may include

// Replaces comments, string and character literals by spaces (newlines kept), so that braces
// and includes inside them do not count.
function stripCode(text) {
  let out = '';
  for (let i = 0; i < text.length; ) {
    const c = text[i], n = text[i + 1];
    if (c === '/' && n === '/') {
      while (i < text.length && text[i] !== '\n') out += ' ', i++;
    } else if (c === '/' && n === '*') {
      out += '  ', i += 2;
      while (i < text.length && !(text[i] === '*' && text[i + 1] === '/')) out += text[i] === '\n' ? '\n' : ' ', i++;
      out += '  ', i += 2;
    } else if (c === '"' || c === "'") {
      out += ' ', i++;
      while (i < text.length && text[i] !== c) {
        if (text[i] === '\\') out += ' ', i++;
        out += text[i] === '\n' ? '\n' : ' ', i++;
      }
      out += ' ', i++;
    } else {
      out += c, i++;
    }
  }
  return out;
}

// Function bodies (free functions, member functions, bodies inside a class) with their first and
// last line: a `{` whose enclosing braces are all namespaces, classes or extern "C" blocks and
// whose header has a parameter list. Lambdas and blocks inside a function count as its lines.
export function functionSpans(text) {
  const code = stripCode(text);
  const spans = [];
  const stack = [];   // { kind: 'container' | 'function' | 'block', name, line }
  let header = '', headerLine = 1, line = 1;
  for (let i = 0; i < code.length; i++) {
    const c = code[i];
    if (c === '\n') { line++; header += ' '; continue; }
    if (c === '{') {
      const h = header.trim();
      const inFunction = stack.some((s) => s.kind !== 'container');
      let kind = 'block';
      if (!inFunction) {
        if (/\bnamespace\b|\bextern\s*$|^\s*$/.test(h) || /\b(class|struct|union|enum)\b[^()]*$/.test(h)) kind = 'container';
        else if (/\)/.test(h) && !/=\s*$/.test(h)) kind = 'function';
      }
      const name = (h.match(/([~\w:]+)\s*\(/) ?? [, h.slice(0, 40)])[1];
      stack.push({ kind, name, line: kind === 'function' ? headerLine : line });
      header = '';
      continue;
    }
    if (c === '}') {
      const top = stack.pop();
      if (top && top.kind === 'function') spans.push({ name: top.name, first: top.line, last: line });
      header = '';
      continue;
    }
    if (c === ';') { header = ''; continue; }
    if (header.trim() === '' && !/\s/.test(c)) headerLine = line;
    if (c === '#' && header.trim() === '') {   // a preprocessor line is no header
      while (i < code.length && code[i] !== '\n') i++;
      i--;
      continue;
    }
    header += c;
  }
  return spans;
}

export function includes(text) {
  return [...text.matchAll(/^\s*#\s*include\s*([<"])([^>"]+)[>"]/gm)].map((m) => ({ local: m[1] === '"', path: m[2] }));
}

function layer(file) {
  if (BOUNDARY.has(file)) return 2;
  if (SESSION.has(file)) return 1;
  return 0;
}

export function checkCore(src = SRC) {
  const problems = [];
  const files = readdirSync(src).filter((f) => /\.(h|cpp)$/.test(f)).sort();
  for (const file of files) {
    const text = readFileSync(join(src, file), 'utf8');
    const lines = text.split('\n').length - (text.endsWith('\n') ? 1 : 0);
    if (lines > MAX_FILE_LINES) problems.push(`${file}: ${lines} lines (at most ${MAX_FILE_LINES} a file)`);
    for (const f of functionSpans(text)) {
      const n = f.last - f.first + 1;
      if (n > MAX_FUNCTION_LINES)
        problems.push(`${file}:${f.first}: function ${f.name} has ${n} lines (at most ${MAX_FUNCTION_LINES})`);
    }
    for (const inc of includes(text)) {
      if (!inc.local) {
        if (!BOUNDARY.has(file) && BOUNDARY_ONLY.some((re) => re.test(inc.path)))
          problems.push(`${file}: includes <${inc.path}>, which only ${[...BOUNDARY].join(', ')} may`);
        continue;
      }
      if (!files.includes(inc.path)) {
        problems.push(`${file}: includes "${inc.path}", which is not in wasm-core/src`);
        continue;
      }
      const allowed = INCLUDERS_OF[inc.path];
      if (allowed && !allowed.has(file))
        problems.push(`${file}: includes "${inc.path}", which only ${[...allowed].join(', ')} may`);
      if (layer(inc.path) > layer(file))
        problems.push(`${file}: includes "${inc.path}" from a layer above it (stage files do not know the session or the boundary)`);
    }
    if (!BOUNDARY.has(file) && /\bextern\s+"C"|EMSCRIPTEN/.test(text.replace(/\/\/.*$/gm, '')))
      problems.push(`${file}: uses extern "C" or Emscripten, which only ${[...BOUNDARY].join(', ')} may`);
  }
  return problems;
}

// The contract between the C API and web/src/core: stage and status names in the order of the
// C++ enums, and one declaration in garment_fit_core.d.mts per exported function with as many
// parameters. The C++ is the source; the TypeScript is checked against it.
function enumNames(text, name) {
  const m = text.match(new RegExp(`enum\\s+class\\s+${name}\\s*:\\s*int\\s*\\{([^}]*)\\}`));
  if (!m) return undefined;
  const body = stripCode(m[1]);
  const names = [];
  let next = 0;
  for (const item of body.split(',').map((s) => s.trim()).filter(Boolean)) {
    const [, id, value] = item.match(/^(\w+)\s*(?:=\s*(\d+))?$/) ?? [];
    if (!id) return undefined;
    const v = value === undefined ? next : Number(value);
    if (v !== names.length) return undefined;   // the TS side indexes by value: no gaps
    names.push(id);
    next = v + 1;
  }
  return names;
}

function tsStringArray(text, name) {
  const m = text.match(new RegExp(`export const ${name}\\s*=\\s*\\[([^\\]]*)\\]`));
  return m ? [...m[1].matchAll(/'([^']*)'/g)].map((x) => x[1]) : undefined;
}

export function checkContract(root = ROOT) {
  const problems = [];
  const read = (p) => readFileSync(join(root, p), 'utf8');
  const types = read('wasm-core/src/types.h'), fit = read('wasm-core/src/fit.h');
  const core = read('web/src/core/core.ts'), dts = read('web/src/core/garment_fit_core.d.mts');
  const boundary = read('wasm-core/src/boundary.cpp');
  for (const [cpp, cppFile, ts] of [['Status', types, 'STATUS_NAMES'], ['Stage', fit, 'STAGES']]) {
    const want = enumNames(cppFile, cpp), have = tsStringArray(core, ts);
    if (!want) problems.push(`enum class ${cpp} not found (or not numbered 0, 1, 2, ...)`);
    else if (!have) problems.push(`web/src/core/core.ts: export const ${ts} = [...] not found`);
    else if (want.join() !== have.join())
      problems.push(`web/src/core/core.ts: ${ts} is [${have}], the C++ enum ${cpp} is [${want}]`);
  }
  const exported = new Map();
  for (const m of stripCode(boundary).matchAll(/GF_EXPORT\s+([\w\s*]+?)\s*\b(gf_\w+)\s*\(([^)]*)\)/g)) {
    const params = m[3].trim() === '' || m[3].trim() === 'void' ? 0 : m[3].split(',').length;
    exported.set(m[2], { params, returns: /^void$/.test(m[1].trim()) ? 'void' : 'number' });
  }
  if (exported.size === 0) problems.push('wasm-core/src/boundary.cpp: no GF_EXPORT function found');
  const declared = new Map();
  for (const m of dts.matchAll(/\b_(gf_\w+)\(([^)]*)\)\s*:\s*(\w+)/g))
    declared.set(m[1], { params: m[2].trim() === '' ? 0 : m[2].split(',').length, returns: m[3] });
  for (const [name, c] of exported) {
    const d = declared.get(name);
    if (!d) problems.push(`garment_fit_core.d.mts: _${name} is exported by boundary.cpp but not declared`);
    else if (d.params !== c.params || d.returns !== c.returns)
      problems.push(`garment_fit_core.d.mts: _${name}(${d.params} parameters): ${d.returns}, boundary.cpp has ${c.params} parameters and returns ${c.returns}`);
  }
  for (const name of declared.keys())
    if (!exported.has(name)) problems.push(`garment_fit_core.d.mts: _${name} is declared but boundary.cpp does not export it`);
  return problems;
}

// node scripts/check-core.mjs [root]: checks the repository at root (default: this one).
if (process.argv[1] && fileURLToPath(import.meta.url) === process.argv[1]) {
  const root = process.argv[2] ?? ROOT;
  const problems = [...checkCore(join(root, 'wasm-core/src')), ...checkContract(root)];
  if (problems.length) {
    console.error(`check:core: ${problems.length} problem${problems.length > 1 ? 's' : ''} in wasm-core/src and its contract:`);
    for (const p of problems) console.error(`  ${p}`);
    process.exit(1);
  }
  console.log('check:core: wasm-core/src sizes, includes and the C++/TypeScript contract are in order');
}
