// The application: owns the work (inputs and edits), the history, the viewer, the fit worker
// and the tools, and keeps them in step. Every edit goes: gesture -> command (history) ->
// only the changed input re-sent to the worker -> re-fit (cached stages reused) -> result shown,
// then measured. A state fitted before (undo, redo) shows its kept fit at once.
import * as THREE from 'three';
import type { FitReport, SkinWeights, Stage } from '../core/core';
import { EditCommand, History } from '../editor/history';
import { emptyWork, type BodyInput, type EditSlice, type GarmentInput, type Work } from '../editor/work';
import { replaceObjPositions, writeObj } from '../io/obj';
import { InputError, type MeshData } from '../io/types';
import { JointDragControls } from '../tools/joint_drag';
import { RegionPaintControls } from '../tools/region_paint';
import { byId, download } from '../ui/dom';
import { renderMetrics } from '../ui/metrics_panel';
import { garmentFromMesh, garmentGlbMaps, writeGarmentGlb, type GarmentDocument, type GarmentSkin } from '../io/garment_document';
import { garmentSkin } from '../io/garment_rig';
import type { GltfRig } from '../io/gltf';
import { jointsToShow } from '../viewer/skeleton_view';
import { Viewer, type GarmentLookSource } from '../viewer/viewer';
import { CancelledError, FitClient } from '../worker/fit_client';
import type { FitOutput } from '../worker/protocol';
import { Autosave } from './autosave';
import { DemoLibrary } from './demo';
import { FitRunner, type FitOutcome } from './fit_runner';
import { GirthController } from './girth_controller';
import { skinPositions, turnMatrices } from './pose_preview';
import { snapshot, restore, type LoadedWork } from './project';
import { ResultCache } from './result_cache';

export type FitStatus = 'loading' | 'fitting' | 'done' | 'error';
export type ToolName = 'view' | 'skeleton' | 'paint' | 'girth';

const STAGE_TEXT: Record<Stage, string> = {
  prepare: 'Preparing the garment volume',
  align: 'Aligning the garment skeleton to the body',
  adjust: 'Adjusting contact and penetrations',
  metrics: 'Measuring the fit',
};

/** Timings the page records about itself (read by the speed measurements). */
export interface PagePerf {
  /** performance.now() when the first fit was shown (ms since navigation). */
  firstFit_ms: number | null;
  /** Edit released -> its re-fit shown, per edit (ms). */
  editToResult_ms: number[];
  /** The same edits: core time of the fit shown (ms, 0 when kept from before), worker wall time. */
  edits: { editToResult_ms: number; core_ms: number; worker_ms: number; cached: boolean }[];
  /** Each fit: wall time from request to result in the page (ms). */
  fitWall_ms: number[];
  /** Long tasks on the main thread (PerformanceObserver 'longtask'; start in performance.now() time). */
  longTasks: { start: number; duration: number }[];
  /** When fits ran: from the request to the worker until the result arrived. */
  fitIntervals: { start: number; end: number }[];
}

