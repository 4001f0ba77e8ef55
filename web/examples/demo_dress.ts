// The example shop page's garment file: the project's procedural demo dress
// (web/src/demo/dress.ts), drafted on the demo's default body, as a textured GLB (UVs and the
// woven check of public/demo/fabric_check.png: web/src/demo/dress_glb.ts), the same file the
// app's demo reads. The build serves and emits it (web/vite.config.ts), so that the example
// uses <garment-fit-view> as a shop would, with plain file URLs, and no generated file is committed.
import { readFileSync } from 'node:fs';
import { makeDemoDress } from '../src/demo/dress';
import { demoDressGlb } from '../src/demo/dress_glb';
import { FABRIC_FILE } from '../src/demo/fabric';
import { readGltf } from '../src/io/gltf';

/** `demoDir`: the folder of the demo's index.json (public/demo/). */
export async function draftDemoDressGlb(demoDir: URL): Promise<Uint8Array> {
  const index = JSON.parse(readFileSync(new URL('index.json', demoDir), 'utf8')) as {
    default: string;
    garment?: { designed_on?: string };
    bodies: { id: string; file: string }[];
  };
  const id = index.garment?.designed_on ?? index.default;
  const entry = index.bodies.find((b) => b.id === id);
  if (!entry) throw new Error(`${new URL('index.json', demoDir).pathname} lists no body '${id}' for the demo dress`);
  const { mesh } = readGltf(readFileSync(new URL(entry.file, demoDir)), `demo body ${entry.file}`);
  return demoDressGlb(makeDemoDress(mesh), new Uint8Array(readFileSync(new URL(FABRIC_FILE, demoDir))));
}
