// Wavefront OBJ reading and writing. A hand-written byte scanner (no per-line regex or split):
// a 2M-vertex file parses in about a second. Vertex order and count are kept exactly, since a
// fitted OBJ garment must have the vertices of its input (docs/contracts.md, CLI).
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

/**
 * Where the statements a rewrite changes sit in the file (byte offsets into the input as given):
 * what lets replaceObjPositions rewrite a file with this parser's reading of it.
 */
export interface ObjSpans {
  /** Per `v` statement: the offset of its keyword's line start and of the end of its third coordinate. */
  vertex: number[];
  /** Per `vn` statement: the offsets of its line start and of its line feed (or the end). */
  normal: number[];
  /** Per face corner that has a normal reference (`v/vt/vn`, `v//vn`): token start, token end, its vertex (0-based). */
  corner: number[];
}

export interface ParseObjOptions {
  /** Also read UVs, materials and material libraries (`look` in the result). */
  look?: boolean;
  /** Also say where the `v`, `vn` and normal-referencing face corners are (`spans` in the result). */
  spans?: boolean;
}

/** The file's statements, scanned once: the state of parseObj between statements. */
class ObjScanner {
  readonly b: Uint8Array;
  readonly len: number;
  positions: Float64Array;
  indices: Uint32Array;
  nv = 0;
  nt = 0;
  line = 1;
  i = 0;
  // Faces may refer to vertices defined later (positive indices); checked at the end.
  forwardMax = 0;
  forwardLine = 0;
  poly = new Int32Array(64);
  polyUv = new Int32Array(64);
  // o and g names are tracked separately; pieces are cut from whichever kind the file uses.
  readonly oRuns: { name: string; first: number }[] = [];
  readonly gRuns: { name: string; first: number }[] = [];
  // The look (options.look): UVs, per-corner UV references, materials.
  readonly wantLook: boolean;
  uvs: Float64Array;
  nuv = 0;
  cornerUv: Int32Array;
  triangleMaterial: Int32Array;
  readonly materials: string[] = [];
  readonly mtllibs: string[] = [];
  material = -1;
  hasNormals = false;
  readonly spans?: ObjSpans;

  constructor(b: Uint8Array, len: number, counted: { v: number; f: number }, readonly name: string, options: ParseObjOptions, readonly bom: number) {
    this.b = b;
    this.len = len;
    this.positions = new Float64Array(Math.max(3 * counted.v, 3));
    this.indices = new Uint32Array(Math.max(3 * counted.f, 3));
    this.wantLook = options.look === true;
    this.uvs = new Float64Array(this.wantLook ? 64 : 0);
    this.cornerUv = new Int32Array(this.wantLook ? Math.max(3 * counted.f, 3) : 0);
    this.triangleMaterial = new Int32Array(this.wantLook ? Math.max(counted.f, 1) : 0);
    if (options.spans) this.spans = { vertex: [], normal: [], corner: [] };
  }

  at(): string {
    return `${this.name}, line ${this.line}`;
  }

  /** Skips blanks and backslash-newline continuations from b[j]; returns the new position. */
  skipBlanks(j: number): number {
    const b = this.b;
    for (;;) {
      const c = b[j];
      if (c === SPACE || c === TAB || c === CR) { j++; continue; }
      if (c === BACKSLASH) {
        let k = j + 1;
        while (b[k] === CR || b[k] === SPACE || b[k] === TAB) k++;
        if (b[k] === LF && k < this.len) { j = k + 1; this.line++; continue; }
      }
      return j;
    }
  }

  /** Every statement, one line (with its continuations) at a time. */
  run(): void {
    const b = this.b;
    while (this.i < this.len) {
      const lineStart = this.i;
      let c = b[this.i];
      while (c === SPACE || c === TAB) c = b[++this.i];
      const c1 = b[this.i + 1];
      const keyEnd = c1 === SPACE || c1 === TAB || c1 === CR || c1 === LF || c1 === BACKSLASH;
      if (c === 118 && keyEnd) this.vertex(lineStart); // v x y z [more columns]
      else if (c === 102 && keyEnd) this.face(); // f i[/t[/n]] ...
      else if ((c === 111 || c === 103) && keyEnd) this.group(c); // o name, g name
      else if (this.wantLook && c === 118 && c1 === 116) this.uv(); // vt u [v [w]]
      else if (c === 118 && c1 === 110 && (this.wantLook || this.spans)) { // vn
        this.hasNormals = true;
        if (this.spans && (b[this.i + 2] === SPACE || b[this.i + 2] === TAB)) this.spans.normal.push(this.bom + lineStart, this.bom + this.lineEnd());
      } else if (this.wantLook && (c === 117 || c === 109)) this.materialStatement(); // usemtl, mtllib
      while (b[this.i] !== LF) this.i++;
      this.i++;
      this.line++;
    }
  }

