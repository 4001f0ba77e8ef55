// "My body": the shopper's measurements and body type, a body made from them on the device
// (web/src/body_model, in a worker), the garment re-fitted on it as the numbers change.
import type { BodyReport } from '../body_model/make_body';
import { readGltf } from '../io/gltf';
import { el } from '../ui/dom';
import type { App } from './app';

const FIELDS: { key: string; label: string; unit: string; min: number; max: number }[] = [
  { key: 'height_cm', label: 'Height', unit: 'cm', min: 145, max: 205 },
  { key: 'bust_cm', label: 'Bust / chest', unit: 'cm', min: 70, max: 145 },
  { key: 'waist_cm', label: 'Waist', unit: 'cm', min: 55, max: 140 },
  { key: 'hips_cm', label: 'Hips', unit: 'cm', min: 75, max: 150 },
  { key: 'inseam_cm', label: 'Inside leg', unit: 'cm', min: 60, max: 100 },
  { key: 'weight_kg', label: 'Weight', unit: 'kg', min: 38, max: 150 },
];

export function bindMyBody(app: App, parent: HTMLElement): void {
  const inputs = new Map<string, HTMLInputElement>();
  const status = el('p', { class: 'hint', id: 'my-body-status', role: 'status' });
  const gender = el('input', { type: 'range', min: '0', max: '1', step: '0.05', value: '0', id: 'my-body-gender', 'aria-label': 'Body type: female to male' });
  const age = el('input', { type: 'number', min: '18', max: '90', step: '1', value: '30', id: 'my-body-age', 'aria-label': 'Age in years' });
  const rows: HTMLElement[] = [
    el('div', { class: 'row', title: 'MakeHuman’s gender slider: 0 female, 1 male' }, el('label', { for: 'my-body-gender' }, 'Female – male'), gender),
    el('div', { class: 'row' }, el('label', { for: 'my-body-age' }, 'Age (years)'), age),
  ];
  for (const f of FIELDS) {
    const input = el('input', { type: 'number', min: String(f.min), max: String(f.max), step: '0.5', id: `my-body-${f.key}`, 'aria-label': `${f.label} (${f.unit})`, placeholder: f.unit });
    inputs.set(f.key, input);
    rows.push(el('div', { class: 'row' }, el('label', { for: `my-body-${f.key}` }, `${f.label} (${f.unit})`), input));
  }
  const make = el('button', { type: 'button', id: 'my-body-make', title: 'Make a body from these measurements (on this device: nothing is sent) and fit the garment on it' }, 'Make my body');
  parent.append(el('h2', {}, 'My body'), el('div', { class: 'my-body', id: 'my-body' }, ...rows, make, status));

  let worker: Worker | null = null;
  // One body is made at a time and the newest numbers win: a change while one is being made is
  // made right after it (no debounce, so the body follows a slider as fast as it can be made).
  let nextId = 0, latest = 0, inFlight = false, pending = false, active = false;
  const measurements = () => {
    const m: Record<string, number> = { gender: gender.valueAsNumber, age_years: age.valueAsNumber || 30 };
    for (const [key, input] of inputs) if (input.value !== '' && Number.isFinite(input.valueAsNumber)) m[key] = input.valueAsNumber;
    return m;
  };
  const send = () => {
    inFlight = true;
    pending = false;
    latest = ++nextId;
    worker!.postMessage({ id: latest, modelUrl: new URL('body_model/hm08_body_model.bin.gz', document.baseURI).href, measurements: measurements() });
  };
  const received = (e: MessageEvent<{ id: number; glb?: Uint8Array; positions?: Float64Array; indices?: Uint32Array; report?: BodyReport; error?: string }>) => {
    inFlight = false;
    // Newer numbers came while this body was made: make theirs now; this one is only shown.
    const stale = pending;
    if (pending) send();
    if (e.data.error) {
      if (!stale) { status.textContent = e.data.error; status.classList.add('error-text'); }
      return;
    }
    status.classList.remove('error-text');
    const r = e.data.report!;
    // The body shows at once; the garment follows when it is fitted on it.
    app.previewBody({ positions: e.data.positions!, indices: e.data.indices! });
    performance.mark('gf:my-body-shown');
    if (stale) return;
    const { mesh, skeleton, skin, bindPose } = readGltf(e.data.glb!, 'my body');
    if (!skeleton) return;
    status.textContent = `Made in ${r.timings_ms.total.toFixed(0)} ms: ` + r.measurements.filter((x) => x.target !== undefined)
      .map((x) => `${x.key.replace('_', ' ')} ${x.made.toFixed(1)}`).join(', ') + '. Fitting…';
    const id = e.data.id;
    void app.setBody({ name: 'My body', mesh, skeleton, ...(skin && { skin }), ...(bindPose && { bindPose }) }).then(() => {
      if (id === latest && !inFlight) status.textContent = status.textContent!.replace(' Fitting…', '');
    });
  };
  const run = () => {
    active = true;
    if (!worker) {
      worker = new Worker(new URL('./my_body.worker.ts', import.meta.url), { type: 'module' });
      worker.onmessage = received;
    }
    status.textContent = 'Making the body…';
    if (inFlight) pending = true;
    else send();
  };
  make.addEventListener('click', run);
  // Once made, the body follows the numbers.
  const changed = () => {
    if (!active) return;
    performance.mark('gf:my-body-input');
    run();
  };
  for (const input of [gender, age, ...inputs.values()]) input.addEventListener('input', changed);
}
