// window.__garmentFit: read-only views of the app's state for the browser tests and the speed
// measurements, plus helpers that map scene points to screen pixels (to aim real mouse drags).
// Installed only when the page's URL carries TEST_HOOK_FLAG (tests/e2e/harness.ts adds it).
import * as THREE from 'three';
import type { App, ToolName } from './app';
import { projectJson } from './project';

/** The URL query parameter that asks the page for the hook: `index.html?test-hook`. */
export const TEST_HOOK_FLAG = 'test-hook';

export interface GarmentFitHook {
  status(): string;
  state(): HookState;
  result(): number[] | null;
  regions(): number[] | null;
  pixelStats(): ReturnType<App['viewer']['pixelStats']>;
  perf(): App['perf'] & { frames: { start: number; duration: number }[] };
  project(): string;
  exportFile(format: 'glb' | 'obj'): Promise<{ name: string; base64: string }>;
  /** Garment vertex positions as drawn (the fit, or the fit moved by "Try the rig"). */
  shownGarment(): number[];
  /** The garment's look as drawn: each primitive's vertices in world space (null: drawn plain). */
  shownLook(): { mesh: number; primitive: number; positions: number[] }[] | null;
  /** Client (CSS pixel) coordinates of a scene point. */
  toScreen(p: [number, number, number]): { x: number; y: number };
  /** Screen position of a shown garment-skeleton joint, by name. */
  jointScreen(name: string): { x: number; y: number; index: number } | null;
  girthHandleScreen(girthId: number, k: number): { x: number; y: number } | null;
  /**
   * Screen position of the front-most vertex of the body or the fitted garment near height
   * `y` (within 2 cm) and near the middle (|x - xMid| < 6 cm): a point a click surely hits.
   */
  frontPoint(what: 'body' | 'garment', y: number): { x: number; y: number; point: [number, number, number] } | null;
  setTool(t: ToolName): void;
  /** Resolves once no fit is running or queued and the worker has answered everything. */
  idle(): Promise<void>;
}

export interface HookState {
  status: string;
  tool: ToolName;
  fits: number;
  lastError: string | null;
  body: { name: string; vertices: number; joints: number; demoId?: string } | null;
  garment: { name: string; vertices: number } | null;
  /** How the garment is drawn: its file's look (textured or not), or plain (the fit mesh in one colour or the heat map). */
  garmentLook: 'textured' | 'untextured' | 'plain';
  shownJoints: string[];
  garmentSkeleton: { heads: number[]; constrained: number[] } | null;
  girths: { id: number; garment_m: number | null; body_m: number | null; target_m: number | null }[];
  selectedGirth: number;
  report: unknown;
  history: { undo: string | null; redo: string | null };
  workerStarts: number;
  fitRunning: boolean;
  inFlight: string[];
  autosaves: number;
  renders: number;
  /** The Drape action: idle, running or draped (kept), and the frames its last drape drew. */
  drape: { state: string; frames: number; fps: number };
}

export function installTestHook(app: App): void {
  const v = new THREE.Vector3();
  const toScreen = (p: [number, number, number]) => {
    v.fromArray(p).project(app.viewer.camera);
    const r = app.viewer.renderer.domElement.getBoundingClientRect();
    return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height };
  };
  const hook: GarmentFitHook = {
    status: () => app.status,
    state: () => {
      const { body, garment, garmentSkeleton } = app.work;
      return {
        status: app.status,
        tool: app.tool,
        fits: app.fits,
        lastError: app.lastError,
        body: body ? { name: body.name, vertices: body.mesh.positions.length / 3, joints: body.skeleton.names.length, demoId: body.demoId } : null,
        garment: garment ? { name: garment.name, vertices: garment.mesh.positions.length / 3 } : null,
        garmentLook: !app.viewer.showsLook ? 'plain' : app.viewer.lookTextured ? 'textured' : 'untextured',
        shownJoints: app.shownJoints.map((j) => body?.skeleton.names[j] ?? String(j)),
        garmentSkeleton: garmentSkeleton ? { heads: Array.from(garmentSkeleton.heads), constrained: Array.from(garmentSkeleton.constrained) } : null,
        girths: app.girths.rows().map((r) => ({ id: r.girth.id, garment_m: r.garment_m, body_m: r.body_m, target_m: r.target_m })),
        selectedGirth: app.girths.selected,
        report: app.lastFit?.report ?? null,
        history: { undo: app.history.undoLabel, redo: app.history.redoLabel },
        workerStarts: app.client.starts,
        fitRunning: app.runner.busy,
        inFlight: app.client.inFlight,
        autosaves: app.autosave.saves,
        renders: app.viewer.renders,
        drape: { state: app.drape.state, frames: app.drape.frames, fps: app.drape.fps },
      };
    },
    result: () => (app.lastFit ? Array.from(app.lastFit.positions) : null),
    shownGarment: () => Array.from(app.viewer.garmentPositions() ?? []),
    shownLook: () => app.viewer.lookPositions(),
    regions: () => {
      const t = app.regionValues();
      return t ? Array.from(t) : null;
    },
    pixelStats: () => app.viewer.pixelStats(),
    perf: () => ({ ...app.perf, frames: app.viewer.frames }),
    project: () => projectJson(app.work),
    exportFile: async (format) => {
      const f = await app.exportBytes(format);
      const bytes = typeof f.data === 'string' ? new TextEncoder().encode(f.data) : f.data;
      let s = '';
      for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
      return { name: f.name, base64: btoa(s) };
    },
    toScreen,
    jointScreen: (name) => {
      const s = app.work.garmentSkeleton, b = app.work.body;
      if (!s || !b) return null;
      const j = b.skeleton.names.indexOf(name);
      if (j < 0 || !app.shownJoints.includes(j)) return null;
      return { ...toScreen([s.heads[3 * j], s.heads[3 * j + 1], s.heads[3 * j + 2]]), index: j };
    },
    girthHandleScreen: (id, k) => {
      const c = app.girths.shownControl(id);
      return c ? toScreen([c[3 * k], c[3 * k + 1], c[3 * k + 2]]) : null;
    },
    frontPoint: (what, y) => {
      const p = what === 'body' ? app.work.body?.mesh.positions : app.lastFit?.positions;
      if (!p) return null;
      let lo = Infinity, hi = -Infinity;
      for (let i = 0; i < p.length; i += 3) {
        lo = Math.min(lo, p[i]);
        hi = Math.max(hi, p[i]);
      }
      const mid = (lo + hi) / 2;
      let best = -1;
      for (let i = 0; i < p.length; i += 3) {
        if (Math.abs(p[i + 1] - y) < 0.02 && Math.abs(p[i] - mid) < 0.06 && (best < 0 || p[i + 2] > p[best + 2])) best = i;
      }
      if (best < 0) return null;
      const point: [number, number, number] = [p[best], p[best + 1], p[best + 2]];
      return { ...toScreen(point), point };
    },
    setTool: (t) => app.setTool(t),
    idle: async () => {
      for (let i = 0; i < 600; i++) {
        if (!app.busy) return;
        await new Promise((r) => setTimeout(r, 25));
      }
      throw new Error('the app did not become idle within 15 s');
    },
  };
  (window as unknown as { __garmentFit: GarmentFitHook }).__garmentFit = hook;
}
