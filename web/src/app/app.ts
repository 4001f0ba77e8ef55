// The application: owns the work (inputs and edits), the history, the viewer, the fit worker
// and the tools, and keeps them in step. Every edit goes: gesture -> command (execute(), the
// one way an edit is recorded) -> only the changed input re-sent to the worker -> re-fit
// (cached stages reused) -> result shown, then measured. A state fitted before (undo, redo)
// shows its kept fit at once (FitScheduler). What the page writes into the DOM is in
// ui/status_panel.ts, what it records about its speed in page_perf.ts.
import * as THREE from 'three';
import type { EmbeddedSkeleton, FitReport, Stage } from '../core/core';
import { EditCommand, History } from '../editor/history';
import { emptyWork, type BodyInput, type EditSlice, type GarmentInput, type Work } from '../editor/work';
import type { MeshData } from '../io/types';
import { JointDragControls } from '../tools/joint_drag';
import { RegionPaintControls } from '../tools/region_paint';
import { download } from '../ui/dom';
import { StatusPanel } from '../ui/status_panel';
import { jointsToShow } from '../viewer/skeleton_view';
import { Viewer } from '../viewer/viewer';
import { CancelledError, FitClient } from '../worker/fit_client';
import type { FitOutput, PreviewOutput } from '../worker/protocol';
import { Autosave } from './autosave';
import { DemoLibrary } from './demo';
import { DragPreview } from './drag_preview';
import { DrapeAction } from './drape_action';
import { FitScheduler } from './fit_scheduler';
import type { FitRunner, FitOutcome } from './fit_runner';
import { GarmentExport, type ExportedFile } from './garment_export';
import { GarmentLooks } from './garment_looks';
import { GirthController } from './girth_controller';
import { PageTelemetry, type PagePerf } from './page_perf';
import { skinPositions, turnMatrices } from './pose_preview';
import { snapshot, restore, type LoadedWork } from './project';
import type { ToolName } from './tool_name';

export type { PagePerf } from './page_perf';
export type { ToolName } from './tool_name';
export type FitStatus = 'loading' | 'fitting' | 'done' | 'error';

const STAGE_TEXT: Record<Stage, string> = {
  prepare: 'Preparing the garment volume',
  align: 'Aligning the garment skeleton to the body',
  adjust: 'Adjusting contact and penetrations',
  metrics: 'Measuring the fit',
};

/** What the readers noted about the inputs (units converted, faces dropped…). */
type InputNotes = { body: string[]; garment: string[] };

export class App {
  readonly work: Work = emptyWork();
  readonly history = new History(this.work);
  readonly viewer: Viewer;
  readonly client: FitClient;
  readonly demo = new DemoLibrary();
  readonly autosave = new Autosave();
  readonly joints: JointDragControls;
  readonly paint: RegionPaintControls;
  readonly girths: GirthController;
  readonly drape: DrapeAction;
  status: FitStatus = 'loading';
  tool: ToolName = 'view';
  lastFit: FitOutput | null = null;
  /** The joint turn shown by tryRig (0: none). */
  rigAngle = 0;
  lastError: string | null = null;
  /** Message of the last failed fit. */
  lastFailure = '';
  fits = 0;
  /** The core's default loading regions for the current body. */
  defaultRegions: Float64Array | null = null;
  /** What the readers noted about the current inputs (units converted, faces dropped…). */
  notes: InputNotes = { body: [], garment: [] };
  /** Joints with a handle (face, hands, feet and joints far from the garment are hidden). */
  shownJoints: number[] = [];
  private previousNotes: InputNotes = { body: [], garment: [] };
  private readonly scheduler: FitScheduler;
  private readonly panel = new StatusPanel();
  private readonly telemetry = new PageTelemetry();
  private readonly output: GarmentExport;
  private readonly looks = new GarmentLooks(this.demo);
  private readonly dragPreview: DragPreview;
  private jointsEmbedding = 0;
  /** Wall time of the fit on screen (ms), null when it was kept from before. */
  private lastWall_ms: number | null = null;
  private readonly listeners = new Set<() => void>();

