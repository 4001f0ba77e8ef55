// The package's version (semver), as package.json has it: `npm version` rewrites this file
// (scripts/write-version.mjs) and tests/package checks that the two agree. It is what
// `garment-fit --version` prints, the libraries export, and every fit report carries.
export const version = '0.1.0';
