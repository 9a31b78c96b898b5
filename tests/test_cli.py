"""The command line as a user meets it: results on good input, one clear message on bad input."""
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT
from grillage_lib.assembly import assemble
from grillage_lib.cli import main
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.modal import solve_modes

BEAM = ROOT / "tests" / "data" / "beam_explicit.toml"
I287 = ROOT / "data" / "bridges" / "i287_span_092ft.toml"
HS20 = ROOT / "data" / "vehicles" / "hs20.toml"

GOOD_BRIDGE = BEAM.read_text()
GOOD_VEHICLE = HS20.read_text()


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_info_modes_static_json(capsys):
    code, out, _ = run_cli(capsys, "info", I287, "--json")
    info = json.loads(out)
    assert code == 0 and info["n_girders"] == 9
    assert info["span_in"] == pytest.approx(1104.5, abs=1e-6)      # thesis node table
    code, out, _ = run_cli(capsys, "modes", BEAM, "--n", "3", "--json")
    f = json.loads(out)["frequencies_hz"]
    EI, m, L = 29.43e9 * 2.9, 2303.0, 25.0
    assert f[0] == pytest.approx(np.pi / (2 * L**2) * np.sqrt(EI / m), rel=1e-3)
    # static: HS20 on the beam line with its centre on the girder, midspan deflection vs statics
    code, out, _ = run_cli(capsys, "static", BEAM, "--vehicle", HS20, "--front-axle-at",
                           "50 ft", "--lane-offset", "0 m", "--json")
    res = json.loads(out)
    assert code == 0
    x = 50 * 0.3048 - np.array([0, 14, 28]) * 0.3048
    P = np.array([8, 32, 32]) * 4448.2216152605
    a = x[(x > 0) & (x < L)]
    P = P[(x > 0) & (x < L)]
    b = L - a
    xm = L / 2
    w = sum(p * (bb * xm * (L**2 - bb**2 - xm**2) if xm <= aa else
                 aa * (L - xm) * (L**2 - aa**2 - (L - xm) ** 2)) / (6 * L * EI)
            for p, aa, bb in zip(P, a, b))
    assert res["midspan_deflection_in"][0] == pytest.approx(-w / 0.0254, rel=1e-9)


def test_simulate_writes_contract_columns(capsys, tmp_path):
    out_file = tmp_path / "run.csv"
    code, out, _ = run_cli(capsys, "simulate", BEAM, "--vehicle", ROOT / "data" / "vehicles" /
                           "hs20_sprung.toml", "--speed", "60 mph", "--lane-offset", "0 m",
                           "--out", out_file, "--json", "--free-vibration", "0.2")
    res = json.loads(out)
    assert code == 0
    for key in ("max_abs_deflection_in", "max_abs_accel_in_s2", "steps", "dt_s", "wall_s"):
        assert key in res
    df = pd.read_csv(out_file)
    for col in ("time_s", "front_axle_x_in", "w_mid_g1_in", "a_mid_g1_in_s2", "strain_mid_g1_ue",
                "body1_z_in", "body1_a_in_s2", "wheel1_force_kip", "wheel6_force_kip"):
        assert col in df.columns, col
    assert len(df) == res["steps"] + 1
    # t = 0 when the first axle crosses the first bearing line (default 100 in approach)
    i0 = np.argmin(np.abs(df["time_s"].to_numpy()))
    assert df["front_axle_x_in"].iloc[i0] == pytest.approx(0.0, abs=1e-6)
    step_in = 60 * 0.44704 * 1e-3 / 0.0254               # distance of one 1 ms step at 60 mph
    assert -100.0 - step_in <= df["front_axle_x_in"].iloc[0] <= -100.0
    # the static wheel loads sum to the vehicle's weight at the start (static equilibrium)
    wheels = [c for c in df.columns if c.startswith("wheel")]
    assert df[wheels].iloc[0].sum() == pytest.approx(72.0, rel=1e-3)


def test_console_script_and_module_agree():
    exe = Path(sys.executable).with_name("grillage")
    a = subprocess.run([str(exe), "info", str(BEAM), "--json"], capture_output=True, text=True)
    b = subprocess.run([sys.executable, "-m", "grillage_lib", "info", str(BEAM), "--json"],
                       capture_output=True, text=True)
    assert a.returncode == 0 and b.returncode == 0
    assert json.loads(a.stdout) == json.loads(b.stdout)


