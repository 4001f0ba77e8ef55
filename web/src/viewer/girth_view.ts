// One girth on screen: its cutting plane (a faint disc), its closed B-spline and one handle
// per control point. Handles draw on top so that points behind the garment stay grabbable.
// The curve is drawn at the points the core's weights give (core/girth_sampler.ts).
import * as THREE from 'three';
import type { Plane } from '../core/core';
import type { GirthCurveSampler } from '../core/girth_sampler';

export const GIRTH_COLORS = [0xe0218a, 0x12a4a4, 0x8a4fff, 0xd98200, 0x2c7be5, 0x5a9e18];

export class GirthView extends THREE.Group {
  readonly handles: THREE.Mesh[] = [];
  private readonly curve: THREE.LineLoop;
  private readonly disc: THREE.Mesh;
  private readonly handleMaterial: THREE.MeshBasicMaterial;
  private readonly samples: Float32Array;

  constructor(readonly girthId: number, readonly color: number, handleGeometry: THREE.BufferGeometry, private readonly sampler: GirthCurveSampler) {
    super();
    this.samples = new Float32Array(3 * sampler.samples);
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(this.samples, 3));
    this.curve = new THREE.LineLoop(g, new THREE.LineBasicMaterial({ color, depthTest: false, transparent: true }));
    this.curve.renderOrder = 12;
    this.disc = new THREE.Mesh(
      new THREE.CircleGeometry(0.32, 64),
      new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.1, side: THREE.DoubleSide, depthWrite: false }),
    );
    this.handleMaterial = new THREE.MeshBasicMaterial({ color, depthTest: false, transparent: true, opacity: 0.95 });
    for (let k = 0; k < sampler.controlPoints; k++) {
      const h = new THREE.Mesh(handleGeometry, this.handleMaterial);
      h.renderOrder = 13;
      h.userData = { girth: girthId, point: k };
      this.handles.push(h);
    }
    this.add(this.disc, this.curve, ...this.handles);
  }

  setPlane(plane: Plane): void {
    this.disc.position.fromArray(plane.point);
    this.disc.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), new THREE.Vector3().fromArray(plane.normal).normalize());
  }

  setControl(control: ArrayLike<number>): void {
    this.sampler.points(control, this.samples);
    const attr = this.curve.geometry.getAttribute('position') as THREE.BufferAttribute;
    attr.needsUpdate = true;
    this.curve.geometry.computeBoundingSphere();
    this.handles.forEach((h, k) => h.position.set(control[3 * k], control[3 * k + 1], control[3 * k + 2]));
  }

  setSelected(selected: boolean): void {
    this.handles.forEach((h) => (h.visible = selected));
    (this.disc.material as THREE.MeshBasicMaterial).opacity = selected ? 0.16 : 0.06;
  }

  dispose(): void {
    this.curve.geometry.dispose();
    (this.curve.material as THREE.Material).dispose();
    this.disc.geometry.dispose();
    (this.disc.material as THREE.Material).dispose();
    this.handleMaterial.dispose();
  }
}
