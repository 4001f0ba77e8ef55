// The joint drag's preview scheduling (app/drag_preview.ts) against a fake worker client: moves
// coalesce behind the one request in flight, nothing is shown after the drag ends, and the
// complete fit is asked for only once the pointer rests after its last move's preview.
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { DragPreview } from '../../web/src/app/drag_preview';
import type { FitClient } from '../../web/src/worker/fit_client';
import type { PreviewOutput } from '../../web/src/worker/protocol';

interface Sent {
  x: number;
  complete: boolean;
  answer: () => void;
}

// A client whose previews resolve when the test says so; heads[0] tells the moves apart.
function fakeClient(): { client: FitClient; sent: Sent[] } {
  const sent: Sent[] = [];
  const client = {
    preview: (heads: Float64Array, _tails: Float64Array, _view: unknown, complete: boolean) =>
      new Promise<PreviewOutput>((resolve) => {
        const out = { positions: heads, normals: new Float32Array(0), distance: new Float32Array(0), distanceCap_m: 0.05, complete, worker_ms: 1 };
        sent.push({ x: heads[0], complete, answer: () => resolve(out) });
      }),
  } as unknown as FitClient;
  return { client, sent };
}

const move = (p: DragPreview, x: number) => p.move({ heads: Float64Array.of(x, 0, 0), tails: Float64Array.of(0, 0, 0), view: [0, 0, -1] });

describe('joint drag previews', () => {
  beforeEach(() => vi.useFakeTimers({ toFake: ['setTimeout', 'clearTimeout'] }));
  afterEach(() => vi.useRealTimers());

  it('sends one request at a time; moves made meanwhile coalesce into the latest', async () => {
    const { client, sent } = fakeClient();
    const shown: number[] = [];
    const p = new DragPreview(client, (out, seq) => shown.push(seq, out.positions[0]), () => false, 1000);
    p.begin();
    for (let x = 1; x <= 5; x++) move(p, x);
    expect(sent.map((s) => s.x)).toEqual([1]);
    sent[0].answer();
    await vi.advanceTimersByTimeAsync(0);
    expect(sent.map((s) => s.x)).toEqual([1, 5]);
    sent[1].answer();
    await vi.advanceTimersByTimeAsync(0);
    expect(shown).toEqual([1, 1, 5, 5]);
    expect(p.sent).toBe(true);
  });

  it('shows nothing that returns after the drag ended, and sends nothing more', async () => {
    const { client, sent } = fakeClient();
    const shown: number[] = [];
    const p = new DragPreview(client, (_out, seq) => shown.push(seq), () => false, 10);
    p.begin();
    move(p, 1);
    move(p, 2);
    p.stop();
    sent[0].answer();
    await vi.advanceTimersByTimeAsync(50);
    expect(shown).toEqual([]);
    expect(sent.length).toBe(1);
    expect(move(p, 3)).toBe(-1);
  });

  it('asks for the complete fit once the pointer rests after its last preview, not while moves come', async () => {
    const { client, sent } = fakeClient();
    const p = new DragPreview(client, () => undefined, () => false, 100);
    p.begin();
    move(p, 1);
    await vi.advanceTimersByTimeAsync(300);   // the preview is slow: no pause is counted meanwhile
    move(p, 2);
    sent[0].answer();
    await vi.advanceTimersByTimeAsync(0);
    expect(sent.map((s) => [s.x, s.complete])).toEqual([[1, false], [2, false]]);
    sent[1].answer();
    await vi.advanceTimersByTimeAsync(99);
    expect(sent.length).toBe(2);
    await vi.advanceTimersByTimeAsync(1);
    expect(sent.map((s) => [s.x, s.complete])).toEqual([[1, false], [2, false], [2, true]]);
    // Resting longer asks for nothing more.
    sent[2].answer();
    await vi.advanceTimersByTimeAsync(500);
    expect(sent.length).toBe(3);
  });
});
