// The fit worker: one FitSession for the page's lifetime (so that the core keeps its cached
// factorizations between edits), driven by the messages of protocol.ts. Requests run one at a
// time in arrival order; a fit reports each stage as it starts and ends.
import { loadCoreBrowser } from '../core/browser';
import type { FitReport, FitSession, GarmentFitCore, Stage } from '../core/core';
import { vertexNormals } from '../io/normals';
import type { MeshData } from '../io/types';
import { errorReply, runStages } from '../core/run_stages';
import { AdjustmentCarry } from './adjustment_carry';
import { streamDrape } from './drape_stream';
import { HeatDistances } from './heat_distances';
import type { FitOutput, FitRequest, FitResponse, PreviewOutput } from './protocol';

/** The heat map's range: a garment vertex farther from the body than this is "far" (loose). */
const DISTANCE_CAP_M = 0.05;

class FitWorkerHost {
  private readonly core: Promise<GarmentFitCore>;
  private readonly session: Promise<FitSession>;
  private body: MeshData | null = null;
  private garmentIndices: Uint32Array = new Uint32Array(0);
  /** The heat map's distances to the body (the core's distance field), built once per body. */
  private field: HeatDistances | null = null;
  /** The last complete fit's adjustment, carried onto a joint drag's previews. */
  private readonly carry = new AdjustmentCarry();
  /** The session's alignment as its align stage last gave it (null: not known here). */
  private aligned: Float64Array | null = null;
  private queue: Promise<void> = Promise.resolve();
  private pending = 0;
  /** Ids of drape requests to stop (a drapeCancel may come before its drape starts). */
  private readonly cancelledDrapes = new Set<number>();

  constructor(private readonly post: (r: FitResponse, transfer?: Transferable[]) => void) {
    this.core = loadCoreBrowser();
    this.session = this.core.then((core) => core.createSession());
  }

  receive(req: FitRequest): void {
    if (req.op === 'drapeCancel') {
      // Not queued: the drape it stops is the request being handled (or one queued).
      this.cancelledDrapes.add(req.drape);
      this.post({ id: req.id, kind: 'ok', value: null });
      return;
    }
    // Chained so that the first requests wait for the core to load, and order is kept.
    this.pending++;
    this.queue = this.queue.then(() => this.handle(req)).then(() => {
      if (--this.pending === 0) setTimeout(() => void this.whenIdle().catch(() => undefined), 0);
    });
  }

  // Idle with a new body: its distance field is built now rather than in the first fit (a
  // failure here is the first fit's to report).
  private async whenIdle(): Promise<void> {
    if (this.pending !== 0 || this.field || !this.body) return;
    const core = await this.core;
    if (this.pending === 0) this.bodyField(core);
  }

  private bodyField(core: GarmentFitCore): HeatDistances | null {
    if (!this.field && this.body) this.field = new HeatDistances(core.createDistanceField(this.body), DISTANCE_CAP_M);
    return this.field;
  }

  private async handle(req: FitRequest): Promise<void> {
    try {
      const s = await this.session;
      const transfer: Transferable[] = [];
      const value = await this.execute(s, await this.core, req, transfer);
      this.post({ id: req.id, kind: 'ok', value }, transfer);
    } catch (e) {
      this.post({ id: req.id, kind: 'error', ...errorReply(e) });
    }
  }

  private execute(s: FitSession, core: GarmentFitCore, req: FitRequest, transfer: Transferable[]): unknown | Promise<unknown> {
    switch (req.op) {
      case 'setBody':
        s.setBody(req.mesh);
        s.setBodySkeleton(req.skeleton);
        s.setBodyBindPose(req.bindPose ?? null);
        this.body = { positions: req.mesh.positions, indices: req.mesh.indices };
        this.field?.dispose();
        this.field = null;
        this.carry.clear();
        this.aligned = null;
        return null;
      case 'setGarment':
        s.setGarment(req.mesh);
        this.garmentIndices = req.mesh.indices;
        this.carry.clear(req.mesh.indices);
        this.aligned = null;
        return null;
      case 'setGarmentSkeleton':
        s.setGarmentSkeleton(req.heads, req.tails);
        return null;
      case 'autoSkeleton':
        return withTransfer(s.autoGarmentSkeleton(), transfer);
      case 'embedSkeleton':
        return withTransfer(s.embedGarmentSkeleton(req.heads, req.tails, req.view), transfer);
      case 'garmentSkeleton':
        return withTransfer(s.garmentSkeleton(), transfer);
      case 'setRegions':
        s.setRegions(req.t);
        return null;
      case 'regions': {
        const t = s.regions();
        transfer.push(t.buffer);
        return t;
      }
      case 'setGirths':
        s.setGirths(req.girths);
        return null;
      case 'girthCurve': {
        const c = this.untracked(s, () => s.girthCurve(req.plane));
        transfer.push(c.control.buffer);
        return c;
      }
      case 'fit':
        return this.fit(s, core, req.id, req.stage, transfer);
      case 'metrics':
        return this.metrics(s, req.id);
      case 'run':
        this.untracked(s, () => s.run(req.stage));
        return null;
      case 'skinWeights': {
        const w = s.skinWeights(req.body);
        transfer.push(w.joints.buffer, w.weights.buffer);
        return w;
      }
      case 'girthCurveWeights': {
        const w = core.girthCurveWeights(req.controlPoints, req.samples);
        transfer.push(w.buffer);
        return w;
      }
      case 'drape':
        return streamDrape(s, req.frameMs, this.garmentIndices, {
          frame: (frame, t) => this.post({ id: req.id, kind: 'frame', frame }, t),
          cancelled: () => this.cancelledDrapes.has(req.id),
          output: (t0) => this.output(s, core, t0, transfer),
        }).finally(() => this.cancelledDrapes.delete(req.id));
      case 'drapeCancel':
        return null;
      case 'drapeDiscard':
        s.drapeDiscard();
        return null;
      case 'preview':
        return this.preview(s, core, req, transfer);
    }
  }

