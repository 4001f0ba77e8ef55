// The 3D view: body, input garment (ghost), fitted garment (with its file's materials and
// textures, plain, or as a heat map), skeletons and tool overlays, one orbit camera. Renders on
// demand (requestRender), never in a loop.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { vertexNormals } from '../io/normals';
import type { MeshData } from '../io/types';
import { GarmentLook, type GarmentPrimitiveMap } from './garment_look';
import { heatColors, regionColors } from './heatmap';
import { SkeletonView } from './skeleton_view';

export interface DisplayOptions {
  body: boolean;
  garment: boolean;
  /** The garment as it came in, before the fit (a faint ghost). */
  original: boolean;
  skeletons: boolean;
  wireframe: boolean;
  /** The fit's heat map on the garment instead of its own look. */
  heatmap: boolean;
  /** Loading regions as colours on the body. */
  regions: boolean;
}

export const GARMENT_COLOR = 0x2f6fd6;
const SKIN_COLOR = 0xd9b59a;

/** The garment as the file has it: GLB bytes (writeGarmentGlb) and its primitives' maps. */
export interface GarmentLookSource {
  glb: Uint8Array;
  maps: GarmentPrimitiveMap[];
  /** The fit mesh the maps refer to (the garment's document's). */
  fitMesh: MeshData;
  /** Metres per unit of the file (1 unless the garment was converted to metres). */
  unitScale: number;
}

export interface PixelStats {
  width: number;
  height: number;
  /** Cloth: garment blue, or the demo fabric's blue, green and teal. */
  garment: number;
  skin: number;
  other: number;
}

export class Viewer extends THREE.EventDispatcher<{ render: object }> {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
  readonly controls: OrbitControls;
  readonly body: THREE.Mesh<THREE.BufferGeometry, THREE.MeshStandardMaterial>;
  readonly garment: THREE.Mesh<THREE.BufferGeometry, THREE.MeshStandardMaterial>;
  readonly original: THREE.Mesh<THREE.BufferGeometry, THREE.MeshBasicMaterial>;
  readonly bodySkeleton = new SkeletonView({ boneColor: 0x606070, handles: false });
  readonly garmentSkeleton = new SkeletonView({ boneColor: 0xff8a00, handles: true });
  /** Tool overlays (girth planes and curves, brush cursor). */
  readonly overlay = new THREE.Group();
  display: DisplayOptions = { body: true, garment: true, original: false, skeletons: false, wireframe: false, heatmap: false, regions: false };
  renders = 0;
  /** The last frames drawn: when (performance.now()) and how long render() took (ms). */
  readonly frames: { start: number; duration: number }[] = [];
  /**
   * True when WebGL draws in software (SwiftShader, llvmpipe): a frame then blocks the main
   * thread for tens of ms (the canvas is read back when the page composites), like a fit stage.
   */
  readonly softwareFrames: boolean;
  private scheduled = 0;
  private readonly scratchSize = new THREE.Vector2();
  private hasHeat = false;
  private readonly resizeObserver: ResizeObserver;
  private readonly holds = new Set<object>();
  private heldFrame = false;
  private readonly releaseOnInput = () => this.releaseFrames();
  /** Warm-up draws for the next frame (see precompile). */
  private warming: THREE.Object3D | null = null;
  /** The garment's own look (its file's materials), moved with each result; null: plain. */
  private look: GarmentLook | null = null;
  private lookSource: GarmentLookSource | null = null;

