"""Probe: how often a simulated gait stays up under small random pushes (issue 17).

One 10-stride run is one sample: the knee robot's runs under the re-planner
flip between up and down on changes of a few mm (notebook). This runs
``lab/mpc_qp.py`` TRIALS times, each with a push of a random impulse in
[-A, A] N s at a random time in the first stride (seeded), two at a time, and
counts the runs that stay up.

    python lab/survival.py PLAN.json [--trials 10] [--amplitude 0.05] [--seed 0]
        [--contact point] [--strides 10] [-- ARGS FOR mpc_qp.py]

Without ARGS the product's re-planner runs (``--baseline``).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

PROBE = Path(__file__).resolve().parent / "mpc_qp.py"


def trial(plan: str, contact: str, strides: int, t: float, impulse: float, extra: list[str]):
    cmd = [
        sys.executable,
        str(PROBE),
        plan,
        "--strides",
        str(strides),
        "--contact",
        contact,
        "--push",
        f"{t:.4f}",
        f"{impulse:.4f}",
        *(extra or ["--baseline"]),
    ]
    out = subprocess.run(cmd, capture_output=True, text=True).stdout
    m = re.search(
        r"fell (\w+) at (\S+) .*speed ratio (\S+); landings (\d+) of (\d+); "
        r"worst landing (\S+) mm",
        out,
    )
    if m is None:
        return {"t": t, "impulse": impulse, "error": out[-300:]}
    return {
        "t": t,
        "impulse": impulse,
        "fell": m.group(1) == "True",
        "fall_time": None if m.group(2) == "None" else float(m.group(2)),
        "speed": float(m.group(3).rstrip(";")),
        "landed": int(m.group(4)),
        "planned": int(m.group(5)),
        "worst_mm": float(m.group(6).rstrip(",")),
    }


def main() -> None:
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--amplitude", type=float, default=0.05, help="largest |impulse| [N s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--contact", default="point")
    ap.add_argument("--strides", type=int, default=10)
    args = ap.parse_args(argv)
    import json

    period = float(json.loads(Path(args.plan).read_text())["t"][-1])
    rng = np.random.default_rng(args.seed)
    draws = [
        (rng.uniform(0.02, period), rng.uniform(-args.amplitude, args.amplitude))
        for _ in range(args.trials)
    ]
    with ThreadPoolExecutor(2) as pool:
        rows = list(
            pool.map(lambda d: trial(args.plan, args.contact, args.strides, *d, extra), draws)
        )
    for r in rows:
        print(r)
    up = [r for r in rows if r.get("fell") is False]
    print(
        f"{args.plan} {args.contact} {' '.join(extra) or 'baseline'}: up in {len(up)} of "
        f"{len(rows)}; median worst landing of those up "
        f"{np.median([abs(r['worst_mm']) for r in up]) if up else float('nan'):.1f} mm"
    )


if __name__ == "__main__":
    main()
