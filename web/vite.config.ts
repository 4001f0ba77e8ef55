import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';

// The app: root web/, static assets (demo bodies) from public/, output in dist/.
// base './' so that dist/ can be served from any path (a shop page, a sub-folder).
export default defineConfig({
  root: fileURLToPath(new URL('.', import.meta.url)),
  base: './',
  publicDir: fileURLToPath(new URL('../public', import.meta.url)),
  build: {
    outDir: fileURLToPath(new URL('../dist', import.meta.url)),
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 2000,
  },
  worker: { format: 'es' },
  server: { fs: { allow: [fileURLToPath(new URL('..', import.meta.url))] } },
});
