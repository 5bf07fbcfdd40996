"""The error a user can cause when building a body (see docs/design.md, "Errors")."""


class BodyError(ValueError):
    """A bad body parameter: the one-line message names the parameter, its value and the allowed range."""