  /** Offset of the line feed that ends the current line. */
  lineEnd(): number {
    let e = this.i;
    while (this.b[e] !== LF) e++;
    return Math.min(e, this.len);
  }

  vertex(lineStart: number): void {
    const b = this.b;
    this.i++;
    if (this.nv >= MAX_VERTICES) throw new InputError(`${this.at()}: more than ${MAX_VERTICES} vertices`);
    if (3 * this.nv + 3 > this.positions.length) {
      const grown = new Float64Array(this.positions.length * 2);
      grown.set(this.positions);
      this.positions = grown;
    }
    for (let k = 0; k < 3; k++) {
      let c = b[this.i];
      if (c === SPACE || c === TAB) { c = b[++this.i]; while (c === SPACE || c === TAB) c = b[++this.i]; }
      if (c === CR || c === BACKSLASH) { this.i = this.skipBlanks(this.i); c = b[this.i]; }
      if (c === LF || c === HASH) throw new InputError(`${this.at()}: a vertex needs 3 coordinates, found ${k}`);
      let v = fastNumber(b, this.i);
      if (v !== v) v = slowNumber(b, this.i, this.at());
      this.positions[3 * this.nv + k] = v;
      this.i = numEnd;
    }
    if (this.spans) this.spans.vertex.push(this.bom + lineStart, this.bom + this.i);
    this.nv++;
  }

  /** One face corner's vertex index at b[i] (resolved, 0-based); leaves i after it. */
  cornerIndex(uvOut: { uv: number }): number {
    const b = this.b;
    let c = b[this.i];
    const s = this.i;
    let neg = false;
    if (c === MINUS) { neg = true; c = b[++this.i]; } else if (c === PLUS) c = b[++this.i];
    let raw = 0, digits = 0;
    while (c >= ZERO && c <= NINE) { if (raw < 1e12) raw = raw * 10 + (c - ZERO); digits++; c = b[++this.i]; }
    if (digits === 0 || !(c === SLASH || isTerminator(c) || c === BACKSLASH)) {
      throw new InputError(`${this.at()}: malformed face index '${shown(b, s, tokenEnd(b, this.i))}'`);
    }
    uvOut.uv = -1;
    let normalRef = false;
    if (c === SLASH) {
      if (this.wantLook && b[this.i + 1] !== SLASH) uvOut.uv = uvReference(b, this.i + 1, this.nuv, () => this.at());
      const end = tokenEnd(b, this.i); // normal references are not read
      normalRef = this.spans !== undefined && hasSecondSlash(b, this.i + 1, end);
      this.i = end;
    }
    let idx: number;
    if (raw === 0) throw new InputError(`${this.at()}: face index 0 is invalid (OBJ indices start at 1)`);
    if (neg) {
      idx = this.nv - raw;
      if (idx < 0) throw new InputError(`${this.at()}: face index -${raw} points before the first vertex (only ${this.nv} vertices so far)`);
    } else {
      idx = raw - 1;
      if (raw > this.nv && raw > this.forwardMax) { this.forwardMax = raw; this.forwardLine = this.line; }
    }
    if (normalRef) this.spans!.corner.push(this.bom + s, this.bom + this.i, idx);
    return idx;
  }

  face(): void {
    const b = this.b;
    this.i++;
    let np = 0;
    const corner = { uv: -1 };
    for (;;) {
      let c = b[this.i];
      while (c === SPACE || c === TAB) c = b[++this.i];
      if (c === CR || c === BACKSLASH) { this.i = this.skipBlanks(this.i); c = b[this.i]; }
      if (c === LF || c === HASH) break;
      const idx = this.cornerIndex(corner);
      if (np === this.poly.length) {
        const grown = new Int32Array(np * 2);
        grown.set(this.poly);
        this.poly = grown;
        const grownUv = new Int32Array(np * 2);
        grownUv.set(this.polyUv);
        this.polyUv = grownUv;
      }
      this.polyUv[np] = corner.uv;
      this.poly[np++] = idx;
    }
    if (np < 3) throw new InputError(`${this.at()}: a face needs at least 3 vertices, found ${np}`);
    this.addFan(np);
  }

