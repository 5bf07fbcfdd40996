"""Bad input raises BodyError (a ValueError) with one line naming the parameter."""

import numpy as np
import pytest

from fem import BodyError, make_body

from .conftest import cylinder


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"model": "plastic"}, "model"),
        ({"nu": 0.5}, "nu"),
        ({"nu": -1.0}, "nu"),
        ({"nu": 0.7}, "nu"),
        ({"nu": "abc"}, "nu"),
        ({"E": 0.0}, "E"),
        ({"E": -200e9}, "E"),
        ({"E": np.inf}, "E"),
        ({"density": 0.0}, "density"),
        ({"density": -7850.0}, "density"),
        ({"density": np.nan}, "density"),
        ({"mass": 0.0}, "mass"),
        ({"mass": -0.064}, "mass"),
        ({"damping": -1e-9}, "damping"),
    ],
)
@pytest.mark.parametrize("model", ["rigid", "elastic"])
def test_bad_parameter_names_itself(model, kwargs, name):
    kwargs = dict(kwargs)
    model = kwargs.pop("model", model)
    with pytest.raises(BodyError) as info:
        make_body(model, cylinder(nr=1, nz=2), **kwargs)
    message = str(info.value)
    assert message.startswith(f"{name} = "), message
    assert "\n" not in message
    assert isinstance(info.value, ValueError)


def test_mesh_with_negative_radius_is_rejected():
    mesh = cylinder(nr=1, nz=2)
    p = mesh.p.copy()
    p[0] -= 0.001
    with pytest.raises(BodyError, match="r_min"):
        make_body("rigid", type(mesh)(p, mesh.t))


def test_good_edge_values_are_accepted():
    mesh = cylinder(nr=1, nz=2)
    make_body("elastic", mesh, nu=0.499, E=1.0, density=1.0, mass=1e-6, damping=0.0)
    make_body("elastic", mesh, nu=-0.99)


def test_bad_checkpoint_is_rejected():
    body = make_body("elastic", cylinder(nr=1, nz=2))
    state = body.get_state()
    del state["v"]
    with pytest.raises(BodyError, match="'v'"):
        body.set_state(state)
    with pytest.raises(BodyError, match="'z'"):
        make_body("rigid", cylinder(nr=1, nz=2)).set_state({"z_ref": np.zeros(1)})
