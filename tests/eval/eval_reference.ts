// Garments "made elsewhere" (`npm run eval -- --garment-source reference`): every reference fit
// of ../shared/data is garment g as MakeHuman fitted it onto body b (reference/<g>__<b>.obj, or
// on a posed body: reference/posed/<g>__<pose>.obj). Each is fitted onto other bodies with the
// automatic garment skeleton, and compared with garment g fitted from the base body (its own,
// with the base skeleton). One set per body the garments were made on.
//   --targets a,b    the bodies fitted onto (default female_average,male_muscular,female_short)
//   --sources a,b    the bodies the garments were made on (default: all with references)
//   --skeleton-only  only the automatic skeleton and its joint errors, no fits (fast)
//   --core-dir D     another build of the core: D/garment_fit_core.{mjs,wasm} (e.g. the method
//                    before this one, for a before/after)
// Per set: fits within the eval's bounds (inside and poking <= 0.5%, <= 5 local flips), the
// automatic skeleton's joints against body b's own skeleton for the joints the garment covers
// (its constrained joints), and the mean distance to the fit from the base body.
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { GarmentFitCore } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import { parseObj } from '../../web/src/io/obj';
import type { MeshData, SkeletonData } from '../../web/src/io/types';
import { matchSkeletons, parseSkeletonJson } from '../../web/src/io/skeleton';
import { ONE_FIT_CORE_OPTIONS } from '../../web/src/lib/fit_meshes';

const SHAPES = ['female_average', 'female_heavy', 'female_older', 'female_short', 'male_average', 'male_muscular', 'male_slim_tall'];
const POSES = ['base_arms_up40', 'base_arms_down35', 'base_walk', 'base_sit', 'female_heavy_walk'];
const TARGETS = ['female_average', 'male_muscular', 'female_short'];
const JOINT_BOUND_M = 0.03;

interface Row {
  set: string;
  garment: string;
  target: string;
  error?: string;
  pass?: boolean;
  inside?: number;
  poking?: number;
  local_flips?: number;
  to_base_fit_mm?: number;
  joints_covered?: number;
  joint_median_cm?: number;
  joints_within_3cm?: number;
  // Per joint group (jointGroup): [covered, within 3 cm].
  groups?: Record<string, [number, number]>;
  // Per joint group: the mean signed error (cm) outwards (|x|), up (y) and forwards (z).
  bias?: Record<string, [number, number, number]>;
}

// The group of a joint of the MakeHuman rig, by its name: where the errors come from.
const GROUPS = ['torso', 'neck', 'shoulder', 'elbow', 'wrist', 'hip', 'knee', 'ankle', 'other'] as const;
function jointGroup(name: string): string {
  if (/^(root|pelvis|spine|breast)/.test(name)) return 'torso';
  if (/^(neck|clavicle|head)/.test(name)) return 'neck';
  if (/^(shoulder|upperarm01)/.test(name)) return 'shoulder';
  if (/^(upperarm02|lowerarm01)/.test(name)) return 'elbow';
  if (/^(lowerarm02|wrist)/.test(name)) return 'wrist';
  if (/^upperleg/.test(name)) return 'hip';
  if (/^lowerleg01/.test(name)) return 'knee';
  if (/^(lowerleg02|foot)/.test(name)) return 'ankle';
  return 'other';
}

const median = (xs: number[]) => {
  const s = [...xs].sort((x, y) => x - y);
  return s.length ? (s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : NaN;
};

function meanDistance(a: Float64Array, b: Float64Array): number {
  let sum = 0;
  for (let i = 0; i < a.length; i += 3) sum += Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]);
  return sum / (a.length / 3);
}

