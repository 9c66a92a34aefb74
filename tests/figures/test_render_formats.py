"""Figure files in the formats of params.figures; files of a dropped format are removed; the
simulation's figures are kept while unchanged."""

import pandas as pd

from pipeline.figures.config import Config as FiguresConfig
from pipeline.figures.render import FigureJob, render_figures


def _figure(values):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot(values["v"])
    return fig


def test_formats_follow_the_figures_section(tmp_path):
    data = pd.DataFrame({"v": [1.0, 2.0]})
    jobs = [FigureJob("f", _figure, (data,))]
    written = render_figures(jobs, tmp_path, "t", workers=1, cfg=FiguresConfig(formats=["png", "pdf", "svg"]))
    assert sorted(p.name for p in written) == ["f.pdf", "f.png", "f.svg"]
    assert (tmp_path / "f.pdf").read_bytes()[:4] == b"%PDF" and b"<svg" in (tmp_path / "f.svg").read_bytes()
    written = render_figures(jobs, tmp_path, "t", workers=1, cfg=FiguresConfig())
    assert [p.name for p in written] == ["f.png"]
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == ["f.png"]


def test_simulate_writes_two_synthetic_pngs_and_keeps_them(tmp_path, capsys):
    from pipeline.sim.config import Config
    from pipeline.sim.grid import FIGURE_STEMS, run_simulation_grid

    run_simulation_grid(Config(), tmp_path, progress=False)
    folder = tmp_path / "figures" / "simulation"
    files = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    assert files == sorted(f"{stem}.png" for stem in FIGURE_STEMS.values())
    assert all("synthetic" in f for f in files)
    import os

    before = {f: (folder / f).read_bytes() for f in files}
    inode = os.stat(folder / files[0]).st_ino  # a redrawn figure is a new file (atomic write)
    run_simulation_grid(Config(), tmp_path, progress=False)
    assert os.stat(folder / files[0]).st_ino == inode
    assert "0 figure(s) drawn, 2 unchanged" in capsys.readouterr().err
    # another parameter: both figures drawn anew
    run_simulation_grid(Config(weber_fraction=0.2), tmp_path, progress=False)
    assert os.stat(folder / files[0]).st_ino != inode and (folder / files[1]).read_bytes() != before[files[1]]
