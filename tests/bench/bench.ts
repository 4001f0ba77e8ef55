// npm run bench: times each stage of the fit in WASM under Node, median of several runs, on
// procedural cases the size of the paper's Table 1 (garments of 2.0k-4.4k vertices on bodies of
// 7k-26k), plus the named real cases of ../shared/data when it is present, and the re-solve
// after an edit (a region, a first girth target, that target edited again), the skin weights of a
// rigged export, the demo's joint drag (the app's slowest edit), and the drape after the fit
// (BENCH_ONLY=drape for that table alone, with Blender's cloth beside it where Blender is
// installed; BENCH_ONLY=body for the body from measurements;
// BENCH_ONLY=skeleton for the garment's own skeleton found automatically; BENCH_ONLY=fit for the
// fit and edit tables alone).
// BENCH_OPTIONS=name=value,... sets core options on every fit of the tables (e.g.
// resolve_edge_contacts=1: the one-fit paths' setting, lib/fit_meshes.ts; the default is the app's).
// The native numbers come from build/native/bench_native.
// `--json FILE` also writes the edit latencies for programs (issue 21): {"wasm": {case key:
// {full_fit_ms, region_resolve_ms, first_girth_ms, girth_edit_ms}}, "joint_drag_ms",
// "joint_drag_preview_ms", "joint_release_after_preview_ms"} (medians; the shared cases are
// left out where ../shared/data is absent).
import { existsSync, readFileSync, writeFileSync } from 'node:fs';
import { makeBodyWith } from '../../web/src/body_model/make_body';
import { loadBodyModel } from '../../web/src/body_model/node';
import { MEASUREMENT_SETS } from '../unit/body_measurement_sets';
import { join } from 'node:path';
import { loadCoreNode } from '../../web/src/core/node';
import type { FitSession, GarmentFitCore } from '../../web/src/core/core';
import { makeDemoDress } from '../../web/src/demo/dress';
import { readGltf } from '../../web/src/io/gltf';
import { parseObj } from '../../web/src/io/obj';
import { parseSkeletonJson } from '../../web/src/io/skeleton';
import type { MeshData, SkeletonData } from '../../web/src/io/types';
import { cylinderGarment, line, tube } from '../wasm/fixtures';
import { blenderCloth, blenderVersion } from './blender_cloth';

const RUNS = Number(process.env.BENCH_RUNS ?? 5);
const BLENDER_FRAMES = Number(process.env.BENCH_BLENDER_FRAMES ?? 48);
const DRAPE_STEP_S = 1 / 30;   // DrapeOptions::time_step_s (drape.h)
const DATA = new URL('../../../shared/data/', import.meta.url).pathname;

interface Case {
  name: string;
  /** The case's key in --json output. */
  key: string;
  body: MeshData;
  skeleton: SkeletonData;
  garment: MeshData;
  garmentSkeleton?: SkeletonData;
}

// A torso of about `vertices` vertices, bent forward at the middle joint by the body skeleton.
function proceduralCase(garmentVertices: number, bodyVertices: number): Case {
  const segB = Math.round(Math.sqrt(bodyVertices / 2)), ringsB = Math.round(bodyVertices / segB);
  const body = tube({ points: line([0, 0, 0], [0, 1.2, 0], ringsB), radius: (i) => 0.15 + 0.02 * Math.sin(i / 7) }, segB, true);
  const segG = Math.round(Math.sqrt(garmentVertices / 1.2)), ringsG = Math.round(garmentVertices / segG);
  const garment = cylinderGarment((y, a) => 0.17 + 0.01 * Math.sin(6 * a) * Math.max(0, 0.5 - y), 0.2, 1.0, ringsG, segG);
  const sk = (bend: number): SkeletonData => {
    const mid = [0, 0.6, 0], top = [0, 0.6 + 0.55 * Math.cos(bend), 0.55 * Math.sin(bend)];
    return { names: ['spine01', 'spine02'], parents: Int32Array.from([-1, 0]), heads: Float64Array.from([0, 0.05, 0, ...mid]), tails: Float64Array.from([...mid, ...top]) };
  };
  return { name: `procedural G${(garmentVertices / 1000).toFixed(1)}k / H${Math.round(bodyVertices / 1000)}k`, key: `g${(garmentVertices / 1000).toFixed(1)}k_h${Math.round(bodyVertices / 1000)}k`, body, skeleton: sk(0), garment, garmentSkeleton: sk(0.05) };
}

