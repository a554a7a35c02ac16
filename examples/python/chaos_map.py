"""The 64 × 64 speed × kr chaos map from Python (examples/chaos_map_speed_kr.toml as a dict):
run it, draw λ over speed × kr, pick one cell, draw its Poincaré points, save to NetCDF.

    pip install ./python[examples]
    python examples/python/chaos_map.py            # 64 × 64 (minutes on a GPU)
    python examples/python/chaos_map.py --n 6      # a small grid (what CI runs)
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import rotorsweep  # noqa: E402

parser = argparse.ArgumentParser()
parser.add_argument("--n", type=int, default=64, help="points per axis")
parser.add_argument("--out", default="chaos_map_out", help="output directory")
parser.add_argument("--backend", default="auto", help="auto, gpu or cpu")
args = parser.parse_args()
out = Path(args.out)
out.mkdir(exist_ok=True)

spec = {
    "preset": "paper_literal_friction",
    "axes": {
        "speed": {"start": 1000.0, "stop": 2000.0, "num": args.n},
        "kr": {"start": 5e6, "stop": 1.25e8, "num": args.n, "scale": "log"},
        "kt": [2.5e7],
    },
    "integration": {"steps_per_rev": 256, "transient_revs": 100, "sampled_revs": 150},
    "outputs": {"lyapunov": True, "plots": False},
}
ds = rotorsweep.sweep(spec, out=out / "results", backend=args.backend, force=True)

# λ over speed × kr (kt has one value).
fig, ax = plt.subplots(figsize=(8, 6))
ds.lyapunov_per_rev.isel(kt=0).plot(x="speed", y="kr", ax=ax, yscale="log", cmap="RdBu_r", center=0.0)
ax.set_title("largest Lyapunov exponent per revolution")
fig.savefig(out / "lambda.png", dpi=120)

# One cell, by nearest coordinates, and its Poincaré section.
cell = ds.sel(speed=1500.0, kr=6.77e7, method="nearest").isel(kt=0)
fig, ax = plt.subplots(figsize=(6, 6))
ax.plot(cell.poincare_x_um, cell.poincare_y_um, ".", ms=3)
ax.set_xlabel("x [µm]")
ax.set_ylabel("y [µm]")
ax.set_title(
    f"{float(cell.speed):.0f} rad/s, kr {float(cell.kr):.3g} N/m: {cell['class'].values} "
    f"(λ = {float(cell.lyapunov_per_rev):+.3f}/rev)"
)
fig.savefig(out / "poincare.png", dpi=120)

ds.to_netcdf(out / "chaos_map.nc")
print(f"wrote {out / 'lambda.png'}, {out / 'poincare.png'}, {out / 'chaos_map.nc'}")
