"""``fwuav fly``: a headless free-flight run of a thesis case."""
from __future__ import annotations


from fwuav_mj.commands.common import bounded, write_json

HELP = "free flight of a thesis case in MuJoCo (headless), with a summary"
DESCRIPTION = """\
Fly the vehicle headless in MuJoCo with the per-strip lifting-line aero in the
passive callback. Cases (thesis chapter 5): tailless (2.85 Hz), trim-3hz,
climb-3.5hz, freeflight-4.7hz; every input can be overridden.

Units: speeds m/s, angles deg (pitch and AoA nose up +, tail angle trailing
edge down +), frequency Hz, times s. Means in the summary are over the last 5
flap cycles (window_s). Status: ok, diverged, ground, interrupted.

Exit status: 0 ok or ground, 1 diverged or interrupted, 2 bad input, 4 the
run flew (its summary is printed) but its log could not be finished (the
line on stderr says why; `fwuav recover` rewrites what was flushed)."""

CASES = ("tailless", "trim-3hz", "climb-3.5hz", "freeflight-4.7hz")


def add_flight_arguments(p, duration_default_help="the case's"):
    """Options shared by fly, bench and other commands that fly a case."""
    p.add_argument("--case", default="trim-3hz", metavar="NAME",
                   help=f"flight case: {', '.join(CASES)} (default trim-3hz)")
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default models/cleo11/cleo11.toml)")
    p.add_argument("--freq", type=bounded("freq", 0.0, 50.0, "Hz", low_open=True), metavar="HZ",
                   help="flapping frequency, Hz (0 < f <= 50)")
    p.add_argument("--speed", type=bounded("speed", 0.0, 100.0, "m/s"), metavar="MPS",
                   help="initial airspeed V0, m/s (0 ... 100)")
    p.add_argument("--aoa", type=bounded("aoa", -90.0, 90.0, "deg"), metavar="DEG",
                   help="initial angle of attack alpha0, deg")
    p.add_argument("--pitch", type=bounded("pitch", -90.0, 90.0, "deg"), metavar="DEG",
                   help="initial pitch theta0, deg (default: equal to alpha0, as the thesis)")
    p.add_argument("--tail-pitch", type=bounded("tail-pitch", -45.0, 45.0, "deg"), metavar="DEG",
                   help="tail setting angle theta_ti, deg (default: the vehicle file's, -16)")
    p.add_argument("--no-tail", action="store_true", help="fly without the tail")
    p.add_argument("--duration", type=bounded("duration", 0.0, 3600.0, "s", low_open=True), metavar="S",
                   help=f"simulated time, s (0 < T <= 3600; default {duration_default_help})")
    p.add_argument("--dt", type=bounded("dt", 0.0, 0.01, "s", low_open=True), default=1e-3, metavar="S",
                   help="MuJoCo timestep, s (0 < dt <= 0.01, default 0.001)")
    p.add_argument("--strips", type=bounded("strips", 4, 2000, integer=True), metavar="N",
                   help="strips per wing (default: the vehicle file's, 50)")
    p.add_argument("--altitude", type=bounded("altitude", 0.0, 1e5, "m", low_open=True), default=100.0,
                   metavar="M", help="initial altitude of the centre of mass, m (default 100)")
    p.add_argument("--integrator", choices=("implicitfast", "rk4"), default="implicitfast",
                   help="MuJoCo integrator (default implicitfast: one aero evaluation a step; rk4: four, "
                        "fourth-order accurate, needs --dt <= 0.00025)")
    p.add_argument("--inertia", choices=("multibody", "rigid"), default="multibody",
                   help="multibody (default): massive wings on driven hinges; rigid: the thesis' one body of "
                        "constant inertia, wings kinematic, eq 3.18 inertia force and eq 5.7 CG shift applied")
    p.add_argument("--pitch-damping", action="store_true",
                   help="rigid only: the -q_dot I_yy term of thesis eq 5.17 (off by default)")
    p.add_argument("--pitch-rate-damping", type=bounded("pitch-rate-damping", 0.0, 10.0, "N m s/rad"),
                   default=0.0, metavar="NMS",
                   help="a pitch-rate damping moment -c q, N m s/rad, as the thesis added to its tail-less case "
                        "(section 5.1.3; its form is not given there). Default 0")
    p.add_argument("--hold-altitude", type=bounded("hold-altitude", 0.0, 1e5, "m", low_open=True), nargs="?",
                   const=-1.0, default=None, metavar="M",
                   help="hold this altitude, m, with the tail (PI on altitude and pitch; without M: the start "
                        "altitude). Gains in fwuav_mj/control.py")
    p.add_argument("--no-aero", action="store_true", help="no aerodynamic forces (inertia and gravity only)")
    p.add_argument("--no-gravity", action="store_true", help="switch gravity off")


