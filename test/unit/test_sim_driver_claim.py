"""One arm driver per domain: the claim's encoding and who yields (sim/driver_claim.py)."""

import json

import pytest

from tactile_arm.sim.driver_claim import DriverClaim


def test_the_later_driver_yields_and_both_sides_agree():
    first = DriverClaim('/arm_driver', 'host-a', 100, 1_000)
    second = DriverClaim('/arm_driver', 'host-b', 50, 2_000)
    assert second.yields_to(first) and not first.yields_to(second)
    assert not first.yields_to(first) and first.is_me(DriverClaim.decode(first.encode()))


def test_a_tie_in_start_time_is_broken_the_same_way_on_both_sides():
    a = DriverClaim('/arm_driver', 'host', 100, 5_000)
    b = DriverClaim('/arm_driver', 'host', 101, 5_000)
    assert [a.yields_to(b), b.yields_to(a)].count(True) == 1


def test_a_claim_round_trips_and_names_the_driver():
    claim = DriverClaim.mine('/ns/arm_driver')
    back = DriverClaim.decode(claim.encode())
    assert back == claim and claim.pid > 0 and claim.started_ns > 0
    assert '/ns/arm_driver' in claim.describe() and f'pid {claim.pid}' in claim.describe()


@pytest.mark.parametrize('text, what', [
    ('not json', 'not JSON'),
    ('[1, 2]', 'not a JSON object'),
    (json.dumps({'version': 2, 'node': 'n', 'host': 'h', 'pid': 1, 'started_ns': 1}),
     'version 2'),
    (json.dumps({'version': 1, 'node': 'n', 'host': 'h', 'pid': '1', 'started_ns': 1}),
     'pid is'),
    (json.dumps({'version': 1, 'node': 'n', 'host': 'h', 'pid': 1, 'started_ns': True}),
     'started_ns is'),
    (json.dumps({'version': 1, 'host': 'h', 'pid': 1, 'started_ns': 1}), 'node is'),
])
def test_a_malformed_claim_is_a_value_error_naming_what_is_wrong(text, what):
    with pytest.raises(ValueError, match=what):
        DriverClaim.decode(text)
