"""Study files: parsing, expansion into cases, stable ids, and errors that name the key."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from featherbond.studies import StudyError, case_id, load_study, parse_study

EXAMPLE = """\
[study]
name = "feathers"
case = "featherbond.studies.toy:damped_oscillator"   # module:function
metrics = ["peak", "energy"]
[fixed]
mass = 1.0
[vary]
stiffness = [1.0, 2.0, 4.0]
amplitude = { start = 0.0, stop = 35.0, num = 8 }
[vary.seed]
range = [0, 10]
"""

HEAD = """\
[study]
name = "t"
case = "featherbond.studies.toy:damped_oscillator"
metrics = ["peak"]
"""


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_example_study_has_the_product_of_the_vary_lengths_as_cases(tmp_path):
    study = load_study(write(tmp_path, EXAMPLE))
    cases = study.cases()
    assert study.n_cases == len(study) == 3 * 8 * 10
    assert len(cases) == 240
    assert len({c.id for c in cases}) == 240
    assert len({json.dumps(c.params, sort_keys=True) for c in cases}) == 240
    assert study.name == "feathers"
    assert study.metrics == ("peak", "energy")


def test_linspace_form_gives_num_values_from_start_to_stop(tmp_path):
    study = load_study(write(tmp_path, EXAMPLE))
    assert study.vary["amplitude"] == [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0]
    one = parse_study(
        {"study": {"name": "t", "case": "a:b", "metrics": ["m"]},
         "vary": {"x": {"start": 2.5, "stop": 9.0, "num": 1}}}
    )
    assert one.vary["x"] == [2.5]
    third = parse_study(
        {"study": {"name": "t", "case": "a:b", "metrics": ["m"]},
         "vary": {"x": {"start": 0.0, "stop": 1.0, "num": 4}}}
    )
    assert third.vary["x"][-1] == 1.0  # the end point is exact, not 0.333.. * 3
    assert third.vary["x"] == pytest.approx([0.0, 1 / 3, 2 / 3, 1.0])


def test_range_form_counts_from_start_to_before_stop(tmp_path):
    study = load_study(write(tmp_path, EXAMPLE))
    assert study.vary["seed"] == list(range(10))
    text = HEAD + "[vary]\nseed = { range = [0, 10, 3] }\nn.range = [5, 7]\n"
    study = load_study(write(tmp_path, text))
    assert study.vary["seed"] == [0, 3, 6, 9]
    assert study.vary["n"] == [5, 6]


def test_values_form_is_the_same_as_a_list(tmp_path):
    study = load_study(write(tmp_path, HEAD + "[vary]\nx = { values = [1, 2] }\ny = [1, 2]\n"))
    assert study.vary["x"] == study.vary["y"] == [1, 2]


def test_fixed_parameters_are_in_every_case_and_last_vary_key_runs_fastest(tmp_path):
    study = load_study(write(tmp_path, EXAMPLE))
    cases = study.cases()
    assert all(c.params["mass"] == 1.0 for c in cases)
    assert [c.params["seed"] for c in cases[:10]] == list(range(10))
    assert (cases[0].params["amplitude"], cases[10].params["amplitude"]) == (0.0, 5.0)
    assert cases[-1].params == {"mass": 1.0, "stiffness": 4.0, "amplitude": 35.0, "seed": 9}
    assert study.param_names == ["mass", "stiffness", "amplitude", "seed"]


def test_study_without_vary_has_one_case(tmp_path):
    study = load_study(write(tmp_path, HEAD + "[fixed]\nmass = 2.0\n"))
    assert [c.params for c in study.cases()] == [{"mass": 2.0}]


def test_case_order_and_ids_are_the_same_on_every_load(tmp_path):
    path = write(tmp_path, EXAMPLE)
    first = [(c.id, c.params) for c in load_study(path).cases()]
    second = [(c.id, c.params) for c in load_study(path).cases()]
    assert first == second


def test_case_id_depends_on_values_not_key_order():
    a = {"mass": 1.0, "stiffness": 2.0, "seed": 3}
    b = {"seed": 3, "stiffness": 2.0, "mass": 1.0}
    assert case_id(a) == case_id(b)
    assert case_id(a) != case_id({**a, "seed": 4})
    assert case_id({"x": 1}) != case_id({"x": 1.0})  # an int and a float are different values
    assert len(case_id(a)) == 12


def test_case_id_is_a_fixed_hash_of_the_canonical_json():
    params = {"mass": 1.0, "stiffness": 2.0, "seed": 3}
    canonical = '{"mass":1.0,"seed":3,"stiffness":2.0}'
    assert case_id(params) == hashlib.sha256(canonical.encode()).hexdigest()[:12]
    assert case_id(params) == "4c8562e76ba6"  # pinned: changing the scheme breaks resumes


def test_case_ids_are_the_same_in_another_process(tmp_path):
    path = write(tmp_path, EXAMPLE)
    code = (
        "import sys; from featherbond.studies import load_study;"
        "print('\\n'.join(c.id for c in load_study(sys.argv[1]).cases()))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run(
        [sys.executable, "-c", code, str(path)], capture_output=True, text=True, env=env,
        check=True, timeout=60,
    ).stdout.split()
    assert out == [c.id for c in load_study(path).cases()]


# ----------------------------------------------------------------------------- errors

ERRORS = [
    # (name, text after HEAD or full text, expected key, expected line or None, words)
    ("unknown_table", HEAD + "[vari]\nx = [1]\n", "vari", 5, "unknown table"),
    ("unknown_study_key", HEAD + "metric = ['x']\n", "study.metric", 5, "unknown key"),
    ("empty_list", HEAD + "[vary]\nstiffness = []\n", "vary.stiffness", 6, "empty"),
    ("bad_value_type", HEAD + "[fixed]\nwhen = 2024-01-01\n", "fixed.when", 6, "not allowed"),
    ("not_finite", HEAD + "[fixed]\nmass = nan\n", "fixed.mass", 6, "not finite"),
    ("linspace_unknown_key", HEAD + "[vary]\nx = { start = 0, stop = 1, n = 3 }\n",
     "vary.x", 6, "unknown key"),
    ("linspace_missing_num", HEAD + "[vary]\nx = { start = 0, stop = 1 }\n",
     "vary.x", 6, "missing num"),
    ("linspace_num_zero", HEAD + "[vary]\n\nx = { start = 0, stop = 1, num = 0 }\n",
     "vary.x", 7, "at least 1"),
    ("linspace_bad_start", HEAD + "[vary]\nx = { start = 'a', stop = 1, num = 2 }\n",
     "vary.x", 6, "number"),
    ("range_empty", HEAD + "[vary.seed]\nrange = [5, 5]\n", "vary.seed.range", 6, "empty"),
    ("range_arity", HEAD + "[vary]\nseed = { range = [1] }\n", "vary.seed.range", 6, "range"),
    ("range_not_int", HEAD + "[vary.seed]\nrange = [0, 2.5]\n", "vary.seed.range", 6,
     "integer"),
    ("range_extra_key", HEAD + "[vary.seed]\nrange = [0, 2]\nstep = 1\n", "vary.seed", 5,
     "unknown key"),
    ("unknown_vary_form", HEAD + "[vary]\nx = { lo = 1 }\n", "vary.x", 6, "unknown form"),
    ("scalar_vary", HEAD + "[vary]\nx = 3\n", "vary.x", 6, "list"),
    ("mixed_kinds", HEAD + "[vary]\nx = [1, 'a']\n", "vary.x", 6, "one kind"),
    ("duplicate_value", HEAD + "[vary]\nx = [1, 2, 1]\n", "vary.x", 6, "duplicate"),
    ("fixed_and_varied", HEAD + "[fixed]\nx = 1\n[vary]\nx = [1, 2]\n", "vary.x", 8, "both"),
    ("reserved_name", HEAD + "[fixed]\nstatus = 1\n", "fixed.status", 6, "reserved"),
    ("param_named_like_metric", HEAD + "[fixed]\npeak = 1\n", "fixed.peak", 6, "metric"),
    ("bad_case_ref", '[study]\nname = "t"\ncase = "featherbond.toy.oscillator"\n'
     'metrics = ["peak"]\n', "study.case", 3, "module:function"),
    ("empty_metrics", '[study]\nname = "t"\ncase = "a:b"\nmetrics = []\n', "study.metrics", 4,
     "non-empty"),
    ("missing_metrics", '[study]\nname = "t"\ncase = "a:b"\n', "study.metrics", 1, "missing"),
    ("missing_study", "[fixed]\nmass = 1\n", "study", None, "missing"),
    ("bad_name", '[study]\nname = "a b"\ncase = "a:b"\nmetrics = ["m"]\n', "study.name", 2,
     "name"),
]


@pytest.mark.parametrize(
    ("text", "key", "line", "words"),
    [e[1:] for e in ERRORS],
    ids=[e[0] for e in ERRORS],
)
def test_error_in_study_file_names_the_file_key_and_line(tmp_path, text, key, line, words):
    path = write(tmp_path, text, "bad_study.toml")
    with pytest.raises(StudyError) as info:
        load_study(path)
    err = info.value
    assert err.key == key
    assert err.line == line
    message = str(err)
    assert "bad_study.toml" in message
    assert f"'{key}'" in message
    assert words in message
    if line is not None:
        assert f"line {line}" in message


def test_toml_syntax_error_gives_the_line_from_tomllib(tmp_path):
    path = write(tmp_path, '[study]\nname = "x"\ncase = oops\n', "syntax.toml")
    with pytest.raises(StudyError) as info:
        load_study(path)
    assert info.value.line == 3
    assert "syntax.toml" in str(info.value) and "line 3" in str(info.value)


def test_missing_study_file_is_a_study_error(tmp_path):
    with pytest.raises(StudyError, match="nope.toml"):
        load_study(tmp_path / "nope.toml")
