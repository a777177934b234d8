"""The seed sets of the simulated demonstrations, in one place.

``tuning`` (0..999) may be looked at, plotted and tuned on. ``heldout`` (1000..1999) is
never used while tuning: only the bench reports it, and the README's figures come from it.
A change tuned until the held-out figures look right has used them for tuning.
"""

TUNING = range(0, 1000)
HELDOUT = range(1000, 2000)
SPLITS = {"tuning": TUNING, "heldout": HELDOUT}


def split_seeds(split, n):
    """The first ``n`` seeds of ``split`` ("tuning" or "heldout")."""
    if split not in SPLITS:
        raise KeyError(f"unknown split {split!r} (tuning or heldout)")
    seeds = SPLITS[split]
    if not 0 <= n <= len(seeds):
        raise ValueError(f"a split has {len(seeds)} seeds, asked for {n}")
    return list(seeds[:n])
