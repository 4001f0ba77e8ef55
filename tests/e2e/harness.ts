// Shared set-up of the browser tests: `vite preview` of the built dist/ on a free port, and
// headless Chromium (the flags of docs/toolchain.md) with console errors, page errors and
// requests to other origins recorded. The app is opened at `appUrl`, which asks it for the test
// hook (window.__garmentFit); without the flag, as in production, the page installs none.
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { createServer as createNetServer } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { preview, type PreviewServer } from 'vite';
import { TEST_HOOK_FLAG, type GarmentFitHook } from '../../web/src/app/test_hook';

export const ROOT = fileURLToPath(new URL('../..', import.meta.url));
export const OUT = join(ROOT, 'out', 'e2e');

const FLAGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader',
];

export interface Harness {
  url: string;
  /** The app's page with the test hook installed. */
  appUrl: string;
  context: BrowserContext;
  page: Page;
  consoleErrors: string[];
  foreignRequests: string[];
  /** A new page in the same browser profile (same IndexedDB), with the same recording. */
  newPage(): Promise<Page>;
  close(): Promise<void>;
}

function freePort(): Promise<number> {
  return new Promise((resolve, reject) => {
    const s = createNetServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const port = (s.address() as { port: number }).port;
      s.close(() => resolve(port));
    });
  });
}

export interface HarnessOptions {
  /** Response headers for every file served (e.g. a Content-Security-Policy). */
  headers?: Record<string, string>;
}

