"""The target materials as people write them: frozen dataclasses whose fields carry their units and
ranges, and the one registry of material kinds.

A material is one class here, registered with :func:`register` under its ``kind`` (the name a scene
file writes, ``kind = "hjc"``): :data:`MATERIALS` maps kind -> class, and nothing else in ``sph``
or ``coupling`` lists the kinds or their parameters. Each field is declared with :func:`param`:

- ``dim``: the physical dimension of the value, one of :data:`DIMENSIONS` (the field is SI in
  that dimension; ``coupling.units`` converts a scene's ``"14 MPa"`` to it);
- ``lo``, ``hi``, ``lo_open``, ``hi_open``: the allowed range (SI; ``None`` = unbounded), which
  :meth:`Material.validate` checks with :func:`sph.errors.check_range` and the scene parser checks
  on the value as written;
- ``kind = "bool"`` for a switch (``residual_strength``).

The numba kernel does not see these objects: it gets ``mat.code`` (int, :mod:`sph.material_layout`)
and ``mat.to_array()`` (float64 vector in that module's layout).

Adding a material: its point function (a module beside ``plasticity.py``), its index layout in
:mod:`sph.material_layout`, one class here (fields, ``kind``, ``code``, ``to_array``, the cross
checks in ``_check``) and its branch of ``sph.materials.update_material``. Scenes read it with no
change to ``coupling``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from . import material_layout as _lay
from .errors import ParameterError, check_range
from .material_layout import ELASTIC, HJC, I_G, I_K, I_RHO0, I_YIELD, N_ELASTIC, N_HJC, N_VON_MISES
from .material_layout import VON_MISES

__all__ = ["DIMENSIONS", "MATERIALS", "Material", "ElasticParams", "VonMisesParams", "HJCParams",
           "param", "register"]

#: Dimensions a material field may have, with the SI unit each is stored in.
DIMENSIONS = {"density": "kg/m^3", "stress": "Pa", "strain_rate": "1/s", "dimensionless": ""}

#: kind (the scene file's ``kind = "..."``) -> material class. Filled by :func:`register`.
MATERIALS: dict[str, type] = {}


def param(dim: str = "dimensionless", lo: float | None = None, hi: float | None = None,
          lo_open: bool = False, hi_open: bool = False, default: Any = dataclasses.MISSING,
          kind: str = "float") -> Any:
    """A material dataclass field with its dimension (:data:`DIMENSIONS`) and allowed range (SI);
    ``kind = "bool"`` for a switch. The metadata keys are those of the scene keys
    (``coupling.sections``), so one range checker reads both."""
    if dim not in DIMENSIONS:
        raise KeyError(f"unknown dimension {dim!r}: known are {', '.join(DIMENSIONS)}")
    meta = dict(kind=kind, dim=dim, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open)
    return field(default=default, metadata=meta)


def register(cls: type) -> type:
    """Class decorator: enter ``cls`` in :data:`MATERIALS` under ``cls.kind``."""
    if cls.kind in MATERIALS:
        raise KeyError(f"material kind {cls.kind!r} is registered twice")
    MATERIALS[cls.kind] = cls
    return cls


class Material:
    """Shared behaviour of the material dataclasses: range checks from the field metadata, the dict
    round trip of scene files, the initial wave speed.

    Class attributes of every material: ``kind`` (str, its name in scene files and
    :data:`MATERIALS`), ``code`` (int, the kernel's tag, :mod:`sph.material_layout`).
    """

    kind: ClassVar[str]
    code: ClassVar[int]

    @property
    def sound_speed(self) -> float:
        """Initial longitudinal wave speed c_L = sqrt((K + 4G/3) / rho0) [m/s], with the
        material's initial bulk modulus K (K_e for HJC) and shear modulus G."""
        return math.sqrt((self.bulk_modulus + 4.0 * self.shear_modulus / 3.0) / self.rho0)

    @classmethod
    def field_meta(cls) -> dict[str, dict]:
        """``{field name: its metadata}`` (dim, lo, hi, lo_open, hi_open, kind), in field order."""
        return {f.name: dict(f.metadata) for f in dataclasses.fields(cls)}

    def validate(self) -> None:
        """Raise ParameterError naming the first field out of its range, then the cross checks
        of the class (``_check``)."""
        for name, meta in self.field_meta().items():
            value = getattr(self, name)
            if meta["kind"] == "bool":
                if not isinstance(value, bool):
                    raise ParameterError(f"{name} = {value!r} is out of range: {name} must be "
                                         "true or false")
                continue
            check_range(name, value, meta["lo"], meta["hi"], lo_open=meta["lo_open"],
                        hi_open=meta["hi_open"])
        self._check()

    def _check(self) -> None:
        """Checks that involve more than one field (none by default)."""

    def to_dict(self) -> dict:
        """Plain dict for scene files: ``{'kind': ..., <field>: value, ...}`` (SI units)."""
        d = {"kind": self.kind}
        d.update(dataclasses.asdict(self))
        return d

    @classmethod
    def from_dict(cls, d: dict):
        """Build from a dict of fields (SI units); 'kind' is optional but must match.

        Unknown keys raise ParameterError naming the key and the known ones. The result is
        validated.
        """
        d = dict(d)
        kind = d.pop("kind", None)
        if kind is not None and kind != cls.kind:
            raise ParameterError(f"kind = {kind!r} does not match {cls.__name__}: "
                                 f"expected {cls.kind!r}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        for key in d:
            if key not in fields:
                raise ParameterError(f"{key!r} is not a parameter of {cls.__name__}: "
                                     f"known are {', '.join(fields)}")
        missing = [name for name, f in fields.items()
                   if name not in d and f.default is dataclasses.MISSING]
        if missing:
            raise ParameterError(f"{cls.__name__} is missing {', '.join(missing)}: "
                                 f"required are {', '.join(fields)}")
        values = {}
        for key, v in d.items():
            if fields[key].metadata["kind"] == "bool":
                if not isinstance(v, bool):
                    raise ParameterError(f"{key} = {v!r} is out of range: {key} must be "
                                         "true or false")
                values[key] = v
            else:
                try:
                    values[key] = float(v)
                except (TypeError, ValueError):
                    raise ParameterError(f"{key} = {v!r} is out of range: {key} must be a "
                                         "number (SI units)") from None
        obj = cls(**values)
        obj.validate()
        return obj


def _lame(e: float, nu: float) -> tuple[float, float]:
    """(K, G) [Pa] from Young's modulus E [Pa] and Poisson's ratio nu."""
    return e / (3.0 * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu))


# Shared ranges (SI). Upper bounds refuse absurd input (a density above osmium's, a modulus above
# diamond's), not unusual materials.
_RHO = dict(dim="density", lo=0.0, hi=3e4, lo_open=True)
_MODULUS = dict(dim="stress", lo=0.0, hi=2e12, lo_open=True)


@register
@dataclass(frozen=True)
class ElasticParams(Material):
    """Linear-elastic solid: p = K mu, deviator s_dot = 2 G d' (Jaumann).

    rho0 [kg/m^3], E Young's modulus [Pa], nu Poisson's ratio [-].
    """

    rho0: float = param(**_RHO)
    E: float = param(**_MODULUS)
    nu: float = param(lo=-1.0, hi=0.5, lo_open=True, hi_open=True)

    kind: ClassVar[str] = "elastic"
    code: ClassVar[int] = ELASTIC

    @property
    def bulk_modulus(self) -> float:
        """K = E / (3 (1 - 2 nu)) [Pa]."""
        return _lame(self.E, self.nu)[0]

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) [Pa]."""
        return _lame(self.E, self.nu)[1]

    def to_array(self) -> np.ndarray:
        """float64 vector, layout ``[rho0, G, K]`` (sph.material_layout, N_ELASTIC = 3)."""
        a = np.zeros(N_ELASTIC)
        a[I_RHO0], a[I_G], a[I_K] = self.rho0, self.shear_modulus, self.bulk_modulus
        return a


@register
@dataclass(frozen=True)
class VonMisesParams(Material):
    """Elastic-perfectly-plastic von Mises solid: sqrt(3 J2) <= yield_stress, p = K mu.

    rho0 [kg/m^3], E [Pa], nu [-], yield_stress Y [Pa].
    """

    rho0: float = param(**_RHO)
    E: float = param(**_MODULUS)
    nu: float = param(lo=-1.0, hi=0.5, lo_open=True, hi_open=True)
    yield_stress: float = param(dim="stress", lo=0.0, hi=1e11, lo_open=True)

    kind: ClassVar[str] = "von_mises"
    code: ClassVar[int] = VON_MISES

    bulk_modulus = ElasticParams.bulk_modulus
    shear_modulus = ElasticParams.shear_modulus

    def to_array(self) -> np.ndarray:
        """float64 vector, layout ``[rho0, G, K, Y]`` (N_VON_MISES = 4)."""
        a = np.zeros(N_VON_MISES)
        a[I_RHO0], a[I_G], a[I_K] = self.rho0, self.shear_modulus, self.bulk_modulus
        a[I_YIELD] = self.yield_stress
        return a


def _region3(mb: float, k1: float, k2: float, k3: float) -> float:
    return mb * (k1 + mb * (k2 + mb * k3))


def _region3_dmb(mb: float, k1: float, k2: float, k3: float) -> float:
    return k1 + mb * (2.0 * k2 + 3.0 * k3 * mb)


@register
@dataclass(frozen=True)
class HJCParams(Material):
    """Holmquist-Johnson-Cook concrete (HJC 1993; Song & Cai 2003 eqs. 16-19).

    Strength: rho0 [kg/m^3], fc quasi-static compressive strength [Pa], A, B, N, C, smax [-],
    G shear modulus [Pa]. Damage: D1, D2, efmin [-], T tensile strength [Pa]. EOS: p_crush [Pa],
    mu_crush [-], p_lock [Pa], mu_lock [-], K1, K2, K3 [Pa]. rate0 reference strain rate [1/s].
    residual_strength: a fully damaged particle keeps B p*^N in compression (HJC) if True; if False
    its deviator is zeroed once D = 1. The rules for tension, rate and damage are in :mod:`sph.hjc`,
    the EOS paths in :mod:`sph.eos`; every constant from fc and rho0 alone: :mod:`sph.concrete`.
    """

    rho0: float = param(**_RHO)
    fc: float = param(dim="stress", lo=0.0, hi=1e9, lo_open=True)
    A: float = param(lo=0.0, hi=10.0)
    B: float = param(lo=0.0, hi=10.0)
    N: float = param(lo=0.0, hi=1.0, lo_open=True)
    C: float = param(lo=0.0, hi=1.0)
    smax: float = param(lo=0.0, hi=100.0, lo_open=True)
    G: float = param(**_MODULUS)
    D1: float = param(lo=0.0, hi=10.0, lo_open=True)
    D2: float = param(lo=0.0, hi=10.0)
    efmin: float = param(lo=0.0, hi=10.0, lo_open=True)
    T: float = param(dim="stress", lo=0.0, hi=1e9, lo_open=True)
    p_crush: float = param(dim="stress", lo=0.0, hi=1e10, lo_open=True)
    mu_crush: float = param(lo=0.0, hi=1.0, lo_open=True)
    p_lock: float = param(dim="stress", lo=0.0, hi=1e11, lo_open=True)
    mu_lock: float = param(lo=0.0, hi=10.0)
    K1: float = param(dim="stress", lo=0.0, hi=1e13, lo_open=True)
    K2: float = param(dim="stress", lo=-1e13, hi=1e13)
    K3: float = param(dim="stress", lo=0.0, hi=1e13)
    rate0: float = param(dim="strain_rate", lo=0.0, hi=1e6, lo_open=True, default=1.0)
    residual_strength: bool = param(kind="bool", default=True)

    kind: ClassVar[str] = "hjc"
    code: ClassVar[int] = HJC

    @property
    def K_e(self) -> float:
        """Elastic bulk modulus of region I, K_e = p_crush / mu_crush [Pa]."""
        return self.p_crush / self.mu_crush

    @property
    def mb_plock(self) -> float:
        """Root mb > 0 of K1 mb + K2 mb^2 + K3 mb^3 = p_lock [-] (bisection; NaN if none)."""
        k1, k2, k3 = self.K1, self.K2, self.K3
        hi = 1e-3
        while _region3(hi, k1, k2, k3) < self.p_lock:
            hi *= 2.0
            if hi > 1e3:
                return float("nan")
        lo = 0.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if _region3(mid, k1, k2, k3) < self.p_lock:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    @property
    def mu_plock(self) -> float:
        """mu where region III reaches p_lock, mu_lock + (1 + mu_lock) mb_plock [-]
        (0.1461 for song_cai_2003)."""
        return self.mu_lock + (1.0 + self.mu_lock) * self.mb_plock

    @property
    def K_d(self) -> float:
        """Fully dense unloading modulus max(K1, dp_III/dmu at mu_plock) [Pa] (sph.eos)."""
        return max(self.K1, _region3_dmb(self.mb_plock, self.K1, self.K2, self.K3)
                   / (1.0 + self.mu_lock))

    @property
    def bulk_modulus(self) -> float:
        """Initial bulk modulus K_e [Pa]."""
        return self.K_e

    @property
    def shear_modulus(self) -> float:
        """G [Pa]."""
        return self.G

    def _check(self) -> None:
        """The EOS must be one curve: p_lock > p_crush, region III reaches p_lock and is monotonic
        beyond it, and region II ends after it starts (mu_plock > mu_crush)."""
        check_range("p_lock", self.p_lock, self.p_crush,
                    text=f"p_lock must be > p_crush = {self.p_crush:g}")
        mb = self.mb_plock
        if not math.isfinite(mb):
            raise ParameterError(f"p_lock = {self.p_lock!r} is out of range: region III "
                                 "(K1, K2, K3) never reaches p_lock")
        # region III must stay stiff (dp/dmb > 0) from mb_plock on: its minimum over mb >= mb_plock
        mb_min = max(mb, -self.K2 / (3.0 * self.K3)) if self.K3 > 0.0 else mb
        if _region3_dmb(mb_min, self.K1, self.K2, self.K3) <= 0.0:
            raise ParameterError(f"K2 = {self.K2!r} is out of range: region III must be "
                                 "monotonic (K1 + 2 K2 mb + 3 K3 mb^2 > 0 for mb >= mb_plock)")
        if self.mu_plock <= self.mu_crush:
            raise ParameterError(f"mu_crush = {self.mu_crush!r} is out of range: mu_crush must "
                                 f"be < mu_plock = {self.mu_plock:g}")

    def to_array(self) -> np.ndarray:
        """float64 vector, HJC layout of sph.material_layout (N_HJC = 30 entries)."""
        a = np.zeros(N_HJC)
        L = _lay
        a[L.I_RHO0], a[L.I_G], a[L.I_K] = self.rho0, self.G, self.K_e
        a[L.I_FC], a[L.I_A], a[L.I_B], a[L.I_N], a[L.I_C] = self.fc, self.A, self.B, self.N, self.C
        a[L.I_SMAX], a[L.I_D1], a[L.I_D2], a[L.I_EFMIN] = self.smax, self.D1, self.D2, self.efmin
        a[L.I_T], a[L.I_PCRUSH], a[L.I_MUCRUSH] = self.T, self.p_crush, self.mu_crush
        a[L.I_PLOCK], a[L.I_MULOCK] = self.p_lock, self.mu_lock
        a[L.I_K1], a[L.I_K2], a[L.I_K3], a[L.I_RATE0] = self.K1, self.K2, self.K3, self.rate0
        a[L.I_MUPLOCK], a[L.I_KD] = self.mu_plock, self.K_d
        a[L.I_RESIDUAL] = 1.0 if self.residual_strength else 0.0
        a[L.I_TSTAR] = self.T / self.fc
        a[L.I_INV_T], a[L.I_INV_FC], a[L.I_INV_RATE0] = 1.0 / self.T, 1.0 / self.fc, 1.0 / self.rate0
        a[L.I_PSTAR_CAP] = (self.smax / self.B) ** (1.0 / self.N) if self.B > 0 else math.inf
        a[L.I_INV_RHO0] = 1.0 / self.rho0
        return a