export class App {
  readonly work: Work = emptyWork();
  readonly history = new History(this.work);
  readonly viewer: Viewer;
  readonly client: FitClient;
  readonly runner: FitRunner;
  readonly demo = new DemoLibrary();
  readonly autosave = new Autosave();
  readonly joints: JointDragControls;
  readonly paint: RegionPaintControls;
  readonly girths: GirthController;
  readonly perf: PagePerf = { firstFit_ms: null, editToResult_ms: [], edits: [], fitWall_ms: [], longTasks: [], fitIntervals: [] };
  status: FitStatus = 'loading';
  tool: ToolName = 'view';
  lastFit: FitOutput | null = null;
  /** The joint turn shown by tryRig (0: none), and the skin weights of the fit it moves. */
  rigAngle = 0;
  private rigWeights: { fit: FitOutput; weights: Promise<SkinWeights> } | null = null;
  lastError: string | null = null;
  /** Message of the last failed fit. */
  lastFailure = '';
  private previousNotes: App['notes'] = { body: [], garment: [] };
  fits = 0;
  /** The core's default loading regions for the current body. */
  defaultRegions: Float64Array | null = null;
  /** What the readers noted about the current inputs (units converted, faces dropped…). */
  notes: { body: string[]; garment: string[] } = { body: [], garment: [] };
  /** Joints with a handle (face, hands, feet and joints far from the garment are hidden). */
  shownJoints: number[] = [];
  private editReleased: number | null = null;
  private fitStarted = 0;
  private jointsEmbedding = 0;
  private readonly results = new ResultCache();
  /** Edit state of the fit on screen (editKey()). */
  private shownKey = '';
  /** Bumped when the inputs change: fits of other inputs never match a key. */
  private inputsGeneration = 0;
  private readonly ids = new WeakMap<object, number>();
  private nextId = 1;
  private resultWaiters: (() => void)[] = [];
  /** Stands for a dragged skeleton the worker is embedding (see jointMoved). */
  private embedding: object | null = null;
  /** Wall time of the fit on screen (ms), null when it was kept from before. */
  private lastWall_ms: number | null = null;
  private elapsedTimer = 0;
  private readonly listeners = new Set<() => void>();
  /** The GLB of each garment document as written at its own positions, with its maps (the look). */
  private readonly looks = new WeakMap<GarmentDocument, Promise<GarmentLookSource>>();

  /** `worker`: the fit worker if the page started it already (it loads the core meanwhile). */
  constructor(container: HTMLElement, worker?: Worker) {
    this.client = new FitClient(worker);
    this.viewer = new Viewer(container);
    this.runner = new FitRunner(this.client, {
      start: () => {
        this.setStatus('fitting');
        this.fitStarted = performance.now();
        byId('progress-time').textContent = '';
        this.elapsedTimer = window.setInterval(() => this.showElapsed(), 500);
      },
      progress: (stage, i, n) => this.showProgress(`${STAGE_TEXT[stage]}… (${i + 1}/${n})`, (i + 0.5) / n),
      key: () => this.editKey(),
      result: (out, wall, key) => this.fitArrived(out, wall, key),
      metrics: (report, key) => this.metricsArrived(report, key),
      failure: (e) => {
        this.lastFailure = e.message;
        this.showError(`The fit failed: ${e.message}`);
        this.setStatus('error', `Fit failed: ${e.message}`);
      },
      cancelled: () => {
        this.editReleased = null;
        if (this.lastFit) this.setStatus('done', 'Fit cancelled: the view shows the last finished fit. Press Fit to run again.');
        else this.setStatus('error', 'Fit cancelled. Press Fit to run it.');
      },
      idle: () => {
        clearInterval(this.elapsedTimer);
        this.showProgress(null, 0);
        this.flushResultWaiters();
        // The last fit was superseded by a kept one (undo during a fit): that one is final.
        if (this.status === 'fitting' && this.lastFit && this.shownKey === this.editKey()) this.setStatus('done', fitSummary(this.work, this.lastFit.report, this.lastWall_ms));
        this.changed();
      },
    });
    this.joints = new JointDragControls(this.viewer, this.viewer.garmentSkeleton, () => this.work.garmentSkeleton);
    this.joints.addEventListener('dragend', (e) => void this.jointMoved(e.heads, e.tails, e.view));
    this.paint = new RegionPaintControls(this.viewer, () => this.regionValues());
    this.paint.addEventListener('dragend', (e) => {
      this.execute(new EditCommand(this.paint.brush.erase ? 'Erase regions' : 'Paint regions', 'regions', this.work.regions, e.after));
    });
    this.girths = new GirthController(this);
    this.history.addEventListener('change', () => this.changed());
  }

  /** Subscribes to any change of state the panels show. */
  onChange(f: () => void): () => void {
    this.listeners.add(f);
    return () => this.listeners.delete(f);
  }

  changed(): void {
    for (const f of this.listeners) f();
  }

  // ---------------------------------------------------------------- start-up and inputs

  /** First load: the autosaved work if there is one, else the demo. */
  async start(): Promise<void> {
    this.setStatus('loading', 'Loading the fitting core and the demo…');
    const saved = await this.autosave.load();
    if (saved) {
      let w: LoadedWork | null = null;
      try {
        w = restore(saved);
      } catch (e) {
        this.showError(`Your autosaved work could not be read (${errorText(e)}); showing the demo instead.`);
      }
      if (w) {
        await this.setWork(w, 'Restored your last work.');
        if (this.status !== 'error') return;
        this.showError(`Your autosaved work could not be fitted again (${this.lastError}); showing the demo instead.`);
      }
    }
    await this.loadDemo();
  }

