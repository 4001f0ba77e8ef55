// A joint drag's previews. Each pointer move's skeleton goes to the worker ('preview' in
// worker/protocol.ts: the alignment exact, the last adjustment carried along), one request at
// a time: moves made while one is computed coalesce into the next request, which takes the
// latest, so no stale move is ever computed. When the pointer rests for `pauseMs` after the
// preview of its last move was shown, the complete fit of that skeleton is asked for, so that a
// release there shows it at once (the core keeps a skeleton set again unchanged). Counted from
// the preview, not the move: where previews lag (a slow device), the moves still coming are no
// pause, and a complete fit among them would hold the next previews up. A preview that returns after the drag ended is dropped:
// the release's own fit follows it.
import { CancelledError, type FitClient } from '../worker/fit_client';
import type { PreviewOutput } from '../worker/protocol';

/** The dragged skeleton of one pointer move. */
export interface DragDraft {
  heads: Float64Array;
  tails: Float64Array;
  view: [number, number, number];
}

type Numbered = DragDraft & { seq: number };

/** How long the pointer rests after its last move's preview before the complete fit is asked for (ms). */
export const DRAG_PAUSE_MS = 250;

export class DragPreview {
  private active = false;
  private inFlight = false;
  private seq = 0;
  /** The latest move, and the request waiting to be sent (null: none). */
  private last: Numbered | null = null;
  private next: (Numbered & { complete: boolean }) | null = null;
  /** The move whose complete fit was asked for last. */
  private completeSeq = -1;
  private pauseTimer: ReturnType<typeof setTimeout> | undefined;
  /** Whether this drag sent a preview: the worker's session is then on a draft skeleton. */
  sent = false;

  constructor(
    private readonly client: FitClient,
    /** Shows a preview of move `seq` (or a later one: never an older one than shown before). */
    private readonly show: (out: PreviewOutput, seq: number) => void,
    /** Whether the heat map is shown (the previews then carry its distances). */
    private readonly heat: () => boolean,
    private readonly pauseMs = DRAG_PAUSE_MS,
  ) {}

  get dragging(): boolean {
    return this.active;
  }

  begin(): void {
    this.stop();
    this.active = true;
    this.sent = false;
  }

  /** A pointer move of the drag; returns its number (the one show() reports). */
  move(draft: DragDraft): number {
    if (!this.active) return -1;
    const d: Numbered = { heads: draft.heads.slice(), tails: draft.tails.slice(), view: [...draft.view], seq: ++this.seq };
    this.last = d;
    this.next = { ...d, complete: false };
    clearTimeout(this.pauseTimer);
    this.pump();
    return d.seq;
  }

  /** The drag ended (released or dropped): nothing more is sent or shown. */
  stop(): void {
    this.active = false;
    this.next = null;
    this.last = null;
    this.completeSeq = -1;
    clearTimeout(this.pauseTimer);
  }

  private paused(): void {
    const d = this.last;
    if (!this.active || !d || d.seq === this.completeSeq) return;
    this.completeSeq = d.seq;
    this.next = { ...d, complete: true };
    this.pump();
  }

  private pump(): void {
    const d = this.next;
    if (this.inFlight || !d) return;
    this.next = null;
    this.inFlight = true;
    this.sent = true;
    this.client.preview(d.heads, d.tails, d.view, d.complete, this.heat()).then(
      (out) => {
        this.inFlight = false;
        if (!this.active) return;
        this.show(out, d.seq);
        if (!out.complete && d.seq === this.last?.seq) this.pauseTimer = setTimeout(() => this.paused(), this.pauseMs);
        this.pump();
      },
      (e: unknown) => {
        this.inFlight = false;
        // A skeleton that cannot be placed is the release's to report; a cancel drops the drag's previews.
        if (!(e instanceof CancelledError)) this.pump();
      },
    );
  }
}
