// The built-in demo: bodies listed in public/demo/index.json (rigged GLBs made by
// scripts/demo/make_demo_bodies.py) and the project's own procedural dress, drafted on the
// default body so that choosing another body shows the same dress fitted to it.
import { makeDemoDress } from '../demo/dress';
import { demoDressGlb } from '../demo/dress_glb';
import { FABRIC_FILE } from '../demo/fabric';
import { readGltf } from '../io/gltf';
import { readGarmentDocument } from '../io/garment_document';
import { InputError } from '../io/types';
import type { BodyInput, GarmentInput } from '../editor/work';

export interface DemoBodyEntry {
  id: string;
  file: string;
  label: string;
}

export interface DemoIndex {
  default: string;
  bodies: DemoBodyEntry[];
}

/** Demo assets, fetched relative to the page (so dist/ can live under any path). */
export class DemoLibrary {
  private index: Promise<DemoIndex> | null = null;
  private bodies = new Map<string, Promise<BodyInput>>();
  private dress: Promise<GarmentInput> | null = null;

  constructor(private readonly base = new URL('demo/', document.baseURI)) {}

  list(): Promise<DemoIndex> {
    this.index ??= fetchBytes(new URL('index.json', this.base)).then((b) => {
      const json = JSON.parse(new TextDecoder().decode(b)) as DemoIndex;
      if (!Array.isArray(json.bodies) || !json.bodies.length) throw new InputError('the demo index lists no bodies');
      return json;
    });
    return this.index;
  }

  body(id: string): Promise<BodyInput> {
    let p = this.bodies.get(id);
    if (!p) {
      p = this.list().then(async (index) => {
        const entry = index.bodies.find((b) => b.id === id);
        if (!entry) throw new InputError(`there is no demo body '${id}'`);
        const { mesh, skeleton, skin, bindPose } = readGltf(await fetchBytes(new URL(entry.file, this.base)), `demo body ${entry.file}`);
        if (!skeleton) throw new InputError(`demo body ${entry.file} has no skeleton`);
        return { name: entry.label, mesh, skeleton, demoId: id, ...(skin && { skin }), ...(bindPose && { bindPose }) };
      });
      p.catch(() => this.bodies.delete(id));
      this.bodies.set(id, p);
    }
    return p;
  }

  /**
   * The demo dress, drafted on the default body, as a textured GLB product file (UVs, the woven
   * check of public/demo/fabric_check.png) read as any garment file is. The same object each
   * time: its look loads once.
   */
  garment(): Promise<GarmentInput> {
    this.dress ??= (async () => {
      const index = await this.list();
      const [body, fabric] = await Promise.all([this.body(index.default), fetchBytes(new URL(FABRIC_FILE, this.base))]);
      // A task of its own, not one long task with the body's parsing.
      await new Promise((resolve) => setTimeout(resolve, 0));
      const glb = await demoDressGlb(makeDemoDress(body.mesh), fabric);
      const document = await readGarmentDocument('demo dress.glb', glb);
      return { name: 'Demo dress', mesh: document.mesh, demo: true, document, documentScale: 1 };
    })();
    this.dress.catch(() => (this.dress = null));
    return this.dress;
  }
}

async function fetchBytes(url: URL): Promise<Uint8Array> {
  const r = await fetch(url);
  if (!r.ok) throw new InputError(`could not load ${url.pathname} (HTTP ${r.status})`);
  return new Uint8Array(await r.arrayBuffer());
}