  /** The polygon in `poly` as a triangle fan. */
  addFan(np: number): void {
    const nt = this.nt;
    if (3 * (nt + np - 2) > this.indices.length) {
      const grown = new Uint32Array(Math.max(this.indices.length * 2, 3 * (nt + np - 2)));
      grown.set(this.indices);
      this.indices = grown;
      if (this.wantLook) {
        const grownUv = new Int32Array(grown.length);
        grownUv.set(this.cornerUv);
        this.cornerUv = grownUv;
        const grownMat = new Int32Array(grown.length / 3);
        grownMat.set(this.triangleMaterial);
        this.triangleMaterial = grownMat;
      }
    }
    const { indices, poly, polyUv, cornerUv } = this;
    for (let k = 1; k + 1 < np; k++) {
      const t = this.nt;
      indices[3 * t] = poly[0];
      indices[3 * t + 1] = poly[k];
      indices[3 * t + 2] = poly[k + 1];
      if (this.wantLook) {
        cornerUv[3 * t] = polyUv[0]; cornerUv[3 * t + 1] = polyUv[k]; cornerUv[3 * t + 2] = polyUv[k + 1];
        this.triangleMaterial[t] = this.material;
      }
      this.nt++;
    }
  }

  group(c: number): void {
    const s = this.i + 1;
    let e = s;
    while (this.b[e] !== LF && this.b[e] !== HASH) e++;
    (c === 111 ? this.oRuns : this.gRuns).push({ name: DECODER.decode(this.b.subarray(s, e)).trim(), first: this.nt });
    this.i = e;
  }

  uv(): void {
    const b = this.b;
    this.i += 2;
    if (2 * this.nuv + 2 > this.uvs.length) {
      const grown = new Float64Array(this.uvs.length * 2);
      grown.set(this.uvs);
      this.uvs = grown;
    }
    for (let k = 0; k < 2; k++) {
      let c = b[this.i];
      while (c === SPACE || c === TAB) c = b[++this.i];
      if (c === LF || c === HASH || c === CR) { if (k === 0) throw new InputError(`${this.at()}: a texture coordinate needs a value`); break; }
      let v = fastNumber(b, this.i);
      if (v !== v) v = slowNumber(b, this.i, this.at());
      this.uvs[2 * this.nuv + k] = v;
      this.i = numEnd;
    }
    this.nuv++;
  }

  materialStatement(): void {
    let e = this.i;
    while (this.b[e] !== LF && this.b[e] !== HASH) e++;
    const text = DECODER.decode(this.b.subarray(this.i, e)).trim();
    const m = /^(usemtl|mtllib)\s+(.*)$/.exec(text);
    if (m && m[1] === 'usemtl') {
      this.material = this.materials.indexOf(m[2].trim());
      if (this.material < 0) { this.materials.push(m[2].trim()); this.material = this.materials.length - 1; }
    } else if (m) this.mtllibs.push(m[2].trim());
    this.i = e;
  }
}

/** A face token's part after its first slash has a second slash (a normal reference). */
function hasSecondSlash(b: Uint8Array, from: number, end: number): boolean {
  for (let k = from; k < end; k++) if (b[k] === SLASH) return true;
  return false;
}

/**
 * Parses an OBJ mesh: `v` (extra columns such as colours ignored), `f` (polygons triangulated as
 * fans; 1-based, negative = relative indices), `o`/`g` (pieces); with `look`, also `vt`, the
 * faces' `vt` references, `usemtl` and `mtllib`. Everything else (vn, s, l, ...) is ignored.
 * Throws InputError naming the file and line. Pieces are returned when there are two or more:
 * from `o` names if the file has any `o`, else from `g` names; each maximal run of faces of one
 * group is one piece.
 */