  constructor(readonly container: HTMLElement) {
    super();
    const { renderer, software } = createRenderer();
    this.renderer = renderer;
    this.softwareFrames = software;
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.domElement.className = 'view-canvas';
    container.appendChild(this.renderer.domElement);
    this.scene.background = new THREE.Color(0xeef0f3);

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8070, 1.4));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(1.5, 3, 2.5);
    const rim = new THREE.DirectionalLight(0xffffff, 0.6);
    rim.position.set(-2, 1.5, -2);
    // Lights follow the camera so that the side being looked at is always lit.
    this.camera.add(key, rim);
    this.scene.add(this.camera);

    const floor = new THREE.Mesh(new THREE.CircleGeometry(0.8, 48), new THREE.MeshBasicMaterial({ color: 0xdfe2e7 }));
    floor.rotation.x = -Math.PI / 2;
    floor.position.y = -0.001;
    this.scene.add(floor);

    this.body = new THREE.Mesh(new THREE.BufferGeometry(), new THREE.MeshStandardMaterial({ color: SKIN_COLOR, roughness: 0.75 }));
    this.garment = new THREE.Mesh(
      new THREE.BufferGeometry(),
      new THREE.MeshStandardMaterial({ color: GARMENT_COLOR, roughness: 0.85, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -1 }),
    );
    this.original = new THREE.Mesh(
      new THREE.BufferGeometry(),
      new THREE.MeshBasicMaterial({ color: 0x9a4fd6, wireframe: true, transparent: true, opacity: 0.14, depthWrite: false }),
    );
    this.scene.add(this.body, this.garment, this.original, this.bodySkeleton, this.garmentSkeleton, this.overlay);
    this.garmentSkeleton.visible = false; // shown by the skeleton tool

    this.camera.position.set(0, 1.2, 3.6);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 1.0, 0);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => this.requestRender());
    this.controls.update();

    this.precompile(floor.material);
    // Input ends any wait for a result (deferFrames): what the user does shows at once.
    window.addEventListener('pointerdown', this.releaseOnInput, { capture: true, passive: true });
    window.addEventListener('keydown', this.releaseOnInput, { capture: true, passive: true });
    this.renderer.domElement.addEventListener('pointermove', this.releaseOnInput, { passive: true });
    this.renderer.domElement.addEventListener('wheel', this.releaseOnInput, { passive: true });
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  // Compiles the shader variants the first frames need (the floor; lit body and garment, with
  // and without vertex colours; the ghost) while the inputs load, in that order, one per task:
  // three builds each program's source on the main thread (~15 ms), and with
  // KHR_parallel_shader_compile the compile itself does not block it. A software renderer
  // (SwiftShader) also builds a pipeline at the first draw with a program, 50-250 ms each on
  // the main thread (the canvas is read back when the page composites): so once compiled, the
  // body and garment variants are drawn on triangles that cover no pixel, in a frame while
  // the demo loads, and not in the first frame with the inputs (on the way to the first fit)
  // or the one with the fit's heat map. (Drawn into an off-screen target, they did not count:
  // the canvas has its own pipelines.)
  private precompile(floor: THREE.Material): void {
    const tri = new THREE.BufferGeometry();
    tri.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
    tri.setAttribute('normal', new THREE.BufferAttribute(new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1]), 3));
    tri.setAttribute('color', new THREE.BufferAttribute(new Float32Array(9), 3));
    tri.setIndex(new THREE.BufferAttribute(new Uint32Array([0, 1, 2]), 1));
    const variant = (m: THREE.MeshStandardMaterial, vertexColors: boolean) => {
      const c = m.clone();
      c.vertexColors = vertexColors;
      const mesh = new THREE.Mesh(tri, c);
      mesh.frustumCulled = false;
      return mesh;
    };
    // The clones stay alive: disposing them would release the programs compiled for them.
    const lit = [variant(this.body.material, false), variant(this.garment.material, false), variant(this.garment.material, true), variant(this.body.material, true)];
    const meshes = [new THREE.Mesh(tri, floor), ...lit, new THREE.Mesh(tri, this.original.material)];
    void (async () => {
      const compiled: Promise<unknown>[] = [];
      for (const m of meshes) {
        // Lights come from the scene (targetScene), so the programs match the real ones.
        compiled.push(this.renderer.compileAsync(m, this.camera, this.scene).catch(() => undefined));
        await new Promise((resolve) => setTimeout(resolve, 0));
      }
      await Promise.all(compiled);
      const warm = new THREE.Group().add(...lit);
      this.scene.add(warm);
      this.warming = warm;
      this.requestRender();
    })();
  }

  setBody(mesh: MeshData): void {
    replaceGeometry(this.body, meshGeometry(mesh));
    this.applyDisplay();
  }

  /** The body's vertices moved (same mesh, e.g. turned by its rig): updated in place. */
  setBodyPositions(positions: ArrayLike<number>): void {
    const g = this.body.geometry;
    const attr = g.getAttribute('position') as THREE.BufferAttribute | undefined;
    if (!attr || attr.count * 3 !== positions.length) return;
    (attr.array as Float32Array).set(positions);
    attr.needsUpdate = true;
    g.computeVertexNormals();
    g.computeBoundingSphere();
    this.requestRender();
  }

  /** The input garment: shown as the ghost, and as the garment until a fit arrives. */
  setGarment(mesh: MeshData): void {
    const g = meshGeometry(mesh);
    replaceGeometry(this.original, g);
    replaceGeometry(this.garment, g.clone());
    this.hasHeat = false;
    this.syncLook();
    this.applyDisplay();
  }

  /**
   * The garment's look: `source` (the GLB the export writes, and its maps to the garment's
   * vertices) is loaded once, then follows every result in place; null draws the garment
   * plain. The same source again keeps what is loaded. Resolves once it is shown.
   */
  async setGarmentLook(source: GarmentLookSource | null): Promise<void> {
    if (source === this.lookSource) return;
    this.lookSource = source;
    this.dropLook();
    if (source) {
      const look = await GarmentLook.load(source.glb, source.maps, {
        fitMesh: source.fitMesh,
        untexturedColor: GARMENT_COLOR,
        unitScale: source.unitScale,
        configure: (m) => {
          m.polygonOffset = true;
          m.polygonOffsetFactor = -1;
          m.polygonOffsetUnits = -1;
        },
      });
      if (this.lookSource !== source) {
        look.dispose();
        return;
      }
      // Its programs compile before it is first drawn (see precompile).
      await this.renderer.compileAsync(look.root, this.camera, this.scene).catch(() => undefined);
      if (this.lookSource !== source) {
        look.dispose();
        return;
      }
      this.look = look;
      this.scene.add(look.root);
      this.syncLook();
    }
    this.applyDisplay();
  }

  /** Whether the garment is drawn with its own look (loaded, and not replaced by the heat map or wireframe). */
  get showsLook(): boolean {
    return !!this.look && this.look.root.visible;
  }

  /** The look's primitives as drawn (world space), or null without a look: for tests. */
  lookPositions(): ReturnType<GarmentLook['worldPositions']> | null {
    return this.look?.worldPositions() ?? null;
  }

  /** Whether the fitted garment is on screen, plain or with its look. */
  get garmentShown(): boolean {
    return this.garment.visible || this.showsLook;
  }

  /** Whether the garment's look has a base-colour texture. */
  get lookTextured(): boolean {
    return !!this.look?.textured;
  }

  private dropLook(): void {
    if (!this.look) return;
    this.scene.remove(this.look.root);
    this.look.dispose();
    this.look = null;
  }

  // The look's primitives follow the plain garment's positions (the fit mesh).
  private syncLook(): void {
    if (!this.look) return;
    const p = this.garment.geometry.getAttribute('position') as THREE.BufferAttribute | undefined;
    // A garment mesh other than the look's (a new garment whose look is on its way): left alone.
    if (p && p.count * 3 === this.lookSource!.fitMesh.positions.length) this.look.setPositions(p.array);
  }

  /**
   * A fitted result: positions in the garment's vertex order, their unit normals (null:
   * computed here), signed distances for the heat map. Updates the geometry in place.
   */
  setResult(positions: Float64Array, normals: Float32Array | null, distance: Float32Array | null, cap_m: number): void {
    const g = this.garment.geometry;
    const attr = g.getAttribute('position') as THREE.BufferAttribute | undefined;
    if (!attr || attr.count * 3 !== positions.length) return;
    (attr.array as Float32Array).set(positions);
    attr.needsUpdate = true;
    const n = g.getAttribute('normal') as THREE.BufferAttribute | undefined;
    if (normals && n && normals.length === positions.length) {
      (n.array as Float32Array).set(normals);
      n.needsUpdate = true;
    } else {
      g.computeVertexNormals();
    }
    g.computeBoundingSphere();
    g.computeBoundingBox();
    this.syncLook();
    if (distance) {
      // In place when the garment is the same: no new GPU buffer per edit.
      const colors = g.getAttribute('color') as THREE.BufferAttribute | undefined;
      if (colors && colors.count === attr.count) {
        heatColors(distance, cap_m, colors.array as Float32Array<ArrayBuffer>);
        colors.needsUpdate = true;
      } else {
        g.setAttribute('color', new THREE.BufferAttribute(heatColors(distance, cap_m), 3));
      }
      this.hasHeat = true;
    }
    this.applyDisplay();
  }

  /** Garment vertex positions as shown (the fitted result once there is one). */
  garmentPositions(): Float32Array | null {
    const a = this.garment.geometry.getAttribute('position') as THREE.BufferAttribute | undefined;
    return a ? (a.array as Float32Array) : null;
  }

  setRegionValues(t: ArrayLike<number> | null): void {
    const g = this.body.geometry;
    if (t && g.getAttribute('position')?.count === t.length) {
      const existing = g.getAttribute('color') as THREE.BufferAttribute | undefined;
      if (existing && existing.count === t.length) {
        regionColors(t, existing.array as Float32Array<ArrayBuffer>);
        existing.needsUpdate = true;
      } else {
        g.setAttribute('color', new THREE.BufferAttribute(regionColors(t), 3));
      }
    }
    // Hidden region colours change nothing on screen: no frame.
    if (this.display.regions) this.applyDisplay();
  }

  setDisplay(d: Partial<DisplayOptions>): void {
    this.display = { ...this.display, ...d };
    this.applyDisplay();
  }

  /** Points the camera at a box (the body), from the front, a little above. */
  frame(box: THREE.Box3): void {
    if (box.isEmpty()) return;
    const c = box.getCenter(new THREE.Vector3()), size = box.getSize(new THREE.Vector3());
    const h = Math.max(size.y, size.x, 0.3);
    const dist = (0.62 * h) / Math.tan(THREE.MathUtils.degToRad(this.camera.fov / 2));
    this.controls.target.copy(c);
    this.camera.position.set(c.x + 0.15 * dist, c.y + 0.08 * h, c.z + dist);
    this.camera.near = dist / 100;
    this.camera.far = dist * 20;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.requestRender();
  }

  /** Turns the camera to look down at `point` from `elevation_deg` above, keeping its distance and heading. */
  lookFromAbove(point: [number, number, number], elevation_deg = 40): void {
    const dist = this.camera.position.distanceTo(this.controls.target);
    const heading = Math.atan2(this.camera.position.x - this.controls.target.x, this.camera.position.z - this.controls.target.z);
    const e = THREE.MathUtils.degToRad(elevation_deg);
    this.controls.target.fromArray(point);
    this.camera.position.set(
      point[0] + dist * Math.cos(e) * Math.sin(heading),
      point[1] + dist * Math.sin(e),
      point[2] + dist * Math.cos(e) * Math.cos(heading),
    );
    this.controls.update();
    this.requestRender();
  }

  /** Unit direction the camera looks along (from the eye into the scene). */
  viewDirection(target = new THREE.Vector3()): THREE.Vector3 {
    return this.camera.getWorldDirection(target);
  }

  /** Normalized device coordinates of a pointer event, written into `target`. */
  pointerNdc(e: { clientX: number; clientY: number }, target: THREE.Vector2): THREE.Vector2 {
    const r = this.renderer.domElement.getBoundingClientRect();
    return target.set(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  }

  requestRender(): void {
    if (this.holds.size) {
      this.heldFrame = true;
      return;
    }
    if (this.scheduled) return;
    this.scheduled = requestAnimationFrame(() => {
      this.scheduled = 0;
      if (this.holds.size) this.heldFrame = true;
      else this.render();
    });
  }

  /**
   * Where frames are drawn in software, frames asked for while `work` runs (a fit) wait for it,
   * at most `max_ms` (about a slow edit's fit), and are drawn once with its result: each would
   * block the main thread as long as a fit stage. Pointer, wheel or key input ends the wait at
   * once. No-op on a GPU.
   */
  deferFrames(work: Promise<unknown>, max_ms = 1000): void {
    if (!this.softwareFrames) return;
    const hold = {};
    this.holds.add(hold);
    const release = () => {
      clearTimeout(timer);
      if (this.holds.delete(hold) && !this.holds.size) this.drawHeld();
    };
    const timer = setTimeout(release, max_ms);
    work.then(release, release);
  }

  /** Ends every wait of deferFrames; a frame asked for meanwhile is drawn. */
  releaseFrames(): void {
    if (!this.holds.size) return;
    this.holds.clear();
    this.drawHeld();
  }

  private drawHeld(): void {
    if (!this.heldFrame) return;
    this.heldFrame = false;
    this.requestRender();
  }

  /** Resolves in the task after the pending frame (at once when none is pending). */
  afterFrame(): Promise<void> {
    if (!this.scheduled && !this.heldFrame) return Promise.resolve();
    return new Promise((resolve) => {
      const done = () => {
        this.removeEventListener('render', done);
        setTimeout(resolve, 0);
      };
      this.addEventListener('render', done);
    });
  }

  render(): void {
    const t0 = performance.now();
    this.renderer.render(this.scene, this.camera);
    if (this.warming) {
      this.scene.remove(this.warming);
      this.warming = null;
    }
    this.renders++;
    this.frames.push({ start: t0, duration: performance.now() - t0 });
    if (this.frames.length > 500) this.frames.splice(0, 100);
    this.dispatchEvent({ type: 'render' });
  }

  /** Renders now and classifies the canvas pixels (garment blue, skin, other): for tests. */
  pixelStats(): PixelStats {
    this.render();
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let garment = 0, skin = 0, other = 0;
    for (let i = 0; i < px.length; i += 4) {
      const r = px[i], g = px[i + 1], b = px[i + 2];
      if ((b > r + 40 && b > g + 15) || (g > r + 40 && g > b + 15) || (b > r + 40 && g > r + 40)) garment++;
      else if (r > b + 30 && r > g + 5) skin++;
      else other++;
    }
    return { width: w, height: h, garment, skin, other };
  }

  dispose(): void {
    window.removeEventListener('pointerdown', this.releaseOnInput, { capture: true });
    window.removeEventListener('keydown', this.releaseOnInput, { capture: true });
    this.resizeObserver.disconnect();
    this.controls.dispose();
    this.dropLook();
    this.renderer.dispose();
  }

  private applyDisplay(): void {
    const d = this.display;
    this.body.visible = d.body && hasPositions(this.body);
    const heat = d.heatmap && this.hasHeat;
    const look = !!this.look && d.garment && !heat && !d.wireframe && hasPositions(this.garment);
    if (this.look) this.look.root.visible = look;
    this.garment.visible = d.garment && hasPositions(this.garment) && !look;
    this.original.visible = d.original && hasPositions(this.original);
    this.bodySkeleton.visible = d.skeletons;
    const bodyColors = d.regions && !!this.body.geometry.getAttribute('color');
    setVertexColors(this.body.material, bodyColors, SKIN_COLOR);
    setVertexColors(this.garment.material, d.heatmap && this.hasHeat, GARMENT_COLOR);
    this.body.material.wireframe = d.wireframe;
    this.garment.material.wireframe = d.wireframe;
    this.requestRender();
  }

  private resize(): void {
    const w = Math.max(this.container.clientWidth, 1), h = Math.max(this.container.clientHeight, 1);
    const size = this.renderer.getSize(this.scratchSize);
    if (size.x === w && size.y === h) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }
}

