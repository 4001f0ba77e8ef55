// Unit tests of web/src/io: OBJ, skeleton JSON, units, mesh checks (procedural inputs only).
import { describe, expect, it } from 'vitest';
import {
  MAX_VERTICES, checkMesh, detectUnits, matchSkeletons, parseObj, parseSkeletonJson,
  readMesh, replaceObjPositions, skeletonToJson, writeObj, TAIL_CONTINUES_PARENT, type MeshData,
} from '../../web/src/io/index';
import { restPose } from '../../web/src/core/rest_pose';
import { bodyInMetres, garmentInMetres, positionsInUnits, scaledPositions } from '../../web/src/io/units';
import { expectInputError } from './expect_input_error';


const square = 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n';

describe('parseObj', () => {
  it('reads vertices in order, triangulates polygons as fans', () => {
    const m = parseObj(`# c\n${square}v 0.5 2 0\nf 1 2 3 4\nf 3 5 4\n`, 'a.obj');
    expect(Array.from(m.positions)).toEqual([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 2, 0]);
    expect(Array.from(m.indices)).toEqual([0, 1, 2, 0, 2, 3, 2, 4, 3]);
    expect(m.pieces).toBeUndefined();
  });

  it('handles a pentagon, negative indices, v/vt/vn tokens, colours, CRLF, comments, other keywords', () => {
    const text = [
      'mtllib a.mtl', 'o thing', 'v 0 0 0 1 0 0', 'v 1 0 0 0 1 0', 'v 1.5 1 0 0 0 1', 'v 0.5 1.5 0', 'v -0.5 1 0 # tip',
      'vt 0 0', 'vn 0 0 1', 'usemtl red', 's off', 'f 1/1/1 2/1/1 3//1 4/1 5', 'f -3 -2 -1', 'l 1 2', '',
    ].join('\r\n');
    const m = parseObj(text, 'b.obj');
    expect(m.positions.length).toBe(15);
    expect(m.positions[3]).toBe(1);
    expect(m.positions[13]).toBe(1); // the colour columns did not shift anything
    expect(Array.from(m.indices)).toEqual([0, 1, 2, 0, 2, 3, 0, 3, 4, 2, 3, 4]);
  });

  it('parses number forms exactly (exponents, signs, long mantissas)', () => {
    const vals = ['1e-3', '-2.5E+2', '+0.125', '.5', '5.', '0.1234567890123456789', '1e25', '-0', '123456789012345678'];
    const text = `v ${vals.slice(0, 3).join(' ')}\nv ${vals.slice(3, 6).join(' ')}\nv ${vals.slice(6, 9).join(' ')}\n` +
      'v 0 0 0\nv 1e26 0 0\nv 0 1e26 0\nf 4 5 6\n';
    const m = parseObj(text, 'n.obj');
    expect(Array.from(m.positions.subarray(0, 9))).toEqual(vals.map(Number));
    expect(Object.is(m.positions[7], -0)).toBe(true);
  });

  it('makes one piece per o/g group, o taking precedence over g', () => {
    const text = `${square}v 2 0 0\nv 3 0 0\nv 3 1 0\ng front\nf 1 2 3\nf 1 3 4\ng back\nf 5 6 7\n`;
    const m = parseObj(text, 'g.obj');
    expect(m.pieces).toEqual([
      { name: 'front', firstTriangle: 0, triangleCount: 2 },
      { name: 'back', firstTriangle: 2, triangleCount: 1 },
    ]);
    const withO = parseObj(`${square}v 2 0 0\no A\ng m1\nf 1 2 3\ng m2\nf 1 3 4\no B\nf 2 5 3\n`, 'o.obj');
    expect(withO.pieces?.map((p) => [p.name, p.triangleCount])).toEqual([['A', 2], ['B', 1]]);
    expect(parseObj(`${square}g only\nf 1 2 3\n`, 'one.obj').pieces).toBeUndefined();
  });

  it('round trip through writeObj keeps vertex order, values and faces', () => {
    const n = 200;
    const positions = new Float64Array(3 * n);
    for (let i = 0; i < positions.length; i++) positions[i] = Math.sin(i * 12.9898) * 1.7 + i * 1e-7;
    const indices = new Uint32Array(3 * (n - 2));
    for (let t = 0; t < n - 2; t++) indices.set([t, t + 1, t + 2], 3 * t);
    const mesh: MeshData = { positions, indices, pieces: [{ name: 'a', firstTriangle: 0, triangleCount: 50 }, { name: 'b', firstTriangle: 50, triangleCount: n - 52 }] };
    const text = writeObj(mesh, 'garment-fit test\nsecond line');
    expect(text.startsWith('# garment-fit test\n# second line\n')).toBe(true);
    const back = parseObj(text, 'rt.obj');
    expect(back.positions).toEqual(positions); // exact: shortest round-trip formatting
    expect(back.indices).toEqual(indices);
    expect(back.pieces).toEqual(mesh.pieces);
    const rounded = parseObj(writeObj(mesh, '', { precision: 6 }), 'rt6.obj');
    for (let i = 0; i < positions.length; i++) expect(Math.abs(rounded.positions[i] - positions[i])).toBeLessThanOrEqual(5e-7);
  });

  it('replaceObjPositions keeps the original polygons and groups, drops normals', () => {
    const text = `# head\n${square}vn 0 0 1\ng quad\nf 1//1 2//1 3//1 4//1\nf 1/1/1 2/1/1 3/1/1\n`;
    const moved = new Float64Array([0, 0, 1, 2, 0, 1, 2, 2, 1, 0, 2, 1]);
    const out = replaceObjPositions(text, 'q.obj', moved);
    expect(out).toContain('f 1 2 3 4\n');
    expect(out).toContain('f 1/1 2/1 3/1\n');
    expect(out).not.toContain('vn');
    expect(out).toContain('# head\n');
    expect(Array.from(parseObj(out, 'q2.obj').positions)).toEqual(Array.from(moved));
    expectInputError(() => replaceObjPositions(text, 'q.obj', moved.subarray(0, 9)), /q\.obj/, /more vertices/);
  });

  it('accepts bytes and a BOM, and face references to vertices defined later', () => {
    const bytes = new TextEncoder().encode('\ufeff' + 'f 1 2 3\n' + 'v 0 0 0\nv 1 0 0\nv 0 1 0\n');
    expect(parseObj(bytes, 'late.obj').indices.length).toBe(3);
    expect(parseObj(bytes.buffer as ArrayBuffer, 'late.obj').positions.length).toBe(9);
  });

  it('reports each kind of bad input with file and line', () => {
    expectInputError(() => parseObj('', 'e.obj'), /e\.obj is empty/);
    expectInputError(() => parseObj(' \n\n\t\n', 'e.obj'), /empty/);
    expectInputError(() => parseObj('# only a comment\nf 1 2 3\n', 'nv.obj'), /no vertices/);
    expectInputError(() => parseObj(square, 'nf.obj'), /no faces/);
    expectInputError(() => parseObj('v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n', 'nan.obj'), /line 2/, /not a finite number/);
    expectInputError(() => parseObj('v 0 0 0\nv 1 0 0\nv 0 Infinity 0\nf 1 2 3\n', 'inf.obj'), /line 3/, /not a finite/);
    expectInputError(() => parseObj('v 0 0 0\nv 1 0 0\nv 0 1e999 0\nf 1 2 3\n', 'big.obj'), /line 3/, /not a finite/);
    expectInputError(() => parseObj('v 0 0 0\nv 1 0 0\nv 0 1.2.3 0\nf 1 2 3\n', 'm.obj'), /line 3/, /malformed number '1\.2\.3'/);
    expectInputError(() => parseObj('v 0 0 0\nv 1 0 0\nv 0 abc 0\nf 1 2 3\n', 'm.obj'), /malformed number 'abc'/);
    expectInputError(() => parseObj('v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n', 'c.obj'), /line 1/, /3 coordinates/);
    expectInputError(() => parseObj(`${square}f 1 2 5\n`, 'r.obj'), /line 5/, /face index 5 is out of range/, /4 vertices/);
    expectInputError(() => parseObj(`${square}f 1 2 3\nf 0 1 2\n`, 'z.obj'), /line 6/, /index 0/);
    expectInputError(() => parseObj(`${square}f -5 -1 -2\n`, 'neg.obj'), /line 5/, /before the first vertex/);
    expectInputError(() => parseObj(`${square}f 1 2x 3\n`, 'x.obj'), /line 5/, /malformed face index '2x'/);
    expectInputError(() => parseObj(`${square}f 1 2\n`, 'two.obj'), /line 5/, /at least 3/);
    expectInputError(() => parseObj(`${square}f 1 1 2\nf 1 2 2\n`, 'flat.obj'), /flat\.obj/, /all 2 faces have zero area/);
    expectInputError(() => parseObj('v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n', 'line.obj'), /zero area/);
  });

  it('allows some zero-area faces', () => {
    expect(parseObj(`${square}f 1 2 3\nf 1 1 2\n`, 'ok.obj').indices.length).toBe(6);
  });

  it('refuses more than MAX_VERTICES vertices before parsing them, with the count', () => {
    const over = MAX_VERTICES + 5;
    const text = 'v 0 0 0\n'.repeat(over) + 'f 1 2 3\n';
    const t0 = performance.now();
    expectInputError(() => parseObj(text, 'huge.obj'), new RegExp(`${over} vertices`), new RegExp(`${MAX_VERTICES}`));
    expect(performance.now() - t0).toBeLessThan(5000);
  });

  it('parses a 100k-vertex file quickly', () => {
    const n = 100_000;
    const parts: string[] = [];
    for (let i = 0; i < n; i++) parts.push(`v ${(i % 1000) * 0.001} ${Math.floor(i / 1000) * 0.001} ${(i % 7) * 0.0001}\n`);
    for (let i = 0; i + 2 < n; i += 3) parts.push(`f ${i + 1} ${i + 2} ${i + 3}\n`);
    const bytes = new TextEncoder().encode(parts.join(''));
    const t0 = performance.now();
    const m = parseObj(bytes, 'big.obj');
    const ms = performance.now() - t0;
    expect(m.positions.length).toBe(3 * n);
    expect(m.positions[3 * 1234 + 1]).toBe(0.001);
    expect(ms).toBeLessThan(1500); // ~60 ms on an idle core; generous for loaded CI machines
  });
});

