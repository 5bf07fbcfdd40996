"""Scenes: defaults, units, every bad-input case, round trip, copies, resolved() sizing."""

import dataclasses
import math

import pytest

from coupling import scene_toml
from coupling.errors import SceneError
from coupling.reference import forrestal_depth
from coupling.scene import (AUTO, DEFAULT_DX, MaterialSpec, Scene, builtin_scenes, load_scene,
                            loads_scene)


@pytest.fixture(scope="module")
def forrestal():
    return load_scene("forrestal")


def write(tmp_path, text, name="shot.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# --- loading ---------------------------------------------------------------------------------

def test_builtin_forrestal_is_the_papers_shot(forrestal):
    assert "forrestal" in builtin_scenes()
    p, t = forrestal.projectile, forrestal.target
    assert (p.length, p.diameter, p.crh, p.mass, p.model) == (0.0889, 0.0129, 3.0, 0.064, "rigid")
    assert (p.bore_diameter, p.bore_depth) == pytest.approx((6.35e-3, 50.8e-3))
    assert t.material == "song_cai_2003" and t.dx == DEFAULT_DX
    assert forrestal.impact.velocity == 670.0 and forrestal.name == "forrestal"


def test_empty_file_takes_all_defaults(tmp_path):
    scene = load_scene(write(tmp_path, ""))
    assert scene == Scene(name="shot")
    assert scene.numerics.cfl == 0.3 and scene.output.frames == 50
    assert scene.projectile.mass is None and scene.target.radius == AUTO


def test_units_in_the_file_are_converted(tmp_path):
    scene = load_scene(write(tmp_path, """
[projectile]
diameter = "12.9 mm"
mass = "64 g"
E = "200 GPa"
damping = "10 ns"
[target]
dx = "1.5 mm"
radius = "0.2 m"
[impact]
velocity = "1.126 km/s"
[numerics]
end_time = "2 ms"
"""))
    assert scene.projectile.diameter == pytest.approx(0.0129)
    assert scene.projectile.mass == pytest.approx(0.064)
    assert scene.projectile.damping == pytest.approx(1e-8)
    assert scene.target.dx == pytest.approx(1.5e-3) and scene.target.radius == 0.2
    assert scene.impact.velocity == pytest.approx(1126.0)
    assert scene.numerics.end_time == pytest.approx(2e-3)


@pytest.mark.parametrize("text, key, fragment", [
    ("[projectil]\nlength = 0.1\n", "[projectil]", "known sections are projectile, target"),
    ("[projectile]\nlenght = 0.1\n", "projectile.lenght", "length, diameter, crh"),
    ("[impact]\nvelocity = true\n", "impact.velocity", "not a number"),
    ("[impact]\nvelocity = -670.0\n", "impact.velocity", "> 0 and <= 5000 m/s"),
    ("[impact]\nvelocity = 6000.0\n", "impact.velocity", "> 0 and <= 5000 m/s"),
    ("[target]\ndx = 0.007\n", "target.dx", "<= the projectile radius"),
    ("[target]\ndx = \"7 mm\"\n", "target.dx", "<= the projectile radius"),
    ("[target.material]\nkind = \"hjc\"\nfc = \"14 MPA\"\n", "target.material.fc",
     "did you mean 'MPa'"),
    ("[target.material]\nkind = \"hjc\"\nfc = \"14 mm\"\n", "target.material.fc",
     "a stress takes one of"),
    ("[target]\nmaterial = \"granite\"\n", "target.material", "song_cai_2003"),
    ("[target]\ngrading = 5\n", "target.grading", ">= 1 and <= 4"),
    ("[target]\ngrading = 0\n", "target.grading", ">= 1 and <= 4"),
    ("[target]\ngrading = \"some\"\n", "target.grading", "not an integer"),
    ("[target]\ngrading_band = 0\n", "target.grading_band", ">= 1 and <= 256"),
    ("[target]\ngrading_band = 8.5\n", "target.grading_band", "not an integer"),
    ("[target]\nouter = \"fixed\"\n", "target.outer", "'free', 'confined'"),
    ("[projectile]\nmodel = \"plastic\"\n", "projectile.model", "'rigid', 'elastic'"),
    ("[projectile]\nbore_depth = 0.08\n", "projectile.bore_depth", "nose length"),
    ("[projectile]\nnu = 0.5\n", "projectile.nu", ">= 0 and < 0.5"),
    ("[projectile]\nmesh_order = 3\n", "projectile.mesh_order", ">= 1 and <= 2"),
    ("[projectile]\ndamping = -1e-8\n", "projectile.damping", ">= 0 and <= 0.001 s"),
    ("[projectile]\nnose = \"parabolic\"\n", "projectile.nose", "'tangent', 'secant', 'conical'"),
    ("[projectile]\nnose = \"conical\"\n", "projectile.half_angle", "> 0 and < pi/2 rad"),
    ("[projectile]\nnose = \"conical\"\nhalf_angle = \"90 deg\"\n", "projectile.half_angle",
     ">= 0 and < 1.5708 rad"),
    ("[projectile]\nhalf_angle = \"20 mm\"\n", "projectile.half_angle", "takes one of: rad, deg"),
    ("[projectile]\nnose = \"secant\"\n", "projectile.ogive_length", "> 0 [m] for a secant"),
    ("[projectile]\nnose = \"secant\"\nogive_length = \"30 mm\"\n", "projectile.crh",
     ">= 5.65833 for a secant"),
    ("[projectile]\nnose = \"flat\"\nmeplat_radius = \"1 mm\"\n", "projectile.meplat_radius",
     "must be 0 for a flat nose"),
    ("[projectile]\nnose = \"conical\"\nhalf_angle = \"3 deg\"\n", "projectile.length",
     "> the nose length"),
    ("[numerics]\ncfl = 0.9\n", "numerics.cfl", "> 0 and <= 0.8"),
    ("[numerics]\nfriction = -0.1\n", "numerics.friction", ">= 0"),
    ("[numerics]\nthreads = 1.5\n", "numerics.threads", "not an integer"),
    ("[output]\nrender = \"yes\"\n", "output.render", "true or false"),
    ("[output]\nframes = -1\n", "output.frames", ">= 0"),
    ("[target]\nradius = 0.01\n", "target.radius", ">= max(2 projectile.diameter"),
    ("[target]\nradius = 0.1\ncore_radius = 0.2\n", "target.core_radius", "<= target.radius"),
    ("[target]\nthickness = 0.005\n", "target.thickness", ">= 4 target.dx"),
    ("impact = 3\n", "[impact]", "must be a table"),
    ("[impact\nvelocity = 1\n", "invalid TOML", ""),
])
def test_bad_input_names_the_key(tmp_path, text, key, fragment):
    path = write(tmp_path, text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert key in message and fragment in message, message
    assert "\n" not in message


def test_missing_scene_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="neither a scene file nor a built-in scene.*forrestal"):
        load_scene(tmp_path / "nope.toml")
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(tmp_path)


def test_inline_material_and_preset_overrides(tmp_path):
    scene = load_scene(write(tmp_path, """
[target.material]
preset = "song_cai_2003"
fc = "20 MPa"
"""))
    assert scene.target.material == MaterialSpec(preset="song_cai_2003", params=(("fc", 20e6),))
    rho, fc, _ = scene.target.density_and_strength()
    assert (rho, fc) == (2440.0, 20e6)
    vm = scene.with_values({"target.material": {"kind": "von_mises", "rho0": 2700.0,
                                                "E": "70 GPa", "nu": 0.33,
                                                "yield_stress": "300 MPa"}})
    assert vm.target.density_and_strength()[:2] == (2700.0, 300e6)


@pytest.mark.parametrize("values, nose", [
    ({"projectile.nose": "hemispherical"}, dict(nose="hemispherical")),
    ({"projectile.nose": "flat"}, dict(nose="flat")),
    ({"projectile.nose": "conical", "projectile.half_angle": "20 deg",
      "projectile.meplat_radius": "1 mm"},
     dict(nose="conical", half_angle=math.radians(20.0), meplat_radius=1e-3)),
    ({"projectile.nose": "secant", "projectile.crh": 6.0, "projectile.ogive_length": "25 mm"},
     dict(nose="secant", crh=6.0, ogive_length=0.025)),
])
def test_nose_shapes_pass_through_to_meshes(forrestal, values, nose):
    meshes = pytest.importorskip("meshes")
    p = forrestal.with_values(values).projectile
    want = dataclasses.replace(meshes.forrestal_1996(), **nose)
    assert p.ogive_params() == want
    assert p.nose_length() == meshes.nose_length(want)
    assert p.volume() == meshes.analytic_volume(want)


# --- round trip and copies -------------------------------------------------------------------

@pytest.mark.parametrize("overrides", [
    {}, {"target.material.fc": "20 MPa", "projectile.model": "elastic", "target.grading": "none"},
    {"target.radius": 0.3, "numerics.end_time": 1e-3, "output.render": False},
    {"projectile.nose": "conical", "projectile.half_angle": "20 deg"},
])
def test_round_trip_scene_toml_scene(forrestal, overrides):
    scene = forrestal.with_values(overrides)
    text = scene.to_toml()
    assert loads_scene(text, name="other") == scene          # name travels in the file
    assert loads_scene(scene_toml._dumps_toml_small(scene.to_dict())) == scene   # own writer


def test_round_trip_of_the_resolved_scene(forrestal):
    resolved = forrestal.resolved()
    assert loads_scene(resolved.to_toml()) == resolved
    assert resolved.is_resolved() and not forrestal.is_resolved()


def test_with_copies_validate_and_leave_the_original(forrestal):
    fast = forrestal.with_velocity(1126.0).with_dx("1 mm").with_projectile_model("elastic")
    assert (fast.impact.velocity, fast.target.dx, fast.projectile.model) == (1126.0, 1e-3,
                                                                             "elastic")
    assert forrestal.impact.velocity == 670.0 and forrestal.projectile.model == "rigid"
    with pytest.raises(dataclasses.FrozenInstanceError):
        forrestal.impact.velocity = 1.0
    with pytest.raises(SceneError, match="impact.velocity = -1"):
        forrestal.with_velocity(-1.0)
    with pytest.raises(SceneError, match="known sections"):
        forrestal.with_values({"bogus.key": 1})
    with pytest.raises(SceneError, match="unknown key target.foo"):
        forrestal.with_values({"target.foo": 1})


# --- resolved() --------------------------------------------------------------------------------

def test_resolved_sizes_from_forrestal_depth(forrestal):
    run = forrestal.resolved()
    p, t = forrestal.projectile, run.target
    depth = forrestal_depth(670.0, 0.064, 0.0129, 3.0, 2440.0, 14e6)
    ln = 0.0129 * math.sqrt(3.0 - 0.25)
    assert t.thickness == pytest.approx(max(1.6 * depth + 2 * ln, 0.1), rel=1e-9)
    assert t.radius == pytest.approx(max(30 * p.diameter, 2 * depth), rel=1e-9)
    assert t.core_radius == pytest.approx(12 * p.diameter)
    assert t.core_depth == pytest.approx(1.3 * depth + ln, rel=1e-9)
    assert t.grading == 1 + math.floor(math.log2(t.radius / t.core_radius))     # = 3 levels
    assert t.grading == 3
    assert forrestal.with_values({"target.grading": "none"}).target.grading == 1
    assert run.numerics.end_time == pytest.approx(5 * depth / 670.0 + 2e-4, rel=1e-9)


def test_friction_regularisation_is_a_scene_key(forrestal):
    # "auto": a thousandth of the striking velocity, at least 1 mm/s, written to scene.toml
    assert forrestal.numerics.friction_v_reg == "auto"
    assert forrestal.resolved().numerics.friction_v_reg == max(1e-3 * 670.0, 1e-3)
    assert forrestal.with_velocity(0.5).resolved().numerics.friction_v_reg == 1e-3
    assert "friction_v_reg = 0.67" in forrestal.resolved().to_toml()
    explicit = forrestal.with_values({"numerics.friction_v_reg": "2 m/s"}).resolved()
    assert explicit.numerics.friction_v_reg == 2.0
    with pytest.raises(SceneError, match="numerics.friction_v_reg = 0"):
        forrestal.with_values({"numerics.friction_v_reg": 0})


def test_resolved_target_grows_with_velocity(forrestal):
    slow = forrestal.with_velocity(371.0).resolved().target
    fast = forrestal.with_velocity(1126.0).resolved().target
    assert slow.thickness < fast.thickness and slow.radius <= fast.radius
    assert slow.thickness == pytest.approx(1.6 * 0.1281 + 2 * 0.0214, rel=0.01)
    assert fast.thickness == pytest.approx(1.6 * 0.7548 + 2 * 0.0214, rel=0.01)
    assert slow.radius == pytest.approx(30 * 0.0129)         # 30 d wins at low speed
    assert fast.radius == pytest.approx(2 * 0.7548, rel=0.01)   # 2 P at high speed


def test_resolved_keeps_explicit_values_and_mass_from_density(forrestal):
    scene = forrestal.with_values({"target.thickness": 0.4, "target.grading": 1,
                                   "numerics.end_time": "1 ms"})
    run = scene.resolved()
    assert (run.target.thickness, run.target.grading, run.numerics.end_time) == (0.4, 1, 1e-3)
    assert run.target.core_depth <= 0.4
    no_mass = dataclasses.replace(
        forrestal, projectile=dataclasses.replace(forrestal.projectile, mass=None))
    # 7850 kg/m^3 times the analytic volume: about 0.0686 kg (docs/physics.md section 1)
    assert no_mass.projectile.effective_mass() == pytest.approx(0.0686, rel=5e-3)
    assert no_mass.reference_depth() > forrestal.reference_depth()


@pytest.mark.parametrize("velocity", [371.0, 1126.0])
def test_resolved_target_is_a_valid_sph_lattice(forrestal, velocity):
    lattice = pytest.importorskip("sph.lattice")
    t = forrestal.with_velocity(velocity).resolved().target
    lat = lattice.graded(t.radius, t.thickness, t.dx, t.core_radius, t.core_depth,
                         levels=t.grading)
    fine = lat.dx == t.dx
    assert lat.x[fine, 0].max() >= t.core_radius - t.dx          # the fine core reaches 12 d
    scene = forrestal.with_velocity(velocity)
    path = scene.reference_depth() + scene.projectile.nose_length()
    assert lat.x[fine, 1].max() >= path                         # and past the nose's path
    assert lat.dx.max() == pytest.approx(t.dx * 2 ** (t.grading - 1), rel=0.05)   # last level fits


def test_grading_band_reaches_the_lattice(forrestal):
    """target.grading_band is the band of sph.lattice.graded in the run (default 8, the
    published runs' lattice); a narrower band gives fewer particles."""
    from coupling.simulation import Simulation
    from sph import lattice

    small = {"target.radius": 0.06, "target.thickness": 0.05, "target.dx": 0.003,
             "target.core_radius": 0.01, "target.core_depth": 0.02, "target.grading": 3}
    counts = {}
    for band in (8, 2):
        scene = forrestal.with_values({**small, "target.grading_band": band})
        t = scene.resolved().target
        lat = lattice.graded(t.radius, t.thickness, t.dx, t.core_radius, t.core_depth,
                             levels=t.grading, band=band)
        counts[band] = Simulation(scene).target.state.x.shape[0]
        assert counts[band] == len(lat.x)
    assert counts[8] > counts[2]
    assert forrestal.target.grading_band == 8


def test_resolved_is_idempotent_and_warns_for_coarse_dx(forrestal, caplog):
    run = forrestal.resolved()
    assert run.resolved() == run
    with caplog.at_level("WARNING", logger="coupling.scene"):
        forrestal.with_dx("3 mm").resolved()                   # 2.15 particles per radius
    assert "fewer than 3 particles across the projectile radius" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="coupling.scene"):
        coarse = forrestal.with_dx("4 mm").resolved()          # 1.6 spacings per radius
    assert coarse.numerics.wall == "penalty"
    assert "no wall particles, the penalty contact alone" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="coupling.scene"):
        forrestal.with_dx("2 mm").resolved()
    assert caplog.text == ""
    # wall particles on a projectile mesh (1 mm by default) coarser than the spacing
    with caplog.at_level("WARNING", logger="coupling.scene"):
        forrestal.with_dx("0.75 mm").resolved()
    assert "projectile.mesh_size = 0.001 m is coarser than target.dx = 0.00075 m" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="coupling.scene"):
        forrestal.with_dx("0.75 mm").with_values({"projectile.mesh_size": 0.0005}).resolved()
        forrestal.with_dx("1 mm").resolved()                   # mesh = dx: no warning
    assert caplog.text == ""
