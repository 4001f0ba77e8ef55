// Unit tests of web/src/io/gltf.ts on procedural glTF files built here (no data files).
import { describe, expect, it } from 'vitest';
import { validateBytes } from 'gltf-validator';
import {
  gltfExternalUris, readGltf, readMesh, writeGlb, type MeshData, type SkeletonData,
} from '../../web/src/io/index';
import { expectInputError } from './expect_input_error';


/** Builds a glTF from a JSON skeleton and binary blocks: as .gltf text (data: URI) and as .glb bytes. */
class Builder {
  json: Record<string, unknown> & { accessors: unknown[]; bufferViews: unknown[] } = { asset: { version: '2.0' }, accessors: [], bufferViews: [] };
  private blocks: Uint8Array[] = [];
  private length = 0;

  view(data: ArrayBufferView): number {
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    this.json.bufferViews.push({ buffer: 0, byteOffset: this.length, byteLength: bytes.length });
    this.blocks.push(bytes);
    this.length += bytes.length;
    const pad = (4 - (this.length % 4)) % 4;
    if (pad) { this.blocks.push(new Uint8Array(pad)); this.length += pad; }
    return this.json.bufferViews.length - 1;
  }

  accessor(data: ArrayBufferView, componentType: number, type: string, count: number, extra: Record<string, unknown> = {}): number {
    this.json.accessors.push({ bufferView: this.view(data), componentType, type, count, ...extra });
    return this.json.accessors.length - 1;
  }

  private bin(): Uint8Array {
    const out = new Uint8Array(this.length);
    let o = 0;
    for (const b of this.blocks) { out.set(b, o); o += b.length; }
    return out;
  }

  gltf(): string {
    const b64 = Buffer.from(this.bin()).toString('base64');
    return JSON.stringify({ ...this.json, buffers: [{ byteLength: this.length, uri: `data:application/octet-stream;base64,${b64}` }] });
  }

  gltfExternal(uri: string): { text: string; bin: Uint8Array } {
    return { text: JSON.stringify({ ...this.json, buffers: [{ byteLength: this.length, uri }] }), bin: this.bin() };
  }

  glb(): Uint8Array {
    const json = new TextEncoder().encode(JSON.stringify({ ...this.json, buffers: [{ byteLength: this.length }] }));
    const jl = Math.ceil(json.length / 4) * 4;
    const out = new Uint8Array(12 + 8 + jl + 8 + this.length);
    const dv = new DataView(out.buffer);
    dv.setUint32(0, 0x46546c67, true); dv.setUint32(4, 2, true); dv.setUint32(8, out.length, true);
    dv.setUint32(12, jl, true); dv.setUint32(16, 0x4e4f534a, true);
    out.fill(0x20, 20, 20 + jl); out.set(json, 20);
    dv.setUint32(20 + jl, this.length, true); dv.setUint32(24 + jl, 0x004e4942, true);
    out.set(this.bin(), 28 + jl);
    return out;
  }
}

const S45 = Math.SQRT1_2;

/**
 * A strip along X from 0 to 2 (rows y = 0 and 0.2), two bones at x = 0 and x = 1. Bound with the
 * armature at the origin; stored pose: armature moved up by 2, bone b1 bent 90 degrees about Z.
 * The skinned mesh node has its own transform, which glTF says to ignore.
 */
