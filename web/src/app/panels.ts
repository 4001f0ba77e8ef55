// The page's controls, wired to the app: top bar, tool buttons with their hint and options,
// display toggles, input info, keyboard shortcuts, file pickers and drag-and-drop.
import { EditCommand } from '../editor/history';
import { parseRegionsJson } from '../io/fit_inputs';
import { InputError } from '../io/types';
import { button, byId, checkbox, download, el, segmented, slider } from '../ui/dom';
import { HEAT_LEGEND } from '../viewer/heatmap';
import type { DisplayOptions } from '../viewer/viewer';
import type { App, ToolName } from './app';
import { readBodyFiles, readGarmentFiles } from './files';
import { looksLikeProject, parseProject, projectJson } from './project';

const TOOLS: { name: ToolName; label: string; key: string; hint: string }[] = [
  { name: 'view', label: 'View', key: 'V', hint: 'Drag to turn the view, right-drag to pan, scroll to zoom. With the fit heat map on (Show), the garment’s colours say how it fits: red = inside the body, green = touching, blue = room (ease).' },
  { name: 'skeleton', label: 'Skeleton', key: 'S', hint: 'Orange dots are the garment’s joints. Drag one to where the garment’s body would have it; it moves across the screen and is centred in depth on release. Grey dots found no garment and follow their neighbours.' },
  { name: 'paint', label: 'Regions', key: 'R', hint: 'Paint where the garment rests on the body (orange = fully, skin = not at all). Drag on the body to paint; choose Erase to remove. The garment is hidden while you paint.' },
  { name: 'girth', label: 'Girths', key: 'G', hint: 'Click the garment to measure a girth there (turn the view to look from above). Drag the dots of the selected girth to reshape it, or use −1 cm / +1 cm: the garment is re-fitted to the new girth.' },
];

const DISPLAY: { key: keyof DisplayOptions; label: string; title: string }[] = [
  { key: 'body', label: 'Body', title: 'The body mesh' },
  { key: 'garment', label: 'Fitted garment', title: 'The garment after the fit, with its own materials and textures' },
  { key: 'original', label: 'Garment before the fit', title: 'The input garment as a faint wireframe' },
  { key: 'skeletons', label: 'Body skeleton', title: 'The body’s bones (grey)' },
  { key: 'heatmap', label: 'Fit heat map', title: 'Colour the garment by its distance to the body' },
  { key: 'regions', label: 'Loading regions', title: 'Colour the body by its loading regions' },
  { key: 'wireframe', label: 'Wireframe', title: 'Show the triangles' },
];

export function bindPanels(app: App): void {
  bindTopBar(app);
  const refreshTools = bindTools(app);
  const refreshDisplay = bindDisplay(app);
  bindKeyboard(app);
  bindDrop(app);
  const all = () => {
    refresh(app);
    refreshDisplay();
    refreshTools();
  };
  app.onChange(all);
  all();
}

function bindTopBar(app: App): void {
  const pick = (id: string, f: (files: File[]) => void) => {
    const input = byId<HTMLInputElement>(id);
    input.addEventListener('change', () => {
      const files = [...(input.files ?? [])];
      input.value = '';
      if (files.length) f(files);
    });
    return () => input.click();
  };
  const openBody = pick('file-body', (f) => void loadBody(app, f));
  const openGarment = pick('file-garment', (f) => void loadGarment(app, f));
  const openProject = pick('file-project', (f) => void loadProject(app, f[0]));
  byId('open-body').addEventListener('click', openBody);
  byId('open-garment').addEventListener('click', openGarment);
  byId('open-project').addEventListener('click', openProject);
  byId('undo').addEventListener('click', () => app.undo());
  byId('redo').addEventListener('click', () => app.redo());
  byId('fit').addEventListener('click', () => app.fit());
  byId('cancel').addEventListener('click', () => app.cancel());
  byId('drape').addEventListener('click', () => void app.drape.start());
  byId('export-glb').addEventListener('click', () => app.export('glb'));
  byId('export-obj').addEventListener('click', () => app.export('obj'));
  const rigJoint = byId<HTMLSelectElement>('rig-joint'), rigAngle = byId<HTMLInputElement>('rig-angle');
  const turn = () => void app.tryRig(Number(rigJoint.value), Number(rigAngle.value)).catch((e) => app.showError(`The rig could not be tried: ${(e as Error).message}`));
  rigAngle.addEventListener('input', turn);
  rigJoint.addEventListener('change', () => { rigAngle.value = '0'; turn(); });
  byId('save-project').addEventListener('click', () => {
    try {
      const name = `${app.work.garment?.name ?? 'garment'}_on_${app.work.body?.name ?? 'body'}`.replace(/[^\w.-]+/g, '_');
      download(`${name}.garmentfit.json`, projectJson(app.work), 'application/json');
      app.setStatus(app.status, `Saved the project as ${name}.garmentfit.json.`);
    } catch (e) {
      app.showError(`The project could not be saved: ${(e as Error).message}`);
    }
  });
  byId('reset-demo').addEventListener('click', () => {
    if (!confirm('Discard this work and start again from the demo?')) return;
    void app.autosave.clear().then(() => app.loadDemo());
  });
  byId('error-close').addEventListener('click', () => app.clearError());

  const select = byId<HTMLSelectElement>('demo-body');
  void app.demo.list().then(
    (index) => {
      select.replaceChildren(...index.bodies.map((b) => el('option', { value: b.id }, b.label)));
      select.value = app.work.body?.demoId ?? '';
    },
    () => select.replaceChildren(el('option', { value: '' }, '(no demo)')),
  );
  select.addEventListener('change', () => {
    const id = select.value;
    void app.demo.body(id).then(
      (body) => app.setBody(body),
      (e: Error) => app.showError(`The demo body could not be loaded: ${e.message}`),
    );
  });
}

