// The body's rig added to a garment document (glTF-Transform's Skin API): joint nodes with the
// body file's names and local transforms under its root frame, bound where they are now, so a
// viewer shows the garment as fitted until the body's animations move the joints.
import type { Document, Node, Skin } from '@gltf-transform/core';
import type { GltfRig } from './gltf';
import { fromTRS, identity, invertAffine, isIdentity, multiply, type Mat4 } from './mat4';
import type { SkeletonData } from './types';
import type { GarmentSkin } from './garment_document';

/**
 * A skin for writeGarmentGlb: `skeleton` is a rig read from a glTF (its nodes' transforms kept,
 * so that the body's animations drive the garment) or a skeleton (joints get no rotation);
 * `joints` and `weights` give 4 per fit vertex.
 */
export function garmentSkin(skeleton: SkeletonData | GltfRig, joints: Uint8Array | Uint16Array, weights: Float32Array): GarmentSkin {
  const nj = skeleton.names.length;
  if (joints.length !== weights.length || joints.length % 4) throw new Error('garmentSkin: joints and weights need 4 values per vertex');
  for (let i = 0; i < joints.length; i++) {
    if (weights[i] > 0 && joints[i] >= nj) throw new Error(`garmentSkin: vertex ${Math.floor(i / 4)} uses joint ${joints[i]}, but the skeleton has ${nj}`);
  }
  return { joints, weights, attach: (doc) => attachRig(doc, skeleton) };
}

function attachRig(doc: Document, skeleton: SkeletonData | GltfRig): Skin {
  const rig = 'local' in skeleton ? skeleton : undefined;
  const nj = skeleton.names.length;
  const root = doc.getRoot();
  const scene = root.getDefaultScene() ?? root.listScenes()[0] ?? doc.createScene();
  const frame = rig ? Float64Array.from(rig.rootFrame) : identity();
  const armature = doc.createNode(rig?.rootFrameName ?? 'Armature');
  if (!isIdentity(frame)) armature.setMatrix(Array.from(frame) as never);
  scene.addChild(armature);
  const jointNodes: Node[] = [];
  const jointWorld: Mat4[] = [];
  const ibm = new Float32Array(16 * nj);
  for (let j = 0; j < nj; j++) {
    const p = skeleton.parents[j];
    const node = doc.createNode(skeleton.names[j]);
    let t: number[], r: number[] | undefined, s: number[] | undefined;
    if (rig) ({ translation: t, rotation: r, scale: s } = rig.local[j]);
    else {
      const h = (skeleton as SkeletonData).heads;
      t = p >= 0 ? [h[3 * j] - h[3 * p], h[3 * j + 1] - h[3 * p + 1], h[3 * j + 2] - h[3 * p + 2]] : [h[3 * j], h[3 * j + 1], h[3 * j + 2]];
    }
    node.setTranslation(t as never);
    if (r) node.setRotation(r as never);
    if (s) node.setScale(s as never);
    jointWorld.push(multiply(p >= 0 ? jointWorld[p] : frame, fromTRS(t, r, s)));
    // Bound where it is now: the inverse of its world matrix as a viewer finds it from these nodes.
    const inverse = invertAffine(jointWorld[j]);
    if (!inverse) throw new Error(`garmentSkin: joint '${skeleton.names[j]}' has a singular transform`);
    ibm.set(inverse, 16 * j);
    (p >= 0 ? jointNodes[p] : armature).addChild(node);
    jointNodes.push(node);
  }
  const buffer = root.listBuffers()[0] ?? doc.createBuffer();
  const skin = doc.createSkin('skin').setSkeleton(armature)
    .setInverseBindMatrices(doc.createAccessor('inverseBindMatrices').setType('MAT4').setArray(ibm).setBuffer(buffer));
  for (const node of jointNodes) skin.addJoint(node);
  return skin;
}