  /** The demo: default body (or `bodyId`) and the demo dress. */
  async loadDemo(bodyId?: string): Promise<void> {
    this.setStatus('loading', 'Loading the demo…');
    this.notes = { body: [], garment: [] };
    try {
      const index = await this.demo.list();
      const [body, garment] = await Promise.all([this.demo.body(bodyId ?? index.default), this.demo.garment()]);
      performance.mark('gf:demo-ready');
      await this.setWork({ body, garment, garmentSkeleton: null, regions: null, girths: [] }, 'Demo loaded.');
    } catch (e) {
      if (this.lastFit) this.showError(`The demo could not be loaded: ${errorText(e)}`);
      else this.failLoad(`The demo could not be loaded: ${errorText(e)}`);
    }
  }

  /**
   * Replaces everything (a project, the autosave, the demo, a new body or garment) and fits.
   * When the new inputs are refused or cannot be fitted, the previous work comes back.
   */
  async setWork(w: LoadedWork, message: string, what = 'the new input'): Promise<void> {
    const prev = this.work.body && this.work.garment && this.lastFit ? { work: this.currentWork(), notes: this.previousNotes } : null;
    this.setStatus('loading', 'Sending the inputs to the fitting core…');
    await this.restoreLook(w);
    try {
      await this.sendWork(w);
    } catch (e) {
      await this.revert(prev, `${capitalize(what)} was refused: ${sentence(errorText(e))}`);
      return;
    }
    this.setStatus('fitting', message);
    const outcome = await this.refitAndWait();
    if (outcome === 'failed') await this.revert(prev, `${capitalize(what)} could not be fitted: ${sentence(this.lastFailure)}`);
    else this.previousNotes = { ...this.notes };
  }

  private currentWork(): LoadedWork {
    const { body, garment, garmentSkeleton, regions, girths } = this.work;
    return { body: body!, garment: garment!, garmentSkeleton, regions, girths };
  }

  private async sendWork(w: LoadedWork): Promise<void> {
    Object.assign(this.work, w);
    this.history.clear();
    this.girths.reset();
    this.results.clear();
    this.inputsGeneration++;
    // Inputs go to the worker first: it works while the page draws them.
    const sent = [
      this.client.setBody(w.body.mesh, w.body.skeleton, w.body.bindPose),
      this.client.setGarment(w.garment.mesh),
      this.client.setRegions(w.regions),
    ];
    const skeleton = w.garmentSkeleton
      ? this.client.setGarmentSkeleton(w.garmentSkeleton.heads, w.garmentSkeleton.tails).then(() => w.garmentSkeleton!)
      : this.client.autoSkeleton();
    const defaults = this.client.regions().catch(() => null);
    performance.mark('gf:inputs-sent');
    this.showInputs();
    await Promise.all(sent);
    performance.mark('gf:inputs-accepted');
    this.work.garmentSkeleton = await skeleton;
    this.defaultRegions = await defaults;
    performance.mark('gf:skeleton-ready');
    this.girths.sync();
    this.showGarmentSkeleton();
    this.viewer.setRegionValues(this.regionValues());
  }

  // Puts the previous work back (inputs re-sent, re-fitted), or reports the failure when there is none.
  private async revert(prev: { work: LoadedWork; notes: App['notes'] } | null, reason: string): Promise<void> {
    if (!prev) {
      this.failLoad(reason);
      return;
    }
    this.showError(`${reason} The previous body and garment are back.`);
    this.notes = prev.notes;
    try {
      await this.sendWork(prev.work);
      this.setStatus('fitting', 'Fitting the previous work again…');
      await this.refitAndWait();
    } catch (e) {
      this.failLoad(`The previous work could not be restored either: ${errorText(e)}`);
    }
  }

