/** The 3D stage: renderer, camera with OrbitControls, soft lights and a floor grid (units: cm). */
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { FramePacer } from "./framePacing";
import { ResolutionGovernor } from "./resolution";

/** A round soft shadow on the floor (a radial gradient texture), for when there is no shadow map. */
function contactShadow(): THREE.Mesh {
  const size = 128;
  const canvas = document.createElement("canvas");
  canvas.width = canvas.height = size;
  const g = canvas.getContext("2d");
  if (g) {
    const grad = g.createRadialGradient(size / 2, size / 2, 0, size / 2, size / 2, size / 2);
    grad.addColorStop(0, "rgba(40, 48, 60, 0.35)");
    grad.addColorStop(1, "rgba(40, 48, 60, 0)");
    g.fillStyle = grad;
    g.fillRect(0, 0, size, size);
  }
  const mesh = new THREE.Mesh(
    new THREE.PlaneGeometry(110, 80),
    new THREE.MeshBasicMaterial({ map: new THREE.CanvasTexture(canvas), transparent: true, depthWrite: false }),
  );
  mesh.rotation.x = -Math.PI / 2;
  return mesh;
}

/** Camera framings: where it looks (height above the floor) and from where, relative to the body. */
export const VIEWS = {
  /** The whole body, from a little to the character's left. */
  body: { lookY: 92, offset: [130, 48, 400] },
  /** Chest up, nearly frontal and closer, so hands and fingers read (framing.fitBox uses its direction). */
  gesture: { lookY: 128, offset: [55, 12, 190] },
  /** Kiosk: the whole body standing higher in the picture, clear of the big button below. */
  kiosk: { lookY: 62, offset: [110, 40, 470] },
} as const;
export type ViewName = keyof typeof VIEWS;

export type Quality = "high" | "low";

/** True for the renderer string of a CPU rasteriser (SwiftShader, llvmpipe, ...). */
export function isSoftwareRenderer(renderer: string): boolean {
  return /swiftshader|llvmpipe|softpipe|software|microsoft basic render/i.test(renderer);
}

/**
 * Rendering quality: `?quality=high|low` in the URL, else "low" on a software WebGL renderer,
 * where the shadow pass and MSAA cost most of the frame and the frame rate is what keeps
 * motion and speech visibly together.
 */
export function renderQuality(search: string, probe: () => string = probeRenderer): Quality {
  const asked = new URLSearchParams(search).get("quality");
  if (asked === "high" || asked === "low") return asked;
  return isSoftwareRenderer(probe()) ? "low" : "high";
}

function probeRenderer(): string {
  const gl = document.createElement("canvas").getContext("webgl2") ?? document.createElement("canvas").getContext("webgl");
  if (!gl) return "";
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? "");
  gl.getExtension("WEBGL_lose_context")?.loseContext();
  return name;
}

export class Stage {
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.PerspectiveCamera(40, 1, 1, 10000);
  readonly renderer: THREE.WebGLRenderer;
  readonly controls: OrbitControls;
  /** Where the camera looks at the body (hips height above the root). */
  private readonly lookHeight = 20;
  private readonly followed = new THREE.Vector3();
  private readonly keyLight: THREE.DirectionalLight;
  private readonly maxPixelRatio: number;
  private readonly governor: ResolutionGovernor | null;
  private blob: THREE.Mesh | null = null;
  private readonly pacer: FramePacer;

  /** "low" on software WebGL: no MSAA, no shadow pass, one pixel per CSS pixel (see renderQuality). */
  readonly quality: Quality;

