// <garment-fit-view body="..." garment="..."> for shop pages: fits the garment onto the body in
// a worker (the library's fitGarment) and shows the result with an orbit camera, drawn with the
// garment file's own materials and textures (its document, read here and written as a GLB for
// three's GLTFLoader once per garment; each fit moves its primitives).
//
// Attributes: body, garment (URLs of .glb/.gltf/.obj files; relative to the page), regions and
// ease (URLs or inline JSON), garment-skeleton ('auto' default, 'body', or a URL), body-skeleton
// (for an OBJ body), wasm-url, background and garment-color (CSS colours), drape (present and not
// "false": the fitted garment settles under gravity, intersection-free, before it is shown). Instead of `body`,
// `measurements` (inline JSON: {"gender": 0, "height_cm": 168, "bust_cm": 92, ...}) makes the
// body in the page from the shopper's measurements (makeBody; the model from `body-model-url`).
// `sizes` (inline JSON: {"S": "s.glb", "M": "m.glb"}, URLs relative to the page) instead of
// `garment` fits each size, sends a `size` event (detail: the size table, recommendSize) and shows
// the recommended size (the largest where none fits); `size-chart` is its optional chart
// ({"S": {"bust_cm": 86, ...}}). Sizes are told on bodies of the hm08 mesh (made or demo bodies).
// Events: progress (detail: {stage, phase, ms}), done (detail: the report), error (detail: the
// message). The `status` attribute is loading | fitting | done | error.
import type { FitReport } from '../core/core';
import { fitGarment, type FitGarmentOptions, type FitGarmentResult, type FitProgress } from '../lib/browser_fit';
import type { SizeTable } from '../body_model/sizes';
import { withMeshExtension } from '../io/read_mesh';
import { garmentGlbMaps, garmentResources, readGarmentDocument, writeGarmentGlb, type GarmentDocument } from '../io/garment_document';
import type { GarmentLook } from '../viewer/garment_look';
import { FitScene } from './fit_scene';

export type GarmentFitStatus = 'loading' | 'fitting' | 'done' | 'error';

// Changing one of these starts a new fit; the others only change the picture.
const FIT_ATTRIBUTES = ['body', 'garment', 'regions', 'ease', 'garment-skeleton', 'body-skeleton', 'wasm-url', 'drape', 'measurements', 'body-model-url', 'sizes', 'size-chart'] as const;
const LOOK_ATTRIBUTES = ['background', 'garment-color'] as const;

const STYLE = `
:host { display: block; position: relative; width: 100%; height: 480px; overflow: hidden; contain: content; }
.view { position: absolute; inset: 0; }
canvas { display: block; width: 100%; height: 100%; touch-action: none; }
.message { position: absolute; left: 8px; right: 8px; bottom: 8px; margin: 0; padding: 6px 10px;
  font: 13px/1.35 system-ui, sans-serif; color: #333; background: rgba(255, 255, 255, 0.85); border-radius: 4px; }
.message:empty { display: none; }
:host([status="error"]) .message { color: #a01818; }
`;

const STATUS_TEXT: Record<string, string> = { loading: 'Loading…', fitting: 'Fitting…', done: '' };

/** A garment file read on the page: its document (null when it could not be read here) and look. */
interface GarmentFile {
  url: string;
  document: Promise<GarmentDocument | null>;
  look: Promise<GarmentLook | null> | null;
}

export class GarmentFitView extends HTMLElement {
  static get observedAttributes(): string[] {
    return [...FIT_ATTRIBUTES, ...LOOK_ATTRIBUTES];
  }

  private readonly view: HTMLElement;
  private readonly message: HTMLElement;
  private fitScene: FitScene | null = null;
  private running: AbortController | null = null;
  private fitQueued = false;
  private lastReport: FitReport | null = null;
  private lastSizes: SizeTable | null = null;
  private garmentFile: GarmentFile | null = null;

  constructor() {
    super();
    const root = this.attachShadow({ mode: 'open' });
    const style = document.createElement('style');
    style.textContent = STYLE;
    this.view = document.createElement('div');
    this.view.className = 'view';
    this.message = document.createElement('p');
    this.message.className = 'message';
    this.message.setAttribute('part', 'message');
    this.message.setAttribute('role', 'status');
    root.append(style, this.view, this.message);
  }

  /** The report of the last finished fit. */
  get report(): FitReport | null {
    return this.lastReport;
  }

  /** The size table of the last fit of `sizes`. */
  get sizeTable(): SizeTable | null {
    return this.lastSizes;
  }

  get status(): GarmentFitStatus | null {
    return this.getAttribute('status') as GarmentFitStatus | null;
  }

  connectedCallback(): void {
    if (!this.fitScene) {
      this.fitScene = new FitScene(this.view);
      this.fitScene.setBackground(this.getAttribute('background'));
      this.fitScene.setGarmentColor(this.getAttribute('garment-color'));
    }
    this.queueFit();
  }

