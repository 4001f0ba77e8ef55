// Painting loading regions (§5.1) on the body: a round brush with a smooth falloff. A stroke
// keeps, per vertex, the strongest brush weight it received, and maps the values before the
// stroke through it, so the result does not depend on how many pointer events arrived:
// paint  t = t0 + (1 - t0) * strength * w,   erase  t = t0 * (1 - strength * w).
import * as THREE from 'three';
import type { Viewer } from '../viewer/viewer';
import { ViewTool } from './view_tool';

export interface BrushOptions {
  radius_m: number;
  /** In [0, 1]: how far one stroke moves a vertex towards 1 (paint) or 0 (erase). */
  strength: number;
  erase: boolean;
}

export interface RegionPaintEventMap {
  dragstart: object;
  drag: { values: Float64Array };
  dragend: { before: Float64Array; after: Float64Array };
}

/** Brush weight at distance d from its centre: 1 at the centre, 0 at the rim, C1-smooth. */
export function brushFalloff(d: number, radius: number): number {
  if (d >= radius) return 0;
  const x = d / radius;
  const s = 1 - x * x;
  return s * s;
}

/** Applies one stroke's per-vertex weights to the values before it. */
export function applyStroke(before: Float64Array, weight: Float32Array, brush: BrushOptions, out = new Float64Array(before.length)): Float64Array {
  const s = Math.min(Math.max(brush.strength, 0), 1);
  for (let i = 0; i < before.length; i++) {
    const w = s * weight[i];
    out[i] = brush.erase ? before[i] * (1 - w) : before[i] + (1 - before[i]) * w;
  }
  return out;
}

export class RegionPaintControls extends ViewTool<RegionPaintEventMap> {
  brush: BrushOptions = { radius_m: 0.06, strength: 0.8, erase: false };
  readonly cursor: THREE.Mesh;
  private before = new Float64Array(0);
  private values = new Float64Array(0);
  private weight = new Float32Array(0);
  private readonly last = new THREE.Vector3();
  private readonly point = new THREE.Vector3();
  private readonly step = new THREE.Vector3();
  private readonly normal = new THREE.Vector3();
  private static readonly Z = new THREE.Vector3(0, 0, 1);
  private hoverQueued: PointerEvent | null = null;

  constructor(viewer: Viewer, private readonly regions: () => Float64Array | null) {
    super(viewer);
    // A ring on the surface, drawn on top: visible on any region colour.
    this.cursor = new THREE.Mesh(
      new THREE.RingGeometry(0.9, 1, 48),
      new THREE.MeshBasicMaterial({ color: 0x202020, transparent: true, opacity: 0.85, depthTest: false, depthWrite: false, side: THREE.DoubleSide }),
    );
    this.cursor.visible = false;
    this.cursor.renderOrder = 14;
    viewer.overlay.add(this.cursor);
  }

  private hitBody(e: { clientX: number; clientY: number }, target: THREE.Vector3): boolean {
    const body = this.viewer.body;
    if (!body.visible) return false;
    const hits = this.aim(e).intersectObject(body, false);
    if (!hits.length) return false;
    target.copy(hits[0].point);
    if (hits[0].face) this.normal.copy(hits[0].face.normal);
    return true;
  }

  protected begin(e: PointerEvent): boolean {
    const t = this.regions();
    const n = this.viewer.body.geometry.getAttribute('position')?.count ?? 0;
    if (!t || t.length !== n || !this.hitBody(e, this.point)) return false;
    this.before = t.slice();
    this.values = t.slice();
    this.weight = new Float32Array(n);
    this.dispatchEvent({ type: 'dragstart' });
    this.dab(this.point);
    this.last.copy(this.point);
    this.showValues();
    return true;
  }

  protected move(e: PointerEvent): void {
    if (!this.hitBody(e, this.point)) return;
    this.placeCursor(this.point);
    // Dabs every quarter radius along the segment, so a fast stroke leaves no gaps.
    const gap = this.point.distanceTo(this.last);
    const steps = Math.min(Math.ceil(gap / (0.25 * this.brush.radius_m)), 64);
    for (let k = 1; k <= steps; k++) this.dab(this.step.lerpVectors(this.last, this.point, k / steps));
    this.last.copy(this.point);
    this.showValues();
  }

  protected end(): void {
    this.dispatchEvent({ type: 'dragend', before: this.before, after: this.values.slice() });
  }

  protected override cancelGesture(): void {
    this.viewer.setRegionValues(this.before);
  }

  protected override hover(e: PointerEvent): void {
    // One raycast per frame at most: a 26k-triangle body costs a few ms per ray.
    if (this.hoverQueued) {
      this.hoverQueued = e;
      return;
    }
    this.hoverQueued = e;
    requestAnimationFrame(() => {
      const ev = this.hoverQueued;
      this.hoverQueued = null;
      if (!ev || !this.enabled) return;
      if (this.hitBody(ev, this.point)) this.placeCursor(this.point);
      else this.cursor.visible = false;
      this.viewer.requestRender();
    });
  }

  protected override pointerLeave(): void {
    this.cursor.visible = false;
    this.viewer.requestRender();
  }

  override disconnect(): void {
    super.disconnect();
    this.cursor.visible = false;
  }

  private placeCursor(p: THREE.Vector3): void {
    this.cursor.position.copy(p);
    this.cursor.quaternion.setFromUnitVectors(RegionPaintControls.Z, this.normal);
    this.cursor.scale.setScalar(this.brush.radius_m);
    (this.cursor.material as THREE.MeshBasicMaterial).color.set(this.brush.erase ? 0x1d4ed8 : 0x202020);
    this.cursor.visible = true;
  }

  private dab(c: THREE.Vector3): void {
    const p = this.viewer.body.geometry.getAttribute('position').array as Float32Array;
    const r = this.brush.radius_m, r2 = r * r;
    for (let i = 0, n = this.weight.length; i < n; i++) {
      const dx = p[3 * i] - c.x, dy = p[3 * i + 1] - c.y, dz = p[3 * i + 2] - c.z;
      const d2 = dx * dx + dy * dy + dz * dz;
      if (d2 >= r2) continue;
      const w = brushFalloff(Math.sqrt(d2), r);
      if (w > this.weight[i]) this.weight[i] = w;
    }
  }

  private showValues(): void {
    applyStroke(this.before, this.weight, this.brush, this.values);
    this.viewer.setRegionValues(this.values);
    this.dispatchEvent({ type: 'drag', values: this.values });
  }
}