// Distances (m) of the found joints to the true ones, for the joints marked covered, and per
// joint group the covered count and how many are within the bound.
function jointErrors(found: Float64Array, covered: Uint8Array, truth: SkeletonData) {
  const errors: number[] = [];
  const groups: Record<string, [number, number]> = {};
  const bias: Record<string, [number, number, number]> = {};
  if (truth.heads.length !== found.length) return { errors, groups, bias };
  for (let j = 0; j < covered.length; j++) {
    if (!covered[j]) continue;
    const e = Math.hypot(found[3 * j] - truth.heads[3 * j], found[3 * j + 1] - truth.heads[3 * j + 1], found[3 * j + 2] - truth.heads[3 * j + 2]);
    errors.push(e);
    const g = (groups[jointGroup(truth.names[j])] ??= [0, 0]);
    g[0]++;
    if (e <= JOINT_BOUND_M) g[1]++;
    const b = (bias[jointGroup(truth.names[j])] ??= [0, 0, 0]);
    b[0] += Math.abs(found[3 * j]) - Math.abs(truth.heads[3 * j]);
    b[1] += found[3 * j + 1] - truth.heads[3 * j + 1];
    b[2] += found[3 * j + 2] - truth.heads[3 * j + 2];
  }
  for (const [g, b] of Object.entries(bias)) bias[g] = b.map((v) => +((100 * v) / groups[g][0]).toFixed(1)) as [number, number, number];
  return { errors, groups, bias };
}

async function loadCoreFrom(dir: string): Promise<GarmentFitCore> {
  const { default: create } = await import(pathToFileURL(join(dir, 'garment_fit_core.mjs')).href);
  return new GarmentFitCore(await create({ wasmBinary: readFileSync(join(dir, 'garment_fit_core.wasm')) }));
}

export async function evalReferenceSets(data: string, garments: string[], option: (name: string) => string | undefined) {
  const targets = option('targets')?.split(',') ?? TARGETS;
  const sources = option('sources')?.split(',') ?? [...SHAPES, ...POSES];
  const dir = option('core-dir');
  const skeletonOnly = process.argv.includes('--skeleton-only');
  const core = dir ? await loadCoreFrom(dir) : await loadCoreNode();
  const readSkeleton = (b: string) => parseSkeletonJson(readFileSync(join(data, `bodies/${b}.skeleton.json`), 'utf8'), `${b}.skeleton.json`);
  const readMesh = (file: string): MeshData => parseObj(readFileSync(file), file);
  const baseSkeleton = readSkeleton('base');
  const rows: Row[] = [];
  for (const target of targets) {
    const { body: skeleton, garment: garmentSkeleton } = matchSkeletons(baseSkeleton, readSkeleton(target));
    const session = core.createSession();
    session.setBody(readMesh(join(data, `bodies/${target}.obj`)));
    session.setBodySkeleton(skeleton);
    // As the CLI fits (lib/fit_meshes.ts).
    for (const [name, value] of Object.entries(ONE_FIT_CORE_OPTIONS)) session.setOption(name, value);
    for (const g of garments) {
      // The same garment fitted from the base body, with the base body's skeleton.
      let baseFit: Float64Array | undefined;
      if (!skeletonOnly) try {
        session.setGarment(readMesh(join(data, `garments/${g}.obj`)));
        session.setGarmentSkeleton(garmentSkeleton.heads, garmentSkeleton.tails);
        session.run('metrics');
        baseFit = session.result();
      } catch { /* compared only when it fitted */ }
      for (const source of sources) {
        if (source === target) continue;
        const posed = POSES.includes(source);
        const file = join(data, posed ? `reference/posed/${g}__${source}.obj` : `reference/${g}__${source}.obj`);
        if (!existsSync(file)) continue;
        const set = `${posed ? 'posed' : 'shape'}:${source}`;
        try {
          session.setGarment(readMesh(file));
          const found = session.autoGarmentSkeleton();
          const { errors, groups, bias } = jointErrors(found.heads, found.constrained, readSkeleton(source));
          const joints = {
            joints_covered: errors.length,
            joint_median_cm: +(100 * median(errors)).toFixed(2),
            joints_within_3cm: errors.filter((e) => e <= JOINT_BOUND_M).length,
            groups,
            bias,
          };
          if (skeletonOnly) {
            rows.push({ set, garment: g, target, ...joints });
            continue;
          }
          session.run('metrics');
          const m = session.report().metrics!;
          const fitted = session.result();
          const row: Row = {
            set, garment: g, target,
            inside: m.garment_inside_body, poking: m.body_poking_through, local_flips: m.flipped_faces_local,
            pass: m.garment_inside_body <= 0.005 && m.body_poking_through <= 0.005 && m.flipped_faces_local <= 5,
            ...joints,
          };
          if (baseFit && baseFit.length === fitted.length) row.to_base_fit_mm = +(1000 * meanDistance(fitted, baseFit)).toFixed(1);
          rows.push(row);
          console.error(JSON.stringify(row));
        } catch (e) {
          rows.push({ set, garment: g, target, error: (e as Error).message });
          console.error(`${g} made on ${source}, onto ${target}: ${(e as Error).message}`);
        }
      }
    }
    session.dispose();
  }
  summarize(rows);
  mkdirSync('.eval', { recursive: true });
  writeFileSync(option('json') ?? '.eval/reference.json', JSON.stringify(rows, null, 1));
}

