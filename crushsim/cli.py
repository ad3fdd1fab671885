"""The command line: thin Typer shims over scenario, runner and output.

Exit status: 0 done, 2 bad input (scenario, file exists, geometry), 3 unstable run.
Errors are one line on stderr, never a traceback.
"""

import dataclasses
import signal
import threading
from enum import Enum
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer

from crushsim import __version__
from crushsim.stops import clear_stop_requests, request_stop, stop_pending
from crushsim.errors import InputError, RunFailure, RunInterrupted, exit_status
from crushsim.scenario import ScenarioError, dump, load, with_settings

#: set by the first SIGINT or SIGTERM a command receives (``_ask_to_stop``; cleared as the
#: command's handlers go in, ``stop_on_signals``)
_signalled = threading.Event()
#: set where the ``crushsim`` program runs the command, whose process ends with it (not where
#: a test invokes a command in its own process)
_program = threading.Event()


class _Commands(typer.Typer):
    """The command line as the ``crushsim`` program runs it: once a signal has stopped a
    command, further SIGINT and SIGTERM are ignored until the process ends
    (``stop_on_signals``), so that its exit status is the command's (130), never the signal's
    (-15), however soon the second comes."""

    def __call__(self, *args, **kwargs):
        _program.set()
        return super().__call__(*args, **kwargs)


app = _Commands(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                help="crushsim: 2D DEM of crushable granular materials.")

def _print_version(value: bool) -> None:
    if value:
        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
def main(version: Annotated[bool, typer.Option(
        "--version", callback=_print_version, is_eager=True,
        help="print the crushsim version and exit")] = False) -> None:
    """crushsim: 2D DEM of crushable granular materials."""


ScenarioFile = Annotated[Path, typer.Argument(help="scenario TOML file", show_default=False)]
Settings = Annotated[list[str] | None, typer.Option(
    "--set", help="override a scenario key, table.key=value (TOML value), repeatable")]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="print only errors, notes and the "
                                     "result (no progress, no 'wrote' lines; a run's log file is "
                                     "still written)")]


class FigureFormat(str, Enum):
    png = "png"
    pdf = "pdf"
    svg = "svg"

    def __str__(self) -> str:
        return self.value


Format = Annotated[FigureFormat, typer.Option(
    "--format", help="file format of the figures (the animation is a GIF whatever it is)")]
Dpi = Annotated[int, typer.Option(help="resolution of PNG figures, dots per inch", min=10)]


@contextmanager
def _figures(figure_format: FigureFormat, dpi: int):
    """Figures written within the block take this format and resolution (output.style)."""
    from crushsim.output import style

    with style.output(figure_format.value, dpi):
        yield


def _echo(quiet: bool):
    """What a command prints as it goes (progress, "wrote" lines): nothing with --quiet."""
    return (lambda message: None) if quiet else (lambda message: typer.echo(message, err=True))


def _say_if_compiling(report, quiet: bool) -> None:
    """On a cold compile cache the first run compiles every kernel before its first step: say
    so, on the terminal and in the log, rather than sit silent for a minute or more."""
    from crushsim.kernels._jit import cache_is_warm

    if not cache_is_warm():
        line = ("compiling the kernels: a minute or two, once for this version of crushsim "
                "(numba keeps them in its cache, NUMBA_CACHE_DIR)")
        report.write(line)
        if not quiet:
            typer.echo(line, err=True)


def fail(message: str, code: int) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def output_file(path: Path) -> Path:
    """``--output`` as given, refused (exit 2) unless it names an HDF5 file."""
    from crushsim.guards import run_file_name

    try:
        return run_file_name(path)
    except InputError as exc:
        fail(str(exc), 2)


#: what a command reports as "error: ..." with its exit status (crushsim.errors), never as a
#: traceback
FAILURES = (InputError, RunFailure, RunInterrupted)


def _in_finalizer(frame) -> bool:
    """Whether the interrupted ``frame`` is an object's finalizer (``__del__``) or a weak
    reference's callback: Python swallows an exception raised there, printing it."""
    if frame is None:
        return False
    code = frame.f_code
    return code.co_name == "__del__" or Path(code.co_filename).name == "weakref.py"