def config_from_args(vehicle, args, **extra):
    from fwuav_mj.sim.simulation import FlightConfig
    overrides = dict(freq_hz=args.freq, speed_mps=args.speed, aoa_deg=args.aoa, pitch_deg=args.pitch,
                     tail_pitch_deg=args.tail_pitch, duration_s=args.duration, dt_s=args.dt,
                     strips=args.strips, altitude_m=args.altitude, integrator=args.integrator,
                     inertia=args.inertia, pitch_damping_eq517=args.pitch_damping,
                     pitch_rate_damping_nms=args.pitch_rate_damping)
    if getattr(args, "hold_altitude", None) is not None:
        overrides["hold_altitude_m"] = args.altitude if args.hold_altitude == -1.0 else args.hold_altitude
    if args.no_tail:
        overrides["with_tail"] = False
    if args.no_aero:
        overrides["aero"] = False
    if args.no_gravity:
        overrides["gravity"] = False
    overrides.update(extra)
    return FlightConfig.from_case(vehicle, args.case, **overrides)


def add_arguments(p):
    add_flight_arguments(p)
    p.add_argument("--summary-json", metavar="PATH", help="write the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no printed summary")
    p.add_argument("--no-log", action="store_true", help="write no MCAP log")
    p.add_argument("--log", metavar="PATH", help="MCAP log file (default logs/<case>-<UTC time>.mcap)")
    add_log_rate_arguments(p)


def add_log_rate_arguments(p):
    p.add_argument("--log-rate", type=bounded("log-rate", 0.0, 10000.0, "Hz", low_open=True), default=500.0,
                   metavar="HZ", help="rate of /state, /wings, /tail, Hz (default 500; at most one per step)")
    p.add_argument("--strip-rate", type=bounded("strip-rate", 0.0, 10000.0, "Hz", low_open=True), default=100.0,
                   metavar="HZ", help="rate of /wings/strips (per-strip loads), Hz (default 100)")
    p.add_argument("--tf-rate", type=bounded("tf-rate", 0.0, 10000.0, "Hz", low_open=True), default=60.0,
                   metavar="HZ", help="rate of /tf (3D view), Hz (default 60)")


def format_summary(s: dict) -> str:
    """The summary as a few aligned lines a person can read."""
    def f(key, unit, fmt="{:.3f}"):
        v = s.get(key)
        return "n/a" if v is None else fmt.format(v) + (f" {unit}" if unit else "")
    lines = [
        f"status      {s['status']}: {s.get('message', '')}",
        f"case        {s.get('case')}, {f('duration_s', 's', '{:.2f}')} simulated, "
        f"means over the last {f('window_s', 's', '{:.2f}')}",
        f"airspeed    {f('mean_airspeed_mps', 'm/s')}",
        f"pitch       {f('mean_pitch_deg', 'deg', '{:.2f}')}   AoA {f('mean_aoa_deg', 'deg', '{:.2f}')}   "
        f"flight path {f('mean_flight_path_deg', 'deg', '{:.2f}')}",
        f"tail angle  {f('mean_tail_angle_deg', 'deg', '{:.2f}')}",
        f"climb rate  {f('mean_climb_rate_mps', 'm/s')}   altitude change {f('altitude_change_m', 'm', '{:.2f}')}",
        f"CG          start {_vec(s.get('cg_start_m'))} m, end {_vec(s.get('cg_end_m'))} m",
        f"speed       {f('realtime_factor', 'x real time', '{:.1f}')} ({f('wall_time_s', 's wall', '{:.2f}')})",
    ]
    return "\n".join(lines)


def _vec(v):
    return "n/a" if v is None else "(" + ", ".join("n/a" if x is None else f"{x:.3f}" for x in v) + ")"


def run(args) -> int:
    import sys

    from fwuav_mj.vehicle import load_vehicle
    from fwuav_mj.sim.simulation import STATUS_OK, Simulation

    if not args.no_log:
        from fwuav_mj.logs.sink import prestart
        prestart()   # the writer process starts while the model is built
    vehicle = load_vehicle(args.vehicle)
    config = config_from_args(vehicle, args)
    sim = Simulation(vehicle, config)
    logger = None
    if not args.no_log:
        from fwuav_mj.logs.writer import FlightLogger, default_log_path
        path = args.log or default_log_path(config.case)
        overrides = {k: v for k, v in vars(args).items() if k not in ("_run", "command") and v not in (None, False)}
        logger = FlightLogger(sim, path, rate_hz=args.log_rate, strip_rate_hz=args.strip_rate,
                              rate_3d_hz=args.tf_rate, extra_config=dict(overrides=overrides))
    from fwuav_mj.logs.sink import LogWriteError
    try:
        result = sim.run(progress=None if not args.quiet else False,
                         on_step=logger.on_step if logger else None)
    except BaseException as exc:
        if logger:
            try:
                logger.abort(f"run failed: {type(exc).__name__}: {exc}")
            except LogWriteError as log_exc:   # report it, but the run's own error is the one raised
                print(f"fwuav fly: {log_exc}", file=sys.stderr)
        raise
    log_error = None
    if logger:
        try:
            logger.finish(result)
        except LogWriteError as exc:
            log_error = exc
    summary = result.summary()
    if args.summary_json:
        write_json(args.summary_json, summary)
    if not args.quiet:
        print(format_summary(summary))
        if logger:
            print(f"log         {logger.path}" + ("  (INCOMPLETE, see below)" if log_error else ""))
    elif summary["status"] != STATUS_OK:
        print(f"fwuav fly: {summary['status']}: {summary['message']}", file=sys.stderr)
    if log_error is not None:
        print(f"fwuav fly: {log_error}", file=sys.stderr)
        return 4
    return 0 if summary["status"] in (STATUS_OK, "ground") else 1