export function parseObj(input: FileInput, name: string, options: ParseObjOptions = {}): MeshData & { look?: ObjLook; spans?: ObjSpans } {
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
  const s = new ObjScanner(b, len, counted, name, options, bom);
  s.run();
  const { nv, nt } = s;
  if (nv === 0) throw new InputError(`${name} has no vertices (no 'v' lines)`);
  if (nt === 0) throw new InputError(`${name} has no faces (no 'f' lines)`);
  if (s.forwardMax > nv) {
    throw new InputError(`${name}, line ${s.forwardLine}: face index ${s.forwardMax} is out of range (the file has ${nv} vertices)`);
  }
  const mesh: MeshData & { look?: ObjLook; spans?: ObjSpans } = {
    positions: s.positions.length === 3 * nv ? s.positions : s.positions.slice(0, 3 * nv),
    indices: s.indices.length === 3 * nt ? s.indices : s.indices.slice(0, 3 * nt),
  };
  if (countDegenerateTriangles(mesh.positions, mesh.indices) === nt) {
    throw new InputError(`${name}: all ${nt} faces have zero area`);
  }
  const pieces = cutPieces(s.oRuns.length > 0 ? s.oRuns : s.gRuns, nt);
  if (pieces.length >= 2) mesh.pieces = pieces;
  if (s.spans) mesh.spans = s.spans;
  if (!s.wantLook) return mesh;
  mesh.look = {
    uvs: s.uvs.slice(0, 2 * s.nuv), cornerUv: s.cornerUv.slice(0, 3 * nt), triangleMaterial: s.triangleMaterial.slice(0, nt),
    materials: s.materials, mtllibs: s.mtllibs, hasNormals: s.hasNormals,
  };
  return mesh;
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
 * (vertex colours) are kept. `positions` must have one xyz per `v` line. The file is read by
 * parseObj (its `spans`), so that the rewrite sees the statements the fit saw.
 */
export function replaceObjPositions(original: FileInput, name: string, positions: Float64Array,
  options: WriteObjOptions & { normals?: Float32Array } = {}): string {
  const fmt = formatter(options.precision);
  const bytes = toBytes(original);
  const n = positions.length / 3;
  const normals = options.normals;
  if (normals && normals.length !== positions.length) throw new Error('replaceObjPositions: one normal per vertex');
  const { vertex, normal, corner } = parseObj(bytes, name, { spans: true }).spans!;
  const nv = vertex.length / 2;
  if (nv > n) throw new InputError(`${name}: the file has more vertices than the ${n} given`);
  if (nv !== n) throw new InputError(`${name} has ${nv} vertices but ${n} positions were given`);
  // Edits in file order: [start, end, replacement]; the three kinds never overlap.
  const edits: [number, number, string][] = [];
  for (let v = 0; v < nv; v++) edits.push([vertex[2 * v], vertex[2 * v + 1], `v ${fmt(positions[3 * v])} ${fmt(positions[3 * v + 1])} ${fmt(positions[3 * v + 2])}`]);
  for (let k = 0; k < normal.length; k += 2) {
    const start = normal[k], lf = normal[k + 1];
    if (normals && k === 0) {
      // The first vn line becomes the recomputed block; the others go, with their line feed.
      const eol = bytes[lf - 1] === CR ? '\r' : '';
      const block: string[] = [];
      for (let i = 0; i < n; i++) block.push(`vn ${fmtNormal(normals[3 * i])} ${fmtNormal(normals[3 * i + 1])} ${fmtNormal(normals[3 * i + 2])}${eol}`);
      edits.push([start, lf, block.join('\n')]);
    } else if (lf < bytes.length) edits.push([start, lf + 1, '']);
    else edits.push([Math.max(start - 1, 0), lf, '']);
  }
  for (let k = 0; k < corner.length; k += 3) {
    const parts = DECODER.decode(bytes.subarray(corner[k], corner[k + 1])).split('/');
    const text = normals ? `${parts[0]}/${parts[1]}/${corner[k + 2] + 1}` : parts[1] === '' ? parts[0] : `${parts[0]}/${parts[1]}`;
    edits.push([corner[k], corner[k + 1], text]);
  }
  edits.sort((a, b) => a[0] - b[0]);
  const out: string[] = [];
  let at = 0;
  for (const [start, end, text] of edits) {
    out.push(DECODER.decode(bytes.subarray(at, start)), text);
    at = end;
  }
  out.push(DECODER.decode(bytes.subarray(at)));
  return out.join('');
}

function fmtNormal(x: number): string {
  const s = x.toFixed(6);
  return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
}
