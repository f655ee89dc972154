"""Refused scenarios raise broth.ScenarioError with the file, line, column,
key and allowed values the command line reports; bad arguments raise clear
Python errors."""

from __future__ import annotations

from pathlib import Path

import pytest

import broth

INVALID = sorted(Path(__file__).resolve().parents[2].joinpath("scenarios/invalid").glob("*.toml"))


def header(path: Path) -> tuple[str, int | None]:
    """The `# expect:` text and `# line:` of an invalid file's header."""
    expect, line = None, None
    for text in path.read_text().splitlines():
        if not text.startswith("#"):
            break
        if text.startswith("# expect:"):
            expect = text.removeprefix("# expect:").strip()
        elif text.startswith("# line:"):
            line = int(text.removeprefix("# line:").strip())
    assert expect is not None, f"{path.name}: no # expect: line"
    return expect, line


@pytest.mark.parametrize("path", INVALID, ids=[p.name for p in INVALID])
def test_every_invalid_file_is_refused_as_the_command_line_refuses_it(path, cli, in_repo):
    rel = path.relative_to(in_repo)
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.load(rel)
    e = caught.value
    p = cli("validate", rel, check=False)
    assert p.returncode == 2
    assert p.stderr == f"error: {e}\n"
    expect, line = header(path)
    found = [q for q in e.problems if expect in (f"{q.key}: {q.message}" if q.key else q.message)]
    assert found, f"no problem contains {expect!r}: {e}"
    assert found[0].file == str(rel)
    if line is not None:
        assert found[0].line == line
    assert isinstance(e, ValueError) and isinstance(e, broth.BrothError)
    assert [str(q) for q in e.problems] == str(e).splitlines()[: len(e.problems)]


def test_an_unknown_key_names_its_place_and_what_is_allowed(in_repo):
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.load("scenarios/invalid/unknown_key.toml")
    e = caught.value
    assert (e.file, e.line, e.column, e.key) == ("scenarios/invalid/unknown_key.toml", 5, 1, "world.robtos")
    assert e.problems[0].kind == "unknown_key"
    assert "robots" in e.allowed
    assert "did you mean `robots`?" in str(e)


def test_a_bad_override_is_in_the_file_set(cli):
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.default(set={"world.robtos": 3, "avoidance.selector": "nonsense", "learning.reward": "gold"})
    e = caught.value
    assert [q.file for q in e.problems] == ["--set"] * 3
    assert sorted(q.key for q in e.problems) == ["avoidance.selector", "learning.reward", "world.robtos"]
    [reward] = [q for q in e.problems if q.key == "learning.reward"]
    assert reward.kind == "out_of_range" and reward.got == '"gold"'
    assert reward.allowed == ("ei", "aei")
    p = cli(
        "validate", "scenarios/default.toml",
        "--set", "world.robtos=3", "--set", "avoidance.selector=nonsense", "--set", "learning.reward=gold",
        check=False,
    )
    # The file's name differs; the --set problems are the same lines.
    assert p.stderr.removeprefix("error: ").rstrip("\n") == str(e)


def test_a_value_of_the_wrong_type(cli):
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.default(set={"world.robots": "many"})
    q = caught.value.problems[0]
    assert (q.kind, q.key, q.file) == ("wrong_type", "world.robots", "--set")
    assert q.expected.startswith("an integer") and q.got == 'a string "many"'
    p = cli("validate", "scenarios/default.toml", "--set", "world.robots=many", check=False)
    assert p.stderr == f"error: {caught.value}\n"


def test_files_that_cannot_be_read_or_parsed(tmp_path):
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.load(tmp_path / "missing.toml")
    e = caught.value
    assert e.problems[0].kind == "io" and e.file == str(tmp_path / "missing.toml") and e.line is None
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nduration = = 3\n')
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.load(bad)
    e = caught.value
    assert e.problems[0].kind == "syntax" and e.line == 2 and e.key == ""
    with pytest.raises(broth.ScenarioError) as caught:
        broth.Scenario.from_toml("[world]\nrobots = -1\n", file="inline.toml")
    assert (caught.value.file, caught.value.line, caught.value.key) == ("inline.toml", 2, "world.robots")


def test_overrides_are_python_values_written_as_toml():
    s = broth.Scenario.default(
        set={
            "world.robots": 30,
            "duration": 100,
            "avoidance.actions": ["best_evade:0.02", "best_evade:2"],
            "avoidance.selector": "population_mix:0.3",
            "avoidance.groups": [{"robots": 6, "selector": "fixed:0"}],
            "sweep.world.robots": [10, 20],
        }
    )
    assert s.robots == 30 and s.duration == 100.0
    assert s.actions == ["best_evade:0.02", "best_evade:2.0"]
    assert s.sweep == {"world.robots": [10, 20]}
    one = broth.Scenario.default(set={"avoidance.actions": "original"})
    assert one.actions == ["original"]


def test_bad_set_arguments_raise_type_errors():
    with pytest.raises(TypeError, match="set must be a mapping"):
        broth.Scenario.default(set="world.robots=3")
    with pytest.raises(TypeError, match="keys are dotted scenario keys"):
        broth.Scenario.default(set={3: 4})
    with pytest.raises(TypeError, match=r"set\[\"duration\"\]: a value of type NoneType has no TOML form"):
        broth.Scenario.default(set={"duration": None})
    with pytest.raises(ValueError, match="does not fit a TOML integer"):
        broth.Scenario.default(set={"seed": 2**70})


def test_a_scenario_round_trips_through_toml_and_pickle(in_repo):
    import pickle

    s = broth.Scenario.load("scenarios/paper/fig7-population-mix.toml")
    assert broth.Scenario.from_toml(s.to_toml()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    assert s != broth.Scenario.default()
    assert s.with_values({"world.robots": 9})["world.robots"] == 9
    assert s.hash != s.with_values({"world.robots": 9}).hash
    assert s.run_id != s.with_values({"seed": 1}).run_id and s.hash == s.with_values({"seed": 1}).hash
    with pytest.raises(KeyError, match="world.robtos: not a parameter"):
        s["world.robtos"]
    assert s.to_dict()["world.robots"] == s["world.robots"]