// The procedural body's loading region for the drape: a band under the top (its skeleton has
// no landmarks for the default regions).
function bandRegions(body: MeshData): Float64Array {
  const t = new Float64Array(body.positions.length / 3);
  for (let i = 0; i < t.length; i++) t[i] = Math.max(0, 1 - Math.abs(body.positions[3 * i + 1] - 0.95) / 0.06);
  return t;
}

function dataCase(garment: string, body: string): Case | undefined {
  if (!existsSync(join(DATA, `bodies/${body}.obj`))) return undefined;
  const skeleton = parseSkeletonJson(readFileSync(join(DATA, `bodies/${body}.skeleton.json`), 'utf8'), body);
  return {
    name: `${garment} on ${body}`,
    key: `${garment.replace(/^outfit_shirt_jeans_/, '')}@${body}`,
    body: parseObj(readFileSync(join(DATA, `bodies/${body}.obj`)), body),
    skeleton,
    garment: parseObj(readFileSync(join(DATA, `garments/${garment}.obj`)), garment),
    garmentSkeleton: parseSkeletonJson(readFileSync(join(DATA, 'bodies/base.skeleton.json'), 'utf8'), 'base'),
  };
}

// BENCH_CLOCK=cpu: the edits and the full fit in this process's CPU time instead of wall time
// (on a machine shared with other work, wall time measures the others too).
const CPU_CLOCK = process.env.BENCH_CLOCK === 'cpu';
const now = () => (CPU_CLOCK ? (({ user, system }) => (user + system) / 1000)(process.cpuUsage()) : performance.now());
const median = (xs: number[]) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
const jsonIndex = process.argv.indexOf('--json');
const jsonFile = jsonIndex >= 0 ? process.argv[jsonIndex + 1] : undefined;
if (jsonIndex >= 0 && !jsonFile) throw new Error('--json needs a file name');
const jsonOut: { wasm: Record<string, Record<string, number | null>>; joint_drag_ms?: number; joint_drag_preview_ms?: number; joint_release_after_preview_ms?: number } = { wasm: {} };

// Skin weights for a body without any (the bench's bodies are OBJs): each vertex wholly on its
// nearest bone. Enough to time the transfer, whose cost is the vertices and the joints in use.
function nearestBoneWeights(body: MeshData, s: SkeletonData): { joints: Uint16Array; weights: Float32Array } {
  const n = body.positions.length / 3, nj = s.names.length;
  const joints = new Uint16Array(4 * n), weights = new Float32Array(4 * n);
  for (let v = 0; v < n; v++) {
    const p = [body.positions[3 * v], body.positions[3 * v + 1], body.positions[3 * v + 2]];
    let best = Infinity;
    for (let j = 0; j < nj; j++) {
      const a = [s.heads[3 * j], s.heads[3 * j + 1], s.heads[3 * j + 2]], d = [s.tails[3 * j] - a[0], s.tails[3 * j + 1] - a[1], s.tails[3 * j + 2] - a[2]];
      const dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      const t = dd > 0 ? Math.min(1, Math.max(0, ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / dd)) : 0;
      const e = Math.hypot(p[0] - a[0] - t * d[0], p[1] - a[1] - t * d[1], p[2] - a[2] - t * d[2]);
      if (e < best) best = e, joints[4 * v] = j;
    }
    weights[4 * v] = 1;
  }
  return { joints, weights };
}

const BENCH_OPTIONS = (process.env.BENCH_OPTIONS ?? '').split(',').filter(Boolean).map((o) => {
  const [name, value] = o.split('=');
  if (!name || !Number.isFinite(Number(value))) throw new Error(`BENCH_OPTIONS: '${o}' is not name=number`);
  return [name, Number(value)] as const;
});

