// The project file (app/project.ts): the work round-trips through its JSON text with every
// edit and the kept drape; a text that is not a project, or a broken one, is refused clearly.
import { describe, expect, it } from 'vitest';
import { looksLikeProject, parseProject, projectJson } from '../../web/src/app/project';
import type { Work } from '../../web/src/editor/work';
import { expectInputError } from './expect_input_error';

function work(draped?: boolean): Work {
  const tri = { positions: Float64Array.from([0, 0, 0, 1, 0, 0, 0, 1, 0]), indices: Uint32Array.from([0, 1, 2]) };
  return {
    body: { name: 'body', mesh: tri, skeleton: { names: ['root', 'spine'], parents: Int32Array.from([-1, 0]), heads: Float64Array.from([0, 0, 0, 0, 0.5, 0]), tails: Float64Array.from([0, 0.5, 0, 0, 1, 0]) } },
    garment: { name: 'dress', mesh: { positions: Float64Array.from([0, 0, 0.1, 1, 0, 0.1, 0, 1, 0.1]), indices: Uint32Array.from([0, 1, 2]) } },
    garmentSkeleton: { heads: Float64Array.from([0, 0, 0.1, 0, 0.5, 0.1]), tails: Float64Array.from([0, 0.5, 0.1, 0, 1, 0.1]), constrained: Uint8Array.from([1, 0]) },
    regions: Float64Array.from([0, 0.5, 1]),
    girths: [{ id: 3, plane: { point: [0, 0.5, 0], normal: [0, 1, 0] }, tilt_deg: [5, 0], target: null }],
    ...(draped !== undefined && { draped }),
  };
}

describe('the project file', () => {
  it('round-trips the work, its edits and the kept drape', () => {
    const text = projectJson(work(true));
    expect(looksLikeProject(text)).toBe(true);
    const back = parseProject(text, 'p.json');
    expect(back.draped).toBe(true);
    expect(Array.from(back.regions!)).toEqual([0, 0.5, 1]);
    expect(Array.from(back.garmentSkeleton!.constrained)).toEqual([1, 0]);
    expect(back.girths[0]).toMatchObject({ id: 3, tilt_deg: [5, 0], target: null });
    expect(Array.from(back.garment.mesh.positions)).toEqual(Array.from(work().garment!.mesh.positions));
  });

  it('leaves the drape out unless it was kept', () => {
    expect(projectJson(work(false))).not.toMatch(/draped/);
    expect(parseProject(projectJson(work()), 'p.json').draped).toBe(false);
  });

  it('refuses a text that is not a project, or a broken one, in one line', () => {
    expectInputError(() => parseProject('{"format":"other"}', 'p.json'), /p\.json is not a garment-fit project/);
    expectInputError(() => parseProject('{', 'p.json'), /p\.json is not valid JSON/);
    const broken = projectJson(work()).replace(/"regions":\{[^}]*\}/, '"regions":[1,2]');
    expectInputError(() => parseProject(broken, 'p.json'), /regions has 2 values, expected 3/);
  });
});
