// The app's "My body" panel in headless Chromium: a body made on the device from typed-in
// measurements, the garment fitted on it, and no request carrying the measurements.
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { startHarness, waitForStatus, type Harness } from './harness';

let h: Harness;
const requests: string[] = [];

beforeAll(async () => {
  h = await startHarness();
  h.page.on('request', (r) => requests.push(`${r.method()} ${r.url()} ${r.postData() ?? ''}`));
  await h.page.goto(h.appUrl);
  await waitForStatus(h.page, ['done', 'error']);
});

afterAll(async () => {
  await h?.close();
});

describe('My body', () => {
  it('makes the body from the measurements typed in and fits the garment on it; nothing of them is sent', async () => {
    // Numbers that appear nowhere else, so that any request carrying them would show.
    const m = { height_cm: '171.5', bust_cm: '97.5', waist_cm: '81.5', hips_cm: '107.5' };
    for (const [k, v] of Object.entries(m)) await h.page.locator(`#my-body-${k}`).fill(v);
    const before = requests.length;
    await h.page.locator('#my-body-make').click();
    await h.page.waitForFunction(() => /^Made in \d+ ms/.test(document.getElementById('my-body-status')?.textContent ?? ''), null, { timeout: 60_000 });
    const status = await h.page.locator('#my-body-status').textContent();
    expect(status).toMatch(/height 171\.\d/);
    await h.page.waitForFunction(() => /Body: My body/.test(document.getElementById('inputs-info')?.textContent ?? ''), null, { timeout: 60_000 });
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    // a change re-makes the body
    await h.page.locator('#my-body-waist_cm').fill('85.5');
    await h.page.waitForFunction(() => /waist 85\.\d/.test(document.getElementById('my-body-status')?.textContent ?? ''), null, { timeout: 60_000 });
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    const sent = requests.slice(before);
    expect(sent.some((r) => /hm08_body_model\.bin\.gz/.test(r))).toBe(true);   // the model comes from the page's origin
    for (const v of [...Object.values(m), '85.5']) expect(sent.filter((r) => r.includes(v))).toEqual([]);
    expect(sent.filter((r) => !r.includes(h.url) && !/^GET (data|blob):/.test(r))).toEqual([]);
    expect(h.foreignRequests).toEqual([]);
    expect(h.consoleErrors).toEqual([]);
  });
});
