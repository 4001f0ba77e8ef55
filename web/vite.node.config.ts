import { defineConfig, type Plugin } from 'vite';
import { builtinModules } from 'node:module';
import { fileURLToPath } from 'node:url';

const path = (p: string) => fileURLToPath(new URL(p, import.meta.url));
const WASM = '../lib/garment_fit_core.wasm';
const BODY_MODEL = '../lib/hm08_body_model.bin.gz';

// The Emscripten glue names its .wasm beside itself; in Node the loader hands it the bytes
// (web/src/core/node.ts), but the name it computes should still be the one file there is.
function glueWasmUrl(): Plugin {
  return {
    name: 'garment-fit:glue-wasm-url',
    generateBundle(_options, bundle) {
      for (const chunk of Object.values(bundle))
        if (chunk.type === 'chunk') chunk.code = chunk.code.replace(/new URL\((["'`])garment_fit_core\.wasm\1,/g, `new URL("${WASM}",`);
    },
  };
}

// The package's Node build, dist/node/ (after the library build, scripts/build-lib.sh): the CLI
// (garment-fit.js, the package's bin), the Node entry of `garment-fit` (index.js) and their
// worker threads, as plain ES modules for Node >= 20, so that nothing compiles at run time.
// The workers are named as the sources name their tsx starters (node_worker.mjs,
// batch_worker.mjs), so `new URL('./x_worker.mjs', import.meta.url)` finds them in both.
// Packages (@gltf-transform/*, three) stay imports, resolved from the user's node_modules; the
// core's .wasm and the body model are the browser library's, one copy each in dist/lib/.
export default defineConfig({
  root: path('.'),
  publicDir: false,
  logLevel: 'warn',
  plugins: [glueWasmUrl()],
  define: { __GARMENT_FIT_NODE_WASM__: JSON.stringify(WASM), __GARMENT_FIT_NODE_BODY_MODEL__: JSON.stringify(BODY_MODEL) },
  build: {
    ssr: true,
    outDir: path('../dist/node'),
    emptyOutDir: true,
    target: 'node20',
    minify: false,
    rolldownOptions: {
      input: {
        'garment-fit': path('src/cli/bin.ts'),
        index: path('src/lib/node.ts'),
        node_worker: path('src/lib/node_worker.ts'),
        batch_worker: path('src/cli/batch_worker.ts'),
      },
      preserveEntrySignatures: 'strict',
      external: [/^node:/, ...builtinModules, /^@gltf-transform\//, /^three($|\/)/],
      output: {
        format: 'es',
        entryFileNames: (chunk) => (chunk.name.endsWith('_worker') ? '[name].mjs' : '[name].js'),
        chunkFileNames: '[name]-[hash].js',
      },
    },
  },
});
