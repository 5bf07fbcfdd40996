"""Scenes: one shot as frozen dataclasses, read from TOML, validated and resolved.

A scene describes one shot: the projectile, the target, the impact, the numerics and the output
(:class:`Scene`, one dataclass per section: :mod:`coupling.sections`). Every key has a default
in code; the TOML reading and writing are :mod:`coupling.scene_toml`, the automatic sizing of
every ``"auto"`` value (:meth:`Scene.resolved`) is :mod:`coupling.sizing`. This module keeps the
names the rest of the code uses.

Example::

    scene = load_scene("forrestal")                 # a built-in name or a path to a .toml file
    scene = scene.with_velocity(1126.0).with_values({"target.dx": "3 mm"})
    run = scene.resolved()                          # every "auto" filled in (Forrestal sizing)
    run.target.thickness, run.numerics.end_time     # [m], [s]: 1.25 m, 2.21 ms
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping

from .errors import SceneError
from .sections import WALL_UNUSED   # the keys a rigid wall's target leaves out
from .reference import forrestal_depth
from .scene_toml import (builtin_scenes, dumps_toml, parse_scene_tables, parse_toml, scene_source,
                         validate_scene)
from .sections import (AUTO, DEFAULT_DX, FALLBACK_FC, SECTIONS, TOP_KEYS, ImpactSpec,
                       MaterialSpec, NumericsSpec, OutputSpec, ProjectileSpec, TargetSpec,
                       check_range)
from .sizing import MAX_PARTICLES, production_dx, resolve

__all__ = ["AUTO", "DEFAULT_DX", "FALLBACK_FC", "MAX_PARTICLES", "ImpactSpec", "MaterialSpec",
           "NumericsSpec", "OutputSpec", "ProjectileSpec", "Scene", "SceneError", "TargetSpec",
           "builtin_scenes", "dumps_toml", "load_scene", "loads_scene", "scene_from_dict"]


@dataclass(frozen=True)
class Scene:
    """One shot. Immutable: the ``with_*`` methods return validated copies.

    Attributes: name (str, for output directories), description (str), projectile
    (:class:`ProjectileSpec`), target (:class:`TargetSpec`), impact (:class:`ImpactSpec`),
    numerics (:class:`NumericsSpec`), output (:class:`OutputSpec`).
    """

    name: str = "scene"
    description: str = ""
    projectile: ProjectileSpec = field(default_factory=ProjectileSpec)
    target: TargetSpec = field(default_factory=TargetSpec)
    impact: ImpactSpec = field(default_factory=ImpactSpec)
    numerics: NumericsSpec = field(default_factory=NumericsSpec)
    output: OutputSpec = field(default_factory=OutputSpec)

    # -- copies -------------------------------------------------------------------------------
    def with_values(self, values: Mapping[str, Any]) -> "Scene":
        """A validated copy with ``{"section.key": value}`` overrides (values as in TOML).

        ``"target.material"`` takes a preset name or a table; ``"target.material.<param>"``
        sets one parameter of the material (a preset name becomes the table
        ``{preset = name, <param> = value}``). ``"name"``/``"description"`` set the top-level
        strings.
        """
        data = self.to_dict()
        for dotted, value in values.items():
            parts = str(dotted).split(".")
            if len(parts) == 1 and parts[0] in TOP_KEYS:
                data[parts[0]] = value
                continue
            if len(parts) < 2 or parts[0] not in SECTIONS:
                raise SceneError(f"override {dotted!r} is not of the form section.key: known "
                                 f"sections are {', '.join(SECTIONS)}")
            section = data.setdefault(parts[0], {})
            if parts[:2] == ["target", "material"] and len(parts) == 3:
                table = section.get("material", TargetSpec().material)
                table = {"preset": table} if isinstance(table, str) else dict(table)
                table[parts[2]] = value
                section["material"] = table
            elif len(parts) == 2:
                section[parts[1]] = value
            else:
                raise SceneError(f"override {dotted!r} is too deep: use section.key "
                                 "(or target.material.<parameter>)")
        return scene_from_dict(data, name=data.get("name", self.name))

    def with_velocity(self, velocity: float | str) -> "Scene":
        """A copy with ``impact.velocity`` [m/s] (number or ``"670 m/s"``)."""
        return self.with_values({"impact.velocity": velocity})

    def with_dx(self, dx: float | str) -> "Scene":
        """A copy with the finest particle spacing ``target.dx`` [m]."""
        return self.with_values({"target.dx": dx})

    def with_projectile_model(self, model: str) -> "Scene":
        """A copy with ``projectile.model`` = ``"rigid"`` or ``"elastic"``."""
        return self.with_values({"projectile.model": model})

    def with_end_time(self, end_time: float | str) -> "Scene":
        """A copy with ``numerics.end_time`` [s] or ``"auto"``."""
        return self.with_values({"numerics.end_time": end_time})

    def with_frames(self, frames: int) -> "Scene":
        """A copy with ``output.frames``."""
        return self.with_values({"output.frames": frames})

    def with_threads(self, threads: int) -> "Scene":
        """A copy with ``numerics.threads`` (0 = all cores)."""
        return self.with_values({"numerics.threads": threads})

    # -- derived ------------------------------------------------------------------------------
    def reference_depth(self, velocity: float | None = None) -> float:
        """Forrestal's depth [m] for this projectile and target at ``velocity`` (default the
        scene's), with the effective mass and the rho0 and fc of
        :meth:`TargetSpec.density_and_strength`."""
        rho, fc, _ = self.target.density_and_strength()
        v = self.impact.velocity if velocity is None else velocity
        return float(forrestal_depth(v, self.projectile.effective_mass(),
                                     self.projectile.diameter, self.projectile.crh, rho, fc))

    def is_resolved(self) -> bool:
        """True when no value is ``"auto"`` and no material constant is left to the fc rules."""
        t = self.target
        if isinstance(t.material, MaterialSpec) and t.material.is_derived():
            return False
        return AUTO not in (t.radius, t.thickness, t.grading, t.core_radius, t.core_depth,
                            self.numerics.end_time, self.numerics.friction_v_reg)

    def resolved(self) -> "Scene":
        """A copy with every ``"auto"`` filled in by the sizing rules of :mod:`coupling.sizing`
        and every HJC constant an fc-only material derives written out (``sph.concrete``;
        explicit values kept), validated again."""
        return resolve(self)

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The scene as a TOML-able dict (SI numbers, ``"auto"``, ``"none"``; ``mass`` left
        out when it comes from the density; a rigid wall's target is its ``model`` alone)."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        for section in SECTIONS:
            spec = getattr(self, section)
            table: dict[str, Any] = {}
            for f in fields(spec):
                value = getattr(spec, f.name)
                if value is None or (spec is self.target and self.target.model == "rigid_wall"
                                     and f.name in WALL_UNUSED):
                    continue
                if isinstance(value, MaterialSpec):
                    value = value.as_dict()
                table[f.name] = value
            out[section] = table
        return out

    def to_toml(self) -> str:
        """The scene as TOML text; :func:`loads_scene` of it gives an equal scene."""
        return dumps_toml(self.to_dict())


def load_scene(source: str | Path) -> Scene:
    """Read a scene from a TOML file path or a built-in name (see :func:`builtin_scenes`).

    Raises :class:`SceneError` (one line, prefixed with the file name) for a missing file, bad
    TOML, an unknown section or key, a wrong type, or a value out of range.
    """
    text, name, label = scene_source(source)
    try:
        return loads_scene(text, name=name)
    except SceneError as exc:
        raise SceneError(f"{label}: {exc}") from exc


def loads_scene(text: str, name: str = "scene") -> Scene:
    """Parse a scene from TOML text (see :func:`load_scene`)."""
    return scene_from_dict(parse_toml(text), name=name)


def scene_from_dict(data: Mapping[str, Any], name: str = "scene") -> Scene:
    """Build and validate a :class:`Scene` from a TOML-like dict.

    A ``[target]`` without ``dx`` gets the production spacing of its projectile,
    :func:`coupling.sizing.production_dx` of ``projectile.diameter`` (``DEFAULT_DX`` at the
    grout scene's 12.9 mm).
    """
    kwargs = parse_scene_tables(data, name=name)
    if "dx" not in data.get("target", {}):
        dx = production_dx(kwargs["projectile"].diameter)
        meta = {f.name: f.metadata for f in fields(TargetSpec)}["dx"]
        try:
            check_range("target.dx", dx, meta)
        except SceneError as exc:
            raise SceneError(f"{exc} (the production spacing of a {kwargs['projectile'].diameter:g}"
                             " m projectile: give target.dx explicitly)") from None
        kwargs["target"] = replace(kwargs["target"], dx=dx)
    scene = Scene(**kwargs)
    validate_scene(scene)
    return scene
