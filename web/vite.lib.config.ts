import { defineConfig, type Plugin } from 'vite';
import { fileURLToPath } from 'node:url';

const path = (p: string) => fileURLToPath(new URL(p, import.meta.url));

// Vite writes the worker's URL as `new URL(new URL('w.js', import.meta.url).href, '' + import.meta.url)`,
// which the user's bundler does not recognise as a worker. Written back in the usual form,
// `new Worker(new URL('./w.js', import.meta.url), {type: 'module'})`, Vite, webpack and others
// bundle the worker, and emit the .wasm it names, from the package's files.
function plainWorkerUrls(): Plugin {
  const nested = /new URL\(new URL\((["'`])([\w.-]+\.js)\1,\s*import\.meta\.url\)\.href,\s*(["'`])\3\s*\+\s*import\.meta\.url\)/g;
  return {
    name: 'garment-fit:plain-worker-urls',
    apply: 'build',
    generateBundle(_options, bundle) {
      let found = 0;
      for (const chunk of Object.values(bundle)) {
        if (chunk.type !== 'chunk') continue;
        chunk.code = chunk.code.replace(nested, (_m, _q, file) => (found++, `new URL("./${file}", import.meta.url)`));
        if (/new URL\(new URL\(/.test(chunk.code)) this.error(`${chunk.fileName}: a nested worker URL is left`);
      }
      if (!found) this.error('no worker URL found to write back (did the build change?)');
    },
  };
}

// The library build, dist/lib/: garment-fit.js (fitGarment) and garment-fit-view.js (the
// <garment-fit-view> element), ES modules with three.js left to the page (a peer dependency),
// their worker, and garment_fit_core.wasm beside them, where the worker looks by default.
export default defineConfig({
  root: path('.'),
  plugins: [plainWorkerUrls()],
  base: './',
  publicDir: false,
  build: {
    outDir: path('../dist/lib'),
    emptyOutDir: true,
    target: 'es2022',
    // Not library mode: that inlines every asset, and the .wasm must stay a file loaded lazily.
    rolldownOptions: {
      input: { 'garment-fit': path('src/lib/index.ts'), 'garment-fit-view': path('src/component/garment_fit_view.ts') },
      preserveEntrySignatures: 'strict',
      // three is the page's (a peer dependency). Everything else the worker needs (the glTF
      // library included) is bundled in: a module worker does not see the page's import map, so
      // the files served as they are (README, "CDN-style") must carry it. The Node build
      // (vite.node.config.ts) leaves it an import of the package's dependencies.
      external: [/^three($|\/)/],
      output: { entryFileNames: '[name].js', chunkFileNames: '[name]-[hash].js', assetFileNames: '[name][extname]' },
    },
  },
  worker: { format: 'es', rolldownOptions: { output: { entryFileNames: '[name].js', chunkFileNames: '[name]-[hash].js', assetFileNames: '[name][extname]' } } },
});
