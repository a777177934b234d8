"""Whether a tracked sequence can be modelled: the tracker's own verdict on its output.

A sequence fails when under ``MIN_TRUSTED_SHARE`` of its frames are trusted, or when
no frame is trusted over a stretch of the motion longer than ``MAX_GAP_S`` (from the
last trusted frame, or the start, to the next trusted one, or the end): the modeller
would have to bridge a motion it never saw.
"""

MIN_TRUSTED_SHARE = 0.5
MAX_GAP_S = 1.0


def diagnose(results, min_share=MIN_TRUSTED_SHARE, max_gap_s=MAX_GAP_S):
    """None if the trusted frames of ``results`` (FrameResult list) suffice, else the problem (one line)."""
    if not results:
        return "no frames"
    trusted = [r.t for r in results if r.trusted]
    n = len(results)
    if not trusted:
        return f"no frame of {n} trusted"
    if len(trusted) < min_share * n:
        return f"only {len(trusted)} of {n} frames trusted (under {100 * min_share:.0f} %)"
    edges = [results[0].t, *trusted, results[-1].t]
    gaps = [(b - a, a, b) for a, b in zip(edges, edges[1:], strict=False)]
    gap, a, b = max(gaps)
    if gap > max_gap_s:
        return f"no frame trusted for {gap:.2f} s (t={a:.3f} to {b:.3f} s, over {max_gap_s:g} s)"
    return None
