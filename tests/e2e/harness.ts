// Shared set-up of the browser tests: `vite preview` of the built dist/ on a free port, and
// headless Chromium (TOOLCHAIN.md §4 flags) with console errors, page errors and requests to
// other origins recorded.
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { createServer as createNetServer } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { preview, type PreviewServer } from 'vite';
import type { GarmentFitHook } from '../../web/src/app/test_hook';

export const ROOT = fileURLToPath(new URL('../..', import.meta.url));
export const OUT = join(ROOT, 'out', 'e2e');

const FLAGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader',
];

export interface Harness {
  url: string;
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
    url, context, page, consoleErrors, foreignRequests,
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

export interface PngPixelCounts {
  width: number;
  height: number;
  /** Garment blue (the plain garment colour under the lights). */
  garment: number;
  /** Skin tones. */
  skin: number;
  garmentBox: PixelBox;
  skinBox: PixelBox;
}

/** Decodes a PNG (a screenshot) in the page and counts garment-blue and skin pixels. */
export async function countPngPixels(page: Page, png: Buffer): Promise<PngPixelCounts> {
  return page.evaluate(async (b64) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const ctx = c.getContext('2d')!;
    ctx.drawImage(bmp, 0, 0);
    const px = ctx.getImageData(0, 0, bmp.width, bmp.height).data;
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
      if (b > r + 40 && b > g + 15) garment++, grow(garmentBox, x, y);
      else if (r > b + 30 && r > g + 5) skin++, grow(skinBox, x, y);
    }
    return { width: bmp.width, height: bmp.height, garment, skin, garmentBox, skinBox };
  }, png.toString('base64'));
}
