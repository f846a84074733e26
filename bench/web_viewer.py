"""``python -m bench.web_viewer``: the browser viewer's cost in Debian's chromium (SwiftShader WebGL, CPU only).

For open garment-like tubes of 10k, 40k (the paper's final face count) and 160k triangles: the time from GLB bytes
to the first drawn frame, and the median frame while orbiting. Baseline, in the same run and page: three.js alone
(GLTFLoader.parseAsync, add to the scene, render), so the ratio is what the viewer adds (boundary loops, materials,
opening lines). Last line: one JSON object.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.browser.conftest import CHROMIUM, CHROMIUM_FLAGS  # noqa: E402  (one list of chromium flags)

FACE_COUNTS = (10_000, 40_000, 160_000)
ORBIT_FRAMES = 15
REPEATS = 3
"""Each figure is the median over this many fresh renderers (a first frame includes compiling its shaders)."""
TIMINGS = ("baseFirst", "baseFrame", "viewerFirst", "viewerFrame")
CANVAS_PX = 640

PAGE = """<!doctype html><html><head><meta charset="utf-8"><link rel="icon" href="data:,">
<script type="importmap">{"imports": {"three": "/vendor/three/build/three.module.js",
"three/addons/": "/vendor/three/examples/jsm/"}}</script>
<style>body{margin:0} canvas{width:%dpx;height:%dpx;display:block}</style></head>
<body><canvas id="c"></canvas><canvas id="b"></canvas></body></html>""" % (CANVAS_PX, CANVAS_PX)

# Each timing ends with a 1-pixel readPixels, which waits for the GPU (here SwiftShader) to finish the frame.
MEASURE_JS = """async ([url, frames]) => {
    const THREE = await import('three');
    const { GLTFLoader } = await import('three/addons/loaders/GLTFLoader.js');
    const { GarmentViewer } = await import('/js/viewer.js');
    const bytes = await (await fetch(url)).arrayBuffer();
    const sync = (renderer) => {
        const gl = renderer.getContext();
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
    };
    const median = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];

    // Baseline: three.js alone.
    const renderer = new THREE.WebGLRenderer({ canvas: document.getElementById('b'), antialias: true });
    renderer.setSize(%d, %d, false);
    const scene = new THREE.Scene();
    scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2));
    const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
    camera.position.set(0, 1.0, 2.0);
    camera.lookAt(0, 0.8, 0);
    let t = performance.now();
    const gltf = await new GLTFLoader().parseAsync(bytes.slice(0), '');
    scene.add(gltf.scene);
    renderer.render(scene, camera);
    sync(renderer);
    const baseFirst = performance.now() - t;
    const baseFrames = [];
    for (let i = 0; i < frames; i++) {
        scene.rotation.y += 0.05;
        t = performance.now();
        renderer.render(scene, camera);
        sync(renderer);
        baseFrames.push(performance.now() - t);
    }

    const viewer = new GarmentViewer(document.getElementById('c'));
    t = performance.now();
    const info = await viewer.showGarment(bytes.slice(0));
    sync(viewer.renderer);
    const viewerFirst = performance.now() - t;
    const viewerFrames = [];
    for (let i = 0; i < frames; i++) {
        t = performance.now();
        viewer.controls.rotateLeft(0.05);  // renders through the controls' change event
        sync(viewer.renderer);
        viewerFrames.push(performance.now() - t);
    }
    renderer.dispose();
    viewer.renderer.dispose();
    return { baseFirst, baseFrame: median(baseFrames), viewerFirst, viewerFrame: median(viewerFrames),
             openings: info.openings.length, triangles: info.triangles };
}""" % (CANVAS_PX, CANVAS_PX)


def tube_glb(path: Path, target_faces: int) -> Path:
    """An open tube (two boundary loops), about ``target_faces`` triangles, written as a GLB with normals."""
    import trimesh

    around = int(np.sqrt(target_faces))
    rows = max(target_faces // (2 * around) + 1, 2)
    angles = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    heights = np.linspace(0.6, 1.4, rows)
    a, h = np.meshgrid(angles, heights)
    radius = 0.18 + 0.02 * np.sin(6 * a) * np.sin(3 * h)  # a little relief, so shading has work to do
    vertices = np.stack([radius * np.cos(a), h, radius * np.sin(a)], axis=-1).reshape(-1, 3)
    idx = np.arange(rows * around).reshape(rows, around)
    nxt = np.roll(idx, -1, axis=1)
    faces = np.concatenate([
        np.stack([idx[:-1], idx[1:], nxt[:-1]], axis=-1).reshape(-1, 3),
        np.stack([nxt[:-1], idx[1:], nxt[1:]], axis=-1).reshape(-1, 3),
    ])
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    path.write_bytes(mesh.export(file_type="glb", include_normals=True))
    return path


class _Handler(SimpleHTTPRequestHandler):
    files_dir = Path(".")

    def translate_path(self, path: str) -> str:
        clean = path.split("?", 1)[0]
        if clean == "/bench.html":
            return str(self.files_dir / "bench.html")
        if clean.startswith("/vendor/three/"):
            return str(REPO / "node_modules" / "three" / clean.removeprefix("/vendor/three/"))
        if clean.startswith("/files/"):
            return str(self.files_dir / clean.removeprefix("/files/"))
        return str(REPO / "web" / clean.lstrip("/"))

    def log_message(self, format: str, *args) -> None:  # noqa: A002
        pass


def main() -> None:
    from playwright.sync_api import sync_playwright

    work = Path(tempfile.mkdtemp(prefix="bench-web-"))
    (work / "bench.html").write_text(PAGE)
    for faces in FACE_COUNTS:
        tube_glb(work / f"tube-{faces}.glb", faces)
    handler = type("Handler", (_Handler,), {"files_dir": work})
    handler.extensions_map = {**SimpleHTTPRequestHandler.extensions_map, ".js": "text/javascript"}
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"

    rows = []
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(work / "profile"), executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS,
            viewport={"width": CANVAS_PX, "height": 2 * CANVAS_PX},
        )
        for faces in FACE_COUNTS:
            page = context.new_page()
            page.goto(f"{base}/bench.html")
            page.evaluate(MEASURE_JS, [f"/files/tube-{faces}.glb", 3])  # warm-up: compile shaders
            runs = [page.evaluate(MEASURE_JS, [f"/files/tube-{faces}.glb", ORBIT_FRAMES]) for _ in range(REPEATS)]
            medians = {k: statistics.median(r[k] for r in runs) for k in TIMINGS}
            rows.append({"faces": int(runs[0]["triangles"]), "openings": runs[0]["openings"], **medians})
            page.close()
        context.close()
    server.shutdown()

    print(f"{'triangles':>10}  {'first frame: viewer':>20}  {'three.js alone':>15}  {'ratio':>6}  "
          f"{'orbit frame: viewer':>20}  {'three.js alone':>15}  {'ratio':>6}")
    for r in rows:
        print(f"{r['faces']:>10}  {r['viewerFirst']:>17.1f} ms  {r['baseFirst']:>12.1f} ms  "
              f"{r['viewerFirst'] / r['baseFirst']:>6.2f}  {r['viewerFrame']:>17.1f} ms  {r['baseFrame']:>12.1f} ms  "
              f"{r['viewerFrame'] / r['baseFrame']:>6.2f}")
    print(json.dumps({
        "bench": "web_viewer",
        "canvas_px": CANVAS_PX,
        "rows": [
            {
                "triangles": r["faces"],
                "openings": r["openings"],
                "first_frame_ms": round(r["viewerFirst"], 1),
                "baseline_first_frame_ms": round(r["baseFirst"], 1),
                "orbit_frame_ms": round(r["viewerFrame"], 2),
                "baseline_orbit_frame_ms": round(r["baseFrame"], 2),
            }
            for r in rows
        ],
    }))


if __name__ == "__main__":
    main()
