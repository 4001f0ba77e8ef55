// The package as a user gets it (issue 16). `npm pack` of this checkout (its prepack builds what
// the package ships), then, from that tarball, installed into temporary folders that have
// nothing of the repository in reach (no links, no node_modules above them, no npm_* or NODE_*
// variables of the test's own run):
// - what the tarball holds, and that nothing in it refers to files outside it;
// - `npx garment-fit --help | --version | fit | batch` on plain Node;
// - `import { fitGarment } from 'garment-fit'` in a plain Node ES module;
// - the types, with `tsc --noEmit` under "bundler" and "node16" resolution;
// - `import 'garment-fit/view'` in a fresh Vite app: built, served, fitted in headless Chromium;
// - the same element from the package's files as they are, with an import map for three;
// - the Dockerfile's steps in a clean folder, and README's Kubernetes indexed Job run shard by shard.
// three, vite, typescript, @types/node and @types/three come from the npm registry (the versions this
// checkout develops with, so the npm cache usually has them).
import { spawn } from 'node:child_process';
import { cpSync, existsSync, lstatSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { createServer, type Server } from 'node:http';
import { builtinModules } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, extname, join, relative, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type Browser } from 'playwright-core';
import { parseAst } from 'vite';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { version as sourceVersion } from '../../web/src/version';
import { cylinderBody, cylinderGarment, spineSkeleton } from '../wasm/fixtures';

const ROOT = fileURLToPath(new URL('../..', import.meta.url));
const PKG = JSON.parse(readFileSync(join(ROOT, 'package.json'), 'utf8'));
const devVersion = (name: string) => JSON.parse(readFileSync(join(ROOT, 'node_modules', name, 'package.json'), 'utf8')).version as string;

interface Ran {
  code: number | null;
  stdout: string;
  stderr: string;
  ms: number;
}

// The environment of a user's shell: none of this run's npm, Vite, Vitest or Node settings.
const env: NodeJS.ProcessEnv = Object.fromEntries(Object.entries(process.env).filter(([k]) =>
  !/^(npm_|VITE|VITEST|NODE_|INIT_CWD$|TEST$)/i.test(k)));

function run(cmd: string, args: string[], cwd: string, extraEnv: NodeJS.ProcessEnv = {}, timeoutMs = 300_000): Promise<Ran> {
  return new Promise((resolvePromise, reject) => {
    const t0 = performance.now();
    const p = spawn(cmd, args, { cwd, env: { ...env, ...extraEnv }, stdio: ['ignore', 'pipe', 'pipe'], timeout: timeoutMs });
    let stdout = '', stderr = '';
    p.stdout.on('data', (d) => (stdout += d));
    p.stderr.on('data', (d) => (stderr += d));
    p.on('error', reject);
    p.on('close', (code) => resolvePromise({ code, stdout, stderr, ms: performance.now() - t0 }));
  });
}

async function ok(cmd: string, args: string[], cwd: string, extraEnv: NodeJS.ProcessEnv = {}): Promise<Ran> {
  const r = await run(cmd, args, cwd, extraEnv);
  if (r.code !== 0) throw new Error(`${cmd} ${args.join(' ')} (in ${cwd}) exited ${r.code}:\n${r.stderr.slice(-4000)}\n${r.stdout.slice(-2000)}`);
  return r;
}

const NPM_QUIET = ['--no-audit', '--no-fund', '--no-update-notifier', '--prefer-offline'];

let work: string;       // the temporary folder everything happens in
let tarball: string;
let packed: { filename: string; size: number; unpackedSize: number; files: { path: string; size: number }[] };
let app: string;        // a user's project: the tarball, three, vite, typescript, @types/node, @types/three
let installed: string;  // app/node_modules/garment-fit
let data: string;       // the inputs: a procedural body (OBJ + skeleton JSON) and two garments
const timings: Record<string, number> = {};