const skelDoc = (joints: unknown[], units?: string) => JSON.stringify(units === undefined ? { joints } : { units, joints });
const J = (name: string, parent: number, position: number[], extra: Record<string, unknown> = {}) => ({ name, parent, position, ...extra });

describe('skeleton JSON', () => {
  it('reads joints, fills tails from children, converts units', () => {
    const text = skelDoc([
      J('root', -1, [0, 100, 0]),
      J('spine', 0, [0, 120, 0]),
      J('neck', 1, [0, 150, 0]),
      J('arm.L', 1, [20, 140, 0]),
      J('hand.L', 3, [50, 140, 0], { tail: [60, 140, 0] }),
      J('head', 2, [0, 160, 0]),
    ], 'cm');
    const s = parseSkeletonJson(text, 's.json');
    expect(s.names).toEqual(['root', 'spine', 'neck', 'arm.L', 'hand.L', 'head']);
    expect(Array.from(s.parents)).toEqual([-1, 0, 1, 1, 3, 2]);
    expect(s.heads[1]).toBeCloseTo(1.0, 12);
    const tail = (j: number) => Array.from(s.tails.subarray(3 * j, 3 * j + 3)).map((x) => Math.round(x * 1e9) / 1e9);
    expect(tail(0)).toEqual([0, 1.2, 0]); // single child
    expect(tail(1)).toEqual([0, 1.5, 0]); // two children: the one continuing the spine upwards
    expect(tail(4)).toEqual([0.6, 1.4, 0]); // given
    expect(tail(5)).toEqual([0, 1.7, 0]); // leaf: parent direction and length
    expect(s.rotations).toBeUndefined();
  });

  it('keeps rotations (normalized) and round-trips through skeletonToJson', () => {
    const text = skelDoc([J('a', -1, [0, 1, 0], { rotation: [0, 0, 0, 2] }), J('b', 0, [0, 2, 0], { tail: [0, 3, 0], rotation: [0, 0.6, 0, 0.8] })], 'm');
    const s = parseSkeletonJson(text, 'r.json');
    expect(Array.from(s.rotations!)).toEqual([0, 0, 0, 1, 0, 0.6, 0, 0.8]);
    const back = parseSkeletonJson(skeletonToJson(s, { pose: 'x' }), 'back.json');
    const { tailFrom, ...given } = s; // every tail is written, so read back as given
    expect(Array.from(tailFrom!)).toEqual([1, -1]);
    expect(back).toEqual(given);
    expect(JSON.parse(skeletonToJson(s, { pose: 'x' })).pose).toBe('x');
  });

  it('reports each kind of bad skeleton', () => {
    expectInputError(() => parseSkeletonJson('{"joints": [', 'bad.json'), /bad\.json is not valid JSON/);
    expectInputError(() => parseSkeletonJson('[1,2]', 'arr.json'), /"joints"/);
    expectInputError(() => parseSkeletonJson('{"units":"m"}', 'nj.json'), /no "joints" array/);
    expectInputError(() => parseSkeletonJson('{"joints": []}', 'e.json'), /empty/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0, 0])], 'ft'), 'u.json'), /units "ft"/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0, 0]), J('b', 5, [0, 1, 0])]), 'p.json'), /joint 1 'b'/, /parent 5 is out of range/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -2, [0, 0, 0])]), 'p.json'), /out of range/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', 0, [0, 0, 0])]), 'p.json'), /its own parent/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0, 0]), J('b', 2, [0, 1, 0]), J('c', 1, [0, 2, 0])]), 'cyc.json'), /cycle/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', 1, [0, 0, 0]), J('b', -1, [0, 1, 0])]), 'ord.json'), /comes after it/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0, 0]), J('a', 0, [0, 1, 0])]), 'dup.json'), /joints 0 and 1 are both named 'a'/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0])]), 'pos.json'), /"position"/);
    expectInputError(() => parseSkeletonJson('{"joints":[{"name":"a","parent":-1,"position":[0,1e999,0]}]}', 'inf.json'), /non-finite/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0, 0], { tail: [0, 'x', 0] })]), 't.json'), /"tail"/);
    expectInputError(() => parseSkeletonJson(skelDoc([{ parent: -1, position: [0, 0, 0] }]), 'n.json'), /no "name"/);
    expectInputError(() => parseSkeletonJson(skelDoc([J('a', -1, [0, 0, 0], { rotation: [0, 0, 0, 0] })]), 'q.json'), /zero quaternion/);
  });

  it('matchSkeletons compares joint count, names and parents', () => {
    const a = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 0]), J('x', 0, [0, 1, 0]), J('y', 0, [1, 0, 0])]), 'a');
    const b = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 1]), J('x', 0, [0, 2, 0]), J('y', 0, [2, 0, 0])]), 'b');
    expect(() => matchSkeletons(a, b)).not.toThrow();
    const fewer = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 0])]), 'c');
    expectInputError(() => matchSkeletons(a, fewer), /garment skeleton has 3 joints, body skeleton has 1/);
    const renamed = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 0]), J('x', 0, [0, 1, 0]), J('z', 0, [1, 0, 0])]), 'd');
    expectInputError(() => matchSkeletons(a, renamed), /joint 2 is 'y' in the garment skeleton but 'z' in the body's/);
    const reparented = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 0]), J('x', 0, [0, 1, 0]), J('y', 1, [1, 0, 0])]), 'e');
    expectInputError(() => matchSkeletons(a, reparented), /joint 2 'y' has parent 'root'/);
  });

  it('matchSkeletons finds a tail one side had to guess the same way on the other', () => {
    // A glTF skin has no tails: its leaf bone continues the parent. A given tail that points
    // elsewhere would turn the bone by the difference, so the garment's is found the same way.
    const guessed = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 0]), J('spine', 0, [0, 1, 0]), J('breast', 1, [0, 1.2, 0])]), 'body');
    expect(Array.from(guessed.tailFrom!)).toEqual([1, 2, TAIL_CONTINUES_PARENT]);
    const given = parseSkeletonJson(skelDoc([J('root', -1, [0, 0, 0], { tail: [0, 1, 0] }), J('spine', 0, [0, 1, 0], { tail: [0, 1.2, 0] }),
      J('breast', 1, [0, 1.2, 0], { tail: [0, 1.2, 0.3] })]), 'garment');
    expect(given.tailFrom).toBeUndefined();
    const m = matchSkeletons(given, guessed);
    expect(m.body).toBe(guessed);
    expect(Array.from(m.garment.tails)).toEqual([0, 1, 0, 0, 1.2, 0, 0, 1.4, 0]);
    expect(given.tails[8]).toBe(0.3); // the input is left as it was
    // The other way round: the body's given tail is found by the garment's rule.
    const back = matchSkeletons(guessed, given);
    expect(back.garment).toBe(guessed);
    expect(Array.from(back.body.tails.subarray(6))).toEqual([0, 1.4, 0]);
    // Both given: nothing changes.
    expect(matchSkeletons(given, given).garment).toBe(given);
  });
});