async function loadBody(app: App, files: File[]): Promise<void> {
  const projects = await projectFiles(files);
  if (projects) return loadProject(app, projects);
  try {
    const { body, warnings } = await readBodyFiles(files, app.work.body);
    app.clearError();
    await app.setBody(body, warnings);
  } catch (e) {
    app.showError(message(e, files.map((f) => f.name).join(' + ')));
  }
}

async function loadGarment(app: App, files: File[]): Promise<void> {
  try {
    const { garment, warnings } = await readGarmentFiles(files, app.work.body);
    app.clearError();
    await app.setGarment(garment, warnings);
  } catch (e) {
    app.showError(message(e, files.map((f) => f.name).join(' + ')));
  }
}

async function loadProject(app: App, file: File): Promise<void> {
  try {
    const w = parseProject(await file.text(), file.name);
    app.clearError();
    app.notes = { body: [], garment: [] };
    await app.setWork(w, `Opened the project ${file.name}.`, `project ${file.name}`);
  } catch (e) {
    app.showError(message(e, file.name));
  }
}

async function projectFiles(files: File[]): Promise<File | null> {
  if (files.length !== 1 || !/\.json$/i.test(files[0].name)) return null;
  return looksLikeProject(await files[0].slice(0, 400).text()) ? files[0] : null;
}

function message(e: unknown, what: string): string {
  if (e instanceof InputError) return `Could not use ${what}: ${e.message}`;
  return `Could not use ${what}: ${e instanceof Error ? e.message : String(e)}`;
}

// ------------------------------------------------------------------------ tools

function bindTools(app: App): () => void {
  const box = byId('tool-buttons');
  for (const t of TOOLS) {
    const b = button(t.label, () => app.setTool(t.name), { role: 'radio', id: `tool-${t.name}`, title: `${t.label} (${t.key})` });
    box.append(b);
  }
  return buildToolOptions(app);
}