  disconnectedCallback(): void {
    this.running?.abort();
    this.running = null;
    this.fitScene?.dispose();
    this.fitScene = null;
  }

  attributeChangedCallback(name: string, before: string | null, after: string | null): void {
    if (before === after) return;
    if (name === 'background') this.fitScene?.setBackground(after);
    else if (name === 'garment-color') this.fitScene?.setGarmentColor(after);
    else this.queueFit();
  }

  /** Fits again with the current attributes. */
  refit(): void {
    this.queueFit();
  }

  // Attributes set one after another in a script give one fit, not one each.
  private queueFit(): void {
    if (this.fitQueued || !this.isConnected) return;
    this.fitQueued = true;
    queueMicrotask(() => {
      this.fitQueued = false;
      if (this.isConnected) void this.fit();
    });
  }

  private async fit(): Promise<void> {
    const bodyUrl = this.getAttribute('body'), garment = this.getAttribute('garment');
    const measurements = this.getAttribute('measurements'), sizes = this.getAttribute('sizes');
    this.running?.abort();
    this.running = null;
    if ((!bodyUrl && !measurements) || (!garment && !sizes)) return;
    const run = new AbortController();
    this.running = run;
    this.setStatus('loading');
    const options: FitGarmentOptions = {
      signal: run.signal,
      includeBody: true,
      onProgress: (p: FitProgress) => {
        if (run.signal.aborted) return;
        if (p.stage !== 'load' && this.status === 'loading') this.setStatus('fitting');
        this.dispatchEvent(new CustomEvent('progress', { detail: p }));
      },
    };
    const skeleton = this.getAttribute('garment-skeleton');
    if (skeleton) options.garmentSkeleton = skeleton;
    const bodySkeleton = this.getAttribute('body-skeleton');
    if (bodySkeleton) options.bodySkeleton = bodySkeleton;
    const regions = this.getAttribute('regions');
    if (regions) options.regions = regions;
    const ease = this.getAttribute('ease');
    if (ease) options.ease = ease;
    const wasmUrl = this.getAttribute('wasm-url');
    if (wasmUrl) options.wasmUrl = wasmUrl;
    const drape = this.getAttribute('drape');
    if (drape !== null && drape !== 'false') options.drape = true;
    try {
      // A body from measurements is made here, in the page: the numbers are never sent.
      const body = measurements
        ? (await (await import('../lib/body_browser')).makeBody(measurements, { bodyModelUrl: this.getAttribute('body-model-url') ?? undefined })).glb
        : bodyUrl!;
      if (this.running !== run) return;
      let result: FitGarmentResult | null, look: GarmentLook | null = null, doc: GarmentDocument | null = null;
      if (sizes) result = await this.fitSizes(sizes, body, options, run);
      else {
        // The garment's document, read here, is what the worker fits (its fit mesh, so that the
        // result's vertices are the look's); a file that cannot be read here goes to the worker
        // as it is, which reports what is wrong with it.
        const file = this.readGarment(garment!);
        doc = await file.document;
        if (this.running !== run) return;
        const fitting = fitGarment(doc ? { positions: doc.mesh.positions, indices: doc.mesh.indices } : garment!, body, options);
        // The look (its GLB written, its textures decoded) loads on the page while the worker
        // fits, not after: it is off the first fit's critical path.
        const lookLoading = doc && this.fitScene ? this.lookOf(file, doc) : null;
        result = await fitting;
        if (this.running !== run) return;
        look = lookLoading ? await lookLoading : null;
      }
      if (!result) return;
      if (this.running !== run) return;
      this.lastReport = result.report;
      this.fitScene?.show(result.body!, result, look, doc ? metresPerUnit(doc.mesh.positions, result.positions) : 1);
      this.setStatus('done');
      this.dispatchEvent(new CustomEvent('done', { detail: result.report }));
    } catch (e) {
      if (this.running !== run || run.signal.aborted) return;
      const message = e instanceof Error ? e.message : String(e);
      this.fitScene?.clearGarment();
      this.setStatus('error', message);
      this.dispatchEvent(new CustomEvent('error', { detail: message }));
    } finally {
      if (this.running === run) this.running = null;
    }
  }

