// recommendSize(garments, body): fits each size of a garment onto the body (fitGarment) and
// tells which size fits (web/src/body_model/sizes.ts), in the page or in Node.
import type { LoadedBodyModel, MadeBody } from '../body_model/make_body';
import { bodyGirths, garmentGirthAt, type SizeOptions, type SizeTable, SIZE_GIRTHS, sizeTable, type SizeGirth } from '../body_model/sizes';
import { readMesh } from '../io/read_mesh';
import { detectUnits } from '../io/units';
import type { MeshData } from '../io/types';
import type { FitGarmentOptions, FitGarmentResult, MeshSource } from './fit_garment';

export type { SizeOptions, SizeTable, SizeRow, SizeGirthRow } from '../body_model/sizes';

/** One size of the garment: its name (S, M, ...) and its mesh (file bytes or parsed arrays). */
export interface GarmentSize { name: string; garment: Uint8Array | ArrayBuffer | MeshData }

export interface RecommendSizeOptions extends SizeOptions {
  /** Options of each fit (garmentSkeleton, coreOptions, wasmUrl, signal, ...). */
  fit?: FitGarmentOptions;
  /** Called with each size's fit as it finishes (to show it). */
  onFit?: (name: string, result: FitGarmentResult) => void;
}

export interface SizesEnvironment {
  fit: (garment: MeshSource, body: MeshSource, options?: FitGarmentOptions) => Promise<FitGarmentResult>;
  model: () => Promise<LoadedBodyModel>;
}

export async function recommendSizeIn(env: SizesEnvironment, sizes: GarmentSize[], body: MadeBody | Uint8Array | ArrayBuffer, options: RecommendSizeOptions = {}): Promise<SizeTable> {
  if (!sizes.length) throw new Error('recommendSize: no sizes given');
  const bodyBytes = 'glb' in body ? body.glb : body instanceof Uint8Array ? body : new Uint8Array(body);
  const bodyMesh = 'glb' in body ? body.mesh : detectUnits(readMesh('body.glb', bodyBytes).mesh, 'body').mesh;
  const { girths, planes } = bodyGirths(await env.model(), bodyMesh.positions);
  const rows = [];
  for (const s of sizes) {
    const rest = 'positions' in s.garment ? s.garment : detectUnits(readMesh(`${s.name}.glb`, s.garment instanceof Uint8Array ? s.garment : new Uint8Array(s.garment)).mesh, s.name).mesh;
    const r = await env.fit({ positions: rest.positions, indices: rest.indices }, bodyBytes, { garmentSkeleton: 'auto', ...options.fit });
    options.onFit?.(s.name, r);
    const garment = {} as Record<SizeGirth, number | null>;
    for (const g of SIZE_GIRTHS) garment[g] = garmentGirthAt(rest.positions, r.positions, r.indices, planes[g]);
    const metrics = r.report.metrics as unknown as Record<string, number> | undefined;
    rows.push({ name: s.name, garment, ...(metrics ? { metrics } : {}) });
  }
  return sizeTable(girths, rows, options);
}
