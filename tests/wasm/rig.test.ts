// A fitted garment rigged on the body's skeleton (GLB out, rigged glTF body in) animates with
// the body: a joint turned in both files moves the cloth as it moves the arm under it.
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { validateBytes } from 'gltf-validator';
import { beforeAll, describe, expect, it } from 'vitest';
import { readGltf } from '../../web/src/io/gltf';
import { writeGlb } from '../../web/src/io/glb_write';
import { writeObj } from '../../web/src/io/obj';
import { fitGarment } from '../../web/src/lib/node';
import type { BindPose } from '../../web/src/io/gltf';
import type { MeshData, SkeletonData } from '../../web/src/io/types';
import { loadCoreNode } from '../../web/src/core/node';
import { armBody, armSkeleton, cylinderBody, cylinderGarment, sleeve, spineSkeleton } from './fixtures';

// The fixtures' arm runs along +X; upright (+Y) it passes the CLI's check that the skeleton
// stands as the body does. (x, y, z) -> (-y, x, z).
function upright(p: Float64Array): Float64Array {
  const out = new Float64Array(p.length);
  for (let i = 0; i < p.length; i += 3) out.set([-p[i + 1], p[i], p[i + 2]], i);
  return out;
}
const uprightMesh = (m: MeshData): MeshData => ({ ...m, positions: upright(m.positions) });
const uprightSkeleton = (s: SkeletonData): SkeletonData => ({ ...s, heads: upright(s.heads), tails: upright(s.tails) });

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
let dir: string;

function glbJson(bytes: Uint8Array) {
  const length = new DataView(bytes.buffer, bytes.byteOffset).getUint32(12, true);
  return JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + length)));
}

/** The GLB with node `name` turned by `deg` about its local +Z (its JSON chunk rewritten). */
function turned(bytes: Uint8Array, name: string, deg: number): Uint8Array {
  const json = glbJson(bytes);
  const node = json.nodes.find((n: { name?: string }) => n.name === name);
  const h = (deg * Math.PI) / 360;
  node.rotation = [0, 0, Math.sin(h), Math.cos(h)];   // the fixture's joints have no rotation
  return withJson(bytes, json);
}

/** The GLB with its JSON chunk replaced. */
function withJson(bytes: Uint8Array, json: unknown): Uint8Array {
  let text = JSON.stringify(json);
  while (text.length % 4) text += ' ';
  const jsonBytes = new TextEncoder().encode(text);
  const oldLength = new DataView(bytes.buffer, bytes.byteOffset).getUint32(12, true);
  const bin = bytes.subarray(20 + oldLength);
  const out = new Uint8Array(20 + jsonBytes.length + bin.length);
  out.set(bytes.subarray(0, 20));
  out.set(jsonBytes, 20);
  out.set(bin, 20 + jsonBytes.length);
  const dv = new DataView(out.buffer);
  dv.setUint32(8, out.length, true);
  dv.setUint32(12, jsonBytes.length, true);
  return out;
}

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'gf-rig-'));
  // A straight arm skinned to its upper arm and forearm, blended over the elbow.
  const body = uprightMesh(armBody(0));
  const n = body.positions.length / 3;
  const joints = new Uint16Array(4 * n), weights = new Float32Array(4 * n);
  for (let v = 0; v < n; v++) {
    const s = Math.min(Math.max((body.positions[3 * v + 1] - 0.27) / 0.06, 0), 1);
    joints.set([0, 1, 0, 0], 4 * v);
    weights.set([1 - s, s, 0, 0], 4 * v);
  }
  writeFileSync(join(dir, 'arm.glb'), writeGlb(body, { name: 'arm', skin: { skeleton: uprightSkeleton(armSkeleton(0)), joints, weights } }));
  // The same arm with one vertex that no joint moves.
  weights.fill(0, 0, 4);
  writeFileSync(join(dir, 'arm_unweighted.glb'), writeGlb(body, { name: 'arm', skin: { skeleton: uprightSkeleton(armSkeleton(0)), joints, weights } }));
  writeFileSync(join(dir, 'sleeve.obj'), writeObj(uprightMesh(sleeve()), 'sleeve'));
});

function fit(...extra: string[]) {
  const out = join(dir, `sleeve${extra.length}.glb`);
  const r = spawnSync(process.execPath, [BIN, 'fit', '--body', join(dir, 'arm.glb'), '--garment', join(dir, 'sleeve.obj'), '--out', out, ...extra],
    { encoding: 'utf8', timeout: 60_000 });
  expect(r.status, r.stderr).toBe(0);
  return new Uint8Array(readFileSync(out));
}