/** A box-shaped stand-in for a body: height h along Y. */
function box(h: number, w = h / 4): MeshData {
  const p: number[] = [];
  for (const x of [0, w]) for (const y of [0, h]) for (const z of [0, w / 2]) p.push(x, y, z);
  return { positions: Float64Array.from(p), indices: Uint32Array.from([0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1]) };
}

describe('restPose', () => {
  // An arm along +X bent 90 degrees about +Z at the elbow, as a posed skeleton JSON says it.
  const posed = (rotation?: number[]) => parseSkeletonJson(JSON.stringify({ joints: [
    { name: 'upperarm', parent: -1, position: [0, 1, 0], tail: [0.3, 1, 0], rotation: [0, 0, 0, 1] },
    { name: 'forearm', parent: 0, position: [0.3, 1, 0], tail: [0.3, 1.3, 0], ...(rotation ? { rotation } : {}) },
  ] }), 'arm.json');

  it('turns each bone back by its rotation and keeps joints where their parents hold them', () => {
    const rest = restPose(posed([0, 0, Math.SQRT1_2, Math.SQRT1_2]))!;
    const expected = [0, 1, 0, 0.3, 1, 0];
    expected.forEach((v, i) => expect(rest.heads[i]).toBeCloseTo(v, 12));
    [0.3, 1, 0, 0.6, 1, 0].forEach((v, i) => expect(rest.tails[i]).toBeCloseTo(v, 12));
  });

  it('is null for a skeleton at rest or without rotations', () => {
    expect(restPose(posed())).toBeNull();
    expect(restPose(posed([0, 0, 0, 1]))).toBeNull();
  });
});

