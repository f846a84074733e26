// The 3D view of a finished garment: three.js with GLTFLoader and OrbitControls, rendered on demand (only when
// something changed) so an idle tab costs nothing. The job's Gaussian splats (and a capture) are drawn in the same
// scene by Spark (./splats.js, loaded only when there are splats to show): the mesh, the splats, or both.

import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { Line2 } from "three/addons/lines/Line2.js";
import { LineGeometry } from "three/addons/lines/LineGeometry.js";
import { LineMaterial } from "three/addons/lines/LineMaterial.js";
import { boundaryLoops, labelLoops, openingsFromExtras } from "./openings.js";

export const BACKGROUND_HEX = 0xe9ecf1;
const OPENING_COLOURS = [0xe6194b, 0x3cb44b, 0x4363d8, 0xf58231, 0x911eb4, 0x42d4f4, 0xf032e6, 0x9a6324];
// WebGL draws 1 px lines only; Line2 draws them this wide (screen pixels), enough to find an opening at a glance.
const OPENING_LINE_PX = 3;
const BODY_NAME = /body|mannequin|avatar/i;
const KEY_ROTATE_RAD = Math.PI / 24;
const KEY_ZOOM = 1.15;
export const DISPLAYS = ["mesh", "splats", "both"];
export const GAUSSIANS = "gaussians"; // the splat cloud names the job view gives: the splats stage's, a capture's
export const CAPTURE = "capture";

