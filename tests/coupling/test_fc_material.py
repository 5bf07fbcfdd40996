"""An HJC target given by fc and rho0 alone: scene file, --set, the resolved scene.toml, bad input,
and a short coupled run (the grout of the paper, fc = 14 MPa, rho0 = 2440 kg/m^3)."""

import dataclasses

import pytest

from coupling.cli import main, parse_set
from coupling.errors import SceneError
from coupling.scene import MaterialSpec, load_scene, loads_scene
from coupling.simulation import Simulation, run_scene
from coupling.units import UNITS
from sph import materials as sph_materials
from sph.concrete import hjc_from_fc
from sph.material_params import DIMENSIONS, MATERIALS

import coupling.simulation

GROUT = {"kind": "hjc", "fc": "14 MPa", "rho0": 2440}
INLINE = '[target]\nmaterial = {kind = "hjc", fc = "14 MPa", rho0 = 2440}\n'
TABLE = '[target.material]\nkind = "hjc"\nfc = "14 MPa"\nrho0 = "2.44 g/cm^3"\n'


def test_every_material_dimension_has_units_in_coupling():
    """sph fields carry a dimension name; coupling.units converts each, SI unit first."""
    for dim, si in DIMENSIONS.items():
        assert dim in UNITS and UNITS[dim].get(si) == 1.0, dim
    for cls in MATERIALS.values():
        for meta in cls.field_meta().values():
            assert meta["kind"] == "bool" or meta["dim"] in UNITS


@pytest.mark.parametrize("text", [INLINE, TABLE])
def test_scene_file_forms_give_the_derived_material(tmp_path, text):
    path = tmp_path / "grout.toml"
    path.write_text(text)
    scene = load_scene(path)
    assert scene.target.material.kind == "hjc" and scene.target.material.is_derived()
    assert scene.target.material_params() == hjc_from_fc(14e6, 2440.0)
    assert not scene.is_resolved()
    assert loads_scene(scene.to_toml(), name=scene.name) == scene   # written as given


def test_resolved_scene_writes_every_derived_constant():
    scene = load_scene("forrestal").with_values({"target.material": GROUT})
    run = scene.resolved()
    assert run.is_resolved()
    spec = run.target.material
    assert isinstance(spec, MaterialSpec) and not spec.is_derived()
    want = hjc_from_fc(14e6, 2440.0)
    assert dict(spec.params) == {f.name: getattr(want, f.name)
                                 for f in dataclasses.fields(want)}
    text = run.to_toml()
    assert "G = 8025317231.528401" in text and "mu_crush = 0.0005400617248673216" in text
    again = loads_scene(text, name=run.name)
    assert again == run and again.target.material_params() == want       # repeats exactly
    # the sizing used the material's fc and rho0
    assert run.target.density_and_strength()[:2] == (2440.0, 14e6)


def test_set_overrides_reach_the_material():
    key, value = parse_set('target.material={kind="hjc", fc="14 MPa", rho0=2440}')
    scene = load_scene("forrestal").with_values({key: value})
    assert scene.target.material_params() == hjc_from_fc(14e6, 2440.0)
    scene = scene.with_values({"target.material.fc": "20 MPa", "target.material.T": "2 MPa"})
    assert scene.target.material_params() == hjc_from_fc(20e6, 2440.0, T=2e6)
    assert scene.resolved().target.material_params() == hjc_from_fc(20e6, 2440.0, T=2e6)
    # a resolved scene holds explicit constants: overriding fc there changes fc alone
    run = load_scene("forrestal").with_values({key: value}).resolved()
    moved = run.with_values({"target.material.fc": "20 MPa"}).target.material_params()
    assert moved.fc == 20e6 and moved.G == hjc_from_fc(14e6, 2440.0).G


