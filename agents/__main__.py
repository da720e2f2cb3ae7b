"""python -m agents {train,evaluate,compare,sweep,tune,search,curves,ship,convert,export}: learned compensators.

See ``--help`` of each subcommand.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

# numba's OpenMP workers (vector envs of >= 64 envs) must not spin between steps while the
# learner computes on the same cores; set before numba loads its threading layer.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from baselines.cli_args import name_list, parse_seeds
from presliding_env.benchmark import SUITES

from .config import ALGOS, DEFAULT_ENV, MAX_STEPS, ConfigError, max_minutes

if TYPE_CHECKING:
    from .policy_search import Recipe

parse_suites = name_list(SUITES, "suite(s)")
parse_algos = name_list(ALGOS, "algo(s)")


def positive_int(text: str) -> int:
    """A whole number in [1, 1e12] ('1e5' allowed; 'inf', '2.5', 'abc' are errors)."""
    try:
        f = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (1 <= f <= MAX_STEPS) or f != int(f):
        raise argparse.ArgumentTypeError(f"{text!r} must be a whole number from 1 to {MAX_STEPS:.0e}")
    return int(f)


def margin_um(text: str) -> float:
    """--margin-um: a number of µm from 0 to the settling band."""
    from presliding_env.metrics import BAND_MM

    try:
        f = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= f <= BAND_MM * 1e3:
        raise argparse.ArgumentTypeError(f"{text!r} must be from 0 to {BAND_MM * 1e3:g} µm (the band)")
    return f


def thread_count(text: str) -> int:
    """--threads: a whole number of torch threads in [1, 1024]."""
    n = positive_int(text)
    if n > 1024:
        raise argparse.ArgumentTypeError(f"{text!r} must be a whole number from 1 to 1024")
    return n


def out_folder(text: str) -> Path:
    """--out: a folder path; an empty one would train into the current folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder (an empty --out would write into the current folder)")
    return Path(text)


def minutes_arg(text: str) -> float:
    """--minutes: a number of minutes, checked like the run setting ``max_train_minutes``."""
    try:
        minutes = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    try:
        max_minutes(minutes)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None
    return minutes


def _threads(n: int | None) -> None:
    if n:
        import torch

        torch.set_num_threads(n)


def cmd_train(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import presliding_env  # noqa: F401

    from .train import train

    if args.env is not None and args.env.split(":", 1)[-1] not in gym.registry:
        raise ConfigError(f"--env {args.env!r} is not a registered presliding_env id")
    if args.resume and args.out is None:
        raise ConfigError("--resume needs the run's --out")
    _threads(args.threads)
    out = (
        args.out
        or Path("runs") / f"{args.algo or 'sac'}-{(args.env or DEFAULT_ENV).split(':')[-1]}-seed{args.seed or 0}"
    )
    run_dir = train(
        args.algo,
        args.env,
        out,
        timesteps=args.timesteps,
        seed=args.seed,
        minutes=args.minutes,
        n_envs=args.n_envs,
        hyperparams=args.hyperparams,
        env_kwargs=args.env_kwargs,
        resume=args.resume,
        progress_bar=not args.no_progress,
        verbose=args.verbose,
    )
    best = run_dir / "best_model.zip"
    print(f"saved {run_dir}/model.zip" + (f" (best evaluation: {best})" if best.exists() else " (no evaluation yet)"))
    return 0


def _add_numerics_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--numerics",
        choices=("exact", "torch"),
        default="exact",
        help="policy inference: exact float64, the same on every CPU (default), or SB3's float32 predict",
    )


