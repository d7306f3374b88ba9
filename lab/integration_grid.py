"""Probe: backward Euler against trapezoidal integration on the knee robot.

For each gait, speed and stride of a grid: plan with each integration
(``NlpOptions.integration``), check, and simulate 5 strides under the robot's
default controller on point contact. Prints one row per point; lab/notebook.md
(2026-12-21) has what it measured.

    python lab/integration_grid.py --gait walk --speed 0.1:0.5:5 --stride 0.1:0.3:5
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import argparse

import numpy as np

import footfall
from footfall.errors import FootfallError
from footfall.gaits import get_gait
from footfall.nlp.options import NlpOptions
from footfall.plan import INTEGRATIONS
from footfall.robot import get_robot
from footfall.sim import simulate


def axis(text: str) -> np.ndarray:
    lo, hi, n = text.split(":")
    return np.linspace(float(lo), float(hi), int(n))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default="sagittal_littledog")
    ap.add_argument("--gait", default="walk")
    ap.add_argument("--speed", default="0.1:0.5:5")
    ap.add_argument("--stride", default="0.1:0.3:5")
    ap.add_argument("--strides", type=int, default=5)
    ap.add_argument("--contact", default="point")
    a = ap.parse_args()
    robot, gait = get_robot(a.robot), get_gait(a.gait)
    totals = {k: [0, 0, 0] for k in INTEGRATIONS}  # converged, up, followed
    for speed in axis(a.speed):
        for stride in axis(a.stride):
            row = [f"{a.gait} {speed:.2f} m/s {stride:.3f} m"]
            for integration in INTEGRATIONS:
                opts = NlpOptions.for_gait(gait, robot, integration=integration)
                try:
                    plan = footfall.plan(
                        a.gait, robot=robot.name, speed=speed, stride=stride, options=opts
                    )
                except FootfallError:
                    row.append(f"{integration}: no plan")
                    continue
                ok = plan.check().ok
                r = simulate(plan, strides=a.strides, contact=a.contact)
                m = r.metrics
                t = totals[integration]
                t[0] += 1
                t[1] += not m.fell
                t[2] += m.followed
                state = (
                    "followed" if m.followed else "up" if not m.fell else f"fell {m.fall_time:.2f}"
                )
                checked = "ok" if ok else "CHECK FAIL"
                row.append(f"{integration}: {checked} {state} ratio {m.speed_ratio:.2f}")
            print(" | ".join(row), flush=True)
    for k, (c, up, f) in totals.items():
        print(f"{k}: {c} plans, {up} up, {f} followed")


if __name__ == "__main__":
    main()