function fresh(core: GarmentFitCore, c: Case): FitSession {
  const s = core.createSession();
  for (const [name, value] of BENCH_OPTIONS) s.setOption(name, value);
  s.setBody(c.body);
  s.setBodySkeleton(c.skeleton);
  s.setGarment(c.garment);
  if (c.garmentSkeleton) s.setGarmentSkeleton(c.garmentSkeleton.heads, c.garmentSkeleton.tails);
  return s;
}

async function main() {
  const core = await loadCoreNode();
  // BENCH_CASES=key,...: only these cases (keys as in --json, e.g. g4.4k_h26k,suit_jacket@base_25k).
  const only = (process.env.BENCH_CASES ?? '').split(',').filter(Boolean);
  const cases: Case[] = [
    proceduralCase(2000, 7000), proceduralCase(3000, 13000), proceduralCase(4400, 26000),
    ...[dataCase('tshirt', 'base'), dataCase('suit_jacket', 'base_25k'), dataCase('outfit_shirt_jeans_onepiece', 'base_walk')].filter((c): c is Case => !!c),
  ].filter((c) => only.length === 0 || only.includes(c.key));
  if (cases.length === 0) throw new Error(`BENCH_CASES: no case is named ${only.join(', ')}`);
  // BENCH_ONLY=drape: the drape table alone.
  if (process.env.BENCH_ONLY === 'drape') return benchDrape(core, cases);
  // BENCH_ONLY=body: the body from measurements alone.
  if (process.env.BENCH_ONLY === 'body') return benchMakeBody();
  // BENCH_ONLY=skeleton: the automatic garment skeleton alone.
  if (process.env.BENCH_ONLY === 'skeleton') return benchGarmentSkeleton(core);
  const stageKeys = ['tet_volume', 'align_precompute', 'align_solve', 'body_bvh', 'regions', 'adjust_precompute', 'adjust', 'metrics', 'total'];
  console.log(`WASM under Node ${process.version}, median of ${RUNS} runs (ms)\n`);
  console.log(`| case | garment v | body v | tet v | ${stageKeys.join(' | ')} | align total | re-solve region | re-solve girth | girth edited again |`);
  console.log(`|---|---|---|---|${stageKeys.map(() => '---').join('|')}|---|---|---|---|`);
  // Warm up the engine once (the first call is slower).
  fresh(core, cases[0]).run('metrics');
  const splits: string[] = [], skins: string[] = [];
  for (const c of cases) {
    const t: Record<string, number[]> = {};
    const alignTotals: number[] = [], regionEdits: number[] = [], girthEdits: number[] = [], girthAgain: number[] = [], skinTimes: number[] = [];
    const bodyWeights = nearestBoneWeights(c.body, c.skeleton);
    const regionSplit: Record<string, number[]> = {}, girthSplit: Record<string, number[]> = {};
    let counts: Record<string, number> = {};
    for (let r = 0; r < RUNS; r++) {
      const sa = fresh(core, c);
      sa.run('align');
      alignTotals.push(sa.report().timings_ms.total);
      sa.dispose();
      const s = fresh(core, c);
      const fitStart = now();
      s.run('metrics');
      const fitTime = now() - fitStart;
      const rep = s.report();
      counts = rep.counts;
      for (const k of stageKeys) (t[k] ??= []).push((CPU_CLOCK && k === 'total' ? fitTime : rep.timings_ms[k]) ?? 0);
      // A rigged export's skin weights, after the fit.
      const t1 = now();
      s.skinWeights(bodyWeights);
      skinTimes.push(now() - t1);
      // Edits: a painted region (new t values), then a girth target, each re-solved.
      const regions = s.regions();
      for (let i = 0; i < regions.length; i += 7) regions[i] = Math.min(1, regions[i] + 0.2);
      let t0 = now();
      s.setRegions(regions);
      s.run('adjust');
      regionEdits.push(now() - t0);
      const edit = s.report();
      for (const k of ['adjust_detect', 'adjust_edge', 'adjust_solve']) (regionSplit[k] ??= []).push(edit.timings_ms[k] ?? 0);
      (regionSplit.iterations ??= []).push(edit.counts.penetration_iterations ?? 0);
      const box = bbox(c.garment.positions);
      t0 = now();
      s.setGirths([{ plane: { point: [box.cx, box.y0 + 0.6 * (box.y1 - box.y0), box.cz], normal: [0, 1, 0] }, kind: 'ease', value_m: 0.04 }]);
      try {
        s.run('adjust');
        girthEdits.push(now() - t0);
        const g = s.report();
        for (const k of ['ease_detect', 'ease_edge', 'ease_solve', 'ease']) (girthSplit[k] ??= []).push(g.timings_ms[k] ?? 0);
        (girthSplit.iterations ??= []).push(g.counts.penetration_iterations ?? 0);
        // The same girth's target edited again (the app's drag of a girth's ease or points).
        t0 = now();
        s.setGirths([{ plane: { point: [box.cx, box.y0 + 0.6 * (box.y1 - box.y0), box.cz], normal: [0, 1, 0] }, kind: 'ease', value_m: 0.05 }]);
        s.run('adjust');
        girthAgain.push(now() - t0);
      } catch {
        girthEdits.push(NaN);
        girthAgain.push(NaN);
      }
      s.dispose();
    }
    const f = (x: number) => (Number.isFinite(x) ? x.toFixed(1) : '—');
    skins.push(`| ${c.name} | ${new Set(bodyWeights.joints.filter((_, i) => i % 4 === 0)).size} | ${f(median(skinTimes))} |`);
    splits.push(`| ${c.name} | ${f(median(regionSplit.adjust_detect))} | ${f(median(regionSplit.adjust_edge))} | ${f(median(regionSplit.adjust_solve))} | ${median(regionSplit.iterations)} | ` +
      `${f(median(girthSplit.ease ?? [NaN]))} | ${f(median(girthSplit.ease_detect ?? [NaN]))} | ${f(median(girthSplit.ease_edge ?? [NaN]))} | ${f(median(girthSplit.ease_solve ?? [NaN]))} | ${median(girthSplit.iterations ?? [NaN])} |`);
    const finite = (x: number) => (Number.isFinite(x) ? x : null);
    jsonOut.wasm[c.key] = { full_fit_ms: finite(median(t.total)), region_resolve_ms: finite(median(regionEdits)), first_girth_ms: finite(median(girthEdits)), girth_edit_ms: finite(median(girthAgain)) };
    console.log(`| ${c.name} | ${c.garment.positions.length / 3} | ${c.body.positions.length / 3} | ${counts.tet_vertices} | ${stageKeys.map((k) => f(median(t[k]))).join(' | ')} | ${f(median(alignTotals))} | ${f(median(regionEdits))} | ${f(median(girthEdits))} | ${f(median(girthAgain))} |`);
  }
  console.log('\nre-solves after an edit, their parts (ms; median)\n');
  console.log('| case | region: penetration tests | of them edge contact | solves | iterations | girth: ease pass | penetration tests | of them edge contact | solves | iterations |\n|---|---|---|---|---|---|---|---|---|---|');
  for (const line of splits) console.log(line);
  console.log('\nrigged export: skin weights of the fitted garment from the body\'s (ms; median)\n');
  console.log('| case | body joints weighted | skin weights |\n|---|---|---|');
  for (const line of skins) console.log(line);
  if (only.length === 0 || only.includes('drag')) {   // BENCH_CASES=...,drag: the joint drag too
    jsonOut.joint_drag_ms = benchJointDrag(core);
    Object.assign(jsonOut, benchJointDragPreview(core));
  }
  if (jsonFile) writeFileSync(jsonFile, JSON.stringify(jsonOut, null, 1) + '\n');
  // BENCH_ONLY=fit: the fit and edit tables alone (no drape, no body from measurements).
  if (process.env.BENCH_ONLY === 'fit') return;
  benchDrape(core, cases);
  benchMakeBody();
}