def cmd_evaluate(args: argparse.Namespace) -> int:
    from .compare import load_agent, run_compare

    agent = load_agent(args.model, env_id=args.env, prefer_best=not args.final, numerics=args.numerics)
    print(f"evaluating {agent.model_file} as {agent.name!r}")
    run_compare([agent], [args.suite], args.seeds, args.size, args.json, args.plot)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from .compare import load_agents, run_compare, zoo_models

    paths = args.models or zoo_models()
    if not paths:
        raise ConfigError("no --models given and agents/zoo/ holds no shipped model")
    run_compare(load_agents(paths, args.numerics), args.suites, args.seeds, args.size, args.json, args.plot)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Every (algo, seed) at one step budget as a Ray Tune trial, then the learning curves."""
    from .sweep import run_sweep

    runs = run_sweep(
        args.algos, args.seeds, args.env, args.timesteps, args.out, args.hyperparams, args.address, args.cpus_per_trial
    )
    from .curves import plot_learning_curves

    done = [r for r in runs if (r / "evaluations.jsonl").exists()]
    if done:
        plot_learning_curves(done, args.out / "learning_curves.png")
        print(f"wrote {args.out / 'learning_curves.png'} ({len(done)} of {len(runs)} runs)")
    finished = [r for r in runs if (r / "model.zip").exists()]
    if not finished:
        print(f"error: none of the {len(runs)} trials finished (their errors are above)", file=sys.stderr)
        return 1
    if finished:
        from .seeds import seed_rows, seed_table

        rows = seed_rows(finished, suites=args.table_suites, size=args.size)
        print(f"benchmark seed 0, {args.size} suites; IQM across runs with a 95 % bootstrap interval:")
        print(seed_table(rows))
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    """Optuna search (Tune search algorithm) with ASHA stopping on the evaluation's median settling."""
    from .sweep import run_tune

    best = run_tune(
        args.algo, args.trials, args.env, args.timesteps, args.out, args.address, args.cpus_per_trial, args.seed,
        hyperparams=args.hyperparams,
    )  # fmt: skip
    print(
        f"best median settling {best['median_settling_ms']:.1f} ms with --hyperparams "
        + " ".join(f"'{o}'" for o in best["overrides"])
    )
    print(f"wrote {args.out / 'best.json'}")
    return 0


def search_recipe(args: argparse.Namespace) -> Recipe:
    """The policy_search.Recipe an ``agents search`` command line runs."""
    from .policy_search import SHIPPED

    return SHIPPED._replace(
        generations=args.generations,
        population=args.population,
        margin_mm=args.margin_um * 1e-3,
        draws=args.draws,
        guard=args.guard,
        portable=args.portable,
        zoh=args.zoh,
        start=args.start,
        schedule=args.schedule,
        validation_sets=args.validation_sets,
        velocity_ff=args.velocity_ff,
    )


def cmd_search(args: argparse.Namespace) -> int:
    """CMA-ES policy search over the 2-DOF look-ahead / delay-test structure, one recipe seed after
    the other, then the per-seed table on the benchmark with its IQM."""
    from .policy_search import search, write_run
    from .seeds import seed_rows, seed_table

    recipe = search_recipe(args)
    runs = []
    for seed in args.seeds:
        out = args.out / f"search-seed{seed}"
        runs.append(out)
        if (out / "config.json").exists() and not args.force:  # an interrupted command, run again
            print(f"recipe seed {seed}: {out} holds its finished search (--force runs it again)", flush=True)
            continue
        result = search(seed, recipe, workers=args.workers)
        print(f"recipe seed {seed}: {result['wall_s']:.0f} s; wrote {write_run(out, result)}", flush=True)
    rows = seed_rows(runs, suites=args.table_suites, size=args.size)
    print(f"benchmark seed 0, {args.size} suites; IQM across runs with a 95 % bootstrap interval:")
    print(seed_table(rows))
    return 0


def _add_ray_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--address", help="join a running Ray cluster ('auto' or HOST:PORT); default: an embedded local Ray"
    )
    parser.add_argument("--cpus-per-trial", type=positive_int, default=1, help="CPUs each trial reserves (default 1)")


