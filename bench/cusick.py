"""``python -m bench.cusick``: the simulated Cusick drape coefficient of every fabric against its published band.

Specimen: a 30 cm disc (``--rings`` rings, 16 -> 817 vertices) on an 18 cm support, 2 s of fall at 30 fps with 15
substeps (``pipeline.cloth.cusick``); the band per fabric is ``Fabric.cusick_range_pct`` (sources in
``pipeline/cloth/fabrics.py``). Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

from pipeline.cloth.cusick import drape_coefficient
from pipeline.cloth.fabrics import FABRICS
from pipeline.cloth.simulate import Schedule

CUSICK_SCHEDULE = Schedule(fps=30, substeps=15)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--fabrics", nargs="+", default=list(FABRICS))
    parser.add_argument("--rings", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()
    rows = {}
    for name in args.fabrics:
        fabric = FABRICS[name]
        started = time.perf_counter()
        result = drape_coefficient(fabric, rings=args.rings, seconds=args.seconds, schedule=CUSICK_SCHEDULE)
        low, high = fabric.cusick_range_pct
        rows[name] = {"dc_pct": result.drape_coefficient_pct, "band_pct": [low, high],
                      "inside": low <= result.drape_coefficient_pct <= high, "nodes": result.nodes,
                      "hang_m": result.lowest_m, "final_speed_m_s": result.final_speed_m_s,
                      "seconds": round(time.perf_counter() - started, 1)}
    print("| fabric | g/m^2 | bending warp (uN m) | DC % | published band % | inside | nodes | hangs (cm) | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        f = FABRICS[name]
        print(f"| {name} | {f.areal_density_g_m2:g} | {f.bending_warp_unm:.1f} | {r['dc_pct']} | "
              f"{r['band_pct'][0]}-{r['band_pct'][1]} | {'yes' if r['inside'] else 'NO'} | {r['nodes']} | "
              f"{r['hang_m'] * 100:.1f} | {r['seconds']} |")
    print(json.dumps({"cusick": rows}))


if __name__ == "__main__":
    main()
