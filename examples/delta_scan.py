"""examples/delta_scan.py - a small delta scan in one Python process.

For each saltation length delta, an SCA run of 2e6 iterations on 100 x 60
(two seeds), then the wavelength and the crest density of its final lattice
from ripples.analyze; prints a table and, when matplotlib is installed, plots
wavelength against delta into delta_scan.png.  From the source tree, after
`make lib`:

    PYTHONPATH=python /usr/bin/python3 examples/delta_scan.py
"""
import sys

import numpy as np

import ripples

DELTAS = [4.0, 8.0, 12.5, 16.0]
SEEDS = [1, 2]
ITERS = 2_000_000

rows = []
for delta in DELTAS:
    waves, dens = [], []
    for seed in SEEDS:
        s = ripples.Sim(model="sca", size=(100, 60), seed=seed, delta=delta, iters=ITERS)
        s.advance(ITERS)
        a = s.analyze()
        waves.append(a["wavelength"])
        dens.append(a["density"])
    rows.append((delta, np.mean(waves), np.std(waves), np.mean(dens)))
    print(f"delta {delta:5.1f}: wavelength {rows[-1][1]:6.2f} +- {rows[-1][2]:5.2f} cells, "
          f"density {rows[-1][3]:.4f} crests/cell", flush=True)

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot (apt-get install python3-matplotlib)")
    sys.exit(0)
d = np.array(rows)
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.errorbar(d[:, 0], d[:, 1], yerr=d[:, 2], marker="o", capsize=3)
ax.set_xlabel("delta (cells)")
ax.set_ylabel("wavelength (cells)")
ax.set_title(f"SCA, 100 x 60, t = {ITERS:.0e}, {len(SEEDS)} seeds")
fig.tight_layout()
fig.savefig("delta_scan.png", dpi=120)
print("wrote delta_scan.png")
