// What the two hosts of a FitSession share, the app's fit worker (worker/fit.worker.ts) and the
// library's (lib/fit_host.ts): running the stages one at a time, so that each can report
// progress, with the timings summed over the runs; and a failure told as a status name. In
// core (beside the wrapper, on io/types.ts only), so that both layers may use it.
import { CoreError, STAGES, type FitSession, type Stage, type StatusName } from './core';
import { InputError } from '../io/types';

/** Called as each stage starts and ends. */
export type StageListener = (stage: Stage, phase: 'start' | 'end') => void;

/** Per-stage timings (ms) of a run stage by stage, and their total. */
export interface StageTimings {
  stages: Record<string, number>;
  total: number;
}

/**
 * Runs every stage up to `last` with one run() each (stages already up to date cost nothing).
 * Each run reports only the timings of the stages it ran: they are collected, and the totals summed.
 */
export function runStages(session: FitSession, last: Stage, onStage: StageListener): StageTimings {
  const stages: Record<string, number> = {};
  let total = 0;
  for (const stage of STAGES.slice(0, STAGES.indexOf(last) + 1)) {
    onStage(stage, 'start');
    session.run(stage);
    for (const [k, v] of Object.entries(session.report().timings_ms ?? {})) {
      if (k === 'total') total += v;
      else stages[k] = v;
    }
    onStage(stage, 'end');
  }
  return { stages, total };
}

/** The status a failure is reported with: the core's own, 'invalid_argument' for bad input, else 'internal'. */
export function errorStatus(e: unknown): StatusName {
  return e instanceof CoreError ? e.status : e instanceof InputError ? 'invalid_argument' : 'internal';
}

/** A failure as a worker answers it: its status and its one-line message. */
export function errorReply(e: unknown): { status: StatusName; message: string } {
  return { status: errorStatus(e), message: e instanceof Error ? e.message : String(e) };
}
