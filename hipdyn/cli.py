"""The ``hipdyn`` command line: parse, call, print.  Thin on purpose.

Every failure is one line on stderr, never a traceback: a
:class:`~hipdyn.errors.HipdynError` (bad input) or an ``OSError`` (the
environment: a path that cannot be written, a full disk) exits with code 2;
anything else is an internal error, exit code 1, with a pointer to
``--verbose``, which prints the traceback as well.
"""

from __future__ import annotations

import argparse
import atexit
import logging
import os
import sys
import traceback
from pathlib import Path

from hipdyn.cli_options import (
    add_case_options,
    case_overrides,
    given_case_options,
    shorten_interval,
)
from hipdyn.errors import GaitError, HipdynError

log = logging.getLogger("hipdyn")

__all__ = ["build_parser", "console", "main"]

DEFAULT_OUT = "hipdyn-results"
#: options of 'run' that --resume may not be combined with (the run continues as it started)
_RESUME_CONFLICTS = (("case", "CASE.toml"), ("gait", "--gait"), ("angles", "--angles"),
                     ("forces", "--forces"), ("side", "--side"), ("window", "--window"),
                     ("body_mass", "--body-mass"), ("out", "--out"), ("force", "--force"))


class _Parser(argparse.ArgumentParser):
    """argparse with hipdyn's one-line error style (exit code 2 as argparse does).

    Every sub-command parser also accepts ``--verbose`` (so it works after the
    sub-command too); the top-level parser defines the default.
    """

    def __init__(self, *args, top: bool = False, **kwargs):
        super().__init__(*args, **kwargs)
        self._top = top
        if not top:
            self.add_argument("--verbose", action="store_true", default=argparse.SUPPRESS,
                              help="log progress details; show the traceback of an internal "
                                   "error")

    def error(self, message: str):
        self.exit(2, f"hipdyn: error: {message} (see '{self.prog} --help')\n")

    def parse_known_args(self, args=None, namespace=None):
        """As argparse's, but a sub-command refuses an unknown option itself, naming the
        closest option it has (the top-level parser would not know its options)."""
        namespace, extras = super().parse_known_args(args, namespace)
        unknown = next((a for a in extras if a.startswith("--")), None)
        if not self._top and unknown is not None:
            from hipdyn.errors import unknown_name

            known = [o for o in self._option_string_actions if o.startswith("--")]
            self.error(unknown_name("option", unknown.partition("=")[0], known, self.prog))
        return namespace, extras


def _case_from_args(args):
    """The case of ``hipdyn run``: the case file (or the founding case) under the case options.

    The two are layers of :func:`hipdyn.params.merge_layers`: ``--couple`` replaces the
    file's whole ``[material]`` table and brings the couple's clearance, contact model
    and liner thickness, except those the case file sets itself.
    """
    from hipdyn.case_keys import read_toml
    from hipdyn.params import Case, case_from_dict, load_case, merge_layers

    case = load_case(args.case) if args.case else Case()
    changes: dict[str, dict] = {}
    for key, value in shorten_interval(case_overrides(args),
                                       case.wear.update_interval_Mc).items():
        section, _, name = key.partition(".")
        changes.setdefault(section, {})[name] = value
    if not changes:
        return case
    raw = read_toml(args.case, "case")[1] if args.case else {}
    return case_from_dict(merge_layers([raw, changes], "command line"), "command line")


