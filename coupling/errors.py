"""The errors a user of ``penetrate`` can cause, and the tuple the CLI catches.

Every package defines one ``ValueError`` subclass for user-caused errors, with a one-line
message naming the parameter, its value and the allowed range (docs/design.md). The CLI
catches exactly :data:`USER_ERRORS`, prints ``penetrate: error: <message>`` and exits 2;
anything else is a bug and may traceback.
"""

from __future__ import annotations

import importlib


class SceneError(ValueError):
    """A scene (TOML file, ``--set`` override, built-in name) is invalid.

    The message is one line naming the key (``section.key``), the value and the allowed range or
    the accepted values, e.g.
    ``impact.velocity = -5.0 is out of range: must be > 0 and <= 5000 m/s``.
    """


class OutputError(SceneError):
    """The output directory cannot be used (not writable, no free disk, corrupt checkpoint)."""


def _optional_error(module: str, name: str) -> tuple[type[BaseException], ...]:
    """``(module.name,)`` if that module defines that exception class, else ``()``."""
    try:
        cls = getattr(importlib.import_module(module), name)
    except Exception:  # noqa: BLE001 - a package that is not there (yet) is simply skipped
        return ()
    if isinstance(cls, type) and issubclass(cls, BaseException):
        return (cls,)
    return ()


def _user_errors() -> tuple[type[BaseException], ...]:
    found: list[type[BaseException]] = []
    for module, name in (
        ("meshes", "GeometryError"),
        ("meshes.errors", "GeometryError"),
        ("fem", "BodyError"),
        ("fem.errors", "BodyError"),
        ("sph.errors", "ParameterError"),
        ("sph", "ParameterError"),
    ):
        for cls in _optional_error(module, name):
            if cls not in found:
                found.append(cls)
    found += [SceneError, OutputError]
    return tuple(found)


#: The user-error classes of all packages (those defined so far), caught by the CLI.
USER_ERRORS: tuple[type[BaseException], ...] = _user_errors()
