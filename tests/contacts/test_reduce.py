"""The reduction rules of formats.md, applied by reduce_contacts and detect_contacts."""

from apo_contacts.contacts import Contact, format_contact_set, reduce_contacts


def C(kind, m, f):
    return Contact(kind, m, f)


def test_ee_drops_its_end_contacts(hole):
    ee = C("ee", "peg/e0", "right/e2")  # peg e0 = v0->v1; right/e2 = right/v2 -> right/v3
    implied = {
        C("ve", "peg/v0", "right/e2"), C("ve", "peg/v1", "right/e2"),
        C("ev", "peg/e0", "right/v2"), C("ev", "peg/e0", "right/v3"),
        C("vv", "peg/v0", "right/v3"), C("vv", "peg/v1", "right/v2"),
    }
    assert reduce_contacts({ee} | implied, hole) == {ee}


def test_ee_keeps_contacts_with_other_features(hole):
    ee = C("ee", "peg/e0", "floor/e2")
    other = {C("ve", "peg/v0", "left/e1"), C("ev", "peg/e1", "right/v3"), C("ve", "peg/v0", "right/e2")}
    assert reduce_contacts({ee} | other, hole) == {ee} | other


def test_vv_drops_incident_ve_and_ev(hole):
    vv = C("vv", "peg/v0", "right/v3")  # right/v3: incoming right/e2, outgoing right/e3
    implied = {
        C("ve", "peg/v0", "right/e2"), C("ve", "peg/v0", "right/e3"),
        C("ev", "peg/e3", "right/v3"), C("ev", "peg/e0", "right/v3"),
    }
    keep = {C("ve", "peg/v1", "right/e2"), C("ev", "peg/e1", "right/v3"), C("ve", "peg/v0", "left/e1")}
    assert reduce_contacts({vv} | implied | keep, hole) == {vv} | keep


def test_rule_order_ee_before_vv(hole):
    # The vv implied by ee goes first, so it cannot remove anything afterwards.
    ee = C("ee", "peg/e0", "right/e2")
    vv = C("vv", "peg/v0", "right/v3")
    ve = C("ve", "peg/v0", "right/e3")  # incident to right/v3, but not implied by the ee
    assert reduce_contacts({ee, vv, ve}, hole) == {ee, ve}


def test_format(hole):
    assert format_contact_set(frozenset()) == "free"
    s = {C("ve", "peg/v0", "left/e1"), C("ee", "peg/e0", "floor/e2")}
    assert format_contact_set(s) == "{ee:peg/e0|floor/e2, ve:peg/v0|left/e1}"


def test_implied_contacts_memoised_per_table(hole):
    from apo_contacts.contacts import implied_contacts

    ee = C("ee", "peg/e0", "right/e2")
    first = implied_contacts(ee, hole)
    assert first == {
        C("ve", "peg/v0", "right/e2"), C("ve", "peg/v1", "right/e2"),
        C("ev", "peg/e0", "right/v2"), C("ev", "peg/e0", "right/v3"),
        C("vv", "peg/v0", "right/v2"), C("vv", "peg/v0", "right/v3"),
        C("vv", "peg/v1", "right/v2"), C("vv", "peg/v1", "right/v3"),
    }
    assert implied_contacts(ee, hole) is first  # computed once per table
    assert implied_contacts(C("vv", "peg/v0", "right/v3"), hole) == {
        C("ve", "peg/v0", "right/e2"), C("ve", "peg/v0", "right/e3"),
        C("ev", "peg/e3", "right/v3"), C("ev", "peg/e0", "right/v3"),
    }
    assert implied_contacts(C("ve", "peg/v0", "left/e1"), hole) == frozenset()