  /** `worker`: the fit worker if the page started it already (it loads the core meanwhile). */
  constructor(container: HTMLElement, worker?: Worker) {
    this.client = new FitClient(worker);
    this.viewer = new Viewer(container);
    this.output = new GarmentExport(this.client);
    this.scheduler = new FitScheduler(this.client, (until) => this.viewer.deferFrames(until), () => ({
      skeleton: this.work.garmentSkeleton, regions: this.work.regions, girths: this.girths.targetsKey(),
    }), {
      start: () => {
        this.drape.dropped();
        this.setStatus('fitting');
        this.panel.fitStarted();
      },
      progress: (stage, i, n) => this.panel.progress(`${STAGE_TEXT[stage]}… (${i + 1}/${n})`, (i + 0.5) / n),
      returned: (wall_ms) => this.telemetry.fitReturned(wall_ms),
      show: (out, wall_ms) => {
        this.drape.dropped();
        this.showResult(out, wall_ms);
      },
      measured: (out) => this.showMeasured(out),
      failure: (e) => {
        this.lastFailure = e.message;
        this.showError(`The fit failed: ${e.message}`);
        this.setStatus('error', `Fit failed: ${e.message}`);
      },
      cancelled: () => {
        this.telemetry.editDropped();
        if (this.lastFit) this.setStatus('done', 'Fit cancelled: the view shows the last finished fit. Press Fit to run again.');
        else this.setStatus('error', 'Fit cancelled. Press Fit to run it.');
      },
      idle: () => {
        this.panel.fitsEnded();
        // The last fit was superseded by a kept one (undo during a fit): that one is final.
        if (this.status === 'fitting' && this.lastFit && this.scheduler.showsCurrent) this.setStatus('done', fitSummary(this.work, this.lastFit.report, this.lastWall_ms));
        this.changed();
      },
    });
    this.joints = new JointDragControls(this.viewer, this.viewer.garmentSkeleton, () => this.work.garmentSkeleton);
    // While a joint is dragged the garment follows each move (DragPreview), once there is a fit.
    this.dragPreview = new DragPreview(this.client, (out, seq) => this.showPreview(out, seq), () => this.viewer.display.heatmap);
    this.joints.addEventListener('dragstart', () => {
      if (this.lastFit) this.dragPreview.begin();
    });
    this.joints.addEventListener('drag', (e) => {
      if (this.dragPreview.dragging) this.telemetry.dragMoved(this.dragPreview.move(e));
    });
    this.joints.addEventListener('dragcancel', () => this.dropDragPreview());
    this.joints.addEventListener('dragend', (e) => {
      this.dragPreview.stop();
      this.telemetry.dragEnded();
      this.telemetry.editReleased();
      void this.skeletonFromWorker('Move joint', this.client.embedSkeleton(e.heads, e.tails, e.view), 'The joint could not be placed');
    });
    this.paint = new RegionPaintControls(this.viewer, () => this.regionValues());
    this.paint.addEventListener('dragend', (e) => {
      this.execute(new EditCommand(this.paint.brush.erase ? 'Erase regions' : 'Paint regions', 'regions', this.work.regions, e.after));
    });
    this.girths = new GirthController({
      viewer: this.viewer,
      girths: () => this.work.girths,
      hasFit: () => this.lastFit !== null,
      tool: () => this.tool,
      execute: (cmd) => this.execute(cmd),
      changed: () => this.changed(),
      showError: (message) => this.showError(message),
      setGirths: (targets) => this.client.setGirths(targets),
      girthCurve: (plane) => this.client.girthCurve(plane),
      girthCurveSampler: (samples) => this.client.girthCurveSampler(samples),
    });
    this.drape = new DrapeAction({
      client: this.client,
      fit: () => this.lastFit,
      showFrame: (positions, normals) => this.viewer.setResult(positions, normals, null, 0),
      showResult: (out, wall_ms) => this.showResult(out, wall_ms),
      progress: (label, fraction) => this.panel.progress(label, fraction),
      status: (line) => this.setStatus(this.status, line),
      error: (message) => this.showError(message),
      changed: () => this.changed(),
      kept: (draped) => {
        if (!!this.work.draped === draped) return;
        this.work.draped = draped;
        this.scheduleAutosave();
      },
    });
    // Asked now, so that the worker answers as soon as the core is loaded.
    this.girths.loadCurves().catch(() => undefined);
    this.history.addEventListener('change', () => this.changed());
  }