  /** Fits each size; sends the `size` event; the recommended size's fit (the largest's if none). */
  private async fitSizes(sizesJson: string, body: string | Uint8Array, options: FitGarmentOptions, run: AbortController): Promise<FitGarmentResult | null> {
    const { recommendSize } = await import('../lib/body_browser');
    let named: Record<string, string>;
    try {
      named = JSON.parse(sizesJson);
    } catch {
      throw new Error('sizes: expected inline JSON, {"S": "s.glb", "M": "m.glb"}');
    }
    const chartAttr = this.getAttribute('size-chart');
    const chart = chartAttr ? JSON.parse(chartAttr) as Record<string, Record<string, number>> : undefined;
    if (chart) for (const g of Object.values(chart)) for (const k of Object.keys(g)) if (k.endsWith('_cm')) { g[k.slice(0, -3)] = g[k]; delete g[k]; }
    const fetchBytes = async (url: string) => {
      const r = await fetch(new URL(url, document.baseURI));
      if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
      return new Uint8Array(await r.arrayBuffer());
    };
    const bodyBytes = typeof body === 'string' ? await fetchBytes(body) : body;
    const garments = await Promise.all(Object.entries(named).map(async ([name, url]) => ({ name, garment: await fetchBytes(url) })));
    const fits = new Map<string, FitGarmentResult>();
    const table = await recommendSize(garments, bodyBytes, {
      ...(chart ? { chart } : {}), fit: options, onFit: (name, r) => fits.set(name, r),
      bodyModelUrl: this.getAttribute('body-model-url') ?? undefined,
    });
    if (this.running !== run) return null;
    this.lastSizes = table;
    this.dispatchEvent(new CustomEvent('size', { detail: table }));
    return fits.get(table.recommended ?? garments[garments.length - 1].name) ?? null;
  }

  // One garment file at a time is kept: a new body re-fits without reading it again.
  private readGarment(garment: string): GarmentFile {
    const url = new URL(garment, document.baseURI).href;
    if (this.garmentFile?.url !== url) this.garmentFile = { url, document: readDocument(url), look: null };
    return this.garmentFile;
  }

  // The look loads once per garment file; one that cannot be drawn leaves the garment plain.
  private lookOf(file: GarmentFile, doc: GarmentDocument): Promise<GarmentLook | null> {
    file.look ??= writeGarmentGlb(doc, doc.mesh.positions)
      .then((glb) => this.fitScene!.loadLook(glb, garmentGlbMaps(doc), doc.mesh))
      .catch(() => null);
    return file.look;
  }

  private setStatus(status: GarmentFitStatus, message?: string): void {
    this.setAttribute('status', status);
    this.message.textContent = message ?? STATUS_TEXT[status] ?? '';
  }
}

// The garment's document, or null when it cannot be read on the page (the worker then says why).
async function readDocument(url: string): Promise<GarmentDocument | null> {
  try {
    const r = await fetch(url);
    if (!r.ok || /^text\/html/i.test(r.headers.get('content-type') ?? '')) return null;
    const bytes = new Uint8Array(await r.arrayBuffer());
    const name = withMeshExtension(decodeURIComponent(new URL(url).pathname.split('/').pop() ?? '') || 'garment', bytes);
    const resources = await garmentResources(name, bytes, async (ref) => {
      const f = await fetch(new URL(ref, url));
      return f.ok ? new Uint8Array(await f.arrayBuffer()) : undefined;
    });
    return await readGarmentDocument(name, bytes, { resources });
  } catch {
    return null;
  }
}

// Metres per unit of the garment file: 1, unless the fit converted it (a file in cm or mm
// comes back in metres); told by size, snapped to the units a file may have.
function metresPerUnit(file: Float64Array, fitted: Float64Array): number {
  const height = (p: Float64Array) => {
    let lo = Infinity, hi = -Infinity;
    for (let i = 1; i < p.length; i += 3) {
      lo = Math.min(lo, p[i]);
      hi = Math.max(hi, p[i]);
    }
    return hi - lo;
  };
  const ratio = height(fitted) / height(file);
  if (!(ratio > 0) || Math.abs(Math.log(ratio)) < Math.log(2)) return 1;
  let best = 1;
  for (const s of [0.1, 0.01, 0.001, 0.0254, 0.3048]) if (Math.abs(Math.log(ratio / s)) < Math.abs(Math.log(ratio / best))) best = s;
  return best;
}

/** The element's own events; `progress` and `error` replace the DOM's events of those names. */
export interface GarmentFitViewEventMap extends Omit<HTMLElementEventMap, 'progress' | 'error'> {
  progress: CustomEvent<FitProgress>;
  done: CustomEvent<FitReport>;
  error: CustomEvent<string>;
  size: CustomEvent<SizeTable>;
}

// Typed listeners for the events above (declaration merging with the class).
export interface GarmentFitView {
  addEventListener<K extends keyof GarmentFitViewEventMap>(type: K, listener: (this: GarmentFitView, ev: GarmentFitViewEventMap[K]) => unknown, options?: boolean | AddEventListenerOptions): void;
  addEventListener(type: string, listener: EventListenerOrEventListenerObject, options?: boolean | AddEventListenerOptions): void;
  removeEventListener<K extends keyof GarmentFitViewEventMap>(type: K, listener: (this: GarmentFitView, ev: GarmentFitViewEventMap[K]) => unknown, options?: boolean | EventListenerOptions): void;
  removeEventListener(type: string, listener: EventListenerOrEventListenerObject, options?: boolean | EventListenerOptions): void;
}

declare global {
  interface HTMLElementTagNameMap {
    'garment-fit-view': GarmentFitView;
  }
}

// Importing the module defines the element once, however many bundles include it.
if (!customElements.get('garment-fit-view')) customElements.define('garment-fit-view', GarmentFitView);
