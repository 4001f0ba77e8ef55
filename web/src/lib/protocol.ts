// Messages between fitGarment() and its worker (a Web Worker or a worker_threads thread). One
// request per worker: the worker loads the inputs, fits, answers once and is terminated.
import type { FitReport, GirthTarget, Stage } from '../core/core';
import type { MeshData, SkeletonData } from '../io/types';

/**
 * A file as it crosses to the worker: an absolute URL to fetch there, the file's bytes, or
 * JSON text (side inputs given inline). `name` picks the reader (.obj, .glb, .gltf) and
 * names the file in messages.
 */
export type WireFile =
  | { kind: 'url'; url: string; name: string }
  | { kind: 'bytes'; bytes: Uint8Array; name: string }
  | { kind: 'text'; text: string; name: string };

/** A mesh input: a file, or an already parsed mesh (metres unless detected otherwise). */
export type WireMesh = WireFile | { kind: 'mesh'; mesh: MeshData; skeleton?: SkeletonData; name: string };

export interface FitWorkerRequest {
  garment: WireMesh;
  body: WireMesh;
  bodySkeleton?: WireFile | { kind: 'skeleton'; skeleton: SkeletonData; name: string };
  garmentSkeleton: 'auto' | 'body' | WireFile | { kind: 'skeleton'; skeleton: SkeletonData; name: string };
  regions?: WireFile | { kind: 'values'; t: Float64Array; name: string };
  ease?: WireFile | { kind: 'girths'; girths: GirthTarget[]; name: string };
  under: WireMesh[];
  stages: 'align' | 'all';
  coreOptions: Record<string, number>;
  /** Where the worker loads the core's .wasm from; absent: the default beside the library. */
  wasmUrl?: string;
  /** Also send back the body mesh as the fit saw it (metres, posed), e.g. to draw it. */
  includeBody: boolean;
  /** Also send back the fitted garment as a GLB, rigged on the body's skin when it has one. */
  glb: boolean;
}

/** `load` covers fetching and parsing the inputs; the core's stages follow. */
export type FitPhase = 'load' | Stage;

export type FitWorkerMessage =
  | { kind: 'progress'; stage: FitPhase; phase: 'start' | 'end'; ms: number }
  | { kind: 'done'; positions: Float64Array; indices: Uint32Array; body?: MeshData; glb?: Uint8Array; report: FitReport; notes: string[] }
  | { kind: 'error'; message: string; status: string };