def cmd_ship(args: argparse.Namespace) -> int:
    from baselines.report import format_table

    from .zoo import ship

    dest = ship(args.run, args.name, use_best=not args.final, force=args.force)
    evaluation = __import__("json").loads((dest / "evaluation.json").read_text())
    for suite, ev in evaluation.items():
        print(format_table(ev["summary"], f"suite={suite}") + "\n")
    print(f"shipped {dest}")
    return 0


def cmd_convert(args: argparse.Namespace) -> int:
    from .model_io import convert_legacy_vecnormalize

    for path in convert_legacy_vecnormalize(args.run):
        print(f"wrote {path} (you may delete the .pkl)")
    return 0


def cmd_curves(args: argparse.Namespace) -> int:
    from .curves import plot_learning_curves

    missing = [str(r) for r in args.runs if not (r / "evaluations.jsonl").exists()]
    if missing:
        raise FileNotFoundError(f"no training run (evaluations.jsonl) in {', '.join(missing)}")
    out = args.out if args.out.suffix else args.out.with_suffix(".png")
    if out.is_dir():
        raise FileExistsError(f"--out {out} is a folder; name the PNG file to write")
    plot_learning_curves(args.runs, out)
    print(f"wrote {out}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from .export import export

    out = export(args.model, args.out, args.format)
    if args.format == "npz":
        print(f"wrote {out}: load with presliding_env.drive_policy.DrivePolicy.load({str(out)!r}) (numpy + numba only)")
    else:
        print(f"wrote {out}: input 'observation' (n, obs_dim) float32, output 'action' (n, 1), metadata presliding_env")
    return 0


def _add_benchmark_output_args(parser: argparse.ArgumentParser, plot_help: str) -> None:
    """--seeds, --size, --json, --plot: shared by evaluate and compare."""
    parser.add_argument("--seeds", type=parse_seeds, default=[0], help="e.g. 0-4 or 0,3 (default 0)")
    parser.add_argument("--size", choices=("full", "reduced"), default="full", help="reduced: fewer distances")
    parser.add_argument("--json", type=Path, help="write records + summary as JSON")
    parser.add_argument("--plot", type=Path, help=plot_help)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m agents", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help="train a residual agent (SB3) with checkpoints, tensorboard, evaluation")
    t.add_argument("--algo", choices=ALGOS, help="algorithm (default sac; with --resume: the run's)")
    t.add_argument("--env", help=f"registered env id (default {DEFAULT_ENV}; with --resume: the run's)")
    t.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V", help="env keyword overrides (YAML values)")
    t.add_argument(
        "--hyperparams", nargs="*", default=[], metavar="K=V", help="override keys of agents/configs/<algo>.yml"
    )
    t.add_argument("--timesteps", type=positive_int, help="total env steps (default: config n_timesteps)")
    t.add_argument(
        "--minutes", type=minutes_arg,
        help="stop after this much training time (evaluations excluded), evaluating there; with "
        "--hyperparams 'eval_at_minutes=[5, 10]' it evaluates at those times too",
    )  # fmt: skip
    t.add_argument("--seed", type=int, help="seed of model and envs (default 0; with --resume: the run's)")
    t.add_argument("--n-envs", type=positive_int, help="parallel envs in the native vector env (default: config)")
    t.add_argument("--out", type=out_folder, help="run directory (default runs/<algo>-<env>-seed<seed>)")
    t.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    t.add_argument(
        "--threads", type=thread_count, default=1, help="torch threads (default 1: faster than 2 for these small nets)"
    )
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    t.set_defaults(func=cmd_train)

    e = sub.add_parser("evaluate", help="benchmark one model next to P-PI and P-PI-FFFO")
    e.add_argument("--model", type=Path, required=True, help="run/zoo directory or model zip")
    e.add_argument("--env", help="fail unless the model was trained on this env id")
    e.add_argument("--final", action="store_true", help="use model.zip rather than best_model.zip")
    e.add_argument("--suite", choices=SUITES, default="settle", help="scenario suite (default settle)")
    _add_numerics_arg(e)
    _add_benchmark_output_args(e, "write settling time vs distance PNG")
    e.set_defaults(func=cmd_evaluate)

    c = sub.add_parser("compare", help="headline table: P-PI, P-PI-FFFO and the shipped agents on all suites")
    c.add_argument("--models", nargs="*", type=Path, help="agent directories (default: every agents/zoo/* model)")
    c.add_argument("--suites", type=parse_suites, default=list(SUITES), help="comma list (default: every suite)")
    _add_numerics_arg(c)
    _add_benchmark_output_args(c, "write one settling-time panel per suite as PNG")
    c.set_defaults(func=cmd_compare)

    w = sub.add_parser(
        "sweep",
        help="train algos x seeds at one step budget as Ray Tune trials, then plot learning curves",
        description="Runs every (algo, seed) as a Ray Tune trial (embedded local Ray unless --address); each "
        "writes the run folder agents train would. Interrupt it and run the same command again to finish the "
        "unfinished trials from their checkpoints. Needs the sweep extra.",
    )
    w.add_argument("--algos", type=parse_algos, default=["sac", "td3", "ppo"], help="comma list (default sac,td3,ppo)")
    w.add_argument("--seeds", type=parse_seeds, default=[0, 1, 2], help="e.g. 0-2 (default)")
    w.add_argument("--env", default=DEFAULT_ENV, help=f"registered env id (default {DEFAULT_ENV})")
    w.add_argument("--timesteps", type=positive_int, default=60000, help="steps per run (default 60000)")
    w.add_argument("--hyperparams", nargs="*", default=[], metavar="K=V", help="overrides for every run")
    w.add_argument("--out", type=out_folder, default=Path("runs/sweep"), help="folder of the runs (default runs/sweep)")
    w.add_argument(
        "--table-suites", type=parse_suites, default=["settle", "duty"],
        help="suites of the per-seed table printed at the end (default settle,duty)",
    )  # fmt: skip
    w.add_argument("--size", choices=["full", "reduced"], default="full", help="size of those suites (default full)")
    _add_ray_args(w)
    w.set_defaults(func=cmd_sweep)

    u = sub.add_parser(
        "tune",
        help="hyperparameter search: Optuna on Ray Tune, ASHA stopping on the median settling time",
        description="Samples --trials hyperparameter sets (learning rate, gamma, net width, and batch size / tau or "
        "epochs / clip range) with Optuna as Ray Tune's search algorithm; ASHA stops trials whose training "
        "evaluation (median settling time, reduced settle suite, seed 1000) lags. Writes best.json. Needs the "
        "sweep extra.",
    )
    u.add_argument("--algo", choices=ALGOS, default="sac", help="algorithm (default sac)")
    u.add_argument("--trials", type=positive_int, default=8, help="hyperparameter sets to try (default 8)")
    u.add_argument("--env", default=DEFAULT_ENV, help=f"registered env id (default {DEFAULT_ENV})")
    u.add_argument("--timesteps", type=positive_int, default=60000, help="steps per trial at most (default 60000)")
    u.add_argument("--seed", type=int, default=0, help="seed of the search and the trials (default 0)")
    u.add_argument("--hyperparams", nargs="*", default=[], metavar="K=V", help="fixed overrides for every trial")
    u.add_argument("--out", type=out_folder, default=Path("runs/tune"), help="folder of the trials (default runs/tune)")
    _add_ray_args(u)
    u.set_defaults(func=cmd_tune)

    from .policy_search import DRAWS, MAX_VALIDATION_SETS, SHIPPED, START, START_ZOH, STARTS, VELOCITY_FF

    r = sub.add_parser(
        "search",
        help="policy search: CMA-ES over the parameters of the 2-DOF look-ahead / delay-test structure",
        description="Runs the recipe of the shipped search-la-dd for each --seeds (its CMA-ES seed and training "
        "draws; never the benchmark's seed 0): CMA-ES over the 15 parameters of P-PI-AG-2DOF-ID-DD with a "
        "trajectory look-ahead and the sampled-exact trajectory (the identified inertia fed forward, the Coulomb "
        "term nominal), scored on training "
        "draws by the parts of the half-gap bar, the 10 best points "
        "re-scored on validation draws. Each seed writes OUT/search-seed<k>/config.json (about 10 min on two "
        "cores), which agents evaluate, compare and ship take like a trained run; a seed whose folder holds a "
        "finished search is kept, so an interrupted command finishes when run again. Then prints the "
        "per-seed table on benchmark seed 0 with the IQM across seeds. Needs the limit extra (cmaes).",
    )  # fmt: skip
    r.add_argument("--seeds", type=parse_seeds, default=[0], help="recipe seeds, e.g. 0-4 (default 0)")
    r.add_argument("--out", type=out_folder, default=Path("runs/search"), help="folder of runs (default runs/search)")
    r.add_argument(
        "--generations", type=positive_int, default=SHIPPED.generations,
        help=f"CMA-ES generations (default {SHIPPED.generations}, the shipped recipe)",
    )  # fmt: skip
    r.add_argument(
        "--population", type=positive_int, default=SHIPPED.population,
        help=f"candidates per generation, at least 4 (default {SHIPPED.population})",
    )  # fmt: skip
    r.add_argument(
        "--draws", choices=sorted(DRAWS), default=SHIPPED.draws,
        help=f"training draws per candidate (agents.policy_search.DRAWS; default {SHIPPED.draws}, the shipped recipe; "
        "wider: one more duty and robust seed)",
    )  # fmt: skip
    r.add_argument(
        "--margin-um", type=margin_um, default=SHIPPED.margin_mm * 1e3, metavar="UM",
        help="charge the bar's hard figures (largest overrun and motion before the start, p90 overshoot) "
        f"from UM µm inside their limits, 0 to the band (default {SHIPPED.margin_mm * 1e3:g}, the shipped recipe)",
    )  # fmt: skip

    def switch(name: str, help_: str) -> None:  # a Recipe field that is on or off, at the shipped recipe's
        on = getattr(SHIPPED, name)
        r.add_argument(f"--{name.replace('_', '-')}", dest=name, action=argparse.BooleanOptionalAction, default=on,
                       help=f"{help_}; {'on' if on else 'off'} by default, as in the shipped recipe")  # fmt: skip

    switch(
        "guard",
        "search the braking guard's trip too (brake_guard_share: while the reference moves, an axis that "
        "needs more than that share of the torque limit to stop at the stopped look-ahead point brakes as it needs)",
    )
    switch(
        "portable",
        "draw CMA-ES's candidates through its covariance's symmetric square root and round them, so "
        "the search is the same on any CPU; --no-portable: the cmaes package's own sampling, whose path depends on "
        "the CPU's BLAS kernel",
    )
    switch("zoh", "the sampled-exact trajectory (trajectory_zoh: it advances as the plant under the held torque does)")
    r.add_argument(
        "--start", choices=sorted(STARTS), default=SHIPPED.start,
        help="the search's start point (agents.policy_search.STARTS; la: P-PI-AG-2DOF-LA's trajectory and landing "
        f"with the delay-safe loop's; zoh: share {START_ZOH['share']:g} and a "
        f"{START_ZOH['landing_offset_mm'] * 1e3:g} µm landing, for --zoh; default {SHIPPED.start})",
    )  # fmt: skip
    switch(
        "schedule",
        "the delay-safe loop goes on identifying the inertia and scales its velocity loop's kp and ki "
        "by the identified over the nominal inertia where that is above 1 (delay_safe_inertia_schedule)",
    )
    switch(
        "velocity_ff",
        "search the share of the reference's own velocity the delay-safe loop adds to its velocity command "
        f"(delay_safe_velocity_ff, {VELOCITY_FF[1]:g}-{VELOCITY_FF[2]:g}; "
        f"started at {START['delay_safe_velocity_ff']:g})",
    )
    r.add_argument(
        "--validation-sets", type=int, choices=range(1, MAX_VALIDATION_SETS + 1), default=SHIPPED.validation_sets,
        metavar="N", help=f"sets of validation draws (1-{MAX_VALIDATION_SETS}, each like the training draws, on seeds "
        "200, 400, ... higher) that the points of lowest training cost are scored on before one is kept "
        f"(default {SHIPPED.validation_sets})",
    )  # fmt: skip
    r.add_argument(
        "--table-suites", type=parse_suites, default=["settle", "robust", "duty", "paper"],
        help="suites of the per-seed table printed at the end (default: all four)",
    )  # fmt: skip
    r.add_argument("--size", choices=["full", "reduced"], default="full", help="size of those suites (default full)")
    r.add_argument(
        "--workers", type=positive_int, default=min(os.cpu_count() or 1, SHIPPED.population),
        help="processes that evaluate a generation's candidates, one numba thread each (default: one per CPU, at "
        "most the population; 1: this process with numba's threads); the result does not depend on it",
    )  # fmt: skip
    r.add_argument("--force", action="store_true", help="search a seed again whose folder holds a finished search")
    r.set_defaults(func=cmd_search)

    z = sub.add_parser("ship", help="copy a run's model into agents/zoo/<name>/ with its benchmark evaluation")
    z.add_argument("--run", type=Path, required=True, help="run directory")
    z.add_argument("--name", required=True, help="zoo entry name")
    z.add_argument("--final", action="store_true", help="ship model.zip rather than best_model.zip")
    z.add_argument("--force", action="store_true", help="replace an existing zoo entry of that name")
    z.set_defaults(func=cmd_ship)

    v = sub.add_parser("convert", help="convert a trusted older run's vecnormalize.pkl (a pickle) to vecnormalize.npz")
    v.add_argument("run", type=Path, help="run or zoo directory whose .pkl files you trust")
    v.set_defaults(func=cmd_convert)

    x = sub.add_parser(
        "export",
        help="a trained policy as a torch-free drive plug-in (.npz for presliding_env.drive_policy.DrivePolicy)",
    )
    x.add_argument("--model", type=Path, required=True, help="run, checkpoint or zoo folder")
    x.add_argument("--out", type=Path, required=True, help="the file to write (.npz or .onnx, as --format)")
    x.add_argument(
        "--format", choices=("npz", "onnx"), default="npz",
        help="npz: numpy weights for presliding_env.drive_policy (default); onnx: normalization + network",
    )  # fmt: skip
    x.set_defaults(func=cmd_export)

    k = sub.add_parser("curves", help="learning curves (settling time and return vs steps) of training runs")
    k.add_argument("runs", nargs="+", type=Path, help="run directories; runs of one algo are grouped over seeds")
    k.add_argument("--out", type=Path, default=Path("learning_curves.png"), help="PNG to write")
    k.set_defaults(func=cmd_curves)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from .model_io import AgentLoadError
    from .sweep import SweepIncomplete
    from .train import TrainingInterrupted

    try:
        return int(args.func(args))
    except TrainingInterrupted as exc:
        print(str(exc), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (ConfigError, AgentLoadError, FileNotFoundError, FileExistsError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SweepIncomplete as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # disk full, read-only file system, a name too long, a folder where a file goes
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except ImportError as exc:
        if "sweep" in str(exc) or "cmaes" in str(exc):
            print(f"error: {exc}", file=sys.stderr)
        else:
            print(f"error: {exc}; install the agents extra: pip install -e '.[agents]' torch==2.13.0", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