// Antialiasing is cheap on a GPU but costs a software renderer (SwiftShader, as in headless
// test browsers) several times the frame: there it is left off.
function createRenderer(): { renderer: THREE.WebGLRenderer; software: boolean } {
  const r = new THREE.WebGLRenderer({ antialias: true });
  const gl = r.getContext();
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : '';
  if (!/swiftshader|llvmpipe|software/i.test(name)) return { renderer: r, software: false };
  r.dispose();
  r.forceContextLoss();
  return { renderer: new THREE.WebGLRenderer({ antialias: false }), software: true };
}

function setVertexColors(m: THREE.MeshStandardMaterial, on: boolean, base: number): void {
  if (m.vertexColors !== on) {
    m.vertexColors = on;
    m.needsUpdate = true;
  }
  m.color.set(on ? 0xffffff : base);
}

function hasPositions(m: THREE.Mesh): boolean {
  return (m.geometry.getAttribute('position')?.count ?? 0) > 0;
}

export function meshGeometry(mesh: MeshData): THREE.BufferGeometry {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(mesh.positions), 3));
  // io's typed loop: a few times faster than three's computeVertexNormals on a 26k-face body.
  g.setAttribute('normal', new THREE.BufferAttribute(vertexNormals(mesh), 3));
  g.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
  g.computeBoundingBox();
  g.computeBoundingSphere();
  return g;
}

function replaceGeometry(m: THREE.Mesh, g: THREE.BufferGeometry): void {
  m.geometry.dispose();
  m.geometry = g;
}
