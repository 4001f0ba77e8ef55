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
  let nextId = 0, latest = 0, active = false, timer: ReturnType<typeof setTimeout> | undefined;
  const measurements = () => {
    const m: Record<string, number> = { gender: gender.valueAsNumber, age_years: age.valueAsNumber || 30 };
    for (const [key, input] of inputs) if (input.value !== '' && Number.isFinite(input.valueAsNumber)) m[key] = input.valueAsNumber;
    return m;
  };
  const run = () => {
    active = true;
    worker ??= new Worker(new URL('./my_body.worker.ts', import.meta.url), { type: 'module' });
    worker.onmessage = (e: MessageEvent<{ id: number; glb?: Uint8Array; report?: BodyReport; error?: string }>) => {
      if (e.data.id !== latest) return;
      if (e.data.error) { status.textContent = e.data.error; status.classList.add('error-text'); return; }
      status.classList.remove('error-text');
      const r = e.data.report!;
      status.textContent = `Made in ${r.timings_ms.total.toFixed(0)} ms: ` + r.measurements.filter((x) => x.target !== undefined)
        .map((x) => `${x.key.replace('_', ' ')} ${x.made.toFixed(1)}`).join(', ') + '. Fitting…';
      const { mesh, skeleton, skin, bindPose } = readGltf(e.data.glb!, 'my body');
      if (!skeleton) return;
      void app.setBody({ name: 'My body', mesh, skeleton, ...(skin && { skin }), ...(bindPose && { bindPose }) }).then(() => {
        if (e.data.id === latest) status.textContent = status.textContent!.replace(' Fitting…', '');
      });
    };
    latest = ++nextId;
    status.textContent = 'Making the body…';
    worker.postMessage({ id: latest, modelUrl: new URL('body_model/hm08_body_model.bin', document.baseURI).href, measurements: measurements() });
  };
  make.addEventListener('click', run);
  // once made, the body follows the numbers
  const changed = () => {
    if (!active) return;
    clearTimeout(timer);
    timer = setTimeout(run, 250);
  };
  for (const input of [gender, age, ...inputs.values()]) input.addEventListener('input', changed);
}
