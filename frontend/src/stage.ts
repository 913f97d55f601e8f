/** The 3D stage: renderer, camera with OrbitControls, soft lights and a floor grid (units: cm). */
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

export class Stage {
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.PerspectiveCamera(40, 1, 1, 10000);
  readonly renderer: THREE.WebGLRenderer;
  readonly controls: OrbitControls;
  /** Where the camera looks at the body (hips height above the root). */
  private readonly lookHeight = 20;
  private readonly followed = new THREE.Vector3();
  private readonly keyLight: THREE.DirectionalLight;

  constructor(private readonly container: HTMLElement) {
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.shadowMap.enabled = true;
    this.renderer.shadowMap.type = THREE.PCFSoftShadowMap;
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.toneMapping = THREE.ACESFilmicToneMapping;
    container.appendChild(this.renderer.domElement);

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
    const grid = new THREE.GridHelper(2000, 40, 0x9aa3ae, 0xc5cbd3);
    grid.position.y = 0.05;
    this.scene.add(grid);

    // The character faces +Z: start in front of it, a little to its left, at chest height.
    this.camera.position.set(130, 140, 400);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 92, 0);
    this.controls.enableDamping = true;
    this.controls.minDistance = 40;
    this.controls.maxDistance = 2000;
    this.controls.update();

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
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

  render(): void {
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.renderer.setSize(w, h, false);
  }
}
