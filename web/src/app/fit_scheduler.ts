// Which fit the page shows and when it asks for one. Every fit is kept under the edit state it
// fits (its key): a fit that returns while the edits are still in that state is shown, and a
// state fitted before (undo, redo) shows its kept fit at once instead of fitting again. The
// fits themselves run one after the other in FitRunner.
import type { FitReport } from '../core/core';
import type { FitClient } from '../worker/fit_client';
import type { FitOutput } from '../worker/protocol';
import { FitRunner, type FitOutcome, type FitRunnerEvents } from './fit_runner';
import { ResultCache } from './result_cache';

/**
 * What a fit depends on besides the inputs: the garment skeleton and regions (by identity:
 * edits replace them, never mutate) and the girth targets (as text, by value).
 */
export interface EditState {
  skeleton: object | null;
  regions: object | null;
  girths: string;
}

export interface FitSchedulerEvents extends Pick<FitRunnerEvents, 'start' | 'progress' | 'failure' | 'cancelled' | 'idle'> {
  /** A fit came back from the worker, `wall_ms` after it was asked for (shown or not). */
  returned(wall_ms: number): void;
  /** Shows a fit of the current edit state: fitted now (`wall_ms`), or kept from before (null). */
  show(out: FitOutput, wall_ms: number | null): void;
  /** The fit on screen with its metrics, measured after it was shown. */
  measured(out: FitOutput): void;
}

export class FitScheduler {
  readonly runner: FitRunner;
  private readonly results = new ResultCache();
  /** Edit state of the fit on screen (key()). */
  private shownKey = '';
  /** Bumped when the inputs change: fits of other inputs never match a key. */
  private inputsGeneration = 0;
  private readonly ids = new WeakMap<object, number>();
  private nextId = 1;
  /** Stands for a skeleton the worker is still making (see skeletonComing). */
  private coming: object | null = null;
  private resultWaiters: (() => void)[] = [];

  constructor(
    private readonly client: FitClient,
    private readonly deferFrames: (until: Promise<void>) => void,
    private readonly state: () => EditState,
    private readonly on: FitSchedulerEvents,
  ) {
    this.runner = new FitRunner(client, {
      start: () => on.start(),
      progress: (stage, i, n) => on.progress(stage, i, n),
      key: () => this.key(),
      result: (out, wall_ms, key) => this.fitArrived(out, wall_ms, key),
      metrics: (report, key) => this.metricsArrived(report, key),
      failure: (e) => on.failure(e),
      cancelled: () => on.cancelled(),
      idle: () => {
        this.flushResultWaiters();
        on.idle();
      },
    });
  }

  /** Names the edit state a fit depends on (see EditState). */
  key(): string {
    const s = this.state();
    return `${this.inputsGeneration}|${this.idOf(this.coming ?? s.skeleton)}|${this.idOf(s.regions)}|${s.girths}`;
  }

  /** Whether the fit on screen fits the current edit state. */
  get showsCurrent(): boolean {
    return this.shownKey === this.key();
  }

  get busy(): boolean {
    return this.runner.busy;
  }

  /** New inputs: no kept fit is of them. */
  newInputs(): void {
    this.results.clear();
    this.inputsGeneration++;
  }

  /**
   * The worker is making the garment skeleton and fits right after, without a round trip to
   * the page in between: until it arrives, the edit state names it by a token, which the
   * skeleton takes over (skeletonArrived) or which is dropped (skeletonFailed; the fit that
   * followed fitted the old skeleton under the token's name and is never shown).
   */
  skeletonComing(): object {
    this.coming = {};
    return this.coming;
  }

  skeletonArrived(token: object, skeleton: object): void {
    this.ids.set(skeleton, this.idOf(token));
    this.coming = null;
  }

  skeletonFailed(): void {
    this.coming = null;
  }

  /**
   * Shows the kept fit of the current edit state, if there is one. One that was superseded
   * before it was measured is shown and fitted again (the core re-runs it to measure it).
   */
  showKept(): boolean {
    const key = this.key();
    const out = this.results.get(key);
    if (!out) return false;
    // The core catches up meanwhile (queued before the girth measures, which need it), so the
    // next edit does not pay for the stages this one skipped. Not refit(): its frames would
    // wait for the fit, and the kept one is to show now.
    if (out.report.metrics) this.client.run('adjust').catch(() => undefined);
    else void this.runner.request();
    this.shownKey = key;
    this.on.show(out, null);
    this.flushResultWaiters();
    return true;
  }

  /**
   * Fits at once: the worker fits while the page draws the edit (where frames are drawn in
   * software, the edit's frame waits for the result instead: see Viewer.deferFrames).
   */
  refit(): void {
    void this.refitAndWait();
  }

  refitAndWait(): Promise<FitOutcome> {
    const outcome = this.runner.request();
    this.deferFrames(new Promise<void>((resolve) => this.resultWaiters.push(resolve)));
    return outcome;
  }

  cancel(): void {
    this.runner.cancel();
  }

  private flushResultWaiters(): void {
    const w = this.resultWaiters;
    this.resultWaiters = [];
    for (const f of w) f();
  }

  // A fit from the worker: kept for undo; shown if the edits are still in the state it fits.
  private fitArrived(out: FitOutput, wall_ms: number, key: string): void {
    this.on.returned(wall_ms);
    this.results.set(key, out);
    if (key !== this.key()) return;
    this.shownKey = key;
    this.on.show(out, wall_ms);
    this.flushResultWaiters();
  }

  // The metrics of a fit, measured after it was shown.
  private metricsArrived(m: FitReport, key: string): void {
    const out = this.results.get(key);
    if (!out) return;
    const t = out.report.timings_ms;
    const report: FitReport = { ...m, timings_ms: { ...t, metrics: m.timings_ms.metrics ?? 0, total: (t.total ?? 0) + (m.timings_ms.total ?? 0) } };
    const measured = { ...out, report };
    this.results.set(key, measured);
    if (key === this.shownKey) this.on.measured(measured);
  }

  private idOf(o: object | null): number {
    if (!o) return 0;
    let id = this.ids.get(o);
    if (!id) this.ids.set(o, (id = this.nextId++));
    return id;
  }
}