  /** A new body; the garment stays. Skeleton edits and girth targets start over. */
  async setBody(body: BodyInput, warnings: string[] = []): Promise<void> {
    const garment = this.work.garment;
    if (!garment) {
      this.notes.body = warnings;
      this.work.body = body;
      this.showInputs();
      return;
    }
    const sameVertices = this.work.body?.mesh.positions.length === body.mesh.positions.length;
    this.notes.body = warnings;
    await this.setWork(
      { body, garment, garmentSkeleton: null, regions: sameVertices ? this.work.regions : null, girths: this.girths.measuresOnly() },
      `Body ${body.name} loaded.`,
      `body ${body.name}`,
    );
  }

  /** A new garment; the body stays. */
  async setGarment(garment: GarmentInput, warnings: string[] = []): Promise<void> {
    const body = this.work.body;
    if (!body) {
      this.notes.garment = warnings;
      this.work.garment = garment;
      this.showInputs();
      return;
    }
    this.notes.garment = warnings;
    await this.setWork({ body, garment, garmentSkeleton: null, regions: this.work.regions, girths: [] }, `Garment ${garment.name} loaded.`, `garment ${garment.name}`);
  }

  private failLoad(message: string): void {
    this.showError(message);
    this.setStatus('error', message);
  }

  // ---------------------------------------------------------------- edits

  /** Records an edit, sends the changed input to the worker and re-fits. */
  execute(cmd: EditCommand): void {
    this.editReleased = performance.now();
    this.history.execute(cmd);
    this.sync(cmd.slice);
  }

  undo(): void {
    const cmd = this.history.undo();
    if (cmd) {
      this.editReleased = performance.now();
      this.sync(cmd.slice);
      this.setStatus(this.status, `Undid: ${cmd.label}`);
    }
  }

  redo(): void {
    const cmd = this.history.redo();
    if (cmd) {
      this.editReleased = performance.now();
      this.sync(cmd.slice);
      this.setStatus(this.status, `Redid: ${cmd.label}`);
    }
  }

  /** Re-sends one edited input to the worker (the core re-runs only what depends on it). */
  private sync(slice: EditSlice): void {
    const onError = (e: Error) => {
      if (!(e instanceof CancelledError)) this.showError(e.message);
    };
    switch (slice) {
      case 'garmentSkeleton': {
        const s = this.work.garmentSkeleton;
        if (s) this.client.setGarmentSkeleton(s.heads, s.tails).catch(onError);
        this.showGarmentSkeleton();
        break;
      }
      case 'regions':
        this.client.setRegions(this.work.regions).catch(onError);
        this.viewer.setRegionValues(this.regionValues());
        break;
      case 'girths':
        if (!this.girths.sync()) {
          // Only measuring girths changed: nothing for the core to re-fit.
          this.editReleased = null;
          this.changed();
          this.scheduleAutosave();
          return;
        }
        break;
    }
    // The core still gets the input (it re-runs lazily when next asked), but a state fitted
    // before needs no new fit.
    if (!this.showKept()) this.refit();
    this.scheduleAutosave();
  }

  /**
   * Shows the kept fit of the current edit state, if there is one. One that was superseded
   * before it was measured is shown and fitted again (the core re-runs it to measure it).
   */
  private showKept(): boolean {
    const key = this.editKey();
    const out = this.results.get(key);
    if (!out) return false;
    // The core catches up meanwhile (queued before the girth measures, which need it), so the
    // next edit does not pay for the stages this one skipped. Not refit(): its frames would
    // wait for the fit, and the kept one is to show now.
    if (out.report.metrics) this.client.run('adjust').catch(() => undefined);
    else void this.runner.request();
    this.showResult(out, key, null);
    return true;
  }

  /**
   * Fits at once: the worker fits while the page draws the edit (where frames are drawn in
   * software, the edit's frame waits for the result instead: see Viewer.deferFrames).
   */
  private refit(): void {
    void this.refitAndWait();
  }

  private refitAndWait(): Promise<FitOutcome> {
    const outcome = this.runner.request();
    this.viewer.deferFrames(new Promise<void>((resolve) => this.resultWaiters.push(resolve)));
    return outcome;
  }

  private flushResultWaiters(): void {
    const w = this.resultWaiters;
    this.resultWaiters = [];
    for (const f of w) f();
  }

