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

// Number parsing returns the value and leaves the end position here (no allocation per number).
let numEnd = 0;

function isTerminator(c: number): boolean {
  return c === SPACE || c === TAB || c === CR || c === LF || c === HASH;
}

/**
 * Reads a decimal number at b[i]. Fast path (Clinger): <= 15 significant digits and
 * |exponent| <= 22 give the correctly rounded double with one multiplication or division.
 * Returns NaN for anything else (the caller takes the slow path). b must end with LF.
 */
function fastNumber(b: Uint8Array, i: number): number {
  let neg = false;
  let c = b[i];
  if (c === MINUS) { neg = true; c = b[++i]; } else if (c === PLUS) c = b[++i];
  let mant = 0, digits = 0, exp = 0, any = false;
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
  if (c === 101 || c === 69) { // e, E
    c = b[++i];
    let eneg = false;
    if (c === MINUS) { eneg = true; c = b[++i]; } else if (c === PLUS) c = b[++i];
    let e = 0, edigits = 0;
    while (c >= ZERO && c <= NINE) { if (e < 100000) e = e * 10 + (c - ZERO); edigits++; c = b[++i]; }
    if (edigits === 0) return NaN;
    exp += eneg ? -e : e;
  }
  if (!any || !isTerminator(c) || digits > 15 || exp < -22 || exp > 22) return NaN;
  numEnd = i;
  const v = exp < 0 ? mant / POW10[-exp] : mant * POW10[exp];
  return neg ? -v : v;
}

function tokenEnd(b: Uint8Array, i: number): number {
  while (!isTerminator(b[i])) i++;
  return i;
}

function shown(b: Uint8Array, s: number, e: number): string {
  const text = DECODER.decode(b.subarray(s, Math.min(e, s + 40)));
  return e - s > 40 ? text + '...' : text;
}

/** Slow path of a number: long mantissas and big exponents via Number(); errors for the rest. */
function slowNumber(b: Uint8Array, i: number, where: string): number {
  const e = tokenEnd(b, i);
  const text = DECODER.decode(b.subarray(i, e));
  if (e === i) throw new InputError(`${where}: a number is missing`);
  if (/^[+-]?(nan|inf|infinity)$/i.test(text)) throw new InputError(`${where}: '${shown(b, i, e)}' is not a finite number`);
  if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(text)) throw new InputError(`${where}: malformed number '${shown(b, i, e)}'`);
  const v = Number(text);
  if (!Number.isFinite(v)) throw new InputError(`${where}: '${shown(b, i, e)}' is not a finite number`);
  numEnd = e;
  return v;
}

/** Counts `v` and `f` lines (first bytes of each line only), to size arrays and refuse huge files early. */
function countLines(b: Uint8Array, len: number): { v: number; f: number } {
  let v = 0, f = 0;
  let i = 0;
  while (i < len) {
    let c = b[i];
    while (c === SPACE || c === TAB) c = b[++i];
    const c1 = b[i + 1];
    if (c1 === SPACE || c1 === TAB) {
      if (c === 118) v++; // 'v'
      else if (c === 102) f++; // 'f'
    }
    while (b[i] !== LF) i++;
    i++;
  }
  return { v, f };
}

/** What an OBJ says about its look: UVs per face corner and materials per face. */
export interface ObjLook {
  /** u, v per `vt` line. */
  uvs: Float64Array;
  /** Per triangle corner (3 per triangle): its `vt` index, -1 where the face gives none. */
  cornerUv: Int32Array;
  /** Per triangle: index into `materials` of the `usemtl` in force, -1 before any. */
  triangleMaterial: Int32Array;
  /** `usemtl` names, in order of first use. */
  materials: string[];
  /** `mtllib` file names. */
  mtllibs: string[];
  /** The file has `vn` lines. */
  hasNormals: boolean;
}

export interface ParseObjOptions {
  /** Also read UVs, materials and material libraries (`look` in the result). */
  look?: boolean;
}