function writeInputs(dir: string): void {
  mkdirSync(join(dir, 'garments'), { recursive: true });
  mkdirSync(join(dir, 'bodies'), { recursive: true });
  writeFileSync(join(dir, 'garments/tube16.obj'), writeObj(cylinderGarment(() => 0.16), 'tube'));
  writeFileSync(join(dir, 'garments/tube17.obj'), writeObj(cylinderGarment(() => 0.17, 0.3, 0.7, 21, 30), 'tube'));
  for (const [name, r] of [['slim', 0.14], ['wide', 0.155]] as const) {
    writeFileSync(join(dir, `bodies/${name}.obj`), writeObj(cylinderBody(r), name));
    writeFileSync(join(dir, `bodies/${name}.skeleton.json`), skeletonToJson(spineSkeleton()));
  }
}

beforeAll(async () => {
  work = mkdtempSync(join(tmpdir(), 'gf-package-'));
  // A node_modules above the folder would let imports resolve to what the user does not have.
  for (let d = dirname(work); d !== dirname(d); d = dirname(d)) expect(existsSync(join(d, 'node_modules')), d).toBe(false);

  const pack = await ok('npm', ['pack', '--json', '--pack-destination', work, ...NPM_QUIET], ROOT);
  timings.pack_ms = pack.ms;
  // Lifecycle output (prepack's build) may precede the JSON on stdout.
  packed = JSON.parse(pack.stdout.slice(pack.stdout.search(/^\[\s*\{/m)))[0];
  tarball = join(work, packed.filename);

  data = join(work, 'data');
  writeInputs(data);
  app = join(work, 'app');
  mkdirSync(app);
  writeFileSync(join(app, 'package.json'), JSON.stringify({ name: 'consumer', private: true, type: 'module' }, null, 2));
  const t0 = performance.now();
  await ok('npm', ['install', ...NPM_QUIET, tarball, `three@${devVersion('three')}`, `vite@${devVersion('vite')}`,
    `typescript@${devVersion('typescript')}`, `@types/node@${devVersion('@types/node')}`, `@types/three@${devVersion('@types/three')}`], app);
  timings.install_ms = performance.now() - t0;
  installed = join(app, 'node_modules', 'garment-fit');
  expect(lstatSync(installed).isSymbolicLink()).toBe(false); // a copy, not a link to the checkout
}, 600_000);

afterAll(() => {
  console.log(`package: ${packed?.filename} ${(packed?.size / 1000).toFixed(1)} kB packed, ${(packed?.unpackedSize / 1000).toFixed(1)} kB unpacked, ` +
    `${packed?.files.length} files; ${Object.entries(timings).map(([k, v]) => `${k} ${v.toFixed(0)}`).join(', ')}`);
  if (work) rmSync(work, { recursive: true, force: true });
});

function* walk(dir: string): Generator<string> {
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) yield* walk(p);
    else yield p;
  }
}

// What a module names: its static and dynamic imports and re-exports, types imported with
// import('...'), and files named by new URL('...', import.meta.url), read from its syntax tree
// (so that an error message quoting "from '...'" is not taken for an import).
function referencesIn(code: string, declarations: boolean): { spec: string; url: boolean }[] {
  const found: { spec: string; url: boolean }[] = [];
  const literal = (n: any): string | undefined =>
    n?.type === 'Literal' && typeof n.value === 'string' ? n.value
      : n?.type === 'TemplateLiteral' && n.expressions.length === 0 ? n.quasis[0].value.cooked : undefined;
  const isImportMetaUrl = (n: any) => n?.type === 'MemberExpression' && n.object?.type === 'MetaProperty' && n.property?.name === 'url';
  const visit = (n: any): void => {
    if (!n || typeof n !== 'object') return;
    if (Array.isArray(n)) return n.forEach(visit);
    if (['ImportDeclaration', 'ExportAllDeclaration', 'ExportNamedDeclaration', 'ImportExpression'].includes(n.type) && literal(n.source))
      found.push({ spec: literal(n.source)!, url: false });
    if (n.type === 'TSImportType') {
      const arg = n.argument?.literal ?? n.argument;
      if (literal(arg)) found.push({ spec: literal(arg)!, url: false });
    }
    if (n.type === 'NewExpression' && n.callee?.name === 'URL' && isImportMetaUrl(n.arguments[1]) && literal(n.arguments[0]))
      found.push({ spec: literal(n.arguments[0])!, url: true });
    for (const v of Object.values(n)) if (v && typeof v === 'object') visit(v);
  };
  visit(parseAst(code, { lang: declarations ? 'dts' : 'js' }));
  return found;
}

