"""``python -m bench.web_splats``: the viewer's splat display in Debian's chromium (SwiftShader WebGL, CPU only).

For Gaussian clouds on an open tube (10k, 42k: a draft garment's count, 100k: the high preset's cap), written by
``pipeline.render.spz.write_spz`` and ``write_splat_ply``: file size, and the time from the file's bytes to Spark's
first sorted, drawn frame in the viewer (``GarmentViewer.showSplats``, then frames until the canvas shows the splats).
Baseline in the same run and page: the same Gaussians as the 3DGS PLY, which the viewer falls back to. Each figure is
the median of ``REPEATS`` fresh viewers. Last line: one JSON object.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.browser.conftest import CHROMIUM, CHROMIUM_FLAGS, _StaticHandler  # noqa: E402  (as the tests serve)
from tests.browser.garment_splats import write_tube_splats  # noqa: E402

COUNTS = (10_000, 42_000, 100_000)
REPEATS = 3
CANVAS_PX = 640

# The first frame that shows splats: Spark decodes in a worker, sorts in another, then draws; a 1-pixel readPixels
# after each frame waits for SwiftShader to finish it.
MEASURE_JS = """async ([file, px]) => {
    const canvas = document.getElementById('c');
    canvas.style.width = canvas.style.height = px + 'px';
    const { GarmentViewer } = await import('/js/viewer.js');
    const bytes = await (await fetch('/__files__/' + file)).arrayBuffer();
    const viewer = new GarmentViewer(canvas);
    const t0 = performance.now();
    await viewer.showSplats('gaussians', bytes, file);
    const decoded = performance.now() - t0;
    const gl = viewer.renderer.getContext();
    const centre = new Uint8Array(4);
    for (let frame = 0; frame < 600; frame++) {
        viewer.render();
        gl.readPixels(Math.floor(gl.drawingBufferWidth / 2), Math.floor(gl.drawingBufferHeight / 2), 1, 1,
                      gl.RGBA, gl.UNSIGNED_BYTE, centre);
        if (centre[0] > centre[2] + 60) break;  // the tube's red splats cover the canvas centre
        await new Promise((resolve) => setTimeout(resolve, 5));
    }
    const drawn = performance.now() - t0;
    viewer.clearGarment();
    viewer.renderer.dispose();
    return { decoded, drawn, red: centre[0] > centre[2] + 60 };
}"""


def main() -> None:
    from playwright.sync_api import sync_playwright

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for n in COUNTS:
            for suffix in (".spz", ".ply"):
                write_tube_splats(folder / f"tube{n}{suffix}", n=n)
        handler = type("Handler", (_StaticHandler,), {"files_dir": folder})
        handler.extensions_map = {**SimpleHTTPRequestHandler.extensions_map, ".js": "text/javascript"}
        server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        url = f"http://127.0.0.1:{server.server_address[1]}/__harness__.html"
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS)
            for n in COUNTS:
                row = {"gaussians": n}
                for suffix in (".spz", ".ply"):
                    runs = []
                    for _ in range(REPEATS):
                        page = browser.new_page(viewport={"width": CANVAS_PX + 40, "height": CANVAS_PX + 40})
                        page.goto(url)
                        runs.append(page.evaluate(MEASURE_JS, [f"tube{n}{suffix}", CANVAS_PX]))
                        page.close()
                    key = suffix[1:]
                    row[f"{key}_bytes"] = (folder / f"tube{n}{suffix}").stat().st_size
                    row[f"{key}_decode_ms"] = statistics.median(r["decoded"] for r in runs)
                    row[f"{key}_first_frame_ms"] = statistics.median(r["drawn"] for r in runs)
                    row[f"{key}_drawn"] = all(r["red"] for r in runs)
                rows.append(row)
            browser.close()
        server.shutdown()

    print(f"{'Gaussians':>10}{'spz KB':>9}{'ply KB':>9}{'spz decode':>12}{'ply decode':>12}"
          f"{'spz frame':>11}{'ply frame':>11}")
    for r in rows:
        print(f"{r['gaussians']:>10}{r['spz_bytes'] / 1024:>9.0f}{r['ply_bytes'] / 1024:>9.0f}"
              f"{r['spz_decode_ms']:>10.0f}ms{r['ply_decode_ms']:>10.0f}ms"
              f"{r['spz_first_frame_ms']:>9.0f}ms{r['ply_first_frame_ms']:>9.0f}ms")
    print(json.dumps({"benchmark": "web_splats", "canvas_px": CANVAS_PX, "repeats": REPEATS, "rows": rows}))


if __name__ == "__main__":
    main()