def _edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


BAD_BRIDGES = {
    # name: (file text, the field the message must name)
    "bare_span": (_edit(GOOD_BRIDGE, 'span = "25 m"', "span = 25"), "bridge.span"),
    "wrong_unit_span": (_edit(GOOD_BRIDGE, 'span = "25 m"', 'span = "25 kg"'), "bridge.span"),
    "unknown_unit": (_edit(GOOD_BRIDGE, 'span = "25 m"', 'span = "25 furlongz"'), "bridge.span"),
    "negative_span": (_edit(GOOD_BRIDGE, 'span = "25 m"', 'span = "-25 m"'), "bridge.span"),
    "zero_I": (_edit(GOOD_BRIDGE, 'I = "2.9 m^4"', 'I = "0 m^4"'), "girders[0].I"),
    "I_as_length": (_edit(GOOD_BRIDGE, 'I = "2.9 m^4"', 'I = "2.9 m"'), "girders[0].I"),
    "E_bare": (_edit(GOOD_BRIDGE, 'E = "29.43 GPa"', "E = 29.43e9"), "girders[0].E"),
    "mass_wrong_family": (_edit(GOOD_BRIDGE, 'mass = "2303 kg/m"', 'mass = "2303 kg"'),
                          "girders[0].mass"),
    "negative_mass": (_edit(GOOD_BRIDGE, 'mass = "2303 kg/m"', 'mass = "-2303 kg/m"'),
                      "girders[0].mass"),
    "missing_span": (_edit(GOOD_BRIDGE, 'span = "25 m"\n', ""), "bridge.span"),
    "missing_J": (_edit(GOOD_BRIDGE, 'J = "0.05 m^4"\n', ""), "girders[0].J"),
    "misspelt_key": (_edit(GOOD_BRIDGE, 'mass = "2303 kg/m"', 'mas = "2303 kg/m"'),
                     "girders[0].mas"),
    "unknown_table": (GOOD_BRIDGE + '\n[mesh2]\nn = 3\n', "mesh2"),
    "n_long_text": (_edit(GOOD_BRIDGE, "n_long = 28", 'n_long = "28"'), "mesh.n_long"),
    "n_long_one": (_edit(GOOD_BRIDGE, "n_long = 28", "n_long = 1"), "mesh.n_long"),
    "damping_over_100": (_edit(GOOD_BRIDGE, 'ratio = "2 %"', 'ratio = "120 %"'), "damping.ratio"),
    "damping_model": (_edit(GOOD_BRIDGE, 'model = "rayleigh"', 'model = "viscous"'),
                      "damping.model"),
    "rayleigh_one_mode": (_edit(GOOD_BRIDGE, "modes = [1, 2]", "modes = [1]"), "damping.modes"),
    "skew_bare": (_edit(GOOD_BRIDGE, 'span = "25 m"', 'span = "25 m"\nskew = "30"'),
                  "bridge.skew"),
    "duplicate_girder_y": (GOOD_BRIDGE.replace("[mesh]", '''[[girders]]
name = "G2"
y = "0 m"
E = "29.43 GPa"
I = "2.9 m^4"
G = "11.3 GPa"
J = "0.05 m^4"
mass = "2303 kg/m"

[transverse]
E = "25 GPa"
thickness = "0.2 m"

[mesh]'''), "girders[1].y"),
    "two_girders_no_slab": (GOOD_BRIDGE.replace("[mesh]", '''[[girders]]
name = "G2"
y = "2 m"
E = "29.43 GPa"
I = "2.9 m^4"
G = "11.3 GPa"
J = "0.05 m^4"
mass = "2303 kg/m"

[mesh]'''), "transverse"),
    "not_toml": ("[bridge\nspan = = 3", "(file)"),
    "empty": ("", "(file)"),
    "x_nodes_unsorted": (_edit(GOOD_BRIDGE, "n_long = 28",
                               'x_nodes = ["0 m", "10 m", "5 m", "25 m"]'), "mesh.x_nodes"),
    "x_nodes_short": (_edit(GOOD_BRIDGE, "n_long = 28", 'x_nodes = ["0 m", "10 m", "20 m"]'),
                      "mesh.x_nodes"),
}