def _ask_to_stop(signum, frame):
    """The first SIGINT or SIGTERM asks the run to stop at its next chunk boundary (a handler that
    raised would do so anywhere, even inside a finalizer that swallows it); a second one raises
    KeyboardInterrupt at once, unless it lands in a finalizer, where the raise would be lost
    (and printed): the stop the first one asked for is still pending then."""
    name = signal.Signals(signum).name
    _signalled.set()
    if stop_pending():
        if _in_finalizer(frame):
            return
        raise KeyboardInterrupt(name)
    request_stop(name)


@contextmanager
def stop_on_signals():
    """While a command runs, SIGINT (Ctrl-C) and SIGTERM (a scheduler's or `kill`'s) end its run
    cleanly: the step loop stops at its next chunk boundary, at most a history interval later,
    and the file is closed resumable. Only the command line installs these handlers; a program
    that calls crushsim.runner keeps its own. Afterwards the handlers are those before, but in
    the ``crushsim`` program once a signal has stopped the command: there SIGINT and SIGTERM
    are ignored from here on, for the process ends with the command, and the handlers before
    (the default actions) would let a second signal close on the first end it with -15
    instead of the command's 130 (seen: about one time in 25, the second 50 ms after the first,
    beside a busy process)."""
    clear_stop_requests()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _signalled.clear()
    previous = {s: signal.signal(s, _ask_to_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s in previous:  # nothing lands while the handlers change
            signal.signal(s, signal.SIG_IGN)
        if not (_program.is_set() and _signalled.is_set()):
            for s, handler in previous.items():
                signal.signal(s, handler)
        clear_stop_requests()


def read(path: Path, settings: list[str] | None = None):
    """The scenario in ``path`` with ``--set`` overrides; a bad one ends with exit status 2. A
    ``--set`` that switches a mode on (a key of a table the file does not have) says so."""
    from crushsim.scenario import table_names, table_of

    try:
        base = load(path)
        sc = with_settings(base, settings) if settings else base
    except ScenarioError as exc:
        fail(str(exc), 2)
    for name in table_names(sc):
        if table_of(base, name) is None and table_of(sc, name) is not None:
            typer.echo(f"note: --set switches [{name}] on: {path} has no [{name}] table, and "
                       f"with none the mode is off", err=True)
    return sc


@app.command()
def check(scenario: ScenarioFile, settings: Settings = None, quiet: Quiet = False) -> None:
    """Validate a scenario and print it fully resolved (every default filled in); with
    --quiet only the exit status (0: sound) and any error."""
    sc = read(scenario, settings)
    if not quiet:
        typer.echo(dump(sc), nl=False)


@app.command()
def run(
    scenario: ScenarioFile,
    output: Annotated[Path | None, typer.Option("--output", "-o",
                      help="HDF5 file to write [default: results/<run.name>.h5]")] = None,
    overwrite: Annotated[bool, typer.Option(help="replace an existing output file")] = False,
    plots: Annotated[bool, typer.Option(help="write figures beside the output")] = True,
    figure_format: Format = FigureFormat.png,
    dpi: Dpi = 200,
    max_steps: Annotated[int | None, typer.Option(help="stop after this many steps (smoke runs)",
                                                  min=1)] = None,
    twins: Annotated[bool, typer.Option(
        help="run the crushable scenario and its unbreakable twin from one recorded sample")] = False,
    sample: Annotated[Path | None, typer.Option(
        help="start from this recorded sample (a *_sample.h5 file) instead of a new one")] = None,
    resume: Annotated[bool, typer.Option(
        help="go on from the last checkpoint of an interrupted or killed run (one finished is "
             "left as it is, one not begun is begun)")] = False,
    unbreakable: Annotated[bool, typer.Option(
        help="run the scenario with its breakage table left out (the unbreakable twin)")] = False,
    quiet: Quiet = False,
    settings: Settings = None,
) -> None:
    """Run a scenario: HDF5 history and snapshots, then figures (PNG unless --format); a
    progress line on the terminal and a log <output>.log beside the output."""
    from crushsim.progress import Reporter

    sc = read(scenario, settings)
    if resume and overwrite:
        fail("--resume and --overwrite contradict each other: --resume goes on with the file, "
             "--overwrite starts it again; give one of them", 2)
    if unbreakable and twins:
        fail("--unbreakable and --twins contradict each other: --twins runs both twins; give "
             "one of them", 2)
    if unbreakable:
        sc = dataclasses.replace(sc, breakage=None)
    if sample is not None and not sample.is_file():
        fail(f"--sample {sample}: no such file; record one with `crushsim sample {scenario}`", 2)
    path = output_file(output or Path("results") / f"{sc.run.name}.h5")
    with _figures(figure_format, dpi):
        _refuse_up_front(sc, scenario, path, overwrite=overwrite, plots=plots, twins=twins,
                         sample=sample, resume=resume)
    path.parent.mkdir(parents=True, exist_ok=True)
    with Reporter(path.with_suffix(".log"), quiet=quiet) as report:
        report.write(f"crushsim {__version__}: {scenario} -> {path} (seed {sc.run.seed}"
                     f"{', twins' if twins else ''}{', resume' if resume else ''}"
                     f"{f', sample {sample}' if sample is not None else ''})")
        _say_if_compiling(report, quiet)
        with _figures(figure_format, dpi):
            summaries = _run(sc, scenario, path, report, overwrite=overwrite, plots=plots,
                             max_steps=max_steps, twins=twins, sample=sample, resume=resume)
        report.begin()
        for s in summaries:
            for note in s.notes:
                report.write(note)
                typer.echo(note, err=True)
            report.write(f"{s.path}: {s.status}, {s.steps} steps, {s.wall_seconds:.1f} s")
    for s in summaries:
        typer.echo(f"{s.path}: {s.status}: {s.steps} steps, {s.n_disks} disks, {s.n_broken} "
                   f"breaks, {s.wall_seconds:.1f} s ({s.particle_steps_per_second:.3g} "
                   f"particle-steps/s in the kernel), energy closure error {s.energy_error:.2e}")
        for fig in s.figures:
            _echo(quiet)(f"wrote {fig}")


def _refuse_up_front(sc, scenario: Path, path: Path, *, overwrite, plots, twins, sample, resume):
    """What `run` refuses before its log is opened (crushsim.guards): an output in the way of
    a file, a sample that does not belong to the scenario."""
    from crushsim.guards import check_memory, check_output, check_sample

    targets = [path]
    if twins:
        targets.append(path.with_name(f"{path.stem}_unbreakable{path.suffix}"))
    try:
        for target in targets:
            check_output(target, overwrite=overwrite, resume=resume, protocol=sc.run.protocol,
                         plots=plots, sample=sample)
        if sample is not None:
            check_sample(sc, sample)
        check_memory(sc)
    except InputError as exc:
        fail(f"{scenario}: {exc}", 2)


def _run(sc, scenario: Path, path: Path, report, *, overwrite, plots, max_steps, twins, sample,
         resume):
    """The run or twins behind ``run``; every failure is one line (logged once the run has
    begun, then exit status); a refusal before it began leaves no log."""
    import traceback

    from crushsim.runner import run_scenario, run_twins  # numba compiles on use

    def stop(message: str, code: int, refused: bool = False) -> None:
        if not refused:
            report.begin()
        report.write(f"error: {message}")
        fail(message, code)  # the Reporter's with-block in run() closes the bar and the log

    try:
        with stop_on_signals():
            if twins:
                return run_twins(sc, path, overwrite=overwrite, plots=plots, max_steps=max_steps,
                                 progress=report, resume=resume, sample=sample)
            return [run_scenario(sc, path, overwrite=overwrite, plots=plots, max_steps=max_steps,
                                 sample=sample, progress=report, resume=resume)]
    except RunFailure as exc:
        held = getattr(exc, "run_file", path)
        stop(f"{scenario}: {exc}; the file {held} holds the run up to that point", 3)
    except FAILURES as exc:
        stop(f"{scenario}: {exc}", exit_status(exc),
             refused=isinstance(exc, InputError) and not report.begun)
    except FileExistsError as exc:
        stop(f"{scenario}: {exc}", 2, refused=not report.begun)
    except OSError as exc:  # e.g. a file system that is full, or went away
        where = exc.filename or path
        stop(f"{scenario}: cannot write {where}: {exc.strerror or exc}; free the space, close "
             "whatever holds it or pick another --output", 2)
    except Exception as exc:  # a bug: one line here, the traceback in the log
        report.begin()
        report.write("".join(traceback.format_exception(exc)).rstrip())
        stop(f"{scenario}: unexpected {type(exc).__name__}: {exc} (a crushsim bug: "
             f"{path.with_suffix('.log')} holds the traceback; please report it)", 1)


@app.command()
def sample(
    scenario: ScenarioFile,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="state file to write "
                      "[default: results/<run.name>_sample.h5]")] = None,
    overwrite: Annotated[bool, typer.Option(help="replace an existing sample file")] = False,
    quiet: Quiet = False,
    settings: Settings = None,
) -> None:
    """Record the sample both twins start from (the protocol's preparation, breakage off), so
    that `run --sample` and `run --unbreakable --sample` can run the twins as separate jobs."""
    from crushsim.progress import Reporter
    from crushsim.runner import record_sample

    from crushsim.guards import check_memory, check_sample_output

    sc = read(scenario, settings)
    path = output_file(output or Path("results") / f"{sc.run.name}_sample.h5")
    try:
        check_sample_output(path, overwrite=overwrite)
        check_memory(sc)
    except InputError as exc:
        fail(f"{scenario}: {exc}", 2)
    path.parent.mkdir(parents=True, exist_ok=True)
    with Reporter(path.with_suffix(".log"), quiet=quiet) as report:
        report.write(f"crushsim {__version__}: {scenario} -> {path} (seed {sc.run.seed}, sample)")
        _say_if_compiling(report, quiet)
        try:
            with stop_on_signals():
                record_sample(sc, path, progress=report)
        except FAILURES as exc:
            if report.begun or not isinstance(exc, InputError):  # a refusal leaves no log
                report.begin()
            report.write(f"error: {scenario}: {exc}")
            fail(f"{scenario}: {exc}", exit_status(exc))
        except OSError as exc:
            report.begin()
            report.write(f"error: {scenario}: {exc}")
            fail(f"{scenario}: cannot write {exc.filename or path}: {exc.strerror or exc}; "
                 "free the space or pick another --output", 2)
        report.begin()
        report.write(f"wrote {path}")
    _echo(quiet)(f"wrote {path}")


