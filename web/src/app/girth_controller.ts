// Girths (§5.4) in the app: placing cutting planes, measuring their curves on the current
// result (the core's girthCurve), editing control points, and turning edited girths into the
// core's targets. A girth that was never edited only measures: it is not sent to the core.
// Curves are drawn and measured by the core's weights (core/girth_sampler.ts), loaded once.
import * as THREE from 'three';
import { GIRTH_CONTROL_POINTS, type GirthCurve, type GirthTarget, type Plane } from '../core/core';
import type { GirthCurveSampler } from '../core/girth_sampler';
import { EditCommand } from '../editor/history';
import type { Girth, GirthMeasure } from '../editor/work';
import { GirthEditControls } from '../tools/girth_edit';
import { GIRTH_COLORS, GirthView } from '../viewer/girth_view';
import type { Viewer } from '../viewer/viewer';
import { CancelledError } from '../worker/fit_client';
import type { ToolName } from './tool_name';

/** Points a girth curve is drawn with, and measured with (a polyline this fine is within 0.1 mm of the curve). */
const DRAWN_SAMPLES = 192;
const MEASURED_SAMPLES = 24 * GIRTH_CONTROL_POINTS;

/** What the girths need of the app: the work's girths, the view, the worker, and the one way to record an edit. */
export interface GirthHost {
  readonly viewer: Viewer;
  girths(): Girth[];
  /** Whether a fit is on screen (girths are measured on it). */
  hasFit(): boolean;
  tool(): ToolName;
  /** Records an edit of the girths (undoable) and re-fits. */
  execute(cmd: EditCommand): void;
  /** Something the panels show changed. */
  changed(): void;
  showError(message: string): void;
  setGirths(targets: GirthTarget[]): Promise<null>;
  girthCurve(plane: Plane): Promise<GirthCurve>;
  girthCurveSampler(samples: number): Promise<GirthCurveSampler>;
}

/** The curves as the core evaluates them: drawn, and measured. */
interface CurveSamplers {
  drawn: GirthCurveSampler;
  measured: GirthCurveSampler;
}

export interface GirthRow {
  girth: Girth;
  color: number;
  /** Measured on the current fit (m), null until measured. */
  garment_m: number | null;
  body_m: number | null;
  /** Length of the edited target curve (m), null when only measuring. */
  target_m: number | null;
}

export class GirthController {
  readonly controls: GirthEditControls;
  selected = -1;
  /** Length (m) of the curve being dragged, for the live readout. */
  liveLength_m: number | null = null;
  private readonly views = new Map<number, GirthView>();
  private readonly measures = new Map<number, GirthMeasure>();
  private readonly handleGeometry = new THREE.SphereGeometry(0.008, 12, 8);
  private readonly group = new THREE.Group();
  private sentKey = '';
  private visibleForTool = true;
  private measureGeneration = 0;
  private curves: CurveSamplers | null = null;
  private curvesLoading: Promise<CurveSamplers> | null = null;

  constructor(private readonly app: GirthHost) {
    app.viewer.overlay.add(this.group);
    this.controls = new GirthEditControls(app.viewer, {
      views: () => [...this.views.values()],
      control: (id) => this.shownControl(id),
      plane: (id) => this.find(id)?.plane ?? null,
      length: (control) => this.length(control),
    });
    this.controls.addEventListener('place', (e) => void this.place(e.point));
    this.controls.addEventListener('select', (e) => this.select(e.girthId));
    this.controls.addEventListener('drag', (e) => {
      this.liveLength_m = e.length_m;
      this.app.changed();
    });
    this.controls.addEventListener('dragend', (e) => {
      this.liveLength_m = null;
      this.replace(e.girthId, (g) => ({ ...g, target: e.control }), 'Edit girth');
    });
  }

  get list(): Girth[] {
    return this.app.girths();
  }

  /** Loads the core's curve weights (once; again after a failure). Girths are shown after it. */
  async loadCurves(): Promise<void> {
    if (this.curves) return;
    this.curvesLoading ??= Promise.all([this.app.girthCurveSampler(DRAWN_SAMPLES), this.app.girthCurveSampler(MEASURED_SAMPLES)])
      .then(([drawn, measured]) => (this.curves = { drawn, measured }))
      .finally(() => (this.curvesLoading = null));
    await this.curvesLoading;
  }

