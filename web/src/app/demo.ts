// The built-in demo: bodies listed in public/demo/index.json (rigged GLBs made by
// scripts/demo/make_demo_bodies.py) and the project's own procedural dress, drafted on the
// default body so that choosing another body shows the same dress fitted to it.
import { makeDemoDress } from '../demo/dress';
import { readGltf } from '../io/gltf';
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

  /** The demo dress, drafted on the default body. */
  async garment(): Promise<GarmentInput> {
    const index = await this.list();
    const body = await this.body(index.default);
    // A task of its own, not one long task with the body's parsing.
    await new Promise((resolve) => setTimeout(resolve, 0));
    const dress = makeDemoDress(body.mesh);
    return { name: 'Demo dress', mesh: { positions: dress.positions, indices: dress.indices }, demo: true };
  }
}

async function fetchBytes(url: URL): Promise<Uint8Array> {
  const r = await fetch(url);
  if (!r.ok) throw new InputError(`could not load ${url.pathname} (HTTP ${r.status})`);
  return new Uint8Array(await r.arrayBuffer());
}
