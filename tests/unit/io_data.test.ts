// Checks of web/src/io against the shared CC0 data set (bodies as rigged GLB and as OBJ).
// Skipped when ../shared/data is absent beside the checkout (or GARMENT_FIT_DATA points elsewhere).
import { existsSync, readFileSync, readdirSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { checkMesh, detectUnits, matchSkeletons, parseObj, parseSkeletonJson, readGltf } from '../../web/src/io/index';
import type { MeshData, SkeletonData } from '../../web/src/io/types';
import { loadCoreNode } from '../../web/src/core/node';
import { fitMeshes } from '../../web/src/lib/fit_meshes';

const DATA = process.env.GARMENT_FIT_DATA ?? new URL('../../../shared/data', import.meta.url).pathname;
const BODIES = `${DATA}/bodies`;
const hasData = existsSync(BODIES);
const why = hasData ? '' : ` (skipped: no data folder at ${DATA})`;

describe(`shared data${why}`, () => {
  const stems = hasData ? readdirSync(BODIES).filter((f) => f.endsWith('.glb')).map((f) => f.slice(0, -4)) : [];

  it.skipIf(!hasData)(`every posed GLB body matches its OBJ within 0.1 mm and its skeleton JSON${why}`, () => {
    expect(stems.length).toBeGreaterThan(0);
    for (const stem of stems) {
      const g = readGltf(readFileSync(`${BODIES}/${stem}.glb`), `${stem}.glb`);
      const o = parseObj(readFileSync(`${BODIES}/${stem}.obj`), `${stem}.obj`);
      expect(g.mesh.positions.length).toBe(o.positions.length);
      let worst = 0;
      for (let i = 0; i < o.positions.length; i++) worst = Math.max(worst, Math.abs(o.positions[i] - g.mesh.positions[i]));
      expect(worst, stem).toBeLessThan(1e-4);
      expect(g.mesh.indices.length).toBe(o.indices.length);
      expect(g.mesh.indices.every((v, i) => v === o.indices[i]), `${stem} indices`).toBe(true);

      const s = parseSkeletonJson(readFileSync(`${BODIES}/${stem}.skeleton.json`, 'utf8'), `${stem}.skeleton.json`);
      const k = g.skeleton!;
      expect(() => matchSkeletons(k, s)).not.toThrow();
      let headErr = 0;
      for (let i = 0; i < s.heads.length; i++) headErr = Math.max(headErr, Math.abs(s.heads[i] - k.heads[i]));
      expect(headErr, stem).toBeLessThan(1e-5);
      if (s.rotations) {
        let worstDot = 1;
        for (let j = 0; j < s.names.length; j++) {
          let dot = 0;
          for (let c = 0; c < 4; c++) dot += s.rotations[4 * j + c] * k.rotations![4 * j + c];
          worstDot = Math.min(worstDot, Math.abs(dot));
        }
        expect(worstDot, `${stem} rotations`).toBeGreaterThan(1 - 1e-9);
      }
      // Tails the GLB cannot store: the main chain (spine, neck, arms, legs, hands) comes out as in the JSON.
      for (const name of ['spine01', 'spine02', 'neck03', 'upperarm01.L', 'lowerarm02.R', 'upperleg01.L', 'lowerleg02.R', 'wrist.L']) {
        const j = s.names.indexOf(name);
        const d = Math.hypot(s.tails[3 * j] - k.tails[3 * j], s.tails[3 * j + 1] - k.tails[3 * j + 1], s.tails[3 * j + 2] - k.tails[3 * j + 2]);
        expect(d, `${stem} ${name} tail`).toBeLessThan(1e-5);
      }
    }
  }, 60_000);

  it.skipIf(!hasData)(`bodies and garments pass the mesh checks, in metres${why}`, () => {
    const base = parseObj(readFileSync(`${BODIES}/base.obj`), 'base.obj');
    const r = checkMesh(base, 'base.obj');
    expect(r.boundaryEdges).toBe(0); // hm08 is watertight
    expect(r.nonManifoldEdges).toBe(0);
    expect(detectUnits(base, 'base.obj').units).toBe('m');
    const h = 1.659; // base body height (data README)
    for (const f of readdirSync(`${DATA}/garments`).filter((x) => x.endsWith('.obj'))) {
      const g = parseObj(readFileSync(`${DATA}/garments/${f}`), f);
      expect(checkMesh(g, f).triangles).toBeGreaterThan(0);
      expect(detectUnits(g, f, { bodyHeight: h }).units, f).toBe('m');
    }
    const helpers = parseObj(readFileSync(`${BODIES}/base.with_helpers.obj`), 'base.with_helpers.obj');
    expect(helpers.positions.length / 3).toBe(19158);
    expect(helpers.pieces![0]).toEqual({ name: 'body', firstTriangle: 0, triangleCount: 26756 });
  }, 60_000);

  it.skipIf(!hasData)(`a garment skeleton JSON fits a GLB body as it fits the body's OBJ and JSON${why}`, async () => {
    // The GLB's skin has no tails (breast and foot bones are guessed): the fit must not turn them.
    const core = await loadCoreNode();
    const shirt = { mesh: parseObj(readFileSync(`${DATA}/garments/shirt.obj`), 'shirt.obj'), name: 'shirt.obj' };
    const json = () => parseSkeletonJson(readFileSync(`${BODIES}/base.skeleton.json`, 'utf8'), 'base.skeleton.json');
    const glb = readGltf(readFileSync(`${BODIES}/base.glb`), 'base.glb');
    const fit = (body: MeshData, bodySkeleton: SkeletonData) =>
      fitMeshes(core, { body: { mesh: body, name: 'base' }, bodySkeleton, garment: shirt, garmentSkeleton: json() }, () => {});
    const a = fit(glb.mesh, glb.skeleton!), b = fit(parseObj(readFileSync(`${BODIES}/base.obj`), 'base.obj'), json());
    expect(a.report.metrics!.flipped_faces).toBeLessThanOrEqual(5);
    expect(a.report.metrics!.edge_strain_p95).toBeLessThan(1.2 * b.report.metrics!.edge_strain_p95);
    let sum = 0;
    const p = a.fitted.positions, q = b.fitted.positions;
    for (let i = 0; i < p.length; i += 3) sum += Math.hypot(p[i] - q[i], p[i + 1] - q[i + 1], p[i + 2] - q[i + 2]);
    expect(sum / (p.length / 3)).toBeLessThan(0.002); // m
  }, 60_000);
});

