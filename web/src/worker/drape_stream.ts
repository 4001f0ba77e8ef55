// The live drape in the worker: the core's drape stepped in slices of about `frameMs`, each
// slice's garment posted as a frame (positions and normals transferred), the event loop let in
// between slices so that a cancel can arrive. The page draws each frame as it comes.
import type { FitSession } from '../core/core';
import { vertexNormals } from '../io/normals';
import type { DrapeFrameMessage, FitOutput } from './protocol';

/** Steps per slice at most; a slice ends sooner when its time is up. */
const MAX_STEPS_PER_FRAME = 1000;

export interface DrapeStreamHost {
  frame(frame: DrapeFrameMessage, transfer: Transferable[]): void;
  /** True once the page asked to stop. */
  cancelled(): boolean;
  /** The session's result, for the reply (started at t0). */
  output(t0: number): FitOutput;
}

/** Drapes the session's fit; the kept drape's output, or null when cancelled (the fit is back). */
export async function streamDrape(s: FitSession, frameMs: number, indices: Uint32Array, host: DrapeStreamHost): Promise<FitOutput | null> {
  if (!(frameMs > 0) || !Number.isFinite(frameMs)) throw new RangeError(`the frame time must be a positive number of ms, got ${frameMs}`);
  const t0 = performance.now();
  if (host.cancelled()) return null;
  s.drapeStart();
  for (;;) {
    const f = s.drapeStep(MAX_STEPS_PER_FRAME, frameMs);
    const normals = vertexNormals({ positions: f.positions, indices });
    host.frame({
      positions: f.positions, normals, steps: f.steps, atRest: f.atRest, speed_m_s: f.speed_m_s,
      maxStep_ms: f.maxStep_ms, elapsed_ms: performance.now() - t0,
    }, [f.positions.buffer, normals.buffer]);
    if (f.done) break;
    await new Promise((resolve) => setTimeout(resolve, 0));
    if (host.cancelled()) {
      s.drapeDiscard();
      return null;
    }
  }
  s.drapeFinish();
  s.run('metrics');
  return host.output(t0);
}