function buildToolOptions(app: App): () => void {
  const box = byId('tool-options');
  const skeleton = el('div', { id: 'options-skeleton' },
    el('div', { class: 'buttons' },
      button('Automatic skeleton', () => void app.autoSkeleton(), { id: 'auto-skeleton', title: 'Place the garment’s joints automatically from the body’s skeleton' }),
    ),
  );
  const jointInfo = el('p', { class: 'muted', id: 'joint-info' });
  skeleton.append(jointInfo);
  app.joints.addEventListener('hoveron', (e) => (jointInfo.textContent = `Joint: ${app.work.body?.skeleton.names[e.joint] ?? e.joint}`));
  app.joints.addEventListener('hoveroff', () => (jointInfo.textContent = ''));

  const brush = app.paint.brush;
  const radius = slider('Radius', { min: 1, max: 20, step: 0.5, value: brush.radius_m * 100, id: 'brush-radius', format: (v) => `${v} cm` }, (v) => (brush.radius_m = v / 100));
  const strength = slider('Strength', { min: 5, max: 100, step: 5, value: brush.strength * 100, id: 'brush-strength', format: (v) => `${v} %` }, (v) => (brush.strength = v / 100));
  const mode = segmented([{ value: 'paint', label: 'Paint', id: 'brush-paint' }, { value: 'erase', label: 'Erase', id: 'brush-erase' }], 'paint', (v) => (brush.erase = v === 'erase'));
  const regionsInput = byId<HTMLInputElement>('file-regions');
  regionsInput.addEventListener('change', () => {
    const f = regionsInput.files?.[0];
    regionsInput.value = '';
    if (f) void loadRegions(app, f);
  });
  const paint = el('div', { id: 'options-paint' },
    el('div', { class: 'row' }, el('label', {}, 'Brush'), mode.el),
    radius.row, strength.row,
    el('div', { class: 'buttons' },
      button('Default regions', () => {
        if (app.work.regions) app.execute(new EditCommand('Default regions', 'regions', app.work.regions, null));
      }, { id: 'regions-default', title: 'Back to the regions computed from the skeleton (shoulders, chest, waist, hips)' }),
      button('Save regions…', () => saveRegions(app), { id: 'regions-save' }),
      button('Load regions…', () => regionsInput.click(), { id: 'regions-load' }),
    ),
  );

  const list = el('ul', { class: 'girth-list', id: 'girth-list' });
  const girthDetail = el('div', { id: 'girth-detail' });
  const girth = el('div', { id: 'options-girth' }, list, girthDetail);

  box.append(skeleton, paint, girth);
  return () => {
    skeleton.hidden = app.tool !== 'skeleton';
    paint.hidden = app.tool !== 'paint';
    girth.hidden = app.tool !== 'girth';
    if (app.tool === 'girth') renderGirths(app, list, girthDetail);
  };
}

function renderGirths(app: App, list: HTMLElement, detail: HTMLElement): void {
  const rows = app.girths.rows();
  const cm = (m: number | null) => (m === null ? '–' : `${(100 * m).toFixed(1)} cm`);
  list.replaceChildren(
    ...rows.map((r, i) => {
      const live = app.girths.selected === r.girth.id && app.girths.liveLength_m !== null ? app.girths.liveLength_m : null;
      const target = live ?? r.target_m;
      const shown = target ?? r.garment_m;
      const ease = shown !== null && r.body_m ? shown - r.body_m : null;
      const li = el('li', { class: app.girths.selected === r.girth.id ? 'selected' : '', 'data-girth': String(r.girth.id) },
        el('div', {}, el('span', { class: 'swatch', style: `background:#${r.color.toString(16).padStart(6, '0')}` }), `Girth ${i + 1}`, target !== null ? el('span', { class: 'muted' }, ' · edited') : ''),
        el('div', { class: 'nums' },
          target !== null ? `target ${cm(target)} · fitted ${cm(r.garment_m)}` : `garment ${cm(r.garment_m)}`,
          el('br'),
          `body ${cm(r.body_m)} · ease ${ease === null ? '–' : `${ease >= 0 ? '+' : ''}${(100 * ease).toFixed(1)} cm`}`),
      );
      li.addEventListener('click', () => app.girths.select(r.girth.id));
      return li;
    }),
  );
  if (!rows.length) list.append(el('li', { class: 'muted' }, 'No girths yet: click the garment.'));
  const g = app.girths.find(app.girths.selected);
  if (!g) {
    detail.replaceChildren();
    return;
  }
  // Sliders apply on release (one edit per gesture); the label follows while dragging.
  const tiltX = slider('Tilt fwd', { min: -60, max: 60, step: 1, value: g.tilt_deg[0], id: 'girth-tilt-x', format: (v) => `${v}°`, title: 'Tilt the plane forwards or backwards' }, () => undefined,
    (v) => app.girths.tilt(g.id, [v, g.tilt_deg[1]]));
  const tiltZ = slider('Tilt side', { min: -90, max: 90, step: 1, value: g.tilt_deg[1], id: 'girth-tilt-z', format: (v) => `${v}°`, title: 'Tilt the plane sideways (90° for a sleeve)' }, () => undefined,
    (v) => app.girths.tilt(g.id, [g.tilt_deg[0], v]));
  const bounds = app.work.garment ? yRange(app.work.garment.mesh.positions) : [0, 2];
  const height = slider('Height', { min: Math.round(bounds[0] * 100), max: Math.round(bounds[1] * 100), step: 0.5, value: Math.round(g.plane.point[1] * 200) / 2, id: 'girth-height', format: (v) => `${v} cm` }, () => undefined,
    (v) => app.girths.moveTo(g.id, v / 100));
  detail.replaceChildren(
    height.row, tiltX.row, tiltZ.row,
    el('div', { class: 'buttons' },
      button('−1 cm', () => app.girths.ease(g.id, -0.01), { id: 'girth-tighten', title: 'Tighten this girth by 1 cm' }),
      button('+1 cm', () => app.girths.ease(g.id, 0.01), { id: 'girth-loosen', title: 'Loosen this girth by 1 cm' }),
      button('Reset', () => app.girths.clearTarget(g.id), { id: 'girth-reset', title: 'Drop the edits of this girth' }),
      button('Remove', () => app.girths.remove(g.id), { id: 'girth-remove' }),
      button('Look from above', () => app.viewer.lookFromAbove(g.plane.point), { id: 'girth-look', title: 'Turn the view to look down on this girth' }),
    ),
  );
}

