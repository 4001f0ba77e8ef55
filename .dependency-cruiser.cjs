// The layers of web/src and the imports allowed between them, checked by `npm run check:web`
// (docs/architecture.md draws the same picture). Bottom to top:
//
//   version.ts                      (a constant; anyone may read it)
//   io        core                  files <-> meshes; the typed WASM wrapper (only io/types.ts)
//   body_model                      the parametric body, on io
//   lib       editor  viewer  ui  demo  worker
//   cli       tools   component
//   app                             the page, on anything but cli
//   main.ts
//
// Each rule below names one layer and what it may import; every import outside that list is
// an error. The TypeScript here is 7.x (no JS API), so the files are parsed with swc (`parser`).
const SRC = '^web/src/';
/** A path pattern for the given layers of web/src (folders, or top-level files like version.ts). */
const layers = (...names) => `${SRC}(${names.join('|')})(/|$)`;

/** `layer` may import only from itself and from `allowed` (inside web/src; packages are free). */
function onlyOn(name, layer, allowed, comment, extraPathNot = []) {
  return {
    name,
    comment,
    severity: 'error',
    from: { path: layers(layer) },
    to: { path: SRC, pathNot: [layers(layer, ...allowed), ...extraPathNot] },
  };
}

module.exports = {
  forbidden: [
    {
      name: 'no-circular',
      comment: 'No import cycles anywhere: a cycle makes two modules one, in two files.',
      severity: 'error',
      from: { path: SRC },
      to: { circular: true },
    },
    onlyOn('io-is-a-base-layer', 'io', ['version\\.ts'],
      'io reads and writes files and meshes; it knows nothing of the core, the fit or the page.'),
    onlyOn('core-only-on-io-types', 'core', ['version\\.ts'],
      'core is the typed WASM wrapper: beside io, not on it, except for the plain data types of io/types.ts.',
      ['^web/src/io/types\\.ts$']),
    onlyOn('body-model-on-io', 'body_model', ['io', 'version\\.ts'],
      'The parametric body makes meshes (io), and runs no fit.'),
    onlyOn('lib-never-on-cli-or-ui', 'lib', ['io', 'core', 'body_model', 'version\\.ts'],
      'The library fits and makes bodies for any caller: never on the CLI, the page or its tools.'),
    onlyOn('cli-on-lib', 'cli', ['lib', 'io', 'core', 'body_model', 'version\\.ts'],
      'The CLI is files in, files out over the library; nothing imports it.'),
    onlyOn('worker-on-core-and-io', 'worker', ['core', 'io', 'version\\.ts'],
      "The page's fit worker runs the core on meshes; it knows no UI."),
    onlyOn('editor-on-core-and-io', 'editor', ['core', 'io', 'version\\.ts'],
      "The editor's state (work, history) holds meshes and core types, and draws nothing."),
    onlyOn('viewer-never-on-tools', 'viewer', ['core', 'io', 'version\\.ts'],
      'The viewer draws; the tools (which drive it) sit above it.'),
    onlyOn('ui-on-core', 'ui', ['core', 'version\\.ts'],
      'DOM helpers and panels: the core\'s report types at most.'),
    onlyOn('demo-on-io', 'demo', ['io', 'version\\.ts'],
      'The demo garments are meshes made in code.'),
    onlyOn('tools-on-viewer-and-editor', 'tools', ['viewer', 'editor', 'ui', 'core', 'io', 'version\\.ts'],
      'The tools (drag, paint, girth edit) drive the viewer and record edits in the editor.'),
    onlyOn('component-on-lib', 'component', ['lib', 'viewer', 'body_model', 'core', 'io', 'version\\.ts'],
      'The <garment-fit-view> element: the library plus the viewer, no page.'),
    onlyOn('app-not-on-cli', 'app', ['body_model', 'core', 'demo', 'editor', 'io', 'lib', 'tools', 'ui', 'viewer', 'worker', 'version\\.ts'],
      'The page may use any browser layer; not the CLI (Node) nor the element (a product of its own).'),
    onlyOn('main-on-app', 'main\\.ts', ['app', 'ui', 'worker', 'version\\.ts'],
      "The page's entry: starts the app."),
  ],
  options: {
    // TypeScript 7 has no JS API for dependency-cruiser's own TypeScript route: swc parses the
    // .ts files instead (`npm run check:web` fails if it finds none).
    parser: 'swc',
    doNotFollow: { path: 'node_modules' },
    exclude: { path: '(^|/)(node_modules|wasm)/' },
    moduleSystems: ['es6'],
    tsConfig: { fileName: 'tsconfig.json' },
    enhancedResolveOptions: {
      extensions: ['.ts', '.mts', '.js', '.mjs', '.d.mts'],
      exportsFields: ['exports'],
      conditionNames: ['import', 'default', 'node'],
    },
  },
};
