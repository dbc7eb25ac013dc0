"""The neutral face is the mean over the stillest 1-s window of the speaker's neutral utterances."""
from types import SimpleNamespace

import numpy as np
import pytest

from synthesis.features.neutral import NoNeutralWarning, neutral_face


class StubCorpus:
    """Just what neutral_face reads: utterances() and markers()."""

    label = "stub corpus"

    def __init__(self, motion):
        self.motion = motion            # id -> (emotion, xyz)

    def utterances(self, speaker=None):
        return [SimpleNamespace(id=k, emotion=e) for k, (e, _) in sorted(self.motion.items())]

    def markers(self, utt):
        xyz = self.motion[utt.id][1]
        return np.arange(len(xyz)) / 120, xyz


def test_the_still_window_of_a_neutral_utterance_is_chosen():
    still = np.random.default_rng(0).normal(0, 30, (55, 3))
    xyz = np.repeat(still[None], 360, axis=0)
    moving = np.sin(np.arange(180) / 5.0)[:, None, None]
    xyz[:180] += 3 * moving                                  # the first 1.5 s move, the rest is still
    emotional = np.repeat((still + 10)[None], 200, axis=0)  # perfectly still but not neutral
    corpus = StubCorpus({"a_neu": ("neu", xyz), "b_ang": ("ang", emotional)})
    result = neutral_face(corpus, "S")
    utt_id, start, length = result.window
    assert utt_id == "a_neu" and start >= 180 and length == 120
    np.testing.assert_allclose(result.face, still)
    assert result.utterance_ids == ("a_neu",)


def test_without_neutral_utterances_others_are_used_with_a_warning():
    face = np.ones((55, 3))
    corpus = StubCorpus({"b_ang": ("ang", np.repeat(face[None], 150, axis=0))})
    with pytest.warns(NoNeutralWarning, match="S has no neutral utterance"):
        result = neutral_face(corpus, "S")
    np.testing.assert_allclose(result.face, face)
