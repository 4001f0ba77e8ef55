#!/usr/bin/env node
// Writes package.json's version into web/src/version.ts; run by `npm version` (package.json's
// "version" script), so the version the code reports is the one the package is published as.
import { readFileSync, writeFileSync } from 'node:fs';

const root = new URL('..', import.meta.url);
const { version } = JSON.parse(readFileSync(new URL('package.json', root), 'utf8'));
const file = new URL('web/src/version.ts', root);
const text = readFileSync(file, 'utf8');
const next = text.replace(/export const version = '[^']*';/, `export const version = '${version}';`);
if (!next.includes(`'${version}'`)) throw new Error('web/src/version.ts has no `export const version = ...;` line');
writeFileSync(file, next);