function yRange(p: Float64Array): [number, number] {
  let lo = Infinity, hi = -Infinity;
  for (let i = 1; i < p.length; i += 3) {
    lo = Math.min(lo, p[i]);
    hi = Math.max(hi, p[i]);
  }
  return [lo, hi];
}

function saveRegions(app: App): void {
  const t = app.regionValues();
  if (!t) {
    app.showError('There are no loading regions yet.');
    return;
  }
  const vertices: number[] = [], values: number[] = [];
  t.forEach((v, i) => {
    if (v > 0) {
      vertices.push(i);
      values.push(Math.round(v * 1e4) / 1e4);
    }
  });
  const json = JSON.stringify({ regions: { painted: { vertices, t: values } } });
  download(`${app.work.body?.name.replace(/[^\w.-]+/g, '_') ?? 'body'}_regions.json`, json, 'application/json');
}

async function loadRegions(app: App, f: File): Promise<void> {
  const n = (app.work.body?.mesh.positions.length ?? 0) / 3;
  try {
    const t = parseRegionsJson(await f.text(), n, f.name);
    app.clearError();
    app.execute(new EditCommand('Load regions', 'regions', app.work.regions, t));
  } catch (e) {
    app.showError(message(e, f.name));
  }
}

// ------------------------------------------------------------------------ display

function bindDisplay(app: App): () => void {
  const box = byId('display-options');
  const inputs = new Map<keyof DisplayOptions, HTMLInputElement>();
  for (const d of DISPLAY) {
    const label = checkbox(d.label, app.viewer.display[d.key], (v) => {
      app.viewer.setDisplay({ [d.key]: v });
      if (d.key === 'regions' && v) app.viewer.setRegionValues(app.regionValues());
      if (d.key === 'heatmap') byId('heat-legend').hidden = !v;
    }, { id: `show-${d.key}` });
    label.title = d.title;
    inputs.set(d.key, label.querySelector('input')!);
    box.append(label);
  }
  byId('heat-legend').append(...HEAT_LEGEND.map((l) => el('div', {}, el('i', { style: `background:${l.css}` }), l.label)));
  return () => {
    for (const [k, input] of inputs) input.checked = app.viewer.display[k];
    byId('heat-legend').hidden = !app.viewer.display.heatmap;
  };
}

// ------------------------------------------------------------------------ keyboard, drop

function bindKeyboard(app: App): void {
  window.addEventListener('keydown', (e) => {
    const target = e.target as HTMLElement;
    if (target instanceof HTMLInputElement && target.type !== 'range' && target.type !== 'checkbox') return;
    const mod = e.ctrlKey || e.metaKey;
    if (mod && e.key.toLowerCase() === 'z') {
      e.preventDefault();
      if (e.shiftKey) app.redo();
      else app.undo();
    } else if (mod && e.key.toLowerCase() === 'y') {
      e.preventDefault();
      app.redo();
    } else if (!mod && !e.altKey) {
      const t = TOOLS.find((x) => x.key.toLowerCase() === e.key.toLowerCase());
      if (t) app.setTool(t.name);
      else if (e.key === 'Escape') app.clearError();
    }
  });
}

function bindDrop(app: App): void {
  const view = app.viewer.container;
  const overlay = byId('drop-overlay');
  let depth = 0;
  const hasFiles = (e: DragEvent) => [...(e.dataTransfer?.types ?? [])].includes('Files');
  window.addEventListener('dragenter', (e) => {
    if (!hasFiles(e)) return;
    depth++;
    overlay.hidden = false;
  });
  window.addEventListener('dragleave', () => {
    depth = Math.max(0, depth - 1);
    if (depth === 0) overlay.hidden = true;
  });
  window.addEventListener('dragover', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    for (const z of overlay.querySelectorAll('.drop-zone')) z.classList.toggle('over', z.contains(e.target as Node));
  });
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    overlay.hidden = true;
    const files = [...(e.dataTransfer?.files ?? [])];
    if (!files.length) return;
    const zone = (e.target as HTMLElement).closest?.('[data-drop]')?.getAttribute('data-drop');
    void dropped(app, files, zone ?? null);
  });
  view.addEventListener('contextmenu', (e) => e.preventDefault());
}