@app.command()
def analyze(
    runs: Annotated[list[Path], typer.Argument(help="run HDF5 files (twins are paired by their "
                                                    "recorded sample)", show_default=False)],
    out: Annotated[Path, typer.Option("--output", "-o", "--out", help="folder to write into")] = Path(
        "results/analysis"),
    cutoff: Annotated[float, typer.Option(help="Hardin's cut-off diameter, m (sizes below it "
                                               "have no breakage potential; Hardin: 0.074 mm)",
                                          min=1e-9)] = 7.4e-5,
    figure_format: Format = FigureFormat.png,
    dpi: Dpi = 200,
    quiet: Quiet = False,
) -> None:
    """Post-process run files: summary.json, summary.md and figures for each run, and for twins
    side by side."""
    from crushsim.analysis.report import analyze as report

    for path in runs:
        if not path.is_file():
            fail(f"{path}: no such run file; give the .h5 files written by crushsim run", 2)
        _refuse_a_failed_run(path)
    try:
        written = report(runs, out, cutoff, format=figure_format.value, dpi=dpi)
    except (OSError, KeyError, ValueError) as exc:
        fail(f"cannot analyse: {exc}; give run files written by crushsim run (not a "
             "*_sample.h5 state)", 2)
    for path in written:
        _echo(quiet)(f"wrote {path}")


