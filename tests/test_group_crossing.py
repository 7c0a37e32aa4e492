"""Crossings the group solver keeps apart (issue 26, record 023): two pairs in each other's way."""
from test_group import rows_reversed_and_back


def test_a_fix_that_puts_another_pair_in_the_way_is_followed_by_its_fix():
    """Five arms-out dancers (1.7 m across) in two rows 1.5 m apart, reversed and back over 8
    counts: each of five conflicts had a fix that cleared its pair but made another pair overlap,
    and no fix that did neither; they were left (24 overlap frames). A fix is now followed by one
    of the pair it put in the way, and kept when the period's overlap frames come down in all."""
    out = rows_reversed_and_back(5, 1.5)
    assert any(a.frames_before > 0 and "lane_m" not in a.params for a in out.actions)
