// Wavefront OBJ reading and writing. A hand-written byte scanner (no per-line regex or split):
// a 2M-vertex file parses in about a second. Vertex order and count are kept exactly, since a
// fitted OBJ garment must have the vertices of its input (DESIGN.md, CLI contract).
import { InputError, type FileInput, type MeshData, type MeshPiece } from './types';
import { MAX_VERTICES, countDegenerateTriangles } from './mesh_check';

export { MAX_VERTICES };

const SPACE = 32, TAB = 9, CR = 13, LF = 10, HASH = 35, SLASH = 47, BACKSLASH = 92;
const MINUS = 45, PLUS = 43, DOT = 46, ZERO = 48, NINE = 57;

const DECODER = new TextDecoder();

const POW10 = [1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
  1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22];

export function toBytes(input: FileInput): Uint8Array {
  if (typeof input === 'string') return new TextEncoder().encode(input);
  if (input instanceof Uint8Array) return input;
  return new Uint8Array(input);
}

function isBlank(c: number): boolean {
  return c === SPACE || c === TAB || c === CR;
}

/** End of the content of a line starting at i: the next LF, a comment, or the end (a `\`-newline continues the line). */
function isEnd(c: number): boolean {
  return c === LF || c === HASH;
}

/** Cursor over the file bytes with the current line number, for messages. */
class Scanner {
  pos = 0;
  line = 1;
  constructor(readonly b: Uint8Array, readonly name: string) {}

  fail(what: string): never {
    throw new InputError(`${this.name}, line ${this.line}: ${what}`);
  }

  /** Skips spaces and tabs, and backslash line continuations. */
  skipBlanks(): void {
    const b = this.b;
    let i = this.pos;
    for (;;) {
      const c = b[i];
      if (isBlank(c)) { i++; continue; }
      if (c === BACKSLASH) {
        let j = i + 1;
        while (b[j] === CR || b[j] === SPACE || b[j] === TAB) j++;
        if (b[j] === LF) { i = j + 1; this.line++; continue; }
      }
      break;
    }
    this.pos = i;
  }

  /** True when the line has no more content (also at end of file). */
  atLineEnd(): boolean {
    const c = this.b[this.pos];
    return c === undefined || isEnd(c);
  }

  /** Moves past the next LF (and counts it). */
  nextLine(): void {
    const b = this.b;
    const nl = b.indexOf(LF, this.pos);
    if (nl < 0) { this.pos = b.length; return; }
    this.line++;
    this.pos = nl + 1;
  }

  tokenEnd(i: number): number {
    const b = this.b;
    while (i < b.length) {
      const c = b[i];
      if (c === SPACE || c === TAB || c === CR || c === LF || c === HASH) break;
      i++;
    }
    return i;
  }

  tokenText(s: number, e: number): string {
    return DECODER.decode(this.b.subarray(s, e));
  }

  /** Reads a decimal number. Fast path (Clinger): <= 15 significant digits and |exponent| <= 22 is exact. */
  number(): number {
    const b = this.b;
    const s = this.pos;
    let i = s;
    let neg = false;
    if (b[i] === MINUS) { neg = true; i++; } else if (b[i] === PLUS) i++;
    let mant = 0, digits = 0, exp = 0, any = false;
    let c = b[i];
    while (c >= ZERO && c <= NINE) {
      if (mant !== 0 || c !== ZERO) { mant = mant * 10 + (c - ZERO); digits++; }
      any = true;
      c = b[++i];
    }
    if (c === DOT) {
      c = b[++i];
      while (c >= ZERO && c <= NINE) {
        if (mant !== 0 || c !== ZERO) { mant = mant * 10 + (c - ZERO); digits++; }
        exp--;
        any = true;
        c = b[++i];
      }
    }
    let ok = any;
    if (ok && (c === 101 || c === 69)) { // e, E
      c = b[++i];
      let eneg = false;
      if (c === MINUS) { eneg = true; c = b[++i]; } else if (c === PLUS) c = b[++i];
      let e = 0, edigits = 0;
      while (c >= ZERO && c <= NINE) { if (e < 100000) e = e * 10 + (c - ZERO); edigits++; c = b[++i]; }
      if (edigits === 0) ok = false;
      exp += eneg ? -e : e;
    }
    const e = this.tokenEnd(i);
    if (ok && e === i && digits <= 15 && exp >= -22 && exp <= 22) {
      this.pos = i;
      const v = exp < 0 ? mant / POW10[-exp] : mant * POW10[exp];
      return neg ? -v : v;
    }
    // Slow path: long mantissas, huge exponents, or something that is not a number at all.
    const text = this.tokenText(s, e);
    const shown = text.length > 40 ? text.slice(0, 40) + '...' : text;
    if (!ok || e !== i) {
      if (/^[+-]?(nan|inf|infinity)$/i.test(text)) this.fail(`'${shown}' is not a finite number`);
      this.fail(text.length ? `malformed number '${shown}'` : 'a number is missing');
    }
    const v = Number(text);
    if (!Number.isFinite(v)) this.fail(`'${shown}' is not a finite number`);
    this.pos = e;
    return v;
  }

