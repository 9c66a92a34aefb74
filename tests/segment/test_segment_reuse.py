"""Per-run reuse of segment rows (pipeline.cache.map_runs_reusing) and figure reuse (pipeline.figures.render)."""

import numpy as np
import pandas as pd
from hsc_test_drive import drive_log

from pipeline.schema import RunMeta, read_run, write_run
from pipeline.segment.config import Config
from pipeline.segment.curves import run_segment


def _runs(tmp_path):
    metas = [RunMeta(participant="7", day=1, trial=1, group="R3L5", synthetic=True),
             RunMeta(participant="7", day=2, trial=2, condition={"hcr": "R2L1", "ff": 0.5}, group="R3L5", synthetic=True),
             RunMeta(participant="8", day=1, trial=1, synthetic=True)]
    paths = []
    for i, meta in enumerate(metas):
        path = tmp_path / "runs" / f"{meta.run_id}.parquet"
        write_run(drive_log(haptic=meta.haptic, seed=i), meta, path)
        paths.append(path)
    return paths


def test_unchanged_runs_reuse_their_rows_and_the_table_equals_a_fresh_one(tmp_path):
    paths = _runs(tmp_path)
    out = tmp_path / "segments.csv"
    cache = tmp_path / "cache"
    run_segment(tmp_path / "runs", out, Config(), reuse=False, cache_dir=cache)
    fresh = out.read_bytes()
    # the stage never trusts its own output: an edited output is not reused
    pd.read_csv(out).assign(t_start=-2.0).to_csv(out, index=False)
    run_segment(tmp_path / "runs", out, Config(), cache_dir=cache)
    assert out.read_bytes() == fresh
    # a marker planted in the kept rows (the cache folder) survives for unchanged runs: they were reused
    kept = cache / "segments.pkl"
    planted = pd.read_pickle(kept).assign(t_start=-1.0)
    planted.to_pickle(kept)
    run_segment(tmp_path / "runs", out, Config(), cache_dir=cache)
    assert (pd.read_csv(out)["t_start"] == -1.0).all()

    # one run changes (time axis shifted by 1 s): only its rows are recomputed, in run order
    df, meta = read_run(paths[1])
    write_run(df.assign(t=df["t"] + 1.0), meta, paths[1])
    run_segment(tmp_path / "runs", out, Config(), cache_dir=cache)
    again = pd.read_csv(out, dtype={"run_id": str})
    changed = again["run_id"] == meta.run_id
    assert (again.loc[~changed, "t_start"] == -1.0).all()
    first = pd.read_csv(pd.io.common.BytesIO(fresh), dtype={"run_id": str})
    np.testing.assert_allclose(again.loc[changed, "t_start"], first.loc[first["run_id"] == meta.run_id, "t_start"] + 1.0)
    assert list(again["run_id"].drop_duplicates()) == list(first["run_id"].drop_duplicates())

    # reuse of a correct previous table gives the bytes of a fresh computation
    run_segment(tmp_path / "runs", out, Config(), reuse=False, cache_dir=cache)
    fresh = out.read_bytes()
    run_segment(tmp_path / "runs", out, Config(), cache_dir=cache)
    assert out.read_bytes() == fresh
    # truncated kept rows are not an error: everything is recomputed
    kept.write_bytes(kept.read_bytes()[:100])
    run_segment(tmp_path / "runs", out, Config(), cache_dir=cache)
    assert out.read_bytes() == fresh
    # a parameter change invalidates every row
    run_segment(tmp_path / "runs", out, Config(prepositioning_s=3.0), cache_dir=cache)
    table = pd.read_csv(out)
    np.testing.assert_allclose(table["t_start"] - table["t_prep_start"], 3.0)


def _figure(values, label):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot(values, label=label)
    return fig