export async function startHarness(viewport = { width: 1280, height: 800 }, options: HarnessOptions = {}): Promise<Harness> {
  if (!existsSync(join(ROOT, 'dist', 'index.html'))) throw new Error('dist/ is not built: run npm run build first');
  mkdirSync(OUT, { recursive: true });
  const port = await freePort();
  const server: PreviewServer = await preview({
    configFile: join(ROOT, 'web', 'vite.config.ts'),
    preview: { port, strictPort: true, host: '127.0.0.1', open: false, headers: options.headers },
    logLevel: 'error',
  });
  const url = `http://127.0.0.1:${port}/`;
  const profile = mkdtempSync(join(tmpdir(), 'e2e-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: FLAGS,
    viewport,
    acceptDownloads: true,
  });
  const consoleErrors: string[] = [];
  const foreignRequests: string[] = [];
  const watch = (page: Page) => {
    page.on('console', (m) => {
      // Chromium's software-WebGL notes are about the test machine, not the app.
      if (m.type() === 'error' && !/GPU stall|swiftshader|WebGL/i.test(m.text())) consoleErrors.push(m.text());
    });
    page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
    page.on('request', (r) => {
      const u = r.url();
      if (!u.startsWith(url) && !u.startsWith('data:') && !u.startsWith('blob:')) foreignRequests.push(u);
    });
  };
  const page = context.pages()[0] ?? (await context.newPage());
  watch(page);
  return {
    url, appUrl: `${url}?${TEST_HOOK_FLAG}`, context, page, consoleErrors, foreignRequests,
    async newPage() {
      const p = await context.newPage();
      watch(p);
      return p;
    },
    async close() {
      await context.close();
      await new Promise<void>((r) => server.httpServer.close(() => r()));
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/** Waits until <html data-fit-status> is one of `states`; returns it. */
export async function waitForStatus(page: Page, states: string[], timeout = 60_000): Promise<string> {
  const h = await page.waitForFunction(
    (s) => {
      const v = document.documentElement.dataset.fitStatus ?? '';
      return s.includes(v) ? v : null;
    },
    states,
    { timeout, polling: 50 },
  );
  return (await h.jsonValue()) as string;
}

/** Calls the page's test hook. */
export function hook<T>(page: Page, f: (h: GarmentFitHook) => T | Promise<T>): Promise<T> {
  return page.evaluate(`(${f.toString()})(window.__garmentFit)`) as Promise<T>;
}

/** Waits for the app to finish every fit and worker request in flight. */
export async function idle(page: Page): Promise<void> {
  await page.evaluate('window.__garmentFit.idle()');
}

/** A mouse drag with intermediate moves (real pointer events). */
export async function drag(page: Page, from: { x: number; y: number }, to: { x: number; y: number }, steps = 12): Promise<void> {
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(to.x, to.y, { steps });
  await page.mouse.up();
}

/** A drag at a hand's pace: `steps` pointer moves `interval_ms` apart, then the release. */
export async function pacedDrag(page: Page, from: { x: number; y: number }, to: { x: number; y: number }, steps: number, interval_ms: number): Promise<void> {
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  for (let i = 1; i <= steps; i++) {
    await page.mouse.move(from.x + ((to.x - from.x) * i) / steps, from.y + ((to.y - from.y) * i) / steps);
    await page.waitForTimeout(interval_ms);
  }
  await page.mouse.up();
}

/** Fraction of a PNG's pixels that are saturated (> 0.3) with a hue in [lo, hi] degrees. */
export async function hueShare(page: Page, png: Buffer, lo: number, hi: number): Promise<number> {
  return page.evaluate(async ([b64, lo, hi]) => {
    const bytes = Uint8Array.from(atob(b64 as string), (c) => c.charCodeAt(0));
    const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const ctx = c.getContext('2d')!;
    ctx.drawImage(bmp, 0, 0);
    const px = ctx.getImageData(0, 0, bmp.width, bmp.height).data;
    let n = 0;
    for (let i = 0; i < px.length; i += 4) {
      const r = px[i], g = px[i + 1], b = px[i + 2], max = Math.max(r, g, b), d = max - Math.min(r, g, b);
      if (max < 40 || d / max < 0.3) continue;
      const h = ((max === r ? ((g - b) / d) % 6 : max === g ? (b - r) / d + 2 : (r - g) / d + 4) * 60 + 360) % 360;
      if (h >= (lo as number) && h <= (hi as number)) n++;
    }
    return n / (bmp.width * bmp.height);
  }, [png.toString('base64'), lo, hi] as const);
}

/**
 * Checks that the cloth in `px` shows the demo fabric, a woven check of blue and green (their
 * mix where they cross): all three tones in the check's proportions (1 : 1 : 2 of the cloth,
 * within what lighting and the view's slant allow), repeating along the middle row and column.
 */
export function fabricShown(px: PngPixelCounts): { ok: boolean; why: string } {
  const { blue, green, teal, rowChanges, columnChanges } = px.fabric;
  const cloth = blue + green + teal;
  const share = (n: number) => n / Math.max(cloth, 1);
  const why = `cloth ${cloth} px: blue ${(100 * share(blue)).toFixed(1)} %, green ${(100 * share(green)).toFixed(1)} %, teal ${(100 * share(teal)).toFixed(1)} %; `
    + `changes along the middle row ${rowChanges}, column ${columnChanges}`;
  const ok = cloth > 0.02 * px.width * px.height
    && share(blue) > 0.12 && share(blue) < 0.45 && share(green) > 0.12 && share(green) < 0.45 && share(teal) > 0.3 && share(teal) < 0.7
    && Math.abs(blue - green) / (blue + green) < 0.4
    && rowChanges >= 5 && columnChanges >= 5;
  return { ok, why };
}

export function maxDifference(a: ArrayLike<number>, b: ArrayLike<number>): number {
  let m = 0;
  for (let i = 0; i < Math.min(a.length, b.length); i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

/** Pixel bounds, inclusive; all -1 when no pixel matched. */
export interface PixelBox {
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

/** Cloth pixels by the demo fabric's colours (web/src/demo/fabric.ts), told by hue. */
export interface FabricCounts {
  /** Blue threads both ways (hue 205-250). */
  blue: number;
  /** Green both ways (hue 110-165). */
  green: number;
  /** Blue crossing green, woven: their mix (hue 170-200). */
  teal: number;
  /** Changes of colour (runs of at least 3 pixels) along the cloth's middle row and column. */
  rowChanges: number;
  columnChanges: number;
}

export interface PngPixelCounts {
  width: number;
  height: number;
  /** Garment blue (the plain garment colour under the lights) or the demo fabric's colours. */
  garment: number;
  /** Skin tones. */
  skin: number;
  garmentBox: PixelBox;
  skinBox: PixelBox;
  fabric: FabricCounts;
}

/** Decodes a PNG (a screenshot) in the page and counts garment (blue, or the fabric's colours) and skin pixels. */
export async function countPngPixels(page: Page, png: Buffer): Promise<PngPixelCounts> {
  return page.evaluate(async (b64) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const ctx = c.getContext('2d')!;
    ctx.drawImage(bmp, 0, 0);
    const px = ctx.getImageData(0, 0, bmp.width, bmp.height).data;
    // 1 blue, 2 teal, 3 green (saturated cloth colours, by hue), 0 anything else.
    const fabricClass = (i: number) => {
      const r = px[i], g = px[i + 1], b = px[i + 2];
      const max = Math.max(r, g, b), min = Math.min(r, g, b);
      if (max < 40 || (max - min) / max < 0.3) return 0;
      const d = max - min;
      let hue = max === r ? ((g - b) / d) % 6 : max === g ? (b - r) / d + 2 : (r - g) / d + 4;
      hue = (hue * 60 + 360) % 360;
      return hue >= 205 && hue <= 250 ? 1 : hue >= 170 && hue < 200 ? 2 : hue >= 110 && hue <= 165 ? 3 : 0;
    };
    const fabric = { blue: 0, green: 0, teal: 0, rowChanges: 0, columnChanges: 0 };
    let garment = 0, skin = 0;
    const garmentBox = { x0: -1, y0: -1, x1: -1, y1: -1 }, skinBox = { x0: -1, y0: -1, x1: -1, y1: -1 };
    const grow = (box: typeof garmentBox, x: number, y: number) => {
      if (box.x0 < 0 || x < box.x0) box.x0 = x;
      if (box.y0 < 0) box.y0 = y;
      box.x1 = Math.max(box.x1, x);
      box.y1 = y;
    };
    for (let i = 0; i < px.length; i += 4) {
      const r = px[i], g = px[i + 1], b = px[i + 2];
      const x = (i / 4) % bmp.width, y = Math.floor(i / 4 / bmp.width);
      const f = fabricClass(i);
      if (f === 1) fabric.blue++;
      else if (f === 2) fabric.teal++;
      else if (f === 3) fabric.green++;
      if (f || (b > r + 40 && b > g + 15)) garment++, grow(garmentBox, x, y);
      else if (r > b + 30 && r > g + 5) skin++, grow(skinBox, x, y);
    }
    // Colour changes along a line through the middle of the cloth: a run of one class of at
    // least 3 pixels after a run of another counts as one.
    const changes = (n: number, at: (k: number) => number) => {
      let count = 0, last = 0, current = 0, run = 0;
      for (let k = 0; k < n; k++) {
        const f = fabricClass(at(k));
        run = f === current ? run + 1 : 1;
        current = f;
        if (f && run === 3 && f !== last) {
          if (last) count++;
          last = f;
        }
      }
      return count;
    };
    if (garmentBox.x0 >= 0) {
      const midY = Math.round((garmentBox.y0 + garmentBox.y1) / 2), midX = Math.round((garmentBox.x0 + garmentBox.x1) / 2);
      fabric.rowChanges = changes(bmp.width, (x) => 4 * (midY * bmp.width + x));
      fabric.columnChanges = changes(bmp.height, (y) => 4 * (y * bmp.width + midX));
    }
    return { width: bmp.width, height: bmp.height, garment, skin, garmentBox, skinBox, fabric };
  }, png.toString('base64'));
}
