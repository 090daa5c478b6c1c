"""Seeds and numbers from the command line: valid values parse, everything else is one ConfigError."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from invman.errors import ConfigError
from invman.runtime.options import MAX_SEED, parse_count, parse_number, parse_seed, parse_seeds


def test_seed_ranges():
    assert parse_seeds("0:100") == range(0, 100)
    assert parse_seed(str(MAX_SEED)) == MAX_SEED
    for bad in ["5:5", "9:3", "-1:4", "²:5", "0:", ":3", "a:b", "3", f"0:{MAX_SEED + 2}", "0:1000000000"]:
        with pytest.raises(ConfigError, match="--seeds"):
            parse_seeds(bad)
    for bad in ["-1", str(MAX_SEED + 1), "1e3", "", "٣"]:
        with pytest.raises(ConfigError, match="--seed"):
            parse_seed(bad)


def test_numbers():
    assert parse_number("2.5", "--timeout", 0.0, 10.0, False) == 2.5
    for bad in ["inf", "nan", "-5", "0", "1e20", "x"]:
        with pytest.raises(ConfigError, match="--timeout"):
            parse_number(bad, "--timeout", 0.0, 86_400.0, False)
    with pytest.raises(ConfigError, match=r"\[1, 10\]"):
        parse_count("0", "-n", 1, 10)


@given(st.text(max_size=30))
def test_the_seed_parser_accepts_or_refuses_any_text(text):
    try:
        seeds = parse_seeds(text)
    except ConfigError:
        return
    assert 0 <= seeds.start < seeds.stop <= MAX_SEED + 1


@given(st.one_of(st.text(max_size=20), st.floats(allow_nan=True, allow_infinity=True), st.integers()))
def test_the_number_parser_accepts_or_refuses_any_value(value):
    try:
        number = parse_number(value, "--perturbation", 0.0, 0.2)
    except ConfigError:
        return
    assert 0.0 <= number <= 0.2