def _refuse_a_failed_run(path: Path) -> None:
    """A run that failed (an unexpected error) holds no result to analyse: exit 2."""
    from crushsim.output.hdf5 import read_attrs

    try:
        run = read_attrs(path, "run")
    except (OSError, KeyError):
        return  # not a run file: analyze says so
    if run.get("status") == "failed":
        fail(f"{path}: the run failed ({run.get('message') or 'no message'}) and holds no "
             "result to analyse; fix the cause and run it again with crushsim run --overwrite",
             2)


@app.command()
def report(
    results: Annotated[Path, typer.Argument(help="folder of run files (make all: results/all)",
                                            show_default=False)],
    scenarios: Annotated[Path, typer.Option(help="folder of the scenario files the sections "
                                                 "link to")] = Path("scenarios"),
    quiet: Quiet = False,
) -> None:
    """Every study in one document: analyze every finished run in RESULTS, then write
    RESULTS/report.md and RESULTS/report.html (crushable against unbreakable, key figures,
    the figures of analyze)."""
    from crushsim.analysis.document import write_report

    if not results.is_dir():
        fail(f"{results}: no such folder; give the folder the runs were written to, e.g. "
             "results/all (make all)", 2)
    if not any(results.glob("*.h5")) and not any(results.glob("ensembles/*/ensemble.json")):
        fail(f"{results}: no run files (*.h5) nor ensembles in it; give the folder the runs "
             "were written to, e.g. results/all (make all)", 2)
    try:
        written = write_report(results, scenarios)
    except (OSError, KeyError, ValueError) as exc:
        fail(f"cannot build the report from {results}: {exc}", 2)
    for path in written:
        _echo(quiet)(f"wrote {path}")


