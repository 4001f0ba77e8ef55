import { defineConfig, runnerImport, type Plugin } from 'vite';
import { fileURLToPath } from 'node:url';

const path = (p: string) => fileURLToPath(new URL(p, import.meta.url));

// The app: root web/, static assets (demo bodies) from public/, output in dist/.
// base './' so that dist/ can be served from any path (a shop page, a sub-folder).
// A second page, examples/shop.html, embeds <garment-fit-view> as a shop would.
export default defineConfig({
  root: path('.'),
  base: './',
  publicDir: path('../public'),
  plugins: [demoDressFile('examples/dress.glb')],
  build: {
    outDir: path('../dist'),
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 2000,
    rolldownOptions: {
      input: { index: path('index.html'), shop: path('examples/shop.html') },
      // three.js in a chunk of its own: pages share it, and the build's size budget leaves it out.
      output: { codeSplitting: { groups: [{ name: 'three', test: /node_modules[\\/]three[\\/]/ }] } },
    },
  },
  worker: { format: 'es' },
  server: { fs: { allow: [path('..')] } },
});

// The example page's garment (examples/demo_dress.ts), served in dev and emitted by the build.
// Loaded through Vite's module runner when first needed, so the config itself imports no
// TypeScript modules.
function demoDressFile(fileName: string): Plugin {
  let glb: Promise<Uint8Array> | undefined;
  const dress = () => (glb ??= runnerImport<typeof import('./examples/demo_dress')>(path('examples/demo_dress.ts'), { configFile: false, logLevel: 'error' })
    .then(({ module }) => module.draftDemoDressGlb(new URL('../public/demo/', import.meta.url))));
  return {
    name: 'garment-fit:demo-dress',
    configureServer(server) {
      server.middlewares.use(`/${fileName}`, (_req, res, next) => {
        dress().then((bytes) => {
          res.setHeader('Content-Type', 'model/gltf-binary');
          res.end(bytes);
        }, next);
      });
    },
    async generateBundle() {
      this.emitFile({ type: 'asset', fileName, source: await dress() });
    },
  };
}
