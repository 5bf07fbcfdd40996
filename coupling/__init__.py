"""Where the SPH target and the FE projectile meet: contact, the coupled run, scenes, output.

User-facing pieces (this package's edges):

- :mod:`coupling.scene`: TOML scenes -> frozen dataclasses (:func:`load_scene`, ``Scene.resolved``);
  its sections are :mod:`coupling.sections`, the TOML reading and writing
  :mod:`coupling.scene_toml`, the automatic sizing :mod:`coupling.sizing`.
- :mod:`coupling.reference`: Forrestal's penetration depth (:func:`forrestal_depth`).
- :mod:`coupling.output`: the run directory (:class:`RunWriter`).
- :mod:`coupling.render`: pictures of the frames (matplotlib; ``render_run`` in a subprocess).
- :mod:`coupling.cli`: the ``penetrate`` command (``python -m coupling``).
- :mod:`coupling.sweep`: many runs as Dask tasks (:func:`coupling.sweep.sweep`); its cluster and
  the numba threads of each case are :mod:`coupling.cluster`.
- :mod:`coupling.simulation`: the coupled run (:func:`simulate`, :func:`run_scene`,
  :class:`Simulation`), imported on first use.

Heavy modules (simulation, rendering) are not imported here.
"""

from .errors import USER_ERRORS, OutputError, SceneError
from .reference import forrestal_depth
from .scene import Scene, builtin_scenes, load_scene, loads_scene

__all__ = ["USER_ERRORS", "OutputError", "SceneError", "Scene", "builtin_scenes",
           "forrestal_depth", "load_scene", "loads_scene", "simulate", "run_scene", "Simulation"]

_LAZY = {"simulate", "run_scene", "Simulation"}


def __getattr__(name: str):
    """The simulation API, imported on first use (it pulls in numba, gmsh and scikit-fem)."""
    if name in _LAZY:
        from . import simulation

        return getattr(simulation, name)
    raise AttributeError(f"module 'coupling' has no attribute {name!r}")
