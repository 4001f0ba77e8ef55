// Fit quality on ../shared/data (docs/metrics.md), one command: `npm run eval [-- options]`.
//   --mode align   every garment aligned to every posed body, distance to MakeHuman's posed fit
//   --mode fit     every garment fitted onto every body (default), against the bounds of issue 3
//   --garments a,b --bodies x,y   restrict;   --out DIR   also write the fitted OBJs there
//   --option=name=value           a core option (FitSession.setOption), repeatable
//   --garment-source reference   garments made on other bodies (the reference fits) fitted
//                  with the automatic skeleton, one set per body they were made on
//                  (tests/eval/eval_reference.ts: --targets, --sources, --core-dir)
//   --auto-skeleton  the garment skeleton from FitSession.autoGarmentSkeleton (the body's own rig
//                  fitted into the garment) instead of the base body's
//   --body-obj B.obj [--body-skeleton S.json]   one OBJ body instead (skeleton: base's), e.g. a
//                  remeshed body from tests/eval/remesh_body.py (a mesh that is not MakeHuman's)
//   --body-glb     the shared bodies read from their GLB (the skin as skeleton, tails guessed)
//                  instead of OBJ + skeleton JSON, as the CLI reads them
//   --glb DIR      bodies = the rigged GLBs in DIR, posed as their skins say, instead of the
//                  shared bodies (no references): poses the shared data lacks, e.g. the ones
//                  `scripts/demo/make_demo_bodies.py --eval-poses --out DIR` writes. The garment
//                  skeleton is DIR/average.glb's (MakeHuman's base body, the garments' own).
// Skips cleanly (exit 0) when ../shared/data is absent.
import { existsSync, mkdirSync, readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { basename, join } from 'node:path';
import { loadCoreNode } from '../../web/src/core/node';
import type { FitReport } from '../../web/src/core/core';
import { readGltf, type BindPose } from '../../web/src/io/gltf';
import { parseObj, writeObj } from '../../web/src/io/obj';
import type { MeshData, SkeletonData } from '../../web/src/io/types';
import { matchSkeletons, parseSkeletonJson } from '../../web/src/io/skeleton';
import { ONE_FIT_CORE_OPTIONS } from '../../web/src/lib/fit_meshes';
import { evalReferenceSets } from './eval_reference';

const DATA = new URL('../../../shared/data/', import.meta.url).pathname;
const POSED = ['base_arms_up40', 'base_arms_down35', 'base_walk', 'base_sit', 'female_heavy_walk'];

function option(name: string): string | undefined {
  const i = process.argv.indexOf(`--${name}`);
  return i >= 0 ? process.argv[i + 1] : undefined;
}

function edgeStrainP95(rest: Float64Array, fitted: Float64Array, indices: Uint32Array): number {
  const seen = new Set<number>();
  const strains: number[] = [];
  const n = rest.length / 3;
  for (let t = 0; t < indices.length; t += 3)
    for (let k = 0; k < 3; k++) {
      const a = Math.min(indices[t + k], indices[t + ((k + 1) % 3)]), b = Math.max(indices[t + k], indices[t + ((k + 1) % 3)]);
      if (seen.has(a * n + b)) continue;
      seen.add(a * n + b);
      const l0 = Math.hypot(rest[3 * a] - rest[3 * b], rest[3 * a + 1] - rest[3 * b + 1], rest[3 * a + 2] - rest[3 * b + 2]);
      const l1 = Math.hypot(fitted[3 * a] - fitted[3 * b], fitted[3 * a + 1] - fitted[3 * b + 1], fitted[3 * a + 2] - fitted[3 * b + 2]);
      if (l0 > 1e-9) strains.push(Math.abs(l1 / l0 - 1));
    }
  strains.sort((x, y) => x - y);
  const pos = 0.95 * (strains.length - 1), lo = Math.floor(pos);
  return strains[lo] + (strains[Math.min(lo + 1, strains.length - 1)] - strains[lo]) * (pos - lo);
}

function meanDistance(a: Float64Array, b: Float64Array): number {
  let sum = 0;
  for (let i = 0; i < a.length; i += 3) sum += Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]);
  return sum / (a.length / 3);
}