  /**
   * Names the state of the edits a fit depends on: the garment skeleton and regions (by
   * identity: edits replace them, never mutate) and the girth targets (by value).
   */
  editKey(): string {
    const w = this.work;
    return `${this.inputsGeneration}|${this.idOf(this.embedding ?? w.garmentSkeleton)}|${this.idOf(w.regions)}|${this.girths.targetsKey()}`;
  }

  private idOf(o: object | null): number {
    if (!o) return 0;
    let id = this.ids.get(o);
    if (!id) this.ids.set(o, (id = this.nextId++));
    return id;
  }

  /** True while anything is in flight: a fit, a worker request, or a joint being placed. */
  get busy(): boolean {
    return this.runner.busy || this.client.busy || this.jointsEmbedding > 0;
  }

  // The worker embeds the dragged skeleton and fits right after, without a round trip to the
  // page in between: the fit's edit state names the skeleton still on its way by a token,
  // which the embedded skeleton takes over when it arrives.
  private async jointMoved(heads: Float64Array, tails: Float64Array, view: [number, number, number]): Promise<void> {
    const before = this.work.garmentSkeleton;
    this.editReleased = performance.now();
    this.jointsEmbedding++;
    const token = {};
    const embedded = this.client.embedSkeleton(heads, tails, view);
    this.embedding = token;
    this.refit();
    try {
      const after = await embedded;
      this.ids.set(after, this.idOf(token));
      this.embedding = null;
      this.history.execute(new EditCommand('Move joint', 'garmentSkeleton', before, after));
      this.showGarmentSkeleton();
      this.scheduleAutosave();
    } catch (e) {
      // The fit that followed fitted the old skeleton under the token's name: never shown.
      this.embedding = null;
      if (!(e instanceof CancelledError)) this.showError(`The joint could not be placed: ${errorText(e)}`);
      this.showGarmentSkeleton();
    } finally {
      this.jointsEmbedding--;
    }
  }

  /** The automatic garment skeleton, as one undoable edit. */
  async autoSkeleton(): Promise<void> {
    const before = this.work.garmentSkeleton;
    this.editReleased = performance.now();
    try {
      const after = await this.client.autoSkeleton();
      this.history.execute(new EditCommand('Automatic skeleton', 'garmentSkeleton', before, after));
      this.showGarmentSkeleton();
      this.refit();
      this.scheduleAutosave();
    } catch (e) {
      if (!(e instanceof CancelledError)) this.showError(`The automatic skeleton failed: ${errorText(e)}`);
    }
  }

  /** Loading-region values in effect (painted, else the core's defaults). */
  regionValues(): Float64Array | null {
    return this.work.regions ?? this.defaultRegions;
  }

  fit(): void {
    if (!this.work.body || !this.work.garment) {
      this.showError('Load a body and a garment first.');
      return;
    }
    this.refit();
  }

  cancel(): void {
    this.runner.cancel();
  }

  // ---------------------------------------------------------------- output

  /**
   * The fitted garment as a file: GLB (glTF binary; rigged on the body's skeleton when the body
   * is a skinned glTF, so that it animates with it) or OBJ (the input's own OBJ text kept).
   */
  async exportBytes(format: 'glb' | 'obj'): Promise<{ name: string; data: Uint8Array | string; type: string; riggedJoints?: number }> {
    const g = this.work.garment;
    if (!g || !this.lastFit) throw new InputError('there is no fitted garment yet');
    const fitted = { ...g.mesh, positions: this.lastFit.positions };
    const name = `${g.name.replace(/[^\w.-]+/g, '_')}_fitted`;
    if (format === 'glb') {
      // What the view shows: the garment's own file with its materials and textures, fitted
      // (a garment without its file, as a project keeps it, as one plain primitive); rigged on
      // the body's skin (in the body's units, metres), else in the file's own units.
      const skin = this.work.body?.skin;
      const doc = g.document ?? garmentFromMesh(g.mesh, g.name);
      const s = g.document ? g.documentScale ?? 1 : 1;
      const data = skin
        ? await writeGarmentGlb(doc, this.lastFit.positions, { skin: await this.garmentSkin(skin.rig, this.lastFit) })
        : await writeGarmentGlb(doc, s === 1 ? this.lastFit.positions : this.lastFit.positions.map((x) => x / s));
      return { name: `${name}.glb`, data, type: 'model/gltf-binary', ...(skin && { riggedJoints: skin.rig.names.length }) };
    }
    const header = `fitted by garment-fit onto ${this.work.body?.name ?? 'a body'}`;
    const text = g.objText ? replaceObjPositions(g.objText, g.name, this.lastFit.positions) : writeObj(fitted, header);
    return { name: `${name}.obj`, data: text, type: 'text/plain' };
  }

