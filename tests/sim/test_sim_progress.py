"""Progress bars of hsc simulate (and every stage using pipeline.parallel): HSC_PROGRESS."""

from pipeline.parallel import progress_shown


def test_hsc_progress_overrides_the_terminal_check(monkeypatch):
    monkeypatch.setenv("HSC_PROGRESS", "1")
    assert progress_shown() and not progress_shown(False)
    monkeypatch.setenv("HSC_PROGRESS", "0")
    assert not progress_shown()
    monkeypatch.delenv("HSC_PROGRESS")
    monkeypatch.setattr("sys.stderr.isatty", lambda: False, raising=False)
    assert not progress_shown()


def test_simulation_grid_shows_a_bar_over_its_runs(monkeypatch, capsys):
    from pipeline.sim.config import Config
    from pipeline.sim.grid import simulation_grid

    monkeypatch.setenv("HSC_PROGRESS", "1")
    cfg = Config(grid_drivers=["centreline"], grid_hcrs=["centreline", "curve_cutting"], grid_k_lohs=[0.5])
    simulation_grid(cfg, progress=True)
    err = capsys.readouterr().err
    # 2 driver-alone runs + 2 shared runs
    assert "simulate" in err and "4/4" in err
    monkeypatch.setenv("HSC_PROGRESS", "0")
    simulation_grid(cfg, progress=True)
    assert "simulate" not in capsys.readouterr().err
