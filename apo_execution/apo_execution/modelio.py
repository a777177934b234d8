"""Reading the model JSON of formats.md into what the executor runs (strict, one-line errors).

The checks are ``apo_contacts.inputs.model`` (shared with ``apo plot``); this module turns a
checked model into an ExecPath.
"""

from dataclasses import dataclass, field

import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.inputs.model import ModelSegment as Segment
from apo_contacts.inputs.model import check_model, load_model_json

__all__ = ["ExecPath", "Segment", "load_model", "model_from_json", "path_from_poses", "segment_index"]


@dataclass(frozen=True)
class ExecPath:
    """A path to execute: samples (n, 4) rows (t, x, y, theta), segment of each row, segments.

    A path from a model also carries the model's observation times (m,) and corrected
    configurations (m, 3) and its coverage, which the consistency check compares it with.
    """

    samples: np.ndarray
    segment_of: np.ndarray
    segments: tuple
    source: str = "<path>"
    obs_t: np.ndarray = field(default=None, repr=False)
    corrected: np.ndarray = field(default=None, repr=False)
    coverage: dict = None

    @property
    def q(self):
        return self.samples[:, 1:4]

    @property
    def goal(self):
        return self.samples[-1, 1:4].copy()

    @property
    def partial(self):
        c = self.coverage
        return c is not None and c["observations"] < c["expected"]


def load_model(path, table=None, scene_name=None):
    """Read a model JSON file; ``table`` (FeatureTable) checks contact feature names,
    ``scene_name`` refuses a model of another scene."""
    return _exec_path(load_model_json(path, table, scene_name))


def model_from_json(data, source="<model>", table=None, scene_name=None):
    """ExecPath from a parsed model (formats.md); raises InputError naming the field."""
    return _exec_path(check_model(data, source, table, scene_name))


def _exec_path(m):
    return ExecPath(m.samples, segment_index(m.samples[:, 0], m.segments), m.segments, m.source,
                    m.obs_t, m.corrected, m.coverage)


def path_from_poses(t, poses, source="<poses>"):
    """ExecPath of bare timed poses (no segments): raw or smoothed observations."""
    samples = np.column_stack([np.asarray(t, float), np.asarray(poses, float)])
    if not np.all(np.isfinite(samples)):
        raise InputError(source, "poses", "contains NaN or infinite values")
    return ExecPath(samples, np.full(len(samples), -1), (), source)


def segment_index(t, segments):
    """Index of the segment each time falls in (-1 before the first / without segments)."""
    if not segments:
        return np.full(len(t), -1)
    starts = np.array([s.t0 for s in segments])
    return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)