function summarize(rows: Row[]) {
  console.log('| set | fits | errors | within bounds | joints covered | joint error median cm | joints within 3 cm | to base fit median mm |');
  console.log('|---|---|---|---|---|---|---|---|');
  const sets = [...new Set(rows.map((r) => r.set))];
  const line = (name: string, rs: Row[]) => {
    const ok = rs.filter((r) => !r.error);
    const covered = ok.reduce((s, r) => s + (r.joints_covered ?? 0), 0);
    const within = ok.reduce((s, r) => s + (r.joints_within_3cm ?? 0), 0);
    const pass = ok.filter((r) => r.pass).length;
    const base = ok.filter((r) => r.to_base_fit_mm !== undefined).map((r) => r.to_base_fit_mm!);
    console.log(`| ${name} | ${rs.length} | ${rs.length - ok.length} | ${pass}/${rs.length} (${((100 * pass) / rs.length).toFixed(1)}%) | ` +
      `${covered} | ${median(ok.map((r) => r.joint_median_cm!).filter(Number.isFinite)).toFixed(2)} | ` +
      `${covered ? ((100 * within) / covered).toFixed(1) : '-'}% | ${median(base).toFixed(1)} |`);
  };
  for (const s of sets) line(s, rows.filter((r) => r.set === s));
  line('all', rows);
  console.log('\n| set | ' + GROUPS.map((g) => `${g} within 3 cm`).join(' | ') + ' |');
  console.log('|---|' + GROUPS.map(() => '---|').join(''));
  const groupLine = (name: string, rs: Row[]) => {
    const cells = GROUPS.map((g) => {
      let covered = 0, within = 0;
      for (const r of rs) {
        const c = r.groups?.[g];
        if (c) covered += c[0], within += c[1];
      }
      return covered ? `${((100 * within) / covered).toFixed(0)}% of ${covered}` : '-';
    });
    console.log(`| ${name} | ${cells.join(' | ')} |`);
  };
  for (const s of sets) groupLine(s, rows.filter((r) => r.set === s));
  groupLine('all', rows);
  console.log('\n| set | ' + GROUPS.map((g) => `${g} bias out/up/fwd cm`).join(' | ') + ' |');
  console.log('|---|' + GROUPS.map(() => '---|').join(''));
  const biasLine = (name: string, rs: Row[]) => {
    const cells = GROUPS.map((g) => {
      const sum = [0, 0, 0];
      let n = 0;
      for (const r of rs) {
        const b = r.bias?.[g], c = r.groups?.[g];
        if (!b || !c) continue;
        for (let k = 0; k < 3; k++) sum[k] += b[k] * c[0];
        n += c[0];
      }
      return n ? sum.map((v) => (v / n).toFixed(1)).join('/') : '-';
    });
    console.log(`| ${name} | ${cells.join(' | ')} |`);
  };
  for (const s of sets) biasLine(s, rows.filter((r) => r.set === s));
  biasLine('all', rows);
}