/**
 * Parses an OBJ mesh: `v` (extra columns such as colours ignored), `f` (polygons triangulated as
 * fans; 1-based, negative = relative indices), `o`/`g` (pieces); with `look`, also `vt`, the
 * faces' `vt` references, `usemtl` and `mtllib`. Everything else (vn, s, l, ...) is ignored.
 * Throws InputError naming the file and line. Pieces are returned when there are two or more:
 * from `o` names if the file has any `o`, else from `g` names; each maximal run of faces of one
 * group is one piece.
 */
export function parseObj(input: FileInput, name: string, options: ParseObjOptions = {}): MeshData & { look?: ObjLook } {
  const src = toBytes(input);
  const bom = src[0] === 0xef && src[1] === 0xbb && src[2] === 0xbf ? 3 : 0;
  const len = src.length - bom;
  // A copy ending in LF: every scan stops at a newline without bounds checks.
  const b = new Uint8Array(len + 2);
  b.set(bom ? src.subarray(bom) : src);
  b[len] = LF;
  b[len + 1] = LF;
  {
    let i = 0;
    while (i < len && (b[i] === SPACE || b[i] === TAB || b[i] === CR || b[i] === LF)) i++;
    if (i === len) throw new InputError(`${name} is empty`);
  }
  const counted = countLines(b, len);
  if (counted.v > MAX_VERTICES) {
    throw new InputError(`${name} has ${counted.v} vertices, more than the limit of ${MAX_VERTICES}`);
  }
  let positions = new Float64Array(Math.max(3 * counted.v, 3));
  let indices = new Uint32Array(Math.max(3 * counted.f, 3));
  let nv = 0, nt = 0;
  // Faces may refer to vertices defined later (positive indices); check those at the end.
  let forwardMax = 0, forwardLine = 0;
  let poly = new Int32Array(64);
  // o and g names are tracked separately; pieces are cut from whichever kind the file uses.
  const oRuns: { name: string; first: number }[] = [];
  const gRuns: { name: string; first: number }[] = [];
  // The look (options.look): UVs, per-corner UV references, materials.
  const wantLook = options.look === true;
  let uvs = new Float64Array(wantLook ? 64 : 0), nuv = 0;
  let cornerUv = new Int32Array(wantLook ? Math.max(3 * counted.f, 3) : 0);
  let triangleMaterial = new Int32Array(wantLook ? Math.max(counted.f, 1) : 0);
  let polyUv = new Int32Array(64);
  const materials: string[] = [], mtllibs: string[] = [];
  let material = -1, hasNormals = false;

  let line = 1;
  let i = 0;
  const at = (): string => `${name}, line ${line}`;
  // Skips blanks and backslash-newline continuations; returns the new position.
  const skipBlanks = (j: number): number => {
    for (;;) {
      const c = b[j];
      if (c === SPACE || c === TAB || c === CR) { j++; continue; }
      if (c === BACKSLASH) {
        let k = j + 1;
        while (b[k] === CR || b[k] === SPACE || b[k] === TAB) k++;
        if (b[k] === LF && k < len) { j = k + 1; line++; continue; }
      }
      return j;
    }
  };

  while (i < len) {
    let c = b[i];
    while (c === SPACE || c === TAB) c = b[++i];
    const c1 = b[i + 1];
    const keyEnd = c1 === SPACE || c1 === TAB || c1 === CR || c1 === LF || c1 === BACKSLASH;
    if (c === 118 && keyEnd) { // v x y z [more columns]
      i++;
      if (nv >= MAX_VERTICES) throw new InputError(`${at()}: more than ${MAX_VERTICES} vertices`);
      if (3 * nv + 3 > positions.length) {
        const grown = new Float64Array(positions.length * 2);
        grown.set(positions);
        positions = grown;
      }
      for (let k = 0; k < 3; k++) {
        c = b[i];
        if (c === SPACE || c === TAB) { c = b[++i]; while (c === SPACE || c === TAB) c = b[++i]; }
        if (c === CR || c === BACKSLASH) { i = skipBlanks(i); c = b[i]; }
        if (c === LF || c === HASH) throw new InputError(`${at()}: a vertex needs 3 coordinates, found ${k}`);
        let v = fastNumber(b, i);
        if (v !== v) v = slowNumber(b, i, at());
        positions[3 * nv + k] = v;
        i = numEnd;
      }
      nv++;
    } else if (c === 102 && keyEnd) { // f i[/t[/n]] ...
      i++;
      let np = 0;
      for (;;) {
        c = b[i];
        while (c === SPACE || c === TAB) c = b[++i];
        if (c === CR || c === BACKSLASH) { i = skipBlanks(i); c = b[i]; }
        if (c === LF || c === HASH) break;
        const s = i;
        let neg = false;
        if (c === MINUS) { neg = true; c = b[++i]; } else if (c === PLUS) c = b[++i];
        let raw = 0, digits = 0;
        while (c >= ZERO && c <= NINE) { if (raw < 1e12) raw = raw * 10 + (c - ZERO); digits++; c = b[++i]; }
        if (digits === 0 || !(c === SLASH || isTerminator(c) || c === BACKSLASH)) {
          throw new InputError(`${at()}: malformed face index '${shown(b, s, tokenEnd(b, i))}'`);
        }
        let uvIdx = -1;
        if (c === SLASH) {
          if (wantLook && b[i + 1] !== SLASH) uvIdx = uvReference(b, i + 1, nuv, at);
          i = tokenEnd(b, i); // normal references are not used
        }
        let idx: number;
        if (neg) {
          idx = nv - raw;
          if (raw === 0) throw new InputError(`${at()}: face index 0 is invalid (OBJ indices start at 1)`);
          if (idx < 0) throw new InputError(`${at()}: face index -${raw} points before the first vertex (only ${nv} vertices so far)`);
        } else {
          if (raw === 0) throw new InputError(`${at()}: face index 0 is invalid (OBJ indices start at 1)`);
          idx = raw - 1;
          if (raw > nv && raw > forwardMax) { forwardMax = raw; forwardLine = line; }
        }
        if (np === poly.length) {
          const grown = new Int32Array(np * 2);
          grown.set(poly);
          poly = grown;
          const grownUv = new Int32Array(np * 2);
          grownUv.set(polyUv);
          polyUv = grownUv;
        }
        polyUv[np] = uvIdx;
        poly[np++] = idx;
      }
      if (np < 3) throw new InputError(`${at()}: a face needs at least 3 vertices, found ${np}`);
      if (3 * (nt + np - 2) > indices.length) {
        const grown = new Uint32Array(Math.max(indices.length * 2, 3 * (nt + np - 2)));
        grown.set(indices);
        indices = grown;
        if (wantLook) {
          const grownUv = new Int32Array(indices.length);
          grownUv.set(cornerUv);
          cornerUv = grownUv;
          const grownMat = new Int32Array(indices.length / 3);
          grownMat.set(triangleMaterial);
          triangleMaterial = grownMat;
        }
      }
      for (let k = 1; k + 1 < np; k++) {
        indices[3 * nt] = poly[0];
        indices[3 * nt + 1] = poly[k];
        indices[3 * nt + 2] = poly[k + 1];
        if (wantLook) {
          cornerUv[3 * nt] = polyUv[0]; cornerUv[3 * nt + 1] = polyUv[k]; cornerUv[3 * nt + 2] = polyUv[k + 1];
          triangleMaterial[nt] = material;
        }
        nt++;
      }
    } else if ((c === 111 || c === 103) && keyEnd) { // o name, g name
      const s = i + 1;
      let e = s;
      while (b[e] !== LF && b[e] !== HASH) e++;
      (c === 111 ? oRuns : gRuns).push({ name: DECODER.decode(b.subarray(s, e)).trim(), first: nt });
      i = e;
    } else if (wantLook && c === 118 && c1 === 116) { // vt u [v [w]]
      i += 2;
      if (2 * nuv + 2 > uvs.length) {
        const grown = new Float64Array(uvs.length * 2);
        grown.set(uvs);
        uvs = grown;
      }
      for (let k = 0; k < 2; k++) {
        c = b[i];
        while (c === SPACE || c === TAB) c = b[++i];
        if (c === LF || c === HASH || c === CR) { if (k === 0) throw new InputError(`${at()}: a texture coordinate needs a value`); break; }
        let v = fastNumber(b, i);
        if (v !== v) v = slowNumber(b, i, at());
        uvs[2 * nuv + k] = v;
        i = numEnd;
      }
      nuv++;
    } else if (wantLook && c === 118 && c1 === 110) { // vn
      hasNormals = true;
    } else if (wantLook && (c === 117 || c === 109)) { // usemtl name, mtllib file ...
      let e = i;
      while (b[e] !== LF && b[e] !== HASH) e++;
      const text = DECODER.decode(b.subarray(i, e)).trim();
      const m = /^(usemtl|mtllib)\s+(.*)$/.exec(text);
      if (m && m[1] === 'usemtl') {
        material = materials.indexOf(m[2].trim());
        if (material < 0) { materials.push(m[2].trim()); material = materials.length - 1; }
      } else if (m) mtllibs.push(m[2].trim());
      i = e;
    }
    while (b[i] !== LF) i++;
    i++;
    line++;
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
  if (!wantLook) return mesh;
  return {
    ...mesh,
    look: {
      uvs: uvs.slice(0, 2 * nuv), cornerUv: cornerUv.slice(0, 3 * nt), triangleMaterial: triangleMaterial.slice(0, nt),
      materials, mtllibs, hasNormals,
    },
  };
}

/** The `vt` index of a face token's second part at b[i] (1-based or negative), or -1 if empty. */
function uvReference(b: Uint8Array, i: number, nuv: number, at: () => string): number {
  let c = b[i];
  if (c === SLASH || isTerminator(c)) return -1;
  let neg = false;
  if (c === MINUS) { neg = true; c = b[++i]; }
  let raw = 0, digits = 0;
  while (c >= ZERO && c <= NINE) { raw = raw * 10 + (c - ZERO); digits++; c = b[++i]; }
  if (digits === 0 || raw === 0) throw new InputError(`${at()}: malformed texture coordinate reference`);
  const idx = neg ? nuv - raw : raw - 1;
  if (idx < 0 || idx >= nuv) throw new InputError(`${at()}: texture coordinate ${neg ? -raw : raw} is out of range (${nuv} so far)`);
  return idx;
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
 * the original polygons (quads stay quads), groups, materials and UVs are kept, line for line.
 * Normals no longer match the shape: with `normals` (one xyz per vertex) a file that had `vn`
 * lines gets one recomputed `vn` per vertex in place of its own, and each face corner refers to
 * its vertex's; without, `vn` lines and references are dropped. Extra columns of `v` lines
 * (vertex colours) are kept. `positions` must have one xyz per `v` line.
 */
export function replaceObjPositions(original: FileInput, name: string, positions: Float64Array,
  options: WriteObjOptions & { normals?: Float32Array } = {}): string {
  const fmt = formatter(options.precision);
  const text = typeof original === 'string' ? original : DECODER.decode(toBytes(original));
  const lines = text.split('\n');
  const n = positions.length / 3;
  const normals = options.normals;
  if (normals && normals.length !== positions.length) throw new Error('replaceObjPositions: one normal per vertex');
  let nv = 0, normalsWritten = false;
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
      // The first vn line becomes the recomputed block; the others go.
      if (normals && !normalsWritten) {
        const eol = line.endsWith('\r') ? '\r' : '';
        const block: string[] = [];
        for (let i = 0; i < n; i++) block.push(`vn ${fmtNormal(normals[3 * i])} ${fmtNormal(normals[3 * i + 1])} ${fmtNormal(normals[3 * i + 2])}${eol}`);
        lines[li] = block.join('\n');
        normalsWritten = true;
      } else lines[li] = '\u0000'; // dropped below
    } else if (t.charCodeAt(0) === 102 && key1) { // f: normal references
      if (line.includes('/')) {
        const before = nv;
        lines[li] = line.replace(/(\S+)/g, (tok) => {
          const parts = tok.split('/');
          if (parts.length < 3) return tok;
          if (!normals) return parts[1] === '' ? parts[0] : `${parts[0]}/${parts[1]}`;
          const raw = Number(parts[0]);
          const v = raw < 0 ? before + raw + 1 : raw;
          return `${parts[0]}/${parts[1]}/${v}`;
        });
      }
    }
  }
  if (nv !== n) throw new InputError(`${name} has ${nv} vertices but ${n} positions were given`);
  return lines.filter((l) => l !== '\u0000').join('\n');
}

function fmtNormal(x: number): string {
  const s = x.toFixed(6);
  return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
}
