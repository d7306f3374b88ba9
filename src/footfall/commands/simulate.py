"""`footfall simulate PLAN.json`: run a plan in Drake's physics with contact and
a tracking controller; write DIR/sim.json, DIR/sim.html and DIR/sim_tracking.png."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from footfall.commands import DefaultsHelpFormatter, number_in, writable_folder
from footfall.errors import ParameterError
from footfall.sim.run import CONTROLLERS, SensorNoise

MAX_STRIDES = 100  # simulated gait cycles: past this a run takes hours
MAX_PUSH = 100.0  # [N s]


def _push(text: str) -> tuple[float, float]:
    try:
        t, impulse = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--push takes TIME,IMPULSE, e.g. 0.3,0.5 (at 0.3 s, 0.5 N s forward); got {text!r}"
        ) from None
    if not (math.isfinite(t) and 0 <= t <= 3600 and math.isfinite(impulse)):
        raise argparse.ArgumentTypeError(
            f"--push takes a time in [0, 3600] s and a finite impulse [N s]; got {text!r}"
        )
    if abs(impulse) > MAX_PUSH:
        raise argparse.ArgumentTypeError(
            f"--push impulse must be within +-{MAX_PUSH:g} N s (the robot weighs 2.7 kg); "
            f"got {text!r}"
        )
    return t, impulse


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="run a plan in Drake's physics and measure how well it is followed",
        description=(
            "Simulate a plan file in Drake (discrete MultibodyPlant, 1 ms step, contact with the "
            "plan's terrain) under a tracking controller, for K strides. Prints the metrics and "
            "writes DIR/sim.json (metrics + simulated trajectory), DIR/sim.html (animation with "
            "contact forces; the plan as a green ghost) and DIR/sim_tracking.png."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("plan", type=Path, help="a plan file written by `footfall plan`")
    p.add_argument(
        "--strides",
        type=number_in(1, MAX_STRIDES, whole=True),
        default=None,
        help=f"number of gait cycles K, 1-{MAX_STRIDES} (default: 5 for a periodic plan, else 1)",
    )
    p.add_argument(
        "--contact",
        choices=["point", "hydroelastic"],
        default="point",
        help="contact model: compliant point contact, or hydroelastic "
        "(rigid ground, compliant feet)",
    )
    p.add_argument(
        "--push",
        type=_push,
        metavar="TIME,IMPULSE",
        help="horizontal push on the body: start time [s], impulse [N s] "
        "(+ forward), spread over 0.01 s",
    )
    p.add_argument(
        "--friction",
        type=number_in(0.0, 10.0, open_lo=True),
        default=None,
        metavar="MU",
        help="simulated friction coefficient mu [-] (default: the plan's mu)",
    )
    p.add_argument(
        "--friction-scale",
        type=number_in(0.0, 100.0, open_lo=True),
        default=None,
        metavar="SCALE",
        help="simulated friction = SCALE x the plan's mu [-] (default: 1; not with --friction)",
    )
    p.add_argument(
        "--mass-error",
        type=number_in(-0.9, 10.0),
        default=0.0,
        metavar="FRACTION",
        help="simulated masses and inertias = (1 + FRACTION) x the URDF's [-] "
        "(the controller keeps the URDF's)",
    )
    p.add_argument(
        "--controller",
        choices=list(CONTROLLERS),
        help="time-varying LQR around the plan, inverse-dynamics "
        "feed-forward + joint PD, or joint PD on plans re-made from the measured state at "
        "every knot (mpc: NLP plans with --integration trapezoidal; about 10x slower "
        "than real time) (default: the plan's robot's, see `footfall robots`)",
    )
    p.add_argument(
        "--gain",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a gain of the chosen controller, repeatable; a tuple takes comma-separated "
        "numbers (e.g. --gain touch_height=0 --gain base_q=400,4e4,400). "
        + "; ".join(f"{name}: {', '.join(cls.names())}" for name, cls in CONTROLLERS.items())
        + " (units: footfall.sim.LqrGains, PdGains, MpcGains)",
    )
    p.add_argument(
        "--delay",
        type=number_in(0.0, 0.05, "s"),
        default=0.0,
        metavar="S",
        help="actuation delay [s], at most 0.05: each re-plan reaches the actuators S after "
        "the state it starts from was measured (--controller mpc only)",
    )
    p.add_argument(
        "--sensor-noise",
        action="store_true",
        help="Gaussian noise on the state each re-plan starts from (footfall.sim.SensorNoise: "
        "1 mm and 0.01 rad on the body, 0.002 rad on joints, 0.02 m/s and 0.1 rad/s on "
        "rates; --controller mpc only)",
    )
    p.add_argument(
        "--settle",
        type=number_in(0.0, 60.0, "s"),
        default=0.0,
        help="keep simulating this long after the last stride [s], at most 60",
    )
    p.add_argument("--out", type=Path, help="output folder (default: PLAN's folder / sim)")
    p.add_argument("--no-animation", action="store_true", help="skip the HTML animation")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG plot")
    p.add_argument("--strict", action="store_true", help="exit with status 1 if the robot falls")
    p.set_defaults(func=run)


def simulate_and_report(plan, out: Path, **options):
    """Run `plan` in Drake into the folder `out` (:func:`footfall.sim.run_and_save`
    with `options`), print its summary and the files written; the SimResult."""
    from footfall.sim import run_and_save

    result = run_and_save(plan, out, **options)
    print(result.summary())
    for path in result.files:
        print(f"wrote {path}")
    return result


def run(args) -> int:
    from footfall.plan import Plan

    if args.friction is not None and args.friction_scale is not None:
        raise ParameterError(
            "--friction (the simulated mu) and --friction-scale (a multiple of the plan's mu) "
            "say the same thing; give one"
        )
    plan = Plan.load(args.plan)
    controller = args.controller or plan.robot_model().controller
    gains = CONTROLLERS[controller].from_text(args.gain) if args.gain else None
    out = writable_folder(args.out or args.plan.parent / "sim")
    result = simulate_and_report(
        plan,
        out,
        html=not args.no_animation,
        plots=not args.no_figures,
        strides=args.strides,
        contact=args.contact,
        push=args.push,
        friction=args.friction,
        friction_scale=args.friction_scale,
        mass_error=args.mass_error,
        controller=controller,
        gains=gains,
        settle=args.settle,
        actuation_delay=args.delay,
        sensor_noise=SensorNoise() if args.sensor_noise else None,
    )
    return 1 if (args.strict and result.fell) else 0