  /** Reads the vertex part of a face token ("12", "12/3", "12/3/4", "12//4"), 1-based or negative. */
  faceIndex(): number {
    const b = this.b;
    const s = this.pos;
    let i = s;
    let neg = false;
    if (b[i] === MINUS) { neg = true; i++; } else if (b[i] === PLUS) i++;
    let v = 0, digits = 0;
    let c = b[i];
    while (c >= ZERO && c <= NINE) { if (v < 1e12) v = v * 10 + (c - ZERO); digits++; c = b[++i]; }
    if (digits === 0 || !(c === SLASH || c === SPACE || c === TAB || c === CR || c === LF || c === HASH || c === undefined || c === BACKSLASH)) {
      this.fail(`malformed face index '${this.tokenText(s, Math.min(this.tokenEnd(i), s + 40))}'`);
    }
    // Texture/normal references are not used; skip them.
    this.pos = c === SLASH ? this.tokenEnd(i) : i;
    return neg ? -v : v;
  }

  /** The rest of the line, trimmed (for o/g names). */
  restOfLine(): string {
    const b = this.b;
    const s = this.pos;
    let e = s;
    while (e < b.length && b[e] !== LF && b[e] !== HASH) e++;
    this.pos = e;
    return DECODER.decode(b.subarray(s, e)).trim();
  }
}

/** Counts `v` and `f` lines cheaply (first bytes of each line only), to size arrays and refuse huge files early. */
function countLines(b: Uint8Array): { v: number; f: number } {
  let v = 0, f = 0;
  let p = 0;
  const n = b.length;
  while (p < n) {
    while (p < n && (b[p] === SPACE || b[p] === TAB)) p++;
    const c1 = b[p + 1];
    if (c1 === SPACE || c1 === TAB) {
      if (b[p] === 118) v++; // 'v'
      else if (b[p] === 102) f++; // 'f'
    }
    const nl = b.indexOf(LF, p);
    if (nl < 0) break;
    p = nl + 1;
  }
  return { v, f };
}

/**
 * Parses an OBJ mesh: `v` (extra columns such as colours ignored), `f` (polygons triangulated as
 * fans; 1-based, negative = relative indices; vt/vn references ignored), `o`/`g` (pieces).
 * Everything else (vt, vn, usemtl, s, mtllib, l, ...) is ignored. Throws InputError naming the
 * file and line. Pieces are returned when there are two or more: from `o` names if the file has
 * any `o`, else from `g` names; each maximal run of faces of one group is one piece.
 */
