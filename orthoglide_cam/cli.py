"""The command line: a thin shell over the core.

Each command gathers its options, calls the core, and maps errors to the documented exit codes
in one place (:func:`main`): 0 success, 1 the program cannot run within the machine's limits,
2 bad input or usage. Errors are one line on stderr, never a traceback.
"""

from __future__ import annotations

import json
import math
import sys
from importlib import resources
from pathlib import Path

import click
import numpy as np

from . import __version__
from .errors import ExitCode, InputError, OrthoglideError
from .machine import JOINT_NAMES, Machine, load_machine, machine_to_toml

DEG = 180.0 / math.pi

machine_option = click.option(
    "--machine", "machine_file", type=click.Path(dir_okay=False), default=None, metavar="FILE",
    help="Machine description (TOML) laid over the built-in Orthoglide 5-axis; see `orthoglide-cam machine`.",
)


def _machine(path: str | None) -> Machine:
    return load_machine(path)


class _Group(click.Group):
    """Maps the package's errors to exit codes with a one-line message."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except OrthoglideError as e:
            click.echo(f"orthoglide-cam: {e}", err=True)
            ctx.exit(int(e.exit_code))
        except OSError as e:
            name = getattr(e, "filename", None)
            where = f"{name}: " if name else ""
            click.echo(f"orthoglide-cam: {where}{e.strerror or e}", err=True)
            ctx.exit(int(ExitCode.BAD_INPUT))


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="orthoglide-cam")
def cli():
    """G-code in, checked joint tables for the Orthoglide 5-axis out.

    \b
    Examples:
      orthoglide-cam demo -o out                 # the paper's linear trajectory
      orthoglide-cam convert part.ngc -o out     # table + summary + plots
      orthoglide-cam check part.ngc              # verdict, cycle time, peak ratios
      orthoglide-cam ik 140 130 60 20 0          # tip in mm, angles in deg
      orthoglide-cam machine > my.toml           # the active machine, to edit

    Exit codes: 0 success; 1 the program cannot run within the machine's limits;
    2 bad input or usage. Units: G-code and human output in mm and deg; tables in SI.
    """


# --- ik / fk -------------------------------------------------------------------------------


def _pose_report(m: Machine, pose: np.ndarray) -> dict:
    """Joints, wrist centre and every range check of one pose (SI in, human units out)."""
    kin = m.kinematics()
    sol = kin.solve_inverse(pose[None, :])
    c = sol.wrist_centre[0]
    problems = []
    lo, hi = np.array(m.wrist_centre_min_m), np.array(m.wrist_centre_max_m)
    for i, ax in enumerate("xyz"):
        if not lo[i] - 1e-12 <= c[i] <= hi[i] + 1e-12:
            problems.append(f"wrist centre {ax} = {c[i] * 1e3:.4f} mm outside [{lo[i] * 1e3:.2f}, {hi[i] * 1e3:.2f}] mm")
    for name, v, rng in (("alpha", pose[3], m.alpha_range_rad), ("beta", pose[4], m.beta_range_rad)):
        if not rng[0] - 1e-12 <= v <= rng[1] + 1e-12:
            problems.append(f"{name} = {v * DEG:.4f} deg outside [{rng[0] * DEG:.2f}, {rng[1] * DEG:.2f}] deg")
    out = {
        "tip_mm": [float(v * 1e3) for v in pose[:3]],
        "alpha_deg": float(pose[3] * DEG),
        "beta_deg": float(pose[4] * DEG),
        "wrist_centre_mm": [float(v * 1e3) for v in c],
        "reachable": bool(sol.reachable[0]),
    }
    if sol.reachable[0]:
        q = sol.q[0]
        out["theta_deg"] = [float(q[0] * DEG), float(q[1] * DEG)]
        out["rho_mm"] = [float(v * 1e3) for v in q[2:]]
        out["leg_margin"] = float(sol.leg_margin[0])
        qmin, qmax = m.joint_min, m.joint_max
        for j, name in enumerate(JOINT_NAMES):
            if not qmin[j] - 1e-12 <= q[j] <= qmax[j] + 1e-12:
                k, unit = (DEG, "deg") if j < 2 else (1e3, "mm")
                problems.append(f"{name} = {q[j] * k:.4f} {unit} outside [{qmin[j] * k:.4f}, {qmax[j] * k:.4f}] {unit}")
        if sol.leg_margin[0] < m.singularity_margin_min:
            problems.append(f"leg margin {sol.leg_margin[0]:.3f} below {m.singularity_margin_min}")
    else:
        problems.insert(0, "out of reach of the legs (no inverse solution)")
    out["problems"] = problems
    out["within_limits"] = not problems
    return out


def _print_pose(r: dict) -> None:
    if "theta_deg" in r:
        click.echo(f"theta   = ({r['theta_deg'][0]:.4f}, {r['theta_deg'][1]:.4f}) deg")
        click.echo("rho     = ({:.4f}, {:.4f}, {:.4f}) mm".format(*r["rho_mm"]))
    click.echo("tip     = ({:.4f}, {:.4f}, {:.4f}) mm, alpha = {:.4f} deg, beta = {:.4f} deg".format(
        *r["tip_mm"], r["alpha_deg"], r["beta_deg"]))
    click.echo("wrist centre = ({:.4f}, {:.4f}, {:.4f}) mm".format(*r["wrist_centre_mm"]))
    if r["problems"]:
        for p in r["problems"]:
            click.echo(f"OUT OF LIMITS: {p}")
    else:
        click.echo("within the workspace and every joint range")


def _five_values(*names: str):
    """A command of five numbers (negative ones are values, not options), --json and --machine."""

    def decorate(f):
        f = click.option("--json", "as_json", is_flag=True, help="Print JSON.")(machine_option(f))
        for name in reversed(names):
            f = click.argument(name, type=float)(f)
        return cli.command(context_settings={"ignore_unknown_options": True})(f)

    return decorate


@_five_values("x", "y", "z", "a", "b")
def ik(x, y, z, a, b, as_json, machine_file):
    """Joints of a tool pose: tip X Y Z in mm, orientation A B in deg.

    \b
    Example:
      orthoglide-cam ik 140 130 60 20 0
      -> rho = (898.6075, 858.3614, 884.0849) mm, theta = (20, 0) deg
    Exit code 1 when the pose is out of the workspace or a joint out of range.
    """
    m = _machine(machine_file)
    r = _pose_report(m, np.array([x / 1e3, y / 1e3, z / 1e3, a / DEG, b / DEG]))
    click.echo(json.dumps(r, indent=2)) if as_json else _print_pose(r)
    sys.exit(0 if r["within_limits"] else int(ExitCode.INFEASIBLE))


@_five_values("theta1", "theta2", "rho1", "rho2", "rho3")
def fk(theta1, theta2, rho1, rho2, rho3, as_json, machine_file):
    """Tool pose of joints: THETA1 THETA2 in deg, RHO1 RHO2 RHO3 in mm.

    \b
    Example:
      orthoglide-cam fk 20 0 898.6075 858.3614 884.0849
      -> tip = (140, 130, 60) mm, alpha = 20 deg, beta = 0 deg
    Exit code 1 when the legs cannot close or the pose is out of limits.
    """
    from .kinematics import UnreachableError

    m = _machine(machine_file)
    q = np.array([theta1 / DEG, theta2 / DEG, rho1 / 1e3, rho2 / 1e3, rho3 / 1e3])
    try:
        pose = m.kinematics().forward(q[None, :])[0]
    except UnreachableError:
        msg = "no assembly: these joint values do not close the legs"
        click.echo(json.dumps({"reachable": False, "problems": [msg], "within_limits": False}) if as_json else f"OUT OF LIMITS: {msg}")
        sys.exit(int(ExitCode.INFEASIBLE))
    r = _pose_report(m, pose)
    click.echo(json.dumps(r, indent=2)) if as_json else _print_pose(r)
    sys.exit(0 if r["within_limits"] else int(ExitCode.INFEASIBLE))


@cli.command("machine")
@machine_option
def machine_cmd(machine_file):
    """Print the active machine description as TOML (save it, edit it, pass it with --machine)."""
    click.echo(machine_to_toml(_machine(machine_file)), nl=False)


# --- convert / check / demo ----------------------------------------------------------------


def _parse_origin(value: str | None):
    if value is None:
        return (0.0, 0.0, 0.0)
    parts = value.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise click.BadParameter(f"expected X,Y,Z in mm, got {value!r}") from None
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise click.BadParameter(f"expected X,Y,Z in mm, got {value!r}")
    return tuple(v / 1e3 for v in vals)


def planning_options(f):
    opts = [
        click.option("--planner", type=click.Choice(["optimal", "paper"]), default="optimal", show_default=True,
                     help="optimal: fastest time law within every joint limit; paper: the paper's planner "
                          "(feed held, then time scaling)."),
        click.option("--rate", "rate_hz", type=click.FloatRange(min=1.0), default=None, metavar="HZ",
                     help="Controller sample rate [Hz]; default: the machine's (1500)."),
        click.option("--speed-scale", type=click.FloatRange(min=0.0, min_open=True, max=1.0), default=1.0,
                     show_default=True, metavar="K",
                     help="Scale every speed limit and feed by K (the prototype ran at K = 0.1)."),
        click.option("--tolerance", "tolerance_mm", type=click.FloatRange(min=0.0, min_open=True), default=0.05,
                     show_default=True, metavar="MM",
                     help="Path tolerance of corner blends [mm] where G64 gives no P."),
        click.option("--origin", default=None, metavar="X,Y,Z",
                     help="Program zero in the machine frame [mm]; default 0,0,0."),
        click.option("--no-approach", is_flag=True,
                     help="Leave out the moves from the home pose to the program's first pose and back."),
        click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors."),
        machine_option,
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def _read(program_path: str, m: Machine, origin):
    from .gcode import read_program

    return read_program(program_path, start_pose=m.home_pose, origin_m=origin, tool_table_m=m.tools or None)


def _settings(planner, rate_hz, speed_scale, tolerance_mm, no_approach):
    from .pipeline import Settings

    return Settings(planner=planner, rate_hz=rate_hz, speed_scale=speed_scale, tolerance_m=tolerance_mm / 1e3,
                    approach=not no_approach)


def _print_result(summary: dict, quiet: bool, *, verbose_peaks: bool = True) -> None:
    if quiet:
        return
    s = summary
    verdict = "FEASIBLE" if s["feasible"] else "INFEASIBLE"
    if s["cycle_time_s"] is None:
        click.echo(f"{s['program']}: {verdict}, not planned (a programmed pose is out of range)")
        return
    click.echo(f"{s['program']}: {verdict}, cycle time {s['cycle_time_s']:.3f} s, {s['samples']} samples at "
               f"{s['rate_hz']:g} Hz, planner {s['planner']}")
    fa = s.get("feed_adherence")
    fa_txt = "n/a" if fa is None else f"{fa * 100:.1f} % of the cutting length at the programmed feed"
    click.echo(f"  path {s['path_length_m'] * 1e3:.1f} mm, {s['blends']} blends ({s['slowed_corners']} slowed), {fa_txt}")
    if verbose_peaks:
        click.echo("  peak share of limit    speed   acceleration")
        for j, v in s["peak_ratio"].items():
            click.echo(f"    {j:<8}            {v['speed'] * 100:6.1f} %  {v['acceleration'] * 100:6.1f} %"
                       f"   (lines {v['speed_line']}, {v['acceleration_line']})")
    for w in s.get("warnings", []):
        click.echo(f"  warning: {w}")


def _print_violations(summary: dict, program: str, limit: int = 5) -> None:
    v = summary["violations"]
    for rec in v[:limit]:
        unit = f" {rec['unit']}" if rec["unit"] else ""
        if rec["quantity"] == "reach":
            msg = "out of reach of the legs"
        else:
            msg = f"{rec['quantity']} {rec['value']:.6g}{unit} beyond its limit {rec['limit']:.6g}{unit}"
        when = "programmed pose" if rec["time_s"] is None else f"t = {rec['time_s']:.4f} s"
        if rec["line"] == 0:  # no line of the program: the start pose, the approach or the return
            when = f"start pose or the move to or from home, {when}"
        click.echo(f"{program}:{rec['line']}: {msg} ({when})", err=True)
    more = summary["violating_samples"]
    if len(v) > limit or more:
        click.echo(f"{program}: {more} violating sample(s) in all; see the summary", err=True)


def convert_program(program_path: str, outdir: Path, m: Machine, settings, origin, fmt: str, plots: str,
                    quiet: bool) -> tuple[int, dict]:
    """Convert one program into OUTDIR. Returns (exit code, summary). Shared by convert and batch."""
    from .output import atomic_write_text, open_table_writer, summary_to_json
    from .pipeline import run

    program = _read(program_path, m, origin)
    outdir.mkdir(parents=True, exist_ok=True)
    stem = Path(program_path).stem
    table = outdir / f"{stem}.{fmt}"
    progress = _progress(quiet, f"{stem}")

    class _Discard(Exception):
        pass

    result = None
    digest = None
    if plots != "none":
        from .plots import TableDigest

        digest = TableDigest()  # what the figures need, with every peak, in bounded memory

    try:
        with open_table_writer(table, fmt) as w:
            def sink(chunk):
                w.write(chunk)
                if digest is not None:
                    digest.add(chunk)

            result = run(program, m, settings, sink=sink, progress=progress.update_fraction)
            if not result.feasible:
                raise _Discard
            w.summary = result.summary
    except _Discard:
        pass
    finally:
        progress.close()
    del program  # (a million lines: 110 MB that the figures do not need)
    summary = result.summary
    atomic_write_text(outdir / f"{stem}.summary.json", summary_to_json(summary))
    figures = []
    if digest is not None and digest.rows:  # for an infeasible program too: they show where and how much
        from .plots import write_plots

        figures = write_plots(digest.columns(), summary, outdir, stem, plots)
    if not result.feasible:
        _print_violations(summary, program_path)
        _print_result(summary, quiet, verbose_peaks=False)
        return int(ExitCode.INFEASIBLE), summary
    written = [table, *figures]
    _print_result(summary, quiet)
    if not quiet:
        for p in written:
            click.echo(f"  wrote {p}")
        click.echo(f"  wrote {outdir / (stem + '.summary.json')}")
    return int(ExitCode.OK), summary


class _NoProgress:
    def update_fraction(self, f):
        pass

    def close(self):
        pass


def _progress(quiet: bool, label: str):
    if quiet:
        return _NoProgress()
    try:
        from .progress import Progress
    except ImportError:  # pragma: no cover
        return _NoProgress()
    p = Progress(1000, label)

    class _Frac:
        def update_fraction(self, f):
            p.update_to(int(f * 1000))

        def close(self):
            p.close()

    return _Frac()


@cli.command()
@click.argument("program", type=click.Path(dir_okay=False))
@click.option("-o", "--outdir", type=click.Path(file_okay=False), default=".", show_default=True,
              help="Folder for STEM.<format>, STEM.summary.json and the plots.")
@click.option("--format", "fmt", type=click.Choice(["csv", "npz", "mat"]), default="csv", show_default=True,
              help="Table format (all carry the same 32 SI columns; docs/formats.md).")
@click.option("--plots", type=click.Choice(["png", "pdf", "none"]), default="png", show_default=True,
              help="png: one image per figure; pdf: one report; none: no plots.")
@planning_options
def convert(program, outdir, fmt, plots, planner, rate_hz, speed_scale, tolerance_mm, origin, no_approach, quiet,
            machine_file):
    """Convert a G-code PROGRAM into the controller's joint table.

    Writes OUTDIR/STEM.csv (or .npz/.mat): one row per controller sample, 32 columns in SI units
    (time, G-code line, tip pose and its rates, joints and their rates; docs/formats.md), and
    OUTDIR/STEM.summary.json. Every sample is checked against the joint ranges, speeds and
    accelerations, the workspace and the orientation range.

    \b
    Example:
      orthoglide-cam convert part.ngc -o out --planner optimal --plots pdf
    Exit codes: 0 table written; 1 the program cannot run within the machine's limits (the summary
    and the plots are written with the violations, no table); 2 bad input or usage.
    """
    m = _machine(machine_file)
    settings = _settings(planner, rate_hz, speed_scale, tolerance_mm, no_approach)
    code, _ = convert_program(program, Path(outdir), m, settings, _parse_origin(origin), fmt, plots, quiet)
    sys.exit(code)


@cli.command()
@click.argument("program", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@planning_options
def check(program, as_json, planner, rate_hz, speed_scale, tolerance_mm, origin, no_approach, quiet, machine_file):
    """Read, plan and check PROGRAM without writing anything.

    Prints what the program contains (moves, path length, bounding box, feeds), the verdict,
    the cycle time and the peak share of each joint's speed and acceleration limits.

    \b
    Example:
      orthoglide-cam check part.ngc --planner paper
    Exit codes: 0 feasible; 1 not within the machine's limits (violations are printed with their
    G-code lines); 2 bad input or usage.
    """
    from .gcode import program_stats
    from .pipeline import run

    m = _machine(machine_file)
    settings = _settings(planner, rate_hz, speed_scale, tolerance_mm, no_approach)
    prog = _read(program, m, _parse_origin(origin))
    stats = program_stats(prog)
    progress = _progress(quiet or as_json, Path(program).stem)
    try:
        result = run(prog, m, settings, sink=None, progress=progress.update_fraction)
    finally:
        progress.close()
    s = result.summary
    if as_json:
        from .output import summary_to_json

        click.echo(summary_to_json({"program": stats, "summary": s}), nl=False)
    elif not quiet:
        _print_stats(program, stats)
        _print_result(s, quiet)
    if not result.feasible:
        _print_violations(s, program)
    sys.exit(0 if result.feasible else int(ExitCode.INFEASIBLE))


def _mm(v_m: float) -> str:
    """A length in mm for people: three decimals, or six figures when absurdly large."""
    v = v_m * 1e3
    return f"{v:.3f}" if abs(v) < 1e9 else f"{v:.6g}"


def _print_stats(name: str, st: dict) -> None:
    """What the program contains, in mm, deg and mm/min."""
    moves = st.get("moves", {})
    kinds = ", ".join(f"{v} {k}" for k, v in moves.items() if k != "total" and v)
    click.echo(f"{name}: {moves.get('total', 0)} moves ({kinds or 'none'}), units {st.get('units', 'mm')}")
    click.echo(f"  path length {_mm(st['path_length_m'])} mm (feed {_mm(st['feed_length_m'])} mm, "
               f"rapid {_mm(st['rapid_length_m'])} mm)")
    lo, hi = st["tip_min_m"], st["tip_max_m"]
    click.echo("  tip box      x [{}, {}]  y [{}, {}]  z [{}, {}] mm".format(*(_mm(v) for v in (
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))))
    olo, ohi = st["orientation_min_rad"], st["orientation_max_rad"]
    click.echo("  orientation  A [{:.3f}, {:.3f}]  B [{:.3f}, {:.3f}] deg".format(
        olo[0] * DEG, ohi[0] * DEG, olo[1] * DEG, ohi[1] * DEG))
    feeds = ", ".join(f"{f * 6e4:g}" for f in st.get("feeds_m_s", []))
    click.echo(f"  feeds        {feeds or 'none'} mm/min")
    ang = st.get("angular_feeds_rad_s", [])
    if ang:
        click.echo("  rotary feeds " + ", ".join(f"{f * DEG * 60:g}" for f in ang) + " deg/min")
    if st.get("dwell_s"):
        click.echo(f"  dwell        {st['dwell_s']:g} s")


@cli.command()
@click.option("-o", "--outdir", type=click.Path(file_okay=False), default="orthoglide-demo", show_default=True,
              help="Folder for the outputs.")
@click.option("--planner", type=click.Choice(["optimal", "paper"]), default="optimal", show_default=True)
@click.option("--plots", type=click.Choice(["png", "pdf", "none"]), default="png", show_default=True)
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
def demo(outdir, planner, plots, quiet):
    """Convert the paper's linear test trajectory (P1 -> P2 -> P3 -> P4) on the built-in machine.

    \b
    Example:
      orthoglide-cam demo -o out && head -3 out/paper_linear.csv
    """
    from .pipeline import Settings

    sample = resources.files("orthoglide_cam").joinpath("samples/paper_linear.ngc")
    with resources.as_file(sample) as path:
        code, _ = convert_program(str(path), Path(outdir), _machine(None), Settings(planner=planner), (0.0, 0.0, 0.0),
                                  "csv", plots, quiet)
    sys.exit(code)


from .batch import batch_command  # noqa: E402  (batch imports cli only inside functions: no cycle)

cli.add_command(batch_command)


@cli.command()
@click.argument("table", type=click.Path(dir_okay=False))
@click.option("-o", "--outdir", type=click.Path(file_okay=False), default=None,
              help="Folder for the figures; default: the table's folder.")
@click.option("--plots", "fmt", type=click.Choice(["png", "pdf"]), default="png", show_default=True,
              help="png: one image per figure; pdf: one report with a summary page.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
def plot(table, outdir, fmt, quiet):
    """Draw the figures of an existing TABLE (csv, npz or mat).

    Uses STEM.summary.json next to a csv (or the summary inside an npz/mat) for the limits, the
    peaks' G-code lines and the corners; without one, the built-in machine's limits.

    \b
    Example:
      orthoglide-cam plot out/part.csv --plots pdf
    """
    from .plots import plot_table

    for p in plot_table(table, outdir, fmt):
        if not quiet:
            click.echo(f"wrote {p}")


def main(argv=None):
    """Console entry point: exit codes as documented, Ctrl-C is 130 (not click's "Aborted!" 1)."""
    try:
        rv = cli.main(args=argv, prog_name="orthoglide-cam", standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(int(ExitCode.BAD_INPUT))
    except (KeyboardInterrupt, click.exceptions.Abort):
        click.echo("orthoglide-cam: interrupted", err=True)
        sys.exit(130)
    except Exception as e:  # a bug: one line, never a traceback, never mistaken for "infeasible"
        click.echo(f"orthoglide-cam: internal error: {type(e).__name__}: {e}", err=True)
        sys.exit(int(ExitCode.BAD_INPUT))
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    main()