/** Files dropped on a zone (body/garment) or anywhere (guessed: a project, a rigged glTF…). */
export async function dropped(app: App, files: File[], zone: string | null): Promise<void> {
  const project = await projectFiles(files);
  if (project) return loadProject(app, project);
  if (zone === 'garment') return loadGarment(app, files);
  if (zone === 'body' || files.length > 1 || files.some((f) => /\.json$/i.test(f.name))) return loadBody(app, files);
  // A mesh dropped outside the zones is taken as a garment.
  return loadGarment(app, files);
}

// ------------------------------------------------------------------------ refresh

function refresh(app: App): void {
  for (const t of TOOLS) byId(`tool-${t.name}`).setAttribute('aria-checked', String(app.tool === t.name));
  byId('tool-hint').textContent = TOOLS.find((t) => t.name === app.tool)!.hint;
  const undo = byId<HTMLButtonElement>('undo'), redo = byId<HTMLButtonElement>('redo');
  const undoLabel = app.drape.canUndo ? 'Drape' : app.history.undoLabel;
  undo.disabled = !undoLabel;
  const redoLabel = app.drape.canRedo ? 'Drape' : app.history.redoLabel;
  redo.disabled = !redoLabel;
  undo.title = undoLabel ? `Undo: ${undoLabel} (Ctrl+Z)` : 'Nothing to undo';
  redo.title = redoLabel ? `Redo: ${redoLabel} (Ctrl+Shift+Z)` : 'Nothing to redo';
  const ready = !!app.work.body && !!app.work.garment;
  byId<HTMLButtonElement>('fit').disabled = !ready || app.runner.busy;
  byId<HTMLButtonElement>('cancel').disabled = !app.runner.busy && !app.drape.running;
  byId<HTMLButtonElement>('drape').disabled = !app.lastFit || app.runner.busy || app.drape.running;
  byId<HTMLButtonElement>('export-glb').disabled = !app.lastFit;
  byId<HTMLButtonElement>('export-obj').disabled = !app.lastFit;
  refreshRigTest(app);
  byId<HTMLButtonElement>('save-project').disabled = !ready;
  const select = byId<HTMLSelectElement>('demo-body');
  if (select.options.length) select.value = app.work.body?.demoId ?? '';
  const { body, garment } = app.work;
  // Not toLocaleString: its first call loads ICU data, 20-200 ms of main thread.
  const n = (x: number) => String(x).replace(/\B(?=(\d{3})+$)/g, ',');
  byId('inputs-info').replaceChildren(
    el('div', {}, `Body: ${body ? `${body.name} — ${n(body.mesh.positions.length / 3)} vertices, ${body.skeleton.names.length} joints` : 'none'}`),
    el('div', {}, `Garment: ${garment ? `${garment.name} — ${n(garment.mesh.positions.length / 3)} vertices` : 'none'}`),
    ...[...app.notes.body, ...app.notes.garment].map((note) => el('div', { class: 'note' }, `Note: ${note}`)),
  );
  byId('status-detail').textContent = app.tool === 'skeleton' ? `${app.shownJoints.length} joints shown (fingers, face and far joints hidden)` : '';
}

// "Try the rig": shown for a rigged body with a fit; its joints (those with bones below them,
// upper arms and thighs first) listed once per body.
let rigBody: unknown = null;
function refreshRigTest(app: App): void {
  const body = app.work.body;
  byId('rig-test').hidden = !(body?.skin && app.lastFit);
  const select = byId<HTMLSelectElement>('rig-joint'), angle = byId<HTMLInputElement>('rig-angle');
  if (app.rigAngle === 0) angle.value = '0';
  if (!body?.skin || rigBody === body) return;
  rigBody = body;
  const s = body.skeleton;
  const parents = new Set(Array.from(s.parents));
  const joints = s.names.map((name, i) => ({ name, i })).filter((j) => parents.has(j.i));
  const limb = (name: string) => (/upper_?arm|upper_?leg|up_?leg|thigh/i.test(name) ? 0 : 1);
  joints.sort((a, b) => limb(a.name) - limb(b.name) || a.i - b.i);
  select.replaceChildren(...joints.map((j) => el('option', { value: String(j.i) }, j.name)));
}
