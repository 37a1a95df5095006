#!/usr/bin/env python3
"""Fly the VTVL rocket through the ROS 2 node graph: sim, controller and recorder as separate processes.

    scripts/run_sil.py                           # the mission: pad -> ascent -> coast -> landing burn -> rest,
                                                 # lqr_d_td on the RIEKF with trajectory guidance, recorded
    scripts/run_sil.py --guidance ignition       # the same with the 5.1 optimal-ignition scheme
    scripts/run_sil.py --seed 3 --wind-speed 2 --summary-json out.json
    scripts/run_sil.py --controller none         # no GNC: the ballistic flight of the airframe (nav, guidance off)
    scripts/run_sil.py --controller open_loop --open-loop fire_landing_at_s=8.0
    scripts/run_sil.py --guidance none           # the controller holding upright, no landing burn
    scripts/run_sil.py --config my_vehicle.yaml --set airframe.dry_mass_kg=0.8

Defaults: --controller lqr_d_td (the best law of the control comparison), --nav riekf and --guidance trajectory
when the controller is a feedback law; with --controller none or open_loop, --nav and --guidance default to none.

Exit status: 0 completed flight, 1 failed run (a node died, wall-clock timeout), 2 bad configuration,
3 graph did not connect, 4 aborted by a fault, 130/143 interrupted (SIGINT/SIGTERM).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()


from vtvl_bringup.launch import sil  # noqa: E402
from vtvl_common.params import key_value  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0, help="run seed (sensor noise, turbulence); default 0")
    ap.add_argument(
        "--config",
        type=Path,
        action="append",
        default=[],
        metavar="FILE",
        help="ROS 2 parameter file(s) overriding the reference vehicle (vtvl_sim: ros__parameters:)",
    )
    ap.add_argument(
        "--set",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one vehicle parameter, e.g. wind.turbulence_intensity_m_s=1.0",
    )
    ap.add_argument(
        "--plant-set",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="vehicle parameter of the plant only: guidance and control keep the nominal value (a dispersed "
        "vehicle, e.g. landing_motor.thrust_scale=0.97; the mission campaign prints its failures this way)",
    )
    ap.add_argument(
        "--controller",
        default=sil.DEFAULT_CONTROLLER,
        metavar="NAME",
        help="none (zero command), open_loop (a command profile node), a control law (--list-controllers) "
        f"or package.module:Class (your ControlLaw); feedback laws need --nav; default {sil.DEFAULT_CONTROLLER}",
    )
    ap.add_argument("--list-controllers", action="store_true", help="print the controller names, one per line")
    ap.add_argument(
        "--control-set",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="controller parameter, e.g. lqr.error_scale=0.02 or loop.max_tilt_cmd_rad=0.1",
    )
    ap.add_argument(
        "--nav",
        default=None,
        choices=sil.NAVS,
        help="navigation node: none, truth (pass-through of /truth/odom), riekf (paper 6.4), ekf (6.3); default riekf "
        "with a feedback law, else none",
    )
    ap.add_argument(
        "--nav-set",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="navigation parameter, e.g. baro.noise_std_pa=3.0 (default: matched to the vehicle's sensors)",
    )
    ap.add_argument(
        "--guidance",
        default=None,
        choices=sil.GUIDANCE,
        help="guidance node: none (upright setpoint, no landing burn), trajectory (paper 5.2: landing trajectory "
        "optimisation, the fire instant included), ignition (5.1: optimal ignition time, vertical burn); needs "
        "a --controller law; default trajectory with a feedback law, else none",
    )
    ap.add_argument(
        "--guidance-set",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="guidance parameter, e.g. trajectory.max_tilt_rad=0.3 or ascent.max_tilt_rad=0.05",
    )
    ap.add_argument("--gnss", action="store_true", help="carry a GNSS receiver (vehicle gnss.enabled) and use it")
    ap.add_argument(
        "--open-loop",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="open_loop node parameter, e.g. fire_landing_at_s=8.5 or moment_amplitude_nm=[0.01,0,0]",
    )
    ap.add_argument("--wind-speed", type=float, metavar="M_S", help="steady wind speed at 10 m (m/s)")
    ap.add_argument("--bag", type=Path, metavar="DIR", help="bag directory (default: <run dir>/bag)")
    ap.add_argument("--no-bag", action="store_true", help="do not record")
    ap.add_argument("--run-dir", type=Path, metavar="DIR", help="run folder (default: runs/<date>-<time>-seed<N>)")
    ap.add_argument("--summary-json", type=Path, metavar="FILE", help="also write the summary here")
    ap.add_argument("--max-time", type=float, metavar="S", help="end the flight at this sim time")
    ap.add_argument(
        "--lockstep-timeout",
        type=float,
        default=2.0,
        metavar="S",
        help="wall-clock wait for a tick's inputs before it is a fault (default 2; tick 0 waits at least 10)",
    )
    ap.add_argument("--on-timeout", choices=("continue", "abort"), default="continue")
    ap.add_argument("--wall-timeout", type=float, default=600.0, metavar="S", help="give up after this wall time")
    ap.add_argument("--realtime", action="store_true", help="free-running mode paced by the wall clock")
    ap.add_argument("--plot", action="store_true", help="write PNG plots of the bag into <run dir>/plots")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="SPEC",
        help="inject a fault TARGET:KIND[=SIZE]@START[+DURATION], repeatable ('--fault help' lists; docs/faults.md)",
    )
    a = ap.parse_args(argv)
    if "help" in a.fault:
        from vtvl_common import faults

        print(faults.__doc__.strip() + "\n\nTargets and kinds:\n" + faults.describe_kinds())
        return 0
    a.nav, a.guidance = sil.resolve_defaults(a.controller, a.nav, a.guidance)
    if a.list_controllers:
        print("\n".join(sil.CONTROLLERS))
        return 0

    overrides = dict(a.set)
    if a.wind_speed is not None:
        overrides["wind.speed_m_s"] = a.wind_speed
    if a.gnss:
        overrides["gnss.enabled"] = True
    if a.max_time is not None:
        overrides["integration.max_time_s"] = a.max_time
    opts = sil.SilOptions(
        seed=a.seed,
        config_files=a.config,
        overrides=overrides,
        controller=a.controller,
        nav=a.nav,
        nav_overrides=dict(a.nav_set),
        open_loop=dict(a.open_loop),
        control_overrides=dict(a.control_set),
        guidance=a.guidance,
        guidance_overrides=dict(a.guidance_set),
        plant_overrides=dict(a.plant_set),
        bag=a.bag,
        record=not a.no_bag,
        run_dir=a.run_dir,
        summary_json=a.summary_json,
        lockstep_timeout_s=a.lockstep_timeout,
        on_timeout=a.on_timeout,
        wall_timeout_s=a.wall_timeout,
        realtime=a.realtime,
        progress=not a.quiet and sys.stderr.isatty(),
        faults=list(a.fault),
    )
    rc, summary = sil.run(opts)
    if rc == sil.EXIT_CONFIG:
        print(f"run_sil: configuration error: {summary['error']}", file=sys.stderr)
        return rc
    print(sil.format_summary(summary))
    if a.plot and summary.get("bag") and rc == 0:
        from vtvl_bringup.report.plot import plot_bag

        out = Path(summary["run_dir"]) / "plots"
        files = plot_bag(Path(summary["bag"]), out)
        print(f"plots: {len(files)} PNG files in {out}")
    if a.summary_json:
        print(f"summary: {a.summary_json}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