function skinnedStrip(reversedJoints = false): { b: Builder; expected: Float64Array } {
  const xs = [0, 0.5, 1, 1.5, 2];
  const pos: number[] = [], joints: number[] = [], weights: number[] = [], expected: number[] = [];
  const j0 = reversedJoints ? 1 : 0, j1 = reversedJoints ? 0 : 1;
  for (const x of xs) {
    for (const y of [0, 0.2]) {
      pos.push(x, y, 0);
      if (x < 1) { joints.push(j0, 0, 0, 0); weights.push(1, 0, 0, 0); expected.push(x, y + 2, 0); }
      else if (x > 1) { joints.push(j1, 0, 0, 0); weights.push(1, 0, 0, 0); expected.push(1 - y, x - 1 + 2, 0); }
      else { joints.push(j0, j1, 0, 0); weights.push(0.5, 0.5, 0, 0); expected.push(1 - y / 2, 2 + y / 2, 0); }
    }
  }
  const idx: number[] = [];
  for (let k = 0; k + 1 < xs.length; k++) { const a = 2 * k; idx.push(a, a + 2, a + 1, a + 1, a + 2, a + 3); }
  const b = new Builder();
  const P = Float32Array.from(pos);
  const position = b.accessor(P, 5126, 'VEC3', 10, { min: [0, 0, 0], max: [2, 0.2, 0] });
  const JOINTS_0 = b.accessor(Uint8Array.from(joints), 5121, 'VEC4', 10);
  const WEIGHTS_0 = b.accessor(Float32Array.from(weights), 5126, 'VEC4', 10);
  const indices = b.accessor(Uint16Array.from(idx), 5123, 'SCALAR', idx.length);
  const ibm0 = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  const ibm1 = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -1, 0, 0, 1];
  const ibm = b.accessor(Float32Array.from(reversedJoints ? [...ibm1, ...ibm0] : [...ibm0, ...ibm1]), 5126, 'MAT4', 2);
  Object.assign(b.json, {
    scene: 0,
    scenes: [{ nodes: [0, 1] }],
    nodes: [
      { name: 'strip', mesh: 0, skin: 0, translation: [100, 0, 0] },
      { name: 'Armature', translation: [0, 2, 0], children: [2] },
      { name: 'b0', children: [3] },
      { name: 'b1', translation: [1, 0, 0], rotation: [0, 0, S45, S45] },
    ],
    meshes: [{ name: 'strip', primitives: [{ attributes: { POSITION: position, JOINTS_0, WEIGHTS_0 }, indices }] }],
    skins: [{ joints: reversedJoints ? [3, 2] : [2, 3], inverseBindMatrices: ibm }],
  });
  return { b, expected: Float64Array.from(expected) };
}

function expectClose(a: ArrayLike<number>, b: ArrayLike<number>, tol = 1e-6): void {
  expect(a.length).toBe(b.length);
  let worst = 0;
  for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
  expect(worst).toBeLessThan(tol);
}

function checkStripSkeleton(s: SkeletonData): void {
  expect(s.names).toEqual(['b0', 'b1']);
  expect(Array.from(s.parents)).toEqual([-1, 0]);
  expectClose(s.heads, [0, 2, 0, 1, 2, 0]);
  // b0 ends at b1; the leaf b1 continues b0's bind direction and turns with its bone: up.
  expectClose(s.tails, [1, 2, 0, 1, 3, 0]);
  expectClose(s.rotations!, [0, 0, 0, 1, 0, 0, S45, S45]);
}