def _check_nonempty(args, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(args, name, None)
        if value is not None and not str(value).strip():
            option = "--" + name.replace("_", "-")
            raise GaitError(f"{option} '': empty; give a value (see 'hipdyn run --help')")


def _gait_for_run(args, case):
    """The gait of this run (command-line input wins over the case file's [gait]).

    The case records where the gait came from: a built-in name in ``gait.name``,
    a hipdyn CSV in ``gait.file`` (absolute); anything else (OpenSim files, a body
    mass given here) is saved with the run and ``case.toml`` points at that copy.
    """
    from hipdyn.gait import BUILTIN
    from hipdyn.gait.options import gait_for_run

    _check_nonempty(args, ("gait", "angles", "forces", "side", "window", "grf"))
    gait, case = gait_for_run(args, case)
    spec = (getattr(args, "gait", None) or "").strip()
    if spec and spec not in BUILTIN and getattr(args, "body_mass", None) is None:
        case = case.replace(gait={"name": gait.name,
                                  "file": str(Path(spec).expanduser().resolve())})
    return gait, case


def _print_summary(summary: dict, out: Path) -> None:
    rows = [
        ("peak contact force", "peak_contact_force_N", "N", "{:.1f}"),
        ("peak contact pressure", "peak_contact_pressure_MPa", "MPa", "{:.1f}"),
        ("max penetration", "max_penetration_um", "µm", "{:.3f}"),
        ("sliding distance per cycle", "sliding_distance_mm_per_cycle", "mm", "{:.2f}"),
        ("linear wear, cup", "linear_wear_cup_um_per_Mc", "µm/Mc", "{:.3f}"),
        ("linear wear, head", "linear_wear_head_um_per_Mc", "µm/Mc", "{:.3f}"),
        ("volumetric wear, cup", "volumetric_wear_cup_mm3_per_Mc", "mm³/Mc", "{:.4f}"),
        ("volumetric wear, head", "volumetric_wear_head_mm3_per_Mc", "mm³/Mc", "{:.4f}"),
        ("volumetric wear, total", "volumetric_wear_total_mm3_per_Mc", "mm³/Mc", "{:.4f}"),
        ("cycles simulated", "cycles_simulated", "", "{}"),
        ("RHS evaluations", "rhs_evaluations", "", "{}"),
        ("simulation wall time", "wall_time_s", "s", "{:.2f}"),
    ]
    if summary.get("edge_loading_time_fraction", 0.0) > 0.0:
        rows[2:2] = [
            ("edge loading (time fraction)", "edge_loading_time_fraction", "", "{:.3f}"),
            ("max separation", "max_separation_mm", "mm", "{:.3f}"),
            ("peak rim contact force", "rim_contact_peak_force_N", "N", "{:.1f}"),
            ("peak rim pressure", "rim_peak_pressure_MPa", "MPa", "{:.1f}")]
    print(f"hipdyn results in {out}/")
    for label, key, unit, fmt in rows:
        if key in summary:
            print(f"  {label:<28} {fmt.format(summary[key]):>12} {unit}")
    for label, side in (("head stripe", "head"), ("cup rim track", "cup")):
        if summary.get(f"stripe_{side}_length_mm", 0.0) > 0.0:
            how = "" if summary.get(f"stripe_{side}_resolved") else " (node figures)"
            print(f"  {label:<28} {summary[f'stripe_{side}_length_mm']:.3g} × "
                  f"{summary[f'stripe_{side}_width_mm']:.3g} mm, mean depth "
                  f"{summary[f'stripe_{side}_depth_um']:.3g} µm{how}")
    for w in summary.get("warnings", []):
        print(f"  warning: {w}")


def _progress(args) -> str | None:
    """A bar on a terminal, one line per geometry update in a log, nothing when quiet."""
    if args.quiet:
        return None
    return "bar" if sys.stderr.isatty() else "lines"


def _check_resume_options(args) -> None:
    given = [opt for dest, opt in _RESUME_CONFLICTS
             if getattr(args, dest, None) not in (None, False)] + given_case_options(args)
    if given:
        raise HipdynError(f"--resume continues the run exactly as it started (DIR/case.toml), "
                          f"so {', '.join(given)} cannot be given with it; start a new run "
                          "instead (--out NEW, or --force to replace DIR)")


def _gait_inputs(args) -> str:
    """The gait input of a run as the user gave it: its options, or the case file's
    [gait] (empty for the built-in default)."""
    given = [f"--{k.replace('_', '-')} {getattr(args, k)}" for k in ("gait", "angles", "forces")
             if getattr(args, k, None)]
    if given:
        return " ".join(given)
    if getattr(args, "resume", None) is not None:
        return f"{args.resume}/gait.npz"
    return f"[gait] of {args.case}" if getattr(args, "case", None) else ""


def cmd_run(args) -> int:
    from hipdyn.errors import IntegrationError, ResultsError
    from hipdyn.params import load_case
    from hipdyn.resultdir import check_out_path, refuse_collection
    from hipdyn.results import load_saved_gait
    from hipdyn.runner import run_case

    if args.resume is not None:
        _check_resume_options(args)
        out = check_out_path(args.resume, "--resume")
        case_file = out / "case.toml"
        if not case_file.is_file():
            raise ResultsError(f"{out}: no case.toml, so this is not a hipdyn result directory "
                               "that can be resumed")
        case = load_case(case_file)
        gait = load_saved_gait(out / "gait.npz")
    elif args.case and _is_protocol(args.case):
        return _run_protocol(args)
    else:
        out = check_out_path(args.out if args.out is not None else DEFAULT_OUT)
        refuse_collection(out)
        case = _case_from_args(args)
        gait, case = _gait_for_run(args, case)
    try:
        summary = run_case(case, gait, out, progress=_progress(args),
                           resume=args.resume is not None, force=args.force)
    except IntegrationError as exc:
        # the dynamics' message says what the state did and which input to check; name the
        # input it came from (a batch of runs over many trials needs to know which failed)
        given = _gait_inputs(args)
        if given:
            exc.args = (f"{str(exc).rstrip('.')} (gait input: {given})", *exc.args[1:])
        raise
    if not args.quiet:
        from hipdyn.gait.generic import generic_load_warning

        _print_summary(summary, out)
        note = generic_load_warning(gait)
        if note is not None:  # not in the summary's warnings (the runner's): say it here
            print(f"  warning: {note}")
    return 0


def _is_protocol(path: str) -> bool:
    """True when the case file holds ``[[activities]]`` (an activity protocol)."""
    from hipdyn.case_keys import read_toml
    from hipdyn.protocol import is_protocol

    return is_protocol(read_toml(path)[1])


#: the run options a protocol takes (the rest set case or gait keys, which its file holds)
_PROTOCOL_OPTIONS = ("verbose", "command", "case", "out", "force", "quiet", "func")


def _run_protocol(args) -> int:
    """``hipdyn run PROTOCOL.toml``: every activity on shared surfaces, wear per year."""
    from hipdyn.errors import CaseError
    from hipdyn.protocol import load_protocol, print_summary, run_protocol
    from hipdyn.resultdir import check_out_path

    # every option that would set a case or gait key: the protocol file sets them all
    given = [f"--{k.replace('_', '-')}" for k, v in vars(args).items()
             if k not in _PROTOCOL_OPTIONS and v not in (None, False)]
    if given:
        raise CaseError(f"{args.case}: an activity protocol takes its gaits and case from the "
                        f"file; drop {', '.join(given)} (or edit the file)")
    out = check_out_path(args.out if args.out is not None else DEFAULT_OUT)
    summary = run_protocol(load_protocol(args.case), out, progress=_progress(args) == "bar",
                           force=args.force)
    if not args.quiet:
        print_summary(summary, out)
    return 0


def _add_run(sub) -> None:
    from hipdyn.gait.options import add_gait_input_arguments

    p = sub.add_parser("run", help="simulate a case and predict wear",
                       description="Simulate the femoral head in the cup over gait cycles and "
                                   "predict wear. With no arguments: the founding case (28 mm "
                                   "alumina CoC, 50 µm clearance) on the ISO 14242-1 cycle.")
    p.add_argument("case", nargs="?", help="CASE.toml (default: the founding case)")
    add_gait_input_arguments(p)
    add_case_options(p)
    r = p.add_argument_group("result directory")
    r.add_argument("--out", metavar="DIR", default=None,
                   help=f"result directory (default {DEFAULT_OUT}); refused if it already "
                        "holds a run, unless --force")
    r.add_argument("--force", action="store_true",
                   help="replace the run in --out (its hipdyn files are deleted first)")
    r.add_argument("--resume", metavar="DIR",
                   help="continue the interrupted run in DIR, exactly as it started")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=cmd_run)


