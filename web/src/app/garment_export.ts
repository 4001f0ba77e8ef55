// The fitted garment as a file: GLB (glTF binary; rigged on the body's skeleton when the body is
// a skinned glTF, so that it animates with it) or OBJ (the input's own OBJ text kept). The skin
// weights of a fit are asked of the worker once and kept, for the export and for "Try the rig".
import type { SkinWeights } from '../core/core';
import type { Work } from '../editor/work';
import { garmentFromMesh, writeGarmentGlb } from '../io/garment_document';
import { garmentSkin } from '../io/garment_rig';
import { replaceObjPositions, writeObj } from '../io/obj';
import { InputError } from '../io/types';
import type { FitClient } from '../worker/fit_client';
import type { FitOutput } from '../worker/protocol';

export interface ExportedFile {
  name: string;
  data: Uint8Array | string;
  type: string;
  /** Joints of the body's rig the GLB is skinned on (absent: not rigged). */
  riggedJoints?: number;
}

export class GarmentExport {
  private rigWeights: { fit: FitOutput; weights: Promise<SkinWeights> } | null = null;

  constructor(private readonly client: FitClient) {}

  /** The fit `fit` of the work's garment as a file. */
  async file(work: Work, fit: FitOutput | null, format: 'glb' | 'obj'): Promise<ExportedFile> {
    const g = work.garment;
    if (!g || !fit) throw new InputError('there is no fitted garment yet');
    const name = `${g.name.replace(/[^\w.-]+/g, '_')}_fitted`;
    if (format === 'glb') {
      // What the view shows: the garment's own file with its materials and textures, fitted
      // (a garment without its file, as a project keeps it, as one plain primitive); rigged on
      // the body's skin (in the body's units, metres), else in the file's own units.
      const skin = work.body?.skin;
      const doc = g.document ?? garmentFromMesh(g.mesh, g.name);
      const s = g.document ? g.documentScale ?? 1 : 1;
      let data: Uint8Array;
      if (skin) {
        const w = await this.skinWeights(fit, skin.weights);
        data = await writeGarmentGlb(doc, fit.positions, { skin: garmentSkin(skin.rig, w.joints, w.weights) });
      } else {
        data = await writeGarmentGlb(doc, s === 1 ? fit.positions : fit.positions.map((x) => x / s));
      }
      return { name: `${name}.glb`, data, type: 'model/gltf-binary', ...(skin && { riggedJoints: skin.rig.names.length }) };
    }
    const header = `fitted by garment-fit onto ${work.body?.name ?? 'a body'}`;
    const text = g.objText ? replaceObjPositions(g.objText, g.name, fit.positions) : writeObj({ ...g.mesh, positions: fit.positions }, header);
    return { name: `${name}.obj`, data: text, type: 'text/plain' };
  }

  /** Skin weights of a fit from the rigged body's `body`, asked of the worker once per fit. */
  skinWeights(fit: FitOutput, body: SkinWeights): Promise<SkinWeights> {
    if (this.rigWeights?.fit !== fit) {
      const weights = this.client.skinWeights(body);
      weights.catch(() => { if (this.rigWeights?.weights === weights) this.rigWeights = null; });   // asked again next time
      this.rigWeights = { fit, weights };
    }
    return this.rigWeights.weights;
  }
}
