"""The shared angle parser bounds its input before building exact values.

Each refusal is checked in a subprocess with a generous timeout: without the
bounds, these inputs would be accepted, or take seconds to hours.
"""

import subprocess
import sys
from decimal import Decimal
from fractions import Fraction

import pytest

from pwi_geom import Protocol, parse_degrees
from pwi_geom.angles import MAX_ANGLE, abbreviate
from pwi_geom.field import _cyclotomic_degree, _euler_phi
from tumbler.cli import main

TIMEOUT = 60  # seconds; every case below takes well under one


def _refused_quickly(code: str) -> str:
    """Run ``code`` in a fresh interpreter; it must raise ValueError; return its message."""
    prog = ("import sys\ntry:\n" + "".join(f"    {line}\n" for line in code.splitlines())
            + "except ValueError as e:\n    print(e)\n    sys.exit(0)\nsys.exit(1)\n")
    r = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, timeout=TIMEOUT)
    assert r.returncode == 0, (code, r.stdout, r.stderr)
    return r.stdout.strip()


@pytest.mark.parametrize("text", ["1e10000000", "1e-10000000", "1e400", "-1e7"])
def test_huge_exponents_are_refused_before_fraction(text):
    msg = _refused_quickly(f"from pwi_geom import parse_degrees\nparse_degrees({text!r}, 'theta_z')")
    assert msg.startswith("theta_z ") and len(msg) < 200, msg


def test_decimal_huge_exponent():
    msg = _refused_quickly("from decimal import Decimal\nfrom pwi_geom import parse_degrees\n"
                           "parse_degrees(Decimal('1e10000000'), 'theta_x')")
    assert msg.startswith("theta_x must be in [-1000000, 1000000] degrees")


def test_one_bound_for_cli_and_api(capsys):
    assert parse_degrees(MAX_ANGLE) == MAX_ANGLE
    assert parse_degrees(-MAX_ANGLE) == -MAX_ANGLE
    for v in (MAX_ANGLE + 1, "1e400", 10 ** 400, Fraction(10 ** 7, 3), 1e300):
        with pytest.raises(ValueError, match=r"in \[-1000000, 1000000\] degrees"):
            parse_degrees(v, "theta_z")
    with pytest.raises(ValueError, match=r"theta_x must be in \[-1000000, 1000000\]"):
        Protocol(57, "1e400")
    assert main(["cells", "1e400", "57"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "theta_z" in err and "1000000" in err


def test_messages_abbreviate_long_numbers():
    with pytest.raises(ValueError) as e:
        parse_degrees(10 ** 400, "theta_z")
    assert "(401 digits)" in str(e.value) and len(str(e.value)) < 200
    with pytest.raises(ValueError, match="denominator of at most 100 digits") as e:
        parse_degrees("1/" + "3" * 150, "theta_z")
    assert len(str(e.value)) < 200
    with pytest.raises(ValueError, match="at most 200 characters"):
        parse_degrees("1" * 500)
    assert abbreviate(-(10 ** 5000)).startswith("-an integer of about")


def test_large_prime_denominator_refused_without_factoring():
    # 10**20 + 39 is prime: trial division in _euler_phi took hours
    msg = _refused_quickly("from pwi_geom import Protocol\n"
                           "Protocol('1/100000000000000000039', 57).field")
    assert "of degree at least" in msg and "<= 1200" in msg and "digits" in msg, msg
    msg = _refused_quickly("from pwi_geom import Protocol\nProtocol('1/100000000000031', 57).field")
    assert "1200" in msg


def test_cyclotomic_degree_bound_is_correct():
    # exact below the threshold
    import sympy

    for n in list(range(1, 400)) + [11_519_999, 11_520_000, 9_699_690]:
        d, exact = _cyclotomic_degree(n)
        assert exact and d == (1 if n <= 2 else int(sympy.totient(n)) // 2)
    # the lower bound phi(n) >= sqrt(n / 2) that allows refusing without factoring
    for n in list(range(1, 3000)) + [30030, 510510, 9699690, 223092870]:
        assert int(sympy.totient(n)) ** 2 * 2 >= n
    # above the threshold: a lower bound that is over the limit, and below the true degree
    for n in (11_520_001, 2 * 3 * 5 * 7 * 11 * 13 * 17 * 19 * 23, 10 ** 20 + 39):
        d, exact = _cyclotomic_degree(n)
        assert not exact and d > 1200 and d <= int(sympy.totient(n)) // 2
    assert _euler_phi(2 * 3 * 5 * 7) == 48


def test_ordinary_angles_unchanged():
    assert parse_degrees("115/2") == Fraction(115, 2)
    assert parse_degrees("1e-50") == Fraction(1, 10 ** 50)
    assert parse_degrees(Decimal("57.500")) == Fraction(115, 2)
    assert parse_degrees(" 57 ") == 57
