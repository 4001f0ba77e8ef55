// <garment-fit-view> with a body from measurements and a garment in sizes, on the example shop
// page under the strict policy: the body is made in the page (no request carries the numbers),
// the `size` event names the size that fits.
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { Page } from 'playwright-core';
import { makeBodySync } from '../../web/src/body_model/node';
import { makeDemoDress } from '../../web/src/demo/dress';
import { writeGlb } from '../../web/src/io/glb_write';
import { startHarness, type Harness } from './harness';

const STRICT_POLICY = "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; worker-src 'self' blob:; "
  + "style-src 'self' 'unsafe-inline'; img-src 'self' blob: data:; connect-src 'self' blob: data:";

let h: Harness;
const requests: string[] = [];
const violations: string[] = [];

// Dresses of sizes M and L, drafted on made bodies of a women's chart, served as /sizes/*.glb.
const CHART = { M: { bust_cm: 92, waist_cm: 74, hips_cm: 99 }, L: { bust_cm: 98, waist_cm: 80, hips_cm: 105 } };
const dresses = new Map<string, Buffer>();
for (const [name, g] of Object.entries(CHART)) {
  const body = makeBodySync({ gender: 0, height_cm: 168, ...g });
  const d = makeDemoDress(body.mesh, { rings: 24, segments: 64 });
  dresses.set(name, Buffer.from(writeGlb({ positions: d.positions, indices: d.indices })));
}

async function waitForViewStatus(page: Page, states: string[], timeout = 90_000): Promise<string> {
  const handle = await page.waitForFunction((s) => {
    const v = document.querySelector('garment-fit-view')?.getAttribute('status') ?? '';
    return s.includes(v) ? v : null;
  }, states, { timeout, polling: 50 });
  return (await handle.jsonValue()) as string;
}

beforeAll(async () => {
  h = await startHarness({ width: 1100, height: 800 }, { headers: { 'Content-Security-Policy': STRICT_POLICY } });
  h.page.on('request', (r) => requests.push(`${r.method()} ${r.url()} ${r.postData() ?? ''}`));
  await h.page.route('**/sizes/*.glb', (route) => {
    const name = /sizes\/(\w+)\.glb/.exec(route.request().url())![1];
    return route.fulfill({ status: 200, contentType: 'model/gltf-binary', body: dresses.get(name)!, headers: { 'Content-Security-Policy': STRICT_POLICY } });
  });
  await h.page.addInitScript(() => {
    document.addEventListener('securitypolicyviolation', (e) => ((window as unknown as { __v: string[] }).__v ??= []).push(`${e.violatedDirective} ${e.blockedURI}`));
    document.addEventListener('size', (e) => { (window as unknown as { __size: unknown }).__size = (e as CustomEvent).detail; }, true);
  });
  await h.page.goto(`${h.url}examples/shop.html`);
  await waitForViewStatus(h.page, ['done', 'error']);
});

afterAll(async () => {
  await h?.close();
});

describe('<garment-fit-view> with measurements and sizes', () => {
  it('fits the dress onto a body made in the page from the measurements attribute', async () => {
    const before = requests.length;
    await h.page.evaluate(() => document.querySelector('garment-fit-view')!.setAttribute('measurements', '{"gender":0,"height_cm":166.5,"bust_cm":93.5,"waist_cm":76.5,"hips_cm":101.5}'));
    expect(await waitForViewStatus(h.page, ['loading', 'fitting'], 5_000)).toMatch(/loading|fitting/);
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    const sent = requests.slice(before);
    expect(sent.some((r) => r.includes('hm08_body_model.bin.gz'))).toBe(true);
    for (const v of ['166.5', '93.5', '76.5', '101.5']) expect(sent.filter((r) => r.includes(v))).toEqual([]);
  });

  it('fits each size and names the one that fits in a size event: L for a body between M and L', async () => {
    await h.page.evaluate(([chart]) => {
      const v = document.querySelector('garment-fit-view')!;
      v.setAttribute('measurements', '{"gender":0,"height_cm":168,"bust_cm":95,"waist_cm":77,"hips_cm":102}');
      v.setAttribute('size-chart', chart);
      v.setAttribute('sizes', '{"M": "/sizes/M.glb", "L": "/sizes/L.glb"}');
    }, [JSON.stringify(CHART)]);
    await h.page.waitForFunction(() => !!(window as unknown as { __size?: unknown }).__size, null, { timeout: 120_000 });
    const table = await h.page.evaluate(() => (window as unknown as { __size: { recommended: string | null; reason: string } }).__size);
    expect(table.recommended, table.reason).toBe('L');
    expect(await waitForViewStatus(h.page, ['done', 'error'])).toBe('done');
    violations.push(...await h.page.evaluate(() => (window as unknown as { __v?: string[] }).__v ?? []));
    expect(violations).toEqual([]);
    expect(h.foreignRequests).toEqual([]);
  });
});
