"""Rendering: a tiny synthetic run directory rendered in the subprocess; clear errors."""

import logging
import sys

import numpy as np
import pytest

from coupling import render as render_mod
from coupling.errors import OutputError
from coupling.output import RunWriter
from coupling.render import field_values, render_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 30 x 60 lattice (2 mm) with a damage bump near the axis and a one-triangle body."""
    out = tmp_path_factory.mktemp("render") / "run"
    w = RunWriter(out)
    r, z = np.meshgrid((np.arange(30) + 0.5) * 2e-3, (np.arange(60) + 0.5) * 2e-3)
    x = np.column_stack([r.ravel(), z.ravel()])
    damage = np.exp(-((x[:, 0] / 0.01) ** 2 + ((x[:, 1] - 0.04) / 0.03) ** 2))
    s = np.zeros((len(x), 4))
    s[:, 0], s[:, 1] = 2e7 * damage, -1e7 * damage
    body = np.array([[0.0, 0.02], [0.0064, 0.0], [0.0, -0.05], [0.0064, -0.05]])
    for step in (0, 40):
        w.write_frame(step, step * 1e-6, x, {"damage": damage * step / 40, "s": s,
                                             "pressure": 1e8 * damage},
                      body_points=body, body_cells=np.array([[0, 1, 2], [1, 3, 2]]))
    return out


def test_render_subprocess_writes_a_picture_that_is_not_blank(run_dir, tmp_path):
    png = render_run(run_dir, field="damage", out_png=tmp_path / "d.png")
    assert png == tmp_path / "d.png" and png.is_file()
    import matplotlib.image as mpimg
    img = mpimg.imread(png)[..., :3]
    assert img.shape[0] > 500 and img.shape[1] > 500
    assert img.std() > 0.05                                  # not a blank picture
    colours = np.unique((img.reshape(-1, 3) * 15).round(), axis=0)
    assert len(colours) > 20                                 # a colour map, not two tones
    # the mirrored target is symmetric about the axis: find its columns on a row through the
    # target (left of the colour bar) and compare the band with its mirror image
    h, w = img.shape[:2]
    band = img[int(0.5 * h):int(0.75 * h), : int(0.8 * w)]
    coloured = np.nonzero(band.mean(axis=(0, 2)) < 0.9)[0]
    c0, c1 = coloured.min(), coloured.max()
    assert c1 - c0 > 0.3 * w                                 # the target fills the picture
    target = band[:, c0:c1 + 1]
    assert np.abs(target - target[:, ::-1]).mean() < 0.03
    assert target[:, :, 2].mean() > target[:, :, 0].mean()  # mostly undamaged: blue


def test_default_name_and_derived_equivalent_stress(run_dir):
    png = render_run(run_dir, field="von_mises", frame=0)
    assert png == run_dir / "von_mises_000000.png" and png.is_file()


def test_unknown_field_and_frame_are_clear_errors(run_dir, tmp_path):
    with pytest.raises(OutputError, match="field = 'temperature' is not in the frame: "
                                          "available fields are damage, pressure, s"):
        render_run(run_dir, field="temperature")
    with pytest.raises(OutputError, match="frame = 5 is out of range: the run has 2 frames"):
        render_run(run_dir, frame=5)
    with pytest.raises(OutputError, match="does not exist"):
        render_run(tmp_path / "missing")
    with pytest.raises(OutputError, match="holds no frames"):
        render_run(tmp_path)


def test_a_crashing_subprocess_returns_none_and_warns(run_dir, tmp_path, monkeypatch, caplog):
    crash = tmp_path / "crash.py"
    crash.write_text("import os\nos.abort()\n")              # like a VTK segfault
    real_run = render_mod.subprocess.run

    def run_crash(cmd, **kwargs):
        return real_run([sys.executable, str(crash)], **kwargs)

    monkeypatch.setattr(render_mod.subprocess, "run", run_crash)
    with caplog.at_level(logging.WARNING, logger="coupling.render"):
        assert render_run(run_dir, out_png=tmp_path / "x.png") is None
    assert "rendering particles_000040.vtu failed" in caplog.text


def test_field_values_units_and_magnitudes():
    data = {"pressure": np.array([1e6, 2e6]), "velocity": np.array([[3.0, 4.0], [0.0, 1.0]]),
            "s": np.array([[2.0, -1.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]) * 1e6}
    p, title = field_values(data, "pressure")
    assert p.tolist() == [1.0, 2.0] and "MPa" in title
    v, _ = field_values(data, "velocity")
    assert v.tolist() == [5.0, 1.0]
    seq, _ = field_values(data, "equivalent_stress")          # sqrt(3 J2): 3 MPa and sqrt(3)
    np.testing.assert_allclose(seq, [3.0, np.sqrt(3.0)], rtol=1e-12)
