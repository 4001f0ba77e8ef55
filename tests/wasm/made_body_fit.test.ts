// A body made from measurements takes garments as the shared bodies do: the demo dress (drafted
// on the demo's average body) fitted onto made bodies of a small and a large size, from the GLB
// that makeBody writes (its skin as skeleton), with the eval's bounds (docs/metrics.md).
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { makeBodySync } from '../../web/src/body_model/node';
import { makeDemoDress } from '../../web/src/demo/dress';
import { readGltf } from '../../web/src/io/gltf';
import { fitGarment } from '../../web/src/lib/node';

const average = readGltf(new Uint8Array(readFileSync(new URL('../../public/demo/average.glb', import.meta.url))), 'average.glb');
const dress = makeDemoDress(average.mesh);

describe('fitting onto a made body', () => {
  for (const m of [
    { gender: 0, height_cm: 160, bust_cm: 84, waist_cm: 66, hips_cm: 90 },
    { gender: 0, height_cm: 172, bust_cm: 106, waist_cm: 90, hips_cm: 114 },
  ]) {
    it(`fits the demo dress onto ${JSON.stringify(m)} within the eval bounds`, async () => {
      const body = makeBodySync(m);
      const r = await fitGarment({ positions: dress.positions, indices: dress.indices }, body.glb, { garmentSkeleton: 'auto' });
      const metrics = r.report.metrics!;
      console.log(JSON.stringify(m), 'inside', metrics.garment_inside_body, 'poking', metrics.body_poking_through, 'strain p95', metrics.edge_strain_p95);
      expect(metrics.garment_inside_body).toBeLessThanOrEqual(0.005);
      expect(metrics.body_poking_through).toBeLessThanOrEqual(0.005);
      expect(metrics.edge_strain_p95).toBeLessThan(0.5);
    });
  }
});