describe('readGltf: skinned meshes are read in their pose', () => {
  it('poses a two-bone strip by linear blend skinning (.glb)', () => {
    const { b, expected } = skinnedStrip();
    const r = readGltf(b.glb(), 'strip.glb');
    expectClose(r.mesh.positions, expected);
    expect(r.mesh.indices.length).toBe(24);
    expect(r.meshName).toBe('strip');
    checkStripSkeleton(r.skeleton!);
  });

  it('reads the same from .gltf with a data: URI, and reorders joints listed before their parent', () => {
    const { b, expected } = skinnedStrip(true);
    const r = readGltf(b.gltf(), 'strip.gltf');
    expectClose(r.mesh.positions, expected);
    checkStripSkeleton(r.skeleton!);
    expect(r.notes.join(' ')).toMatch(/reordered/);
  });

  it('keeps the skin weights (in skeleton order) and the joint nodes, and writes them back as a rig', async () => {
    for (const reversed of [false, true]) {
      const { b, expected } = skinnedStrip(reversed);
      const r = readGltf(b.glb(), 'strip.glb');
      // Vertices 0-3 belong to b0, 6-9 to b1 (skeleton joints 0 and 1 whatever the skin's order).
      expect(Array.from(r.skin!.weights.joints.subarray(0, 4))).toEqual([0, 0, 0, 0]);
      expect(r.skin!.weights.joints[4 * 8]).toBe(1);
      expect(Array.from(r.skin!.weights.weights.subarray(4 * 8, 4 * 8 + 4))).toEqual([1, 0, 0, 0]);
      expect(r.skin!.rig.names).toEqual(['b0', 'b1']);
      expect(r.skin!.rig.rootFrameName).toBe('Armature');
      expect(r.skin!.rig.local[1]).toEqual({ translation: [1, 0, 0], rotation: [0, 0, S45, S45], scale: [1, 1, 1] });
      // The posed strip rigged on that rig: shown as posed, and b1 turned back moves it back.
      const bytes = writeGlb(r.mesh, { skin: { skeleton: r.skin!.rig, ...r.skin!.weights } });
      const { serious } = await validate(bytes);
      expect(serious).toEqual([]);
      expectClose(readGltf(bytes, 'rigged.glb').mesh.positions, expected, 1e-6);
      const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + new DataView(bytes.buffer).getUint32(12, true))));
      json.nodes.find((n: { name: string }) => n.name === 'b1').rotation = [0, 0, 0, 1];
      const straight = readGltf(JSON.stringify({ ...json, buffers: [{ byteLength: json.buffers[0].byteLength, uri: `data:application/octet-stream;base64,${Buffer.from(bytes.subarray(28 + new DataView(bytes.buffer).getUint32(12, true))).toString('base64')}` }] }), 'straight.gltf');
      for (let v = 6; v < 10; v++) expect(straight.mesh.positions[3 * v + 1]).toBeCloseTo(v % 2 ? 2.2 : 2, 5);
    }
  });

  it('keeps the four largest skin weights of all JOINTS_n/WEIGHTS_n sets', () => {
    const b = new Builder();
    const position = b.accessor(Float32Array.from([0, 0, 0, 1, 0, 0, 0, 1, 0]), 5126, 'VEC3', 3, { min: [0, 0, 0], max: [1, 1, 0] });
    const JOINTS_0 = b.accessor(Uint8Array.from([0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]), 5121, 'VEC4', 3);
    const WEIGHTS_0 = b.accessor(Float32Array.from([0.1, 0.2, 0.05, 0.04, 0.1, 0.2, 0.05, 0.04, 0.1, 0.2, 0.05, 0.04]), 5126, 'VEC4', 3);
    const JOINTS_1 = b.accessor(Uint8Array.from([4, 0, 0, 0, 4, 0, 0, 0, 4, 0, 0, 0]), 5121, 'VEC4', 3);
    const WEIGHTS_1 = b.accessor(Float32Array.from([0.61, 0, 0, 0, 0.61, 0, 0, 0, 0.61, 0, 0, 0]), 5126, 'VEC4', 3);
    Object.assign(b.json, {
      scene: 0, scenes: [{ nodes: [0, 1] }],
      nodes: [{ name: 'tri', mesh: 0, skin: 0 }, { name: 'j0', children: [2, 3, 4, 5] }, { name: 'j1' }, { name: 'j2' }, { name: 'j3' }, { name: 'j4' }],
      meshes: [{ primitives: [{ attributes: { POSITION: position, JOINTS_0, WEIGHTS_0, JOINTS_1, WEIGHTS_1 } }] }],
      skins: [{ joints: [1, 2, 3, 4, 5] }],
    });
    const w = readGltf(b.glb(), 'tri.glb').skin!.weights;
    const pairs = Array.from({ length: 4 }, (_, k) => [w.joints[k], Math.round(100 * w.weights[k])]).sort((x, y) => y[1] - x[1]);
    expect(pairs).toEqual([[4, 61], [1, 20], [0, 10], [2, 5]]);
  });

  it('folds a node between two joints into the rig, and gives the bind pose', () => {
    // b1 hangs from b0 through a helper node that carries half of its offset.
    const { b, expected } = skinnedStrip();
    const nodes = b.json.nodes as { name: string; children?: number[]; translation?: number[] }[];
    nodes[2].children = [4];
    nodes[3].translation = [0.5, 0, 0];
    nodes.push({ name: 'helper', translation: [0.5, 0, 0], children: [3] });
    const r = readGltf(b.glb(), 'strip.glb');
    expectClose(r.mesh.positions, expected);
    const l = r.skin!.rig.local[1];
    expectClose([...l.translation, ...l.rotation, ...l.scale], [1, 0, 0, 0, 0, S45, S45, 1, 1, 1], 1e-9);
    // The bind pose: the strip as stored (straight, at the origin), b1 at x = 1.
    expectClose(r.bindPose!.positions.subarray(0, 6), [0, 0, 0, 0, 0.2, 0]);
    expectClose(r.bindPose!.heads, [0, 0, 0, 1, 0, 0]);
  });

  it('reads external buffers given by the caller, and says which file is missing', () => {
    const { b, expected } = skinnedStrip();
    const { text, bin } = b.gltfExternal('strip%20data.bin');
    expect(gltfExternalUris(text)).toEqual(['strip%20data.bin']);
    expectClose(readGltf(text, 's.gltf', { externalBuffers: { 'strip data.bin': bin } }).mesh.positions, expected);
    expectInputError(() => readGltf(text, 's.gltf'), /s\.gltf/, /external file 'strip%20data\.bin'/);
  });
});