  /** Timings the page records about itself (read by the speed measurements). */
  get perf(): PagePerf {
    return this.telemetry.perf;
  }

  /** Runs the fits in the worker, one after the other. */
  get runner(): FitRunner {
    return this.scheduler.runner;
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
    await this.looks.restore(w);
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
    // Work saved with its drape kept: the fit is draped again (the first fit dropped the flag).
    if (w.draped && outcome !== 'failed' && this.lastFit) await this.drape.start();
  }

  private currentWork(): LoadedWork {
    const { body, garment, garmentSkeleton, regions, girths } = this.work;
    return { body: body!, garment: garment!, garmentSkeleton, regions, girths };
  }

  private async sendWork(w: LoadedWork): Promise<void> {
    Object.assign(this.work, w);
    this.history.clear();
    this.girths.reset();
    this.scheduler.newInputs();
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
    await this.girths.loadCurves();
    this.girths.sync();
    this.showGarmentSkeleton();
    this.viewer.setRegionValues(this.regionValues());
  }

  // Puts the previous work back (inputs re-sent, re-fitted), or reports the failure when there is none.
  private async revert(prev: { work: LoadedWork; notes: InputNotes } | null, reason: string): Promise<void> {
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

  /**
   * The one way an edit is recorded: into the history (undo, redo), then the changed input is
   * sent to the worker and re-fitted. `inWorker`: the worker made it (a garment skeleton it
   * embedded or placed) and the fit of it is under way, so only the page catches up.
   */
  execute(cmd: EditCommand, inWorker = false): void {
    if (!inWorker) this.telemetry.editReleased();
    this.history.execute(cmd);
    if (!inWorker) {
      this.sync(cmd.slice);
      return;
    }
    this.showGarmentSkeleton();
    this.scheduleAutosave();
  }

  undo(): void {
    if (this.drape.undo()) return;
    const cmd = this.history.undo();
    if (cmd) {
      this.telemetry.editReleased();
      this.sync(cmd.slice);
      this.setStatus(this.status, `Undid: ${cmd.label}`);
    }
  }

  redo(): void {
    if (this.drape.redo()) return;
    const cmd = this.history.redo();
    if (cmd) {
      this.telemetry.editReleased();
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
          this.telemetry.editDropped();
          this.changed();
          this.scheduleAutosave();
          return;
        }
        break;
    }
    // The core still gets the input (it re-runs lazily when next asked), but a state fitted
    // before needs no new fit.
    if (!this.scheduler.showKept()) this.refit();
    this.scheduleAutosave();
  }

  private refit(): void {
    this.scheduler.refit();
  }

  private refitAndWait(): Promise<FitOutcome> {
    return this.scheduler.refitAndWait();
  }

  /** Names the state of the edits a fit depends on (FitScheduler.key). */
  editKey(): string {
    return this.scheduler.key();
  }

  /** True while anything is in flight: a fit, a worker request, or a joint being placed. */
  get busy(): boolean {
    return this.scheduler.busy || this.client.busy || this.jointsEmbedding > 0;
  }

  // A garment skeleton the worker makes (a dragged one embedded, or the automatic one), as one
  // undoable edit. The worker fits right after it, without a round trip to the page in between
  // (FitScheduler.skeletonComing).
  private async skeletonFromWorker(label: string, made: Promise<EmbeddedSkeleton>, failure: string): Promise<void> {
    const before = this.work.garmentSkeleton;
    this.jointsEmbedding++;
    const token = this.scheduler.skeletonComing();
    this.refit();
    try {
      const after = await made;
      this.scheduler.skeletonArrived(token, after);
      this.execute(new EditCommand(label, 'garmentSkeleton', before, after), true);
    } catch (e) {
      this.scheduler.skeletonFailed();
      if (!(e instanceof CancelledError)) this.showError(`${failure}: ${errorText(e)}`);
      this.showGarmentSkeleton();
    } finally {
      this.jointsEmbedding--;
    }
  }

  /** The automatic garment skeleton, as one undoable edit. */
  async autoSkeleton(): Promise<void> {
    this.telemetry.editReleased();
    await this.skeletonFromWorker('Automatic skeleton', this.client.autoSkeleton(), 'The automatic skeleton failed');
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
    if (this.drape.cancel()) return;
    this.scheduler.cancel();
  }