const median = (xs: number[]) => {
  const s = [...xs].sort((x, y) => x - y);
  return s.length ? (s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : NaN;
};

async function main() {
  if (!existsSync(join(DATA, 'bodies'))) {
    console.log(`eval: ${DATA} is absent — skipped`);
    return;
  }
  const mode = option('mode') ?? 'fit';
  const outDir = option('out');
  if (outDir) mkdirSync(outDir, { recursive: true });
  const allGarments = readdirSync(join(DATA, 'garments')).filter((f) => f.endsWith('.obj')).map((f) => f.slice(0, -4)).sort();
  const glbDir = option('glb');
  const readGlb = (file: string) => {
    const { mesh, skeleton, bindPose } = readGltf(readFileSync(file), file);
    if (!skeleton) throw new Error(`${file} has no skin`);
    return { mesh, skeleton, bindPose };
  };
  const objBody = option('body-obj');
  const objSkeleton = option('body-skeleton') ?? join(DATA, 'bodies/base.skeleton.json');
  const allBodies = glbDir
    ? readdirSync(glbDir).filter((f) => f.endsWith('.glb') && f !== 'average.glb').map((f) => f.slice(0, -4)).sort()
    : readdirSync(join(DATA, 'bodies')).filter((f) => f.endsWith('.skeleton.json')).map((f) => f.replace('.skeleton.json', '')).sort();
  const garments = option('garments')?.split(',') ?? allGarments;
  if (option('garment-source') === 'reference') return evalReferenceSets(DATA, garments, option);
  const bodies = objBody ? [basename(objBody, '.obj')] : option('bodies')?.split(',') ?? (mode === 'align' && !glbDir ? POSED : allBodies);
  const loadBody = (b: string): { mesh: MeshData; skeleton: SkeletonData; bindPose?: BindPose } => objBody
    ? { mesh: parseObj(readFileSync(objBody), objBody), skeleton: parseSkeletonJson(readFileSync(objSkeleton, 'utf8'), objSkeleton) }
    : glbDir || process.argv.includes('--body-glb')
    ? readGlb(glbDir ? join(glbDir, `${b}.glb`) : join(DATA, `bodies/${b}.glb`))
    : { mesh: parseObj(readFileSync(join(DATA, `bodies/${b}.obj`)), `${b}.obj`),
        skeleton: parseSkeletonJson(readFileSync(join(DATA, `bodies/${b}.skeleton.json`), 'utf8'), `${b}.skeleton.json`) };
  const core = await loadCoreNode();
  const skeletonOfGarments = glbDir
    ? readGlb(join(glbDir, 'average.glb')).skeleton
    : parseSkeletonJson(readFileSync(join(DATA, 'bodies/base.skeleton.json'), 'utf8'), 'base.skeleton.json');
  const rows: Record<string, string | number>[] = [];
  const results: Record<string, unknown>[] = [];

  for (const b of bodies) {
    const { mesh: body, skeleton: bodySkeleton, bindPose } = loadBody(b);
    // As the CLI does: tails one skeleton had to guess are found the same way in the other.
    const { body: skeleton, garment: garmentSkeleton } = matchSkeletons(skeletonOfGarments, bodySkeleton);
    const session = core.createSession();
    session.setBody(body);
    session.setBodySkeleton(skeleton);
    if (bindPose) session.setBodyBindPose(bindPose);
    for (const g of garments) {
      const garment = parseObj(readFileSync(join(DATA, `garments/${g}.obj`)), `${g}.obj`);
      let report: FitReport, fitted: Float64Array;
      let beforeDrape: Float64Array | undefined;
      try {
        session.setGarment(garment);
        if (process.argv.includes('--auto-skeleton')) session.autoGarmentSkeleton();
        else session.setGarmentSkeleton(garmentSkeleton.heads, garmentSkeleton.tails);
        // As the CLI fits (lib/fit_meshes.ts), unless an --option says otherwise.
        for (const [name, value] of Object.entries(ONE_FIT_CORE_OPTIONS)) session.setOption(name, value);
        const options = process.argv.filter((a) => a.startsWith('--option=')).map((o) => o.slice('--option='.length).split('='));
        // With the drape on, the fit is also kept as it was before the drape (the drape re-runs alone).
        const draping = options.some(([name, value]) => name === 'drape' && Number(value) !== 0);
        if (draping && mode !== 'align') {
          session.setOption('drape', 0);
          session.run('metrics');
          beforeDrape = session.result();
        }
        for (const [name, value] of options) session.setOption(name, Number(value));
        session.run(mode === 'align' ? 'align' : 'metrics');
        report = session.report();
        fitted = session.result();
      } catch (e) {
        rows.push({ garment: g, body: b, error: (e as Error).message });
        console.error(`${g} on ${b}: ${(e as Error).message}`);
        continue;
      }
      if (outDir) writeFileSync(join(outDir, `${g}__${b}.obj`), writeObj({ ...garment, positions: fitted }, `${g} on ${b}`));
      const refPath = join(DATA, POSED.includes(b) ? `reference/posed/${g}__${b}.obj` : `reference/${g}__${b}.obj`);
      const ref = !glbDir && existsSync(refPath) ? parseObj(readFileSync(refPath), refPath) : undefined;
      const row: Record<string, string | number> = { garment: g, body: b, ms: Math.round(report.timings_ms.total) };
      if (ref) {
        row.to_ref_mm = +(meanDistance(fitted, ref.positions) * 1000).toFixed(1);
        row.unfitted_to_ref_mm = +(meanDistance(garment.positions, ref.positions) * 1000).toFixed(1);
        row.ref_strain_p95 = +edgeStrainP95(garment.positions, ref.positions, garment.indices).toFixed(4);
        if (mode !== 'align') {
          // MakeHuman's own fit of the case, on the same metrics (the issue's yardstick).
          const m = session.measure(ref.positions);
          row.ref_inside = +m.garment_inside_body.toFixed(4);
          row.ref_outside = +m.body_outside_garment.toFixed(4);
          row.ref_poking = +m.body_poking_through.toFixed(4);
          row.ref_flipped = m.flipped_faces;
          row.ref_local_flips = m.flipped_faces_local;
          row.ref_body_crossing = m.body_crossing_edges;
        }
      }
      row.strain_p95 = +edgeStrainP95(garment.positions, fitted, garment.indices).toFixed(4);
      row.inverted_tets = report.counts.inverted_tets ?? -1;
      const flips = flippedFaces(garment.positions, fitted, garment.indices);
      row.flipped = flips;
      if (report.metrics) {
        row.inside = +report.metrics.garment_inside_body.toFixed(4);
        row.outside = +report.metrics.body_outside_garment.toFixed(4);
        row.poking = +report.metrics.body_poking_through.toFixed(4);
        row.contact_mm = +report.metrics.loading_contact_mm.toFixed(1);
        row.local_flips = report.metrics.flipped_faces_local;
        row.body_crossing = report.metrics.body_crossing_edges;
        row.self_crossing_new = report.metrics.self_crossing_edges_new;
        row.iters = report.counts.penetration_iterations;
      }
      if (report.drape && beforeDrape) Object.assign(row, drapeColumns(report, garment, beforeDrape, fitted));
      rows.push(row);
      results.push({ ...row, report });
      console.error(JSON.stringify(row));
    }
    session.dispose();
  }
  summarize(mode, rows);
  mkdirSync('.eval', { recursive: true });
  writeFileSync(`.eval/${mode}.json`, JSON.stringify(results, null, 1));
}

// The drape against the fit it started from: steps, time, rest; the fit's local flips and body
// crossings; how far the top 5% of the garment (a waistband, shoulders) and its lowest 5% (a
// hem) moved up or down (mm; < 0 lower), the vertices taken in the fit's order of height.
function drapeColumns(report: FitReport, garment: MeshData, fit: Float64Array, draped: Float64Array): Record<string, string | number> {
  const d = report.drape!;
  const n = fit.length / 3;
  const order = Array.from({ length: n }, (_, i) => i).sort((a, b) => fit[3 * a + 1] - fit[3 * b + 1]);
  const k = Math.max(1, Math.round(0.05 * n));
  const shift = (ids: number[]) => (1000 * ids.reduce((s, i) => s + draped[3 * i + 1] - fit[3 * i + 1], 0)) / ids.length;
  return {
    drape_steps: d.steps, drape_ms: Math.round(d.ms), drape_rest: d.at_rest ? 'yes' : 'no',
    fit_local_flips: d.metrics_before.flipped_faces_local, fit_body_crossing: d.metrics_before.body_crossing_edges,
    fit_strain_p95: +edgeStrainP95(garment.positions, fit, garment.indices).toFixed(4),
    top_shift_mm: +shift(order.slice(n - k)).toFixed(1), hem_shift_mm: +shift(order.slice(0, k)).toFixed(1),
  };
}

function flippedFaces(a: Float64Array, b: Float64Array, f: Uint32Array): number {
  let count = 0;
  const n = (p: Float64Array, t: number) => {
    const i = 3 * f[t], j = 3 * f[t + 1], k = 3 * f[t + 2];
    const ux = p[j] - p[i], uy = p[j + 1] - p[i + 1], uz = p[j + 2] - p[i + 2];
    const vx = p[k] - p[i], vy = p[k + 1] - p[i + 1], vz = p[k + 2] - p[i + 2];
    return [uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx];
  };
  for (let t = 0; t < f.length; t += 3) {
    const n0 = n(a, t), n1 = n(b, t);
    if (n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] <= 0) count++;
  }
  return count;
}