/** A three.js view of a garment GLB (and of the body it was made for, when one is given) on a canvas. */
export class GarmentViewer {
  /** @param {HTMLCanvasElement} canvas */
  constructor(canvas) {
    this.canvas = canvas;
    // preserveDrawingBuffer keeps the last frame readable (canvas.toDataURL, screenshots) between on-demand renders.
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(BACKGROUND_HEX);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.0));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(1.5, 2.5, 2.0);
    this.scene.add(key);

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener("change", () => this.render());
    // While a garment is being set up several steps would each draw a frame; only the last one is worth drawing.
    this.holdRendering = false;

    this.garment = null;
    this.garmentMeshes = [];
    this.body = null;
    this.openingLines = [];
    this.flags = {
      texture: true, normals: false, wireframe: false, openings: true, body: false, motion: false, capture: true,
    };
    this.display = "mesh"; // one of DISPLAYS
    this.splats = null; // a SplatLayer once a splat file is shown
    this.renderQueued = false;
    this.motion = null; // {root, mixer, duration} once a drape animation is loaded
    this.motionFrame = 0;
    this.clock = new THREE.Clock(false);

    canvas.addEventListener("keydown", (event) => this.onKey(event));
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(canvas);
    this.resize();
  }

  /**
   * Show a garment GLB, replacing any shown before.
   * @param {ArrayBuffer} glbBytes
   * @returns {Promise<{vertices: number, triangles: number, openings: {label: string, colour: string}[],
   *                    hasBody: boolean, hasTexture: boolean, garment: object|null}>}
   *   ``garment``: the exporter's extras (category, material), when it wrote them
   */
  async showGarment(glbBytes) {
    const gltf = await new GLTFLoader().parseAsync(glbBytes, "");
    this.holdRendering = true;
    try {
      return this.setUpGarment(gltf);
    } finally {
      this.holdRendering = false;
      this.render();
    }
  }

  setUpGarment(gltf) {
    this.clearGarment();
    this.garment = gltf.scene;
    this.scene.add(this.garment);
    this.garment.updateMatrixWorld(true);

    const labelled = [];
    let embeddedBody = null;
    let summary = null;
    this.garment.traverse((object) => {
      labelled.push(...openingsFromExtras(object.userData));
      summary = summary ?? object.userData?.garment ?? null;
      if (!embeddedBody && object !== this.garment && BODY_NAME.test(object.name || "")) embeddedBody = object;
    });
    labelled.push(...openingsFromExtras(gltf.userData));
    if (embeddedBody) this.useBody(embeddedBody);

    let vertices = 0;
    let triangles = 0;
    this.garment.traverse((object) => {
      if (!object.isMesh || isInside(object, embeddedBody)) return;
      this.garmentMeshes.push(object);
      const materials = Array.isArray(object.material) ? object.material : [object.material];
      // Open garments show their inside through the openings; both faces must draw.
      for (const material of materials) material.side = THREE.DoubleSide;
      object.userData.originalMaterial = object.material;
      object.userData.originalMaps = materials.map((m) => m.map ?? null);
      object.userData.originalNormalMaps = materials.map((m) => m.normalMap ?? null);
      // The normals view shows the normal map's detail too (it is the garment's finer surface), one per material.
      const normalsMaterials = materials.map((m) => {
        const shown = new THREE.MeshNormalMaterial({ side: THREE.DoubleSide, normalMap: m.normalMap ?? null });
        if (m.normalScale) shown.normalScale.copy(m.normalScale);
        return shown;
      });
      object.userData.normalsMaterial = Array.isArray(object.material) ? normalsMaterials : normalsMaterials[0];
      const geometry = object.geometry;
      // Lighting and the normals view need vertex normals; a GLB may leave them out (glTF says: flat shading).
      if (!geometry.attributes.normal) geometry.computeVertexNormals();
      vertices += geometry.attributes.position.count;
      triangles += (geometry.index ? geometry.index.count : geometry.attributes.position.count) / 3;
    });

    const openings = this.buildOpenings(labelled);
    this.frame();
    this.applyFlags();
    const hasTexture = this.garmentMeshes.some((mesh) => mesh.userData.originalMaps.some(Boolean));
    return { vertices, triangles, openings, hasBody: this.body !== null, hasTexture, garment: summary };
  }

  /**
   * Show the body from a separate GLB, shown or hidden by the body toggle: its node named like a body when it has
   * one (draped.glb holds the draped garment beside the body; only the body is wanted), else the whole file.
   */
  async showBody(glbBytes) {
    const gltf = await new GLTFLoader().parseAsync(glbBytes, "");
    let body = null;
    gltf.scene.traverse((object) => {
      if (!body && object !== gltf.scene && BODY_NAME.test(object.name || "")) body = object;
    });
    gltf.scene.updateMatrixWorld(true);
    // attach() keeps the node's place in the file's frame, which is the garment's (both metres, Y up).
    this.scene.attach(body ?? gltf.scene);
    this.useBody(body ?? gltf.scene);
    this.applyFlags();
  }

  /**
   * Show a splat file (``fileName`` ends .spz or .ply) as cloud ``name`` (``GAUSSIANS`` or ``CAPTURE``), replacing
   * that cloud if shown before. The display (``setDisplay``) says whether splats are drawn.
   * @returns {Promise<{count: number}>} how many Gaussians Spark decoded
   */
  async showSplats(name, bytes, fileName) {
    if (!this.splats) {
      const { SplatLayer } = await import("./splats.js");
      this.splats = new SplatLayer(this.renderer, this.scene, () => this.scheduleRender());
    }
    const info = await this.splats.load(name, bytes, fileName);
    if (!this.garmentMeshes.length) this.frame();
    this.applyFlags();
    return info;
  }

  /** Draw the mesh, the splats or both (one of ``DISPLAYS``). */
  setDisplay(mode) {
    if (!DISPLAYS.includes(mode)) throw new Error(`unknown viewer display ${mode}: expected one of ${DISPLAYS}`);
    this.display = mode;
    this.applyFlags();
  }

  /**
   * Load the drape's animation (animation.glb: garment and body as morph-target frames played by a weights
   * animation). The motion toggle then plays it in place of the still garment.
   * @returns {Promise<number>} its length in seconds (0: the file holds no animation)
   */
  async loadMotion(glbBytes) {
    const gltf = await new GLTFLoader().parseAsync(glbBytes, "");
    const clip = gltf.animations[0];
    if (!clip) return 0;
    this.clearMotion();
    const root = gltf.scene;
    root.traverse((object) => {
      if (!object.isMesh) return;
      if (BODY_NAME.test(object.name || "")) {
        object.material = new THREE.MeshStandardMaterial({ color: 0xc9b8a8, roughness: 0.9 });
      } else {
        object.material.side = THREE.DoubleSide;
      }
    });
    root.visible = false;
    this.scene.add(root);
    const mixer = new THREE.AnimationMixer(root);
    mixer.clipAction(clip).play();
    mixer.setTime(0);
    this.motion = { root, mixer, duration: clip.duration };
    this.applyFlags();
    return clip.duration;
  }

  /** Show the motion at ``seconds`` (wrapped to its length) and draw it: for scrubbing, and for tests. */
  setMotionTime(seconds) {
    if (!this.motion) return;
    this.motion.mixer.setTime(seconds % Math.max(this.motion.duration, 1e-6));
    this.render();
  }

  // While the motion toggle is on, one mixer step and one frame per display refresh; nothing runs when it is off.
  playMotion(on) {
    cancelAnimationFrame(this.motionFrame);
    if (!on || !this.motion) {
      this.clock.stop();
      return;
    }
    this.clock.start();
    const tick = () => {
      this.motion.mixer.update(this.clock.getDelta());
      this.render();
      this.motionFrame = requestAnimationFrame(tick);
    };
    this.motionFrame = requestAnimationFrame(tick);
  }

  clearMotion() {
    this.playMotion(false);
    if (!this.motion) return;
    this.motion.mixer.stopAllAction();
    this.motion.root.removeFromParent();
    this.motion.root.traverse(disposeObject);
    this.motion = null;
  }

  useBody(object) {
    if (this.body && this.body !== object) this.body.removeFromParent();
    this.body = object;
    object.traverse((child) => {
      if (child.isMesh) {
        child.material = new THREE.MeshStandardMaterial({ color: 0xc9b8a8, roughness: 0.9 });
      }
    });
  }

  buildOpenings(labelled) {
    const found = [];
    for (const mesh of this.garmentMeshes) {
      const geometry = mesh.geometry;
      const positions = geometry.attributes.position.array;
      const loops = boundaryLoops(positions, geometry.index ? geometry.index.array : null);
      for (const loop of loops) {
        const world = new THREE.Vector3(...loop.centroid).applyMatrix4(mesh.matrixWorld);
        found.push({ mesh, loop: { ...loop, centroid: world.toArray() } });
      }
    }
    const named = labelLoops(found.map((f) => f.loop), labelled);
    const palette = contrastingPalette(this.garmentColour());
    return named.map((loop, i) => {
      const colour = palette[i % palette.length];
      const geometry = new LineGeometry();
      const closed = [...loop.points, loop.points[0]];
      geometry.setPositions(closed.flat());
      // Drawn through the cloth so an opening on the far side still shows.
      const material = new LineMaterial({ color: colour, linewidth: OPENING_LINE_PX, depthTest: false });
      const line = new Line2(geometry, material);
      line.renderOrder = 10;
      found[i].mesh.add(line);
      this.openingLines.push(line);
      return { label: loop.label, colour: `#${colour.toString(16).padStart(6, "0")}` };
    });
  }

  /** The garment's base colour (linear RGB) averaged over its materials: opening colours are picked against it. */
  garmentColour() {
    const sum = new THREE.Color(0, 0, 0);
    let count = 0;
    for (const mesh of this.garmentMeshes) {
      const materials = Array.isArray(mesh.material) ? mesh.material : [mesh.material];
      for (const material of materials) {
        if (material.color) {
          sum.add(material.color);
          count += 1;
        }
      }
    }
    return count ? sum.multiplyScalar(1 / count) : new THREE.Color(1, 1, 1);
  }

  /** Remove the garment (and body) and free their GPU buffers and textures: the page may open many jobs. */
  clearGarment() {
    this.clearMotion();
    for (const root of [this.garment, this.body]) {
      if (!root) continue;
      root.removeFromParent();
      root.traverse(disposeObject);
    }
    this.garment = null;
    this.body = null;
    this.garmentMeshes = [];
    this.openingLines = [];
    this.splats?.clear();
  }

  /** Display toggles: texture (the colour and normal maps), normals, wireframe, openings, body, motion, capture. */
  setFlag(name, on) {
    if (!(name in this.flags)) throw new Error(`unknown viewer toggle ${name}`);
    this.flags[name] = Boolean(on);
    this.applyFlags();
  }

  applyFlags() {
    const { texture, normals, wireframe, openings, body } = this.flags;
    for (const mesh of this.garmentMeshes) {
      const original = mesh.userData.originalMaterial;
      const materials = Array.isArray(original) ? original : [original];
      const normalsMaterials = [mesh.userData.normalsMaterial].flat();
      materials.forEach((material, i) => {
        const map = texture ? mesh.userData.originalMaps[i] : null;
        // Texture off shows the bare mesh: the normal map's painted-on detail goes with the colours.
        const normalMap = texture ? mesh.userData.originalNormalMaps[i] : null;
        for (const [target, key, value] of [[material, "map", map], [material, "normalMap", normalMap],
                                            [normalsMaterials[i], "normalMap", normalMap]]) {
          if (target[key] !== value) {
            target[key] = value;
            target.needsUpdate = true; // a map on/off changes the shader program
          }
        }
        material.wireframe = wireframe;
        normalsMaterials[i].wireframe = wireframe;
      });
      mesh.material = normals ? mesh.userData.normalsMaterial : original;
    }
    // The motion replaces the still garment (and its openings, which belong to the rest shape) while it plays.
    const moving = this.flags.motion && this.motion !== null;
    const meshShown = this.display !== "splats";
    if (this.garment) this.garment.visible = !moving && meshShown;
    for (const line of this.openingLines) line.visible = openings && !moving;
    if (this.body) this.body.visible = body && !moving;
    if (this.motion) this.motion.root.visible = moving && meshShown;
    if (moving !== this.clock.running) this.playMotion(moving);
    if (this.splats) {
      this.splats.group.visible = this.display !== "mesh";
      this.splats.setVisible(CAPTURE, this.flags.capture);
    }
    this.render();
  }

  /** Put the camera in front of the garment, all of it in view whatever the canvas's shape. */
  frame() {
    const box = new THREE.Box3();
    for (const mesh of this.garmentMeshes) box.expandByObject(mesh);
    if (box.isEmpty() && this.splats) box.union(this.splats.bounds());
    if (box.isEmpty()) box.setFromCenterAndSize(new THREE.Vector3(0, 1, 0), new THREE.Vector3(1, 1, 1));
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const radius = sphere.radius || 0.5;
    const verticalHalfRad = THREE.MathUtils.degToRad(this.camera.fov / 2);
    const horizontalHalfRad = Math.atan(Math.tan(verticalHalfRad) * this.camera.aspect);
    const distance = (radius / Math.sin(Math.min(verticalHalfRad, horizontalHalfRad))) * 1.05;
    this.camera.near = distance / 100;
    this.camera.far = distance * 100;
    // Slightly from above, as a garment is usually looked at.
    this.camera.position.set(sphere.center.x, sphere.center.y + distance * 0.25, sphere.center.z + distance);
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(sphere.center);
    this.controls.update();
    this.home = { position: this.camera.position.clone(), target: sphere.center.clone() };
  }

  resetView() {
    if (!this.home) return;
    this.camera.position.copy(this.home.position);
    this.controls.target.copy(this.home.target);
    this.controls.update();
  }

  // Arrow keys orbit, + / - zoom, 0 resets: the view without a mouse.
  onKey(event) {
    const actions = {
      ArrowLeft: () => this.controls.rotateLeft(KEY_ROTATE_RAD),
      ArrowRight: () => this.controls.rotateLeft(-KEY_ROTATE_RAD),
      ArrowUp: () => this.controls.rotateUp(KEY_ROTATE_RAD),
      ArrowDown: () => this.controls.rotateUp(-KEY_ROTATE_RAD),
      // OrbitControls' "dollyOut" divides the camera distance (its wheel-up zoom), so it is the zoom in.
      "+": () => this.controls.dollyOut(KEY_ZOOM),
      "=": () => this.controls.dollyOut(KEY_ZOOM),
      "-": () => this.controls.dollyIn(KEY_ZOOM),
      0: () => this.resetView(),
    };
    const action = actions[event.key];
    if (!action) return;
    event.preventDefault(); // keep the page from scrolling under the view
    action();
  }

  resize() {
    const width = this.canvas.clientWidth;
    const height = this.canvas.clientHeight;
    if (!width || !height) return;
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    if (!this.holdRendering) this.renderer.render(this.scene, this.camera);
  }

  // Spark reports a finished splat sort through this; several reports in one frame draw once.
  scheduleRender() {
    if (this.renderQueued) return;
    this.renderQueued = true;
    requestAnimationFrame(() => {
      this.renderQueued = false;
      this.render();
    });
  }
}

// The palette reordered so the colours furthest from the garment's come first (no red loop on a red skirt).
function contrastingPalette(garment) {
  const distance = (hex) => {
    const c = new THREE.Color(hex);
    return (c.r - garment.r) ** 2 + (c.g - garment.g) ** 2 + (c.b - garment.b) ** 2;
  };
  return [...OPENING_COLOURS].sort((a, b) => distance(b) - distance(a));
}

function disposeObject(object) {
  object.geometry?.dispose();
  const materials = [object.material, object.userData?.originalMaterial, object.userData?.normalsMaterial]
    .flat().filter(Boolean);
  for (const material of materials) {
    for (const value of Object.values(material)) if (value?.isTexture) value.dispose();
    material.dispose();
  }
  for (const map of [...(object.userData?.originalMaps ?? []), ...(object.userData?.originalNormalMaps ?? [])]) {
    map?.dispose();
  }
}

function isInside(object, ancestor) {
  for (let o = object; ancestor && o; o = o.parent) if (o === ancestor) return true;
  return false;
}