describe('the tarball', () => {
  it('holds the compiled CLI, Node entry, browser library, element, WASM core and types, README and LICENSE: nothing else', () => {
    const files = packed.files.map((f) => f.path).sort();
    const allowed = [
      /^(package\.json|README\.md|LICENSE|CHANGELOG\.md)$/,
      /^dist\/node\/[\w.-]+\.m?js$/,
      /^dist\/lib\/[\w.-]+\.js$/,
      /^dist\/lib\/garment_fit_core\.wasm$/,
      /^dist\/lib\/hm08_body_model\.bin\.gz$/,
      /^dist\/lib\/types\/[\w/.-]+\.d\.m?ts$/,
    ];
    expect(files.filter((f) => !allowed.some((re) => re.test(f)))).toEqual([]);
    for (const f of ['README.md', 'LICENSE', 'CHANGELOG.md', 'dist/node/garment-fit.js', 'dist/node/index.js', 'dist/node/node_worker.mjs',
      'dist/node/batch_worker.mjs', 'dist/lib/garment-fit.js', 'dist/lib/garment-fit-view.js', 'dist/lib/fit_garment.worker.js',
      'dist/lib/garment_fit_core.wasm', 'dist/lib/hm08_body_model.bin.gz', 'dist/lib/types/lib/index.d.ts', 'dist/lib/types/lib/node.d.ts',
      'dist/lib/types/component/garment_fit_view.d.ts']) expect(files, f).toContain(f);
    // Every entry point of package.json is in it.
    const targets: string[] = [...Object.values(PKG.bin as Record<string, string>), PKG.types];
    const collect = (v: unknown): void => {
      if (typeof v === 'string') targets.push(v);
      else if (v && typeof v === 'object') Object.values(v).forEach(collect);
    };
    collect(PKG.exports);
    for (const t of targets) expect(files, t).toContain(t.replace(/^\.\//, ''));
    expect(files.filter((f) => f.endsWith('.wasm'))).toHaveLength(1);
    // The body model (makeBody, 1.1 MB gzipped) is most of it; the rest stays under 1 MB.
    expect(packed.size).toBeLessThan(2_000_000);
  });

  it('refers to nothing outside the package, and imports only its dependencies, peers and Node', () => {
    const inside = (p: string) => p === installed || p.startsWith(installed + sep);
    const declared = new Set([...Object.keys(PKG.dependencies ?? {}), ...Object.keys(PKG.peerDependencies ?? {})]);
    const builtins = new Set(builtinModules);
    const bare = new Set<string>();
    const problems: string[] = [];
    for (const file of walk(installed)) {
      // Code and package.json (README is the repository's, and speaks of its folders).
      if (!/\.(m?js|d\.m?ts|json)$/.test(file)) continue;
      const text = readFileSync(file, 'utf8');
      const rel = relative(installed, file);
      for (const s of [ROOT, ROOT.replace(/\/$/, ''), '../shared', '/work/', 'tsx/esm'])
        if (text.includes(s)) problems.push(`${rel} mentions ${s}`);
      if (!/\.(m?js|d\.m?ts)$/.test(file)) continue;
      for (const { spec: s, url } of referencesIn(text, /\.d\.m?ts$/.test(file))) {
        if (url && /^[a-z][a-z0-9+.-]+:/i.test(s)) continue;   // an absolute URL names no file of the package
        if (url || s.startsWith('.') || s.startsWith('/')) {
          // A declaration file's './x.js' is './x.d.ts' (and './x.mjs' './x.d.mts').
          const named = /\.d\.m?ts$/.test(file) ? s.replace(/\.js$/, '.d.ts').replace(/\.mjs$/, '.d.mts') : s;
          const target = resolve(dirname(file), named);
          if (!inside(target) || !existsSync(target)) problems.push(`${rel} refers to ${s}, which is ${inside(target) ? 'missing' : 'outside the package'}`);
        } else if (!/^[a-z]+:/.test(s) || s.startsWith('node:')) {
          const name = s.startsWith('node:') ? s : s.startsWith('@') ? s.split('/').slice(0, 2).join('/') : s.split('/')[0];
          if (!name.startsWith('node:') && !builtins.has(name) && !rel.endsWith('.d.ts') && !rel.endsWith('.d.mts')) bare.add(name);
          if (!name.startsWith('node:') && !builtins.has(name) && !declared.has(name)) problems.push(`${rel} imports ${s}, not a dependency`);
        }
      }
    }
    expect(problems).toEqual([]);
    // Nothing declared that the shipped code does not import (@types/three: the optional peer of
    // the element's declarations, which import three's).
    const unused = [...declared].filter((d) => !bare.has(d) && d !== '@types/three');
    expect(unused).toEqual([]);
    expect(Object.keys(PKG.peerDependencies ?? {}).sort()).toEqual(['@types/three', 'three']);
    expect(Object.values(PKG.peerDependenciesMeta ?? {}).every((m) => (m as { optional?: boolean }).optional)).toBe(true);
  });

  it('carries the version of package.json, which the sources say too', () => {
    expect(PKG.version).toMatch(/^\d+\.\d+\.\d+(-[\w.]+)?$/);
    expect(sourceVersion).toBe(PKG.version);
    expect(readFileSync(join(ROOT, 'CHANGELOG.md'), 'utf8')).toContain(`## ${PKG.version}`);
  });
});

describe('npx garment-fit', () => {
  it('answers --help in under a second (the installed bin; npx adds npm\'s own start), and --version', async () => {
    const npx: number[] = [], bin: number[] = [], npm: number[] = [];
    for (let i = 0; i < 3; i++) {
      const r = await ok('npx', ['--no-install', 'garment-fit', '--help'], app);
      expect(r.stdout).toMatch(/^usage: garment-fit fit/);
      npx.push(r.ms);
      bin.push((await ok(join(app, 'node_modules/.bin/garment-fit'), ['--help'], app)).ms);
      npm.push((await ok('npx', ['--version'], app)).ms);
    }
    // Best of 3. npx itself (npm starting, then finding the bin in the project's tree) takes
    // most of the time; `npx --version` is npm's start alone. The package's own part is the bin's.
    timings.npx_help_ms = Math.min(...npx);
    timings.bin_help_ms = Math.min(...bin);
    timings.npx_version_ms = Math.min(...npm);
    expect(timings.bin_help_ms).toBeLessThan(1000);
    expect(timings.npx_help_ms).toBeLessThan(timings.npx_version_ms + 2000);
    const v = await ok('npx', ['--no-install', 'garment-fit', '--version'], app);
    expect(v.stdout.trim()).toBe(PKG.version);
  });

  it('fits (OBJ and GLB out) and writes the version into the report', async () => {
    const base = ['--no-install', 'garment-fit', 'fit', '--garment', join(data, 'garments/tube16.obj'),
      '--body', join(data, 'bodies/slim.obj'), '--body-skeleton', join(data, 'bodies/slim.skeleton.json')];
    const r = await ok('npx', [...base, '--out', 'fitted.obj', '--report', 'report.json'], app);
    expect(r.stderr).toMatch(/warning: no default loading regions/);
    const report = JSON.parse(readFileSync(join(app, 'report.json'), 'utf8'));
    expect(report.version).toBe(PKG.version);
    expect(report.metrics.garment_inside_body).toBeLessThanOrEqual(0.005);
    expect(readFileSync(join(app, 'fitted.obj'), 'utf8').split('\n').filter((l) => l.startsWith('v ')).length).toBe(report.counts.garment_vertices);
    await ok('npx', [...base, '--out', 'fitted.glb'], app);
    expect(readFileSync(join(app, 'fitted.glb')).subarray(0, 4).toString()).toBe('glTF');
    // Bad input: one line, non-zero, no output.
    const bad = await run('npx', ['--no-install', 'garment-fit', 'fit', '--garment', 'missing.obj', '--body', join(data, 'bodies/slim.obj'), '--out', 'bad.obj'], app);
    expect(bad.code).not.toBe(0);
    expect(bad.stderr.trim().split('\n')).toHaveLength(1);
    expect(existsSync(join(app, 'bad.obj'))).toBe(false);
  });

  it('makes a body from measurements with the model it ships', async () => {
    writeFileSync(join(app, 'me.json'), JSON.stringify({ gender: 0, height_cm: 168, bust_cm: 92, waist_cm: 74, hips_cm: 100 }));
    await ok('npx', ['--no-install', 'garment-fit', 'body', '--measurements', 'me.json', '--out', 'me.glb', '--report', 'me.report.json'], app);
    expect(readFileSync(join(app, 'me.glb')).subarray(0, 4).toString()).toBe('glTF');
    expect(readFileSync(join(app, 'me.report.json'), 'utf8')).toMatch(/waist/);
  });

  it('runs a batch on worker threads', async () => {
    const out = join(work, 'batch-out');
    await ok('npx', ['--no-install', 'garment-fit', 'batch', '--garments', join(data, 'garments'), '--bodies', join(data, 'bodies'),
      '--out', out, '--jobs', '2'], app);
    expect(readdirSync(out).filter((f) => f.endsWith('.obj')).sort()).toEqual(['tube16__slim.obj', 'tube16__wide.obj', 'tube17__slim.obj', 'tube17__wide.obj']);
    const rows = readFileSync(join(out, 'summary.csv'), 'utf8').trim().split('\n');
    expect(rows).toHaveLength(5);
    expect(rows.slice(1).every((r) => r.split(',')[2] === 'ok')).toBe(true);
  });
});

describe('the library in Node', () => {
  it("fits with import { fitGarment } from 'garment-fit' in a plain ES module", async () => {
    writeFileSync(join(app, 'fit.mjs'), `import { readFile } from 'node:fs/promises';
import { fitGarment, version, FitGarmentError } from 'garment-fit';
const garment = await readFile(${JSON.stringify(join(data, 'garments/tube16.obj'))});
const r = await fitGarment(garment, ${JSON.stringify(join(data, 'bodies/slim.obj'))}, {
  bodySkeleton: ${JSON.stringify(join(data, 'bodies/slim.skeleton.json'))}, garmentSkeleton: 'body', glb: true,
});
let error = '';
try { await fitGarment('nothing.obj', 'nothing.obj'); } catch (e) { error = e instanceof FitGarmentError ? 'FitGarmentError' : String(e); }
console.log(JSON.stringify({ version, vertices: r.positions.length / 3, reportVersion: r.report.version,
  inside: r.report.metrics.garment_inside_body, glb: r.glb.byteLength, error }));
`);
    const r = await ok('node', ['fit.mjs'], app);
    const out = JSON.parse(r.stdout);
    expect(out.version).toBe(PKG.version);
    expect(out.reportVersion).toBe(PKG.version);
    expect(out.vertices).toBe(cylinderGarment(() => 0.16).positions.length / 3);
    expect(out.inside).toBeLessThanOrEqual(0.005);
    expect(out.glb).toBeGreaterThan(1000);
    expect(out.error).toBe('FitGarmentError');
  });

  it('type-checks with moduleResolution "bundler" and "node16"', async () => {
    const ts = join(app, 'ts');
    mkdirSync(ts, { recursive: true });
    writeFileSync(join(ts, 'package.json'), JSON.stringify({ type: 'module' }));
    writeFileSync(join(ts, 'use.ts'), `import { fitGarment, version, FitGarmentError, type FitGarmentResult, type FitReport } from 'garment-fit';
const v: string = version;
const result: FitGarmentResult = await fitGarment('g.obj', 'b.glb', { garmentSkeleton: 'auto', glb: true, onProgress: (p) => p.stage });
const report: FitReport = result.report;
const inside: number | undefined = report.metrics?.garment_inside_body;
const positions: Float64Array = result.positions;
// @ts-expect-error the options are typed: a garment skeleton is 'auto', 'body' or a skeleton
await fitGarment('g.obj', 'b.glb', { garmentSkeleton: 42 });
console.log(v, inside, positions.length, new FitGarmentError('x', 'input').status);
`);
    writeFileSync(join(ts, 'view.ts'), `import 'garment-fit/view';
import type { GarmentFitView } from 'garment-fit/view';
const view = document.querySelector('garment-fit-view') as GarmentFitView | null;
console.log(view?.report?.metrics?.garment_inside_body);
`);
    const common = { target: 'ES2022', strict: true, noEmit: true, types: ['node'], skipLibCheck: false };
    writeFileSync(join(ts, 'tsconfig.bundler.json'), JSON.stringify({
      compilerOptions: { ...common, module: 'ESNext', moduleResolution: 'bundler', lib: ['ES2022', 'DOM'] }, files: ['use.ts', 'view.ts'] }));
    writeFileSync(join(ts, 'tsconfig.node16.json'), JSON.stringify({
      compilerOptions: { ...common, module: 'Node16', moduleResolution: 'Node16', lib: ['ES2022'] }, files: ['use.ts'] }));
    const tsc = join(app, 'node_modules/.bin/tsc');
    await ok(tsc, ['-p', 'tsconfig.bundler.json'], ts);
    await ok(tsc, ['-p', 'tsconfig.node16.json'], ts);
  });
});

// A static file server over `dir`, as a CDN or any web server serves files.
function serve(dir: string): Promise<{ url: string; server: Server }> {
  const types: Record<string, string> = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm',
    '.json': 'application/json', '.css': 'text/css', '.obj': 'text/plain', '.glb': 'model/gltf-binary' };
  const server = createServer((req, res) => {
    const path = resolve(dir, '.' + decodeURIComponent(new URL(req.url ?? '/', 'http://x').pathname));
    const file = existsSync(path) && statSync(path).isDirectory() ? join(path, 'index.html') : path;
    if (!file.startsWith(dir) || !existsSync(file)) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { 'content-type': types[extname(file)] ?? 'application/octet-stream' }).end(readFileSync(file));
  });
  return new Promise((r) => server.listen(0, '127.0.0.1', () => r({ url: `http://127.0.0.1:${(server.address() as { port: number }).port}/`, server })));
}

