// The garment's look in the view: its file's materials and textures, drawn from a GLB of the
// garment document written once at its own positions (the view moves it to the fit).
import type { GarmentDocument } from '../io/garment_document';
import { garmentGlbMaps, writeGarmentGlb } from '../io/garment_document';
import type { GarmentLookSource } from '../viewer/viewer';
import type { DemoLibrary } from './demo';
import type { LoadedWork } from './project';

export class GarmentLooks {
  /** The GLB of each garment document as written at its own positions, with its maps. */
  private readonly looks = new WeakMap<GarmentDocument, Promise<GarmentLookSource>>();

  constructor(private readonly demo: DemoLibrary) {}

  lookOf(doc: GarmentDocument, unitScale: number): Promise<GarmentLookSource> {
    let p = this.looks.get(doc);
    if (p === undefined) {
      p = writeGarmentGlb(doc, doc.mesh.positions).then((glb) => ({ glb, maps: garmentGlbMaps(doc), fitMesh: doc.mesh, unitScale }));
      this.looks.set(doc, p);
    }
    return p;
  }

  // An autosaved demo garment gets its document back (the demo dress is drafted the same way
  // each time); another garment comes back plain (a project keeps its mesh, not its file).
  async restore(w: LoadedWork): Promise<void> {
    if (!w.garment.demo || w.garment.document) return;
    try {
      const demo = await this.demo.garment();
      const a = demo.mesh.positions, b = w.garment.mesh.positions;
      if (a.length === b.length && a.every((x, i) => Math.abs(x - b[i]) < 1e-9) && demo.mesh.indices.length === w.garment.mesh.indices.length) {
        w.garment = { ...w.garment, document: demo.document, documentScale: demo.documentScale };
      }
    } catch {
      // The demo's files are missing: the garment is drawn plain.
    }
  }
}
