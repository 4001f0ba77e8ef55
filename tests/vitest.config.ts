import { defineConfig } from 'vitest/config';

// Unit tests (TypeScript only) and the WASM core through its wrapper, in Node.
export default defineConfig({
  test: {
    include: ['tests/unit/**/*.test.ts', 'tests/wasm/**/*.test.ts'],
    environment: 'node',
    testTimeout: 60_000,
    hookTimeout: 60_000,
  },
});