// The drape after the fit (drape.h): the 4.4k-vertex procedural garment on the 26k-vertex body,
// carried by a band of the body under its top (the procedural skeleton has no landmarks for
// default regions), and the named real cases with their default regions. One run each (a drape
// is seconds, not milliseconds): steps to rest, time, the slowest step, crossings, and the frames
// per second the app's live drape would get from the core (positions read after every 40 ms).
function benchDrape(core: GarmentFitCore, cases: Case[]): void {
  const version = blenderVersion();
  const beside: string[] = [];
  console.log('\ndrape after the fit (one run each; ms)\n');
  console.log('| case | steps | at rest | drape ms | ms per step | precompute ms | slowest step ms | solve / contact / body edges / self guard ms | residual speed m/s | body crossings before → after | new self-crossings before → after | live frames/s |');
  console.log('|---|---|---|---|---|---|---|---|---|---|---|---|');
  for (const c of cases.filter((k) => k.name.startsWith('procedural G4.4k') || !k.name.startsWith('procedural'))) {
    const s = fresh(core, c);
    if (c.name.startsWith('procedural')) s.setRegions(bandRegions(c.body));
    s.run('adjust');
    // Blender's cloth on the same fitted garment, for the 4.4k case and tshirt on base.
    const theirs = version && (c.name.startsWith('procedural') || c.key === 'tshirt@base') ? blenderCloth(s, c.body, c.garment, BLENDER_FRAMES) : null;
    // Stepped as the app's live drape does (worker/drape_stream.ts): slices of 40 ms, a frame
    // of positions read after each; then kept, as option `drape` would.
    s.drapeStart();
    const t0 = performance.now();
    let frames = 0;
    for (let done = false; !done; frames++) done = s.drapeStep(1000, 40).done;
    const fps = (1000 * frames) / (performance.now() - t0);
    s.drapeFinish();
    s.run('metrics');
    const d = s.report().drape!, m = s.report().metrics!;
    s.dispose();
    const phases = [d.solve_ms, d.contact_ms, d.body_guard_ms, d.self_guard_ms].map((v) => (v ?? 0).toFixed(0)).join(' / ');
    console.log(`| ${c.name} | ${d.steps} | ${d.at_rest ? 'yes' : 'no'} | ${d.ms.toFixed(0)} | ${(d.ms / Math.max(1, d.steps)).toFixed(1)} | ${d.precompute_ms.toFixed(0)} | ${d.max_step_ms.toFixed(1)} | ${phases} | ` +
      `${d.residual_speed_m_s.toFixed(4)} | ${d.body_crossing_edges_before} → ${d.body_crossing_edges_after} | ${d.self_crossing_edges_before} → ${d.self_crossing_edges_after} | ${fps.toFixed(1)} |`);
    if (!theirs) continue;
    const ours = `| ${c.name} | ${d.steps} (${(d.steps * DRAPE_STEP_S).toFixed(1)}) | ${d.at_rest ? 'yes' : 'no'} | ${d.ms.toFixed(0)} | ${d.max_step_ms.toFixed(1)} | ${m.body_crossing_edges} / ${m.self_crossing_edges_new} | `;
    beside.push(typeof theirs === 'string' ? `${ours}${theirs} | | | | | |` : ours +
      `${theirs.frames} (${theirs.simulated_s.toFixed(1)}) | ${theirs.at_rest ? 'yes' : 'no'} | ${theirs.ms.toFixed(0)} | ${theirs.median_frame_ms.toFixed(0)} / ${theirs.max_frame_ms.toFixed(0)} | ` +
      `${theirs.body_crossing_edges} / ${theirs.self_crossing_edges_new} | ${m.flipped_faces_local} / ${theirs.flipped_faces_local} |`);
  }
  // Our drape beside Blender's cloth (blender_cloth.ts). Blender takes seconds a frame here, so
  // it simulates BENCH_BLENDER_FRAMES frames (default 48: 2 s of cloth time; ours steps to rest
  // or its caps).
  if (!version) return console.log('\nBlender beside the drape: `blender` is not installed (apt install blender) — skipped');
  console.log(`\nour drape beside Blender ${version}'s cloth (quality 5, self-collision on, 24 frames/s), same fitted garment, one run each\n`);
  console.log('| case | ours: steps (cloth s) | at rest | ms | max step ms | edges through body / new self | Blender: frames (cloth s) | at rest | ms | median / max frame ms | edges through body / new self | local flips ours / Blender |');
  console.log('|---|---|---|---|---|---|---|---|---|---|---|---|');
  for (const line of beside) console.log(line);
}