def _add_gait(sub) -> None:
    from hipdyn.gait.options import add_gait_input_arguments
    from hipdyn.gait.show import add_gait_show_arguments, gait_show

    p = sub.add_parser("gait", help="inspect gait input")
    gsub = p.add_subparsers(dest="gait_command", required=True, parser_class=_Parser)
    show = gsub.add_parser("show", help="print duration, peaks and ranges of a gait input")
    add_gait_input_arguments(show, allow_angles_only=True)
    add_gait_show_arguments(show)
    show.set_defaults(func=gait_show)


#: the modules that add their own sub-commands (``register(sub)``), and those commands'
#: names: the parser of one command is built without importing the others' modules
#: (tests/test_cli_run.py checks the names against the full parser)
REGISTERED_COMMANDS = {"hipdyn.viz.cli": ("view",), "hipdyn.report_cli": ("compare", "sweep"),
                       "hipdyn.study.cli": ("study",), "hipdyn.clinical": ("validate",)}
_BUILT_IN = {"run": _add_run, "gait": _add_gait}


def build_parser(command: str | None = "all") -> argparse.ArgumentParser:
    """The ``hipdyn`` parser; ``command`` names the one sub-command to build.

    Building a sub-command imports what its options need (the gait readers and
    the case defaults for ``run``, the viewer for ``view``), seconds of start-up:
    ``"all"`` builds every one (the top-level ``--help`` lists them), a command's
    name only that one, None none (``--version``).
    """
    from hipdyn import __version__

    parser = _Parser(prog="hipdyn", top=True,
                     description="Wear of artificial hip joints by spatial multibody dynamics.")
    parser.add_argument("--verbose", action="store_true", default=False,
                        help="log progress details; show the traceback of an internal error")
    parser.add_argument("--version", action="version", version=f"hipdyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, add in _BUILT_IN.items():
        if command in ("all", name):
            add(sub)
    for module, names in REGISTERED_COMMANDS.items():
        if command != "all" and command not in names:
            continue
        try:
            mod = __import__(module, fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            continue
        mod.register(sub)
    return parser


def _command_of(argv: list[str]) -> str | None:
    """The sub-command ``argv`` names (see :func:`build_parser`'s ``command``).

    The top-level options take no values, so the first word not starting with
    ``-`` is the command; an unknown word, ``--help`` or no command at all builds
    every sub-command (argparse lists them); ``--version`` alone builds none.
    """
    known = set(_BUILT_IN).union(*REGISTERED_COMMANDS.values())
    for word in argv:
        if word == "--":
            break
        if not word.startswith("-"):
            return word if word in known else "all"
        if word in ("-h", "--help"):
            return "all"
    return None if "--version" in argv else "all"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hipdyn`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command_of(argv))
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="hipdyn: %(message)s")
    try:
        if args.command in ("run", "sweep", "study"):
            from hipdyn.threads import solve_threads

            solve_threads(1)           # a bad HIPDYN_THREADS is refused before any work
        return int(args.func(args) or 0)
    except HipdynError as exc:
        _traceback_if(args.verbose)
        print(f"hipdyn: error: {_one_line(exc)}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:
        # output piped into 'head' that stopped reading: nothing more to say
        sys.stdout = None
        return 0
    except OSError as exc:
        _traceback_if(args.verbose)
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"hipdyn: error: {where}{exc.strerror or exc}; check the path and that it is "
              "writable (and the free disk space)", file=sys.stderr)
        return 2
    except MemoryError:
        _traceback_if(args.verbose)
        print("hipdyn: error: out of memory; reduce the problem (wear.mesh_level, run.cycles, "
              "integrator.output_interval_s) or free memory", file=sys.stderr)
        return 2
    except Exception as exc:
        _traceback_if(args.verbose)
        hint = "" if args.verbose else "; rerun with --verbose for the traceback"
        print(f"hipdyn: internal error: {type(exc).__name__}: {_one_line(exc)}{hint}, and "
              "please report it", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        advice = {"run": "resume it with 'hipdyn run --resume DIR'",
                  "sweep": "rerun the same 'hipdyn sweep' command, which skips finished cases",
                  "study": "rerun the same 'hipdyn study' command, which reuses finished "
                           "samples"}
        print("hipdyn: interrupted; partial results are kept and flagged as such in the result "
              f"directory ({advice.get(args.command, 'run the command again')})",
              file=sys.stderr)
        return 130


def console() -> None:
    """The ``hipdyn`` console script: :func:`main`, then a prompt exit.

    A finished command's output is flushed and the exit handlers run (logging's among
    them), but the interpreter's teardown is skipped: freeing what a run built (numba's
    loaded kernels, pinocchio's and coal's objects, the modules) took 0.3–0.6 s of a
    one-cycle run's 2.3 s, after every result had been written and closed.  Called
    in-process, :func:`main` returns as before.
    """
    code = main()
    _flush()
    atexit._run_exitfuncs()
    _flush()                           # what the exit handlers wrote
    os._exit(code)


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):   # a closed pipe: nothing more can be said
            pass


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _traceback_if(verbose: bool) -> None:
    if verbose:
        traceback.print_exc(file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