  async export(format: 'glb' | 'obj'): Promise<void> {
    try {
      const f = await this.exportBytes(format);
      download(f.name, f.data as BlobPart, f.type);
      this.setStatus(this.status, f.riggedJoints ? `Exported ${f.name}, rigged on the body's ${f.riggedJoints} joints.` : `Exported ${f.name}.`);
    } catch (e) {
      this.showError(`Export failed: ${(e as Error).message}`);
    }
  }

  scheduleAutosave(): void {
    this.autosave.schedule(() => snapshot(this.work));
  }

  // ---------------------------------------------------------------- tools and display

  setTool(tool: ToolName): void {
    if (tool === this.tool) return;
    const el = this.viewer.container;
    this.joints.disconnect();
    this.paint.disconnect();
    this.girths.controls.disconnect();
    const d = this.viewer.display;
    // Leaving a tool restores what it changed in the display.
    if (this.tool === 'paint') this.viewer.setDisplay({ regions: false, garment: true });
    if (this.tool === 'skeleton') this.viewer.setDisplay({ original: false, skeletons: false });
    this.tool = tool;
    this.viewer.garmentSkeleton.visible = tool === 'skeleton';
    if (tool === 'skeleton') {
      this.viewer.setDisplay({ original: true, skeletons: true });
      this.joints.connect(el);
    } else if (tool === 'paint') {
      this.viewer.setDisplay({ regions: true, garment: false, body: true });
      this.viewer.setRegionValues(this.regionValues());
      this.paint.connect(el);
    } else if (tool === 'girth') {
      if (!d.garment) this.viewer.setDisplay({ garment: true });
      this.girths.controls.connect(el);
    }
    this.girths.showForTool(tool);
    this.viewer.requestRender();
    this.changed();
  }

  showGarmentSkeleton(): void {
    const s = this.work.garmentSkeleton, b = this.work.body;
    if (!s || !b) return;
    const box = this.work.garment ? boxOf(this.work.garment.mesh.positions) : null;
    this.shownJoints = jointsToShow(b.skeleton.names, s.heads, box);
    this.viewer.garmentSkeleton.setSkeleton(s.heads, s.tails, this.shownJoints, s.constrained, s.confidence ?? null);
    // Hidden outside the skeleton tool: then nothing on screen changed.
    if (this.viewer.garmentSkeleton.visible) this.viewer.requestRender();
    this.changed();
  }

  /** A body shown before it is fitted against (the made body as its numbers change). */
  previewBody(mesh: MeshData): void {
    this.viewer.setBody(mesh);
    this.viewer.requestRender();
  }

  private showInputs(): void {
    const { body, garment } = this.work;
    if (body) {
      this.viewer.setBody(body.mesh);
      this.viewer.bodySkeleton.setSkeleton(body.skeleton.heads, body.skeleton.tails, jointsToShow(body.skeleton.names, body.skeleton.heads, null), null);
      this.viewer.frame(boxOf(body.mesh.positions));
    }
    if (garment) {
      this.viewer.setGarment(garment.mesh);
      void this.showLook(garment);
    }
    this.lastFit = null;
    this.changed();
  }

  /** The garment with its file's look (materials, textures), once loaded; plain until then. */
  private async showLook(garment: GarmentInput): Promise<void> {
    try {
      const source = garment.document ? await this.lookOf(garment.document, garment.documentScale ?? 1) : null;
      if (this.work.garment === garment) await this.viewer.setGarmentLook(source);
    } catch (e) {
      if (this.work.garment !== garment) return;
      await this.viewer.setGarmentLook(null);
      this.showError(`The garment's materials could not be shown (${errorText(e)}); it is drawn plain.`);
    }
    this.changed();
  }

