// Base of the editing tools: a three.js Controls that listens on the view's container in the
// capture phase, so that a gesture a tool takes (a handle, a brush stroke) never reaches the
// orbit camera, and one it leaves orbits as usual.
import * as THREE from 'three';
import { Controls } from 'three';
import type { Viewer } from '../viewer/viewer';

export abstract class ViewTool<TEventMap extends object> extends Controls<TEventMap, THREE.Camera> {
  protected readonly raycaster = new THREE.Raycaster();
  protected readonly ndc = new THREE.Vector2();
  private activePointer = -1;
  // A press the tool did not take: becomes a click if released close by, soon.
  private press: { id: number; x: number; y: number; t: number } | null = null;
  private readonly onDown = (e: PointerEvent) => this.handleDown(e);
  private readonly onMove = (e: PointerEvent) => this.handleMove(e);
  private readonly onUp = (e: PointerEvent) => this.handleUp(e);
  private readonly onLeave = () => this.pointerLeave();

  constructor(protected readonly viewer: Viewer) {
    super(viewer.camera, null);
  }

  override connect(element: HTMLElement): void {
    super.connect(element);
    element.addEventListener('pointerdown', this.onDown, true);
    element.addEventListener('pointermove', this.onMove, true);
    element.addEventListener('pointerup', this.onUp, true);
    element.addEventListener('pointercancel', this.onUp, true);
    element.addEventListener('pointerleave', this.onLeave);
  }

  override disconnect(): void {
    const el = this.domElement as HTMLElement | null;
    if (el) {
      el.removeEventListener('pointerdown', this.onDown, true);
      el.removeEventListener('pointermove', this.onMove, true);
      el.removeEventListener('pointerup', this.onUp, true);
      el.removeEventListener('pointercancel', this.onUp, true);
      el.removeEventListener('pointerleave', this.onLeave);
    }
    if (this.activePointer >= 0) this.cancelGesture();
    this.activePointer = -1;
  }

  override dispose(): void {
    this.disconnect();
  }

  /** True while a gesture of this tool is in progress. */
  get dragging(): boolean {
    return this.activePointer >= 0;
  }

  /** Points the raycaster along the pointer's ray. */
  protected aim(e: { clientX: number; clientY: number }): THREE.Raycaster {
    this.viewer.pointerNdc(e, this.ndc);
    this.raycaster.setFromCamera(this.ndc, this.viewer.camera);
    return this.raycaster;
  }

  /** A pointer went down: return true to take the gesture (the camera then ignores it). */
  protected abstract begin(e: PointerEvent): boolean;
  protected abstract move(e: PointerEvent): void;
  protected abstract end(e: PointerEvent): void;
  /** Pointer moves with no gesture of this tool (hover feedback). */
  protected hover(_e: PointerEvent): void {}
  /** A press and release without a drag that the tool did not take in begin(). */
  protected click(_e: PointerEvent): void {}
  protected pointerLeave(): void {}
  /** The tool was switched off mid-gesture: drop the gesture's effect. */
  protected cancelGesture(): void {}

  private handleDown(e: PointerEvent): void {
    if (!this.enabled || e.button !== 0 || this.activePointer >= 0) return;
    if (!this.begin(e)) {
      this.press = { id: e.pointerId, x: e.clientX, y: e.clientY, t: performance.now() };
      return;
    }
    this.activePointer = e.pointerId;
    e.stopPropagation();
    e.preventDefault();
    (e.target as Element).setPointerCapture?.(e.pointerId);
  }

  private handleMove(e: PointerEvent): void {
    if (!this.enabled) return;
    if (this.activePointer === e.pointerId) {
      e.stopPropagation();
      this.move(e);
    } else if (this.activePointer < 0 && e.buttons === 0) {
      this.hover(e);
    }
  }

  private handleUp(e: PointerEvent): void {
    const press = this.press;
    if (press && press.id === e.pointerId) {
      this.press = null;
      const moved = Math.hypot(e.clientX - press.x, e.clientY - press.y);
      if (this.enabled && e.type === 'pointerup' && moved < 5 && performance.now() - press.t < 600) this.click(e);
      return;
    }
    if (this.activePointer !== e.pointerId) return;
    this.activePointer = -1;
    e.stopPropagation();
    (e.target as Element).releasePointerCapture?.(e.pointerId);
    this.end(e);
  }
}
