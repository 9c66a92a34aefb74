"""The report's downscaled figures: kept by the figure file's digest, made anew only for a figure
that changed, and the same whether made in this process or in parallel."""

import json

import numpy as np
import pytest

PIL = pytest.importorskip("PIL")


def _figure(path, seed: int, size=(900, 500)):
    from PIL import Image

    rng = np.random.default_rng(seed)
    pixels = np.full((size[1], size[0], 3), 255, np.uint8)
    for _ in range(20):  # a few coloured blocks: something to downscale
        x, y = rng.integers(0, size[0] - 60), rng.integers(0, size[1] - 60)
        pixels[y:y + 50, x:x + 50] = rng.integers(0, 255, 3)
    Image.fromarray(pixels).save(path)
    return path


@pytest.fixture
def counted(monkeypatch, tmp_path):
    """Figures in tmp_path, the cache in tmp_path/cache, and a count of the figures encoded."""
    from pipeline.report import build

    monkeypatch.setenv("HSC_CACHE_DIR", str(tmp_path / "cache"))
    made = []
    original = build._screen_image

    def counting(path, max_width):
        made.append(path.name)
        return original(path, max_width)

    monkeypatch.setattr(build, "_screen_image", counting)
    return build, made


def test_unchanged_figure_is_not_encoded_again_changed_one_is(counted, tmp_path):
    build, made = counted
    a, b = _figure(tmp_path / "a.png", 1), _figure(tmp_path / "b.png", 2)
    first = build.screen_images([(a, 400), (b, 400)], workers=1)
    assert sorted(made) == ["a.png", "b.png"]
    assert all(uri.startswith("data:image/") and w == 400 for uri, w, _ in first)
    assert len(list((tmp_path / "cache" / "report" / "screen").glob("*.json"))) == 2

    made.clear()
    assert build.screen_images([(a, 400), (b, 400)], workers=1) == first  # both kept: nothing encoded
    assert made == []

    _figure(b, 3)  # b redrawn with other data: a new digest
    again = build.screen_images([(a, 400), (b, 400)], workers=1)
    assert made == ["b.png"]
    assert again[0] == first[0] and again[1] != first[1]

    made.clear()  # another width is another image
    assert build.screen_image(a, 200)[1] == 200 and made == ["a.png"]


def test_damaged_cache_entry_is_made_anew(counted, tmp_path):
    build, made = counted
    a = _figure(tmp_path / "a.png", 1)
    want = build.screen_image(a, 300)
    [entry] = (tmp_path / "cache" / "report" / "screen").glob("*.json")
    entry.write_text("{not json")
    made.clear()
    assert build.screen_image(a, 300) == want and made == ["a.png"]
    assert json.loads(entry.read_text())[1:] == [want[1], want[2]]


def test_parallel_downscaling_gives_the_images_made_in_this_process(tmp_path, monkeypatch):
    from pipeline.report import build

    figures = [_figure(tmp_path / f"f{i}.png", i) for i in range(4)]
    monkeypatch.setenv("HSC_CACHE_DIR", str(tmp_path / "serial"))
    serial = build.screen_images([(f, 350) for f in figures], workers=1)
    monkeypatch.setenv("HSC_CACHE_DIR", str(tmp_path / "parallel"))
    parallel = build.screen_images([(f, 350) for f in figures], workers=2)
    assert parallel == serial
    assert len(list((tmp_path / "parallel" / "report" / "screen").glob("*.json"))) == 4