  /** Length (m) of the curve of these control points (after loadCurves()). */
  length(control: ArrayLike<number>): number {
    if (!this.curves) throw new Error('the girth curves are not loaded yet');
    return this.curves.measured.length(control);
  }

  rows(): GirthRow[] {
    return this.list.map((g, i) => {
      const m = this.measures.get(g.id);
      return {
        girth: g,
        color: GIRTH_COLORS[i % GIRTH_COLORS.length],
        garment_m: m ? m.curve.garment_m : null,
        body_m: m ? m.curve.body_m : null,
        target_m: g.target && this.curves ? this.length(g.target) : null,
      };
    });
  }

  find(id: number): Girth | undefined {
    return this.list.find((g) => g.id === id);
  }

  /** Control points on screen: the edited target, else the measured curve. */
  shownControl(id: number): Float64Array | null {
    return this.find(id)?.target ?? this.measures.get(id)?.curve.control ?? null;
  }

  reset(): void {
    for (const v of this.views.values()) {
      this.group.remove(v);
      v.dispose();
    }
    this.views.clear();
    this.measures.clear();
    this.selected = -1;
    // Unknown to us what the core holds now: the next sync sends the targets in any case.
    this.sentKey = '';
  }

  /** Girths without their targets (kept as measuring planes when the body changes). */
  measuresOnly(): Girth[] {
    return this.list.map((g) => ({ ...g, target: null }));
  }

  /**
   * Brings views and the core in line with the work's girths. Returns true when the core's
   * targets changed (so a re-fit is needed).
   */
  sync(): boolean {
    // Views change on screen only when there are girths or some were removed.
    let redraw = this.list.length > 0;
    for (const [id, v] of this.views) {
      if (!this.find(id)) {
        redraw = true;
        this.group.remove(v);
        v.dispose();
        this.views.delete(id);
        this.measures.delete(id);
      }
    }
    const drawn = this.curves?.drawn;
    if (this.list.length && !drawn) throw new Error('the girth curves are not loaded yet');
    this.list.forEach((g, i) => {
      let v = this.views.get(g.id);
      if (!v) {
        v = new GirthView(g.id, GIRTH_COLORS[i % GIRTH_COLORS.length], this.handleGeometry, drawn!);
        this.views.set(g.id, v);
        this.group.add(v);
      }
      v.setPlane(g.plane);
      const c = this.shownControl(g.id);
      v.visible = !!c;
      if (c) v.setControl(c);
    });
    if (this.selected >= 0 && !this.find(this.selected)) this.selected = -1;
    this.updateSelection();
    const targets = this.targets();
    const key = this.targetsKey(targets);
    const changed = key !== this.sentKey;
    if (changed) {
      this.sentKey = key;
      this.app.setGirths(targets).catch((e: Error) => {
        if (!(e instanceof CancelledError)) this.app.showError(`The girth targets were refused: ${e.message}`);
      });
    } else {
      // With new targets the re-fit that follows measures; measuring now would make the core
      // run the stale stages inside the query.
      void this.remeasure();
    }
    if (redraw) this.app.viewer.requestRender();
    return changed;
  }

  targets(): GirthTarget[] {
    return this.list
      .filter((g) => g.target)
      .map((g) => ({ plane: g.plane, kind: 'control_points' as const, control: g.target! }));
  }

  /** The targets as text: equal texts, equal targets (part of the app's edit key). */
  targetsKey(targets = this.targets()): string {
    return JSON.stringify(targets, (_k, v) => (v instanceof Float64Array ? Array.from(v) : v));
  }

  /** Display names of the girths sent as targets, in the order of targets(). */
  targetNames(): string[] {
    return this.list.flatMap((g, i) => (g.target ? [`Girth ${i + 1}`] : []));
  }

  /** Measures every girth on the current result (after each fit). */
  async remeasure(): Promise<void> {
    if (!this.app.hasFit() || !this.list.length || !this.curves) return;
    const generation = ++this.measureGeneration;
    await Promise.all(
      this.list.map(async (g) => {
        try {
          const curve = await this.app.girthCurve(g.plane);
          if (generation !== this.measureGeneration || !this.find(g.id)) return;
          this.measures.set(g.id, { curve, shown_m: this.length(g.target ?? curve.control) });
          const v = this.views.get(g.id);
          if (v) {
            v.visible = true;
            v.setControl(g.target ?? curve.control);
          }
        } catch {
          this.measures.delete(g.id);
        }
      }),
    );
    this.app.viewer.requestRender();
    this.app.changed();
  }