def test_figures_redrawn_only_when_their_data_change(tmp_path):
    from pipeline.figures.render import FigureJob, render_figures

    data = pd.DataFrame({"v": [1.0, 2.0, 3.0]})
    jobs = [FigureJob("a", _figure, (data, "a")), FigureJob("b", _figure, (data, "b"))]
    render_figures(jobs, tmp_path, "test", workers=1)
    import os

    stamp = {p.name: p.read_bytes() for p in tmp_path.glob("*.png")}
    inode = os.stat(tmp_path / "a.png").st_ino  # a redrawn figure is a new file (atomic write)
    changed = pd.DataFrame({"v": [1.0, 2.0, 4.0]})
    written = render_figures([FigureJob("a", _figure, (data, "a")), FigureJob("b", _figure, (changed, "b"))],
                             tmp_path, "test", workers=1)
    assert os.stat(tmp_path / "a.png").st_ino == inode  # same data: kept
    assert (tmp_path / "b.png").read_bytes() != stamp["b.png"]  # other data: drawn anew
    # an edited (or truncated) figure is not trusted: drawn anew although its data are unchanged
    (tmp_path / "a.png").write_bytes(b"edited")
    render_figures([FigureJob("a", _figure, (data, "a")), FigureJob("b", _figure, (changed, "b"))], tmp_path, "test", workers=1)
    assert (tmp_path / "a.png").read_bytes() == stamp["a.png"]
    assert sorted(p.name for p in written) == ["a.png", "b.png"]  # PNG only by default
    # a figure no longer produced is removed; force redraws the kept one
    render_figures([FigureJob("a", _figure, (data, "a"))], tmp_path, "test", force=True, workers=1)
    assert not (tmp_path / "b.png").exists() and not (tmp_path / "b.pdf").exists()
    assert (tmp_path / "a.png").read_bytes() == stamp["a.png"]


def _counted_figure(values, counter_file):
    from pathlib import Path

    Path(counter_file).write_text(str(int(Path(counter_file).read_text() or 0) + 1))
    return _figure(values, "x")


def test_figures_deleted_with_the_outputs_come_back_from_the_store(tmp_path):
    """dvc repro deletes a stage's outputs (figures and their record) before running it: an
    unchanged figure is copied from the cache's store, not drawn again; changed data draw it."""
    import shutil

    from pipeline.cache import OutputStore as FigureStore
    from pipeline.figures.render import FigureJob, render_figures

    counter = tmp_path / "draws.txt"
    counter.write_text("0")
    out = tmp_path / "figures"
    data = pd.DataFrame({"v": [1.0, 2.0, 3.0]})
    job = FigureJob("a", _counted_figure, (data, str(counter)), key="k-of-a")
    render_figures([job], out, "test", workers=1)
    first = (out / "a.png").read_bytes()
    shutil.rmtree(out)  # what dvc repro does before the stage runs
    render_figures([job], out, "test", workers=1)
    assert counter.read_text() == "1" and (out / "a.png").read_bytes() == first
    # new data: drawn; the store keeps the last KEEP versions of each figure only
    for i in range(FigureStore.KEEP + 2):
        shutil.rmtree(out)
        render_figures([FigureJob("a", _counted_figure, (data, str(counter)), key=f"k{i}")], out, "test", workers=1)
    assert counter.read_text() == str(FigureStore.KEEP + 3)
    from pipeline.cache import stage_cache

    stored = list((stage_cache("figures") / "test").glob("a.*.png"))
    assert len(stored) == FigureStore.KEEP, stored
    # force draws although the store has it
    render_figures([FigureJob("a", _counted_figure, (data, str(counter)), key="k0")], out, "test", workers=1, force=True)
    assert counter.read_text() == str(FigureStore.KEEP + 4)


