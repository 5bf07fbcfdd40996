"""On-disk cache of meshed projectiles, keyed by everything that changes the mesh.

Entries are ``mesh-<sha256>.npz`` files holding a :class:`~meshes.gmsh_mesh.MeshArrays`, in
``$PENETRATE_CACHE`` if set, else ``~/.cache/penetrate/meshes``. The key hashes the geometry
parameters, the element size, the order, the quads flag, :data:`CODE_VERSION` and the gmsh
version. Writes go to a temporary file in the same folder and are published with ``os.replace``
(atomic), so two processes writing the same entry are safe; an unreadable entry is a miss.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from pathlib import Path

import numpy as np

from .gmsh_mesh import MeshArrays
from .ogive import OgiveParams

#: Bump whenever the meshing code changes what it produces (invalidates old entries).
CODE_VERSION = "meshes-2"

logger = logging.getLogger(__name__)


def cache_dir() -> Path:
    """The cache folder: ``$PENETRATE_CACHE`` or ``~/.cache/penetrate/meshes``."""
    env = os.environ.get("PENETRATE_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "penetrate" / "meshes"


def cache_key(p: OgiveParams, size: float, order: int, quads: bool) -> str:
    """Hex sha256 of the parameters, size [m], order, quads, code and gmsh versions."""
    try:
        from importlib.metadata import version

        gmsh_version = version("gmsh")
    except Exception:  # pragma: no cover - metadata missing
        gmsh_version = "unknown"
    params = {k: float(v) if isinstance(v, (int, float)) else v for k, v in p.as_dict().items()}
    blob = json.dumps({"params": params, "size": float(size), "order": int(order),
                       "quads": bool(quads), "code": CODE_VERSION, "gmsh": gmsh_version},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def entry_path(key: str) -> Path:
    """Path of the cache entry for ``key``."""
    return cache_dir() / f"mesh-{key}.npz"


def load(key: str) -> MeshArrays | None:
    """The cached arrays for ``key``, or None (missing or unreadable entry)."""
    path = entry_path(key)
    try:
        with np.load(path, allow_pickle=False) as d:
            return MeshArrays(d["points"], d["elements"], str(d["cell_type"]), d["facets"],
                              d["facet_tags"])
    except FileNotFoundError:
        return None
    except Exception as exc:   # truncated or foreign file: remesh and overwrite
        logger.warning("ignoring unreadable mesh cache entry %s (%s)", path, exc)
        return None


def save(key: str, a: MeshArrays) -> Path:
    """Write ``a`` atomically (tmp file + os.replace) and return the entry path."""
    path = entry_path(key)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, points=a.points, elements=a.elements, cell_type=np.array(a.cell_type),
                     facets=a.facets, facet_tags=a.facet_tags)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path
