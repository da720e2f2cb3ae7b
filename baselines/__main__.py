"""python -m baselines {benchmark,ilc,distance-scan,reproduce,calibration} — see --help."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
import time
from pathlib import Path

from baselines.cli_args import name_list, parse_seeds
from baselines.report import check_output, format_table, output_note, plot_settling_vs_distance, write_csv, write_json
from presliding_env.benchmark import LIMIT, SUITES, add_normalised_scores, evaluate, summarize
from presliding_env.control import CONTROLLERS as REGISTERED
from presliding_env.oracle import has_stored_plans

CONTROLLERS = ("p-pi", "pi-pi", "p-pi-fffo", "p-pi-fffo-ag")  # the default rows
# every registered reference controller (the 2-DOF family included) beyond the default rows
MORE_NAMES = tuple(n for n in REGISTERED if n not in CONTROLLERS and n != "none")
ILC_NAMES = ("p-pi-ilc", "p-pi-fffo-ilc")


parse_controllers = name_list(CONTROLLERS + MORE_NAMES + ILC_NAMES, "controller(s)")


def progress_printer(label: str):
    def show(done: int, total: int) -> None:
        bar = "#" * int(30 * done / total)
        print(f"\r{label} [{bar:<30}] {done}/{total}", end="" if done < total else "\n", file=sys.stderr, flush=True)

    return show


def positive_mm(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"--max-distance must be a positive number of mm, got {text!r}")
    return value


def cmd_benchmark(args: argparse.Namespace) -> int:
    for option, path in (("--json", args.json), ("--csv", args.csv), ("--plot", args.plot)):
        check_output(path, option)  # before the run, not after it
    records = []
    t0 = time.perf_counter()
    for c in args.controllers:
        records += evaluate(
            c, args.suite, args.seeds, progress=progress_printer(f"{c:>10}"), size=args.size,
            ilc_iterations=args.ilc_iterations,
        )  # fmt: skip
    limit_note = ""
    if args.limit != "off":
        stored = all(has_stored_plans(args.suite, s, args.size) for s in args.seeds)
        if stored or args.limit == "plan":
            records += evaluate(LIMIT, args.suite, args.seeds, size=args.size)
        else:
            limit_note = (
                f"limit: not stored for suite {args.suite} seeds {args.seeds[0]}..{args.seeds[-1]} ({args.size}); "
                "--limit plan plans it (minutes; needs pip install 'presliding-env[limit]')"
            )
    if args.max_distance is not None:
        records = [r for r in records if abs(r["distance_mm"]) <= args.max_distance]
        if not records:
            raise ValueError(f"--max-distance {args.max_distance} mm leaves no move of suite {args.suite}")
    summary = summarize(records, by=None if args.by == "controller" else args.by)
    add_normalised_scores(summary)
    title = f"suite={args.suite} seeds={args.seeds[0]}..{args.seeds[-1]} ({time.perf_counter() - t0:.1f} s)"
    print(format_table(summary, title, table_side=args.table))
    if limit_note:
        print(limit_note)
    if args.json:
        print(write_json(args.json, records, summary))
    if args.csv:
        print(write_csv(args.csv, records))
    if args.plot:
        print(plot_settling_vs_distance(args.plot, records, f"suite {args.suite}"))
    return 0


def cmd_ilc(args: argparse.Namespace) -> int:
    check_output(args.plot, "--plot")
    from presliding_env.ilc import ILC
    from presliding_env.references import paper_profile

    from .ilc_study import (
        fffo_settling,
        format_curve,
        format_limits,
        learning_curve,
        limits,
        plot_curve,
        repetitions_to_beat,
    )

    fffo = fffo_settling()
    curves = {}
    for base in args.bases:
        rows, _ = learning_curve(ILC(base=base), paper_profile(), args.iterations)
        curves[f"{base}-ilc"] = rows
        beat = repetitions_to_beat(rows, fffo["median_settling_time_s"])
        print(f"{base}-ilc on paper (seed 0), per repetition:")
        print(format_curve(rows, fffo))
        print(f"beats the P-PI-FFFO's median with every stop settled from repetition {beat}\n")
    if args.plot:
        print(plot_curve(args.plot, curves, fffo))
    if args.limits:
        print(f"limits of {args.bases[0]}-ilc (feed-forward learned on paper, then replayed unchanged):")
        print(format_limits(limits(ILC(base=args.bases[0]), args.iterations)))
    return 0


def cmd_distance_scan(args: argparse.Namespace) -> int:
    from .distance_scan import format_scan, scan

    print(format_scan(scan()))
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    reproduce(args.out)
    print(f"wrote figures and report.md to {args.out}")
    return 0


def cmd_calibration(args: argparse.Namespace) -> int:
    from .calibration import format_scan, scan_row

    rows = []
    for i, ratio in enumerate(args.ratios):
        progress_printer("calibration")(i, len(args.ratios))
        rows.append(scan_row(ratio))
    progress_printer("calibration")(len(args.ratios), len(args.ratios))
    print(format_scan(rows))
    return 0


def iterations(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 10_000:
        raise argparse.ArgumentTypeError(f"iterations must be a whole number in [0, 10000], got {text!r}")
    return value


def parse_ratios(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--ratios must be comma-separated numbers, got {text!r}") from None
    if not values or any(not 0 <= v <= 10 for v in values):
        raise argparse.ArgumentTypeError(f"--ratios must lie in [0, 10], got {text!r}")
    return values


class _NamesFormatter(argparse.HelpFormatter):
    """Help text wrapped at spaces only, so controller names such as p-pi-ag-2dof-id-dd stay whole."""

    def _split_lines(self, text: str, width: int) -> list[str]:
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser(
        "benchmark", help="settling benchmark of the reference controllers", formatter_class=_NamesFormatter
    )
    b.add_argument("--suite", choices=SUITES, default="settle", help="scenario suite (default settle)")
    b.add_argument(
        "--controllers",
        type=parse_controllers,
        default=list(CONTROLLERS),
        help=f"comma list (default {','.join(CONTROLLERS)}) of {', '.join(CONTROLLERS + MORE_NAMES + ILC_NAMES)}",
    )
    b.add_argument("--seeds", type=parse_seeds, default=[0], help="e.g. 0-4 or 0,3 (default 0)")
    b.add_argument("--size", choices=("full", "reduced"), default="full", help="reduced: fewer distances")
    b.add_argument(
        "--by",
        choices=("controller", "approach", "distance", "delay"),
        default="controller",
        help="table rows: per controller (default), per controller and approach history "
        "(same / reverse / rest; 'reverse' starts right after a motion reversal, the presliding regime), "
        "per controller and |distance| band, or per controller and the plant's computation delay "
        "(robust, duty)",
    )
    b.add_argument("--table", action="store_true", help="also show settling measured at the table (true position)")
    b.add_argument("--max-distance", type=positive_mm, help="score only moves up to this |distance| [mm]")
    b.add_argument(
        "--ilc-iterations", type=iterations, default=40,
        help="repetitions p-pi-ilc / p-pi-fffo-ilc learn each scenario's reference before the scored one (default 40)",
    )  # fmt: skip
    b.add_argument(
        "--limit", choices=("auto", "plan", "off"), default="auto",
        help="the limit row (privileged planner) and the normalised scores: auto = when its plans are stored "
        "(every suite at seed 0, full size), plan = plan it when they are not (minutes), off",
    )  # fmt: skip
    b.add_argument("--json", type=Path, help="write records + summary as JSON")
    b.add_argument("--csv", type=Path, help="write records as CSV")
    b.add_argument("--plot", type=Path, help="write settling time vs distance PNG")
    b.set_defaults(func=cmd_benchmark)
    i = sub.add_parser(
        "ilc",
        help="iterative learning control on the paper profile: learning curve, limits",
        description="Learns a feed-forward torque over repetitions of the paper profile (Q-filtered P-type ILC "
        "with a lead on top of P-PI and/or P-PI-FFFO), prints settling time and error norms per repetition next "
        "to the P-PI-FFFO, and with --limits replays the learned feed-forward on a shifted profile, at another "
        "speed, on plants drawn after learning and with encoder noise.",
    )
    i.add_argument("--iterations", type=iterations, default=40, help="repetitions (default 40)")
    i.add_argument(
        "--bases", type=name_list(("p-pi", "p-pi-fffo"), "base controller(s)"), default=["p-pi", "p-pi-fffo"],
        help="comma list of base controllers (default p-pi,p-pi-fffo)",
    )  # fmt: skip
    i.add_argument("--plot", type=Path, help="write the learning-curve PNG")
    i.add_argument("--limits", action="store_true", help="also measure the limits (shifted, faster, mismatch, noise)")
    i.set_defaults(func=cmd_ilc)
    d = sub.add_parser("distance-scan", help="P-PI vs P-PI-FFFO over 5-120 mm moves and approach histories")
    d.set_defaults(func=cmd_distance_scan)
    r = sub.add_parser("reproduce", help="the paper's figures (Figs 2-4, 8) and a markdown report")
    r.add_argument("--out", type=Path, default=Path("reports"), help="output folder (default reports/)")
    r.set_defaults(func=cmd_reproduce)
    c = sub.add_parser(
        "calibration",
        help="long-move scan over the viscous damping c = ratio·m·Ki/Kp (docs/default-axis.md)",
        description="For each ratio, sets the axis' viscous damping to ratio·m·Ki/Kp and prints the "
        "closed-form P-PI tail amplitude A and the settling times of P-PI and P-PI-FFFO "
        "(nominal_viscous = c) on the 250 mm and -75 mm moves at 500 mm/s.",
    )
    c.add_argument(
        "--ratios",
        type=parse_ratios,
        default=[0.08, 0.9, 1.0, 1.1, 1.21],
        help="comma list (default 0.08,0.9,1,1.1,1.21; 1.21 is the default axis, 0.08 the previous one)",
    )
    c.set_defaults(func=cmd_calibration)
    idf = sub.add_parser(
        "identify",
        help="inertia, viscous damping, Coulomb level (and with --staircase backlash and presliding stiffness) "
        "from drive logs (CSV/npz: t_s, torque_nm, position_mm)",
    )
    idf.add_argument("log", type=Path, help="the log to fit, or to write with --simulate")
    idf.add_argument(
        "--simulate",
        action="store_true",
        help="first write LOG (and --staircase) from the experiments run on the simulator",
    )
    idf.add_argument("--min-speed", type=float, default=20.0, help="fit samples faster than this [mm/s] (default 20)")
    idf.add_argument(
        "--staircase", type=Path,
        help="a torque-staircase log at rest (identify.staircase_torque): also fit backlash and presliding stiffness",
    )  # fmt: skip
    idf.add_argument(
        "--excitation", type=Path,
        help="with --staircase: a multisine excitation log (identify.excitation_experiment): also fit the nut",
    )  # fmt: skip
    idf.add_argument(
        "--stribeck", type=Path,
        help="with --staircase: a constant-speed log (identify.stribeck_experiment): also fit Fs and Vs",
    )  # fmt: skip
    idf.add_argument("--model", choices=("2sep", "lugre", "gms", "dahl", "elastoplastic"), default="2sep",
                     help="friction model of the contact fit (default 2sep)")  # fmt: skip
    idf.add_argument("--out", type=Path, help="write the fits, the FFFO's nominal model and the plant as JSON")
    idf.set_defaults(func=cmd_identify)
    lim = sub.add_parser(
        "limit",
        help="the limit of each suite (privileged planner: exact plant, whole reference, torque limit)",
        description="Print the limit's table per suite from the stored plans (seed 0, full suites); --write plans "
        "them anew (minutes; needs the cmaes package: pip install 'presliding-env[limit]') and stores the plans "
        "and the figures they give (presliding_env/data/).",
    )
    lim.add_argument("--suites", type=name_list(SUITES, "suite(s)"), default=list(SUITES), help="comma list")
    lim.add_argument("--write", action="store_true", help="plan the suites at seed 0 and store plans and figures")
    lim.add_argument("--workers", type=int, default=2, help="planning processes (default 2)")
    lim.set_defaults(func=cmd_limit)
    f = sub.add_parser("figures", help="list every figure of the README and docs/ with the command that makes it")
    f.add_argument("--regenerate", action="store_true", help="re-run the commands of the figures that need no training")
    f.set_defaults(func=cmd_figures)
    return p


def cmd_identify(args: argparse.Namespace) -> int:
    from presliding_env import identify as idf

    check_output(args.out, "--out")
    if args.simulate:
        written = idf.write_log(idf.tracking_experiment(), args.log)
        print(f"wrote {written} (the tracking experiment on the default axis)")
    fit = idf.identify_rigid(idf.load_log(args.log), min_speed_mm_s=args.min_speed)
    print(f"{fit.samples} sliding samples, residual {1e3 * fit.residual_rms_nm:.1f} mNm RMS")
    print(f"inertia  {fit.inertia:.4e} ± {fit.inertia_se:.1e} Nm·s²/mm")
    print(f"viscous  {fit.viscous:.4e} ± {fit.viscous_se:.1e} Nm·s/mm")
    print(f"coulomb  {fit.coulomb_nm:.4f} ± {fit.coulomb_se:.4f} Nm")
    out: dict = {"rigid_fit": fit.to_dict()}
    if args.staircase is not None:
        if args.simulate:
            log = idf.backlash_experiment(coulomb_nm=fit.coulomb_nm)
            print(f"wrote {idf.write_log(log, args.staircase)} (the torque staircase on the default axis)")
        contact = idf.identify_contact(idf.load_log(args.staircase), fit, args.model)
        print(f"backlash {1e3 * contact.backlash_mm:.2f} ± {1e3 * contact.backlash_se:.2f} µm")
        print(f"k ({args.model}) {contact.k_nm_mm:.2f} ± {contact.k_se:.2f} Nm/mm, "
              f"residual {1e3 * contact.residual_rms_mm:.2f} µm RMS")  # fmt: skip
        nut = None
        if args.excitation is not None:
            if args.simulate:
                written = idf.write_log(idf.excitation_experiment(), args.excitation)
                print(f"wrote {written} (the multisine excitation on the default axis)")
            nut = idf.identify_nut(idf.load_log(args.excitation), fit, contact, args.model)
            print(f"screw stiffness {nut.screw_stiffness_nm_mm:.1f} ± {nut.stiffness_se:.1f} Nm/mm, "
                  f"damping {nut.screw_damping:.2e} ± {nut.damping_se:.0e} Nm·s/mm")  # fmt: skip
            out["nut_fit"] = nut.to_dict()
        stribeck = None
        if args.stribeck is not None:
            if args.simulate:
                written = idf.write_log(idf.stribeck_experiment(), args.stribeck)
                print(f"wrote {written} (the constant-speed moves on the default axis)")
            stribeck = idf.identify_stribeck(idf.load_log(args.stribeck), fit, contact, args.model, nut)
            print(f"Fs {stribeck.fs_nm:.4f} ± {stribeck.fs_se:.4f} Nm, Vs {stribeck.vs_mm_s:.2f} ± "
                  f"{stribeck.vs_se:.2f} mm/s")  # fmt: skip
            out["stribeck_fit"] = stribeck.to_dict()
        axis, friction = idf.identified_plant(fit, contact, args.model, nut=nut, stribeck=stribeck)
        out.update(contact_fit=contact.to_dict(), axis=axis.to_dict(), friction=friction.to_dict())
    if args.out:
        nominal = fit.fffo_nominal()
        nominal["nominal"] = nominal["nominal"].to_dict()
        out["fffo"] = nominal
        print(output_note(args.out))
        args.out.write_text(json.dumps(out, indent=1))
        print(f"  load with presliding_env.PPIFFFO(**json.load(open({str(args.out)!r}))['fffo'])")
        if "axis" in out:
            print(
                "  and the plant with gymnasium.make('PreslidingAxis-v0', axis=fit['axis'], friction=fit['friction'])"
            )
    return 0


def cmd_limit(args: argparse.Namespace) -> int:
    from baselines.limit import plan_and_store

    if args.write:
        plan_and_store(args.suites, n_workers=args.workers)
        return 0
    for suite in args.suites:
        if not has_stored_plans(suite, 0):
            print(f"suite {suite}: no stored plans; python -m baselines limit --write --suites {suite}")
            continue
        summary = summarize(evaluate(LIMIT, suite) + evaluate("p-pi-fffo", suite))
        add_normalised_scores(summary)
        print(format_table(summary, f"suite={suite} seed=0 (stored plans)") + "\n")
    return 0


def cmd_figures(args: argparse.Namespace) -> int:
    from baselines import figures

    if args.regenerate:
        return figures.regenerate()
    figures.print_listing()
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
