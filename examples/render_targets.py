"""Song & Cai (2003) Fig. 7: the damaged targets, and an animation of one shot.

Question
    What does the damage left in the target look like at the end of four of the five shots, and
    how does it grow during one? The figure draws the last VTK frame of each run of
    ``examples/paper_sweep.py`` with ``coupling.render.draw_section`` (matplotlib, in this
    process): one panel per shot, the half-section mirrored about the axis and cropped to its
    damaged region, HJC damage D on one shared cividis colour bar 0..1, the projectile outlined,
    axes in mm, the striking velocity and the time over each panel. The animation draws every
    ``--every``-th frame of the 670 m/s run in one fixed view (the last frame's damaged region)
    and writes a GIF with PIL.

Command
    ``.venv/bin/python examples/render_targets.py [--dx 0.0015]``
    (needs the frames of ``examples/paper_sweep.py``'s runs; ``--smoke``: one 4 mm, 30 us run
    with 3 frames in a temporary directory, a few seconds plus the pictures).

Cost measured: see docs/results.md (about a second a picture).

Output files
    ``docs/figures/fig7_damage.png`` (four panels), ``docs/figures/shot_670.gif``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Sequence

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import SMOKE, machine_note

#: The four shots of Fig. 7 [m/s].
FIG7_VELOCITIES = (371.0, 670.0, 722.0, 1126.0)
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def last_frame(run_dir: Path):
    """``(time [s], (rz, point_data, body))`` of the last frame of ``run_dir``."""
    from coupling.render import _frames, read_frame

    t, vtu = _frames(Path(run_dir))[-1]
    return t, read_frame(vtu)


def figure7(run_dirs: Sequence[Path], out_png: Path, field: str = "damage",
            height_in: float = 4.5) -> Path | None:
    """The last frame of each run side by side, each cropped to its damaged region (its own mm
    scale, the same height), one colour bar; None when no run has frames."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from coupling.render import (_run_velocity, draw_section, field_values, save_figure,
                                 shot_title, view_box)

    shots = []
    for d in run_dirs:
        try:
            shots.append((d, *last_frame(d)))
        except (OSError, IndexError) as exc:
            print(f"  {d}: no frames ({exc})")
    if not shots:
        return None
    boxes = [view_box(rz, data, body, crop=True) for _, _, (rz, data, body) in shots]
    ratios = [2.0 * r / (z1 - z0) for r, z0, z1 in boxes]
    fig = Figure(figsize=(height_in * sum(ratios) + 0.6 * len(shots) + 1.0, height_in + 0.9),
                 layout="compressed")          # fixed-aspect panels packed
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(shots), squeeze=False, width_ratios=ratios)[0]
    for ax, box, (d, t, (rz, data, body)) in zip(axes, boxes, shots):
        squares, _ = draw_section(ax, rz, data, field, body=body, crop=box)
        ax.set_title(shot_title(_run_velocity(Path(d)), t), fontsize="medium")
    for ax in axes[1:]:
        ax.set_ylabel("")
    label = field_values(shots[0][2][1], field)[1]
    fig.colorbar(squares, ax=list(axes), label=label, shrink=0.85, aspect=25, pad=0.03)
    save_figure(fig, out_png, dpi=150)
    return out_png


def animation(run_dir: Path, out_gif: Path, every: int = 2, field: str = "damage",
              width: int = 450, duration_ms: int = 150) -> Path | None:
    """Draw every ``every``-th frame (and the last) of ``run_dir`` in the last frame's cropped
    view and write a looping GIF. Returns the GIF path, or None when the run has no frames."""
    from PIL import Image

    from coupling.render import (_frames, _run_velocity, draw_frame, read_frame, save_figure,
                                 view_box)

    frames = _frames(Path(run_dir))
    if not frames:
        return None
    picks = sorted(set(range(0, len(frames), max(1, every))) | {len(frames) - 1})
    box = view_box(*read_frame(frames[-1][1]), crop=True)
    velocity = _run_velocity(Path(run_dir))
    tmp = Path(tempfile.mkdtemp(prefix="gif_"))
    images = []
    for k in picks:
        t, vtu = frames[k]
        rz, data, body = read_frame(vtu)
        fig, _ = draw_frame(rz, data, field, body=body, crop=box, time=t, velocity=velocity)
        save_figure(fig, tmp / f"f{k:04d}.png", dpi=100)
        images.append(Image.open(tmp / f"f{k:04d}.png").convert("RGB"))
    images = [im.resize((width, int(im.height * width / im.width))) for im in images]
    images = [im.quantize(colors=128) for im in images]
    out_gif.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(out_gif, save_all=True, append_images=images[1:], duration=duration_ms,
                   loop=0, optimize=True)
    return out_gif


def smoke_run(out_dir: Path) -> Path:
    """One tiny run with 3 frames (4 mm, 30 us); returns its run directory."""
    from coupling.scene import load_scene
    from coupling.simulation import run_scene

    scene = load_scene("forrestal").with_values({**SMOKE, "numerics.end_time": 3e-5,
                                                 "output.frames": 3})
    run_scene(scene, out_dir, progress=False)
    return out_dir


def main(argv: list[str] | None = None) -> int:
    from examples.paper_sweep import sweep_dir
    from coupling.sweep import case_name

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dx", type=float, default=0.0015)
    parser.add_argument("--every", type=int, default=2, help="GIF: every n-th frame")
    parser.add_argument("--figures", type=Path, default=FIGURES)
    parser.add_argument("--smoke", action="store_true")
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    if args.smoke:
        tmp = Path(tempfile.mkdtemp(prefix="render_smoke_"))
        runs, figures = [smoke_run(tmp / "run")], tmp / "figures"
        gif_run = runs[0]
    else:
        root = sweep_dir(args.dx)
        runs = [root / case_name(v, args.dx, "rigid") for v in FIG7_VELOCITIES]
        figures = args.figures
        gif_run = root / case_name(670.0, args.dx, "rigid")
    png = figure7(runs, figures / "fig7_damage.png")
    if png is None:
        print("no picture: none of the runs has frames")
        return 1
    print(png)
    print(animation(gif_run, figures / "shot_670.gif", every=args.every))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
