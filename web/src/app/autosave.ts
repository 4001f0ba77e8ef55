// Autosave of the work to IndexedDB (the meshes are megabytes: too big for localStorage), so
// that a reload loses nothing. Saves are debounced; a failure only costs the autosave.
// Typed arrays are stored as they are (IndexedDB clones them, no JSON). The inputs (body and
// garment meshes, ~1 MB for the demo) and the edits are two records written in one
// transaction: an edit rewrites only the edits record, whose clone on the main thread is
// ~0.1 MB instead of the whole work's (6-12 ms measured for the demo).
import type { WorkSnapshot } from './project';

const DB = 'garment-fit';
const STORE = 'work';
/** The whole snapshot in one record (older saves); read when the split records are absent. */
const KEY_WHOLE = 'current';
const KEY_INPUTS = 'inputs';
const KEY_EDITS = 'edits';

type InputsRecord = Pick<WorkSnapshot, 'format' | 'version' | 'body' | 'garment'> & { inputsId: number };
type EditsRecord = Omit<WorkSnapshot, 'body' | 'garment'> & { inputsId: number };

function open(): Promise<IDBDatabase> {
  return new Promise((resolve, reject) => {
    const req = indexedDB.open(DB, 1);
    req.onupgradeneeded = () => req.result.createObjectStore(STORE);
    req.onsuccess = () => resolve(req.result);
    req.onerror = () => reject(req.error ?? new Error('IndexedDB is not available'));
  });
}

/** Runs `f` in one transaction; resolves with what `f`'s last request read, once committed. */
function tx<T>(mode: IDBTransactionMode, f: (s: IDBObjectStore) => IDBRequest | IDBRequest[]): Promise<T> {
  return open().then(
    (db) =>
      new Promise<T>((resolve, reject) => {
        const t = db.transaction(STORE, mode);
        const reqs = f(t.objectStore(STORE));
        const last = Array.isArray(reqs) ? reqs.at(-1) : reqs;
        t.oncomplete = () => {
          db.close();
          resolve(last?.result as T);
        };
        t.onerror = t.onabort = () => {
          db.close();
          reject(t.error ?? new Error('IndexedDB transaction failed'));
        };
      }),
  );
}

/** True when two snapshots hold the same inputs (the work's arrays are replaced, never mutated). */
function sameInputs(a: WorkSnapshot, b: WorkSnapshot): boolean {
  return a.body.mesh.positions === b.body.mesh.positions && a.body.mesh.indices === b.body.mesh.indices
    && a.body.skeleton.heads === b.body.skeleton.heads && a.body.name === b.body.name && a.body.demoId === b.body.demoId
    && a.garment.mesh.positions === b.garment.mesh.positions && a.garment.mesh.indices === b.garment.mesh.indices
    && a.garment.name === b.garment.name && a.garment.objText === b.garment.objText;
}

export class Autosave {
  private timer = 0;
  private pending: (() => WorkSnapshot | null) | null = null;
  /** The inputs last written (and their id in the records), to write them only when they change. */
  private written: { snapshot: WorkSnapshot; id: number } | null = null;
  /** Number of completed saves (for the test hook). */
  saves = 0;
  lastError: string | null = null;

  constructor(private readonly delay_ms = 400) {}

  async load(): Promise<WorkSnapshot | null> {
    try {
      const [inputs, edits, whole] = await Promise.all([
        tx<InputsRecord | undefined>('readonly', (s) => s.get(KEY_INPUTS)),
        tx<EditsRecord | undefined>('readonly', (s) => s.get(KEY_EDITS)),
        tx<WorkSnapshot | undefined>('readonly', (s) => s.get(KEY_WHOLE)),
      ]);
      if (inputs && edits && inputs.inputsId === edits.inputsId) {
        const { inputsId: _i, ...inputsPart } = inputs;
        const { inputsId: _e, ...editsPart } = edits;
        const s = { ...editsPart, ...inputsPart } as WorkSnapshot;
        // What is stored is what this page wrote: the next save need not rewrite the inputs.
        this.written = { snapshot: s, id: inputs.inputsId };
        return s;
      }
      return whole ?? null;
    } catch {
      return null;
    }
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
    const { body, garment, ...edits } = s;
    const same = this.written && sameInputs(this.written.snapshot, s);
    const id = same ? this.written!.id : Date.now();
    try {
      await tx('readwrite', (st) => {
        const reqs: IDBRequest[] = [];
        if (!same) reqs.push(st.put({ format: s.format, version: s.version, body, garment, inputsId: id } satisfies InputsRecord, KEY_INPUTS));
        reqs.push(st.put({ ...edits, inputsId: id } satisfies EditsRecord, KEY_EDITS));
        reqs.push(st.delete(KEY_WHOLE));
        return reqs;
      });
      this.written = { snapshot: s, id };
      this.saves++;
      this.lastError = null;
    } catch (e) {
      this.lastError = (e as Error).message;
    }
  }

  clear(): Promise<void> {
    this.pending = null;
    this.written = null;
    clearTimeout(this.timer);
    return tx<void>('readwrite', (s) => [s.delete(KEY_INPUTS), s.delete(KEY_EDITS), s.delete(KEY_WHOLE)]).catch(() => undefined);
  }
}