describe('detectUnits', () => {
  it('detects metres, centimetres, millimetres and decimetres of a body', () => {
    const m = detectUnits(box(1.7), 'body');
    expect(m.units).toBe('m');
    expect(m.scale).toBe(1);
    expect(m.note).toMatch(/body: metres/);
    const cm = detectUnits(box(170), 'body b.obj');
    expect(cm.units).toBe('cm');
    expect(Math.max(...cm.mesh.positions)).toBeCloseTo(1.7, 12);
    expect(cm.note).toMatch(/centimetres/);
    expect(detectUnits(box(1650), 'b').units).toBe('mm');
    expect(detectUnits(box(16.5), 'b').units).toBe('dm');
    expect(detectUnits(box(1.1), 'child').units).toBe('m'); // seated or small: still metres
  });

  it('warns when the body is not +Y up and refuses unclear sizes', () => {
    const lying = box(0.3, 1.7);
    const r = detectUnits(lying, 'body');
    expect(r.units).toBe('m');
    expect(r.warning).toMatch(/along X/);
    expectInputError(() => detectUnits(box(4), 'body'), /cannot tell its units/, /declare/);
    expectInputError(() => detectUnits(box(40), 'body'), /cannot tell/);
  });

  it('sizes a garment against the body and honours declared units', () => {
    expect(detectUnits(box(0.7), 'shirt', { bodyHeight: 1.7 }).units).toBe('m');
    expect(detectUnits(box(70), 'shirt', { bodyHeight: 1.7 }).units).toBe('cm');
    expect(detectUnits(box(700), 'shirt', { bodyHeight: 1.7 }).units).toBe('mm');
    expect(detectUnits(box(7), 'shirt', { bodyHeight: 1.7 }).units).toBe('dm');
    expectInputError(() => detectUnits(box(1e5), 'shirt', { bodyHeight: 1.7 }), /shirt: cannot tell/);
    const d = detectUnits(box(1.7), 'b', { declared: 'cm' });
    expect(d.scale).toBe(0.01);
    expect(d.note).toMatch(/declared/);
  });

  it('converts a body with the skeleton and bind pose of its file, one rule for every caller', () => {
    const skeleton = { names: ['root', 'top'], parents: Int32Array.from([-1, 0]), heads: Float64Array.from([0, 90, 0, 0, 150, 0]), tails: Float64Array.from([0, 150, 0, 0, 165, 0]) };
    const bindPose = { positions: box(170).positions, heads: skeleton.heads, tails: skeleton.tails };
    const cm = bodyInMetres({ mesh: box(170), skeleton, bindPose }, 'body b.glb');
    expect(cm.units.units).toBe('cm');
    expect(Array.from(cm.skeleton!.heads)).toEqual([0, 0.9, 0, 0, 1.5, 0]);
    [0, 1.5, 0, 0, 1.65, 0].forEach((v, i) => expect(cm.skeleton!.tails[i]).toBeCloseTo(v, 12));
    expect(Math.max(...cm.bindPose!.positions)).toBeCloseTo(1.7, 12);
    expect(Array.from(skeleton.heads)).toEqual([0, 90, 0, 0, 150, 0]); // the input is left as it was
    // A body in metres comes back as given (the same objects).
    const m = bodyInMetres({ mesh: box(1.7), skeleton }, 'body');
    expect(m.skeleton).toBe(skeleton);
    expect(m.units.scale).toBe(1);
    expect(garmentInMetres(box(70), 'shirt', cm.mesh).units).toBe('cm');
    expect(Array.from(positionsInUnits(scaledPositions(Float64Array.from([1.25, -3]), 0.01), 0.01))).toEqual([1.25, -3]);
  });
});

