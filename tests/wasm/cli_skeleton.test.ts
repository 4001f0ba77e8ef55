// `garment-fit skeleton`: the garment's own skeleton written as skeleton JSON with a confidence
// per joint, read back by `fit --garment-skeleton`; a garment with no torso is refused clearly.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import { writeObj } from '../../web/src/io/obj';
import { parseSkeletonJson, skeletonToJson } from '../../web/src/io/skeleton';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
let dir: string;

function run(...args: string[]) {
  const r = spawnSync(process.execPath, [BIN, ...args], { encoding: 'utf8', timeout: 60_000 });
  return { code: r.status, stderr: r.stderr.trim() };
}

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'gf-cli-skeleton-'));
  writeFileSync(join(dir, 'body.obj'), writeObj(cylinderBody(), 'body'));
  writeFileSync(join(dir, 'body.skeleton.json'), skeletonToJson(spineSkeleton()));
  writeFileSync(join(dir, 'garment.obj'), writeObj(cylinderGarment(() => 0.16), 'garment'));
  // A band around the top of the body, above the spine's joints: it surrounds none (a hat).
  writeFileSync(join(dir, 'hat.obj'), writeObj(cylinderGarment(() => 0.17, 0.9, 1.2), 'hat'));
});

const body = () => ['--body', join(dir, 'body.obj'), '--body-skeleton', join(dir, 'body.skeleton.json')];

describe('garment-fit skeleton', () => {
  it('writes the found skeleton with confidences, which fit --garment-skeleton reads', () => {
    const out = join(dir, 'found.json');
    const r = run('skeleton', ...body(), '--garment', join(dir, 'garment.obj'), '--out', out);
    expect(r.code, r.stderr).toBe(0);
    const doc = JSON.parse(readFileSync(out, 'utf8'));
    const confidence: number[] = doc.joints.map((j: { confidence: number }) => j.confidence);
    const heights: number[] = doc.joints.map((j: { position: number[] }) => j.position[1]);
    expect(confidence.length).toBe(spineSkeleton().names.length);
    // Joints within the garment's height are covered; those well above and below are not.
    heights.forEach((y, j) => {
      if (y > 0.3 && y < 0.7) expect(confidence[j], `joint at ${y}`).toBe(1);
      if (y < 0.1 || y > 0.9) expect(confidence[j], `joint at ${y}`).toBe(0);
    });
    expect(doc.covered_joints).toBe(confidence.filter((c) => c >= 0.5).length);
    expect(parseSkeletonJson(readFileSync(out, 'utf8'), 'found.json').names).toEqual(spineSkeleton().names);
    const fitted = join(dir, 'fitted.obj');
    const f = run('fit', ...body(), '--garment', join(dir, 'garment.obj'), '--garment-skeleton', out, '--stages', 'align', '--out', fitted);
    expect(f.code, f.stderr).toBe(0);
    expect(existsSync(fitted)).toBe(true);
  });

  it('refuses a garment that surrounds no torso joint, naming what is missing', () => {
    const out = join(dir, 'hat.json');
    const r = run('skeleton', ...body(), '--garment', join(dir, 'hat.obj'), '--out', out);
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/^garment-fit: no skeleton can be found in this garment: .*torso/);
    expect(r.stderr.split('\n')).toHaveLength(1);
    expect(existsSync(out)).toBe(false);
  });

  it('needs its inputs', () => {
    const r = run('skeleton', ...body(), '--out', join(dir, 'x.json'));
    expect(r.code).toBe(2);
    expect(r.stderr).toMatch(/--garment is required/);
  });
});