  private lookOf(doc: GarmentDocument, unitScale: number): Promise<GarmentLookSource> {
    let p = this.looks.get(doc);
    if (p === undefined) {
      p = writeGarmentGlb(doc, doc.mesh.positions).then((glb) => ({ glb, maps: garmentGlbMaps(doc), fitMesh: doc.mesh, unitScale }));
      this.looks.set(doc, p);
    }
    return p;
  }

  // An autosaved demo garment gets its document back (the demo dress is drafted the same way
  // each time); another garment comes back plain (a project keeps its mesh, not its file).
  private async restoreLook(w: LoadedWork): Promise<void> {
    if (!w.garment.demo || w.garment.document) return;
    try {
      const demo = await this.demo.garment();
      const a = demo.mesh.positions, b = w.garment.mesh.positions;
      if (a.length === b.length && a.every((x, i) => Math.abs(x - b[i]) < 1e-9) && demo.mesh.indices.length === w.garment.mesh.indices.length) {
        w.garment = { ...w.garment, document: demo.document, documentScale: demo.documentScale };
      }
    } catch {
      // The demo's files are missing: the garment is drawn plain.
    }
  }

  // A fit from the worker: kept for undo; shown if the edits are still in the state it fits.
  private fitArrived(out: FitOutput, wall_ms: number, key: string): void {
    this.perf.fitWall_ms.push(wall_ms);
    this.perf.fitIntervals.push({ start: performance.now() - wall_ms, end: performance.now() });
    this.results.set(key, out);
    if (key === this.editKey()) this.showResult(out, key, wall_ms);
  }

  // The metrics of a fit, measured after it was shown.
  private metricsArrived(m: FitReport, key: string): void {
    const out = this.results.get(key);
    if (!out) return;
    const t = out.report.timings_ms;
    const report: FitReport = { ...m, timings_ms: { ...t, metrics: m.timings_ms.metrics ?? 0, total: (t.total ?? 0) + (m.timings_ms.total ?? 0) } };
    const measured = { ...out, report };
    this.results.set(key, measured);
    if (key !== this.shownKey || !this.lastFit) return;
    this.lastFit = measured;
    renderMetrics(byId<HTMLTableElement>('metrics'), report, out.worker_ms, this.girths.targetNames());
    this.setStatus('done', fitSummary(this.work, report, this.lastWall_ms));
  }

  /**
   * Shows the body turned at `joint` by `deg` and the fitted garment moving with it, by the skin
   * weights a rigged export would carry; 0 shows the fit again.
   */
  async tryRig(joint: number, deg: number): Promise<void> {
    const body = this.work.body, fit = this.lastFit;
    if (!body?.skin || !fit) return;
    this.rigAngle = deg;
    if (deg === 0) {
      this.viewer.setBodyPositions(body.mesh.positions);
      this.viewer.setResult(fit.positions, fit.normals, fit.distance, fit.distanceCap_m);
      return;
    }
    const weights = await this.garmentSkinWeights(fit);
    if (this.lastFit !== fit || this.rigAngle !== deg) return;   // a newer fit or turn came meanwhile
    const m = turnMatrices(body.skeleton, joint, deg);
    this.viewer.setBodyPositions(skinPositions(body.mesh.positions, body.skin.weights, m));
    this.viewer.setResult(skinPositions(fit.positions, weights, m), null, null, fit.distanceCap_m);
  }

  private async garmentSkin(rig: GltfRig, fit: FitOutput): Promise<GarmentSkin> {
    const w = await this.garmentSkinWeights(fit);
    return garmentSkin(rig, w.joints, w.weights);
  }

  /** Skin weights of a fit from the rigged body's, asked of the worker once per fit. */
  private async garmentSkinWeights(fit: FitOutput): Promise<SkinWeights> {
    if (this.rigWeights?.fit !== fit) {
      const weights = this.client.skinWeights(this.work.body!.skin!.weights);
      weights.catch(() => { if (this.rigWeights?.weights === weights) this.rigWeights = null; });   // asked again next time
      this.rigWeights = { fit, weights };
    }
    return this.rigWeights.weights;
  }

