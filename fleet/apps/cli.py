"""The `fleet` command: run, serve, view, validate, thesis, manoeuvre, calibrate, sweep."""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import shutil
import signal
import sys
import time
import typing
from dataclasses import dataclass
from pathlib import Path

from fleet.config.links import OnboardSettings
from fleet.config.scenario import ScenarioError, load_scenario
from fleet.config.serving import MavlinkSettings, Nmea0183Settings
from fleet.schema import loopback_address
from vessels.catalog import CATALOG

# Exit statuses (README, "Commands"): 1 a run failed (a sweep: every run), 3 some of a sweep's runs.
EXIT_OK, EXIT_FAILED_RUN, EXIT_BAD_INPUT, EXIT_SOME_FAILED = 0, 1, 2, 3
SWEEP_FAILURES_SHOWN = 10
VIEW_WEB = ("127.0.0.1", 8080)  # fleet view's page
BOARD_IMPLEMENTATIONS = typing.get_args(OnboardSettings.model_fields["firmware"].annotation)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be greater than 0: {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more: {text!r}")
    return value


class CliError(Exception):
    """Bad input found by a command: one line, exit 2."""


@dataclass
class OutFolder:
    """A command's output folder, made ready by out_folder."""

    path: Path
    made: bool  # created by this command
    held_files: bool  # another run's files were there (--force)

    def take_back(self) -> None:
        """Removes what a command that failed to start wrote here; a folder that held files
        before (--force) is left as it is."""
        if self.held_files:
            return
        for child in self.path.iterdir():
            shutil.rmtree(child) if child.is_dir() else child.unlink()
        if self.made:
            self.path.rmdir()


def out_folder(given: str | None, default_name: str, force: bool) -> OutFolder:
    """The command's output folder, made ready: --out or runs/NAME-TIMESTAMP. A folder that
    holds files already is refused unless force (--force: write into it, replacing files
    of the same names)."""
    out = Path(given) if given else default_out_dir(default_name)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {out}: exists and is not a folder")
    held_files = out.is_dir() and any(out.iterdir())
    if held_files and not force:
        raise CliError(f"--out {out}: the folder is not empty (another run's?); "
                       "give --force to write into it anyway")
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".fleet-write-test"
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise CliError(f"--out {out}: cannot write there: {exc.strerror or exc}") from None
    return OutFolder(out, made, held_files)


def say_if_compiling() -> None:
    """The first run's wait explained: numba compiles the kernels once per source, and the
    world's step (fleet/sim/world.py), which every command here steps, is one of them."""
    from fleet.sim.world import _physics
    from links.compiled import is_cached

    if not is_cached(_physics):
        print("fleet: compiling kernels, first run only (a minute or two)", file=sys.stderr,
              flush=True)


def default_out_dir(name: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path("runs") / f"{name}-{stamp}"
    k = 1
    while out.exists():
        k += 1
        out = Path("runs") / f"{name}-{stamp}-{k}"
    return out


def _with_firmware(sc, firmware: str | None):
    """sc with its boards run by `firmware` (--firmware), or as it is."""
    if firmware is None:
        return sc
    onboard = sc.links.onboard.model_copy(update={"firmware": firmware})
    return sc.model_copy(update={"links": sc.links.model_copy(update={"onboard": onboard})})


def _with_marine(sc, args: argparse.Namespace):
    """sc with the command line's marine network options (--can-interface, --can-channel,
    --can-log, and fleet serve's --nmea0183...) in its nmea2000 and nmea0183 sections."""
    from fleet.config.scenario import with_sections

    sections = {}
    bus = {k: v for k, v in (("interface", args.can_interface), ("channel", args.can_channel),
                             ("log", True if args.can_log else None)) if v is not None}
    if bus:
        sections["nmea2000"] = bus
    n0183 = {k: v for k, v in (("address", getattr(args, "nmea0183", None)),
                               ("vessel", getattr(args, "nmea0183_vessel", None)),
                               ("steer", True if getattr(args, "nmea0183_steer", False)
                                else None)) if v is not None}
    if n0183:
        sections["nmea0183"] = n0183
    return with_sections(sc, "command line", **sections) if sections else sc


def cmd_run(args: argparse.Namespace) -> int:
    from fleet.apps.run import run_scenario
    from fleet.marine.network import MarineError
    from fleet.networked.firmware import FirmwareError
    from fleet.traffic.ships import TrafficError

    sc = load_scenario(args.scenario)
    update = {}
    if args.seed is not None:
        update["seed"] = args.seed
    if args.duration is not None:
        update["duration"] = args.duration
    sc = _with_marine(_with_firmware(sc.model_copy(update=update), args.firmware), args)
    folder = out_folder(args.out, sc.name, args.force)
    out = folder.path
    say_if_compiling()
    try:
        result = run_scenario(sc, out, progress=not args.quiet)
    except (ScenarioError, FirmwareError, MarineError, TrafficError) as exc:  # as it was built
        folder.take_back()
        if isinstance(exc, ScenarioError):
            raise
        print(f"fleet run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if result.status == "interrupted":
        print(f"fleet run: {result.error}; outputs so far in {out}", file=sys.stderr)
        return 130
    if result.status != "completed":
        print(f"fleet run: {result.error} (what was recorded is in {out})", file=sys.stderr)
        return EXIT_FAILED_RUN
    print(f"{sc.name}: {result.steps} steps, outputs in {out}")
    return EXIT_OK


def cmd_serve(args: argparse.Namespace) -> int:
    from fleet.apps.serve import Server, warm_up
    from fleet.networked.firmware import FirmwareError
    from fleet.traffic.ships import TrafficError

    sc = _with_marine(_with_firmware(load_scenario(args.scenario), args.firmware), args)
    ports = {k: v for k, v in (("tcp_base_port", 0 if args.no_tcp else args.tcp_base_port),
                               ("udp_base_port", args.udp_base_port)) if v is not None}
    if ports:
        sc = sc.model_copy(update={"mavlink": sc.mavlink.model_copy(update=ports)})
    folder = out_folder(args.out, sc.name, args.force)
    out = folder.path
    say_if_compiling()
    try:
        server = Server(sc, out, args.speedup, args.gcs, args.web, args.foxglove)
    except (OSError, ValueError, FirmwareError, TrafficError) as exc:
        folder.take_back()
        print(f"fleet serve: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    warm_up(sc)
    gcs = args.gcs or sc.mavlink.gcs
    for i, (v, sysid) in enumerate(zip(server.run.vessels, server.sysids, strict=True)):
        tcp = f", tcp 127.0.0.1:{sc.mavlink.tcp_base_port + 10 * i}" \
            if sc.mavlink.tcp_base_port else ""
        udp = server.transports.udp[i].getsockname()[1]
        print(f"sysid {sysid}: {v.id} ({v.type}) -> udp {gcs} from 127.0.0.1:{udp}{tcp}")
    for line in server.marine_banner():
        print(line)
    if server.station is not None:
        host, port = server.station.web.address
        print(f"station: http://{host}:{port}/")
    if server.foxglove is not None:
        print(f"foxglove: ws://{args.foxglove[0]}:{server.foxglove.port}")
    print(f"serving {sc.name} at {args.speedup:g}x; Ctrl-C stops; outputs in {out}", flush=True)
    wall = time.monotonic()
    result = server.serve(args.duration or math.inf)
    wall = time.monotonic() - wall
    t = result.metrics["duration_s"]
    print(f"{sc.name}: {result.status} at t={t:.1f} s ({t / wall:.3f}x real time), "
          f"outputs in {out}", flush=True)
    return EXIT_OK if result.status in ("completed", "interrupted") else EXIT_FAILED_RUN


def _gcs(text: str) -> str:
    """--gcs: checked by the scenario's own rule for mavlink.gcs (loopback HOST:PORT)."""
    try:
        MavlinkSettings(gcs=text)
    except ValueError as exc:
        reason = exc.errors()[0]["msg"] if hasattr(exc, "errors") else str(exc)
        raise argparse.ArgumentTypeError(
            f"a loopback HOST:PORT such as 127.0.0.1:14550 or localhost:14550: {text!r} "
            f"({reason})") from None
    return text


def _web(text: str) -> tuple[str, int]:
    """--web, --foxglove: a loopback HOST:PORT (nothing else is listened on)."""
    try:
        return loopback_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"a loopback HOST:PORT such as 127.0.0.1:8080: {text!r} ({exc})") from None


def cmd_repair(args: argparse.Namespace) -> int:
    from fleet.apps.repair import repair

    run_dir = Path(args.run_dir)
    if not (run_dir / "scenario.yaml").is_file():
        print(f"fleet repair: {run_dir}: not a run folder (no scenario.yaml)", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        done = repair(run_dir)
    except OSError as exc:
        print(f"fleet repair: {run_dir}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAILED_RUN
    for line in done or ["nothing to repair"]:
        print(f"{run_dir}: {line}")
    return EXIT_OK


def cmd_view(args: argparse.Namespace) -> int:
    from fleet.apps.repair import needs_repair, repair
    from fleet.station.view import Replay, ViewError

    try:
        if needs_repair(Path(args.run_dir)):  # a killed run's folder: made readable first
            for line in repair(Path(args.run_dir)):
                print(f"{args.run_dir}: {line} (repaired)")
        replay = Replay(Path(args.run_dir), args.web)
    except (ViewError, OSError, ValueError) as exc:
        print(f"fleet view: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    host, port = replay.web.address
    print(f"viewing {args.run_dir} ({replay.duration:.1f} s, {len(replay.ids)} vessels) at "
          f"http://{host}:{port}/; Ctrl-C stops", flush=True)
    try:
        replay.serve()
    except KeyboardInterrupt:
        pass
    return EXIT_OK


def _port(text: str) -> int:
    value = _seed(text)
    if not 0 < value <= 65000:
        raise argparse.ArgumentTypeError(f"a port from 1 to 65000: {text!r}")
    return value


def cmd_validate(args: argparse.Namespace) -> int:
    status = EXIT_OK
    for path in args.files:
        try:
            sc = load_scenario(path)
        except ScenarioError as exc:
            for problem in exc.problems:
                print(problem, file=sys.stderr)
            status = EXIT_BAD_INPUT
        else:
            print(f"{path}: ok ({len(sc.all_vessels())} vessels, {sc.duration:g} s)")
    return status


def cmd_schema(args: argparse.Namespace) -> int:
    from fleet.outputs.schema_doc import scenario_schema

    text = json.dumps(scenario_schema(), indent=2) + "\n"
    if args.out is None:
        sys.stdout.write(text)
        return EXIT_OK
    try:
        Path(args.out).write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"fleet schema: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"the scenario's JSON Schema: {args.out}")
    return EXIT_OK


def _benchmark(command: str, args: argparse.Namespace, run) -> tuple[Path, list] | int:
    """A benchmark command's run(out) into its output folder: (the folder, its results),
    or the exit code of a folder it cannot write."""
    out = out_folder(args.out, command, args.force).path
    say_if_compiling()
    try:
        return out, run(out)
    except OSError as exc:
        print(f"fleet {command}: cannot write {out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def cmd_manoeuvre(args: argparse.Namespace) -> int:
    from fleet.apps.manoeuvre import run_manoeuvres

    done = _benchmark("manoeuvre", args, lambda out: run_manoeuvres(
        out, [args.vessel] if args.vessel else None))
    if isinstance(done, int):
        return done
    out, results = done
    names = ", ".join(r["vessel"] for r in results)
    print(f"standard manoeuvres of {names}: {out / 'manoeuvres.json'}, {out / 'manoeuvres.md'}")
    return EXIT_OK


def cmd_colregs(args: argparse.Namespace) -> int:
    from fleet.apps.imazu import run_colregs

    done = _benchmark("colregs", args, lambda out: run_colregs(out, args.vessel, args.cases))
    if isinstance(done, int):
        return done
    out, results = done
    on = [r for r in results if r["avoidance"]]
    print(f"Imazu cases, {args.vessel}: {sum(r['passed'] for r in on)} of {len(on)} passed "
          f"with the COLREGs helm on, "
          f"{sum(r['passed'] for r in results if not r['avoidance'])} with it off: "
          f"{out / 'colregs.md'}, {out / 'colregs.json'}")
    return EXIT_OK


def _cases(text: str) -> list[int]:
    from fleet.apps.imazu import CASES

    try:
        cases = [int(c) for c in text.split(",")]
    except ValueError:
        cases = []
    if not cases or any(c not in CASES for c in cases):
        raise argparse.ArgumentTypeError(f"{text!r}: case numbers 1-{len(CASES)}, "
                                         "comma-separated")
    return cases


def cmd_calibrate(args: argparse.Namespace) -> int:
    from fleet.apps.calibrate import calibrate_scenario

    sc = load_scenario(args.scenario)
    folder = out_folder(args.out, f"calibrate-{sc.name}", args.force)
    out = folder.path
    try:
        doc = calibrate_scenario(sc, out, args.vessel, args.method)
    except ScenarioError:
        folder.take_back()
        raise
    except OSError as exc:
        print(f"fleet calibrate: cannot write {out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{len(doc['vessels'])} IMU sticks calibrated ({', '.join(doc['vessels'])}): "
          f"{out / 'calibration.json'}")
    return EXIT_OK


def cmd_thesis(args: argparse.Namespace) -> int:
    from fleet.apps.sweep import SweepError, parse_set
    from fleet.apps.thesis import run_thesis

    overrides = {}
    for text in args.set:
        try:
            o = parse_set(text)
        except SweepError as exc:
            print(f"fleet thesis: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if len(o.values) != 1:
            print(f"fleet thesis: --set {text!r}: one value (fleet sweep takes several)",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        overrides[o.path] = o.values[0]
    out = out_folder(args.out, "thesis", args.force).path
    say_if_compiling()
    rows = run_thesis(out, progress=not args.quiet, overrides=overrides)
    print(f"{len(rows)} thesis tests: {out / 'table.csv'}, {out / 'report.md'}")
    return EXIT_OK


def cmd_sweep(args: argparse.Namespace) -> int:
    from fleet.apps.sweep import SweepError, parse_set, run_sweep

    try:
        overrides = [parse_set(x) for x in args.set]
    except SweepError as exc:
        print(f"fleet sweep: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    load_scenario(args.scenario)  # a bad scenario is named before a folder is made
    if args.resume and not args.out:
        print("fleet sweep: --resume needs --out DIR, the sweep's folder", file=sys.stderr)
        return EXIT_BAD_INPUT
    folder = out_folder(args.out, f"sweep-{Path(args.scenario).stem}",
                        args.force or args.resume)
    out = folder.path
    say_if_compiling()
    try:
        rows = run_sweep(Path(args.scenario), overrides, args.repeats, out, args.scheduler,
                         args.workers, progress=not args.quiet, resume=args.resume)
    except SweepError as exc:
        folder.take_back()
        print(f"fleet sweep: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    failed = [r for r in rows if r.get("status") != "completed"]
    for r in failed[:SWEEP_FAILURES_SHOWN]:
        point = [f"{k[4:]}={v}" for k, v in r.items() if k.startswith("set.")]
        first = (str(r.get("error") or "").splitlines() or [""])[0]
        point.append(f"seed={r['seed']}")
        print(f"failed: {' '.join(point)}: {first}", file=sys.stderr)
    if len(failed) > SWEEP_FAILURES_SHOWN:
        print(f"... and {len(failed) - SWEEP_FAILURES_SHOWN} more failed runs "
              "(results.parquet has every error)", file=sys.stderr)
    print(f"{len(rows)} runs ({len(failed)} failed): {out / 'results.parquet'}")
    if not failed:
        return EXIT_OK
    return EXIT_FAILED_RUN if len(failed) == len(rows) else EXIT_SOME_FAILED


def _count(text: str) -> int:
    value = _seed(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more: {text!r}")
    return value


def _out_options(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--out", help=f"output folder (default {default}-TIMESTAMP)")
    p.add_argument("--force", action="store_true",
                   help="write into a --out folder that is not empty")


def _can_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--can-interface", choices=("virtual", "udp_multicast", "socketcan"),
                   help="put the vessels on an NMEA 2000 bus of this python-can interface "
                   "(default the scenario's nmea2000.interface; docs/marine.md)")
    p.add_argument("--can-channel", help="the bus's channel (virtual: a name, udp_multicast: "
                   "a group address, socketcan: can0...)")
    p.add_argument("--can-log", action="store_true", help="write the bus to can.log")


def _run_command(sub) -> None:
    """fleet run's arguments."""
    run = sub.add_parser("run", help="run a scenario and write its run folder")
    run.add_argument("scenario", help="scenario YAML file")
    _out_options(run, "runs/NAME")
    run.add_argument("--seed", type=_seed, help="override the scenario's seed")
    run.add_argument("--duration", type=_positive_float, help="override the duration, seconds")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--firmware", choices=BOARD_IMPLEMENTATIONS,
                     help="what runs the boards of networked vessels (default: the "
                     "scenario's links.onboard.firmware): python, the firmware as host "
                     "processes (sitl) or its AVR image under simavr; make firmware builds them")
    _can_options(run)
    run.set_defaults(func=cmd_run)


def _serve_command(sub) -> None:
    """fleet serve's arguments."""
    srv = sub.add_parser("serve", help="run a scenario in real time, every vessel a MAVLink "
                         "vehicle (docs/mavlink.md)")
    srv.add_argument("scenario", help="scenario YAML file")
    srv.add_argument("--speedup", type=_positive_float, default=1.0,
                     help="simulated seconds per wall-clock second (default 1)")
    srv.add_argument("--gcs", type=_gcs, help="where the vessels send their streams "
                     f"(default the scenario's mavlink.gcs, {_default(MavlinkSettings, 'gcs')})")
    _out_options(srv, "runs/NAME")
    srv.add_argument("--duration", type=_positive_float,
                     help="stop after this many simulated seconds (default: at Ctrl-C)")
    srv.add_argument("--firmware", choices=BOARD_IMPLEMENTATIONS,
                     help="what runs the boards of networked vessels, as for run")
    srv.add_argument("--tcp-base-port", type=_port, metavar="N",
                     help="vessel i serves TCP on N + 10 i (default the scenario's "
                     f"mavlink.tcp_base_port, {_default(MavlinkSettings, 'tcp_base_port')})")
    srv.add_argument("--no-tcp", action="store_true", help="no TCP servers")
    srv.add_argument("--udp-base-port", type=_port, metavar="N",
                     help="vessel i's UDP socket on N + i (default: a free port each)")
    _can_options(srv)
    srv.add_argument("--nmea0183", metavar="HOST:PORT", help="NMEA 0183 over IP: vessel k's "
                     "sentences on a TCP server at HOST:PORT + k and as UDP datagrams to it "
                     f"(default {_default(Nmea0183Settings, 'address')}; docs/marine.md)")
    srv.add_argument("--nmea0183-vessel", metavar="ID", help="only this vessel, on PORT")
    srv.add_argument("--nmea0183-steer", action="store_true", help="an RMB from a TCP "
                     "client (a chart plotter's autopilot) sends that vessel to its destination")
    srv.add_argument("--web", type=_web, metavar="HOST:PORT", help="the operator station: "
                     "a live map of the fleet and the thesis GUI's controls in a browser page "
                     "at http://HOST:PORT/ (docs/station.md)")
    srv.add_argument("--foxglove", type=_web, metavar="HOST:PORT", help="the fleet live on "
                     "the Foxglove WebSocket protocol (positions as LocationFix, tracks and "
                     "routes as GeoJSON; docs/station.md)")
    srv.set_defaults(func=cmd_serve)


def _view_command(sub) -> None:
    """fleet view's arguments."""
    vw = sub.add_parser("view", help="replay a finished run folder in the station's page "
                        "(docs/station.md)")
    vw.add_argument("run_dir", help="a run folder (fleet run --out, fleet serve --out)")
    vw.add_argument("--web", type=_web, metavar="HOST:PORT", default=VIEW_WEB,
                    help=f"where the page is served (default {VIEW_WEB[0]}:{VIEW_WEB[1]})")
    vw.set_defaults(func=cmd_view)


def _validate_command(sub) -> None:
    """fleet validate's arguments."""
    val = sub.add_parser("validate", help="check scenario files without running them")
    val.add_argument("files", nargs="+", help="scenario YAML files")
    val.set_defaults(func=cmd_validate)


def _repair_command(sub) -> None:
    """fleet repair's arguments."""
    rep = sub.add_parser("repair", help="make a killed run's folder readable: its tracks and "
                         "links from what was on disk, metrics.json marked killed")
    rep.add_argument("run_dir", help="a run folder")
    rep.set_defaults(func=cmd_repair)


def _schema_command(sub) -> None:
    """fleet schema's arguments."""
    sch = sub.add_parser("schema", help="write the scenario files' JSON Schema (for YAML "
                         "editors: docs/scenarios.md)")
    sch.add_argument("--out", metavar="FILE", help="write it here (default: standard output)")
    sch.set_defaults(func=cmd_schema)


def _sweep_command(sub) -> None:
    """fleet sweep's arguments."""
    sw = sub.add_parser("sweep", help="a grid of overrides x seeds on Dask distributed")
    sw.add_argument("scenario", help="scenario YAML file")
    sw.add_argument("--set", action="append", default=[], metavar="PATH=V1,V2,...",
                    help="override a scenario field with each value in turn (repeatable)")
    sw.add_argument("--repeats", type=_count, default=1, help="seeds per grid point")
    _out_options(sw, "runs/sweep-NAME")
    sw.add_argument("--scheduler", help="a Dask scheduler address (default: a LocalCluster)")
    sw.add_argument("--workers", type=_count, default=2, help="LocalCluster worker processes")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.add_argument("--resume", action="store_true", help="go on with the sweep in --out "
                    "DIR: its completed runs kept, the others (cancelled, failed) run")
    sw.set_defaults(func=cmd_sweep)


def _manoeuvre_command(sub) -> None:
    """fleet manoeuvre's arguments."""
    mn = sub.add_parser("manoeuvre", help="the IMO standard manoeuvres of the vessel types, run "
                        "on the world: turning circles, zig-zags, acceleration, coast-down")
    mn.add_argument("--vessel", choices=sorted(CATALOG), help="one type (default: all)")
    _out_options(mn, "runs/manoeuvre")
    mn.set_defaults(func=cmd_manoeuvre)


def _colregs_command(sub) -> None:
    """fleet colregs's arguments."""
    col = sub.add_parser("colregs", help="Imazu's 22 encounter cases with the COLREGs helm on "
                         "and off: distances, CPAs, rule scores, passed or failed, pictures")
    col.add_argument("--vessel", choices=sorted(CATALOG), default="rescuerunner",
                     help="the type of the own vessel and its targets (default rescuerunner)")
    col.add_argument("--cases", type=_cases, help="some cases, e.g. 1,5,12 (default all)")
    _out_options(col, "runs/colregs")
    col.set_defaults(func=cmd_colregs)


def _calibrate_command(sub) -> None:
    """fleet calibrate's arguments."""
    cal = sub.add_parser("calibrate", help="the thesis's IMU calibration (4.3) on the "
                         "sticks of a scenario's Rescuerunner boards: constants and pictures")
    cal.add_argument("scenario", help="scenario YAML file")
    cal.add_argument("--vessel", help="one vessel's board (default: every Rescuerunner's)")
    cal.add_argument("--method", choices=("ellipsoid", "thesis"), default="ellipsoid",
                     help="the magnetometer's fit: a least-squares ellipsoid (default) or the "
                     "thesis's min/max per axis (Eqs. 4.7-4.12)")
    _out_options(cal, "runs/calibrate-NAME")
    cal.set_defaults(func=cmd_calibrate)


def _thesis_command(sub) -> None:
    """fleet thesis's arguments."""
    th = sub.add_parser("thesis", help="run the twelve simulation tests of thesis Table 6.1")
    _out_options(th, "runs/thesis")
    th.add_argument("--quiet", action="store_true", help="no progress bars")
    th.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="override a field of every test, e.g. vessels.rr.autopilot.state="
                    "estimated (repeatable)")
    th.set_defaults(func=cmd_thesis)


def _default(section, field: str):
    """A scenario field's default, as the schema declares it (for the options' help)."""
    return section.model_fields[field].default


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fleet", description=(
        "Multi-vessel simulator for autonomous Rescuerunners following a lead rescue boat."))
    p.add_argument("--version", action="version",
                   version=f"fleet {importlib.metadata.version('fleet')}")
    sub = p.add_subparsers(dest="command", required=True)

    _run_command(sub)
    _serve_command(sub)
    _view_command(sub)
    _repair_command(sub)
    _validate_command(sub)
    _schema_command(sub)
    _sweep_command(sub)
    _manoeuvre_command(sub)
    _colregs_command(sub)
    _calibrate_command(sub)
    _thesis_command(sub)
    for sp in sub.choices.values():
        sp.set_defaults(subparser=sp)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # told by the subcommand, with its usage, not by fleet's
        args.subparser.error(f"unrecognized arguments: {' '.join(unknown)}")
    # Ctrl-C (SIGINT) stops every command, even one started where SIGINT is ignored (a
    # background job of a non-interactive shell: a script's `fleet serve ... &`, a CI job),
    # where Python would otherwise leave it ignored and `kill -INT` would do nothing.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return args.func(args)
    except ScenarioError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    except CliError as exc:
        print(f"fleet {args.command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("fleet: interrupted; what had finished is written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
