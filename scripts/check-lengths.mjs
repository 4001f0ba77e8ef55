// Fails when a function in web/src is over 150 lines or a file over 700 (the project's style:
// one job per function and per file). Every function counts by its span, first line to last:
// declarations, function expressions, methods, arrow functions, nested ones on their own too.
// Parsed with oxc-parser (TypeScript 7 has no JS API). Usage: node scripts/check-lengths.mjs
import { readFileSync, readdirSync, statSync } from 'node:fs';
import { join, relative } from 'node:path';
import { parseSync } from 'oxc-parser';

const ROOT = join(import.meta.dirname, '..');
const SRC = join(ROOT, 'web/src');
const MAX_FUNCTION_LINES = 150;
const MAX_FILE_LINES = 700;

// Files ('dir/file.ts': { file }) or functions ('dir/file.ts#name': { fn }) allowed over the
// limits for a while, each with the longest it may be: none now.
const ALLOWED = {};

function sourceFiles(dir) {
  const out = [];
  for (const name of readdirSync(dir)) {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) { if (name !== 'wasm') out.push(...sourceFiles(path)); }
    else if (/\.(ts|mts|mjs)$/.test(name) && !name.endsWith('.d.mts')) out.push(path);
  }
  return out;
}

/** Line number (1-based) of each byte offset, by binary search over line starts. */
function lineIndex(text) {
  const starts = [0];
  for (let i = 0; i < text.length; i++) if (text.charCodeAt(i) === 10) starts.push(i + 1);
  return (offset) => {
    let lo = 0, hi = starts.length - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (starts[mid] <= offset) lo = mid; else hi = mid - 1; }
    return lo + 1;
  };
}

const FUNCTION_TYPES = new Set(['FunctionDeclaration', 'FunctionExpression', 'ArrowFunctionExpression']);

/** A readable name for a function node from where it stands (class.method, const name, ...). */
function nameOf(node, parent, className) {
  const key = (k) => (k?.type === 'Identifier' || k?.type === 'PrivateIdentifier' ? k.name : k?.type === 'Literal' ? String(k.value) : '?');
  if (node.id?.name) return className && parent?.type === 'MethodDefinition' ? `${className}.${node.id.name}` : node.id.name;
  if (parent?.type === 'MethodDefinition' || parent?.type === 'PropertyDefinition') return `${className ?? '?'}.${key(parent.key)}`;
  if (parent?.type === 'Property') return key(parent.key);
  if (parent?.type === 'VariableDeclarator') return key(parent.id);
  return `(anonymous at line ${node.start})`;
}

/** Every function in a parsed file, with its name and line span. */
function functionsOf(program, lineOf) {
  const found = [];
  const visit = (node, parent, className) => {
    if (!node || typeof node.type !== 'string') return;
    if (node.type === 'ClassDeclaration' || node.type === 'ClassExpression') className = node.id?.name ?? className;
    if (FUNCTION_TYPES.has(node.type)) {
      // A method's span starts at its name, not at its parameters.
      const from = parent?.type === 'MethodDefinition' ? parent.start : node.start;
      found.push({ name: nameOf(node, parent, className), first: lineOf(from), lines: lineOf(node.end) - lineOf(from) + 1 });
    }
    for (const [k, v] of Object.entries(node)) {
      if (k === 'start' || k === 'end' || !v || typeof v !== 'object') continue;
      if (Array.isArray(v)) for (const c of v) visit(c, node, className);
      else visit(v, node, className);
    }
  };
  visit(program, undefined, undefined);
  return found;
}

const problems = [];
let functions = 0;
const files = sourceFiles(SRC);
for (const path of files) {
  const rel = relative(SRC, path).replace(/\\/g, '/');
  const text = readFileSync(path, 'utf8');
  const { program, errors } = parseSync(path, text);
  if (errors.length) { problems.push(`web/src/${rel}: does not parse (${errors[0].message})`); continue; }
  const fileLines = text.split('\n').length - (text.endsWith('\n') ? 1 : 0);
  const fileLimit = ALLOWED[rel]?.file ?? MAX_FILE_LINES;
  if (fileLines > fileLimit) problems.push(`web/src/${rel}: ${fileLines} lines (at most ${fileLimit})`);
  const lineOf = lineIndex(text);
  for (const f of functionsOf(program, lineOf)) {
    functions++;
    const limit = ALLOWED[`${rel}#${f.name}`]?.fn ?? MAX_FUNCTION_LINES;
    if (f.lines > limit) problems.push(`web/src/${rel}:${f.first}: ${f.name} is ${f.lines} lines (at most ${limit})`);
  }
}
// A parser that saw nothing would pass everything: insist that it saw the tree.
if (files.length < 50 || functions < 500) problems.push(`only ${files.length} files and ${functions} functions found under web/src: is the parser working?`);
for (const p of problems) console.error(p);
console.log(`check-lengths: ${files.length} files, ${functions} functions; ${problems.length} over the limits (function ${MAX_FUNCTION_LINES}, file ${MAX_FILE_LINES} lines)`);
process.exit(problems.length ? 1 : 0);