  // ---------------------------------------------------------------- output

  /**
   * The fitted garment as a file: GLB (glTF binary; rigged on the body's skeleton when the body
   * is a skinned glTF, so that it animates with it) or OBJ (the input's own OBJ text kept).
   */
  exportBytes(format: 'glb' | 'obj'): Promise<ExportedFile> {
    return this.output.file(this.work, this.lastFit, format);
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
      const source = garment.document ? await this.looks.lookOf(garment.document, garment.documentScale ?? 1) : null;
      if (this.work.garment === garment) await this.viewer.setGarmentLook(source);
    } catch (e) {
      if (this.work.garment !== garment) return;
      await this.viewer.setGarmentLook(null);
      this.showError(`The garment's materials could not be shown (${errorText(e)}); it is drawn plain.`);
    }
    this.changed();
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
    const weights = await this.output.skinWeights(fit, body.skin.weights);
    if (this.lastFit !== fit || this.rigAngle !== deg) return;   // a newer fit or turn came meanwhile
    const m = turnMatrices(body.skeleton, joint, deg);
    this.viewer.setBodyPositions(skinPositions(body.mesh.positions, body.skin.weights, m));
    this.viewer.setResult(skinPositions(fit.positions, weights, m), null, null, fit.distanceCap_m);
  }

  /** Shows a fit; `wall_ms` null for a kept one (shown again, not fitted now). */
  private showResult(out: FitOutput, wall_ms: number | null): void {
    if (this.rigAngle !== 0 && this.work.body) this.viewer.setBodyPositions(this.work.body.mesh.positions);
    this.rigAngle = 0;
    this.lastFit = out;
    this.lastWall_ms = wall_ms;
    this.fits++;
    this.viewer.setResult(out.positions, out.normals, out.distance, out.distanceCap_m);
    this.telemetry.resultShown(out, wall_ms);
    void this.girths.remeasure();
    this.panel.metrics(out.report, wall_ms === null ? null : out.worker_ms, this.girths.targetNames());
    // Done once measured: a fresh fit's metrics follow (the status says so meanwhile).
    if (out.report.metrics) this.setStatus('done', fitSummary(this.work, out.report, wall_ms));
    else this.setStatus('fitting', fitSummary(this.work, out.report, wall_ms));
    this.scheduleAutosave();
  }

  // A joint drag's preview: drawn, not kept (the release's fit is the edit's result).
  private showPreview(out: PreviewOutput, seq: number): void {
    if (this.rigAngle !== 0 && this.work.body) this.viewer.setBodyPositions(this.work.body.mesh.positions);
    this.rigAngle = 0;
    this.viewer.setResult(out.positions, out.normals, out.distance, out.distanceCap_m);
    // Timed once drawn: the viewer draws in the next animation frame, before this callback.
    requestAnimationFrame(() => this.telemetry.previewDrawn(seq, out.complete, out.worker_ms));
  }

  // A drag dropped mid-way: the worker's session goes back to the skeleton of the fit on screen.
  private dropDragPreview(): void {
    const sent = this.dragPreview.sent;
    this.dragPreview.stop();
    this.telemetry.dragEnded();
    const s = this.work.garmentSkeleton;
    if (!sent || !s) return;
    this.client.setGarmentSkeleton(s.heads, s.tails).catch(() => undefined);
    if (this.lastFit) this.viewer.setResult(this.lastFit.positions, this.lastFit.normals, this.lastFit.distance, this.lastFit.distanceCap_m);
  }

  // The fit on screen, now with its metrics.
  private showMeasured(measured: FitOutput): void {
    if (!this.lastFit) return;
    this.lastFit = measured;
    this.panel.metrics(measured.report, measured.worker_ms, this.girths.targetNames());
    this.setStatus('done', fitSummary(this.work, measured.report, this.lastWall_ms));
  }

  // ---------------------------------------------------------------- status and messages

  setStatus(status: FitStatus, line?: string): void {
    this.status = status;
    this.panel.status(status, line);
    this.changed();
  }

  showError(message: string): void {
    this.lastError = message;
    this.panel.error(message);
    this.changed();
  }

  clearError(): void {
    this.panel.clearError();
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