describe('rigged GLB output', () => {
  it('rigs the fitted garment on the body skeleton, valid by glTF-Validator, shown where it was fitted', async () => {
    const bytes = fit();
    const report = await validateBytes(bytes, { maxIssues: 20 });
    expect(report.issues.messages.filter((m) => m.severity <= 1)).toEqual([]);
    const json = glbJson(bytes);
    expect(json.skins).toHaveLength(1);
    expect(json.skins[0].joints.map((j: number) => json.nodes[j].name)).toEqual(['upperarm.L', 'lowerarm.L', 'wrist.L']);
    const rigged = readGltf(bytes, 'sleeve.glb');
    const plainBytes = fit('--no-rig');
    expect(glbJson(plainBytes).skins).toBeUndefined();
    const plain = readGltf(plainBytes, 'plain.glb');
    // Posed as written (bind pose = the fitted pose), the rigged sleeve is the plain one.
    let worst = 0;
    for (let i = 0; i < plain.mesh.positions.length; i++) worst = Math.max(worst, Math.abs(rigged.mesh.positions[i] - plain.mesh.positions[i]));
    expect(worst).toBeLessThan(1e-5);
  });

  it('follows the forearm when the elbow turns 90 degrees in the body and the garment alike', () => {
    const garment = fit();
    const fitted = readGltf(garment, 'sleeve.glb').mesh.positions;
    const arm = readGltf(turned(new Uint8Array(readFileSync(join(dir, 'arm.glb'))), 'lowerarm.L', 90), 'arm.glb');
    const posed = readGltf(turned(garment, 'lowerarm.L', 90), 'sleeve.glb').mesh.positions;
    // The body's forearm now runs from the elbow (0, 0.3, 0) along -X.
    let hand = 0;
    for (let v = 0; v < arm.mesh.positions.length / 3; v++) hand = Math.max(hand, -arm.mesh.positions[3 * v]);
    expect(hand).toBeGreaterThan(0.35);
    let checked = 0;
    for (let v = 0; v < fitted.length / 3; v++) {
      const [x, y, z] = [fitted[3 * v], fitted[3 * v + 1], fitted[3 * v + 2]];
      if (y < 0.4) continue;
      const [px, py, pz] = [posed[3 * v], posed[3 * v + 1], posed[3 * v + 2]];
      // Same distance from the forearm's axis and the same place along it as before the turn.
      expect(Math.hypot(py - 0.3, pz)).toBeCloseTo(Math.hypot(x, z), 3);
      expect(-px).toBeCloseTo(y - 0.3, 3);
      checked++;
    }
    expect(checked).toBeGreaterThan(100);
  });

  it('writes a static GLB, and says why, when some body vertices have no skin weights', () => {
    const out = join(dir, 'static.glb');
    const r = spawnSync(process.execPath, [BIN, 'fit', '--body', join(dir, 'arm_unweighted.glb'), '--garment', join(dir, 'sleeve.obj'), '--out', out],
      { encoding: 'utf8', timeout: 60_000 });
    expect(r.status, r.stderr).toBe(0);
    expect(r.stderr).toMatch(/static\.glb is not rigged: some vertices of body arm_unweighted\.glb have no skin weights/);
    expect(glbJson(new Uint8Array(readFileSync(out))).skins).toBeUndefined();
  });

  it('comes from the library too (fitGarment with glb), rigged as the CLI rigs it', async () => {
    const r = await fitGarment(join(dir, 'sleeve.obj'), join(dir, 'arm.glb'), { garmentSkeleton: 'body', glb: true });
    const json = glbJson(r.glb!);
    expect(json.skins[0].joints.map((j: number) => json.nodes[j].name)).toEqual(['upperarm.L', 'lowerarm.L', 'wrist.L']);
    const shown = readGltf(r.glb!, 'sleeve.glb').mesh.positions;
    let worst = 0;
    for (let i = 0; i < shown.length; i++) worst = Math.max(worst, Math.abs(shown[i] - r.positions[i]));
    expect(worst).toBeLessThan(1e-5);
    const plain = await fitGarment(join(dir, 'sleeve.obj'), join(dir, 'arm.glb'), { garmentSkeleton: 'body' });
    expect(plain.glb).toBeUndefined();
    const unweighted = await fitGarment(join(dir, 'sleeve.obj'), join(dir, 'arm_unweighted.glb'), { garmentSkeleton: 'body', glb: true });
    expect(glbJson(unweighted.glb!).skins).toBeUndefined();
    expect(unweighted.notes.join('\n')).toMatch(/not rigged: body arm_unweighted\.glb is not a skinned glTF with weights on every vertex/);
  });
});

describe('bind pose', () => {
  it('the automatic garment skeleton is found on the body as modelled, not as posed', async () => {
    // A torso skinned to its root joint, posed 20 cm lower (a crouch): the garment was made for
    // it standing. Its skeleton is the standing one, found against the bind pose.
    const body = cylinderBody();
    const n = body.positions.length / 3;
    const joints = new Uint16Array(4 * n), weights = new Float32Array(4 * n);
    for (let v = 0; v < n; v++) weights[4 * v] = 1;
    const skeleton = spineSkeleton();
    const bytes = writeGlb(body, { name: 'torso', skin: { skeleton, joints, weights } });
    const json = glbJson(bytes);
    json.nodes.find((n: { name?: string }) => n.name === 'spine01').translation[1] -= 0.2;
    const posed = readGltf(withJson(bytes, json), 'crouch.glb');
    expect(posed.mesh.positions[1]).toBeCloseTo(body.positions[1] - 0.2, 5);
    const core = await loadCoreNode();
    const heads = (b: MeshData, s: SkeletonData, bind?: BindPose) => {
      const session = core.createSession();
      session.setBody(b);
      session.setBodySkeleton(s);
      if (bind) session.setBodyBindPose(bind);
      session.setGarment(cylinderGarment(() => 0.17));
      const e = session.autoGarmentSkeleton();
      session.dispose();
      return e.heads;
    };
    const standing = heads(body, skeleton);
    const fromBind = heads(posed.mesh, posed.skeleton!, posed.bindPose);
    const fromPose = heads(posed.mesh, posed.skeleton!);
    const apart = (a: Float64Array, b: Float64Array) => Math.max(...Array.from(a, (x, i) => Math.abs(x - b[i])));
    expect(apart(fromBind, standing)).toBeLessThan(0.005);
    // Against the posed body it comes out elsewhere.
    expect(apart(fromPose, standing)).toBeGreaterThan(0.05);
  });
});
