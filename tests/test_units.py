"""Quantities in the cell file: numbers in the key's unit, or strings with a unit of their kind."""

import math

import pytest

from krlgen.model.units import ANGLE, LENGTH, SPEED, TIME, parse_quantity


@pytest.mark.parametrize(
    "raw, kind, value",
    [
        (20, LENGTH, 20.0),
        ("20 mm", LENGTH, 20.0),
        ("2 cm", LENGTH, 20.0),
        ("0.02m", LENGTH, 20.0),
        ("15 ms", TIME, 0.015),
        ("0.015", TIME, 0.015),
        ("200 mm/s", SPEED, 0.2),
        (f"{math.pi} rad", ANGLE, 180.0),
        ("-1.5e2 mm", LENGTH, -150.0),
        (".5 s", TIME, 0.5),
    ],
)
def test_quantity_is_converted_into_the_keys_unit(raw, kind, value):
    assert parse_quantity(raw, kind) == pytest.approx(value)


@pytest.mark.parametrize(
    "raw, kind, words",
    [
        ("20 kg", LENGTH, "got the unit 'kg'"),
        ("fast", SPEED, "such as '20 m/s'"),
        (True, TIME, "got bool True"),
        ([1, 2], LENGTH, "got list"),
        ("nan mm", LENGTH, "such as"),
        ("1e400 mm", LENGTH, "finite"),
    ],
)
def test_quantity_that_is_no_quantity_of_its_kind_is_refused(raw, kind, words):
    with pytest.raises((ValueError, TypeError), match=words.replace("(", r"\(")):
        parse_quantity(raw, kind)
