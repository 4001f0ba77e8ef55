// The page's status: the status line (and <html data-fit-status>, which the browser tests wait
// on), the error box, the progress bar with a long fit's running time, and the metrics table.
// The app says what happened; this is where it is written into the page.
import type { FitReport } from '../core/core';
import { byId } from './dom';
import { renderMetrics } from './metrics_panel';

export class StatusPanel {
  private fitStart = 0;
  private elapsedTimer = 0;

  /** `line`: the status line's new text (kept when absent). */
  status(status: string, line?: string): void {
    document.documentElement.dataset.fitStatus = status;
    if (line !== undefined) byId('status-line').textContent = line;
  }

  error(message: string): void {
    byId('error-text').textContent = message;
    byId('error').hidden = false;
  }

  clearError(): void {
    byId('error').hidden = true;
  }

  /** A fit started: its running time shows once it is long. */
  fitStarted(): void {
    this.fitStart = performance.now();
    byId('progress-time').textContent = '';
    this.elapsedTimer = window.setInterval(() => this.showElapsed(), 500);
  }

  /** No fit runs any more: the progress bar goes. */
  fitsEnded(): void {
    clearInterval(this.elapsedTimer);
    this.progress(null, 0);
  }

  /** The progress bar: `label` and the done `fraction`; null hides it. */
  progress(label: string | null, fraction: number): void {
    const box = byId('progress');
    box.hidden = label === null;
    if (label !== null) {
      byId('progress-label').textContent = label;
      byId('progress-fill').style.width = `${Math.round(100 * fraction)}%`;
    }
  }

  metrics(report: FitReport, worker_ms: number | null, girthNames: string[]): void {
    renderMetrics(byId<HTMLTableElement>('metrics'), report, worker_ms, girthNames);
  }

  // A long fit says how long it has been running, so that Cancel is an informed choice.
  private showElapsed(): void {
    const s = (performance.now() - this.fitStart) / 1000;
    byId('progress-time').textContent = s >= 2 ? `${s.toFixed(0)} s — Cancel stops it` : '';
  }
}
