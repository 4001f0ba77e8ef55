// Timings the page records about itself, for the speed measurements (tests/e2e/measure.ts reads
// them through the test hook): when the first fit was shown, each edit's time to its re-fit on
// screen, each fit's wall time, and the main thread's long tasks (recorded by main.ts).
import type { FitOutput } from '../worker/protocol';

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
  /** Joint drags: each pointer move -> the first preview of it (or of a later move) drawn (ms). */
  dragPreview_ms: number[];
  /** Of those previews, how many were the complete fit (the pointer had paused). */
  dragPreviewsComplete: number;
  /** Each preview drawn: its time in the worker (ms; the rest of the latency is waiting, transfer, drawing). */
  dragPreviewWorker_ms: number[];
  /** Moves the drag ended before any preview showed (the release's fit shows them). */
  dragMovesUnshown: number;
  /** Whether the preview drawn is the complete fit of the drag's latest move (the pointer rests). */
  dragShowsCompleteFit: boolean;
}

export class PageTelemetry {
  readonly perf: PagePerf = { firstFit_ms: null, editToResult_ms: [], edits: [], fitWall_ms: [], longTasks: [], fitIntervals: [], dragPreview_ms: [], dragPreviewsComplete: 0, dragPreviewWorker_ms: [], dragMovesUnshown: 0, dragShowsCompleteFit: false };
  /** When the edit waiting for its result was released (null: none waits). */
  private released: number | null = null;
  /** Pointer moves of a joint drag not yet shown in a preview (their number and time), and the latest. */
  private moves: { seq: number; t: number }[] = [];
  private latestMove = -1;

  /** An edit was released now: its time runs until a fit is shown. */
  editReleased(): void {
    this.released = performance.now();
  }

  /** A joint drag's pointer move, numbered as its preview will be. */
  dragMoved(seq: number): void {
    this.moves.push({ seq, t: performance.now() });
    this.latestMove = seq;
    this.perf.dragShowsCompleteFit = false;
  }

  /** A preview of move `seq` was drawn now: it shows that move and every one before it. */
  previewDrawn(seq: number, complete: boolean, worker_ms: number): void {
    const now = performance.now();
    this.perf.dragPreviewWorker_ms.push(worker_ms);
    while (this.moves.length && this.moves[0].seq <= seq) this.perf.dragPreview_ms.push(now - this.moves.shift()!.t);
    if (complete) this.perf.dragPreviewsComplete++;
    this.perf.dragShowsCompleteFit = complete && seq === this.latestMove;
  }

  /** The drag ended: its moves no preview showed are not timed. */
  dragEnded(): void {
    this.perf.dragMovesUnshown += this.moves.length;
    this.moves = [];
    this.perf.dragShowsCompleteFit = false;
  }

  /** The edit needs no fit (or it was cancelled): nothing to time. */
  editDropped(): void {
    this.released = null;
  }

  /** A fit came back from the worker, `wall_ms` after it was asked for. */
  fitReturned(wall_ms: number): void {
    this.perf.fitWall_ms.push(wall_ms);
    this.perf.fitIntervals.push({ start: performance.now() - wall_ms, end: performance.now() });
  }

  /** A fit was shown: fitted now (`wall_ms`), or kept from before (null). */
  resultShown(out: FitOutput, wall_ms: number | null): void {
    if (this.perf.firstFit_ms === null) this.perf.firstFit_ms = performance.now();
    if (this.released === null) return;
    const ms = performance.now() - this.released;
    this.perf.editToResult_ms.push(ms);
    this.perf.edits.push({ editToResult_ms: ms, core_ms: wall_ms === null ? 0 : out.report.timings_ms.total ?? 0, worker_ms: wall_ms === null ? 0 : out.worker_ms, cached: wall_ms === null });
    this.released = null;
  }
}
