// Dragging garment-skeleton joints (§4.1): a joint moves in the plane through it that is
// perpendicular to the view; on release the app re-embeds the whole skeleton along the view
// direction. The drag works on a draft copy, sent with each move (for previews); one drag =
// one dragend = one undoable edit.
import * as THREE from 'three';
import type { SkeletonView } from '../viewer/skeleton_view';
import type { Viewer } from '../viewer/viewer';
import { ViewTool } from './view_tool';

export interface JointDragEventMap {
  dragstart: { joint: number };
  /** The draft after this move (the tool's own arrays: copy to keep), as dragend carries it. */
  drag: { joint: number; heads: Float64Array; tails: Float64Array; view: [number, number, number] };
  /** The drafted skeleton after the drag; `view` is the unit view direction during it. */
  dragend: { joint: number; heads: Float64Array; tails: Float64Array; view: [number, number, number] };
  /** The drag was dropped (the tool switched off mid-drag): the skeleton stays as it was. */
  dragcancel: object;
  hoveron: { joint: number };
  hoveroff: object;
}

export interface JointSource {
  heads: Float64Array;
  tails: Float64Array;
}

export class JointDragControls extends ViewTool<JointDragEventMap> {
  private readonly plane = new THREE.Plane();
  private readonly hit = new THREE.Vector3();
  private readonly offset = new THREE.Vector3();
  private readonly start = new THREE.Vector3();
  private readonly dir = new THREE.Vector3();
  private joint = -1;
  private hovered = -1;
  private heads = new Float64Array(0);
  private tails = new Float64Array(0);
  // Joints whose bone tail sits on the dragged joint (its parent bone): their tails follow.
  private followers: number[] = [];

  constructor(viewer: Viewer, private readonly view: SkeletonView, private readonly source: () => JointSource | null) {
    super(viewer);
  }

  private pickJoint(e: PointerEvent): number {
    const hits = this.aim(e).intersectObjects(this.view.handles, false);
    return hits.length ? (hits[0].object.userData.joint as number) : -1;
  }

  protected begin(e: PointerEvent): boolean {
    const src = this.source();
    if (!src || !this.view.visible) return false;
    const j = this.pickJoint(e);
    if (j < 0) return false;
    this.joint = j;
    this.heads = src.heads.slice();
    this.tails = src.tails.slice();
    this.start.fromArray(this.heads, 3 * j);
    this.followers = [];
    for (let k = 0; k < this.tails.length / 3; k++) {
      const dx = this.tails[3 * k] - this.start.x, dy = this.tails[3 * k + 1] - this.start.y, dz = this.tails[3 * k + 2] - this.start.z;
      if (k !== j && dx * dx + dy * dy + dz * dz < 1e-10) this.followers.push(k);
    }
    this.viewer.viewDirection(this.dir);
    this.plane.setFromNormalAndCoplanarPoint(this.dir, this.start);
    if (this.raycaster.ray.intersectPlane(this.plane, this.hit)) this.offset.subVectors(this.start, this.hit);
    else this.offset.set(0, 0, 0);
    this.dispatchEvent({ type: 'dragstart', joint: j });
    return true;
  }

  protected move(e: PointerEvent): void {
    if (!this.aim(e).ray.intersectPlane(this.plane, this.hit)) return;
    this.hit.add(this.offset);
    const j = this.joint;
    this.hit.toArray(this.heads, 3 * j);
    for (const k of this.followers) this.hit.toArray(this.tails, 3 * k);
    this.view.update(this.heads, this.tails);
    this.viewer.requestRender();
    this.dispatchEvent({ type: 'drag', joint: j, heads: this.heads, tails: this.tails, view: [this.dir.x, this.dir.y, this.dir.z] });
  }

  protected end(): void {
    const j = this.joint;
    this.joint = -1;
    this.dispatchEvent({ type: 'dragend', joint: j, heads: this.heads, tails: this.tails, view: [this.dir.x, this.dir.y, this.dir.z] });
  }

  protected override cancelGesture(): void {
    const src = this.source();
    if (src) this.view.update(src.heads, src.tails);
    this.joint = -1;
    this.dispatchEvent({ type: 'dragcancel' });
  }

  protected override hover(e: PointerEvent): void {
    if (!this.view.visible) return;
    const j = this.pickJoint(e);
    if (j === this.hovered) return;
    this.hovered = j;
    this.view.setHovered(j);
    this.viewer.requestRender();
    if (j >= 0) this.dispatchEvent({ type: 'hoveron', joint: j });
    else this.dispatchEvent({ type: 'hoveroff' });
  }
}
