// Types of the Emscripten glue (3.1.6 cannot generate them). Copied next to the generated
// garment_fit_core.mjs by scripts/build-wasm.sh. Only core.ts uses these. npm run check:core
// checks each declaration against the GF_EXPORT functions of wasm-core/src/boundary.cpp.
export interface GarmentFitModule {
  HEAPU8: Uint8Array;
  _malloc(bytes: number): number;
  _free(ptr: number): void;
  UTF8ToString(ptr: number): string;
  stringToUTF8(s: string, ptr: number, maxBytes: number): void;
  lengthBytesUTF8(s: string): number;
  _gf_last_error(): number;
  _gf_session_create(): number;
  _gf_session_destroy(h: number): void;
  _gf_set_body(h: number, V: number, nv: number, F: number, nf: number): number;
  _gf_set_body_skeleton(h: number, parent: number, head: number, tail: number, nj: number, names: number, rotation: number): number;
  _gf_add_under_layer(h: number, V: number, nv: number, F: number, nf: number): number;
  _gf_clear_under_layers(h: number): number;
  _gf_set_garment(h: number, V: number, nv: number, F: number, nf: number): number;
  _gf_set_garment_skeleton(h: number, head: number, tail: number, nj: number): number;
  _gf_auto_garment_skeleton(h: number, restHead: number, restTail: number, nj: number, restBody: number, nv: number): number;
  _gf_embed_garment_skeleton(h: number, head: number, tail: number, nj: number, view: number): number;
  _gf_get_garment_skeleton(h: number, head: number, tail: number, constrained: number, nj: number): number;
  _gf_set_regions(h: number, t: number, nv: number): number;
  _gf_get_regions(h: number, t: number, nv: number): number;
  _gf_set_option(h: number, name: number, value: number): number;
  _gf_set_girths(h: number, planes: number, kinds: number, values: number, controls: number, ncontrol: number, count: number): number;
  _gf_girth_curve(h: number, plane: number, ncontrol: number, control: number, lengths: number): number;
  _gf_run(h: number, stage: number): number;
  _gf_garment_vertex_count(h: number): number;
  _gf_get_result(h: number, V: number, nv: number): number;
  _gf_report_json(h: number): number;
  _gf_measure(h: number, V: number, nv: number): number;
  _gf_skin_weights(h: number, bodyJoint: number, bodyWeight: number, nb: number, joint: number, weight: number, nv: number): number;
  _gf_measured_json(): number;
  _gf_get_garment_skeleton_confidence(h: number, confidence: number, nj: number): number;
  _gf_distance_field_create(V: number, nv: number, F: number, nf: number): number;
  _gf_distance_field_destroy(h: number): void;
  _gf_distance_field_query(h: number, P: number, np: number, cap: number, out: number): number;
  _gf_girth_curve_weights(ncontrol: number, nsamples: number, out: number): number;
  _gf_drape_start(h: number): number;
  _gf_drape_step(h: number, steps: number, maxMs: number, V: number, nv: number, state: number): number;
  _gf_drape_finish(h: number): number;
  _gf_drape_discard(h: number): number;
}
export interface ModuleOptions {
  wasmBinary?: ArrayBuffer | Uint8Array;
  locateFile?: (path: string, prefix: string) => string;
}
declare function createGarmentFitCore(options?: ModuleOptions): Promise<GarmentFitModule>;
export default createGarmentFitCore;