// The automatic garment skeleton (FitSession.autoGarmentSkeleton) on garments of 3.8k-8.4k
// vertices, made on the base body, on a heavy body and in an arms-up pose, onto another body.
// Timed after the prepare stage (weld, volume, BVHs), which the fit needs anyway.
function benchGarmentSkeleton(core: GarmentFitCore): void {
  if (!existsSync(join(DATA, 'bodies'))) return console.log('skeleton: ../shared/data is absent — skipped');
  const read = (file: string) => parseObj(readFileSync(join(DATA, file)), file);
  const body = read('bodies/female_average.obj');
  const skeleton = parseSkeletonJson(readFileSync(join(DATA, 'bodies/female_average.skeleton.json'), 'utf8'), 'female_average');
  const garments = ['garments/outfit_worksuit.obj', 'reference/posed/outfit_worksuit__base_arms_up40.obj', 'garments/suit_jacket.obj',
    'reference/suit_jacket__female_heavy.obj', 'garments/outfit_shirt_jeans_onepiece.obj',
    // Seated: the pose is fitted too (its lean and height measured on the body seated).
    'reference/posed/jeans__base_sit.obj', 'reference/posed/overalls__base_sit.obj'];
  console.log(`\nautomatic garment skeleton onto female_average (WASM, ms, median of ${2 * RUNS + 1})\n`);
  console.log('| garment | vertices | ms | covered joints |\n|---|---|---|---|');
  const s = core.createSession();
  s.setBody(body);
  s.setBodySkeleton(skeleton);
  for (const g of garments) {
    const mesh = read(g);
    s.setGarment(mesh);
    s.run('prepare');
    s.autoGarmentSkeleton();  // warm: the body's inside test is built once
    const times: number[] = [];
    let covered = 0;
    for (let k = 0; k < 2 * RUNS + 1; k++) {
      const t0 = performance.now();
      const found = s.autoGarmentSkeleton();
      times.push(performance.now() - t0);
      covered = found.confidence?.filter((c) => c >= 0.5).length ?? 0;
    }
    console.log(`| ${g} | ${mesh.positions.length / 3} | ${median(times).toFixed(1)} | ${covered} |`);
  }
  s.dispose();
}