  constructor(
    private readonly container: HTMLElement,
    quality: Quality = renderQuality(location.search),
  ) {
    this.quality = quality;
    const high = quality === "high";
    this.renderer = new THREE.WebGLRenderer({ antialias: high });
    this.maxPixelRatio = high ? Math.min(window.devicePixelRatio, 2) : 1;
    this.renderer.setPixelRatio(this.maxPixelRatio);
    // Software rendering is fill-bound: trade pixels for frames (see resolution.ts).
    this.governor = high ? null : new ResolutionGovernor({ min: 0.5, max: this.maxPixelRatio });
    this.renderer.shadowMap.enabled = high;
    this.renderer.shadowMap.type = THREE.PCFShadowMap;
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.toneMapping = THREE.ACESFilmicToneMapping;
    container.appendChild(this.renderer.domElement);
    this.pacer = new FramePacer(this.renderer.getContext());

    this.scene.background = new THREE.Color(0xeef1f5);
    this.scene.fog = new THREE.Fog(0xeef1f5, 900, 2600);

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8f99, 1.6));
    const key = new THREE.DirectionalLight(0xffffff, 2.2);
    key.position.set(180, 400, 260);
    key.castShadow = true;
    key.shadow.mapSize.set(1024, 1024);
    const cam = key.shadow.camera;
    cam.left = -150;
    cam.right = 150;
    cam.top = 220;
    cam.bottom = -80;
    cam.near = 10;
    cam.far = 1200;
    key.shadow.bias = -0.0005;
    this.keyLight = key;
    this.scene.add(key, key.target);
    const fill = new THREE.DirectionalLight(0xdde6ff, 0.6);
    fill.position.set(-300, 200, -200);
    this.scene.add(fill);

    const floor = new THREE.Mesh(
      new THREE.PlaneGeometry(4000, 4000),
      new THREE.MeshStandardMaterial({ color: 0xe2e6ec, roughness: 1 }),
    );
    floor.rotation.x = -Math.PI / 2;
    floor.receiveShadow = true;
    this.scene.add(floor);
    if (!high) {
      // Without the shadow pass, a soft contact shadow keeps the body on the floor.
      this.blob = contactShadow();
      this.scene.add(this.blob);
    }
    const grid = new THREE.GridHelper(2000, 40, 0x9aa3ae, 0xc5cbd3);
    grid.position.y = 0.05;
    this.scene.add(grid);

    // The character faces +Z: start in front of it, a little to its left.
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.controls.minDistance = 40;
    this.controls.maxDistance = 2000;
    // A drag or wheel that moved the camera counts as the user placing it; a plain click doesn't.
    const before = { position: new THREE.Vector3(), target: new THREE.Vector3() };
    this.controls.addEventListener("start", () => {
      before.position.copy(this.camera.position);
      before.target.copy(this.controls.target);
    });
    this.controls.addEventListener("end", () => {
      if (before.position.distanceTo(this.camera.position) + before.target.distanceTo(this.controls.target) > 0.01) this.userMoved = true;
    });
    this.frame("body");

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  /** True once the user has orbited or zoomed since the last `frame()`. */
  userMoved = false;

  /** Put the camera at a preset view of the body whose root is at `root` (x/z used). */
  frame(view: ViewName, root: THREE.Vector3 = new THREE.Vector3()): void {
    const { lookY, offset } = VIEWS[view];
    const x = root.x;
    const target = new THREE.Vector3(x, lookY, root.z);
    const position = new THREE.Vector3(x + offset[0], lookY + offset[1], root.z + offset[2]);
    this.place({ target, position }, root);
  }

  /** Unit vector from the target to the camera of a preset view. */
  viewDirection(view: ViewName): THREE.Vector3 {
    return new THREE.Vector3(...VIEWS[view].offset).normalize();
  }

  /** The stage's size in CSS pixels. */
  get size(): { width: number; height: number } {
    return { width: Math.max(1, this.container.clientWidth), height: Math.max(1, this.container.clientHeight) };
  }

  /** Put the camera at `fit` (see framing.fitBox); `root` is where the body is now. */
  place(fit: { readonly target: THREE.Vector3; readonly position: THREE.Vector3 }, root: THREE.Vector3): void {
    this.controls.target.copy(fit.target);
    this.camera.position.copy(fit.position);
    // Light and follow reference restart from here, so follow() doesn't jump.
    const shift = new THREE.Vector3(root.x - this.followed.x, 0, root.z - this.followed.z);
    if (this.followed.lengthSq() > 0) {
      this.keyLight.position.add(shift);
      this.keyLight.target.position.add(shift);
      this.followed.add(shift);
    }
    this.controls.update();
    this.userMoved = false;
  }

  /** Keep the camera (and the key light) on the body as the root moves; x/z only, so it doesn't bob. */
  follow(root: THREE.Vector3): void {
    const next = new THREE.Vector3(root.x, root.y + this.lookHeight, root.z);
    if (this.followed.lengthSq() === 0) this.followed.copy(next);
    const delta = next.sub(this.followed).setY(0);
    this.followed.add(delta);
    this.controls.target.add(delta);
    this.camera.position.add(delta);
    this.keyLight.position.add(delta);
    this.keyLight.target.position.add(delta);
  }

  /** While set, the pixel ratio stays here (a video recording wants one frame size throughout). */
  private pinned: number | null = null;

  /** Hold the pixel ratio at the device's (true) or hand it back to the governor (false). */
  pinPixelRatio(pin: boolean): void {
    this.pinned = pin ? this.maxPixelRatio : null;
    this.renderer.setPixelRatio(this.pinned ?? this.governor?.current ?? this.maxPixelRatio);
  }

  render(now = performance.now()): void {
    const ratio = this.governor?.frame(now);
    if (this.pinned === null && ratio !== undefined && ratio !== null) this.renderer.setPixelRatio(ratio);
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
    this.pacer.drawn(now);
  }

  /** Whether the GPU has finished the frame before, at `now` (ms; a frame asked for sooner would only queue: framePacing.ts). */
  gpuReady(now: number): boolean {
    return this.pacer.ready(now);
  }

  /** The pixel ratio rendered at now (below the device's while the governor saves fill). */
  get pixelRatio(): number {
    return this.renderer.getPixelRatio();
  }

  /** Put the contact shadow (low quality) under the body's root. */
  groundAt(root: THREE.Vector3): void {
    this.blob?.position.set(root.x, 0.2, root.z);
  }

  /** Called after the stage changed size (e.g. to re-frame the camera). */
  onResize: (() => void) | null = null;

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.renderer.setSize(w, h, false);
    this.onResize?.();
  }
}
