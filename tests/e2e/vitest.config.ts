import { defineConfig } from 'vitest/config';

// Browser end-to-end tests: the built app (dist/, `npm run build` first) served by
// `vite preview` and driven in headless Chromium. One file at a time (one browser each).
export default defineConfig({
  test: {
    include: ['tests/e2e/**/*.test.ts'],
    environment: 'node',
    fileParallelism: false,
    testTimeout: 90_000,
    hookTimeout: 120_000,
  },
});