def test_run_rows_stack_as_run_by_run_frames_would():
    """stack_rows (the per-run stages' rows as arrays) gives the frame that concatenating one
    DataFrame per run gave: same values, dtypes and order, reused frames kept in place."""
    from pipeline.cache import RUN_KEY, stack_rows

    # a run without rows brings no value: its None leaves the day column int, as before
    runs = [({"participant": "1", "hcr": None, "ff": None, "day": 1, "training": True, "n": 1},
             {"curve": np.array([1, 2]), "x": np.array([0.5, 1.5])}),
            ({"participant": "2", "hcr": "R3L5", "ff": 0.5, "day": 2, "training": False, "n": 2.5},
             {"curve": np.array([1]), "x": np.array([2.5])}),
            ({"participant": "3", "hcr": "R4L4", "ff": 0.92, "day": None, "training": False, "n": 3},
             {"curve": np.array([], dtype=int), "x": np.array([])})]
    old = [pd.DataFrame({**{k: [v] * len(c["curve"]) for k, v in meta.items()}, **c}).assign(**{RUN_KEY: f"k{i}"})
           for i, (meta, c) in enumerate(runs)]
    expected = pd.concat([f for f in old if len(f)], ignore_index=True)
    parts = [{"meta": meta, "columns": c, "key": f"k{i}"} for i, (meta, c) in enumerate(runs)]
    pd.testing.assert_frame_equal(stack_rows(parts), expected)
    assert [str(expected[c].dtype) for c in ("day", "training", "n", "ff")] == ["int64", "bool", "float64", "object"]
    # a reused run (a DataFrame part) between computed ones keeps its place
    mixed = [parts[0], old[1], parts[2]]
    pd.testing.assert_frame_equal(stack_rows(mixed), expected)
    assert stack_rows([]) is None


def test_reused_rows_stack_in_run_order_between_computed_ones():
    from pipeline.cache import RUN_KEY, ReusedRows, stack_rows

    previous = pd.DataFrame({"participant": ["1", "1", "2", "3"], "x": [1.0, 2.0, 3.0, 4.0], RUN_KEY: ["a", "a", "b", "c"]})
    new = {"meta": {"participant": "9"}, "columns": {"x": np.array([9.0])}, "key": "z"}
    parts = [ReusedRows(previous, np.array([3])), new, ReusedRows(previous, np.array([0, 1])), ReusedRows(previous, np.array([2]))]
    out = stack_rows(parts)
    assert out["participant"].tolist() == ["3", "9", "1", "1", "2"]
    assert out["x"].tolist() == [4.0, 9.0, 1.0, 2.0, 3.0] and out[RUN_KEY].tolist() == ["c", "z", "a", "a", "b"]
    assert out.index.tolist() == list(range(5))


def test_a_chunks_stacked_rows_stack_as_its_runs_rows_would():
    """A batched task's ChunkRows (one array per column for its runs) gives the frame its runs'
    own rows give: whole chunks, a chunk cut by a reused run, runs out of chunk order, and
    through a pickle (how the rows reach the parent)."""
    import pickle

    from pipeline.cache import ChunkRows, ReusedRows, stack_rows

    def run(k, n):
        return {"meta": {"participant": str(k), "hcr": None if k % 3 == 0 else "R3L5", "day": 1 + k % 2},
                "columns": {"curve": np.arange(n), "x": np.arange(n) + 0.25 * k}}

    runs = [run(k, n) for k, n in enumerate([2, 0, 3, 1, 4, 2])]
    first, second = ChunkRows(runs[:4]), ChunkRows(runs[4:])
    first, second = pickle.loads(pickle.dumps((first, second)))
    refs = [r.keyed(f"k{k}") for k, r in enumerate(first.of_runs() + second.of_runs())]
    plain = [{**r, "key": f"k{k}"} for k, r in enumerate(runs)]
    pd.testing.assert_frame_equal(stack_rows(refs), stack_rows(plain))
    previous = stack_rows(plain[2:3])
    cut = [refs[0], refs[1], ReusedRows(previous, np.arange(3)), refs[3], refs[4], refs[5]]
    pd.testing.assert_frame_equal(stack_rows(cut), stack_rows(plain))
    shuffled = [refs[3], refs[0], plain[5], refs[4], refs[2]]
    pd.testing.assert_frame_equal(stack_rows(shuffled), stack_rows([plain[3], plain[0], plain[5], plain[4], plain[2]]))
    assert stack_rows([refs[2]])["x"].tolist() == [0.5, 1.5, 2.5]  # run 2's own rows: 0.25 * 2 + 0, 1, 2
