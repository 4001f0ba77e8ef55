// The demo dress's fabric: a two-colour woven check (a "buffalo" check of blue and green), made
// by our own code so that the demo needs no third-party image. One texture is one repeat of the
// check: a blue band and a green band of threads each way, woven in a 2/2 twill, so that where a
// blue warp band crosses a green weft band the cloth mixes the two colours thread by thread.
// Seen from a distance (mip-mapped) the check has three tones: blue, green and their mix (teal),
// in the proportions 1 : 1 : 2. Deterministic: the same pixels on every run.
// Plain typed arrays, no DOM: scripts/demo/make_fabric_texture.ts writes it as public/demo/fabric_check.png.

/** The two thread colours (sRGB 0-255). */
export const FABRIC_COLOURS = {
  blue: [47, 95, 191] as const,
  green: [60, 154, 95] as const,
};

/** Pixels of one repeat, each way (a power of two: mip-mapped and repeated as a glTF texture). */
export const FABRIC_SIZE = 256;

/** File name of the texture in public/demo/ (and in the demo dress GLB's image). */
export const FABRIC_FILE = 'fabric_check.png';

/** One repeat of the check measures this many metres on the dress, each way. */
export const FABRIC_REPEAT_M = 0.08;

const THREAD_PX = 4; // one thread is 4 pixels wide
const DARK_LINE_PX = 8; // a darker stripe of two threads in the middle of each band

/** RGB, 3 bytes per pixel, rows from the top: FABRIC_SIZE x FABRIC_SIZE. */
export function fabricPixels(): Uint8Array {
  const n = FABRIC_SIZE;
  const half = n / 2;
  const out = new Uint8Array(3 * n * n);
  // Band of a thread at position p (warp: x, weft: y): 0 blue, 1 green.
  const band = (p: number) => (p < half ? 0 : 1);
  // A darker pair of threads in the middle of each band gives the check its weave lines.
  const shade = (p: number) => (Math.abs((p % half) - half / 2) < DARK_LINE_PX / 2 ? 0.72 : 1);
  for (let y = 0; y < n; y++) {
    const weft = Math.floor(y / THREAD_PX);
    for (let x = 0; x < n; x++) {
      const warp = Math.floor(x / THREAD_PX);
      // 2/2 twill: the warp thread is on top on two of four picks, stepping by one each pick.
      const warpOnTop = ((warp + weft) & 3) < 2;
      const p = warpOnTop ? x : y;
      const thread = warpOnTop ? warp : weft;
      const colour = band(p) === 0 ? FABRIC_COLOURS.blue : FABRIC_COLOURS.green;
      // Each thread a little lighter or darker (a fixed hash), and each float shaded across.
      const across = ((warpOnTop ? x : y) % THREAD_PX) / (THREAD_PX - 1);
      const k = shade(p) * (0.94 + 0.08 * hash(thread * 2 + (warpOnTop ? 0 : 1))) * (1.04 - 0.08 * Math.abs(across - 0.5));
      const o = 3 * (y * n + x);
      for (let c = 0; c < 3; c++) out[o + c] = Math.min(255, Math.round(colour[c] * k));
    }
  }
  return out;
}

// A fixed pseudo-random number in [0, 1) for an integer.
function hash(i: number): number {
  let h = Math.imul(i ^ 0x9e3779b9, 0x85ebca6b);
  h ^= h >>> 13;
  h = Math.imul(h, 0xc2b2ae35);
  h ^= h >>> 16;
  return (h >>> 0) / 4294967296;
}

/** A minimal PNG encoder (8-bit RGB, no interlace); `deflate` is zlib's (node:zlib deflateSync). */
export function encodePng(rgb: Uint8Array, width: number, height: number, deflate: (raw: Uint8Array) => Uint8Array): Uint8Array {
  if (rgb.length !== 3 * width * height) throw new Error(`encodePng: ${rgb.length} bytes for ${width} x ${height} RGB pixels`);
  // Each row: filter type, then the row. The Sub filter suits a repeating weave.
  const raw = new Uint8Array((3 * width + 1) * height);
  for (let y = 0; y < height; y++) {
    const o = y * (3 * width + 1);
    raw[o] = 1;
    for (let i = 0; i < 3 * width; i++) {
      const left = i >= 3 ? rgb[3 * width * y + i - 3] : 0;
      raw[o + 1 + i] = (rgb[3 * width * y + i] - left) & 0xff;
    }
  }
  const ihdr = new Uint8Array(13);
  const dv = new DataView(ihdr.buffer);
  dv.setUint32(0, width);
  dv.setUint32(4, height);
  ihdr.set([8, 2, 0, 0, 0], 8); // 8 bits, RGB, deflate, adaptive filtering, no interlace
  const chunks = [chunk('IHDR', ihdr), chunk('IDAT', deflate(raw)), chunk('IEND', new Uint8Array(0))];
  const signature = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
  const out = new Uint8Array(8 + chunks.reduce((s, c) => s + c.length, 0));
  out.set(signature, 0);
  let o = 8;
  for (const c of chunks) {
    out.set(c, o);
    o += c.length;
  }
  return out;
}

function chunk(type: string, data: Uint8Array): Uint8Array {
  const out = new Uint8Array(12 + data.length);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, data.length);
  for (let i = 0; i < 4; i++) out[4 + i] = type.charCodeAt(i);
  out.set(data, 8);
  dv.setUint32(8 + data.length, crc32(out.subarray(4, 8 + data.length)));
  return out;
}

let crcTable: Uint32Array | null = null;

function crc32(bytes: Uint8Array): number {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; n++) {
      let c = n;
      for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let c = 0xffffffff;
  for (const b of bytes) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
