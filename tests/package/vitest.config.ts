import { defineConfig } from 'vitest/config';

// The package as a user gets it (issue 16): `npm pack` of this checkout (prepack builds it),
// installed from the tarball into temporary folders with nothing of the repository in reach,
// then the CLI, the Node library, TypeScript, a Vite app and a CDN-style page in headless
// Chromium, and the Dockerfile's steps. One file; its set-up packs and installs once.
export default defineConfig({
  test: {
    include: ['tests/package/**/*.test.ts'],
    environment: 'node',
    fileParallelism: false,
    testTimeout: 120_000,
    hookTimeout: 600_000,
  },
});
