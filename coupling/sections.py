"""The sections of a scene: frozen dataclasses with defaults, units and allowed ranges.

One dataclass per TOML section (``[projectile]``, ``[target]``, ``[impact]``, ``[numerics]``,
``[output]``; :data:`SECTIONS`). Every field is declared with :func:`_key`: its default (SI), its
dimension (for values written with units, :mod:`coupling.units`), its range and whether it may be
``"auto"`` (filled in by :mod:`coupling.sizing`). :mod:`coupling.scene_toml` reads TOML tables into
these classes through that metadata, :func:`check_range` checks a value against it, and
:class:`coupling.scene.Scene` holds one of each.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields
from typing import Any, Mapping

import meshes
from fem import MODELS
from fem.johnson_cook import PRESETS as JC_PRESETS
from meshes import NOSE_SHAPES, OgiveParams
from sph import materials as sph_materials
from sph.concrete import derived_names
from sph.target import ALPHA_FLOORS, SMOOTHINGS, TENSILE, VISCOSITY_SWITCHES, WALL_STRESSES

from .errors import SceneError
from .units import MPa

AUTO = "auto"

#: The finest particle spacing of the default scene and of the built-in ``forrestal`` scene [m].
#: One constant: tune it here (the built-in TOML leaves ``target.dx`` out on purpose).
DEFAULT_DX = 0.002

#: Strength the target auto-sizing uses for an elastic material, which has no ``fc`` [Pa]: the
#: paper's concrete, 14 MPa. A von Mises material uses its yield stress instead.
FALLBACK_FC = 14e6

_SI = {"length": "m", "mass": "kg", "time": "s", "velocity": "m/s", "stress": "Pa",
       "density": "kg/m^3", "angle": "rad", "strain_rate": "1/s", "dimensionless": ""}


# --------------------------------------------------------------------------------------------
# field declarations
# --------------------------------------------------------------------------------------------

def _key(default: Any, kind: str = "float", dim: str = "dimensionless", lo: float | None = None,
         hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
         choices: tuple = (), auto: bool = False, optional: bool = False) -> Any:
    """A dataclass field with the metadata the generic parser reads."""
    meta = dict(kind=kind, dim=dim, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices, auto=auto, optional=optional)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class MaterialSpec:
    """An inline target material table ``[target.material]`` (SI values).

    Either ``kind = "<kind>"`` (a kind of ``sph.materials.MATERIALS``: ``"hjc"``, ``"elastic"``,
    ``"von_mises"``) with all of that material's parameters, or ``kind = "hjc"`` with ``fc`` and
    ``rho0`` and any constants to override (the others derived from fc and rho0 by the rules of
    ``sph.concrete``, filled in by :meth:`resolved`), or ``preset = "<name>"`` with the
    parameters that override the preset's. ``params`` is a tuple of ``(name, value)`` pairs in
    the file's order (frozen and hashable); :meth:`as_dict` gives the table as written to TOML,
    which is also the dict of ``sph.materials.material_from_dict``.
    """

    kind: str = ""
    preset: str = ""
    params: tuple[tuple[str, Any], ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """``{"kind": kind, **params}`` or ``{"preset": preset, **params}``."""
        head = {"preset": self.preset} if self.preset else {"kind": self.kind}
        return {**head, **dict(self.params)}

    def is_derived(self) -> bool:
        """True for an HJC table that leaves constants to the fc rules (``sph.concrete``)."""
        return not self.preset and self.kind == "hjc" and bool(derived_names(self.as_dict()))

    def resolved(self) -> "MaterialSpec":
        """This table with every constant the fc rules derive written out (SI), so that the
        resolved scene repeats the run exactly; other tables unchanged."""
        if not self.is_derived():
            return self
        full = material_object(self).to_dict()
        kind = full.pop("kind")
        return MaterialSpec(kind=kind, params=tuple(full.items()))


@dataclass(frozen=True)
class ProjectileSpec:
    """``[projectile]``: geometry (Forrestal et al. 1996 by default), mass, body model, mesh.

    Attributes (SI): length, diameter, meplat_radius, bore_diameter, bore_depth, mesh_size [m];
    crh [-]; nose (``meshes.NOSE_SHAPES``: ``"tangent"``, ``"secant"``, ``"conical"``,
    ``"hemispherical"``, ``"flat"``); half_angle [rad] (conical only); ogive_length [m] (secant
    only: its sharp nose length; ``meshes.OgiveParams`` checks the ranges); mass [kg] (None:
    density x analytic volume); density [kg/m^3];
    model (``fem.MODELS``: ``"rigid"|"elastic"|"elastoplastic"``); E [Pa]; nu [-]; damping [s]
    (stiffness-proportional damping coefficient beta of the elastic body, ``f = -K (u + beta
    v)``, ``fem.make_body``); steel (elastoplastic: a Johnson-Cook preset of
    ``fem.johnson_cook.PRESETS``, ``"4340_rc45"`` the projectile steel, ``"4340_rc30"`` Johnson &
    Cook 1983); thermal (elastoplastic: adiabatic heating and thermal softening); erosion_strain
    [-] (elastoplastic: erode elements at this equivalent plastic strain, 0 = off); mesh_order 1|2.
    """

    length: float = _key(0.0889, dim="length", lo=0.0, hi=10.0, lo_open=True)
    diameter: float = _key(0.0129, dim="length", lo=0.0, hi=2.0, lo_open=True)
    crh: float = _key(3.0, lo=0.5, hi=100.0)
    nose: str = _key("tangent", kind="choice", choices=tuple(NOSE_SHAPES))
    half_angle: float = _key(0.0, dim="angle", lo=0.0, hi=0.5 * math.pi, hi_open=True)
    ogive_length: float = _key(0.0, dim="length", lo=0.0, hi=10.0)
    meplat_radius: float = _key(0.0, dim="length", lo=0.0, hi=1.0)
    bore_diameter: float = _key(0.00635, dim="length", lo=0.0, hi=2.0)
    bore_depth: float = _key(0.0508, dim="length", lo=0.0, hi=10.0)
    mass: float | None = _key(None, dim="mass", lo=0.0, hi=1e5, lo_open=True, optional=True)
    density: float = _key(7850.0, dim="density", lo=0.0, hi=1e5, lo_open=True)
    model: str = _key("rigid", kind="choice", choices=tuple(MODELS))
    E: float = _key(200e9, dim="stress", lo=0.0, hi=1e13, lo_open=True)
    nu: float = _key(0.3, lo=0.0, hi=0.5, hi_open=True)
    damping: float = _key(0.0, dim="time", lo=0.0, hi=1e-3)
    steel: str = _key("4340_rc45", kind="choice", choices=tuple(JC_PRESETS))
    thermal: bool = _key(True, kind="bool")
    erosion_strain: float = _key(0.0, lo=0.0, hi=100.0)
    mesh_size: float = _key(0.001, dim="length", lo=0.0, hi=1.0, lo_open=True)
    mesh_order: int = _key(1, kind="int", lo=1, hi=2)

    @property
    def radius(self) -> float:
        """Shank radius d/2 [m]."""
        return 0.5 * self.diameter

    def ogive_params(self) -> OgiveParams:
        """The geometry as ``meshes.OgiveParams``."""
        return OgiveParams(length=self.length, diameter=self.diameter, crh=self.crh,
                           meplat_radius=self.meplat_radius, bore_diameter=self.bore_diameter,
                           bore_depth=self.bore_depth, nose=self.nose,
                           half_angle=self.half_angle, ogive_length=self.ogive_length)

    def nose_length(self) -> float:
        """Axial nose length [m] (``meshes.nose_length``)."""
        return float(meshes.nose_length(self.ogive_params()))

    def volume(self) -> float:
        """Volume of the body minus the bore [m^3] (``meshes.analytic_volume``, Pappus)."""
        return float(meshes.analytic_volume(self.ogive_params()))

    def effective_mass(self) -> float:
        """The mass the run uses [kg]: ``mass`` if given, else ``density * volume()``."""
        return self.mass if self.mass is not None else self.density * self.volume()


#: What a target can be: SPH particles, or a rigid wall (no particles).
TARGET_MODELS = ("sph", "rigid_wall")


@dataclass(frozen=True)
class TargetSpec:
    """``[target]``: material, size, particle spacing and grading, boundaries.

    Attributes: model (:data:`TARGET_MODELS`: ``"sph"`` particles, or ``"rigid_wall"``: the
    rigid plane z = 0 and nothing else, coupling/rigid_wall.py, which takes none of the other
    keys, :data:`WALL_UNUSED`); material (a preset name of ``sph.materials.PRESETS`` or a
    :class:`MaterialSpec`);
    radius, thickness, core_radius, core_depth [m] or ``"auto"``; dx finest spacing [m];
    grading ``"auto"`` or the number of spacing levels 1..4 of ``sph.lattice.graded`` (level k has
    spacing dx 2^k; 1 = ``"none"`` = uniform); grading_band [-] the width of each intermediate
    level in its own cells (``band`` of ``sph.lattice.graded``; 8, the default, is the lattice
    of every published run; in a target of radius 2 P at 670 m/s, against a lattice fine to P,
    32 gives +0.3 / +0.9 / -2.5 % at 2 / 1.5 / 3 mm where 8 gives -1.3 / -1.5 / -3.0 %, at
    1.8x the particles at 2 mm: docs/results.md, "The target's far field");
    outer ``"free"|"confined"``; rear ``"free"|"fixed"``.
    """

    model: str = _key("sph", kind="choice", choices=TARGET_MODELS)
    material: str | MaterialSpec = _key("song_cai_2003", kind="material")
    radius: float | str = _key(AUTO, dim="length", lo=0.0, hi=100.0, lo_open=True, auto=True)
    thickness: float | str = _key(AUTO, dim="length", lo=0.0, hi=100.0, lo_open=True, auto=True)
    dx: float = _key(DEFAULT_DX, dim="length", lo=1e-5, hi=1.0)
    grading: int | str = _key(AUTO, kind="grading", lo=1, hi=4)
    grading_band: int = _key(8, kind="int", lo=1, hi=256)
    core_radius: float | str = _key(AUTO, dim="length", lo=0.0, hi=100.0, lo_open=True, auto=True)
    core_depth: float | str = _key(AUTO, dim="length", lo=0.0, hi=100.0, lo_open=True, auto=True)
    outer: str = _key("free", kind="choice", choices=("free", "confined"))
    rear: str = _key("free", kind="choice", choices=("free", "fixed"))

    def material_params(self):
        """The material as an ``sph.materials`` params object (a preset or
        ``sph.materials.material_from_dict`` of the inline table)."""
        return material_object(self.material)

    def density_and_strength(self) -> tuple[float, float, str]:
        """``(rho0 [kg/m^3], fc [Pa], how)`` of the material, for the Forrestal sizing.

        HJC: its rho0 and fc. von Mises: its yield stress as fc. Elastic: :data:`FALLBACK_FC`.
        """
        mat = self.material_params()
        if mat.kind == "hjc":
            fc, how = mat.fc, "material fc"
        elif mat.kind == "von_mises":
            fc, how = mat.yield_stress, "yield stress as fc"
        else:
            fc, how = FALLBACK_FC, f"fallback fc = {FALLBACK_FC / MPa:g} MPa"
        return float(mat.rho0), float(fc), how


#: The ``[target]`` keys of a particle target, which a rigid wall does not take.
WALL_UNUSED = tuple(f.name for f in fields(TargetSpec) if f.name != "model")


@dataclass(frozen=True)
class ImpactSpec:
    """``[impact]``: striking velocity [m/s] (+z, normal) and nose-to-face gap [m]."""

    velocity: float = _key(670.0, dim="velocity", lo=0.0, hi=5000.0, lo_open=True)
    standoff: float = _key(0.0, dim="length", lo=0.0, hi=1.0)


@dataclass(frozen=True)
class NumericsSpec:
    """``[numerics]``: time step, artificial viscosity (eqs. 8-9), contact, threads.

    cfl [-] (dt = cfl h / (c + |v|)); c_l, c_q, eps [-] (Monaghan-Gingold viscosity);
    tensile_instability ``"none"|"artificial_stress"``; viscosity_switch ``"cullen_dehnen"``
    (default: a time-dependent coefficient per particle that rises in a shock and decays
    elsewhere, sph.target.SPHNumerics; floor alpha_min [-], decay constant alpha_decay [-],
    shock threshold alpha_kappa [-], alpha_floor ``"constant"`` or ``"balsara"``: the floor
    times Balsara's ratio, asleep in shear flow), ``"morris_monaghan"`` (the same idea, Morris
    & Monaghan 1997), ``"balsara"`` (Balsara's factor on the viscosity) or ``"none"`` (eqs. 8-9
    exactly as printed); end_time [s] or ``"auto"``; contact_stiffness [-] (penalty factor kappa =
    (omega dt)^2 of the contact oscillator, coupling/contact.py); contact_damping [-] (its
    fraction of critical damping zeta; the energy it takes is booked as contact energy);
    contact_thickness [-] (a particle's contact radius as a fraction of its initial spacing,
    at most one half: the particle's own half-spacing, the depth of the wall particles' first
    layer; a larger radius would hold the target farther off than the wall does);
    friction [-] (Coulomb);
    friction_v_reg [m/s] or ``"auto"`` (the slip speed below which the Coulomb friction is
    regularised, ``F_t = -friction F_n v_t / sqrt(v_t^2 + v_reg^2)``; auto:
    :mod:`coupling.sizing`); wall ``"auto"`` (default: ``"particles"`` where the projectile's
    radius holds at least WALL_MIN_PARTICLES spacings and nothing erodes, ``"penalty"``
    otherwise; :mod:`coupling.sizing`), ``"particles"`` (wall particles in the projectile that
    the SPH equations see, sph/wall.py, with the penalty contact as the backstop of the
    pointed tip; docs/sph.md) or ``"penalty"`` (the penalty contact alone); wall_viscosity [-]
    (factor on the artificial viscosity of target-wall pairs); wall_density [-] (wall particles
    per target spacing along the projectile's surface, 1-8; default 1, the target's lattice
    continued into the wall; m spaces them dx / m, each with 1/m of the area and a smoothing
    length 1/sqrt(m) of the default's, coupling.wall, docs/results.md "The wall's layout");
    wall_stress ``"image"``
    (default: a target-wall pair's normal stress is the target particle's own) or
    ``"extrapolated"`` (the mean of it and the target's normal stress averaged around the wall
    particle, so that the load of the material behind a hoop-stretched lining ring reaches
    the wall; sph/wall.py, docs/results.md); smoothing ``"density"``
    (default: h from the initial spacing and the compression, so a ring pushed outward keeps
    its h along z; sph.target.SPHNumerics) or ``"area"`` (h from the ring's current r-z area,
    the paper); threads (numba threads, 0 = all cores). The defaults are the measured choice
    of docs/results.md ("The numerics issue").
    """

    cfl: float = _key(0.3, lo=0.0, hi=0.8, lo_open=True)
    c_l: float = _key(0.5, lo=0.0, hi=10.0)
    c_q: float = _key(4.0, lo=0.0, hi=50.0)
    eps: float = _key(0.01, lo=0.0, hi=1.0, lo_open=True)
    tensile_instability: str = _key("none", kind="choice", choices=TENSILE)
    viscosity_switch: str = _key("cullen_dehnen", kind="choice", choices=VISCOSITY_SWITCHES)
    alpha_min: float = _key(0.02, lo=0.0, hi=1.0)
    alpha_decay: float = _key(0.05, lo=0.0, hi=1.0, lo_open=True)
    alpha_kappa: float = _key(1.0, lo=0.0, hi=10.0, lo_open=True)
    alpha_floor: str = _key("constant", kind="choice", choices=ALPHA_FLOORS)
    end_time: float | str = _key(AUTO, dim="time", lo=0.0, hi=10.0, lo_open=True, auto=True)
    contact_stiffness: float = _key(0.2, lo=0.0, hi=1.0, lo_open=True)
    contact_damping: float = _key(0.5, lo=0.0, hi=1.0)
    contact_thickness: float = _key(0.25, lo=0.0, hi=0.5, lo_open=True)
    wall: str = _key(AUTO, kind="choice", choices=(AUTO, "penalty", "particles"))
    wall_viscosity: float = _key(0.0, lo=0.0, hi=1.0)
    smoothing: str = _key("density", kind="choice", choices=SMOOTHINGS)
    wall_stress: str = _key("image", kind="choice", choices=WALL_STRESSES)
    wall_density: int = _key(1, kind="int", lo=1, hi=8)
    friction: float = _key(0.0, lo=0.0, hi=2.0)
    friction_v_reg: float | str = _key(AUTO, dim="velocity", lo=0.0, hi=5000.0, lo_open=True,
                                       auto=True)
    threads: int = _key(0, kind="int", lo=0, hi=1024)


@dataclass(frozen=True)
class OutputSpec:
    """``[output]``: frames (VTK frames over the run, 0 = none), render (PNG of the last frame),
    history_every [steps] (a history.csv row every so many steps), checkpoint_every [wall s]
    (0 = no checkpoints)."""

    frames: int = _key(50, kind="int", lo=0, hi=100000)
    render: bool = _key(True, kind="bool")
    history_every: int = _key(10, kind="int", lo=1, hi=10**9)
    checkpoint_every: float = _key(60.0, dim="time", lo=0.0, hi=1e7)


SECTIONS: dict[str, type] = {
    "projectile": ProjectileSpec, "target": TargetSpec, "impact": ImpactSpec,
    "numerics": NumericsSpec, "output": OutputSpec,
}
TOP_KEYS = ("name", "description")


# --------------------------------------------------------------------------------------------
# ranges
# --------------------------------------------------------------------------------------------

def range_text(meta: Mapping[str, Any]) -> str:
    """The allowed range of a field as text, e.g. ``"must be > 0 and <= 5000 m/s"``."""
    unit = _SI.get(meta["dim"], "")
    unit = f" {unit}" if unit else ""
    lo, hi = meta["lo"], meta["hi"]
    parts = []
    if lo is not None:
        parts.append(f"{'>' if meta['lo_open'] else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if meta['hi_open'] else '<='} {hi:g}")
    return "must be " + " and ".join(parts) + unit


def check_range(key: str, value: float, meta: Mapping[str, Any], shown: Any = None) -> None:
    """Raise :class:`SceneError` naming ``key`` unless ``value`` (SI) is in the field's range;
    ``shown`` is the value as the user wrote it (``"3 mm"``), if not ``value``; an optional
    ``meta["why"]`` says where the range comes from."""
    lo, hi = meta["lo"], meta["hi"]
    bad = (lo is not None and (value < lo or (meta["lo_open"] and value == lo))) or \
          (hi is not None and (value > hi or (meta["hi_open"] and value == hi)))
    if bad:
        shown = value if shown is None else shown
        why = f" ({meta['why']})" if meta.get("why") else ""
        raise SceneError(f"{key} = {shown!r} is out of range: {range_text(meta)}{why}"
                         + (f" (= {value:g} {_SI[meta['dim']]})" if isinstance(shown, str) else ""))


# --------------------------------------------------------------------------------------------
# the sph material
# --------------------------------------------------------------------------------------------

def material_object(material: str | MaterialSpec):
    """The sph material object: ``PRESETS[name]()`` or ``material_from_dict`` of the table.

    ``sph`` errors (``ParameterError``) are re-raised as :class:`SceneError` naming the key.
    """
    try:
        if isinstance(material, str):
            return sph_materials.PRESETS[material]()
        return sph_materials.material_from_dict(material.as_dict())
    except TypeError as exc:
        missing = re.search(r"missing \d+ required (?:positional |keyword-only )?arguments?: (.*)",
                            str(exc))
        if missing:
            raise SceneError(f"target.material: missing parameters {missing.group(1)} (a table "
                             "with kind needs all of them; or use preset = <name> plus overrides)"
                             ) from exc
        raise SceneError(f"target.material: {exc}") from exc
    except (ValueError, KeyError) as exc:
        msg = str(exc)
        if re.match(r"^\w+ = ", msg):
            raise SceneError(f"target.material.{msg}") from exc
        raise SceneError(f"target.material: {msg}") from exc
