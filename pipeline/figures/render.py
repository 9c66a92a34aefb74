"""Rendering a stage's figures: in parallel, and only those whose data changed.

A figure is a module-level function of plain data (``make(*args) -> Figure``). Its key is the
content of what it is drawn from (:func:`pipeline.cache.value_key`: the arguments by value,
files by content, the pipeline's code) and the matplotlib version. :func:`render_figures`
redraws a figure only when its key differs from the one recorded when its files were written
(``<out_dir>/.figures_<owner>.json``, :class:`pipeline.cache.OutputRecord`); an unchanged
figure's files are kept and touched. Figures are drawn in worker processes
(:func:`pipeline.parallel.map_runs`), which return the file bytes; the files are written here,
atomically.

Adding a day-1 participant, for instance, changes no figure of the day-2 session, so those
are not redrawn.
"""

from __future__ import annotations

import io
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: File formats of every figure (as :func:`pipeline.io.save_figure`).
FORMATS = ("png", "pdf")
DPI = 200


@dataclass(frozen=True)
class FigureJob:
    """One figure: ``make(*args)`` saved as ``<out_dir>/<stem>.png`` and ``.pdf``.

    ``key`` defaults to :func:`figure_key` of ``make`` and ``args``; give it when the args do
    not hold the data by value (then it must cover everything the figure shows).
    """

    stem: str
    make: Callable[..., Any]
    args: tuple = ()
    key: str | None = field(default=None)

    def content_key(self) -> str:
        return self.key if self.key is not None else figure_key(self.make, *self.args)


def figure_key(make: Callable[..., Any], *args: Any) -> str:
    """Content key of the figure ``make(*args)``: its data, the pipeline's code, matplotlib."""
    import matplotlib

    from pipeline.cache import value_key

    return value_key(f"{make.__module__}.{make.__qualname__}", matplotlib.__version__, *args)


def _render(job: tuple) -> dict[str, bytes] | None:
    """The file bytes of one figure (in a worker); None when ``make`` draws nothing."""
    import matplotlib.pyplot as plt

    make, args = job
    fig = make(*args)
    if fig is None:
        return None
    files = {}
    for fmt in FORMATS:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=DPI, bbox_inches="tight")
        files[fmt] = buf.getvalue()
    plt.close(fig)
    return files


def render_figures(jobs: list[FigureJob], out_dir: str | Path, owner: str, *, force: bool = False,
                   workers: int = 0) -> list[Path]:
    """Write every figure of ``jobs`` into ``out_dir``, redrawing only the changed ones.

    ``owner`` names the record of keys (one per stage, so stages may share a folder).
    Figures recorded by an earlier call of the same owner but absent from ``jobs`` (or drawing
    nothing now) are deleted. ``force`` redraws everything. Returns the files written or kept.
    """
    from pipeline.cache import OutputRecord
    from pipeline.io import atomic_path
    from pipeline.parallel import map_runs

    out_dir = Path(out_dir)
    record = OutputRecord(out_dir / f".figures_{owner}.json", force=force)
    keys = [job.content_key() for job in jobs]
    paths = [[out_dir / f"{job.stem}.{fmt}" for fmt in FORMATS] for job in jobs]
    todo = []
    for i, job in enumerate(jobs):
        if record.current(job.stem, keys[i], paths[i]):
            record.keep(job.stem, keys[i], paths[i])
        else:
            todo.append(i)
    rendered = map_runs(_render, [(jobs[i].make, jobs[i].args) for i in todo], workers=workers, desc="figures",
                        progress=False)
    for i, files in zip(todo, rendered):
        if files is None:
            continue
        for fmt, target in zip(FORMATS, paths[i]):
            with atomic_path(target) as tmp:
                tmp.write_bytes(files[fmt])
        record.made(jobs[i].stem, keys[i], paths[i])
    record.close()
    if record.n_kept:
        print(f"hsc {owner}: {len(todo)} figure(s) drawn, {record.n_kept} unchanged", file=sys.stderr)
    return [p for i, job in enumerate(jobs) if job.stem in record.new for p in paths[i]]