describe('checkMesh', () => {
  it('counts boundary, non-manifold, flipped and unused elements', () => {
    // Three triangles on edge 0-1 (non-manifold); a pair traversing edge 1-6 the same way (flipped).
    const positions = Float64Array.from([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 5, 5, 5, 2, 0, 0, 2, 1, 0, 2, -1, 0]);
    const indices = Uint32Array.from([0, 1, 2, 1, 0, 3, 0, 1, 4, 1, 6, 7, 1, 6, 8]);
    const r = checkMesh({ positions, indices }, 'm');
    expect(r.nonManifoldEdges).toBe(1);
    expect(r.unreferencedVertices).toBe(1);
    expect(r.inconsistentEdges).toBe(1);
    expect(r.warnings.some((w) => /flipped/.test(w))).toBe(true);
    expect(r.warnings.some((w) => /non-manifold/.test(w))).toBe(true);
    const clean = checkMesh(parseObj(`${square}f 1 2 3\nf 1 3 4\n`, 'q'), 'q');
    expect(clean.warnings).toEqual([]);
    expect(clean.boundaryEdges).toBe(4);
  });

  it('throws for fatal problems', () => {
    const good = box(1);
    expectInputError(() => checkMesh({ positions: new Float64Array(0), indices: new Uint32Array(0) }, 'body'), /body has no vertices/);
    expectInputError(() => checkMesh({ positions: good.positions, indices: new Uint32Array(0) }, 'body'), /no faces/);
    const nan = Float64Array.from(good.positions); nan[4] = NaN;
    expectInputError(() => checkMesh({ positions: nan, indices: good.indices }, 'body'), /vertex 1 has a non-finite coordinate/);
    const oob = Uint32Array.from(good.indices); oob[5] = 99;
    expectInputError(() => checkMesh({ positions: good.positions, indices: oob }, 'garment'), /triangle 1 uses vertex 99/);
    expectInputError(() => checkMesh({ positions: good.positions, indices: Uint32Array.from([0, 0, 1]) }, 'g'), /zero area/);
    expectInputError(() => checkMesh(good, 'g', { maxVertices: 4 }), /8 vertices, more than the limit of 4/);
    const degenerate = checkMesh({ positions: good.positions, indices: Uint32Array.from([...good.indices, 0, 0, 1]) }, 'g');
    expect(degenerate.degenerateTriangles).toBe(1);
  });
});

describe('readMesh', () => {
  it('dispatches on the extension and refuses unknown formats', () => {
    expect(readMesh('a.OBJ', `${square}f 1 2 3\n`).format).toBe('obj');
    expectInputError(() => readMesh('a.ply', 'ply'), /unsupported mesh format '\.ply'/);
  });
});
