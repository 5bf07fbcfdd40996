"""Rendering: a tiny synthetic run directory, rendered in the subprocess and in this process
(matplotlib Agg, no pyplot); the projectile's outline where the projectile is, the colour maps,
the crop, the title, no overlapping text; clear errors."""

import logging
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib import colormaps

from coupling import render as render_mod
from coupling.errors import OutputError
from coupling.output import RunWriter
from coupling.render import (FIELDS, damage_box, draw_frame, field_style, field_values,
                             pixel_xy, read_body, render_frame, render_run, save_figure)

#: the one-triangle-nose body: rear at z = -50 mm, shoulder at 20 mm, tip at 30 mm, radius 6.4 mm
BODY = np.array([[0.0, -0.05], [0.0, 0.02], [0.0, 0.03], [0.0064, -0.05], [0.0064, 0.02]])
BODY_CELLS = np.array([[0, 3, 4], [0, 4, 1], [1, 4, 2]])


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 30 x 60 lattice (2 mm) with a damage bump near the axis, the body above, a scene.toml."""
    out = tmp_path_factory.mktemp("render") / "run"
    w = RunWriter(out)
    r, z = np.meshgrid((np.arange(30) + 0.5) * 2e-3, (np.arange(60) + 0.5) * 2e-3)
    x = np.column_stack([r.ravel(), z.ravel()])
    damage = np.exp(-((x[:, 0] / 0.01) ** 2 + ((x[:, 1] - 0.04) / 0.03) ** 2))
    s = np.zeros((len(x), 4))
    s[:, 0], s[:, 1] = 2e7 * damage, -1e7 * damage
    for step in (0, 40):
        w.write_frame(step, step * 1e-6, x, {"damage": damage * step / 40, "s": s,
                                             "pressure": 1e8 * damage - 2e7,
                                             "velocity": np.column_stack([x[:, 0], 0 * x[:, 0]])},
                      body_points=BODY, body_cells=BODY_CELLS)
    (out / "scene.toml").write_text("[impact]\nvelocity = 670.0\n")
    return out


def _last_frame(run_dir):
    import meshio

    frames = sorted((run_dir / "frames").glob("particles_*.vtu"))
    parts = meshio.read(frames[-1])
    body = read_body(frames[-1].with_name(frames[-1].name.replace("particles_", "projectile_")))
    return parts.points[:, :2], parts.point_data, body


def _rgb(png):
    return mpimg.imread(png)[..., :3]


def _at(img, col_row):
    """The pixel colours (k, 3) at (column, row) positions."""
    c = np.round(col_row).astype(int)
    return img[c[:, 1], c[:, 0]]


def test_render_subprocess_writes_the_in_process_picture(run_dir, tmp_path):
    png = render_run(run_dir, field="damage", out_png=tmp_path / "d.png", crop=True)
    assert png == tmp_path / "d.png" and png.is_file()
    img = _rgb(png)
    assert img.shape[0] > 500 and img.shape[1] > 500
    assert img.std() > 0.05                                  # not a blank picture
    colours = np.unique((img.reshape(-1, 3) * 15).round(), axis=0)
    assert len(colours) > 20                                 # a colour map, not two tones
    frames = sorted((run_dir / "frames").glob("particles_*.vtu"))
    same = render_frame(frames[-1], frames[-1].with_name("projectile_000040.vtu"), "damage",
                        tmp_path / "same.png", time=40e-6, velocity=670.0, crop=True)
    np.testing.assert_array_equal(_rgb(same), img)           # the subprocess draws draw_frame


def test_projectile_outline_and_particles_are_where_they_are(run_dir, tmp_path):
    rz, data, body = _last_frame(run_dir)
    chain = body.outline[0].tolist()                         # one polyline, the axis left out
    assert len(body.outline) == 1 and chain in ([0, 3, 4, 2], [2, 4, 3, 0])
    fig, ax = draw_frame(rz, data, "damage", body=body, crop=True, time=40e-6, velocity=670.0)
    bbox = save_figure(fig, tmp_path / "f.png")
    img = _rgb(tmp_path / "f.png")
    for s in (1.0, -1.0):                                    # both halves of the section
        # points on the outline [mm]: the shank, the rear, the nose's middle
        outline = np.array([[6.4, -15.0], [6.4, 5.0], [3.2, -50.0], [3.2, 25.0]]) * [s, 1.0]
        px = _at(img, pixel_xy(ax, bbox, outline))
        assert np.all(px.max(axis=1) < 0.35), px             # black, drawn over the particles
        inside = np.array([[3.2, -30.0], [2.0, 10.0]]) * [s, 1.0]
        np.testing.assert_allclose(_at(img, pixel_xy(ax, bbox, inside)), 1.0, atol=0.02)
    # a particle away from the projectile has its colour-map colour (cividis of its damage)
    i = np.argmin(np.hypot(rz[:, 0] - 0.015, rz[:, 1] - 0.061))
    want = colormaps["cividis"](float(data["damage"][i]))[:3]
    got = _at(img, pixel_xy(ax, bbox, np.array([[-rz[i, 0], rz[i, 1]]]) / 1e-3))[0]
    np.testing.assert_allclose(got, want, atol=0.03)
    # depth downward, lengths in mm, the shot in the title
    assert ax.yaxis_inverted() and "[mm]" in ax.get_xlabel() and "[mm]" in ax.get_ylabel()
    assert "670 m/s" in ax.get_title() and "0.040 ms" in ax.get_title()


def _texts(fig):
    """Every text drawn (titles, axis labels, the tick labels inside the view) with its box."""
    fig.canvas.draw()                     # positions as drawn (savefig leaves them shifted)
    renderer = fig.canvas.get_renderer()
    texts = []
    for ax in fig.axes:
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label]
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            texts += [tick.label1 for tick in axis.get_major_ticks()
                      if lo - 1e-9 <= tick.get_loc() <= hi + 1e-9 and tick.label1.get_visible()]
    return [(t.get_text(), t.get_window_extent(renderer)) for t in texts
            if t.get_visible() and t.get_text().strip()]


@pytest.mark.parametrize("field,crop", [("damage", True), ("pressure", False),
                                        ("velocity", True)])
def test_no_text_overlaps_and_nothing_is_cut(run_dir, tmp_path, field, crop):
    rz, data, body = _last_frame(run_dir)
    fig, ax = draw_frame(rz, data, field, body=body, crop=crop, time=40e-6, velocity=670.0)
    bbox = save_figure(fig, tmp_path / "f.png")
    texts = _texts(fig)
    labels = [t for t, _ in texts]
    assert any("m/s" in t for t in labels) and any("r [mm]" == t for t in labels)
    assert len(texts) > 8                                    # ticks, labels, colour bar, title
    for k, (a, box_a) in enumerate(texts):
        for b, box_b in texts[k + 1:]:
            assert not box_a.overlaps(box_b), (a, b)
    saved = bbox.transformed(fig.dpi_scale_trans)           # inches -> canvas pixels
    for t, box in texts:                                     # no text cut off at the edge
        assert saved.x0 <= box.x0 and box.x1 <= saved.x1, t
        assert saved.y0 <= box.y0 and box.y1 <= saved.y1, t
    # the colour bar's ticks and label stay clear of the plot's
    cbar = fig.axes[1].get_tightbbox(fig.canvas.get_renderer())
    assert not cbar.overlaps(ax.get_tightbbox(fig.canvas.get_renderer()))


def test_crop_zooms_on_the_damage_and_keeps_the_projectile(run_dir):
    rz, data, body = _last_frame(run_dir)
    r_box, z_lo, z_hi = damage_box(rz, np.asarray(data["damage"]), body)
    damaged = rz[np.asarray(data["damage"]) >= render_mod.CROP_DAMAGE]
    assert r_box > np.abs(damaged[:, 0]).max() and z_hi > damaged[:, 1].max()
    assert z_lo < BODY[:, 1].min() and r_box < 0.06          # narrower than the target
    _, ax_full = draw_frame(rz, data, "damage", body=body)
    _, ax_crop = draw_frame(rz, data, "damage", body=body, crop=True)
    assert ax_crop.get_xlim()[1] < 0.7 * ax_full.get_xlim()[1]
    assert ax_full.get_xlim()[1] >= 60.0 and ax_full.get_ylim()[0] >= 120.0   # all of it
    for ax in (ax_full, ax_crop):                            # the whole projectile shows
        assert ax.get_ylim()[1] < -50.0 and ax.get_ylim()[0] > 30.0


def test_colour_maps_fit_their_fields(run_dir):
    assert field_style("damage").cmap == "cividis" and field_style("von_mises").kind != "diverging"
    assert field_style("pressure").kind == "diverging" and field_style("speed").cmap == "viridis"
    for style in FIELDS.values():
        assert style.cmap in ("cividis", "viridis", "coolwarm")   # no rainbow
    rz, data, body = _last_frame(run_dir)
    fig, _ = draw_frame(rz, data, "pressure", body=body)
    lo, hi = fig.axes[0].collections[0].get_clim()
    assert lo == pytest.approx(-hi) and hi > 0                # diverging, centred at zero
    fig, _ = draw_frame(rz, data, "damage", body=body)
    assert fig.axes[0].collections[0].get_clim() == (0.0, 1.0)
    fig, _ = draw_frame(rz, data, "velocity", body=body)
    assert fig.axes[0].collections[0].get_clim()[0] == 0.0   # a speed starts at zero


def test_vector_formats(run_dir, tmp_path):
    rz, data, body = _last_frame(run_dir)
    fig, _ = draw_frame(rz, data, "damage", body=body)
    for suffix, magic in ((".pdf", b"%PDF"), (".svg", b"<?xml")):
        save_figure(fig, tmp_path / f"f{suffix}")
        assert (tmp_path / f"f{suffix}").read_bytes().startswith(magic)


def test_default_name_and_derived_equivalent_stress(run_dir):
    png = render_run(run_dir, field="von_mises", frame=0)
    assert png == run_dir / "von_mises_000000.png" and png.is_file()


def test_run_velocity_from_scene_toml(run_dir, tmp_path):
    assert render_mod._run_velocity(run_dir) == 670.0
    assert render_mod._run_velocity(tmp_path) is None


def test_unknown_field_and_frame_are_clear_errors(run_dir, tmp_path):
    with pytest.raises(OutputError, match="field = 'temperature' is not in the frame: "
                                          "available fields are damage, pressure, s, velocity"):
        render_run(run_dir, field="temperature")
    with pytest.raises(OutputError, match="frame = 5 is out of range: the run has 2 frames"):
        render_run(run_dir, frame=5)
    with pytest.raises(OutputError, match="does not exist"):
        render_run(tmp_path / "missing")
    with pytest.raises(OutputError, match="holds no frames"):
        render_run(tmp_path)


def test_a_crashing_subprocess_returns_none_and_warns(run_dir, tmp_path, monkeypatch, caplog):
    crash = tmp_path / "crash.py"
    crash.write_text("import os\nos.abort()\n")              # like a segfault of a library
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
    v, title = field_values(data, "velocity")
    assert v.tolist() == [5.0, 1.0] and "m/s" in title
    assert field_values(data, "speed")[0].tolist() == [5.0, 1.0]
    seq, _ = field_values(data, "equivalent_stress")          # sqrt(3 J2): 3 MPa and sqrt(3)
    np.testing.assert_allclose(seq, [3.0, np.sqrt(3.0)], rtol=1e-12)