  select(id: number): void {
    this.selected = id;
    this.updateSelection();
    this.app.viewer.requestRender();
    this.app.changed();
  }

  showForTool(tool: ToolName): void {
    this.visibleForTool = tool === 'girth' || tool === 'view';
    this.group.visible = this.visibleForTool;
    this.updateSelection(tool === 'girth');
  }

  /** A click on the garment: a horizontal girth through that point. */
  async place(point: [number, number, number]): Promise<void> {
    const plane: Plane = { point, normal: [0, 1, 0] };
    try {
      await this.app.girthCurve(plane);
    } catch (e) {
      if (!(e instanceof CancelledError)) this.app.showError(`No girth here: ${(e as Error).message}`);
      return;
    }
    const id = Math.max(0, ...this.list.map((g) => g.id)) + 1;
    const girth: Girth = { id, plane, tilt_deg: [0, 0], target: null };
    this.selected = id;
    this.app.execute(new EditCommand('Add girth', 'girths', this.list, [...this.list, girth]));
    // Seen edge-on a girth is a line: turn the view to look down on it.
    const cam = this.app.viewer.camera.position;
    const elevation = Math.atan2(cam.y - point[1], Math.hypot(cam.x - point[0], cam.z - point[2]));
    if (Math.abs(elevation) < (15 * Math.PI) / 180) this.app.viewer.lookFromAbove(point, 35);
  }

  remove(id: number): void {
    if (!this.find(id)) return;
    this.app.execute(new EditCommand('Remove girth', 'girths', this.list, this.list.filter((g) => g.id !== id)));
  }

  /** Tilts a girth's plane (degrees about X and Z); its edits start over in the new plane. */
  tilt(id: number, tilt_deg: [number, number]): void {
    this.replace(id, (g) => ({ ...g, tilt_deg, plane: { point: g.plane.point, normal: tiltedNormal(tilt_deg[0], tilt_deg[1]) }, target: null }), 'Tilt girth');
  }

  /** Moves a girth's plane up or down (m); its edits start over. */
  moveTo(id: number, y: number): void {
    this.replace(id, (g) => ({ ...g, plane: { point: [g.plane.point[0], y, g.plane.point[2]], normal: g.plane.normal }, target: null }), 'Move girth');
  }

  /** Grows or shrinks a girth by `delta_m` (scaling its curve about its centre, in its plane). */
  ease(id: number, delta_m: number): void {
    const c = this.shownControl(id);
    if (!c) return;
    const len = this.length(c);
    if (!(len > 0) || len + delta_m <= 0.05) return;
    const s = (len + delta_m) / len;
    const k = GIRTH_CONTROL_POINTS;
    const centre = [0, 0, 0];
    for (let i = 0; i < k; i++) for (let a = 0; a < 3; a++) centre[a] += c[3 * i + a] / k;
    const target = new Float64Array(3 * k);
    for (let i = 0; i < k; i++) for (let a = 0; a < 3; a++) target[3 * i + a] = centre[a] + s * (c[3 * i + a] - centre[a]);
    this.replace(id, (g) => ({ ...g, target }), delta_m > 0 ? 'Loosen girth' : 'Tighten girth');
  }

  /** Drops a girth's edits (it measures again). */
  clearTarget(id: number): void {
    if (!this.find(id)?.target) return;
    this.replace(id, (g) => ({ ...g, target: null }), 'Reset girth');
  }

  private replace(id: number, f: (g: Girth) => Girth, label: string): void {
    if (!this.find(id)) return;
    this.app.execute(new EditCommand(label, 'girths', this.list, this.list.map((g) => (g.id === id ? f(g) : g))));
  }

  private updateSelection(showHandles = this.app.tool() === 'girth'): void {
    for (const [id, v] of this.views) v.setSelected(showHandles && id === this.selected);
  }
}

/** Unit normal of a plane tilted by (about X, about Z) degrees from horizontal (+Y). */
export function tiltedNormal(tiltX_deg: number, tiltZ_deg: number): [number, number, number] {
  const a = (tiltX_deg * Math.PI) / 180, b = (tiltZ_deg * Math.PI) / 180;
  // R_z(b) R_x(a) (0, 1, 0)
  const y0 = Math.cos(a), z0 = Math.sin(a);
  return [-Math.sin(b) * y0, Math.cos(b) * y0, z0];
}
