// The example shop page (dist/examples/shop.html) in headless Chromium, served with the strict
// Content-Security-Policy of issue 5 as a header: <garment-fit-view> fits the demo dress onto a
// demo body in its worker, shows it, reports through events and its status attribute, re-fits
// when an attribute changes, reports broken files, and breaks none of the policy's rules.
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { Page } from 'playwright-core';
import { join } from 'node:path';
import { readFileSync, writeFileSync } from 'node:fs';
import { makeDemoDress } from '../../web/src/demo/dress';
import { readGltf } from '../../web/src/io/gltf';
import { writeObj } from '../../web/src/io/obj';
import { countPngPixels, fabricShown, OUT, ROOT, startHarness, type Harness, type PngPixelCounts } from './harness';

const STRICT_POLICY = "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; worker-src 'self' blob:; "
  + "style-src 'self' 'unsafe-inline'; img-src 'self' blob: data:; connect-src 'self' blob: data:";

interface Recorded {
  violations: string[];
  statuses: string[];
  events: { type: string; detail: unknown }[];
}

let averageView: PngPixelCounts | undefined;
let h: Harness;
let pageHeaders: Record<string, string>;
// The policy each file was served with, by file name ('' when none).
const servedPolicy = new Map<string, string>();
const workerErrors: string[] = [];

// Before any of the page's scripts: record policy violations, the element's status changes and
// its events (captured at the document: the element's events do not bubble).
function recordInPage(): void {
  const rec: Recorded = { violations: [], statuses: [], events: [] };
  (window as unknown as { __shop: Recorded }).__shop = rec;
  document.addEventListener('securitypolicyviolation', (e) => rec.violations.push(`${e.violatedDirective} ${e.blockedURI}`));
  for (const type of ['progress', 'done', 'error']) {
    document.addEventListener(type, (e) => {
      if ((e.target as Element | null)?.localName !== 'garment-fit-view') return;
      const detail = (e as CustomEvent).detail;
      rec.events.push({ type, detail: type === 'progress' ? `${detail.stage}:${detail.phase}` : detail });
    }, true);
  }
  new MutationObserver((list) => {
    for (const m of list) {
      const v = (m.target as Element).getAttribute('status');
      if (m.attributeName === 'status' && v && rec.statuses.at(-1) !== v) rec.statuses.push(v);
    }
  }).observe(document, { subtree: true, attributes: true, attributeFilter: ['status'] });
}

const recorded = (page: Page) => page.evaluate(() => (window as unknown as { __shop: Recorded }).__shop);

async function waitForViewStatus(page: Page, states: string[], timeout = 60_000): Promise<string> {
  const handle = await page.waitForFunction((s) => {
    const v = document.querySelector('garment-fit-view')?.getAttribute('status') ?? '';
    return s.includes(v) ? v : null;
  }, states, { timeout, polling: 50 });
  return (await handle.jsonValue()) as string;
}

async function viewPixels(page: Page, file: string): Promise<PngPixelCounts> {
  const png = await page.locator('garment-fit-view').screenshot({ path: join(OUT, file) });
  return countPngPixels(page, png);
}

const setAttribute = (page: Page, name: string, value: string) =>
  page.evaluate(([n, v]) => document.querySelector('garment-fit-view')!.setAttribute(n, v), [name, value]);

beforeAll(async () => {
  h = await startHarness({ width: 1100, height: 800 }, { headers: { 'Content-Security-Policy': STRICT_POLICY } });
  h.page.on('worker', (w) => w.on('console', (m) => {
    if (m.type() === 'error') workerErrors.push(m.text());
  }));
  h.page.on('response', (r) => servedPolicy.set(new URL(r.url()).pathname.split('/').pop()!, r.headers()['content-security-policy'] ?? ''));
  await h.page.addInitScript(recordInPage);
  const response = await h.page.goto(`${h.url}examples/shop.html`);
  pageHeaders = response?.headers() ?? {};
});

afterAll(async () => {
  await h?.close();
});

