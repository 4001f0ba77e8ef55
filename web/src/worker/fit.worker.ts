// The fit worker: one FitSession for the page's lifetime (so that the core keeps its cached
// factorizations between edits), driven by the messages of protocol.ts. Requests run one at a
// time in arrival order; a fit reports each stage as it starts and ends.
import { loadCoreBrowser } from '../core/browser';
import type { FitReport, FitSession, GarmentFitCore, Stage } from '../core/core';
import { vertexNormals } from '../io/normals';
import type { MeshData } from '../io/types';
import { errorReply, runStages } from '../core/run_stages';
import { streamDrape } from './drape_stream';
import { HeatDistances } from './heat_distances';
import type { FitOutput, FitRequest, FitResponse } from './protocol';

/** The heat map's range: a garment vertex farther from the body than this is "far" (loose). */
const DISTANCE_CAP_M = 0.05;

class FitWorkerHost {
  private readonly core: Promise<GarmentFitCore>;
  private readonly session: Promise<FitSession>;
  private body: MeshData | null = null;
  private garmentIndices: Uint32Array = new Uint32Array(0);
  /** The heat map's distances to the body (the core's distance field), built once per body. */
  private field: HeatDistances | null = null;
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
        return null;
      case 'setGarment':
        s.setGarment(req.mesh);
        this.garmentIndices = req.mesh.indices;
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
        const c = s.girthCurve(req.plane);
        transfer.push(c.control.buffer);
        return c;
      }
      case 'fit':
        return this.fit(s, core, req.id, req.stage, transfer);
      case 'metrics':
        return this.metrics(s, req.id);
      case 'run':
        s.run(req.stage);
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
    }
  }

  private fit(s: FitSession, core: GarmentFitCore, id: number, last: Stage, transfer: Transferable[]): FitOutput {
    const t0 = performance.now();
    // One run() per stage, for progress.
    const { stages, total } = runStages(s, last, (stage, phase) => this.post({ id, kind: 'progress', stage, phase, ms: performance.now() - t0 }));
    const out = this.output(s, core, t0, transfer);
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
