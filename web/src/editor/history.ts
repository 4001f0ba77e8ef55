// Undo/redo of edits: one gesture (a joint drag, a paint stroke, a girth handle drag) is one
// command that swaps one slice of the edits between its value before and after.
import { EventDispatcher } from 'three';
import type { EditSlice, Edits } from './work';

export class EditCommand<K extends EditSlice = EditSlice> {
  constructor(
    readonly label: string,
    readonly slice: K,
    readonly before: Edits[K],
    readonly after: Edits[K],
  ) {}
  apply(edits: Edits): void {
    edits[this.slice] = this.after;
  }
  revert(edits: Edits): void {
    edits[this.slice] = this.before;
  }
}

const LIMIT = 200;

export class History extends EventDispatcher<{ change: object }> {
  private done: EditCommand[] = [];
  private undone: EditCommand[] = [];

  constructor(private readonly edits: Edits) {
    super();
  }

  /** Applies a command and records it; redo history is dropped. */
  execute(cmd: EditCommand): EditCommand {
    cmd.apply(this.edits);
    this.done.push(cmd);
    if (this.done.length > LIMIT) this.done.shift();
    this.undone = [];
    this.dispatchEvent({ type: 'change' });
    return cmd;
  }

  /** Reverts the last command; returns it (null if none) so the caller can re-sync its slice. */
  undo(): EditCommand | null {
    const cmd = this.done.pop();
    if (!cmd) return null;
    cmd.revert(this.edits);
    this.undone.push(cmd);
    this.dispatchEvent({ type: 'change' });
    return cmd;
  }

  redo(): EditCommand | null {
    const cmd = this.undone.pop();
    if (!cmd) return null;
    cmd.apply(this.edits);
    this.done.push(cmd);
    this.dispatchEvent({ type: 'change' });
    return cmd;
  }

  clear(): void {
    this.done = [];
    this.undone = [];
    this.dispatchEvent({ type: 'change' });
  }

  get canUndo(): boolean {
    return this.done.length > 0;
  }
  get canRedo(): boolean {
    return this.undone.length > 0;
  }
  get undoLabel(): string | null {
    return this.done.at(-1)?.label ?? null;
  }
  get redoLabel(): string | null {
    return this.undone.at(-1)?.label ?? null;
  }
}