describe('readGltf: unskinned meshes and accessor forms', () => {
  /** A unit quad (two primitives sharing its vertices) placed by a node hierarchy. */
  function quadScene(opts: { quantized?: boolean; sparse?: boolean; strip?: boolean; noIndices?: boolean } = {}): Builder {
    const b = new Builder();
    const q = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0];
    const position = opts.quantized
      ? b.accessor(Uint16Array.from(q.map((v) => v * 65535)), 5123, 'VEC3', 4, { normalized: true, min: [0, 0, 0], max: [1, 1, 0] })
      : b.accessor(Float32Array.from(opts.sparse ? q.map(() => 0) : q), 5126, 'VEC3', 4, { min: [0, 0, 0], max: [1, 1, 0] });
    if (opts.sparse) {
      // All-zero base data, the real values substituted sparsely for vertices 1..3.
      const acc = b.json.accessors[position] as Record<string, unknown>;
      acc.sparse = { count: 3, indices: { bufferView: b.view(Uint8Array.from([1, 2, 3, 0])), componentType: 5121 }, values: { bufferView: b.view(Float32Array.from(q.slice(3))) } };
    }
    let prims: unknown[];
    if (opts.strip) prims = [{ attributes: { POSITION: position }, indices: b.accessor(Uint8Array.from([0, 1, 3, 2]), 5121, 'SCALAR', 4), mode: 5 }];
    else if (opts.noIndices) prims = [{ attributes: { POSITION: position } }];
    else {
      prims = [
        { attributes: { POSITION: position }, indices: b.accessor(Uint32Array.from([0, 1, 2]), 5125, 'SCALAR', 3) },
        { attributes: { POSITION: position }, indices: b.accessor(Uint8Array.from([0, 2, 3, 0]), 5121, 'SCALAR', 3) },
        { attributes: { POSITION: position }, mode: 1 },
      ];
    }
    Object.assign(b.json, {
      scenes: [{ nodes: [0] }],
      nodes: [
        { name: 'root', scale: [2, 2, 2], children: [1] },
        { name: 'quad', mesh: 0, matrix: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1] },
      ],
      meshes: [{ name: 'quad', primitives: prims }],
    });
    return b;
  }
  const placed = [0, 0, 10, 2, 0, 10, 2, 2, 10, 0, 2, 10];

  it('applies the node world transform and merges primitives sharing vertices into pieces', () => {
    const r = readGltf(quadScene().glb(), 'quad.glb');
    expectClose(r.mesh.positions, placed);
    expect(Array.from(r.mesh.indices)).toEqual([0, 1, 2, 0, 2, 3]);
    expect(r.mesh.pieces?.map((p) => p.triangleCount)).toEqual([1, 1]);
    expect(r.skeleton).toBeUndefined();
    expect(r.notes.join(' ')).toMatch(/line primitives ignored/);
  });

  it('reads normalized integer positions, sparse accessors, strips and unindexed triangles', () => {
    expectClose(readGltf(quadScene({ quantized: true }).glb(), 'q.glb').mesh.positions, placed, 1e-9);
    expectClose(readGltf(quadScene({ sparse: true }).glb(), 's.glb').mesh.positions, placed);
    expect(Array.from(readGltf(quadScene({ strip: true }).glb(), 't.glb').mesh.indices)).toEqual([0, 1, 3, 3, 1, 2]);
    // 4 vertices without indices: one triangle, the 4th vertex kept but unused.
    const u = readGltf(quadScene({ noIndices: true }).glb(), 'u.glb').mesh;
    expect(Array.from(u.indices)).toEqual([0, 1, 2]);
    expect(u.positions.length).toBe(12);
  });

  it('reports bad files clearly', () => {
    expectInputError(() => readGltf(new Uint8Array([0x67, 0x6c, 0x54, 0x46, 2, 0, 0, 0]), 'short.glb'), /short\.glb: truncated/);
    expectInputError(() => readGltf('{"asset": ', 'bad.gltf'), /bad\.gltf is neither a GLB file nor valid glTF JSON/);
    expectInputError(() => readGltf('{"asset": {"version": "1.0"}}', 'old.gltf'), /only glTF 2\.0/);
    expectInputError(() => readGltf('{"asset": {"version": "2.0"}}', 'empty.gltf'), /has no mesh/);
    const draco = quadScene();
    draco.json.extensionsRequired = ['KHR_draco_mesh_compression'];
    expectInputError(() => readGltf(draco.glb(), 'd.glb'), /Draco/);
    const bad = quadScene({ strip: true });
    bad.json.accessors.push({ bufferView: bad.view(Uint8Array.from([0, 1, 9, 2])), componentType: 5121, type: 'SCALAR', count: 4 });
    ((bad.json.meshes as { primitives: { indices: number }[] }[])[0].primitives[0]).indices = bad.json.accessors.length - 1;
    expectInputError(() => readGltf(bad.glb(), 'oob.glb'), /oob\.glb/, /index 9 is out of range \(4 vertices\)/);
    expectInputError(() => readGltf('{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":7}', 'odd.gltf'), /odd\.gltf/);
    expectInputError(() => readGltf('{"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}],"meshes":[{"primitives":[]}]}', 'loop.gltf'), /loop\.gltf/);
    const past = quadScene();
    (past.json.accessors[0] as Record<string, unknown>).count = 400;
    expectInputError(() => readGltf(past.glb(), 'past.glb'), /runs past the end/);
  });
});

