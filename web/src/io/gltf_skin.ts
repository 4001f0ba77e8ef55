// A glTF skin read as garment-fit's skeleton: the joints in a parents-first order, posed, with
// tails found in the bind pose; and the joint nodes as the file has them (a rig), to write a
// fitted garment that the body's animations move.
import type { SkeletonData } from './types';
import { fillTails } from './skeleton';
import { decompose, identity, invertAffine, multiply, rotationOf, type Mat4, type NodeTRS } from './mat4';
import type { GNode, GSkin } from './gltf_container';

/** A rigged body's skin: its joint nodes as the file has them, and 4 weights per vertex (joints
 *  index the skeleton read with it). */
export interface BodySkin {
  rig: GltfRig;
  weights: { joints: Uint16Array; weights: Float32Array };
}

/**
 * The joints of a skin as nodes, per skeleton joint (SkeletonData order): names, local
 * transforms relative to the parent joint (a root's relative to `rootFrame`), in the pose the
 * file shows. Written out again with a mesh fitted in that pose, they make its skin: an
 * animation of the body's joints (by name) then moves it as it moves the body.
 */
export interface GltfRig {
  names: string[];
  parents: Int32Array;
  local: NodeTRS[];
  /** World matrix (column-major) of the node the root joints hang from; identity when none. */
  rootFrame: number[];
  rootFrameName?: string;
}

/**
 * The skin's joints as a skeleton: parents = nearest joint ancestor, in a parents-first order;
 * heads = posed joint positions; rotations = rotation part of each skinning matrix (bind -> pose).
 */
export function skinSkeleton(skin: GSkin, nodes: GNode[], parent: Int32Array, world: Mat4[], skinMats: Mat4[],
  bindHeads: Float64Array | undefined, notes: string[], name: string): { skeleton: SkeletonData; slotOf: Int32Array; bind?: { heads: Float64Array; tails: Float64Array } } {
  const joints = skin.joints;
  const n = joints.length;
  const slot = new Map<number, number>();
  joints.forEach((node, k) => slot.set(node, k));
  const jparent = joints.map((node) => {
    for (let p = parent[node], steps = 0; p >= 0 && steps <= nodes.length; p = parent[p], steps++) {
      const k = slot.get(p);
      if (k !== undefined) return k;
    }
    return -1;
  });
  // Stable topological order: the skin's own order whenever it already puts parents first.
  const order: number[] = [];
  const placed = new Uint8Array(n);
  const place = (k: number) => {
    const chain: number[] = [];
    for (let q = k; q >= 0 && !placed[q]; q = jparent[q]) chain.push(q);
    for (let c = chain.length - 1; c >= 0; c--) { placed[chain[c]] = 1; order.push(chain[c]); }
  };
  for (let k = 0; k < n; k++) place(k);
  const newIndex = new Int32Array(n);
  order.forEach((k, i) => { newIndex[k] = i; });
  if (order.some((k, i) => k !== i)) notes.push(`${name}: the skin lists joints before their parents; reordered parents first`);

  const names: string[] = [];
  const parents = new Int32Array(n);
  const heads = new Float64Array(3 * n);
  const tails = new Float64Array(3 * n).fill(NaN);
  const rotations = new Float64Array(4 * n);
  const used = new Set<string>();
  order.forEach((k, i) => {
    const node = joints[k];
    let nm = nodes[node].name || `joint${k}`;
    while (used.has(nm)) nm += '_';
    used.add(nm);
    names.push(nm);
    parents[i] = jparent[k] >= 0 ? newIndex[jparent[k]] : -1;
    const w = world[node];
    heads[3 * i] = w[12]; heads[3 * i + 1] = w[13]; heads[3 * i + 2] = w[14];
    rotations.set(rotationOf(skinMats[k]), 4 * i);
  });
  let tailFrom: Int32Array | undefined;
  let bind: { heads: Float64Array; tails: Float64Array } | undefined;
  if (bindHeads) {
    // Tails found in the bind pose and carried by each bone's skinning matrix: a leaf bone
    // then points where its bone turned, not along its parent's posed direction.
    const bh = new Float64Array(3 * n);
    order.forEach((k, i) => bh.set(bindHeads.subarray(3 * k, 3 * k + 3), 3 * i));
    tailFrom = fillTails(bh, parents, tails);
    bind = { heads: bh, tails: Float64Array.from(tails) };
    order.forEach((k, i) => {
      const m = skinMats[k];
      const x = tails[3 * i], y = tails[3 * i + 1], z = tails[3 * i + 2];
      tails[3 * i] = m[0] * x + m[4] * y + m[8] * z + m[12];
      tails[3 * i + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
      tails[3 * i + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
    });
  } else {
    tailFrom = fillTails(heads, parents, tails);
  }
  return { skeleton: { names, parents, heads, tails, rotations, ...(tailFrom && { tailFrom }) }, slotOf: newIndex, ...(bind && { bind }) };
}

/** The skin's joint nodes in skeleton order, with their transforms as the file has them. */
export function skinRig(skin: GSkin, skeleton: SkeletonData, slotOf: Int32Array, nodes: GNode[], parent: Int32Array, world: Mat4[]): GltfRig {
  const n = skin.joints.length;
  const nodeOf = new Int32Array(n);
  skin.joints.forEach((node, k) => { nodeOf[slotOf[k]] = node; });
  const firstRoot = skeleton.parents.indexOf(-1);
  const frameNode = parent[nodeOf[firstRoot]];
  const frame = frameNode >= 0 ? world[frameNode] : identity();
  const inverseFrame = invertAffine(frame) ?? identity();
  const local = Array.from({ length: n }, (_, i): NodeTRS => {
    const node = nodes[nodeOf[i]];
    const p = skeleton.parents[i];
    const hangsFrom = p >= 0 ? nodeOf[p] : frameNode;
    if (parent[nodeOf[i]] === hangsFrom && !node.matrix) {
      return { translation: node.translation ?? [0, 0, 0], rotation: node.rotation ?? [0, 0, 0, 1], scale: node.scale ?? [1, 1, 1] };
    }
    // Other nodes between this joint and its parent joint (or a matrix): folded into one TRS.
    const above = p >= 0 ? invertAffine(world[nodeOf[p]]) ?? identity() : inverseFrame;
    return decompose(multiply(above, world[nodeOf[i]]));
  });
  return {
    names: skeleton.names, parents: skeleton.parents, local, rootFrame: Array.from(frame),
    ...(frameNode >= 0 && nodes[frameNode].name ? { rootFrameName: nodes[frameNode].name } : {}),
  };
}
