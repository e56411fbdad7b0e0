"""The named suites are data files (nh_envs/bench/suite_data/); their rows are pinned."""

from __future__ import annotations

import hashlib
import json

import pytest

from nh_envs.bench import suites
from nh_envs.bench.suites import SUITE_DIR, get_suite, load_suite, suite_names

# sha256 of the canonical JSON of every row (to_dict, sorted keys), computed from the Python
# literals the default and smoke suites were before they became data files: a changed name,
# kwarg, seed, group or description changes it (and the leaderboard's rows with it)
PINNED = {
    "default": (41, "61be7d85deeb9bd0ea0e66e72d47cf77998523aaa313a290281bab38f147ae0f"),
    "smoke": (4, "c703b97c4d2397860061dd8efa1c01a5c3bd798aa74628c83fa5ede6643faeb7"),
}


def _digest(rows):
    text = json.dumps(
        [sc.to_dict() for sc in rows],
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=False,
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize("name", sorted(PINNED))
def test_shipped_suite_rows_are_pinned(name):
    rows = get_suite(name)
    assert (len(rows), _digest(rows)) == PINNED[name]


def test_every_suite_file_is_a_named_suite_and_round_trips(tmp_path):
    files = sorted(p for p in SUITE_DIR.iterdir() if p.suffix in (".json", ".yaml", ".yml"))
    assert {p.stem for p in files} | {"dev"} == set(suite_names()) >= set(PINNED)  # dev: default
    for p in files:
        rows = [sc.to_dict() for sc in load_suite(p)]
        again = tmp_path / f"{p.stem}.json"
        again.write_text(json.dumps(rows), encoding="utf-8")
        assert [sc.to_dict() for sc in load_suite(again)] == rows
        if p.suffix == ".json":  # the file holds exactly the rows, every field written out
            assert json.loads(p.read_text(encoding="utf-8"))["scenarios"] == rows


def test_a_data_file_adds_a_named_suite(tmp_path):
    (tmp_path / "mine.json").write_text(
        json.dumps({"scenarios": [{"name": "a", "env_id": "nh_envs/Tracking-v0"}]})
    )
    (tmp_path / "notes.txt").write_text("not a suite")
    named = suites._named_suites(tmp_path)
    assert sorted(named) == ["mine"]
    (sc,) = named["mine"]()
    assert sc.name == "a" and sc.seeds == (1000, 1001, 1002)
    (tmp_path / "mine.yaml").write_text("- {name: b, env_id: nh_envs/Tracking-v0}\n")
    with pytest.raises(RuntimeError, match="two files define the suite 'mine'"):
        suites._named_suites(tmp_path)


def test_pymunk_rows_are_the_default_suites_pymunk_group():
    rows = get_suite("default")
    assert [sc.name for sc in suites.PYMUNK_SCENARIOS] == [
        sc.name for sc in rows if sc.group == "pymunk"
    ]
    rigid = {sc.name: sc for sc in rows}
    twins = [sc for sc in suites.PYMUNK_SCENARIOS if sc.name.startswith("pymunk_")]
    assert len(twins) == 5
    for sc in twins:  # a rigid row on the pymunk plant: the same kwargs and seeds
        twin = rigid[sc.name.removeprefix("pymunk_")]
        assert sc.env_kwargs == {**twin.env_kwargs, "plant": "pymunk"}
        assert sc.seeds == twin.seeds and sc.env_id == twin.env_id
