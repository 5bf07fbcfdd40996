"""The error a user of the SPH target can cause."""


class ParameterError(ValueError):
    """A parameter of the target, its material or its numerics is out of range.

    The message is one line naming the parameter, its value and the allowed range.
    """
