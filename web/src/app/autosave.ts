// Autosave of the work to IndexedDB (the meshes are megabytes: too big for localStorage), so
// that a reload loses nothing. Saves are debounced; a failure only costs the autosave.
import type { WorkSnapshot } from './project';

const DB = 'garment-fit';
const STORE = 'work';
const KEY = 'current';

function open(): Promise<IDBDatabase> {
  return new Promise((resolve, reject) => {
    const req = indexedDB.open(DB, 1);
    req.onupgradeneeded = () => req.result.createObjectStore(STORE);
    req.onsuccess = () => resolve(req.result);
    req.onerror = () => reject(req.error ?? new Error('IndexedDB is not available'));
  });
}

function tx<T>(mode: IDBTransactionMode, f: (s: IDBObjectStore) => IDBRequest): Promise<T> {
  return open().then(
    (db) =>
      new Promise<T>((resolve, reject) => {
        const t = db.transaction(STORE, mode);
        const req = f(t.objectStore(STORE));
        t.oncomplete = () => {
          db.close();
          resolve(req.result as T);
        };
        t.onerror = t.onabort = () => {
          db.close();
          reject(t.error ?? new Error('IndexedDB transaction failed'));
        };
      }),
  );
}

export class Autosave {
  private timer = 0;
  private pending: (() => WorkSnapshot | null) | null = null;
  /** Number of completed saves (for the test hook). */
  saves = 0;
  lastError: string | null = null;

  constructor(private readonly delay_ms = 400) {}

  load(): Promise<WorkSnapshot | null> {
    return tx<WorkSnapshot | undefined>('readonly', (s) => s.get(KEY)).then((v) => v ?? null, () => null);
  }

  /** Schedules a save of what `take` returns when the timer fires (so edits in a burst save once). */
  schedule(take: () => WorkSnapshot | null): void {
    this.pending = take;
    clearTimeout(this.timer);
    this.timer = window.setTimeout(() => void this.flush(), this.delay_ms);
  }

  async flush(): Promise<void> {
    clearTimeout(this.timer);
    const take = this.pending;
    this.pending = null;
    if (!take) return;
    const s = take();
    if (!s) return;
    try {
      await tx('readwrite', (st) => st.put(s, KEY));
      this.saves++;
      this.lastError = null;
    } catch (e) {
      this.lastError = (e as Error).message;
    }
  }

  clear(): Promise<void> {
    this.pending = null;
    clearTimeout(this.timer);
    return tx<void>('readwrite', (s) => s.delete(KEY)).catch(() => undefined);
  }
}