function wavyMesh(n: number): MeshData {
  // An open n x n grid, bent: a garment-like open surface.
  const positions = new Float64Array(3 * n * n);
  for (let i = 0; i < n; i++) for (let j = 0; j < n; j++) {
    const k = 3 * (i * n + j);
    positions[k] = i / (n - 1) - 0.5; positions[k + 1] = 1 + j / (n - 1); positions[k + 2] = 0.1 * Math.sin(3 * i / n) * Math.cos(2 * j / n);
  }
  const idx: number[] = [];
  for (let i = 0; i + 1 < n; i++) for (let j = 0; j + 1 < n; j++) {
    const a = i * n + j;
    idx.push(a, a + n, a + 1, a + 1, a + n, a + n + 1);
  }
  return { positions, indices: Uint32Array.from(idx) };
}

async function validate(bytes: Uint8Array) {
  const report = await validateBytes(bytes, { maxIssues: 50 });
  const serious = report.issues.messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer ?? ''} ${m.message}`);
  return { report, serious };
}

describe('writeGlb', () => {
  it('writes a GLB that glTF-Validator passes with 0 errors and 0 warnings, and that reads back identically', async () => {
    const mesh = wavyMesh(12);
    mesh.pieces = [{ name: 'front', firstTriangle: 0, triangleCount: 100 }, { name: 'back', firstTriangle: 100, triangleCount: mesh.indices.length / 3 - 100 }];
    const bytes = writeGlb(mesh, { generator: 'garment-fit test', name: 'shirt' });
    const { report, serious } = await validate(bytes);
    expect(serious).toEqual([]);
    expect(report.issues.numErrors).toBe(0);
    expect(report.issues.numWarnings).toBe(0);
    const back = readMesh('shirt.glb', bytes);
    expect(back.mesh.positions).toEqual(Float64Array.from(Float32Array.from(mesh.positions)));
    expect(back.mesh.indices).toEqual(mesh.indices);
    expect(back.mesh.pieces).toEqual(mesh.pieces);
    const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + new DataView(bytes.buffer).getUint32(12, true))));
    expect(json.asset.generator).toBe('garment-fit test');
    expect(json.meshes[0].primitives[0].attributes.NORMAL).toBeDefined();
    expect(json.accessors[json.meshes[0].primitives[0].indices].componentType).toBe(5125);
  });

  it('writes a rigged GLB (bind pose = current pose) that validates and reads back unchanged', async () => {
    const mesh = wavyMesh(8);
    const n = mesh.positions.length / 3;
    const skeleton: SkeletonData = {
      names: ['hips', 'spine', 'chest'], parents: Int32Array.from([-1, 0, 1]),
      heads: Float64Array.from([0, 1, 0, 0, 1.5, 0, 0, 1.9, 0]), tails: Float64Array.from([0, 1.5, 0, 0, 1.9, 0, 0, 2.1, 0]),
    };
    const joints = new Uint16Array(4 * n), weights = new Float32Array(4 * n);
    for (let v = 0; v < n; v++) {
      const y = mesh.positions[3 * v + 1];
      const t = Math.min(Math.max((y - 1) / 0.9, 0), 1);
      joints.set([t < 0.5 ? 0 : 1, t < 0.5 ? 1 : 2, 0, 0], 4 * v);
      weights.set([1 - (2 * t) % 1, (2 * t) % 1, 0, 0].map((w) => Math.max(w, 0)), 4 * v);
      if (weights[4 * v] + weights[4 * v + 1] === 0) weights[4 * v] = 1;
    }
    const bytes = writeGlb(mesh, { skin: { skeleton, joints, weights } });
    const { report, serious } = await validate(bytes);
    expect(serious).toEqual([]);
    expect(report.issues.numErrors).toBe(0);
    const back = readGltf(bytes, 'rig.glb');
    expectClose(back.mesh.positions, Float32Array.from(mesh.positions), 1e-6);
    expect(back.skeleton!.names).toEqual(skeleton.names);
    expect(Array.from(back.skeleton!.parents)).toEqual([-1, 0, 1]);
    expectClose(back.skeleton!.heads, skeleton.heads, 1e-6);
  });
});
