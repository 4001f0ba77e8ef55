// The app's "Drape" action: the fitted garment settles under gravity, drawn live from the
// frames the worker streams (worker/drape_stream.ts), with progress and Cancel. The kept drape
// becomes the result on screen and in the core (the export takes it); Undo brings the fit
// back, and Redo drapes it again (the drape is made from the fit: the same fit drapes the same
// way). Any new fit (an edit, Fit) drops the drape: it was of the fit before.
import { CancelledError, type FitClient } from '../worker/fit_client';
import type { DrapeFrameMessage, FitOutput } from '../worker/protocol';

/** Time the worker steps between two frames (ms): at most ~66 ms keeps 15 frames a second. */
const FRAME_MS = 40;

export interface DrapeHost {
  readonly client: FitClient;
  /** The fit on screen, or null. */
  fit(): FitOutput | null;
  /** Draws one frame of the garment (no heat map: the distances are not measured per frame). */
  showFrame(positions: Float64Array, normals: Float32Array): void;
  /** Shows a result as the app's fit (the kept drape, or the fit again after Undo). */
  showResult(out: FitOutput, wall_ms: number | null): void;
  progress(label: string | null, fraction: number): void;
  status(line: string): void;
  error(message: string): void;
  changed(): void;
  /** Whether the result is now a kept drape (the work records it: Work.draped). */
  kept(draped: boolean): void;
}

export type DrapeState = 'idle' | 'running' | 'draped';

export class DrapeAction {
  state: DrapeState = 'idle';
  /** Frames drawn by the current (or last) drape, and when the first and the last came (ms). */
  frames = 0;
  private firstFrame = 0;
  private lastFrame = 0;
  private fitBefore: FitOutput | null = null;
  private request = 0;
  private startedAt = 0;
  /** A kept drape was undone and nothing was fitted since: Redo drapes the fit again. */
  private undone = false;

  constructor(private readonly host: DrapeHost) {}

  /** Frames per second the page drew during the last drape (0 before two frames). */
  get fps(): number {
    return this.frames > 1 ? (1000 * (this.frames - 1)) / Math.max(this.lastFrame - this.firstFrame, 1e-3) : 0;
  }

  get running(): boolean {
    return this.state === 'running';
  }

  /** True when the result on screen is a kept drape that Undo can take back. */
  get canUndo(): boolean {
    return this.state === 'draped';
  }

  /** True after Undo took a drape back, until the next fit or drape. */
  get canRedo(): boolean {
    return this.undone && this.state === 'idle';
  }

  /** Drapes the fit on screen; resolves when it is kept, cancelled or failed. */
  async start(): Promise<void> {
    const fit = this.host.fit();
    if (!fit || this.state === 'running') return;
    // A drape of a kept drape starts from the fit again (the core drapes its fit).
    if (this.state === 'idle') this.fitBefore = fit;
    this.state = 'running';
    this.undone = false;
    this.frames = 0;
    this.startedAt = performance.now();
    this.host.progress('Draping: the garment settles under gravity…', 0);
    this.host.status('Draping…');
    this.host.changed();
    let id = 0;
    try {
      const out = await this.host.client.drape((f) => this.frame(id, f), FRAME_MS, (i) => { id = this.request = i; });
      if (this.request !== id || this.state !== 'running') return;   // dropped meanwhile
      if (!out) {
        this.back('Drape cancelled: the fit is back.');
        return;
      }
      this.state = 'draped';
      this.host.showResult(out, performance.now() - this.startedAt);
      this.host.kept(true);
      const d = out.report.drape;
      this.host.status(d ? `Draped in ${d.steps} steps (${(d.ms / 1000).toFixed(1)} s, ${this.fps.toFixed(0)} frames/s)${d.at_rest ? ', at rest' : `, stopped at a cap (still moving ${(100 * d.residual_speed_m_s).toFixed(1)} cm/s)`}. Undo returns to the fit.` : 'Draped.');
    } catch (e) {
      if (this.request !== id || this.state !== 'running') return;
      // The worker was restarted under it (a fit cancelled the hard way): the fit comes back.
      if (e instanceof CancelledError) {
        this.back('Drape cancelled: the fit is back.');
        return;
      }
      this.back(null);
      this.host.error(`The drape failed: ${e instanceof Error ? e.message : String(e)}`);
    } finally {
      if (this.request === id) this.host.progress(null, 0);
      this.host.changed();
    }
  }

  /** Stops a running drape (the fit comes back); false when none runs. */
  cancel(): boolean {
    if (this.state !== 'running') return false;
    void this.host.client.cancelDrape(this.request).catch(() => undefined);
    return true;
  }

  /** Takes back a kept drape (the fit comes back); false when there is none. */
  undo(): boolean {
    if (this.state !== 'draped') return false;
    void this.host.client.discardDrape().catch((e: Error) => this.host.error(`The drape could not be undone: ${e.message}`));
    this.back('Undid: Drape. The fit is back.');
    this.undone = true;
    this.host.changed();
    return true;
  }

  /** Drapes the fit again after Undo took the drape back; false when there is nothing to redo. */
  redo(): boolean {
    if (!this.canRedo) return false;
    void this.start();
    return true;
  }

  /** A new fit is coming: a drape of the old one is dropped (a running one stopped). */
  dropped(): void {
    if (this.state === 'running') void this.host.client.cancelDrape(this.request).catch(() => undefined);
    this.request = 0;
    this.state = 'idle';
    this.fitBefore = null;
    this.undone = false;
    this.host.progress(null, 0);
    this.host.kept(false);
  }

  private frame(id: number, f: DrapeFrameMessage): void {
    if (id !== this.request || this.state !== 'running') return;
    const now = performance.now();
    if (this.frames === 0) this.firstFrame = now;
    this.lastFrame = now;
    this.frames++;
    this.host.showFrame(f.positions, f.normals);
    const still = f.speed_m_s < 0.01 ? ', almost at rest' : `, moving ${(100 * f.speed_m_s).toFixed(1)} cm/s`;
    // The fraction is of the time cap's share a typical drape takes: it moves, then settles.
    this.host.progress(`Draping: step ${f.steps}${still}…`, Math.min(0.95, f.elapsed_ms / (f.elapsed_ms + 3000)));
  }

  // The fit before the drape back on screen.
  private back(line: string | null): void {
    this.state = 'idle';
    this.host.kept(false);
    if (this.fitBefore) this.host.showResult(this.fitBefore, null);
    this.fitBefore = null;
    if (line) this.host.status(line);
  }
}