// No favicon request (its 404 would be a console error).
const ICON = '<link rel="icon" href="data:,">';
const FIT_PAGE_BODY = `<garment-fit-view body="inputs/slim.obj" body-skeleton="inputs/slim.skeleton.json" garment="inputs/tube16.obj"
  garment-skeleton="body" style="height: 320px"></garment-fit-view>`;

describe('the element in a browser', () => {
  let browser: Browser;
  beforeAll(async () => {
    browser = await chromium.launch({
      executablePath: '/usr/bin/chromium', headless: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
        '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
    });
  });
  afterAll(async () => browser?.close());

  // Opens the page, waits for the element's status to be done or error; what the page loaded.
  async function fitIn(url: string) {
    const page = await browser.newPage();
    const errors: string[] = [], requests: string[] = [];
    page.on('pageerror', (e) => errors.push(e.message));
    page.on('console', (m) => m.type() === 'error' && !/GPU stall|swiftshader|WebGL/i.test(m.text()) && errors.push(`${m.text()} ${m.location().url}`));
    page.on('request', (r) => requests.push(r.url()));
    page.on('worker', (w) => w.on('console', (m) => m.type() === 'error' && errors.push(`worker: ${m.text()}`)));
    await page.goto(url);
    const status = await (await page.waitForFunction(() => {
      const s = document.querySelector('garment-fit-view')?.getAttribute('status');
      return s === 'done' || s === 'error' ? s : null;
    }, undefined, { timeout: 90_000, polling: 100 })).jsonValue();
    const report = await page.evaluate(() => (document.querySelector('garment-fit-view') as unknown as { report: { version?: string; counts: Record<string, number> } | null }).report);
    const message = await page.evaluate(() => document.querySelector('garment-fit-view')?.shadowRoot?.querySelector('.message')?.textContent ?? '');
    await page.close();
    return { status, report, errors, requests, message };
  }

  it("fits in a fresh Vite app that imports 'garment-fit/view' (vite build; the WASM and worker found without wasm-url)", async () => {
    const site = join(app, 'site');
    mkdirSync(join(site, 'public/inputs'), { recursive: true });
    for (const f of ['bodies/slim.obj', 'bodies/slim.skeleton.json', 'garments/tube16.obj']) cpSync(join(data, f), join(site, 'public/inputs', f.split('/')[1]));
    writeFileSync(join(site, 'index.html'), `<!doctype html><html><head>${ICON}</head><body>${FIT_PAGE_BODY}<script type="module" src="./main.js"></script></body></html>`);
    writeFileSync(join(site, 'main.js'), `import 'garment-fit/view';\n`);
    const t0 = performance.now();
    await ok(join(app, 'node_modules/.bin/vite'), ['build', '--logLevel', 'warn'], site);
    timings.vite_build_ms = performance.now() - t0;
    const built = [...walk(join(site, 'dist'))].map((f) => relative(join(site, 'dist'), f));
    expect(built.filter((f) => f.endsWith('.wasm'))).toHaveLength(1);
    expect(built.filter((f) => /worker.*\.js$/.test(f)).length).toBeGreaterThan(0);
    const { url, server } = await serve(join(site, 'dist'));
    try {
      const r = await fitIn(url);
      expect(r.errors).toEqual([]);
      expect(r.status, r.message).toBe('done');
      expect(r.report?.version).toBe(PKG.version);
      expect(r.requests.some((u) => u.endsWith('.wasm'))).toBe(true);
      expect(r.requests.filter((u) => !u.startsWith(url))).toEqual([]);
    } finally {
      server.close();
    }
  });

  it("fits from the package's files as they are, three from an import map (CDN-style)", async () => {
    const cdn = join(app, 'cdn');
    mkdirSync(join(cdn, 'inputs'), { recursive: true });
    for (const f of ['bodies/slim.obj', 'bodies/slim.skeleton.json', 'garments/tube16.obj']) cpSync(join(data, f), join(cdn, 'inputs', f.split('/')[1]));
    // As README.md shows it, with the package's and three's folders served where a CDN would.
    cpSync(installed, join(cdn, 'garment-fit'), { recursive: true });
    cpSync(join(app, 'node_modules/three'), join(cdn, 'three'), { recursive: true });
    writeFileSync(join(cdn, 'index.html'), `<!doctype html><html><head>${ICON}
<script type="importmap">{"imports": {"three": "./three/build/three.module.js", "three/examples/jsm/": "./three/examples/jsm/"}}</script>
<script type="module" src="./garment-fit/dist/lib/garment-fit-view.js"></script>
</head><body>${FIT_PAGE_BODY}</body></html>`);
    const { url, server } = await serve(cdn);
    try {
      const r = await fitIn(url);
      expect(r.errors).toEqual([]);
      expect(r.status, r.message).toBe('done');
      expect(r.report?.version).toBe(PKG.version);
      expect(r.requests).toContain(`${url}garment-fit/dist/lib/garment_fit_core.wasm`);
    } finally {
      server.close();
    }
  });
});