function summarize(mode: string, rows: Record<string, string | number>[]) {
  const ok = rows.filter((r) => !('error' in r));
  const cols = Object.keys(ok[0] ?? {});
  console.log(`| ${cols.join(' | ')} |\n|${cols.map(() => '---').join('|')}|`);
  for (const r of rows) console.log(`| ${cols.map((c) => r[c] ?? (c === 'garment' || c === 'body' ? '' : r.error ?? '')).join(' | ')} |`);
  console.log(`\n${rows.length - ok.length} errors of ${rows.length}`);
  if (mode === 'align' && !ok.some((r) => r.to_ref_mm !== undefined)) {
    const few = ok.filter((r) => (r.flipped as number) <= 20);
    console.log(`align (no references): ${few.length}/${rows.length} pairs with <= 20 flipped faces; ` +
      `median inverted tets ${median(ok.map((r) => r.inverted_tets as number))}, median strain p95 ${median(ok.map((r) => r.strain_p95 as number))}`);
  } else if (mode === 'align') {
    const pass = ok.filter((r) => (r.to_ref_mm as number) <= 30 && (r.flipped as number) <= 20);
    console.log(`align: ${pass.length}/${rows.length} pairs within 30 mm of MakeHuman's posed fit with <= 20 flipped faces ` +
      `(${((100 * pass.length) / rows.length).toFixed(1)}%); median to_ref ${median(ok.map((r) => r.to_ref_mm as number))} mm, ` +
      `unfitted ${median(ok.map((r) => r.unfitted_to_ref_mm as number))} mm`);
  } else {
    const meets = (inside: number, outside: number, flipped: number) => inside <= 0.005 && outside <= 0.005 && flipped <= 5;
    const pass = ok.filter((r) => meets(r.inside as number, r.outside as number, r.flipped as number));
    const withRef = ok.filter((r) => r.ref_strain_p95 !== undefined);
    const refPass = withRef.filter((r) => meets(r.ref_inside as number, r.ref_outside as number, r.ref_flipped as number));
    const oursOnRef = withRef.filter((r) => meets(r.inside as number, r.outside as number, r.flipped as number));
    if (withRef.length)
      console.log(`MakeHuman's own fits meet the same bounds in ${refPass.length}/${withRef.length} of the cases it has ` +
        `(ours: ${oursOnRef.length}/${withRef.length}); median outside: MakeHuman ${median(withRef.map((r) => r.ref_outside as number))}, ` +
        `ours ${median(withRef.map((r) => r.outside as number))}`);
    // body_outside_garment also counts body parts beyond a folded edge of the garment (hands past
    // a cuff, necks above a collar); body_poking_through keeps only the cloth under the skin.
    const poke = ok.filter((r) => meets(r.inside as number, r.poking as number, r.flipped as number));
    const refPoke = withRef.filter((r) => meets(r.ref_inside as number, r.ref_poking as number, r.ref_flipped as number));
    const refs = (text: string) => (withRef.length ? text : '');
    console.log(`with poke-through in place of outside: ours ${poke.length}/${rows.length} ` +
      `(${((100 * poke.length) / rows.length).toFixed(1)}%)` + refs(`, MakeHuman's ${refPoke.length}/${withRef.length}`));
    console.log(`fit: ${pass.length}/${rows.length} cases meet inside <= 0.5%, outside <= 0.5%, <= 5 flips ` +
      `(${((100 * pass.length) / rows.length).toFixed(1)}%); median strain p95 ${median(ok.map((r) => r.strain_p95 as number))}` +
      refs(` vs MakeHuman's ${median(withRef.map((r) => r.ref_strain_p95 as number))} (same cases with a reference: ours ${median(withRef.map((r) => r.strain_p95 as number))})`) +
      `; median time ${median(ok.map((r) => r.ms as number))} ms`);
    // The bounds of docs/metrics.md as they are now: poke-through, folds against the cloth around
    // them (not world-space flips, which count every face across a posed limb), and edges through
    // the body.
    const local = ok.filter((r) => meets(r.inside as number, r.poking as number, r.local_flips as number));
    const noCrossing = ok.filter((r) => (r.body_crossing as number) === 0), fewCrossing = ok.filter((r) => (r.body_crossing as number) <= 3);
    const noSelf = ok.filter((r) => (r.self_crossing_new as number) === 0);
    const pc = (n: number) => `${n}/${rows.length} (${((100 * n) / rows.length).toFixed(1)}%)`;
    console.log(`Bounds of docs/metrics.md (inside and poking <= 0.5%, <= 5 local flips): ${pc(local.length)}; ` +
      `0 cloth edges through the body: ${pc(noCrossing.length)}, <= 3: ${pc(fewCrossing.length)} (median ${median(ok.map((r) => r.body_crossing as number))}` +
      `${withRef.length ? `, MakeHuman's ${median(withRef.map((r) => r.ref_body_crossing as number))}` : ''}); 0 new self-crossings: ${pc(noSelf.length)}`);
  }
}

await main();
