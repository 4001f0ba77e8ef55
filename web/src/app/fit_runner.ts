// Runs fits in the worker one after the other: an edit made while a fit runs asks for one
// more fit after it (edits in a burst coalesce into that one). A fit shows its result as soon
// as the garment is adjusted; the metrics stage runs after, unless a newer fit supersedes it.
// Reports status and progress.
import { STAGES, type FitReport, type Stage } from '../core/core';
import { CancelledError, type FitClient } from '../worker/fit_client';
import type { FitOutput } from '../worker/protocol';

export interface FitRunnerEvents {
  start(): void;
  progress(stage: Stage, index: number, count: number): void;
  /** The edit state a fit about to start fits (results and metrics come back with it). */
  key(): string;
  result(out: FitOutput, wall_ms: number, key: string): void;
  /** The metrics of the result for `key`, measured after it was shown. */
  metrics(report: FitReport, key: string): void;
  /** A fit failed (not cancelled); the previous result stays on screen. */
  failure(e: Error): void;
  cancelled(): void;
  /** No fit is running or queued any more. */
  idle(): void;
}

export type FitOutcome = 'done' | 'failed' | 'cancelled';

export class FitRunner {
  private running = false;
  private again = false;
  private generation = 0;
  private waiters: ((o: FitOutcome) => void)[] = [];

  constructor(private readonly client: FitClient, private readonly on: FitRunnerEvents) {}

  get busy(): boolean {
    return this.running;
  }

  /** Fits now, or right after the fit in progress; resolves when no fit is left to run. */
  request(): Promise<FitOutcome> {
    const p = new Promise<FitOutcome>((resolve) => this.waiters.push(resolve));
    if (this.running) this.again = true;
    else void this.loop();
    return p;
  }

  cancel(): void {
    if (!this.running) return;
    this.generation++;
    this.again = false;
    this.client.cancel();
  }

  private async loop(): Promise<void> {
    this.running = true;
    const generation = this.generation;
    let outcome: FitOutcome = 'done';
    const progress = (stage: Stage, phase: 'start' | 'end') => {
      if (phase === 'start') this.on.progress(stage, STAGES.indexOf(stage), STAGES.length);
    };
    this.on.start();
    try {
      do {
        this.again = false;
        const key = this.on.key();
        const t0 = performance.now();
        const out = await this.client.fit('adjust', progress);
        if (generation !== this.generation) throw new CancelledError();
        this.on.result(out, performance.now() - t0, key);
        // Only a result still on screen is measured: a newer fit measures its own.
        if (!this.again && this.on.key() === key) {
          const report = await this.client.metrics(progress);
          if (generation !== this.generation) throw new CancelledError();
          this.on.metrics(report, key);
        }
      } while (this.again);
    } catch (e) {
      outcome = e instanceof CancelledError ? 'cancelled' : 'failed';
      if (e instanceof CancelledError) this.on.cancelled();
      else this.on.failure(e as Error);
    } finally {
      this.running = false;
      const waiters = this.waiters;
      this.waiters = [];
      for (const w of waiters) w(outcome);
      this.on.idle();
    }
  }
}
