// Column-major 4x4 affine matrices (glTF's layout), for node transforms and skins.

/** A node transform, glTF's way (quaternion x, y, z, w). */
export interface NodeTRS {
  translation: number[];
  rotation: number[];
  scale: number[];
}

export type Mat4 = Float64Array;

export function identity(): Mat4 {
  const m = new Float64Array(16);
  m[0] = m[5] = m[10] = m[15] = 1;
  return m;
}

export function isIdentity(m: Mat4): boolean {
  for (let i = 0; i < 16; i++) if (m[i] !== (i % 5 === 0 ? 1 : 0)) return false;
  return true;
}

export function multiply(a: Mat4, b: Mat4): Mat4 {
  const out = new Float64Array(16);
  for (let c = 0; c < 4; c++) {
    for (let r = 0; r < 4; r++) {
      out[4 * c + r] = a[r] * b[4 * c] + a[4 + r] * b[4 * c + 1] + a[8 + r] * b[4 * c + 2] + a[12 + r] * b[4 * c + 3];
    }
  }
  return out;
}

export function fromTRS(t: number[] | undefined, q: number[] | undefined, s: number[] | undefined): Mat4 {
  const [x, y, z, w] = q ?? [0, 0, 0, 1];
  const [sx, sy, sz] = s ?? [1, 1, 1];
  const m = new Float64Array(16);
  m[0] = (1 - 2 * (y * y + z * z)) * sx; m[1] = 2 * (x * y + z * w) * sx; m[2] = 2 * (x * z - y * w) * sx;
  m[4] = 2 * (x * y - z * w) * sy; m[5] = (1 - 2 * (x * x + z * z)) * sy; m[6] = 2 * (y * z + x * w) * sy;
  m[8] = 2 * (x * z + y * w) * sz; m[9] = 2 * (y * z - x * w) * sz; m[10] = (1 - 2 * (x * x + y * y)) * sz;
  const tt = t ?? [0, 0, 0];
  m[12] = tt[0]; m[13] = tt[1]; m[14] = tt[2]; m[15] = 1;
  return m;
}

/** Inverse of an affine matrix (last row 0 0 0 1), or undefined when singular. */
export function invertAffine(m: Mat4): Mat4 | undefined {
  const a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], k = m[10];
  const A = e * k - f * h, B = f * g - d * k, C = d * h - e * g;
  const det = a * A + b * B + c * C;
  if (!Number.isFinite(det) || Math.abs(det) < 1e-18) return undefined;
  const r = new Float64Array(16);
  r[0] = A / det; r[4] = (c * h - b * k) / det; r[8] = (b * f - c * e) / det;
  r[1] = B / det; r[5] = (a * k - c * g) / det; r[9] = (c * d - a * f) / det;
  r[2] = C / det; r[6] = (b * g - a * h) / det; r[10] = (a * e - b * d) / det;
  const tx = m[12], ty = m[13], tz = m[14];
  r[12] = -(r[0] * tx + r[4] * ty + r[8] * tz);
  r[13] = -(r[1] * tx + r[5] * ty + r[9] * tz);
  r[14] = -(r[2] * tx + r[6] * ty + r[10] * tz);
  r[15] = 1;
  return r;
}

/** Quaternion [x,y,z,w] of the rotation part of an affine matrix (columns normalized: scale removed). */
export function rotationOf(m: Mat4): [number, number, number, number] {
  const c0 = Math.hypot(m[0], m[1], m[2]) || 1, c1 = Math.hypot(m[4], m[5], m[6]) || 1, c2 = Math.hypot(m[8], m[9], m[10]) || 1;
  const r00 = m[0] / c0, r10 = m[1] / c0, r20 = m[2] / c0;
  const r01 = m[4] / c1, r11 = m[5] / c1, r21 = m[6] / c1;
  const r02 = m[8] / c2, r12 = m[9] / c2, r22 = m[10] / c2;
  const tr = r00 + r11 + r22;
  let x: number, y: number, z: number, w: number;
  if (tr > 0) {
    const s = 2 * Math.sqrt(tr + 1);
    w = s / 4; x = (r21 - r12) / s; y = (r02 - r20) / s; z = (r10 - r01) / s;
  } else if (r00 > r11 && r00 > r22) {
    const s = 2 * Math.sqrt(1 + r00 - r11 - r22);
    w = (r21 - r12) / s; x = s / 4; y = (r01 + r10) / s; z = (r02 + r20) / s;
  } else if (r11 > r22) {
    const s = 2 * Math.sqrt(1 + r11 - r00 - r22);
    w = (r02 - r20) / s; x = (r01 + r10) / s; y = s / 4; z = (r12 + r21) / s;
  } else {
    const s = 2 * Math.sqrt(1 + r22 - r00 - r11);
    w = (r10 - r01) / s; x = (r02 + r20) / s; y = (r12 + r21) / s; z = s / 4;
  }
  const len = Math.hypot(x, y, z, w) || 1;
  const sign = w < 0 ? -1 : 1; // canonical hemisphere, w >= 0
  return [sign * x / len, sign * y / len, sign * z / len, sign * w / len];
}

/** Translation, rotation and scale of an affine matrix without shear. */
export function decompose(m: Mat4): NodeTRS {
  const det = m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
  const sx = Math.hypot(m[0], m[1], m[2]) * (det < 0 ? -1 : 1), sy = Math.hypot(m[4], m[5], m[6]), sz = Math.hypot(m[8], m[9], m[10]);
  const r = Float64Array.from(m);
  for (let k = 0; k < 3; k++) { r[k] /= sx || 1; r[4 + k] /= sy || 1; r[8 + k] /= sz || 1; }
  return { translation: [m[12], m[13], m[14]], rotation: rotationOf(r), scale: [sx, sy, sz] };
}