describe('<garment-fit-view> on the example shop page, under a strict policy', () => {
  it('is served with the strict policy as a header', () => {
    expect(pageHeaders['content-security-policy']).toBe(STRICT_POLICY);
  });

  it('fits the dress onto the body in its worker: status loading, fitting, done; a done event with the report', async () => {
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    const rec = await recorded(h.page);
    expect(rec.statuses).toEqual(['loading', 'fitting', 'done']);
    const progress = rec.events.filter((e) => e.type === 'progress').map((e) => e.detail);
    expect(progress).toEqual(['load:start', 'load:end', ...['prepare', 'align', 'adjust', 'metrics'].flatMap((s) => [`${s}:start`, `${s}:end`])]);
    const done = rec.events.filter((e) => e.type === 'done');
    expect(done).toHaveLength(1);
    const report = done[0].detail as { metrics: { garment_inside_body: number; flipped_faces: number }; timings_ms: { total: number } };
    expect(report.timings_ms.total).toBeGreaterThan(0);
    // The dress is drafted on this body with ease: after the fit next to nothing is inside it.
    expect(report.metrics.garment_inside_body).toBeLessThan(0.02);
    expect(rec.events.some((e) => e.type === 'error')).toBe(false);
    // The worker runs under the policy of its own script's response; the core came as a file.
    const workerScript = [...servedPolicy.keys()].find((f) => /^fit_garment\.worker-.*\.js$/.test(f));
    expect(workerScript && servedPolicy.get(workerScript)).toBe(STRICT_POLICY);
    expect([...servedPolicy.keys()].some((f) => /^garment_fit_core-.*\.wasm$/.test(f))).toBe(true);
  });

  it('shows the garment over the body (pixels of the view)', async () => {
    const px = await viewPixels(h.page, 'shop-average.png');
    const area = px.width * px.height;
    expect(px.garment / area).toBeGreaterThan(0.03);
    expect(px.skin / area).toBeGreaterThan(0.01);
    // The dress sits on the body: skin (head, shoulders) above it and (legs) below it, and
    // the body's silhouette spans the dress sideways.
    expect(px.skinBox.y0).toBeLessThan(px.garmentBox.y0);
    expect(px.skinBox.y1).toBeGreaterThan(px.garmentBox.y1);
    expect(px.skinBox.x0).toBeLessThanOrEqual(px.garmentBox.x0);
    expect(px.skinBox.x1).toBeGreaterThanOrEqual(px.garmentBox.x1);
  });

  it('re-fits when the body attribute changes (the shop\'s "see it on" buttons)', async () => {
    const before = await viewPixels(h.page, 'shop-average.png');
    averageView = before;
    await h.page.getByRole('button', { name: 'Fuller figure' }).click();
    expect(await waitForViewStatus(h.page, ['loading', 'fitting'], 5_000)).toMatch(/loading|fitting/);
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    expect(await h.page.locator('garment-fit-view').getAttribute('body')).toBe('../demo/female_heavy.glb');
    const rec = await recorded(h.page);
    expect(rec.events.filter((e) => e.type === 'done')).toHaveLength(2);
    // The camera frames each body whole: the dress fitted onto the fuller figure covers more of it.
    const after = await viewPixels(h.page, 'shop-fuller.png');
    expect(after.garment).toBeGreaterThan(before.garment * 1.1);
    expect(after.skinBox.y0).toBeLessThan(after.garmentBox.y0);
    expect(after.skinBox.y1).toBeGreaterThan(after.garmentBox.y1);
  });

  it('shows the dress in its own fabric: the woven check of its texture, on both figures', async () => {
    // On the fuller figure now, and (the screenshot of the test before) on the average one.
    const fuller = await viewPixels(h.page, 'shop-fuller-check.png');
    const average = fabricShown(averageView!), shown = fabricShown(fuller);
    writeFileSync(join(OUT, 'shop-fabric.txt'), `average: ${average.why}\nfuller: ${shown.why}\n`);
    expect(average.ok, average.why).toBe(true);
    expect(shown.ok, shown.why).toBe(true);
    // garment-color is for garments without a texture: this one keeps its look, and is not fitted again.
    await setAttribute(h.page, 'garment-color', '#b23a48');
    await h.page.waitForTimeout(300);
    const tinted = await viewPixels(h.page, 'shop-fuller-colour-attribute.png');
    expect(fabricShown(tinted).ok, fabricShown(tinted).why).toBe(true);
    expect(Math.abs(tinted.fabric.teal - fuller.fabric.teal)).toBeLessThan(0.02 * fuller.fabric.teal);
    expect((await recorded(h.page)).events.filter((e) => e.type === 'done')).toHaveLength(2);
    expect(await h.page.locator('garment-fit-view').getAttribute('status')).toBe('done');
    await h.page.evaluate(() => document.querySelector('garment-fit-view')!.removeAttribute('garment-color'));
  });

  it('fits the dress made on the average body onto the tall one at the same place on the figure', async () => {
    // The automatic garment skeleton finds the height the dress was made for: on a 1.9 m body
    // it sits under the arms as on the average one, instead of sliding down to the waist.
    await h.page.getByRole('button', { name: 'Tall, slim' }).click();
    expect(await waitForViewStatus(h.page, ['loading', 'fitting'], 5_000)).toMatch(/loading|fitting/);
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    const tall = await viewPixels(h.page, 'shop-tall.png');
    const top = (p: PngPixelCounts) => (p.garmentBox.y0 - p.skinBox.y0) / (p.skinBox.y1 - p.skinBox.y0);
    expect(Math.abs(top(tall) - top(averageView!))).toBeLessThan(0.05);
  });

  it('passes the ease attribute (inline JSON) to the fit: the report has its girth with 4 cm of ease', async () => {
    const doneBefore = (await recorded(h.page)).events.filter((e) => e.type === 'done').length;
    await setAttribute(h.page, 'ease', '{"girths": [{"point": [0, 1.0, 0], "normal": [0, 1, 0], "ease_cm": 4}]}');
    expect(await waitForViewStatus(h.page, ['loading', 'fitting'], 5_000)).toMatch(/loading|fitting/);
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    const done = (await recorded(h.page)).events.filter((e) => e.type === 'done');
    expect(done).toHaveLength(doneBefore + 1);
    const girths = (done.at(-1)!.detail as { girths?: { body_cm: number; target_cm: number }[] }).girths;
    expect(girths).toHaveLength(1);
    expect(girths![0].target_cm).toBeCloseTo(girths![0].body_cm + 4, 3);
    await h.page.evaluate(() => document.querySelector('garment-fit-view')!.removeAttribute('ease'));
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
  });

  it('reports a broken garment file: an error event with the message, status error; a good file fits again', async () => {
    // A blob: URL (allowed by connect-src) of an OBJ whose face names a vertex that does not exist.
    await h.page.evaluate(() => {
      const url = URL.createObjectURL(new Blob(['v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n'], { type: 'text/plain' }));
      document.querySelector('garment-fit-view')!.setAttribute('garment', url);
    });
    expect(await waitForViewStatus(h.page, ['error', 'done'])).toBe('error');
    const errors = (await recorded(h.page)).events.filter((e) => e.type === 'error');
    expect(errors).toHaveLength(1);
    expect(String(errors[0].detail)).toMatch(/garment/i);
    expect(String(errors[0].detail)).toMatch(/9/);
    // The page says so too (the element's message line).
    expect(await h.page.locator('#fit-note').innerText()).toMatch(/not available/);

    await setAttribute(h.page, 'garment', 'dress.glb');
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
  });

  it('draws an untextured garment in the garment-color attribute\'s colour, changed without fitting again', async () => {
    // The dress as a plain OBJ (no UVs, no material), from a blob: URL.
    const body = readGltf(readFileSync(join(ROOT, 'public', 'demo', 'average.glb')), 'average.glb');
    const obj = writeObj(makeDemoDress(body.mesh));
    await h.page.evaluate((text) => {
      const view = document.querySelector('garment-fit-view')!;
      view.setAttribute('garment-color', '#2f7d5b');
      view.setAttribute('garment', URL.createObjectURL(new Blob([text], { type: 'text/plain' })));
    }, obj);
    expect(await waitForViewStatus(h.page, ['loading', 'fitting'], 5_000)).toMatch(/loading|fitting/);
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    const done = (await recorded(h.page)).events.filter((e) => e.type === 'done').length;
    // Sage: all green, none of the check's blue or its mix.
    const sage = await viewPixels(h.page, 'shop-plain-sage.png');
    expect(sage.fabric.green).toBeGreaterThan(0.03 * sage.width * sage.height);
    expect(sage.fabric.blue + sage.fabric.teal).toBeLessThan(0.05 * sage.fabric.green);
    // Cornflower: the other way round, and no new fit.
    await setAttribute(h.page, 'garment-color', '#3567d4');
    await h.page.waitForTimeout(300);
    const blue = await viewPixels(h.page, 'shop-plain-cornflower.png');
    expect(blue.fabric.blue).toBeGreaterThan(0.03 * blue.width * blue.height);
    expect(blue.fabric.green + blue.fabric.teal).toBeLessThan(0.05 * blue.fabric.blue);
    expect((await recorded(h.page)).events.filter((e) => e.type === 'done')).toHaveLength(done);
    await h.page.evaluate(() => document.querySelector('garment-fit-view')!.removeAttribute('garment-color'));
    await setAttribute(h.page, 'garment', 'dress.glb');
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
  });

  it('reports a garment file that is missing (vite preview answers with its page, not a 404)', async () => {
    await setAttribute(h.page, 'garment', 'no-such-dress.glb');
    expect(await waitForViewStatus(h.page, ['error', 'done'])).toBe('error');
    const errors = (await recorded(h.page)).events.filter((e) => e.type === 'error');
    expect(String(errors.at(-1)?.detail)).toMatch(/no-such-dress\.glb.*web page, not the file/);
    await setAttribute(h.page, 'garment', 'dress.glb');
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
  });

  it('broke no rule of the policy and asked no other origin for anything', async () => {
    const rec = await recorded(h.page);
    expect(rec.violations).toEqual([]);
    expect(h.consoleErrors).toEqual([]);
    expect(workerErrors).toEqual([]);
    expect(h.foreignRequests).toEqual([]);
  });

  it('is really under the policy: an inline script is refused and reported as a violation', async () => {
    // (Playwright's own evaluate() is exempt from the policy; a script element the page adds is not.)
    const ran = await h.page.evaluate(async () => {
      const s = document.createElement('script');
      s.textContent = 'window.__inlineRan = true';
      document.head.append(s);
      await new Promise((r) => setTimeout(r, 100));
      return (window as unknown as { __inlineRan?: boolean }).__inlineRan === true;
    });
    expect(ran).toBe(false);
    expect((await recorded(h.page)).violations.join('\n')).toMatch(/script-src/);
  });
});
