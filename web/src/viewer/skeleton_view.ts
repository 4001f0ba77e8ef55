// A skeleton drawn as bone lines (head -> tail) plus, optionally, a sphere handle per shown
// joint. Handles draw on top of the meshes so that joints inside the garment stay grabbable.
import * as THREE from 'three';

export interface SkeletonViewOptions {
  boneColor: number;
  handles: boolean;
  handleRadius_m?: number;
}

const CONSTRAINED = new THREE.Color(0xff8a00);
const FREE = new THREE.Color(0x8c8c96);
const HOVER = new THREE.Color(0xffe14d);

export class SkeletonView extends THREE.Group {
  /** Joint index of each handle mesh (handles[k] shows joint jointOf[k]). */
  readonly handles: THREE.Mesh[] = [];
  private lines: THREE.LineSegments;
  private readonly sphere: THREE.SphereGeometry;
  private shown: number[] = [];
  private constrained: Uint8Array | null = null;
  private confidence: ArrayLike<number> | null = null;
  private hovered = -1;

  constructor(private readonly options: SkeletonViewOptions) {
    super();
    this.sphere = new THREE.SphereGeometry(options.handleRadius_m ?? 0.012, 16, 12);
    this.lines = new THREE.LineSegments(
      new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({ color: options.boneColor, depthTest: false, transparent: true, opacity: 0.9 }),
    );
    this.lines.renderOrder = 10;
    this.add(this.lines);
  }

  /**
   * Shows the bones of `shown` joints (and their handles); heads/tails 3 per joint. With an
   * automatic skeleton's `confidence` (per joint, 0..1), a handle's colour and size say how sure
   * it is: small and grey where the garment does not surround the joint. Every handle drags.
   */
  setSkeleton(heads: ArrayLike<number>, tails: ArrayLike<number>, shown: number[], constrained: Uint8Array | null,
    confidence: ArrayLike<number> | null = null): void {
    this.shown = shown;
    this.constrained = constrained;
    this.confidence = confidence;
    for (const h of this.handles) {
      this.remove(h);
      (h.material as THREE.Material).dispose();
    }
    this.handles.length = 0;
    if (this.options.handles) {
      for (const j of shown) {
        const m = new THREE.Mesh(this.sphere, new THREE.MeshBasicMaterial({ depthTest: false, transparent: true, opacity: 0.95 }));
        m.renderOrder = 11;
        m.userData.joint = j;
        this.handles.push(m);
        this.add(m);
      }
    }
    this.update(heads, tails);
  }

  /** Moves bones and handles to new positions (same joints shown). */
  update(heads: ArrayLike<number>, tails: ArrayLike<number>): void {
    const seg = new Float32Array(6 * this.shown.length);
    this.shown.forEach((j, k) => {
      for (let c = 0; c < 3; c++) {
        seg[6 * k + c] = heads[3 * j + c];
        seg[6 * k + 3 + c] = tails[3 * j + c];
      }
    });
    this.lines.geometry.dispose();
    this.lines.geometry = new THREE.BufferGeometry();
    this.lines.geometry.setAttribute('position', new THREE.BufferAttribute(seg, 3));
    this.handles.forEach((h, k) => {
      const j = this.shown[k];
      h.position.set(heads[3 * j], heads[3 * j + 1], heads[3 * j + 2]);
    });
    this.recolor();
  }

  setHovered(joint: number): void {
    if (joint === this.hovered) return;
    this.hovered = joint;
    this.recolor();
  }

  private recolor(): void {
    for (const h of this.handles) {
      const j = h.userData.joint as number;
      const material = h.material as THREE.MeshBasicMaterial;
      if (j === this.hovered) material.color.copy(HOVER);
      else if (this.confidence) material.color.lerpColors(FREE, CONSTRAINED, this.confidence[j]);
      else material.color.copy(this.constrained && !this.constrained[j] ? FREE : CONSTRAINED);
      h.scale.setScalar(this.confidence ? 0.6 + 0.4 * this.confidence[j] : 1);
    }
  }
}

// Joints of face, hands and feet: a garment edit never needs them, and 163 handles hide the
// garment. Matches the MakeHuman/MPFB2 names and common Mixamo-style ones.
const DETAIL_JOINT = /finger|thumb|index|middle|ring|pinky|metacarpal|hand|toe|foot|eye|jaw|tongue|teeth|lip|brow|cheek|nose|ear|oris|oculi|orbicularis|levator|risorius|temporalis|masseter|special|breast|head|neck0[23]|lid/i;

/**
 * Joints worth showing for a garment: not face/hand/foot detail, and with the head within
 * `margin_m` of the garment's bounding box (a T-shirt has no business with the knees).
 */
export function jointsToShow(names: string[], heads: ArrayLike<number>, garmentBox: THREE.Box3 | null, margin_m = 0.08): number[] {
  const box = garmentBox ? garmentBox.clone().expandByScalar(margin_m) : null;
  const p = new THREE.Vector3();
  const out: number[] = [];
  for (let j = 0; j < names.length; j++) {
    if (DETAIL_JOINT.test(names[j])) continue;
    p.set(heads[3 * j], heads[3 * j + 1], heads[3 * j + 2]);
    if (box && !box.containsPoint(p)) continue;
    out.push(j);
  }
  return out;
}