// The demo (the dress on the average body) fitted, and the joint the drags move (spine03).
function demoDragSession(core: GarmentFitCore) {
  const { mesh, skeleton } = readGltf(new Uint8Array(readFileSync(new URL('../../public/demo/average.glb', import.meta.url))), 'average.glb');
  const dress = makeDemoDress(mesh);
  const s = core.createSession();
  s.setBody(mesh);
  s.setBodySkeleton(skeleton!);
  s.setGarment({ positions: dress.positions, indices: dress.indices });
  const auto = s.autoGarmentSkeleton();
  s.run('adjust');
  const joint = skeleton!.names.indexOf('spine03');
  return { s, auto, joint, dressVertices: dress.positions.length / 3, bodyVertices: mesh.positions.length / 3 };
}

// The app's slowest edit: a dragged garment-skeleton joint on the demo (the dress on the
// average body) is embedded again, aligned and adjusted from cold. spine03 moved 2 cm sideways,
// alternately left and right, as the e2e measurement drags it.
function benchJointDrag(core: GarmentFitCore): number {
  const { s, auto, joint, dressVertices, bodyVertices } = demoDragSession(core);
  const rows: Record<string, number[]> = {};
  for (let k = 0; k < 2 * RUNS + 1; k++) {
    const heads = Float64Array.from(auto.heads);
    heads[3 * joint] += (k % 2 ? -1 : 1) * 0.02;
    const t0 = performance.now();
    s.embedGarmentSkeleton(heads, auto.tails, [0, 0, -1]);
    s.run('adjust');
    const r = s.report();
    (rows.total ??= []).push(performance.now() - t0);
    for (const k2 of ['align_solve', 'adjust_detect', 'adjust_match', 'adjust_solve']) (rows[k2] ??= []).push(r.timings_ms[k2] ?? 0);
    for (const k2 of ['penetration_iterations', 'penetration_factorizations']) (rows[k2] ??= []).push(r.counts[k2] ?? 0);
  }
  s.dispose();
  const keys = Object.keys(rows);
  console.log(`\njoint drag on the demo (${dressVertices}-vertex dress, ${bodyVertices}-vertex body; ms, median of ${2 * RUNS + 1})\n`);
  console.log(`| ${keys.join(' | ')} |\n|${keys.map(() => '---').join('|')}|`);
  console.log(`| ${keys.map((k) => (k.startsWith('penetration') ? String(median(rows[k])) : median(rows[k]).toFixed(1))).join(' | ')} |`);
  return median(rows.total);
}