def test_cli_run_with_the_fc_only_material(monkeypatch, tmp_path):
    calls = []
    monkeypatch.setattr(coupling.simulation, "run_scene",
                        lambda scene, out_dir, **kw: calls.append(scene) or
                        {"status": "stopped", "penetration_depth_m": 0.3,
                         "reference_depth_m": 0.346, "wall_time_s": 1.0})
    code = main(["run", "forrestal", "--set",
                 'target.material={kind="hjc", fc="14 MPa", rho0=2440}', "--no-render",
                 "--out", str(tmp_path / "r"), "--no-progress"])
    assert code == 0
    (scene,) = calls
    assert scene.is_resolved() and scene.target.material_params() == hjc_from_fc(14e6, 2440.0)


@pytest.mark.parametrize("table, key, fragment", [
    ({"fc": "-5 MPa"}, "target.material.fc = '-5 MPa'",
     "must be >= 5e+06 and <= 1.5e+08 Pa (the range of the fc-only HJC rules"),
    ({"fc": "14 GPa"}, "target.material.fc = '14 GPa'", "<= 1.5e+08 Pa"),
    ({"fc": 0}, "target.material.fc = 0", ">= 5e+06"),
    ({"rho0": 3000}, "target.material.rho0 = 3000", "must be >= 1440 and <= 2560 kg/m^3"),
    ({"fc": "14 mm"}, "target.material.fc", "a stress takes one of"),
    ({"p_lock": "1 MPa"}, "target.material.p_lock = 1000000.0 is out of range: p_lock must be "
     "> p_crush", "p_crush = 4.66667e+06 from the rule p_crush = fc/3"),
    ({"rate0": "1 MPa"}, "target.material.rate0", "a strain_rate takes one of: 1/s"),
    ({"rho0": None}, "target.material", "HJCParams is missing rho0: give fc and rho0"),
])
def test_bad_input_is_one_line_naming_key_and_range(tmp_path, table, key, fragment):
    mat = {**GROUT, **table}
    mat = {k: v for k, v in mat.items() if v is not None}
    with pytest.raises(SceneError) as err:
        load_scene("forrestal").with_values({"target.material": mat})
    msg = str(err.value)
    assert key in msg and fragment in msg and "\n" not in msg, msg


def test_a_complete_table_keeps_the_wide_ranges():
    """A full HJC set (nothing derived) is not bound by the rules' fc range."""
    full = {**sph_materials.hjc_1993().to_dict(), "fc": "200 MPa"}
    scene = load_scene("forrestal").with_values({"target.material": full})
    assert not scene.target.material.is_derived() and scene.target.material_params().fc == 200e6
    with pytest.raises(SceneError, match=r"target.material.fc = '2 GPa' is out of range: must "
                                         r"be > 0 and <= 1e\+09 Pa"):
        load_scene("forrestal").with_values({"target.material": {**full, "fc": "2 GPa"}})


def test_short_coupled_run_with_the_grout_from_fc(tmp_path):
    """A few hundred steps at 4 mm into the fc-only grout: the target is that material, the run is
    sound (momentum, energy, contact), and its scene.toml repeats it."""
    sc = load_scene("forrestal").with_dx(0.004).with_values(
        {"target.material": GROUT, "numerics.end_time": 1.2e-4, "output.frames": 0,
         "output.render": False, "target.thickness": 0.15, "target.radius": 0.06,
         "target.grading": 1, "target.core_radius": 0.03, "target.core_depth": 0.1})
    sim = Simulation(sc)
    assert sim.target.material == hjc_from_fc(14e6, 2440.0)
    assert sim.scene.is_resolved()
    summary = run_scene(sc, tmp_path / "run", progress=False, render=False)
    assert summary["status"] == "end_time"
    assert summary["n_steps"] >= 200
    # Axial momentum is exchanged pair by pair; the energy error bound is test_simulation's
    assert summary["momentum_error"] < 1e-3 and summary["energy_error"] < 0.05
    assert summary["particles_inside_projectile"] == 0
    # 120 us at up to 670 m/s: the nose is in the target, not further than free flight
    assert 0.02 < summary["penetration_depth_m"] < 670.0 * 1.2e-4
    stored = load_scene(tmp_path / "run" / "scene.toml")
    assert stored.is_resolved() and stored.target.material_params() == sim.target.material
