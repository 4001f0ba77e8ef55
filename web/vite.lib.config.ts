import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';

const path = (p: string) => fileURLToPath(new URL(p, import.meta.url));

// The library build, dist/lib/: garment-fit.js (fitGarment) and garment-fit-view.js (the
// <garment-fit-view> element), ES modules with three.js left to the page (a peer dependency),
// their worker, and garment_fit_core.wasm beside them, where the worker looks by default.
export default defineConfig({
  root: path('.'),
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
      external: [/^three($|\/)/],
      output: { entryFileNames: '[name].js', chunkFileNames: '[name]-[hash].js', assetFileNames: '[name][extname]' },
    },
  },
  worker: { format: 'es', rolldownOptions: { output: { entryFileNames: '[name].js', chunkFileNames: '[name]-[hash].js', assetFileNames: '[name][extname]' } } },
});
