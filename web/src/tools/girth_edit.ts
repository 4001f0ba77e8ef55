// Editing girth curves (§5.4): a click on the garment places a new cutting plane there; a
// control-point handle drags within its girth's plane, and the curve and its length follow
// live. One handle drag = one dragend = one undoable edit.
import * as THREE from 'three';
import type { Plane } from '../core/core';
import type { GirthView } from '../viewer/girth_view';
import type { Viewer } from '../viewer/viewer';
import { ViewTool } from './view_tool';

export interface GirthEditEventMap {
  place: { point: [number, number, number] };
  select: { girthId: number };
  dragstart: { girthId: number };
  drag: { girthId: number; control: Float64Array; length_m: number };
  dragend: { girthId: number; control: Float64Array };
}

export interface GirthSource {
  views(): GirthView[];
  control(girthId: number): Float64Array | null;
  plane(girthId: number): Plane | null;
  /** Length (m) of the curve of these control points. */
  length(control: Float64Array): number;
}

export class GirthEditControls extends ViewTool<GirthEditEventMap> {
  private readonly plane = new THREE.Plane();
  private readonly hit = new THREE.Vector3();
  private readonly offset = new THREE.Vector3();
  private readonly normal = new THREE.Vector3();
  private readonly origin = new THREE.Vector3();
  private girthId = -1;
  private point = -1;
  private control = new Float64Array(0);

  constructor(viewer: Viewer, private readonly source: GirthSource) {
    super(viewer);
  }

  protected begin(e: PointerEvent): boolean {
    const handles = this.source.views().flatMap((v) => v.handles.filter((h) => h.visible && v.visible));
    const hits = this.aim(e).intersectObjects(handles, false);
    if (!hits.length) return false;
    const { girth, point } = hits[0].object.userData as { girth: number; point: number };
    const control = this.source.control(girth), plane = this.source.plane(girth);
    if (!control || !plane) return false;
    this.girthId = girth;
    this.point = point;
    this.control = control.slice();
    this.normal.fromArray(plane.normal).normalize();
    this.origin.fromArray(this.control, 3 * point);
    this.plane.setFromNormalAndCoplanarPoint(this.normal, this.origin);
    // A plane seen edge-on gives no stable hit: fall back to the plane facing the camera.
    if (Math.abs(this.raycaster.ray.direction.dot(this.normal)) < 0.15) {
      this.plane.setFromNormalAndCoplanarPoint(this.viewer.viewDirection(this.hit), this.origin);
    }
    if (this.raycaster.ray.intersectPlane(this.plane, this.hit)) this.offset.subVectors(this.origin, this.hit);
    else this.offset.set(0, 0, 0);
    this.dispatchEvent({ type: 'select', girthId: girth });
    this.dispatchEvent({ type: 'dragstart', girthId: girth });
    return true;
  }

  protected move(e: PointerEvent): void {
    if (!this.aim(e).ray.intersectPlane(this.plane, this.hit)) return;
    this.hit.add(this.offset);
    // Keep the point in the girth's own plane (the fallback plane is not it).
    const girthPlane = this.source.plane(this.girthId);
    if (girthPlane) {
      this.origin.fromArray(girthPlane.point);
      const d = this.hit.dot(this.normal) - this.origin.dot(this.normal);
      this.hit.addScaledVector(this.normal, -d);
    }
    this.hit.toArray(this.control, 3 * this.point);
    const view = this.source.views().find((v) => v.girthId === this.girthId);
    view?.setControl(this.control);
    this.viewer.requestRender();
    this.dispatchEvent({ type: 'drag', girthId: this.girthId, control: this.control, length_m: this.source.length(this.control) });
  }

  protected end(): void {
    this.dispatchEvent({ type: 'dragend', girthId: this.girthId, control: this.control.slice() });
    this.girthId = -1;
  }

  protected override cancelGesture(): void {
    const c = this.source.control(this.girthId);
    this.source.views().find((v) => v.girthId === this.girthId)?.setControl(c ?? this.control);
    this.girthId = -1;
  }

  protected override click(e: PointerEvent): void {
    const g = this.viewer.garment;
    // The fitted garment on screen: plain (this mesh) or with its look (drawn from the same positions).
    if (!this.viewer.garmentShown) return;
    const hits = this.aim(e).intersectObject(g, false);
    if (!hits.length) return;
    const p = hits[0].point;
    this.dispatchEvent({ type: 'place', point: [p.x, p.y, p.z] });
  }
}
