"""Rendering a stage's figures: in parallel, and only those whose data changed.

A figure is a module-level function of plain data (``make(*args) -> Figure``). Its key is the
content of what it is drawn from (:func:`pipeline.cache.value_key`: the arguments by value,
files by content, the pipeline's code) and the matplotlib version. :func:`render_figures`
redraws a figure only when its key differs from the one recorded when its files were written
(``<out_dir>/.figures_<owner>.json``, :class:`pipeline.cache.OutputRecord`); an unchanged
figure's files are kept and touched. A figure drawn before is also kept by its key in the
cache folder (:class:`pipeline.cache.OutputStore`), so that one deleted with the stage's outputs (``dvc
repro`` deletes them before it runs a stage) is copied back, not drawn again. Figures are drawn in worker processes
(:func:`pipeline.parallel.map_runs`; ``workers=1``: in this process), which return the file
bytes; the files are written here, atomically, in each format of the ``figures`` section
(``cfg``; PNG by default) at the figure's own size (no tight bounding box: figures are drawn
at their print width, :mod:`pipeline.figures.style`).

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

#: File formats when no ``figures`` section is given (its default).
FORMATS = ("png",)
DPI = 200


@dataclass(frozen=True)
class FigureJob:
    """One figure: ``make(*args)`` saved as ``<out_dir>/<stem>.<format>`` for each of ``figures.formats``.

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
    from pipeline.cache import value_key

    return value_key(f"{make.__module__}.{make.__qualname__}", _matplotlib_version(), *args)


def _matplotlib_version() -> str:
    # from the installed metadata: importing matplotlib (0.3-0.5 s) only to find that every
    # figure is unchanged would cost more than checking them
    from importlib.metadata import version

    return version("matplotlib")


#: zlib level of the PNG files. Level 1 instead of Pillow's 6 writes a 300 dpi figure in
#: ~0.6 s instead of ~0.9 s for files ~12 % larger (lossless either way; the report embeds
#: downscaled copies, so its size does not change).
PNG_COMPRESS_LEVEL = 1


def figure_bytes(fig, formats: tuple[str, ...] = FORMATS, dpi: int = DPI) -> dict[str, bytes]:
    """The files of ``fig`` in each format, at its own size.

    No ``bbox_inches="tight"``: the figures are laid out at their declared print width
    (:func:`pipeline.figures.style.new_figure`), which a tight bounding box would change.
    """
    files = {}
    for fmt in formats:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, **({"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}))
        files[fmt] = buf.getvalue()
    return files


def _render(job: tuple) -> dict[str, bytes] | None:
    """The file bytes of one figure (in a worker); None when ``make`` draws nothing."""
    import matplotlib.pyplot as plt

    make, args, formats, dpi = job
    fig = make(*args)
    if fig is None:
        return None
    files = figure_bytes(fig, formats, dpi)
    plt.close(fig)
    return files


def render_figures(jobs: list[FigureJob], out_dir: str | Path, owner: str, *, force: bool = False,
                   workers: int = 0, cfg: Any = None) -> list[Path]:
    """Write every figure of ``jobs`` into ``out_dir``, redrawing only the changed ones.

    ``owner`` names the record of keys (one per stage, so stages may share a folder).
    ``cfg`` is the ``figures`` section (formats, dpi; default: its defaults). Figures recorded by
    an earlier call of the same owner but absent from ``jobs`` (or drawing nothing now) are
    deleted, and so are files of a format no longer asked for. ``force`` redraws everything.
    ``workers`` = 1 draws in this process (no process start-up: fastest for one or two
    figures). Returns the files written or kept.
    """
    from pipeline.cache import OutputRecord, OutputStore, stage_cache, value_key
    from pipeline.io import atomic_path
    from pipeline.parallel import map_runs

    formats = tuple(cfg.formats) if cfg is not None else FORMATS
    dpi = int(cfg.dpi) if cfg is not None else DPI
    out_dir = Path(out_dir)
    record = OutputRecord(out_dir / f".figures_{owner}.json", force=force)
    # the files' format and resolution are part of what they were made from
    keys = [value_key(job.content_key(), list(formats), dpi) for job in jobs]
    paths = [[out_dir / f"{job.stem}.{fmt}" for fmt in formats] for job in jobs]
    store = OutputStore(stage_cache("figures") / owner)
    todo = []
    n_restored = 0
    for i, job in enumerate(jobs):
        if record.current(job.stem, keys[i], paths[i]):
            record.keep(job.stem, keys[i], paths[i])
            if not store.has(job.stem, keys[i], formats):  # drawn before the store was (or emptied since)
                store.keep(job.stem, keys[i], {fmt: p.read_bytes() for fmt, p in zip(formats, paths[i])})
        elif not force and store.restore(job.stem, keys[i], formats, paths[i]):
            record.made(job.stem, keys[i], paths[i])
            n_restored += 1
        else:
            todo.append(i)
    if todo:
        # matplotlib (~0.5 s to import) once in this process: forked workers inherit it, and
        # in `hsc run` every later stage's workers too, instead of each importing it again
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401
    rendered = map_runs(_render, [(jobs[i].make, jobs[i].args, formats, dpi) for i in todo], workers=workers,
                        desc="figures", progress=False)
    for i, files in zip(todo, rendered):
        if files is None:
            continue
        for fmt, target in zip(formats, paths[i]):
            with atomic_path(target) as tmp:
                tmp.write_bytes(files[fmt])
        record.made(jobs[i].stem, keys[i], paths[i])
        store.keep(jobs[i].stem, keys[i], files)
    _remove_dropped_formats(record, out_dir)
    record.close()
    if record.n_kept or n_restored:
        print(f"hsc {owner}: {len(todo)} figure(s) drawn, {record.n_kept + n_restored} unchanged", file=sys.stderr)
    return [p for i, job in enumerate(jobs) if job.stem in record.new for p in paths[i]]


def _remove_dropped_formats(record: Any, out_dir: Path) -> None:
    """Delete files an earlier call wrote for a figure that is still made, in a format no longer made."""
    for name, entry in record.new.items():
        old = record.old.get(name)
        if isinstance(old, dict):
            for f in set(old.get("files", [])) - set(entry["files"]):
                (out_dir / f).unlink(missing_ok=True)