describe('batch at scale', () => {
  // The Dockerfile's steps, with its absolute paths moved under a clean folder.
  it("installs as the Dockerfile does, and runs the image's command and README's indexed Job shard by shard", async () => {
    const docker = readFileSync(join(ROOT, 'Dockerfile'), 'utf8').replace(/\\\n/g, ' ');
    const image = join(work, 'image');
    const at = (p: string) => join(image, p);
    const map = (s: string) => s.replace(/(^|[\s"'=:])\/(opt|tmp|data)\b/g, (_m, lead, top) => `${lead}${image}/${top}`);
    let cwd = image, entrypoint: string[] = [], cmd: string[] = [];
    const imageEnv: NodeJS.ProcessEnv = {};
    for (const line of docker.split('\n').map((l) => l.trim()).filter((l) => l && !l.startsWith('#'))) {
      const [, op, rest] = /^(\w+)\s+(.*)$/.exec(line)!;
      if (op === 'FROM') expect(rest).toMatch(/^node:(2\d)[\w.-]*-slim$/);
      else if (op === 'WORKDIR') mkdirSync((cwd = map(rest)), { recursive: true });
      else if (op === 'COPY') {
        const [src, dest] = rest.split(/\s+/);
        expect(src).toBe('garment-fit-*.tgz');
        mkdirSync(map(dest), { recursive: true });
        cpSync(tarball, join(map(dest), packed.filename));
      } else if (op === 'RUN') await ok('sh', ['-c', map(rest)], cwd, { ...imageEnv, npm_config_cache: at('npm-cache') }); // a fresh image has no npm cache
      else if (op === 'ENV') {
        const [, k, v] = /^(\w+)=(.*)$/.exec(rest)!;
        imageEnv[k] = map(v).replace(/\$(\w+)/g, (_m, name) => imageEnv[name] ?? env[name] ?? '');
      } else if (op === 'ENTRYPOINT') entrypoint = JSON.parse(rest).map(map);
      else if (op === 'CMD') cmd = JSON.parse(rest);
      else if (op !== 'USER') throw new Error(`Dockerfile: ${op} is not simulated here`);
    }
    // Only the package and its dependencies were installed (no three: an optional peer).
    const modules = at('opt/garment-fit/node_modules');
    const top = readdirSync(modules).filter((n) => !n.startsWith('.')).flatMap((n) => n.startsWith('@') ? readdirSync(join(modules, n)).map((m) => `${n}/${m}`) : [n]);
    const needed = new Set<string>(), pending = ['garment-fit'];
    while (pending.length) {
      const name = pending.pop()!;
      if (needed.has(name)) continue;
      needed.add(name);
      pending.push(...Object.keys(JSON.parse(readFileSync(join(modules, name, 'package.json'), 'utf8')).dependencies ?? {}));
    }
    expect(top.sort()).toEqual([...needed].sort());
    const help = await ok(entrypoint[0], [...entrypoint.slice(1), ...cmd], cwd, imageEnv);
    expect(help.stdout).toMatch(/^usage: garment-fit fit/);

    // README's Job: the catalogue on the volume mounted at /data, one shard per completion index.
    const readme = readFileSync(join(ROOT, 'README.md'), 'utf8');
    const job = /```yaml\n([\s\S]*?kind: Job[\s\S]*?)```/.exec(readme)?.[1] ?? '';
    expect(job).toMatch(/completionMode: Indexed/);
    const completions = Number(/completions: (\d+)/.exec(job)?.[1]);
    const command = JSON.parse(/command: (\[.*\])/.exec(job)?.[1] ?? '[]') as string[];
    const args = /args:\s*\n\s*- (.*)/.exec(job)?.[1] ?? '';
    const mount = /mountPath: (\S+)/.exec(job)?.[1];
    expect(mount).toBe('/data');
    cpSync(data, at('data'), { recursive: true });
    for (let index = 0; index < completions; index++) {
      const r = await ok(command[0], [...command.slice(1), map(args.replace(/^(['"])(.*)\1$/, '$2'))], cwd, { ...imageEnv, JOB_COMPLETION_INDEX: String(index) });
      expect(r.code).toBe(0);
    }
    const outDir = map(/--out (\S+)/.exec(args)![1]);
    const outputs = readdirSync(outDir);
    expect(outputs.filter((f) => f.endsWith('.obj')).sort()).toEqual(['tube16__slim.obj', 'tube16__wide.obj', 'tube17__slim.obj', 'tube17__wide.obj']);
    const summaries = outputs.filter((f) => /^summary\.\d+-of-\d+\.csv$/.test(f));
    expect(summaries).toHaveLength(completions);
    const rows = summaries.flatMap((f) => readFileSync(join(outDir, f), 'utf8').trim().split('\n').slice(1));
    expect(rows).toHaveLength(4);
    for (const f of outputs.filter((x) => x.endsWith('.report.json'))) expect(JSON.parse(readFileSync(join(outDir, f), 'utf8')).version).toBe(PKG.version);
  });
});
