// garment-fit batch on a small procedural catalogue: a row per pair, resumable after a kill with
// the same outputs as an uninterrupted run, disjoint shards.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import { writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
let dir: string;

const batch = (out: string, ...extra: string[]) =>
  ['batch', '--garments', join(dir, 'garments'), '--bodies', join(dir, 'bodies'), '--out', out, ...extra];

function runBatch(out: string, ...extra: string[]) {
  const r = spawnSync(process.execPath, [BIN, ...batch(out, '--jobs', '2', ...extra)], { encoding: 'utf8', timeout: 120_000 });
  return { code: r.status, stderr: r.stderr };
}

const outputs = (out: string) => readdirSync(out).filter((f) => f.endsWith('.obj')).sort();

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'gf-batch-'));
  mkdirSync(join(dir, 'garments'));
  mkdirSync(join(dir, 'bodies'));
  writeFileSync(join(dir, 'garments/tube16.obj'), writeObj(cylinderGarment(() => 0.16), 'tube'));
  writeFileSync(join(dir, 'garments/tube17.obj'), writeObj(cylinderGarment(() => 0.17, 0.3, 0.7, 21, 30), 'tube'));
  for (const [name, r] of [['slim', 0.14], ['wide', 0.155]] as const) {
    writeFileSync(join(dir, `bodies/${name}.obj`), writeObj(cylinderBody(r), name));
    writeFileSync(join(dir, `bodies/${name}.skeleton.json`), skeletonToJson(spineSkeleton()));
  }
});

describe('garment-fit batch', () => {
  it('fits every pair and writes a summary row per pair', () => {
    const out = join(dir, 'all');
    const r = runBatch(out);
    expect(r.code).toBe(0);
    expect(outputs(out)).toEqual(['tube16__slim.obj', 'tube16__wide.obj', 'tube17__slim.obj', 'tube17__wide.obj']);
    const lines = readFileSync(join(out, 'summary.csv'), 'utf8').trim().split('\n');
    expect(lines[0]).toMatch(/^garment,body,status,ms,garment_inside_body/);
    expect(lines).toHaveLength(5);
    for (const l of lines.slice(1)) expect(l.split(',')[2]).toBe('ok');
    // A second run finds everything done and changes nothing.
    const again = runBatch(out);
    expect(again.code).toBe(0);
    expect(again.stderr).toMatch(/4 of 4 pairs already done/);
  });

  it('finishes the rest after a kill, with the same outputs as an uninterrupted run', async () => {
    const clean = join(dir, 'all');
    const out = join(dir, 'killed');
    const child = spawn(process.execPath, [BIN, ...batch(out, '--jobs', '1')], { stdio: 'ignore' });
    const exited = new Promise((r) => child.on('exit', r));
    // Kill it as soon as its first pair is finished (or give up if it exits on its own).
    await new Promise<void>((resolve) => {
      const t = setInterval(() => {
        if (existsSync(out) && readdirSync(out).some((f) => f.endsWith('.report.json'))) {
          clearInterval(t);
          child.kill('SIGKILL');
          resolve();
        }
      }, 20);
      void exited.then(() => {
        clearInterval(t);
        resolve();
      });
    });
    await exited;
    expect(outputs(out).length).toBeLessThan(4);
    const r = runBatch(out);
    expect(r.code).toBe(0);
    expect(r.stderr).toMatch(/already done, resuming/);
    expect(outputs(out)).toEqual(outputs(clean));
    for (const f of outputs(clean)) expect(readFileSync(join(out, f), 'utf8')).toBe(readFileSync(join(clean, f), 'utf8'));
    expect(readdirSync(out).some((f) => f.endsWith('.partial'))).toBe(false);
  });

  it('splits the pairs into disjoint shards whose summaries add up', () => {
    const out = join(dir, 'shards');
    expect(runBatch(out, '--shard', '1/2').code).toBe(0);
    expect(runBatch(out, '--shard', '2/2').code).toBe(0);
    const rows = (k: number) => readFileSync(join(out, `summary.${k}-of-2.csv`), 'utf8').trim().split('\n').slice(1);
    const a = rows(1), b = rows(2);
    expect(a.length + b.length).toBe(4);
    const key = (l: string) => l.split(',').slice(0, 2).join(',');
    expect(new Set([...a, ...b].map(key)).size).toBe(4);
  });

  it('refuses a bad shard', () => {
    const r = runBatch(join(dir, 'bad'), '--shard', '3/2');
    expect(r.code).not.toBe(0);
    expect(r.stderr).toMatch(/--shard 3\/2/);
  });
});
