"""Fixed layout of the material parameter vector handed to the numba kernels.

Every material dataclass in :mod:`sph.materials` flattens itself with ``.to_array()`` into a float64
vector with this layout; the kernels read it by these integer indices (numba treats them as
compile-time constants). Indices 0-2 are common to all kinds; the rest depend on ``kind``.

Common header (all kinds)
    ``[I_RHO0]`` rho0 reference density [kg/m^3], ``[I_G]`` shear modulus G [Pa],
    ``[I_K]`` initial bulk modulus K [Pa] (HJC: K_e = p_crush / mu_crush).

ELASTIC (kind 0): length ``N_ELASTIC`` = 3, the header only.

VON_MISES (kind 1): length ``N_VON_MISES`` = 4, ``[I_YIELD]`` yield stress Y [Pa].

HJC (kind 2): length ``N_HJC`` = 30::

    3 fc [Pa]        4 A [-]          5 B [-]          6 N [-]          7 C [-]
    8 Smax [-]       9 D1 [-]        10 D2 [-]        11 EFMIN [-]     12 T [Pa]
   13 p_crush [Pa]  14 mu_crush [-]  15 p_lock [Pa]   16 mu_lock [-]   17 K1 [Pa]
   18 K2 [Pa]       19 K3 [Pa]       20 rate0 [1/s]   21 mu_plock [-]  22 K_d [Pa]
   23 residual_strength flag (1.0 or 0.0)              24 T* = T / fc [-]
   25 1/T [1/Pa]    26 1/fc [1/Pa]   27 1/rate0 [s]   (reciprocals, to save divisions)
   28 p*_cap = (Smax / B)^(1/N) [-]: above it B p*^N alone reaches Smax (inf if B = 0)
   29 1/rho0 [m^3/kg]

``mu_plock`` (derived) is where region III reaches p_lock; ``K_d = max(K1, dp_III/dmu at
mu_plock)`` is the unloading modulus of the fully dense material (see :mod:`sph.eos`).
"""

ELASTIC = 0
VON_MISES = 1
HJC = 2

I_RHO0 = 0
I_G = 1
I_K = 2
N_ELASTIC = 3

I_YIELD = 3
N_VON_MISES = 4

I_FC = 3
I_A = 4
I_B = 5
I_N = 6
I_C = 7
I_SMAX = 8
I_D1 = 9
I_D2 = 10
I_EFMIN = 11
I_T = 12
I_PCRUSH = 13
I_MUCRUSH = 14
I_PLOCK = 15
I_MULOCK = 16
I_K1 = 17
I_K2 = 18
I_K3 = 19
I_RATE0 = 20
I_MUPLOCK = 21
I_KD = 22
I_RESIDUAL = 23
I_TSTAR = 24
I_INV_T = 25
I_INV_FC = 26
I_INV_RATE0 = 27
I_PSTAR_CAP = 28
I_INV_RHO0 = 29
N_HJC = 30


# ----------------------------------------------------------------------------- numba cache key
# numba's on-disk cache (cache=True) is keyed on a hash of the file that defines a function only:
# editing sph/eos.py (or an index here) would leave the cached update_material of
# sph/materials.py, which inlines the point functions and freezes these indices, running the old
# code. ``bind_caches(globals())`` at the end of each material module re-keys its dispatchers'
# caches on the hash of all five material sources. It touches a numba internal
# (dispatcher._cache._cache_file._source_stamp); if that ever moves, caching falls back to
# numba's per-file key and ``cache_bound()`` reports False (tests/sph/test_materials.py checks it).
_SOURCES = ("material_layout.py", "eos.py", "plasticity.py", "hjc.py", "materials.py")
_DIGEST = None


def sources_digest() -> bytes:
    """sha256 over the sources of the material modules (the cache key of their kernels)."""
    global _DIGEST
    if _DIGEST is None:
        import hashlib
        import os

        here = os.path.dirname(os.path.abspath(__file__))
        h = hashlib.sha256()
        for name in _SOURCES:
            with open(os.path.join(here, name), "rb") as f:
                h.update(f.read())
        _DIGEST = h.digest()
    return _DIGEST


def bind_caches(namespace: dict) -> None:
    """Key the on-disk cache of every cached numba dispatcher in *namespace* on sources_digest()."""
    for obj in list(namespace.values()):
        cache = getattr(obj, "_cache", None)
        cache_file = getattr(cache, "_cache_file", None)
        if cache_file is not None and hasattr(cache_file, "_source_stamp"):
            cache_file._source_stamp = sources_digest()


def cache_bound(dispatcher) -> bool:
    """True if *dispatcher*'s on-disk cache is keyed on sources_digest()."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    return getattr(cache_file, "_source_stamp", None) == sources_digest()
