"""The error a user of the projectile geometry can cause."""


class GeometryError(ValueError):
    """A projectile geometry parameter (or the element size) is out of range.

    The message is one line naming the parameter, its value and the allowed range, e.g.
    ``crh = 0.3 is out of range: the CRH must be >= 0.5``.
    """