  /** Shows a fit; `wall_ms` null for a kept one (shown again, not fitted now). */
  private showResult(out: FitOutput, key: string, wall_ms: number | null): void {
    if (this.rigAngle !== 0 && this.work.body) this.viewer.setBodyPositions(this.work.body.mesh.positions);
    this.rigAngle = 0;
    this.lastFit = out;
    this.shownKey = key;
    this.lastWall_ms = wall_ms;
    this.fits++;
    this.viewer.setResult(out.positions, out.normals, out.distance, out.distanceCap_m);
    if (this.perf.firstFit_ms === null) this.perf.firstFit_ms = performance.now();
    if (this.editReleased !== null) {
      const ms = performance.now() - this.editReleased;
      this.perf.editToResult_ms.push(ms);
      this.perf.edits.push({ editToResult_ms: ms, core_ms: wall_ms === null ? 0 : out.report.timings_ms.total ?? 0, worker_ms: wall_ms === null ? 0 : out.worker_ms, cached: wall_ms === null });
      this.editReleased = null;
    }
    this.flushResultWaiters();
    void this.girths.remeasure();
    renderMetrics(byId<HTMLTableElement>('metrics'), out.report, wall_ms === null ? null : out.worker_ms, this.girths.targetNames());
    // Done once measured: a fresh fit's metrics follow (the status says so meanwhile).
    if (out.report.metrics) this.setStatus('done', fitSummary(this.work, out.report, wall_ms));
    else this.setStatus('fitting', fitSummary(this.work, out.report, wall_ms));
    this.scheduleAutosave();
  }

  // ---------------------------------------------------------------- status and messages

  setStatus(status: FitStatus, line?: string): void {
    this.status = status;
    document.documentElement.dataset.fitStatus = status;
    if (line !== undefined) byId('status-line').textContent = line;
    this.changed();
  }

  showError(message: string): void {
    this.lastError = message;
    byId('error-text').textContent = message;
    byId('error').hidden = false;
    this.changed();
  }

  clearError(): void {
    byId('error').hidden = true;
  }

  // A long fit says how long it has been running, so that Cancel is an informed choice.
  private showElapsed(): void {
    const s = (performance.now() - this.fitStarted) / 1000;
    byId('progress-time').textContent = s >= 2 ? `${s.toFixed(0)} s — Cancel stops it` : '';
  }

  private showProgress(label: string | null, fraction: number): void {
    const box = byId('progress');
    box.hidden = label === null;
    if (label !== null) {
      byId('progress-label').textContent = label;
      byId('progress-fill').style.width = `${Math.round(100 * fraction)}%`;
    }
  }
}

function capitalize(s: string): string {
  return s.charAt(0).toUpperCase() + s.slice(1);
}

/** A message as a sentence (ends with a full stop). */
function sentence(s: string): string {
  return /[.!?]$/.test(s.trim()) ? s.trim() : `${s.trim()}.`;
}

function errorText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

export function boxOf(p: ArrayLike<number>): THREE.Box3 {
  const b = new THREE.Box3();
  const v = new THREE.Vector3();
  for (let i = 0; i < p.length; i += 3) b.expandByPoint(v.set(p[i], p[i + 1], p[i + 2]));
  return b;
}

function fitSummary(w: Work, report: FitReport, wall_ms: number | null): string {
  const m = report.metrics;
  const what = `${w.garment?.name ?? 'the garment'} to ${w.body?.name ?? 'the body'}`;
  const parts = [wall_ms === null ? `Fitted ${what} (kept from before).` : `Fitted ${what} in ${Math.round(wall_ms)} ms.`];
  if (m) parts.push(`${(100 * m.garment_inside_body).toFixed(1)} % inside the body, stretch p95 ${(100 * m.edge_strain_p95).toFixed(1)} %.`);
  else parts.push('Measuring…');
  const warnings = report.warnings?.length ?? 0;
  if (warnings) parts.push(`${warnings === 1 ? 'One warning' : `${warnings} warnings`} in the panel.`);
  return parts.join(' ');
}
