// Shared assertion of the I/O unit tests: bad input gives one clear line, not a crash.
import { expect } from 'vitest';
import { InputError } from '../../web/src/io/index';

/** Expects an InputError with a one-line message that matches every pattern. */
export function expectInputError(fn: () => unknown, ...patterns: RegExp[]): void {
  let caught: unknown;
  try { fn(); } catch (e) { caught = e; }
  expect(caught, 'expected an InputError').toBeInstanceOf(InputError);
  const msg = (caught as Error).message;
  expect(msg.includes('\n'), `one-line message: ${msg}`).toBe(false);
  for (const p of patterns) expect(msg).toMatch(p);
}