  private fit(s: FitSession, core: GarmentFitCore, id: number, last: Stage, transfer: Transferable[]): FitOutput {
    const t0 = performance.now();
    // One run() per stage, for progress; the alignment is kept when it ran (for the carry).
    let aligned: Float64Array | null = null;
    const { stages, total } = runStages(s, last, (stage, phase) => {
      if (stage === 'align' && phase === 'end') aligned = s.result();
      this.post({ id, kind: 'progress', stage, phase, ms: performance.now() - t0 });
    });
    if (stages.align_solve !== undefined) this.aligned = aligned;
    const out = this.output(s, core, t0, transfer);
    const adjusted = stages.adjust !== undefined || stages.ease !== undefined;
    if (adjusted && this.aligned?.length === out.positions.length) this.carry.remember(this.aligned, out.positions);
    out.report.timings_ms = { ...stages, total };
    return out;
  }

  // The session's result as the page shows it: positions, normals, heat-map distances, report.
  private output(s: FitSession, core: GarmentFitCore, t0: number, transfer: Transferable[]): FitOutput {
    const positions = s.result();
    const field = this.bodyField(core);
    const distance = field ? field.of(positions) : new Float32Array(positions.length / 3);
    // Normals here too: the page then only copies arrays into the garment's geometry.
    const normals = vertexNormals({ positions, indices: this.garmentIndices });
    transfer.push(positions.buffer, normals.buffer, distance.buffer);
    const report = s.report();
    return { positions, normals, distance, distanceCap_m: DISTANCE_CAP_M, report, worker_ms: performance.now() - t0 };
  }

  // Runs a request that may align the garment without telling this host the alignment: the
  // one it knew is then no longer the session's.
  private untracked<T>(s: FitSession, f: () => T): T {
    const aligned = s.report().stages_done >= 2;
    const value = f();
    if (!aligned) this.aligned = null;
    return value;
  }

  // A joint drag's preview (protocol.ts 'preview'): the alignment exact, the adjustment carried
  // from the last complete fit, or run when the drag paused.
  private preview(s: FitSession, core: GarmentFitCore, req: Extract<FitRequest, { op: 'preview' }>, transfer: Transferable[]): PreviewOutput {
    const t0 = performance.now();
    s.embedGarmentSkeleton(req.heads, req.tails, req.view);
    s.run('align');
    const r = s.report();
    let positions: Float64Array;
    let complete = true;
    if (r.stages_done >= 3) {
      positions = s.result();   // the skeleton did not change: its fit is the one in place
    } else {
      if (r.timings_ms.align_solve !== undefined) this.aligned = s.result();
      const aligned = this.aligned;
      if (req.complete || !aligned) {
        s.run('adjust');
        positions = s.result();
        if (aligned) this.carry.remember(aligned, positions);
      } else {
        positions = this.carry.carry(aligned);
        complete = false;
      }
    }
    const field = req.heat ? this.bodyField(core) : null;
    const distance = field ? field.of(positions) : null;
    const normals = vertexNormals({ positions, indices: this.garmentIndices });
    transfer.push(positions.buffer, normals.buffer);
    if (distance) transfer.push(distance.buffer);
    return { positions, normals, distance, distanceCap_m: DISTANCE_CAP_M, complete, worker_ms: performance.now() - t0 };
  }

  // The metrics stage on its own: the page shows a fit first and measures it after, so an
  // edit's result does not wait for numbers only the panel reads.
  private metrics(s: FitSession, id: number): FitReport {
    const t0 = performance.now();
    this.post({ id, kind: 'progress', stage: 'metrics', phase: 'start', ms: 0 });
    s.run('metrics');
    this.post({ id, kind: 'progress', stage: 'metrics', phase: 'end', ms: performance.now() - t0 });
    return s.report();
  }
}

function withTransfer<T extends { heads: Float64Array; tails: Float64Array; constrained: Uint8Array }>(v: T, transfer: Transferable[]): T {
  transfer.push(v.heads.buffer, v.tails.buffer, v.constrained.buffer);
  return v;
}

const scope = self as unknown as DedicatedWorkerGlobalScope;
const host = new FitWorkerHost((r, transfer) => scope.postMessage(r, transfer ?? []));
scope.onmessage = (e: MessageEvent<FitRequest>) => host.receive(e.data);
