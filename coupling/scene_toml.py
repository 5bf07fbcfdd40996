"""Scenes as TOML: reading tables into the section dataclasses (validated), and writing.

Reading (:func:`parse_scene_tables`): a missing section takes its defaults; an unknown section or
key is an error naming the known ones; a value is checked against its field's metadata
(:mod:`coupling.sections`: type, range, choices, ``"auto"``); a quantity may be a number (SI) or a
string with a unit (``"12.9 mm"``, ``"670 m/s"``, ``"14 MPa"``; :mod:`coupling.units`). Then
:func:`validate_scene` checks what involves more than one key. Every error is a one-line
:class:`SceneError` naming the key.

Writing (:func:`dumps_toml`): ``tomli_w`` when installed, else a small writer of scalars and
nested tables, which is all a scene holds.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from meshes import GeometryError

from .errors import SceneError
from .sections import (AUTO, SECTIONS, TOP_KEYS, WALL_UNUSED, MaterialSpec, check_range,
                       material_object, range_text, sph_materials)
from .units import parse_quantity

# --------------------------------------------------------------------------------------------
# reading
# --------------------------------------------------------------------------------------------

def builtin_scenes() -> list[str]:
    """Names of the built-in scenes (``coupling/scenes/*.toml``)."""
    folder = resources.files("coupling") / "scenes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def scene_source(source: str | Path) -> tuple[str, str, str]:
    """``(TOML text, scene name, label for messages)`` of a scene file path or a built-in name.

    Raises :class:`SceneError` for an unreadable file or a name that is neither.
    """
    path = Path(source)
    if path.is_file():
        return _read_text(path), path.stem, str(path)
    if str(source) in builtin_scenes():
        resource = resources.files("coupling") / "scenes" / f"{source}.toml"
        return resource.read_text(encoding="utf-8"), str(source), f"{source}.toml"
    kind = "is a directory, not a scene file" if path.is_dir() else \
        "is neither a scene file nor a built-in scene"
    raise SceneError(f"scene {str(source)!r} {kind}: built-in scenes are "
                     f"{', '.join(builtin_scenes()) or '(none)'}")


def parse_toml(text: str) -> dict[str, Any]:
    """TOML text as a dict; :class:`SceneError` for invalid TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"invalid TOML: {exc}") from exc


def parse_scene_tables(data: Mapping[str, Any], name: str = "scene") -> dict[str, Any]:
    """The keyword arguments of :class:`coupling.scene.Scene` from a TOML-like dict: ``name``,
    ``description`` and one section dataclass per section (not yet cross-validated)."""
    unknown = [k for k in data if k not in SECTIONS and k not in TOP_KEYS]
    for key in unknown:
        kind = "section" if isinstance(data[key], Mapping) else "top-level key"
        raise SceneError(f"unknown {kind} [{key}]: known sections are {', '.join(SECTIONS)}"
                         f" (and top-level keys {', '.join(TOP_KEYS)})")
    kwargs: dict[str, Any] = {}
    for key in TOP_KEYS:
        if key in data:
            if not isinstance(data[key], str):
                raise SceneError(f"{key} = {data[key]!r} is not a string")
            kwargs[key] = data[key]
    kwargs.setdefault("name", name)
    if not re.fullmatch(r"[A-Za-z0-9_.+-]{1,80}", kwargs["name"]):
        raise SceneError(f"name = {kwargs['name']!r} is not allowed: use 1-80 letters, digits "
                         "and _ . + - (it names output directories)")
    for section, cls in SECTIONS.items():
        table = data.get(section, {})
        if not isinstance(table, Mapping):
            raise SceneError(f"[{section}] must be a table of keys, got {table!r}")
        kwargs[section] = _parse_section(section, cls, table)
    if kwargs["target"].model == "rigid_wall":
        given = [key for key in data.get("target", {}) if key in WALL_UNUSED]
        if given:
            raise SceneError(f"target.{given[0]} cannot be given with target.model = "
                             "'rigid_wall', a rigid plane without particles: remove "
                             f"{', '.join(given)} (the wall takes none of {', '.join(WALL_UNUSED)})"
                             " or use target.model = 'sph'")
    return kwargs


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read scene file {str(path)!r}: {exc}") from exc


def _parse_section(section: str, cls: type, table: Mapping[str, Any]):
    known = [f.name for f in fields(cls)]
    for key in table:
        if key not in known:
            raise SceneError(f"unknown key {section}.{key}: known keys of [{section}] are "
                             f"{', '.join(known)}")
    values = {}
    for f in fields(cls):
        if f.name in table:
            values[f.name] = _parse_value(f"{section}.{f.name}", table[f.name], f.metadata)
    return cls(**values)


def _parse_value(key: str, value: Any, meta: Mapping[str, Any]) -> Any:
    kind = meta["kind"]
    if kind == "material":
        return _parse_material(key, value)
    if kind == "choice":
        choices = meta["choices"]
        if not isinstance(value, str) or value not in choices:
            raise SceneError(f"{key} = {value!r} is not allowed: choose one of "
                             f"{', '.join(repr(c) for c in choices)}")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise SceneError(f"{key} = {value!r} is not a boolean: use true or false")
        return value
    if kind in ("int", "grading"):
        if kind == "grading" and value in (AUTO, "none"):
            return AUTO if value == AUTO else 1
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            extra = " or 'auto' or 'none'" if kind == "grading" else ""
            raise SceneError(f"{key} = {value!r} is not an integer: expected an integer{extra} "
                             f"({range_text(meta)})")
        check_range(key, int(value), meta)
        return int(value)
    # float quantities, possibly "auto" or omitted (None)
    if meta["auto"] and value == AUTO:
        return AUTO
    if isinstance(value, str) and meta["auto"] and value.strip().lower() == AUTO:
        return AUTO
    number = parse_quantity(value, meta["dim"], key)
    check_range(key, number, meta, shown=value if isinstance(value, str) else None)
    return number


def _parse_material(key: str, value: Any) -> str | MaterialSpec:
    """A preset name or an inline table (:class:`MaterialSpec`). The kinds, each parameter's
    dimension and range come from the sph material classes (``sph.materials.MATERIALS`` and
    ``field_meta``); a quantity with units is converted and range-checked here (the message shows
    it as written), then sph validates the whole set."""
    kinds = tuple(sph_materials.MATERIALS)
    if isinstance(value, str):
        presets = sorted(sph_materials.PRESETS)
        if value not in presets:
            raise SceneError(f"{key} = {value!r} is not a known material preset: presets are "
                             f"{', '.join(presets)} (or give an inline [target.material] table)")
        return value
    if not isinstance(value, Mapping):
        raise SceneError(f"{key} = {value!r} is neither a preset name nor a table with kind = "
                         f"{' | '.join(repr(k) for k in kinds)} (or preset = <name>)")
    kind, preset = value.get("kind", ""), value.get("preset", "")
    if preset:
        if "kind" in value:
            raise SceneError(f"{key}: give either kind (all parameters) or preset (overrides), "
                             "not both")
        _parse_material(f"{key}.preset", preset)
    elif not isinstance(kind, str) or kind not in kinds:
        raise SceneError(f"{key}.kind = {kind!r} is not allowed: choose one of "
                         f"{', '.join(repr(k) for k in kinds)} (or give preset = <name>)")
    field_meta = sph_materials.field_meta(dict(value))
    params = []
    for name, raw in value.items():
        if name in ("kind", "preset"):
            continue
        sub = f"{key}.{name}"
        meta = field_meta.get(name)
        if isinstance(raw, bool) or (meta is not None and meta["kind"] == "bool"):
            params.append((name, raw))          # sph says "must be true or false"
            continue
        if not isinstance(raw, (int, float, str)):
            raise SceneError(f"{sub} = {raw!r} is not a number")
        number = parse_quantity(raw, meta["dim"] if meta else "dimensionless", sub)
        if meta is not None:
            check_range(sub, number, meta, shown=raw if isinstance(raw, str) else None)
        params.append((name, number))
    spec = MaterialSpec(kind=kind, preset=preset, params=tuple(params))
    material_object(spec)          # sph validates the parameters
    return spec


# --------------------------------------------------------------------------------------------
# cross-field validation
# --------------------------------------------------------------------------------------------

def validate_scene(scene) -> None:
    """Checks that involve more than one key.

    - ``target.dx <= projectile.diameter / 2`` (a spacing larger than the projectile radius
      cannot resolve the nose at all); above ``diameter / 6`` (fewer than three particles
      across the radius) :meth:`Scene.resolved` logs a warning: the depth is not converged there.
    - The projectile geometry through ``meshes.OgiveParams.validate(size=mesh_size)`` (bore
      deeper than the shank, meplat wider than the shank, ...).
    - Explicit target sizes: radius >= 2 diameters and >= 4 dx; thickness >= 4 dx;
      core_radius <= radius; core_depth <= thickness; core_radius, core_depth >= dx.
    - A rigid wall (``target.model = "rigid_wall"``): the geometry only (its target keys are
      unused), a deformable projectile (a rigid one against it has no time scale), and no wall
      particles (``numerics.wall = "particles"`` needs SPH particles).
    """
    p, t = scene.projectile, scene.target
    radius = p.radius
    if t.dx > radius and t.model == "sph":
        raise SceneError(f"target.dx = {t.dx:g} is out of range: must be <= the projectile radius"
                         f" diameter/2 = {radius:g} m")
    try:
        p.ogive_params().validate(size=p.mesh_size)
    except GeometryError as exc:
        msg = re.sub(r"^size\b", "mesh_size", str(exc))
        raise SceneError(f"projectile.{msg}") from exc
    if t.model == "rigid_wall":
        if p.model == "rigid":
            raise SceneError("projectile.model = 'rigid' cannot be used with target.model = "
                             "'rigid_wall': nothing would deform and nothing set a time step "
                             "(use 'elastic' or 'elastoplastic')")
        if scene.numerics.wall == "particles":
            raise SceneError("numerics.wall = 'particles' cannot be used with target.model = "
                             "'rigid_wall': wall particles need an SPH target (use 'penalty')")
        return
    min_radius = max(2.0 * p.diameter, 4.0 * t.dx)
    if t.radius != AUTO and t.radius < min_radius:
        raise SceneError(f"target.radius = {t.radius:g} is out of range: must be >= "
                         f"max(2 projectile.diameter, 4 target.dx) = {min_radius:g} m")
    if t.thickness != AUTO and t.thickness < 4.0 * t.dx:
        raise SceneError(f"target.thickness = {t.thickness:g} is out of range: must be >= "
                         f"4 target.dx = {4 * t.dx:g} m")
    for name, limit_name in (("core_radius", "radius"), ("core_depth", "thickness")):
        value, limit = getattr(t, name), getattr(t, limit_name)
        if value == AUTO:
            continue
        if value < t.dx:
            raise SceneError(f"target.{name} = {value:g} is out of range: must be >= target.dx "
                             f"= {t.dx:g} m")
        if limit != AUTO and value > limit * (1 + 1e-12):
            raise SceneError(f"target.{name} = {value:g} is out of range: must be <= "
                             f"target.{limit_name} = {limit:g} m")


# --------------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------------

def dumps_toml(data: Mapping[str, Any]) -> str:
    """TOML text of a dict of scalars and (nested) tables: ``tomli_w`` if installed, else
    :func:`_dumps_toml_small`."""
    try:
        import tomli_w
    except ImportError:
        return _dumps_toml_small(data)
    return tomli_w.dumps(dict(data))


def _toml_scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise SceneError(f"cannot write the non-finite number {value!r} to TOML")
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    raise SceneError(f"cannot write {value!r} to TOML")


def _dumps_toml_small(data: Mapping[str, Any], prefix: str = "") -> str:
    """A small TOML writer for scalars and nested tables (no arrays)."""
    lines = [f"{k} = {_toml_scalar(v)}" for k, v in data.items() if not isinstance(v, Mapping)]
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, value in data.items():
        if isinstance(value, Mapping):
            name = f"{prefix}{key}"
            text += f"\n[{name}]\n" + _dumps_toml_small(value, prefix=name + ".")
    return text
