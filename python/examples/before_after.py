#!/usr/bin/python3
"""docs/python.md's example, as a notebook would run it: a day of simulated wear, read into
NumPy, autocalibrated, applied, and |a| plotted before and after.

    PYTHONPATH=build/python python/examples/before_after.py [--icocal build/app/icocal]
        [--out docs/python-before-after.png]
"""

import argparse
import json
import os
import subprocess
import tempfile

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import icocal  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("--icocal", default="icocal", help="the icocal program (for `icocal simulate`)")
p.add_argument("--out", default="docs/python-before-after.png")
args = p.parse_args()

# In [1]: a recording to work on: two days on a wrist at 25 Hz, from a sensor with a known
# calibration error (`icocal simulate` writes an Axivity .cwa and the truth).
work = tempfile.mkdtemp()
cwa, truth_path = os.path.join(work, "wrist.cwa"), os.path.join(work, "truth.json")
subprocess.run([args.icocal, "simulate", "--out", cwa, "--days", "2", "--rate", "25",
                "--seed", "4", "--truth", truth_path], check=True, capture_output=True)
truth = json.load(open(truth_path))

# In [2]: read it: NumPy arrays, and what inspect says.
data, info = icocal.read(cwa)
print(f"{info['samples']} samples at {info['rate_hz']} Hz from {info['start']} to {info['end']}")

# In [3]: autocalibrate from the still moments of wear; the verdict says whether to trust it.
result = icocal.autocal(data)
print(result["verdict"]["qc_message"])
print(f"calibration error {result['error_before_mg']:.1f} mg -> {result['error_after_mg']:.2f} mg"
      f" over {result['windows']} still epochs; O = {np.round(result['O'], 4)} g"
      f" (true {np.round(truth['O'], 4)} g)")

# In [4]: apply it to every sample.
calibrated = icocal.apply(result, data)


# In [5]: |a| before and after, as 10 s means over the recording and over the still epochs.
def norm(d):
    return np.sqrt(d["x"] ** 2 + d["y"] ** 2 + d["z"] ** 2)


per_epoch = int(round(10 * info["rate_hz"]))
n = len(data["t"]) // per_epoch * per_epoch


def epochs(v):
    return v[:n].reshape(-1, per_epoch)


hours = (epochs(data["t"]).mean(axis=1) - data["t"][0]) / 3600
before, after = epochs(norm(data)), epochs(norm(calibrated))
still = np.all(np.stack([epochs(data[k]).std(axis=1) for k in "xyz"]) < 0.013, axis=0)

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [2, 1]})
ax1.plot(hours[still], 1000 * (before.mean(axis=1)[still] - 1), ".", ms=2, label="before")
ax1.plot(hours[still], 1000 * (after.mean(axis=1)[still] - 1), ".", ms=2, label="after")
ax1.axhline(0, color="k", lw=0.5)
ax1.set_xlabel("time (h)")
ax1.set_ylabel("|a| − 1 g of still 10 s epochs (mg)")
ax1.legend(markerscale=5)
bins = np.linspace(-80, 80, 81)
ax2.hist(1000 * (before.mean(axis=1)[still] - 1), bins=bins, alpha=0.6, label="before")
ax2.hist(1000 * (after.mean(axis=1)[still] - 1), bins=bins, alpha=0.6, label="after")
ax2.set_xlabel("|a| − 1 g (mg)")
ax2.set_ylabel("still epochs")
ax2.legend()
fig.suptitle(f"icocal.autocal on 2 simulated days: {result['error_before_mg']:.1f} mg → "
             f"{result['error_after_mg']:.2f} mg", fontsize=10)
fig.tight_layout()
fig.savefig(args.out, dpi=110, metadata={"Software": None})
print("wrote", args.out)
