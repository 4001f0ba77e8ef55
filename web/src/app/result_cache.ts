// Fits of recent edit states, so that undo and redo (and an edit that returns to an earlier
// state) show a fit already computed at once instead of fitting again. The key names the
// state of the edits (FitScheduler.key); least recently used entries go first.
import type { FitOutput } from '../worker/protocol';

export class ResultCache {
  private readonly entries = new Map<string, FitOutput>();

  /** `capacity`: fits kept (a demo fit is ~100 kB: positions and distances). */
  constructor(private readonly capacity = 16) {}

  get(key: string): FitOutput | undefined {
    const out = this.entries.get(key);
    if (out) this.set(key, out);
    return out;
  }

  set(key: string, out: FitOutput): void {
    this.entries.delete(key);
    this.entries.set(key, out);
    for (const k of this.entries.keys()) {
      if (this.entries.size <= this.capacity) break;
      this.entries.delete(k);
    }
  }

  clear(): void {
    this.entries.clear();
  }
}
