// The automatic garment skeleton of a garment modelled seated (issue 22): jeans MakeHuman fitted
// onto the seated base body get a seated skeleton, their thighs forwards in the thigh tubes and
// the knees where the seated body's are. Skipped when ../shared/data is absent beside the
// checkout (or GARMENT_FIT_DATA points elsewhere).
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { loadCoreNode } from '../../web/src/core/node';
import { parseObj } from '../../web/src/io/obj';
import { parseSkeletonJson } from '../../web/src/io/skeleton';

const DATA = process.env.GARMENT_FIT_DATA ?? new URL('../../../shared/data', import.meta.url).pathname;
const GARMENT = join(DATA, 'reference/posed/jeans__base_sit.obj');

describe.skipIf(!existsSync(GARMENT))('a garment modelled seated', () => {
  it('gets a seated skeleton: thighs forwards, knees at the seated body\'s', async () => {
    const core = await loadCoreNode();
    const readSkeleton = (b: string) =>
      parseSkeletonJson(readFileSync(join(DATA, `bodies/${b}.skeleton.json`), 'utf8'), `${b}.skeleton.json`);
    const target = readSkeleton('female_average'), seated = readSkeleton('base_sit');
    const session = core.createSession();
    try {
      session.setBody(parseObj(readFileSync(join(DATA, 'bodies/female_average.obj')), 'female_average.obj'));
      session.setBodySkeleton(target);
      session.setGarment(parseObj(readFileSync(GARMENT), 'jeans__base_sit.obj'));
      const found = session.autoGarmentSkeleton();
      const at = (heads: ArrayLike<number>, name: string) => {
        const j = target.names.indexOf(name);
        return [heads[3 * j], heads[3 * j + 1], heads[3 * j + 2]];
      };
      for (const side of ['L', 'R']) {
        const hip = at(found.heads, `upperleg01.${side}`), knee = at(found.heads, `lowerleg01.${side}`);
        // Standing, the knee is 0.34 m below the hip; seated, about 0.39 m in front of it.
        expect(knee[2] - hip[2]).toBeGreaterThan(0.25);
        expect(Math.abs(knee[1] - hip[1])).toBeLessThan(0.12);
        const j = seated.names.indexOf(`lowerleg01.${side}`);
        const truth = [seated.heads[3 * j], seated.heads[3 * j + 1], seated.heads[3 * j + 2]];
        expect(Math.hypot(...knee.map((v, k) => v - truth[k]))).toBeLessThan(0.05);
      }
    } finally {
      session.dispose();
    }
  });
});