// The same drag as the app previews it (worker/fit.worker.ts 'preview'): per pointer move the
// dragged skeleton embedded and aligned (the core's part of a preview), then the release, which
// sets the last previewed skeleton again and adjusts (the alignment is kept).
function benchJointDragPreview(core: GarmentFitCore): { joint_drag_preview_ms: number; joint_release_after_preview_ms: number } {
  const { s, auto, joint } = demoDragSession(core);
  const previews: number[] = [], releases: number[] = [];
  for (let k = 0; k < 2 * RUNS + 1; k++) {
    const heads = Float64Array.from(auto.heads);
    for (let m = 1; m <= 3; m++) {
      heads[3 * joint] = auto.heads[3 * joint] + (k % 2 ? -1 : 1) * 0.007 * m;
      const t0 = performance.now();
      s.embedGarmentSkeleton(heads, auto.tails, [0, 0, -1]);
      s.run('align');
      previews.push(performance.now() - t0);
    }
    const t0 = performance.now();
    s.embedGarmentSkeleton(heads, auto.tails, [0, 0, -1]);
    s.run('adjust');
    releases.push(performance.now() - t0);
  }
  s.dispose();
  const r = { joint_drag_preview_ms: median(previews), joint_release_after_preview_ms: median(releases) };
  console.log(`\njoint drag previewed (the core's part: per move embed + align; the release after: adjust): preview ${r.joint_drag_preview_ms.toFixed(1)} ms, release ${r.joint_release_after_preview_ms.toFixed(1)} ms (medians of ${previews.length} and ${releases.length})`);
  return r;
}

// A body made from measurements (web/src/body_model, TypeScript under Node): the model read
// once, then each size-chart set of tests/unit/body_measurement_sets.ts solved and written as a
// rigged GLB; the median and the slowest set.
function benchMakeBody(): void {
  const t0 = performance.now();
  const loaded = loadBodyModel();
  const loadMs = performance.now() - t0;
  for (const set of MEASUREMENT_SETS.slice(0, 3)) makeBodyWith(loaded, set.m); // warm-up
  const solve: number[] = [], total: number[] = [], cpu: number[] = [];
  for (const set of MEASUREMENT_SETS) {
    const c0 = process.cpuUsage();
    const made = makeBodyWith(loaded, set.m);
    const c = process.cpuUsage(c0);
    cpu.push((c.user + c.system) / 1000);
    solve.push(made.report.timings_ms.solve);
    total.push(made.report.timings_ms.total);
  }
  // CPU time too: on a shared machine the wall time of a 100 ms task varies 2-4x.
  console.log(`\nbody from measurements (${MEASUREMENT_SETS.length} size-chart sets; ms)\n`);
  console.log('| model read (once) | solve, median | solve, slowest | solve + GLB, median | solve + GLB, slowest | CPU time, median | CPU time, slowest |\n|---|---|---|---|---|---|---|');
  console.log(`| ${loadMs.toFixed(0)} | ${median(solve).toFixed(0)} | ${Math.max(...solve).toFixed(0)} | ${median(total).toFixed(0)} | ${Math.max(...total).toFixed(0)} | ${median(cpu).toFixed(0)} | ${Math.max(...cpu).toFixed(0)} |`);
}

function bbox(p: Float64Array) {
  let y0 = Infinity, y1 = -Infinity, cx = 0, cz = 0;
  for (let i = 0; i < p.length; i += 3) {
    y0 = Math.min(y0, p[i + 1]);
    y1 = Math.max(y1, p[i + 1]);
    cx += p[i];
    cz += p[i + 2];
  }
  return { y0, y1, cx: cx / (p.length / 3), cz: cz / (p.length / 3) };
}

await main();
