"""Command-line design studies: ``taskenergy study STUDY.toml --out results.zarr`` and ``study-plot``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any, Optional

import numpy as np
import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.text import Text

from .cli import Whole, _error, _fail, _row, _say, _table, app, console
from .errors import InputError
from .files import check_output_dir, check_output_file


class RateColumn(ProgressColumn):
    """Blocks per minute, once known."""

    def render(self, task: Any) -> Text:
        return Text("" if not task.speed else f"{60 * task.speed:.3g} blocks/min")


def _store_size(path: Path) -> int:
    """Bytes of the files of a store [B]."""
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def _summary(path: Path) -> None:
    """The store's designs: how many are usable, and the best one with its placement."""
    from .study import open_study
    from .study_plots import usable

    ds = open_study(path)
    ok = usable(ds).values
    E = np.where(ok, ds.E_min.values, np.nan)
    table = _table(f"study {path}: {int(ds.done.values.sum())} of {ds.done.size} designs done", "quantity", "value")
    _row(table, "usable designs (feasible, within limits)", f"{int(ok.sum())}")
    if ok.any():
        best = np.unravel_index(np.nanargmin(E), E.shape)
        where = {d: ds[d].values[i] for d, i in zip(ds.E_min.dims, best)}
        _row(table, "best design", ", ".join(f"{ds[d].attrs.get('study_key', d)} = {v}" for d, v in where.items()))
        _row(table, "its E_min [J]", f"{E[best]:.5g}")
        at = ds.isel(dict(zip(ds.E_min.dims, best)))
        for name in sorted(v for v in ds.data_vars if v.endswith("_min") and v != "E_min"):
            _row(table, f"  at {name.removesuffix('_min')} [{ds[name].attrs['units']}]", f"{float(at[name]):.5g}")
    _row(table, "store size [MB]", f"{_store_size(path) / 1e6:.3g}")
    console.print(table)


def _plot(store: Path, figure: Path) -> None:
    from .plots import save_figure
    from .provenance import flat
    from .study import open_study
    from .study_plots import plot_study

    ds = open_study(store)
    attrs = {k: v for k, v in ds.attrs.items() if k != "study_file"}
    _say(f"wrote {save_figure(plot_study(ds), figure, provenance=flat(attrs))}")


@app.command("study")
def study(
    study_file: Annotated[Path, typer.Argument(help="the study file (TOML): robot, task, placements, design axes (docs/studies.md)")],
    out: Annotated[Path, typer.Option(help="the Zarr store of the results (rerun on it to resume)")],
    scheduler: Annotated[str, typer.Option(help="local (a LocalCluster, one process per core), synchronous (in this process), or tcp://HOST:PORT of a running Dask scheduler")] = "local",
    workers: Annotated[Optional[int], typer.Option(parser=Whole(1, 1024), help="worker processes of --scheduler local, 1..1024 (default: one per core)")] = None,
    threads: Annotated[Optional[int], typer.Option(parser=Whole(1, 4 * (os.cpu_count() or 1)), help="threads for a block's placements (default: the cores with --scheduler synchronous, 1 on a Dask worker); results are identical for any count")] = None,
    restart: Annotated[bool, typer.Option(help="delete the store's results and start over")] = False,
    plot: Annotated[Optional[Path], typer.Option(help="also draw E_min against the design axes (png, pdf, svg, ...)")] = None,
) -> None:
    """Design study: every design (the product of the design axes) over its placement map or optimum, on Dask, into Zarr, resumable."""
    from .study import check_scheduler, load_study, run_study

    try:
        check_output_dir(out, "--out")
        if plot is not None:
            check_output_file(plot, "--plot", figure=True)
        check_scheduler(scheduler, workers)
        spec = load_study(study_file)
        with Progress(TextColumn("blocks"), BarColumn(), MofNCompleteColumn(), RateColumn(), TimeRemainingColumn(),
                      console=console, transient=True, disable=not console.is_terminal) as bar:  # fmt: skip
            bar_task = bar.add_task("blocks", total=None)

            def started(pending: int, total: int) -> None:
                if pending < total:
                    _say(f"resuming {out}: {total - pending} of {total} blocks done, {pending} to go")
                bar.update(bar_task, total=pending)

            def progress(k: int, failure: Any) -> None:
                if failure is not None:
                    _error(f"block {failure.block} ({failure.designs}) failed: {failure.error}")
                bar.advance(bar_task)

            report = run_study(spec, out, scheduler=scheduler, workers=workers, threads=threads, restart=restart,
                               started=started, progress=progress)  # fmt: skip
    except InputError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _error(f"interrupted: the blocks written so far are kept in {out}; rerun the same command to resume"
               if out.exists() else f"interrupted before {out} was made: nothing written")  # fmt: skip
        raise typer.Exit(130) from None
    _say(f"{report.computed} blocks computed, {report.skipped} already done, {len(report.failures)} failed, "
         f"of {report.blocks}")  # fmt: skip
    _summary(out)
    if plot is not None:
        _plot(out, plot)
    if report.failures:
        _error(f"{len(report.failures)} blocks failed (listed above); rerun the same command to retry them")
        raise typer.Exit(1)


@app.command("study-plot")
def study_plot(
    store: Annotated[Path, typer.Argument(help="a Zarr store written by `taskenergy study`")],
    out: Annotated[Optional[Path], typer.Option(help="the figure (png, pdf, svg, ...); default: the store's name with .png")] = None,
) -> None:
    """E_min against each design axis (lines; a heatmap for two axes), infeasible designs marked."""
    from .study import open_study

    figure = out if out is not None else store.with_suffix(".png")
    try:
        check_output_file(figure, "--out", figure=True)
        open_study(store)
    except InputError as exc:
        _fail(exc)
    _plot(store, figure)
