// Gaussian splats in the garment viewer. Spark (npm @sparkjsdev/spark, pinned, served by the app at /vendor/spark/)
// draws them inside the same three.js scene as the mesh, so the two share camera, controls and depth. This module is
// imported only when a job has splats to show: a garment-only view never downloads Spark.

import * as THREE from "three";
import { SparkRenderer, SplatMesh } from "@sparkjsdev/spark";

/** The splat clouds of one view (the job's Gaussians, a capture), each shown or hidden by name. */
export class SplatLayer {
  /**
   * @param {THREE.WebGLRenderer} renderer
   * @param {THREE.Scene} scene
   * @param {() => void} onDirty  Spark sorts splats in a worker; it calls this when a new order is ready, and the
   *   viewer, which renders on demand, draws one more frame.
   */
  constructor(renderer, scene, onDirty) {
    this.spark = new SparkRenderer({ renderer, onDirty });
    scene.add(this.spark);
    this.group = new THREE.Group();
    this.group.name = "splats";
    scene.add(this.group);
    /** @type {Map<string, SplatMesh>} */
    this.clouds = new Map();
  }

  /**
   * Decode a splat file (.spz or 3DGS .ply, told apart by ``fileName``'s extension) and add it as ``name``.
   * @returns {Promise<{count: number}>}
   */
  async load(name, bytes, fileName) {
    this.remove(name);
    const mesh = new SplatMesh({ fileBytes: new Uint8Array(bytes), fileName });
    await mesh.initialized;
    mesh.name = name;
    this.group.add(mesh);
    this.clouds.set(name, mesh);
    return { count: mesh.packedSplats?.numSplats ?? 0 };
  }

  has(name) {
    return this.clouds.has(name);
  }

  setVisible(name, on) {
    const mesh = this.clouds.get(name);
    if (mesh) mesh.visible = Boolean(on);
  }

  /** World box of the splat centres (of the visible clouds), empty when there are none. */
  bounds() {
    const box = new THREE.Box3();
    for (const mesh of this.clouds.values()) {
      if (mesh.visible) box.union(mesh.getBoundingBox(true).applyMatrix4(mesh.matrixWorld));
    }
    return box;
  }

  /** Up to ``limit`` splats of cloud ``name`` as Spark decoded them: for tests and for the page's info line. */
  sample(name, limit = 100) {
    const mesh = this.clouds.get(name);
    const out = [];
    if (!mesh) return out;
    mesh.forEachSplat((index, center, scales, quaternion, opacity, color) => {
      if (index >= limit) return;
      out.push({
        center: center.toArray(), scales: scales.toArray(), quaternion: quaternion.toArray(), opacity,
        color: [color.r, color.g, color.b],
      });
    });
    return out;
  }

  remove(name) {
    const mesh = this.clouds.get(name);
    if (!mesh) return;
    mesh.removeFromParent();
    mesh.dispose();
    this.clouds.delete(name);
  }

  clear() {
    for (const name of [...this.clouds.keys()]) this.remove(name);
  }
}
