// The three.js side of <garment-fit-view>: a body, a fitted garment (with its file's materials and
// textures when it has them: GarmentLook), two lights that follow the camera, and an orbit camera. It draws only when something changed (a shop page may hold
// several views, and an idle one should cost nothing).
import {
  BufferAttribute, BufferGeometry, Color, DirectionalLight, DoubleSide, HemisphereLight, Mesh,
  MeshStandardMaterial, PerspectiveCamera, Scene, Sphere, WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { GarmentLook } from '../viewer/garment_look';

export const DEFAULT_GARMENT_COLOR = '#3567d4';
const SKIN_COLOR = '#d9ae92';
const FIELD_OF_VIEW_DEG = 32;

export interface SceneMesh {
  positions: Float64Array;
  indices: Uint32Array;
}

export class FitScene {
  readonly renderer: WebGLRenderer;
  private readonly scene = new Scene();
  private readonly camera = new PerspectiveCamera(FIELD_OF_VIEW_DEG, 1, 0.01, 50);
  private readonly controls: OrbitControls;
  private readonly body = new Mesh(new BufferGeometry(), new MeshStandardMaterial({
    color: SKIN_COLOR, roughness: 0.8,
    // Pushed back a little, so that skin does not flicker through cloth lying on it.
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  }));
  // Double-sided: the inside of an open garment shows at the neckline and hem.
  private readonly garment = new Mesh(new BufferGeometry(), new MeshStandardMaterial({ color: DEFAULT_GARMENT_COLOR, roughness: 0.7, side: DoubleSide }));
  /** The garment's own look, drawn instead of the plain garment once a fit is shown. */
  private look: GarmentLook | null = null;
  private garmentColor = DEFAULT_GARMENT_COLOR;
  private readonly resizeObserver: ResizeObserver;
  private frame = 0;
  private framedBody: Float64Array | null = null;

  constructor(private readonly container: HTMLElement) {
    this.renderer = new WebGLRenderer({ antialias: true, alpha: true });
    this.renderer.setPixelRatio(Math.min(globalThis.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);
    this.scene.add(new HemisphereLight('#ffffff', '#8c8478', 1.5));
    const key = new DirectionalLight('#ffffff', 1.7);
    key.position.set(1, 2, 3);
    const back = new DirectionalLight('#ffffff', 0.5);
    back.position.set(-2, 1, -2);
    this.camera.add(key, back);
    this.scene.add(this.camera, this.body, this.garment);
    this.body.visible = this.garment.visible = false;

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  /** A CSS colour, or null / 'transparent' to let the page show through. */
  setBackground(css: string | null): void {
    if (!css || css.trim() === 'transparent') this.renderer.setClearColor(0x000000, 0);
    else this.renderer.setClearColor(new Color(css), 1);
    this.requestRender();
  }

  /** The colour of an untextured garment (a textured one keeps its file's look). */
  setGarmentColor(css: string | null): void {
    this.garmentColor = css || DEFAULT_GARMENT_COLOR;
    this.garment.material.color.set(this.garmentColor);
    this.look?.setUntexturedColor(this.garmentColor);
    this.requestRender();
  }

  /** Loads a garment's look (the GLB writeGarmentGlb wrote, and its maps): see GarmentLook. */
  loadLook(glb: Uint8Array, maps: Parameters<typeof GarmentLook.load>[1], fitMesh: SceneMesh): Promise<GarmentLook> {
    return GarmentLook.load(glb, maps, { fitMesh, untexturedColor: this.garmentColor });
  }

  /**
   * Shows the fit; the camera frames the body when the body is a new one. With `look` (loaded
   * by loadLook for this garment's fit mesh) the garment is drawn with its file's materials.
   */
  show(body: SceneMesh, garment: SceneMesh, look: GarmentLook | null = null, metresPerUnit = 1): void {
    setGeometry(this.body, body);
    setGeometry(this.garment, garment);
    if (look !== this.look) {
      if (this.look) {
        this.scene.remove(this.look.root);
        this.look.dispose();
      }
      this.look = look;
      if (look) this.scene.add(look.root);
    }
    if (look && look.fitVertices <= garment.positions.length / 3) {
      look.setUntexturedColor(this.garmentColor);
      look.setUnitScale(metresPerUnit);
      look.setPositions(garment.positions);
      look.root.visible = true;
      this.garment.visible = false;
    } else if (look) look.root.visible = false;
    if (!sameValues(this.framedBody, body.positions)) {
      this.frameBody();
      this.framedBody = body.positions;
    }
    this.requestRender();
  }

  /** Hides the garment (e.g. while a new fit of another garment is on its way). */
  clearGarment(): void {
    this.garment.visible = false;
    if (this.look) this.look.root.visible = false;
    this.requestRender();
  }

  dispose(): void {
    cancelAnimationFrame(this.frame);
    this.resizeObserver.disconnect();
    this.controls.dispose();
    for (const m of [this.body, this.garment]) {
      m.geometry.dispose();
      m.material.dispose();
    }
    this.look?.dispose();
    this.look = null;
    this.renderer.dispose();
    this.renderer.domElement.remove();
  }

  private frameBody(): void {
    const geometry = this.body.geometry;
    geometry.computeBoundingSphere();
    const sphere = geometry.boundingSphere ?? new Sphere();
    const distance = sphere.radius / Math.sin((FIELD_OF_VIEW_DEG * Math.PI) / 360);
    // From the front (+Z, where the body faces), slightly above.
    this.camera.position.set(sphere.center.x, sphere.center.y + 0.15 * sphere.radius, sphere.center.z + distance);
    this.camera.near = distance / 100;
    this.camera.far = distance * 10;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(sphere.center);
    this.controls.minDistance = sphere.radius * 0.5;
    this.controls.maxDistance = distance * 3;
    this.controls.update();
  }

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  private requestRender(): void {
    if (this.frame) return;
    this.frame = requestAnimationFrame(() => {
      this.frame = 0;
      this.renderer.render(this.scene, this.camera);
    });
  }
}

function setGeometry(mesh: Mesh, m: SceneMesh): void {
  mesh.geometry.dispose();
  const g = new BufferGeometry();
  g.setAttribute('position', new BufferAttribute(Float32Array.from(m.positions), 3));
  g.setIndex(new BufferAttribute(m.indices, 1));
  g.computeVertexNormals();
  mesh.geometry = g;
  mesh.visible = true;
}

function sameValues(a: Float64Array | null, b: Float64Array): boolean {
  if (!a || a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}
