"""The one validation idiom (mtvsim/io/validation.py) on a schema of its own: every problem is
one line naming the file and the key as the file writes it."""

from __future__ import annotations

from typing import Annotated, Literal

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel, ConfigDict, Field, model_validator

from mtvsim.io.validation import FileError, load_model, parse_model, problem, read_mapping


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class Uniform(_M):
    distribution: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _order(self) -> Uniform:
        if self.high <= self.low:
            raise problem("high", f"{self.high:g} is not above low ({self.low:g})")
        return self


class Normal(_M):
    distribution: Literal["normal"]
    mean: float
    sigma: Annotated[float, Field(gt=0)]


class Toy(_M):
    name: str = "toy"
    seed: int
    runs: Annotated[list[int], Field(max_length=3)] = Field(default_factory=list)
    parameters: dict[str, Annotated[Uniform | Normal, Field(discriminator="distribution")]] = Field(
        default_factory=dict
    )


class ToyError(FileError):
    default_problem = "toy: invalid"


def _lines(data) -> list[str]:
    with pytest.raises(ToyError) as err:
        parse_model(Toy, data, "t.yaml", error=ToyError, top="toy", hidden=("uniform", "normal"))
    assert all("\n" not in line for line in err.value.problems)
    return err.value.problems


def test_each_problem_names_the_files_key():
    lines = _lines(
        {
            "sed": 1,
            "runs": [1, 2, 3, 4],
            "parameters": {
                "a": {"distribution": "uniform", "low": 2.0, "high": 1.0},
                "b": {"distribution": "beta"},
                "c": {"distribution": "normal", "mean": "x", "sigma": 0.0},
            },
        }
    )
    assert lines == [
        "t.yaml: runs: has 4 items, more than 3; remove some",
        "t.yaml: parameters.a.high: 1 is not above low (2)",
        "t.yaml: parameters.b: distribution must be one of 'uniform', 'normal'; 'beta' is not"
        " one of them",
        "t.yaml: parameters.c.mean: expected a number, got the text 'x'; write a number",
        "t.yaml: parameters.c.sigma: 0.0 is out of range; it must be greater than 0",
        "t.yaml: sed: unknown key; did you mean 'seed'?",  # unknown keys come last
    ]


@settings(max_examples=50, deadline=None)
@given(st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12))
def test_an_unknown_key_is_named_and_never_reported_as_missing(key):
    if key in Toy.model_fields:
        return
    lines = _lines({"seed": 1, key: 0} if key != "seed" else {})
    assert lines[0].startswith(f"t.yaml: {key}: unknown key")
    assert len(lines) == 1 or "seed: required key is missing" in lines[1]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "t.yaml: the toy file is empty"),
        ("- 1\n", "t.yaml: the top level must be a mapping of keys, got a list"),
        ("1: a\n", "t.yaml: key 1 is not a word"),
        ("a: [1\n", "t.yaml: YAML error at line 2, column 1"),
        ("a: 1\na: 2\n", "key 'a' is given twice"),
    ],
)
def test_the_strict_reader_says_one_line(text, words):
    with pytest.raises(ToyError) as err:
        read_mapping(text, "t.yaml", "toy file", error=ToyError)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_load_model_names_the_path(tmp_path):
    path = tmp_path / "t.yaml"
    with pytest.raises(ToyError, match=f"{path}: toy file not found"):
        load_model(Toy, path, "toy file", error=ToyError)
    path.write_text("seed: 1.5\n")
    with pytest.raises(ToyError, match=f"{path}: seed: expected a whole number"):
        load_model(Toy, path, "toy file", error=ToyError)
    path.write_text("seed: 7\n")
    assert load_model(Toy, path, error=ToyError).seed == 7
