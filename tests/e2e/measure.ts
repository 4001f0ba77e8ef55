// Speed of the app in headless Chromium (records, does not assert): time from page load to
// the demo's first fit, main-thread long tasks during fits, and edit -> re-fit latency for
// each kind of edit. Run after `npm run build`:  npx tsx tests/e2e/measure.ts [runs] [--json FILE]
// Writes out/e2e/measure.json; --json FILE also writes the summary programs read (issue 21):
// edit latencies (median, p95), the longest main-thread task, the example shop page's first fit
// with the CPU throttled 4x, and the core's WASM memory on the largest shared case. Software WebGL (SwiftShader) makes every frame cost tens of
// ms on the main thread here; frames are drawn on demand, so only edits and results draw.
import { existsSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { loadCoreNode } from '../../web/src/core/node';
import { parseObj } from '../../web/src/io/obj';
import { parseSkeletonJson } from '../../web/src/io/skeleton';
import { drag, idle, OUT, pacedDrag, startHarness, waitForStatus } from './harness';
import type { GarmentFitHook } from '../../web/src/app/test_hook';

declare const window: { __garmentFit: GarmentFitHook };

interface Run {
  firstFit_ms: number;
  firstFitWall_ms: number;
  firstFitCore: Record<string, number>;
  longTasksDuringFit_ms: number[];
  /** Of those, the ones that drew a frame (software WebGL), and the rest. */
  longTasksDuringFitDrawing_ms: number[];
  longTasksDuringFitNotDrawing_ms: number[];
  frame_ms: { median: number; max: number; count: number };
  longTasksOther_ms: number[];
  /** The long task that drew the first fit (0 if it took under 50 ms), and the longest before that fit was asked for. */
  firstResultFrame_ms: number;
  longestBeforeFirstFit_ms: number;
  /**
   * core_ms: core time of the fit shown (metrics, measured after it is shown, not included);
   * metrics_ms: that measuring; cached: a fit kept from before was shown (undo, redo).
   */
  /** "My body": from a changed measurement to the new body shown (made in its worker, drawn). */
  myBodyShown_ms: number[];
  /** Joint drags: pointer move -> preview drawn (ms), complete fits among the previews, moves no preview showed. */
  dragPreview_ms: number[];
  dragPreviewWorker_ms: number[];
  dragPreviewsComplete: number;
  dragMovesUnshown: number;
  edits: { kind: string; editToResult_ms: number; core_ms: number; metrics_ms: number; worker_ms: number; cached: boolean; timings_ms: Record<string, number> }[];
  raw: { longTasks: { start: number; duration: number }[]; fitIntervals: { start: number; end: number }[]; frames: { start: number; duration: number }[] };
}

async function once(): Promise<Run> {
  const h = await startHarness();
  const page = h.page;
  try {
    await page.goto(h.appUrl);
    await waitForStatus(page, ['done']);
    await idle(page);
    const first = await page.evaluate(() => ({ perf: window.__garmentFit.perf(), report: window.__garmentFit.state().report as { timings_ms: Record<string, number> } }));
    const edits: Run['edits'] = [];
    const record = async (kind: string, act: () => Promise<void>) => {
      const n = (await page.evaluate(() => window.__garmentFit.perf().editToResult_ms.length));
      await act();
      await page.waitForFunction((k) => window.__garmentFit.perf().editToResult_ms.length > k, n, { timeout: 30_000 });
      await idle(page);
      const r = await page.evaluate(() => ({ perf: window.__garmentFit.perf(), report: window.__garmentFit.state().report as { timings_ms: Record<string, number> } }));
      const e = r.perf.edits.at(-1)!;
      const t = r.report.timings_ms;
      edits.push({ kind, editToResult_ms: e.editToResult_ms, core_ms: e.core_ms, metrics_ms: e.cached ? 0 : t.metrics ?? 0, worker_ms: e.worker_ms, cached: e.cached, timings_ms: t });
    };

    await page.evaluate(() => window.__garmentFit.setTool('paint'));
    for (let k = 0; k < 3; k++) {
      const p = await page.evaluate((y) => window.__garmentFit.frontPoint('body', y), 1.0 + 0.05 * k);
      await record('paint stroke', () => drag(page, { x: p!.x - 15, y: p!.y }, { x: p!.x + 15, y: p!.y }, 6));
    }
    await page.evaluate(() => window.__garmentFit.setTool('skeleton'));
    // At a hand's pace: a move every 33 ms (a 30 Hz pointer), released without a pause.
    for (let k = 0; k < 3; k++) {
      const j = await page.evaluate(() => window.__garmentFit.jointScreen('spine03') ?? window.__garmentFit.jointScreen('spine02'));
      const dx = k % 2 ? -24 : 24;
      await record('joint drag', () => pacedDrag(page, j!, { x: j!.x + dx, y: j!.y }, 12, 33));
    }
    await page.evaluate(() => window.__garmentFit.setTool('girth'));
    const g = await page.evaluate(() => window.__garmentFit.frontPoint('garment', 1.0));
    await page.mouse.click(g!.x, g!.y);
    await page.waitForFunction(() => window.__garmentFit.state().girths.some((x) => x.garment_m !== null), null, { timeout: 20_000 });
    for (let k = 0; k < 3; k++) await record('girth +1 cm', () => page.locator('#girth-loosen').click());
    await page.locator('#girth-reset').click();
    await idle(page);
    for (let k = 0; k < 2; k++) await record('undo', () => page.keyboard.press('Control+z'));

    // "My body": a body made, then changed five times, each change waited out.
    for (const [k, v] of Object.entries({ height_cm: '170', bust_cm: '94', waist_cm: '78', hips_cm: '102' })) await page.locator(`#my-body-${k}`).fill(v);
    await page.locator('#my-body-make').click();
    await page.waitForFunction(() => performance.getEntriesByName('gf:my-body-shown').length > 0, null, { timeout: 60_000 });
    await waitForStatus(page, ['done']);
    await idle(page);
    const myBodyShown_ms: number[] = [];
    for (let k = 0; k < 5; k++) {
      const n = await page.evaluate(() => performance.getEntriesByName('gf:my-body-shown').length);
      await page.locator('#my-body-waist_cm').fill(String(79 + k));
      await page.waitForFunction((c) => performance.getEntriesByName('gf:my-body-shown').length > c, n, { timeout: 30_000 });
      myBodyShown_ms.push(await page.evaluate(() => performance.getEntriesByName('gf:my-body-shown').at(-1)!.startTime - performance.getEntriesByName('gf:my-body-input').at(-1)!.startTime));
      await waitForStatus(page, ['done']);
      await idle(page);
    }

    const perf = await page.evaluate(() => window.__garmentFit.perf());
    return {
      myBodyShown_ms,
      dragPreview_ms: perf.dragPreview_ms,
      dragPreviewWorker_ms: perf.dragPreviewWorker_ms,
      dragPreviewsComplete: perf.dragPreviewsComplete,
      dragMovesUnshown: perf.dragMovesUnshown,
      firstFit_ms: first.perf.firstFit_ms!,
      firstFitWall_ms: first.perf.fitWall_ms[0],
      firstFitCore: first.report.timings_ms,
      longTasksDuringFit_ms: perf.longTasks.filter((t) => duringFit(t, perf.fitIntervals)).map((t) => Math.round(t.duration)),
      longTasksOther_ms: perf.longTasks.filter((t) => !duringFit(t, perf.fitIntervals)).map((t) => Math.round(t.duration)),
      firstResultFrame_ms: Math.round(perf.longTasks.find((t) => Math.abs(t.start - perf.fitIntervals[0].end) < 60)?.duration ?? 0),
      longestBeforeFirstFit_ms: Math.round(Math.max(0, ...perf.longTasks.filter((t) => t.start < perf.fitIntervals[0].start).map((t) => t.duration))),
      longTasksDuringFitDrawing_ms: perf.longTasks.filter((t) => duringFit(t, perf.fitIntervals) && drew(t, perf.frames)).map((t) => Math.round(t.duration)),
      longTasksDuringFitNotDrawing_ms: perf.longTasks.filter((t) => duringFit(t, perf.fitIntervals) && !drew(t, perf.frames)).map((t) => Math.round(t.duration)),
      frame_ms: stats(perf.frames.map((f) => f.duration)),
      edits,
      raw: { longTasks: perf.longTasks, fitIntervals: perf.fitIntervals, frames: perf.frames },
    };
  } finally {
    await h.close();
  }
}

// A task overlaps a fit when it starts before the fit's result arrived and ends after its request.
function duringFit(t: { start: number; duration: number }, fits: { start: number; end: number }[]): boolean {
  return fits.some((f) => t.start < f.end && t.start + t.duration > f.start);
}

function drew(t: { start: number; duration: number }, frames: { start: number }[]): boolean {
  return frames.some((f) => f.start >= t.start - 1 && f.start <= t.start + t.duration);
}

function stats(x: number[]): { median: number; max: number; count: number } {
  const s = [...x].sort((a, b) => a - b);
  return { median: Math.round(s[Math.floor(s.length / 2)] ?? 0), max: Math.round(s.at(-1) ?? 0), count: s.length };
}

// The example shop page with the CPU throttled 4x (DevTools protocol), as on a phone: time from
// navigation start to <garment-fit-view status="done">.
async function shopFirstFitCpu4x(): Promise<number> {
  const h = await startHarness();
  try {
    const cdp = await h.context.newCDPSession(h.page);
    await cdp.send('Emulation.setCPUThrottlingRate', { rate: 4 });
    await h.page.goto(`${h.url}examples/shop.html`);
    await h.page.waitForFunction(() => document.querySelector('garment-fit-view')?.getAttribute('status') === 'done', null, { timeout: 120_000, polling: 20 });
    return await h.page.evaluate(() => performance.now());
  } finally {
    await h.close();
  }
}

// The core's WASM memory after the largest shared case (the onepiece on base_walk) is fitted in a
// fresh module, in Node (the same build the page runs); null where ../shared/data is absent.
async function largestCaseWasmMemoryMb(): Promise<number | null> {
  const data = new URL('../../../shared/data/', import.meta.url).pathname;
  if (!existsSync(join(data, 'bodies/base_walk.obj'))) return null;
  const core = await loadCoreNode();
  const s = core.createSession();
  s.setBody(parseObj(readFileSync(join(data, 'bodies/base_walk.obj')), 'base_walk'));
  s.setBodySkeleton(parseSkeletonJson(readFileSync(join(data, 'bodies/base_walk.skeleton.json'), 'utf8'), 'base_walk'));
  s.setGarment(parseObj(readFileSync(join(data, 'garments/outfit_shirt_jeans_onepiece.obj')), 'onepiece'));
  const base = parseSkeletonJson(readFileSync(join(data, 'bodies/base.skeleton.json'), 'utf8'), 'base');
  s.setGarmentSkeleton(base.heads, base.tails);
  s.run('metrics');
  s.dispose();
  return Math.round(core.memoryBytes() / 2 ** 20);
}

function quantiles(x: number[]): { median: number; p95: number } | null {
  if (!x.length) return null;
  const s = [...x].sort((a, b) => a - b);
  const at = (q: number) => s[Math.min(s.length - 1, Math.ceil(q * s.length) - 1)];
  return { median: Math.round(s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2), p95: Math.round(at(0.95)) };
}

const args = process.argv.slice(2);
const jsonAt = args.indexOf('--json');
const jsonFile = jsonAt >= 0 ? args[jsonAt + 1] : undefined;
if (jsonAt >= 0 && !jsonFile) throw new Error('--json needs a file name');
const runs = Number(args.find((a, i) => /^\d+$/.test(a) && args[i - 1] !== '--json') ?? 1);
const results: Run[] = [];
for (let i = 0; i < runs; i++) results.push(await once());
writeFileSync(join(OUT, 'measure.json'), JSON.stringify(results, null, 2));
if (jsonFile) {
  const edits = (kind: string) => results.flatMap((r) => r.edits.filter((e) => e.kind === kind && !e.cached).map((e) => e.editToResult_ms));
  const summary = {
    drag_preview_ms: quantiles(results.flatMap((r) => r.dragPreview_ms)),
    drag_complete_ms: quantiles(edits('joint drag')),
    region_ms: quantiles(edits('paint stroke')),
    girth_ms: quantiles(edits('girth +1 cm')),
    longest_main_thread_task_ms: Math.round(Math.max(0, ...results.flatMap((r) => [...r.longTasksDuringFit_ms, ...r.longTasksOther_ms]))),
    shop_first_fit_ms_cpu4x: Math.round(await shopFirstFitCpu4x()),
    wasm_memory_mb_max: await largestCaseWasmMemoryMb(),
  };
  writeFileSync(jsonFile, JSON.stringify(summary, null, 1) + '\n');
  console.log(JSON.stringify(summary));
}
for (const [i, r] of results.entries()) {
  console.log(`run ${i + 1}: demo fitted ${Math.round(r.firstFit_ms)} ms after navigation start (fit itself ${Math.round(r.firstFitWall_ms)} ms, core ${Math.round(r.firstFitCore.total)} ms)`);
  console.log(`  long tasks during fits: ${r.longTasksDuringFit_ms.length} (drawing a frame: ${r.longTasksDuringFitDrawing_ms.join(', ') || 'none'}; not drawing: ${r.longTasksDuringFitNotDrawing_ms.join(', ') || 'none'} ms)`);
  console.log(`  frames: ${r.frame_ms.count}, render() median ${r.frame_ms.median} ms, max ${r.frame_ms.max} ms; long tasks outside fits: ${r.longTasksOther_ms.length}, max ${Math.max(0, ...r.longTasksOther_ms)} ms`);
  console.log(`  joint drags: ${r.dragPreview_ms.length} moves previewed (${r.dragPreviewsComplete} previews complete fits), pointer move -> preview drawn median ${quantiles(r.dragPreview_ms)?.median ?? '-'} ms, p95 ${quantiles(r.dragPreview_ms)?.p95 ?? '-'} ms (the worker's part median ${quantiles(r.dragPreviewWorker_ms)?.median ?? '-'} ms); ${r.dragMovesUnshown} moves released before a preview`);
  console.log(`  my body: measurement changed -> new body shown ${r.myBodyShown_ms.map((x) => Math.round(x)).join(', ')} ms`);
  for (const e of r.edits) {
    const core = e.cached ? 'kept fit shown' : `core ${Math.round(e.core_ms)} ms + metrics after ${Math.round(e.metrics_ms)} ms, worker ${Math.round(e.worker_ms)} ms`;
    console.log(`  ${e.kind.padEnd(14)} edit -> result ${Math.round(e.editToResult_ms)} ms (${core})`);
  }
}
if (results.length > 1) {
  const med = (x: number[]) => {
    const s = [...x].sort((a, b) => a - b);
    return s.length ? Math.round(s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : NaN;
  };
  console.log(`medians over ${results.length} runs: demo fitted ${med(results.map((r) => r.firstFit_ms))} ms; longest task during fits ${med(results.map((r) => Math.max(0, ...r.longTasksDuringFit_ms)))} ms; longest other task ${med(results.map((r) => Math.max(0, ...r.longTasksOther_ms)))} ms`);
  console.log(`  frame that drew the first fit ${med(results.map((r) => r.firstResultFrame_ms))} ms; longest task before the first fit was asked for ${med(results.map((r) => r.longestBeforeFirstFit_ms))} ms`);
  for (const kind of [...new Set(results.flatMap((r) => r.edits.map((e) => e.kind)))]) {
    const es = results.flatMap((r) => r.edits.filter((e) => e.kind === kind));
    console.log(`  ${kind.padEnd(14)} edit -> result ${med(es.map((e) => e.editToResult_ms))} ms, core ${med(es.map((e) => e.core_ms))} ms, metrics after ${med(es.map((e) => e.metrics_ms))} ms (${es.length} edits)`);
  }
}
