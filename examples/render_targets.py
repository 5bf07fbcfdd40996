"""Song & Cai (2003) Fig. 7: the damaged targets, and an animation of one shot.

Question
    What does the damage left in the target look like at the end of four of the five shots, and
    how does it grow during one? The pictures are off-screen PyVista renderings
    (``coupling.render.render_run``, run in a subprocess so a missing OpenGL backend cannot crash
    the script) of the last VTK frame of each run of ``examples/paper_sweep.py``: the
    half-section mirrored about the axis, HJC damage D colour-mapped 0..1 with a colour bar, axes
    in mm. The four pictures are put side by side with PIL; the animation renders every
    ``--every``-th frame of the 670 m/s run and writes a GIF with PIL.

Command
    ``.venv/bin/python examples/render_targets.py [--dx 0.0015]``
    (needs the frames of ``examples/paper_sweep.py``'s runs; ``--smoke``: one 4 mm, 30 us run
    with 3 frames in a temporary directory, a few seconds plus the renders).

Cost measured: see docs/results.md (a render is a few seconds per frame).

Output files
    ``docs/figures/fig7_damage.png`` (four panels), ``docs/figures/shot_670.gif``; the single
    pictures stay in each run directory (``damage_final.png``).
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


def render_final(run_dirs: Sequence[Path], field: str = "damage") -> list[Path | None]:
    """Render the last frame of each run to ``<run>/damage_final.png``; None where it failed."""
    from coupling.render import render_run

    return [render_run(d, field=field, frame=-1, out_png=Path(d) / f"{field}_final.png")
            for d in run_dirs]


def panel(pngs: Sequence[Path], labels: Sequence[str], out_png: Path, height: int = 700) -> Path:
    """Put the pictures side by side (each scaled to ``height`` px) with a label above each."""
    from PIL import Image, ImageDraw

    images = [Image.open(p).convert("RGB") for p in pngs]
    images = [im.resize((int(im.width * height / im.height), height)) for im in images]
    band = 36
    out = Image.new("RGB", (sum(im.width for im in images), height + band), "white")
    draw = ImageDraw.Draw(out)
    x = 0
    for im, label in zip(images, labels):
        out.paste(im, (x, band))
        draw.text((x + 12, 10), label, fill="black")
        x += im.width
    out_png.parent.mkdir(parents=True, exist_ok=True)
    out.save(out_png)
    return out_png


def animation(run_dir: Path, out_gif: Path, every: int = 2, field: str = "damage",
              width: int = 450, duration_ms: int = 150) -> Path | None:
    """Render every ``every``-th frame (and the last) of ``run_dir`` and write a looping GIF.
    Returns the GIF path, or None when no frame could be rendered."""
    from PIL import Image

    from coupling.render import _frames, render_run

    n = len(_frames(Path(run_dir)))
    picks = sorted(set(range(0, n, max(1, every))) | {n - 1})
    tmp = Path(tempfile.mkdtemp(prefix="gif_"))
    pngs = [render_run(run_dir, field=field, frame=k, out_png=tmp / f"f{k:04d}.png") for k in picks]
    images = [Image.open(p).convert("RGB") for p in pngs if p is not None]
    if not images:
        return None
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
        runs, labels, figures = [smoke_run(tmp / "run")], ["670 m/s (smoke)"], tmp / "figures"
        gif_run = runs[0]
    else:
        root = sweep_dir(args.dx)
        runs = [root / case_name(v, args.dx, "rigid") for v in FIG7_VELOCITIES]
        labels = [f"{v:.0f} m/s" for v in FIG7_VELOCITIES]
        figures = args.figures
        gif_run = root / case_name(670.0, args.dx, "rigid")
    pngs = render_final(runs)
    ok = [(p, lab) for p, lab in zip(pngs, labels) if p is not None]
    if not ok:
        print("no picture could be rendered (no off-screen VTK backend?)")
        return 1
    print(panel([p for p, _ in ok], [lab for _, lab in ok], figures / "fig7_damage.png"))
    print(animation(gif_run, figures / "shot_670.gif", every=args.every))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