export function parseObj(input: FileInput, name: string): MeshData {
  let b = toBytes(input);
  if (b[0] === 0xef && b[1] === 0xbb && b[2] === 0xbf) b = b.subarray(3); // UTF-8 BOM
  const sc = new Scanner(b, name);
  {
    let i = 0;
    while (i < b.length && (b[i] === SPACE || b[i] === TAB || b[i] === CR || b[i] === LF)) i++;
    if (i === b.length) throw new InputError(`${name} is empty`);
  }
  const counted = countLines(b);
  if (counted.v > MAX_VERTICES) {
    throw new InputError(`${name} has ${counted.v} vertices, more than the limit of ${MAX_VERTICES}`);
  }
  let positions = new Float64Array(Math.max(3 * counted.v, 3));
  let indices = new Uint32Array(Math.max(3 * counted.f, 3));
  let nv = 0, nt = 0;
  // Faces may refer to vertices defined later (positive indices); check those at the end.
  let forwardMax = 0, forwardLine = 0;
  const poly: number[] = [];

  // Groups: o names and g names are tracked separately; pieces are cut from whichever kind the file uses.
  const oRuns: { name: string; first: number }[] = [];
  const gRuns: { name: string; first: number }[] = [];

  const len = b.length;
  while (sc.pos < len) {
    sc.skipBlanks();
    const c0 = b[sc.pos];
    const c1 = b[sc.pos + 1];
    const keyEnd1 = c1 === SPACE || c1 === TAB || c1 === CR || c1 === LF || c1 === undefined || c1 === BACKSLASH;
    if (c0 === 118 && keyEnd1) { // v
      sc.pos++;
      if (nv >= MAX_VERTICES) sc.fail(`more than ${MAX_VERTICES} vertices`);
      if (3 * nv + 3 > positions.length) {
        const grown = new Float64Array(positions.length * 2);
        grown.set(positions);
        positions = grown;
      }
      for (let k = 0; k < 3; k++) {
        sc.skipBlanks();
        if (sc.atLineEnd()) sc.fail(`a vertex needs 3 coordinates, found ${k}`);
        positions[3 * nv + k] = sc.number();
      }
      nv++;
    } else if (c0 === 102 && keyEnd1) { // f
      sc.pos++;
      poly.length = 0;
      for (;;) {
        sc.skipBlanks();
        if (sc.atLineEnd()) break;
        const raw = sc.faceIndex();
        let idx: number;
        if (raw > 0) {
          idx = raw - 1;
          if (raw > nv && raw > forwardMax) { forwardMax = raw; forwardLine = sc.line; }
        } else if (raw < 0) {
          idx = nv + raw;
          if (idx < 0) sc.fail(`face index ${raw} points before the first vertex (only ${nv} vertices so far)`);
        } else {
          sc.fail('face index 0 is invalid (OBJ indices start at 1)');
        }
        poly.push(idx);
      }
      if (poly.length < 3) sc.fail(`a face needs at least 3 vertices, found ${poly.length}`);
      const add = poly.length - 2;
      if (3 * (nt + add) > indices.length) {
        const grown = new Uint32Array(Math.max(indices.length * 2, 3 * (nt + add)));
        grown.set(indices);
        indices = grown;
      }
      for (let k = 1; k + 1 < poly.length; k++) {
        indices[3 * nt] = poly[0];
        indices[3 * nt + 1] = poly[k];
        indices[3 * nt + 2] = poly[k + 1];
        nt++;
      }
    } else if ((c0 === 111 || c0 === 103) && keyEnd1) { // o, g
      sc.pos++;
      const groupName = sc.restOfLine();
      (c0 === 111 ? oRuns : gRuns).push({ name: groupName, first: nt });
    }
    sc.nextLine();
  }

  if (nv === 0) throw new InputError(`${name} has no vertices (no 'v' lines)`);
  if (nt === 0) throw new InputError(`${name} has no faces (no 'f' lines)`);
  if (forwardMax > nv) {
    throw new InputError(`${name}, line ${forwardLine}: face index ${forwardMax} is out of range (the file has ${nv} vertices)`);
  }
  const mesh: MeshData = {
    positions: positions.length === 3 * nv ? positions : positions.slice(0, 3 * nv),
    indices: indices.length === 3 * nt ? indices : indices.slice(0, 3 * nt),
  };
  if (countDegenerateTriangles(mesh.positions, mesh.indices) === nt) {
    throw new InputError(`${name}: all ${nt} faces have zero area`);
  }
  const pieces = cutPieces(oRuns.length > 0 ? oRuns : gRuns, nt);
  if (pieces.length >= 2) mesh.pieces = pieces;
  return mesh;
}

function cutPieces(runs: { name: string; first: number }[], nt: number): MeshPiece[] {
  const pieces: MeshPiece[] = [];
  const starts = runs.length > 0 && runs[0].first === 0 ? runs : [{ name: '', first: 0 }, ...runs];
  for (let k = 0; k < starts.length; k++) {
    const first = starts[k].first;
    const end = k + 1 < starts.length ? starts[k + 1].first : nt;
    if (end <= first) continue;
    const prev = pieces[pieces.length - 1];
    const pieceName = starts[k].name || `piece${pieces.length}`;
    // "g a" ... "g a" again with no face in between of another group: still one run.
    if (prev && prev.name === pieceName && prev.firstTriangle + prev.triangleCount === first) {
      prev.triangleCount += end - first;
    } else {
      pieces.push({ name: pieceName, firstTriangle: first, triangleCount: end - first });
    }
  }
  return pieces;
}

