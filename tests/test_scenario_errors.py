"""Bad scenarios get one clear line naming the offending item, and the CLI exits 2."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import yaml
from click.testing import CliRunner

from encircle.cli import cli
from encircle.errors import InputError
from encircle.world import load_scenario, scenario_from_dict

GOOD = {
    "name": "my-forest",
    "dt": 0.1,
    "max_time": 120.0,
    "capture_radius": 1.0,
    "world": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 20},
    "escape": {"xmin": 0.1, "ymin": 0.1, "xmax": 19.9, "ymax": 19.9},
    "pursuers": {
        "radius": 0.15,
        "max_speed": 1.0,
        "positions": [[10.5, 11.0], [13.0, 14.2], [14.1, 10.3], [11.2, 14.0]],
    },
    "evader": {"radius": 0.15, "max_speed": 0.9, "position": [12.5, 12.0]},
    "obstacles": [[[3, 3], [4, 3], [4, 4], [3, 4]]],
}


def edit(path: str, value):
    d = copy.deepcopy(GOOD)
    keys = path.split(".")
    node = d
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    last = keys[-1]
    if value is DELETE:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return d


DELETE = object()

CASES = [
    # (change, expected text in the message)
    (("colour", "red"), r"colour: unknown key"),
    (("pursuers.speed", 1.0), r"pursuers.speed: unknown key; did you mean 'max_speed'"),
    (("dt", DELETE), r"dt: missing required key"),
    (("evader.position", DELETE), r"evader.position: missing required key"),
    (("dt", "fast"), r"dt: expected a number, got 'fast'"),
    (("max_time", float("nan")), r"max_time: must be finite"),
    (("capture_radius", float("inf")), r"capture_radius: must be finite"),
    (("dt", 0), r"dt: must be positive"),
    (("max_time", -5), r"max_time: must be positive"),
    (("pursuers.radius", 0), r"pursuers.radius: must be positive"),
    (("pursuers.radius", [0.15, 0.15, -0.1, 0.15]), r"pursuers.radius\[2\]: must be positive"),
    (("evader.radius", -1), r"evader.radius: must be positive"),
    (("pursuers.max_speed", 0), r"pursuers.max_speed: must be positive"),
    (("evader.max_speed", True), r"evader.max_speed: expected a number"),
    (("pursuers.positions", []), r"pursuers.positions: needs at least one pursuer"),
    (("pursuers.positions.2", [14.1]), r"pursuers.positions\[2\]: expected \[x, y\]"),
    (("pursuers.positions.1", [13.0, "a"]), r"pursuers.positions\[1\]\[1\]: expected a number"),
    (("obstacles", [[[3, 3], [5, 3], [4, 3.5], [5, 5], [3, 5]]]), r"obstacles\[0\]: not convex"),
    (("obstacles", [[[3, 3], [4, 4], [4, 3], [3, 4]]]), r"obstacles\[0\]: self-intersecting"),
    (("obstacles", [[[3, 3], [4, 3], [5, 3]]]), r"obstacles\[0\]: degenerate \(zero area\)"),
    (("obstacles", [[[3, 3], [4, 3]]]), r"obstacles\[0\]: needs at least 3 distinct vertices"),
    (
        ("obstacles", [[[3, 3], [4, 3], [4, 4]], [[10, 10.5], [11, 10.5], [11, 11.5], [10, 11.5]]]),
        r"pursuers.positions\[0\]: inside obstacles\[1\]",
    ),
    (
        ("obstacles", [[[10.6, 11.0], [11.5, 11.0], [11.5, 12.0]]]),
        r"pursuers.positions\[0\]: 0.1 m from \(radius 0.15\) obstacles\[0\]",
    ),
    (("obstacles", [[[12.4, 11.5], [12.6, 11.5], [12.6, 11.9]]]), r"evader.position: .* obstacles\[0\]"),
    (("pursuers.positions.1", [10.7, 11.0]), r"pursuers.positions\[0\] and \[1\]: overlap"),
    (("evader.position", [11.3, 11.4]), r"pursuers.positions\[0\]: already within capture range"),
    (("evader.position", [25.0, 12.0]), r"evader.position: .* outside the world box"),
    (("world.xmax", -1), r"world: xmin \(0.0\) must be below xmax"),
    (("dynamics", "quadrotor"), r"dynamics: unknown model 'quadrotor'"),
    # a step or an uncertainty too large for the scene (world 20 m: L/2 = 10 m, r_max 0.15 m)
    (("dt", 1.0e308), r"dt: 1e\+308 s lets the pursuers .* move 1e\+308 m in one step, not less than .* 20 m"),
    (("dt", 25.0), r"dt: 25 s lets the pursuers"),
    (("evader.max_speed", 300.0), r"dt: 0.1 s lets the evader \(evader.max_speed 300 m/s\) move 30 m"),
    (("dt", 20.0), r"dt: 20 s lets the pursuers .* move 20 m in one step"),
    (("max_time", 0.05), r"dt: 0.1 s is longer than max_time 0.05 s \(a trial of no step\)"),
    (("uncertainty", {"position_noise": 1e300}), r"uncertainty.position_noise: 1e\+300 m is too large for the scene"),
    (("uncertainty", {"noise_bound": 9.85}), r"uncertainty.noise_bound: 9.85 m is too large .* \(10 m\)"),
    (("uncertainty", {"error_bound": 12.0}), r"uncertainty.error_bound: 12 m is too large"),
    (("uncertainty", {"actuation_noise": 50.0}), r"uncertainty.actuation_noise: 50 m"),
    (("uncertainty", {"actuation_bound": 1e6}), r"uncertainty.actuation_bound: 1e\+06 m"),
]


def test_lengths_just_inside_the_scale_rule_load():
    sc = scenario_from_dict(edit("uncertainty", {"position_noise": 0.5, "noise_bound": 9.8, "error_bound": 9.8}))
    assert sc.uncertainty is not None and sc.uncertainty.noise_bound == 9.8
    assert scenario_from_dict(edit("dt", 10.0)).max_steps == 12  # 1 m/s × 10 s < 20 m


def test_good_scenario_loads_and_round_trips():
    sc = scenario_from_dict(GOOD)
    assert sc.pursuers.size == 4 and len(sc.obstacles) == 1
    again = scenario_from_dict(sc.to_dict())
    assert again.to_dict() == sc.to_dict()


def test_clockwise_obstacles_are_normalised():
    d = edit("obstacles", [[[3, 3], [3, 4], [4, 4], [4, 3]]])
    sc = scenario_from_dict(d)
    o = sc.obstacles[0]
    area2 = sum(o[i - 1][0] * o[i][1] - o[i][0] * o[i - 1][1] for i in range(len(o)))
    assert area2 > 0


@pytest.mark.parametrize("change, message", CASES, ids=[c[0][0] + "-" + str(i) for i, c in enumerate(CASES)])
def test_bad_item_is_named(change, message):
    with pytest.raises(InputError, match=message):
        scenario_from_dict(edit(*change))


@pytest.mark.parametrize("change, message", CASES[::4], ids=[c[0][0] for c in CASES[::4]])
def test_cli_exits_2_with_one_line(tmp_path, change, message):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(edit(*change)))
    result = CliRunner().invoke(cli, ["run", str(f)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: bad.yaml: ")
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "fgi5"], "unknown scenario 'fgi5'; did you mean 'fig5'?"),
        (["run", "--pursuers", "oa-ecbv"], "unknown pursuer strategy 'oa-ecbv'; did you mean 'oa-ecbvc'"),
        (["run", "--evader", "flee"], "unknown evader strategy 'flee'; did you mean 'flee-nearest'?"),
        (["run", "fig5", "--param", "obstacle=3"], "--param obstacle: unknown parameter; did you mean 'obstacles'?"),
        (["run", "fig5", "--param", "obstacles=-3"], "fig5.obstacles: expected a non-negative integer, got -3"),
        (["run", "--param", "shrink=fast"], "shrink: expected 'speed' or 'displacement'"),
        (["run", "--param", "shrink_gain=abc"], "oa-ecbvc.shrink_gain: expected a number, got 'abc'"),
        (["run", "nonexistent.yaml"], "nonexistent.yaml: no such file"),
        (["run", "--max-time", "-1"], "--max-time: must be positive"),
    ],
)
def test_cli_bad_names_and_params(args, message):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == f"error: {message}" or message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_unreadable_and_malformed_files(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("dt: [0.1\nmax_time: 3")
    with pytest.raises(InputError, match=r"broken\.yaml: malformed file"):
        load_scenario(bad)
    binary = tmp_path / "blob.yaml"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(InputError, match=r"blob\.yaml: cannot read"):
        load_scenario(binary)
    with pytest.raises(InputError, match="cannot read"):
        load_scenario(tmp_path)  # a directory
    listing = tmp_path / "list.yaml"
    listing.write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match="expected a mapping"):
        load_scenario(listing)


def test_real_process_prints_no_traceback(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(edit("pursuers.radius", 0)))
    proc = subprocess.run(
        [sys.executable, "-m", "encircle.cli", "run", str(f)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: bad.yaml: pursuers.radius: must be positive, got 0"
    assert proc.stdout == ""


def test_a_key_given_twice_is_an_error_naming_it(tmp_path):
    text = yaml.safe_dump(GOOD, sort_keys=False)
    twice = tmp_path / "twice.yaml"
    twice.write_text(text + "dt: 0.2\n")
    with pytest.raises(InputError, match=r"twice\.yaml: duplicate key 'dt' \(line \d+\)$"):
        load_scenario(twice)
    nested = tmp_path / "nested.yaml"
    nested.write_text(text.replace("  max_speed: 1.0\n", "  max_speed: 1.0\n  max_speed: 2.0\n", 1))
    with pytest.raises(InputError, match=r"duplicate key 'max_speed'"):
        load_scenario(nested)
    as_json = tmp_path / "twice.json"
    as_json.write_text('{"name": "a", "name": "b"}')
    with pytest.raises(InputError, match=r"twice\.json: duplicate key 'name'$"):
        load_scenario(as_json)
    res = CliRunner().invoke(cli, ["run", str(twice)])
    assert res.exit_code == 2 and res.stderr.strip().splitlines() == [
        f"error: {twice}: duplicate key 'dt' (line {len(text.splitlines()) + 1})"
    ]


def test_yaml_merge_keys_still_read():
    from encircle.strict_yaml import StrictLoader as _StrictLoader

    d = yaml.load("a: &x {p: 1, q: 2}\nb:\n  <<: *x\n  p: 3\n", Loader=_StrictLoader)
    assert d == {"a": {"p": 1, "q": 2}, "b": {"p": 3, "q": 2}}


def test_numbers_in_exponent_form_read_as_numbers(tmp_path):
    f = tmp_path / "exp.yaml"
    text = yaml.safe_dump(edit("dt", 0.1), sort_keys=False).replace("dt: 0.1", "dt: 1e-1")
    f.write_text(text.replace("max_time: 120.0", "max_time: 12E1").replace("capture_radius: 1.0", "capture_radius: 1."))
    sc = load_scenario(f)
    assert (sc.dt, sc.max_time, sc.capture_radius) == (0.1, 120.0, 1.0)
    from encircle.strict_yaml import StrictLoader as _StrictLoader

    values = yaml.load("[1e-3, 2E5, -1.5e3, 1, 0x10, 1e, e5, 1e-3x, name]", Loader=_StrictLoader)
    assert values == [0.001, 200000.0, -1500.0, 1, 16, "1e", "e5", "1e-3x", "name"]


def test_an_mpc_block_needs_triple_dynamics(tmp_path):
    with pytest.raises(InputError, match=r"^mpc: sets the triple integrator's planner, but the dynamics are 'single'"):
        scenario_from_dict(GOOD | {"mpc": {"horizon_steps": 12}})
    sc = scenario_from_dict(GOOD | {"dynamics": "triple", "mpc": {"horizon_steps": 12}})
    # Run with other dynamics, the recorded scenario drops the planner it did not use.
    import encircle

    r = encircle.simulate(sc, dynamics="single", max_time=0.5)
    assert r.trajectory.scenario.mpc is None
    assert scenario_from_dict(r.trajectory.scenario.to_dict()).dynamics == "single"


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "open", "--param", "pursuers=10000"], "open.pursuers: expected an integer from 1 to 32, got 10000"),
        (["run", "open", "--param", "pursuers=0"], "open.pursuers: expected an integer from 1 to 32, got 0"),
        (["run", "open", "--param", "pursuers=32"], "cannot place 32 pursuers of radius 0.15 m and the evader"),
        (["run", "fig5", "--param", "obstacles=200"], "fig5.obstacles: expected an integer from 0 to 64, got 200"),
        (["run", "forest", "--max-time", "1e300"], "max_time / dt: 1e+300 s at dt = 0.1 s is more than 1,000,000"),
        (["compare", "forest", "--max-time", "1e300", "--seeds", "0"], "max_time / dt: 1e+300 s"),
        (["run", "forest", "--max-time", "inf"], "--max-time: must be finite"),
    ],
)
def test_bounded_work_is_refused_before_any(args, message):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2, result.output
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr


def test_a_tiny_dt_is_refused_naming_the_steps(tmp_path):
    f = tmp_path / "tiny.yaml"
    f.write_text(yaml.safe_dump(edit("dt", 1e-12)))
    with pytest.raises(InputError, match=r"tiny\.yaml: max_time / dt: 120 s at dt = 1e-12 s is more than 1,000,000"):
        load_scenario(f)