@app.command()
def study(
    scenario: ScenarioFile,
    out: Annotated[Path | None, typer.Option("--output", "-o", "--out", help="folder to write into [default: "
                                             "results/study_<run.name>]")] = None,
    samples: Annotated[int, typer.Option(min=1, help="samples every rung runs on: 1, the "
                                                      "rungs against the reference on one "
                                                      "sample; more, paired biases with "
                                                      "intervals")] = 1,
    scheduler: Annotated[str | None, typer.Option(
        help="with --samples: run on this Dask cluster instead of local processes")] = None,
    workers: Annotated[int, typer.Option(min=1, help="with --samples: local processes at a "
                                                      "time")] = 2,
    settings: Settings = None,
    quiet: Quiet = False,
) -> None:
    """Error against run time: the timestep, loading speed, mass scaling and comminution limit
    ladders from recorded samples against the finest run; study.md, study.json, study.png."""
    from crushsim.accuracy import run_study, run_study_ensemble

    sc = read(scenario, settings)
    folder = out or Path("results") / f"study_{sc.run.name}"
    if samples > 1:
        try:
            result = run_study_ensemble(sc, folder, samples, scheduler=scheduler,
                                        workers=workers, progress=_echo(quiet))
        except FAILURES as exc:
            fail(f"{scenario}: {exc}", exit_status(exc))
        except OSError as exc:
            fail(f"{scenario}: {exc}; check the --scheduler address or the --out folder", 2)
        for row in result["rows"]:
            typer.echo(f"{row['control']} {row['setting']}: {row['completed']}/{samples} "
                       f"completed, {row['wall_seconds']['mean']:.1f} s, bias resolved in: "
                       f"{', '.join(row['resolved']) or '-'}")
        for control, setting in result["knees"].items():
            typer.echo(f"knee of {control}: {setting}")
        typer.echo(f"wrote {folder / 'study.md'}, {folder / 'study.json'}, {folder / 'study.png'}")
        return
    try:
        with stop_on_signals():
            result = run_study(sc, folder, progress=_echo(quiet))
    except FAILURES as exc:
        fail(f"{scenario}: {exc}", exit_status(exc))
    except OSError as exc:
        fail(f"{scenario}: cannot write {exc.filename or folder}: {exc.strerror or exc}; pick "
             "another --out folder", 2)
    for row in result["rows"]:
        typer.echo(f"{row['control']} {row['setting']}: {row['status']}, "
                   f"{row['wall_seconds']:.1f} s, largest error {row.get('max_error', float('nan')):.3g}")
    typer.echo(f"wrote {folder / 'study.md'}, {folder / 'study.json'}, {folder / 'study.png'}")


@app.command()
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="sweep TOML file: [sweep] scenario, [set], "
                                                    "[vary]", show_default=False)],
    out: Annotated[Path | None, typer.Option("--output", "-o", "--out", help="folder to write into [default: "
                                             "results/sweep_<file stem>]")] = None,
    scheduler: Annotated[str | None, typer.Option(
        help="run on this Dask cluster (dask.distributed scheduler address, e.g. "
             "tcp://head:8786) instead of local processes")] = None,
    workers: Annotated[int | None, typer.Option(
        min=1, help="local processes at a time [default: the file's [sweep] workers]")] = None,
    overwrite: Annotated[bool, typer.Option(
        help="run every variant again (by default finished ones are skipped)")] = False,
    quiet: Quiet = False,
) -> None:
    """Run every variant of a base scenario (lists, ranges, seeds), skip the finished ones, and
    gather their headline figures into sweep.csv and sweep.png."""
    from crushsim.sweep import run_sweep

    folder = out or Path("results") / f"sweep_{sweep_file.stem}"
    try:
        result = run_sweep(sweep_file, folder, scheduler=scheduler, workers=workers,
                           overwrite=overwrite, progress=_echo(quiet))
    except FAILURES as exc:
        fail(str(exc), exit_status(exc))
    except OSError as exc:  # e.g. no scheduler at that address
        fail(f"{sweep_file}: {exc}; check the --scheduler address or the --out folder", 2)
    failed = f", {result['failed']} failed (their rows say why)" if result["failed"] else ""
    typer.echo(f"{result['ran']} variants run, {result['skipped']} already finished{failed}; "
               f"wrote {result['csv']} and {result['figure']}")


