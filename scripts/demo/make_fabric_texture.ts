// Writes the demo dress's fabric texture, public/demo/fabric_check.png (web/src/demo/fabric.ts:
// a blue and green woven check, our own pixels). Deterministic; run after changing fabric.ts:
//   npx tsx scripts/demo/make_fabric_texture.ts
import { writeFileSync } from 'node:fs';
import { deflateSync } from 'node:zlib';
import { encodePng, fabricPixels, FABRIC_FILE, FABRIC_SIZE } from '../../web/src/demo/fabric';

const out = new URL(`../../public/demo/${FABRIC_FILE}`, import.meta.url);
const png = encodePng(fabricPixels(), FABRIC_SIZE, FABRIC_SIZE, (raw) => deflateSync(raw, { level: 9 }));
writeFileSync(out, png);
console.log(`${out.pathname}: ${png.length} bytes`);
