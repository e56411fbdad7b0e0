"""nh_envs.readers: one reader of the YAML and JSON data files (configs, sweeps, suites)."""

from __future__ import annotations

import builtins
import json

import pytest

from nh_envs.readers import DataFileError, read_data, read_mapping


def test_reads_yaml_and_json(tmp_path):
    y = tmp_path / "a.yaml"
    y.write_text("a: 1\nb: [1.0e-4, x]\n", encoding="utf-8")
    assert read_mapping(y) == {"a": 1, "b": [1e-4, "x"]}
    j = tmp_path / "a.json"
    j.write_text(json.dumps({"ε": 0.1, "n": [1, 2]}), encoding="utf-8")
    assert read_mapping(str(j)) == {"ε": 0.1, "n": [1, 2]}
    (tmp_path / "l.yml").write_text("- 1\n- 2\n")
    assert read_data(tmp_path / "l.yml") == [1, 2]  # read_data takes any top level
    (tmp_path / "e.yaml").write_text("")
    assert read_mapping(tmp_path / "e.yaml") == {}  # an empty YAML file is an empty mapping


@pytest.mark.parametrize(
    ("name", "text", "error", "match"),
    [
        ("missing.yaml", None, FileNotFoundError, r"config '.*missing.yaml' does not exist"),
        ("a.txt", "a: 1", DataFileError, r"config '.*a.txt' must end in .json, .yaml or .yml"),
        ("bad.yaml", "a: [\n", DataFileError, r"config .*bad.yaml: invalid YAML \("),
        ("bad.json", '{"a": ', DataFileError, r"config .*bad.json: invalid JSON \("),
        ("list.yaml", "- 1\n", DataFileError, r"list.yaml: expected a mapping of keys, got list"),
        ("n.json", "3", DataFileError, r"n.json: expected a mapping of keys, got int"),
    ],
)
def test_one_clear_error_naming_the_file(tmp_path, name, text, error, match):
    p = tmp_path / name
    if text is not None:
        p.write_text(text)
    with pytest.raises(error, match=match):
        read_mapping(p, "config")
    assert issubclass(DataFileError, ValueError)


def test_yaml_error_message_is_one_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("a: [\nb: 1\n")
    with pytest.raises(DataFileError) as info:
        read_data(p)
    assert "\n" not in str(info.value)


def test_missing_pyyaml_names_the_rl_extra(tmp_path, monkeypatch):
    p = tmp_path / "a.yaml"
    p.write_text("a: 1\n")
    real = builtins.__import__

    def no_yaml(name, *args, **kwargs):
        if name == "yaml":
            raise ImportError("No module named 'yaml'", name="yaml")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_yaml)
    with pytest.raises(ImportError, match=r"nh-envs\[rl\]") as info:
        read_data(p)
    assert info.value.name == "yaml"
    assert read_data(_json(tmp_path)) == {"a": 1}  # JSON needs no PyYAML


def _json(tmp_path):
    p = tmp_path / "a.json"
    p.write_text('{"a": 1}')
    return p


def test_the_reader_imports_the_standard_library_only():
    import ast
    import sys
    from pathlib import Path

    import nh_envs.readers as mod

    tree = ast.parse(Path(mod.__file__).read_text(encoding="utf-8"))
    names = {
        a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
    }
    names |= {
        n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
    }
    assert names - {"yaml"} <= set(sys.stdlib_module_names) | {"__future__"}