@app.command()
def ensemble(
    scenario: ScenarioFile,
    samples: Annotated[int, typer.Option(min=2, help="independent samples (seeds from the "
                                                      "file's [run] seed up)")] = 8,
    out: Annotated[Path | None, typer.Option("--output", "-o", "--out", help="folder to write into [default: "
                                             "results/ensemble_<run.name>]")] = None,
    scheduler: Annotated[str | None, typer.Option(
        help="run on this Dask cluster (dask.distributed scheduler address, e.g. "
             "tcp://head:8786) instead of local processes")] = None,
    workers: Annotated[int, typer.Option(min=1, help="local processes at a time")] = 2,
    settings: Settings = None,
    quiet: Quiet = False,
) -> None:
    """N samples of a scenario, both twins from each: every headline figure with its 95 %
    confidence interval, and the crushing effect as paired differences; ensemble.json,
    ensemble.md and figures. Finished members are skipped, so a larger --samples adds to it."""
    from crushsim.ensemble import run_ensemble

    sc = read(scenario, settings)
    folder = out or Path("results") / f"ensemble_{sc.run.name}"
    try:
        result = run_ensemble(sc, samples, folder, scheduler=scheduler, workers=workers,
                              progress=_echo(quiet))
    except FAILURES as exc:
        fail(f"{scenario}: {exc}", exit_status(exc))
    except OSError as exc:  # e.g. no scheduler at that address
        fail(f"{scenario}: {exc}; check the --scheduler address or the --out folder", 2)
    typer.echo(f"{result['ran']} members run, {result['skipped']} already finished; wrote "
               f"{result['json']}, {result['markdown']}"
               + "".join(f", {p}" for p in result["figures"]))


@app.command()
def version() -> None:
    """Print the crushsim version."""
    typer.echo(__version__)


@app.command()
def bench(
    lammps: Annotated[bool, typer.Option("--lammps", help="run the same cases in LAMMPS")] = False,
    json_out: Annotated[Path | None, typer.Option("--json", help="also write the results as JSON")] = None,
    repeats: Annotated[int, typer.Option(min=1, help="rounds of B1, B2 (each: one thread, two "
                                         "threads, what the machine's two cores give two "
                                         "threads then, and LAMMPS beside them) and B5 (one, "
                                         "two and automatic threads beside a busy loop); "
                                         "medians are shown, and the ratios within each "
                                         "round")] = 3,
    steps: Annotated[int, typer.Option(min=100, help="timed steps of B1 and B2")] = 2000,
    cache: Annotated[Path, typer.Option(help="where the settled bed and LAMMPS files live")] = Path(
        "results/bench"),
    quiet: Quiet = False,
) -> None:
    """Time the core on the standard cases (B1 dense bed, B2 crushed bed, B3 small systems, B4
    one and two threads, B5 beside a competing process), optionally side by side with LAMMPS."""
    from crushsim import bench as cases
    from crushsim import lammps as lmp

    if lammps and not lmp.available():
        fail("LAMMPS is not installed (lmp and mpirun): run `make bench-lammps`, which installs "
             "it from Debian", 2)
    results, extra = cases.run_all(cache, with_lammps=lammps, repeats=repeats, steps=steps,
                                   progress=_echo(quiet))
    typer.echo(cases.table(results))
    for line in (cases.ratios(results) + cases.round_ratios(extra["rounds"])
                 + cases.alternated_ratios(extra["alternated"])):
        typer.echo(line)
    typer.echo(f"peak memory {extra['peak_memory_mb']:.0f} MB; first step of a fresh process: "
               f"{extra['cached_start_seconds']:.2f} s with the compile cache, "
               f"{extra['cold_start_seconds']:.1f} s without")
    if json_out is not None:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(cases.to_json(results, extra))
        _echo(quiet)(f"wrote {json_out}")
