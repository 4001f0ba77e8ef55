// Blender's cloth simulation beside our drape (issue 18): the same fitted garment on the same
// body, pinned where our drape pins it (the loading regions' t at the garment's nearest body
// vertex within 2 cm), simulated by `blender -b` (Debian's blender package) frame by frame
// until our rest rule holds (max vertex speed under 1 cm/s for 3 frames) or a frame cap.
// Skipped with a line saying so where `blender` is not on the PATH.
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import type { FitSession } from '../../web/src/core/core';
import type { MeshData } from '../../web/src/io/types';

const SCRIPT = new URL('./blender_cloth.py', import.meta.url).pathname;
const PIN_REACH_M = 0.02;

export interface BlenderCloth {
  version: string;
  frames: number;
  at_rest: boolean;
  ms: number;
  median_frame_ms: number;
  max_frame_ms: number;
  residual_speed_m_s: number;
  simulated_s: number;
  pins: number;
  /** Blender's last positions of the garment (#V x 3, the garment's vertex order). */
  positions: Float64Array;
  /** The core's metrics of them. */
  body_crossing_edges: number;
  self_crossing_edges_new: number;
  flipped_faces_local: number;
  garment_inside_body: number;
}

export function blenderVersion(): string | null {
  const r = spawnSync('blender', ['-b', '--factory-startup', '--version'], { encoding: 'utf8', timeout: 60_000 });
  if (r.error || r.status !== 0) return null;
  return /Blender\s+([\d.]+)/.exec(r.stdout)?.[1] ?? 'unknown';
}

// Garment vertices within PIN_REACH_M of a body vertex with region t > 0, weighted by that t
// (a grid of the weighted body vertices, cells of PIN_REACH_M).
function pins(fitted: Float64Array, body: MeshData, regions: Float64Array): [number, number][] {
  const key = (x: number, y: number, z: number) => `${Math.floor(x / PIN_REACH_M)},${Math.floor(y / PIN_REACH_M)},${Math.floor(z / PIN_REACH_M)}`;
  const grid = new Map<string, number[]>();
  const bp = body.positions;
  for (let i = 0; i < regions.length; i++) {
    if (regions[i] <= 0) continue;
    const k = key(bp[3 * i], bp[3 * i + 1], bp[3 * i + 2]);
    (grid.get(k) ?? grid.set(k, []).get(k)!).push(i);
  }
  const out: [number, number][] = [];
  for (let v = 0; v < fitted.length / 3; v++) {
    const [x, y, z] = [fitted[3 * v], fitted[3 * v + 1], fitted[3 * v + 2]];
    let best = PIN_REACH_M * PIN_REACH_M, t = 0;
    for (let dx = -1; dx <= 1; dx++) for (let dy = -1; dy <= 1; dy++) for (let dz = -1; dz <= 1; dz++)
      for (const i of grid.get(key(x + dx * PIN_REACH_M, y + dy * PIN_REACH_M, z + dz * PIN_REACH_M)) ?? []) {
        const d = (bp[3 * i] - x) ** 2 + (bp[3 * i + 1] - y) ** 2 + (bp[3 * i + 2] - z) ** 2;
        if (d < best) [best, t] = [d, regions[i]];
      }
    if (t > 0) out.push([v, Math.min(1, t)]);
  }
  return out;
}

/**
 * Blender's cloth on the session's fitted garment (run 'adjust' first; the session is left as it
 * was). maxFrames at 24 frames a second; the time cap keeps the bench bounded.
 */
export function blenderCloth(s: FitSession, body: MeshData, garment: MeshData, maxFrames = 240, timeoutMs = 600_000): BlenderCloth | string {
  const fitted = s.result();
  const dir = mkdtempSync(join(tmpdir(), 'gf-blender-'));
  try {
    const input = join(dir, 'in.json'), output = join(dir, 'out.bin');
    writeFileSync(input, JSON.stringify({
      body: { positions: Array.from(body.positions), indices: Array.from(body.indices) },
      garment: { positions: Array.from(fitted), indices: Array.from(garment.indices) },
      pins: pins(fitted, body, s.regions()), fps: 24, max_frames: maxFrames, rest_speed_m_s: 0.01,
    }));
    const r = spawnSync('blender', ['-b', '--factory-startup', '--python', SCRIPT, '--', input, output],
      { encoding: 'utf8', timeout: timeoutMs, maxBuffer: 64 << 20 });
    const line = r.stdout?.split('\n').find((l) => l.startsWith('BLENDER_CLOTH '));
    if (!line) return `blender failed (${r.error?.message ?? `exit ${r.status}`}): ${(r.stderr ?? '').trim().split('\n').slice(-2).join(' ')}`;
    const run = JSON.parse(line.slice('BLENDER_CLOTH '.length));
    const bytes = readFileSync(output);
    const last = new Float64Array(new Float32Array(bytes.buffer, bytes.byteOffset, bytes.byteLength / 4));
    const m = s.measure(last);
    return { ...run, positions: last, body_crossing_edges: m.body_crossing_edges, self_crossing_edges_new: m.self_crossing_edges_new, flipped_faces_local: m.flipped_faces_local, garment_inside_body: m.garment_inside_body };
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}