BAD_VEHICLES = {
    "bare_load": (_edit(GOOD_VEHICLE, 'load = "8 kip"', "load = 8"), "load"),
    "load_as_length": (_edit(GOOD_VEHICLE, 'load = "8 kip"', 'load = "8 ft"'), "load"),
    "unknown_model": (_edit(GOOD_VEHICLE, 'model = "moving_force"', 'model = "hovercraft"'),
                      "model"),
    "negative_gauge": (_edit(GOOD_VEHICLE, 'gauge = "6 ft"', 'gauge = "-6 ft"'), "gauge"),
    "misspelt_axle_key": (_edit(GOOD_VEHICLE, 'load = "8 kip"', 'lod = "8 kip"'), "lod"),
    "no_axles": ('[vehicle]\nname = "x"\nmodel = "moving_force"\n', "axles"),
    "not_toml_vehicle": ("[[axles]\nx=", "(file)"),
}


def _check_bad(capsys, tmp_path, argv_of, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out_file = tmp_path / "out.py"
    code, out, err = run_cli(capsys, *argv_of(path, out_file))
    assert code != 0
    assert "Traceback" not in err and "Traceback" not in out
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1, err
    assert field in lines[0], (field, lines[0])
    assert str(path) in lines[0]
    assert not out_file.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]   # no temp left


@pytest.mark.parametrize("name", sorted(BAD_BRIDGES))
def test_malformed_bridge_gives_one_clear_message(capsys, tmp_path, name):
    text, field = BAD_BRIDGES[name]
    _check_bad(capsys, tmp_path, lambda p, o: ["export-opensees", p, "--out", o], text, field)


@pytest.mark.parametrize("name", sorted(BAD_VEHICLES))
def test_malformed_vehicle_gives_one_clear_message(capsys, tmp_path, name):
    text, field = BAD_VEHICLES[name]
    _check_bad(capsys, tmp_path, lambda p, o: ["simulate", BEAM, "--vehicle", p, "--speed",
                                               "60 mph", "--out", o], text, field)


def test_bad_command_line_values(capsys, tmp_path):
    out_file = tmp_path / "o.csv"
    for argv, field in (
        (["simulate", BEAM, "--vehicle", HS20, "--speed", "60", "--out", out_file], "--speed"),
        (["simulate", BEAM, "--vehicle", HS20, "--speed", "60 mph", "--roughness", "Z",
          "--out", out_file], "--roughness"),
        (["static", BEAM, "--vehicle", HS20, "--front-axle-at", "50"], "--front-axle-at"),
        (["static", I287, "--vehicle", HS20, "--front-axle-at", "50 ft", "--lane-offset",
          "-30 ft"], "--lane-offset"),
    ):
        code, out, err = run_cli(capsys, *argv)
        assert code != 0 and field in err and "Traceback" not in err
        assert not out_file.exists()


def test_debug_shows_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_BRIDGES["bare_span"][0])
    r = subprocess.run([sys.executable, "-m", "grillage_lib", "info", str(path), "--debug"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" in r.stderr


def test_downstand_form_on_the_command_line(tmp_path, capsys):
    # grillage info and modes on a downstand file: the form and its supports are reported, and
    # the first frequency is the assembled model's (to 1e-7: six modes against one from the
    # dense solver, on a matrix that holds the bearing's stiff spring)
    path = tmp_path / "b.toml"
    path.write_text('''[bridge]
name = "t"
span = "60 ft"
[deck]
thickness = "8 in"
density = "150 lb/ft^3"
fc = "4 ksi"
overhang_left = "3 ft"
overhang_right = "3 ft"
[girder_layout]
spacings = ["8 ft", "8 ft"]
[[girder_lines]]
section = "W33X130"
[[girder_lines]]
section = "W33X130"
[[girder_lines]]
section = "W33X130"
[mesh]
n_long = 12
form = "downstand"
''')
    _, text, _ = run_cli(capsys, "info", path, "--json")
    out = json.loads(text)
    assert out["form"] == "downstand" and "neutral axis" in out["supports"]
    _, text, _ = run_cli(capsys, "modes", path, "--json")
    f = json.loads(text)["frequencies_hz"][0]
    model = assemble(bridge_from_dict(tomllib.loads(path.read_text())))
    assert f == pytest.approx(solve_modes(model, 1).frequencies_hz[0], rel=1e-7)