export interface WriteObjOptions {
  /** Decimal places for coordinates; default: shortest text that reads back to the same double. */
  precision?: number;
}

function formatter(precision: number | undefined): (x: number) => string {
  if (precision === undefined) return (x) => (Object.is(x, -0) ? '0' : String(x));
  return (x) => {
    const s = x.toFixed(precision);
    return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
  };
}

function headerLines(header: string): string {
  if (!header) return '';
  return header.split(/\r?\n/).map((l) => (l.startsWith('#') ? l : `# ${l}`)).join('\n') + '\n';
}

/** Writes a triangle OBJ (`v` and `f` lines, `o` per piece). `header` becomes `#` comment lines. */
export function writeObj(mesh: MeshData, header = '', options: WriteObjOptions = {}): string {
  const fmt = formatter(options.precision);
  const p = mesh.positions, ix = mesh.indices;
  const n = p.length / 3, m = ix.length / 3;
  const out: string[] = [];
  out.push(headerLines(header));
  for (let i = 0; i < n; i++) out.push(`v ${fmt(p[3 * i])} ${fmt(p[3 * i + 1])} ${fmt(p[3 * i + 2])}\n`);
  const pieces = mesh.pieces ?? [];
  let next = 0;
  for (let t = 0; t < m; t++) {
    while (next < pieces.length && pieces[next].firstTriangle === t) {
      if (pieces[next].triangleCount > 0) out.push(`o ${pieces[next].name}\n`);
      next++;
    }
    out.push(`f ${ix[3 * t] + 1} ${ix[3 * t + 1] + 1} ${ix[3 * t + 2] + 1}\n`);
  }
  return out.join('');
}

/**
 * Rewrites an OBJ file with new vertex positions and everything else as it was: the faces stay
 * the original polygons (quads stay quads), groups, materials and UVs are kept. Normals (`vn`
 * lines and the normal part of face tokens) are dropped because they no longer match the shape.
 * Extra columns of `v` lines (vertex colours) are kept. `positions` must have one xyz per `v` line.
 */
export function replaceObjPositions(original: FileInput, name: string, positions: Float64Array,
  options: WriteObjOptions = {}): string {
  const fmt = formatter(options.precision);
  const text = typeof original === 'string' ? original : DECODER.decode(toBytes(original));
  const lines = text.split('\n');
  const n = positions.length / 3;
  let nv = 0;
  for (let li = 0; li < lines.length; li++) {
    const line = lines[li];
    const t = line.trimStart();
    const c1 = t.charCodeAt(1);
    const key1 = c1 === SPACE || c1 === TAB;
    if (t.charCodeAt(0) === 118 && key1) { // v x y z [extra...]
      if (nv >= n) throw new InputError(`${name}, line ${li + 1}: the file has more vertices than the ${n} given`);
      const cols = t.slice(2).trim().split(/\s+/);
      const extra = cols.slice(3).join(' ');
      lines[li] = `v ${fmt(positions[3 * nv])} ${fmt(positions[3 * nv + 1])} ${fmt(positions[3 * nv + 2])}${extra ? ' ' + extra : ''}${line.endsWith('\r') ? '\r' : ''}`;
      nv++;
    } else if (t.startsWith('vn') && (t.charCodeAt(2) === SPACE || t.charCodeAt(2) === TAB)) {
      lines[li] = '\u0000'; // dropped below
    } else if (t.charCodeAt(0) === 102 && key1) { // f: strip normal references
      if (line.includes('/')) {
        lines[li] = line.replace(/(\S+)/g, (tok) => {
          const parts = tok.split('/');
          if (parts.length < 3) return tok;
          return parts[1] === '' ? parts[0] : `${parts[0]}/${parts[1]}`;
        });
      }
    }
  }
  if (nv !== n) throw new InputError(`${name} has ${nv} vertices but ${n} positions were given`);
  return lines.filter((l) => l !== '\u0000').join('\n');
}
