"""The seeded 75/25 train/test partition of one speaker's utterances (Section VI-B1).

The objective experiments and the stimulus set share this function, so a stimulus is always
drawn from the very test split its models never saw.
"""
import zlib

import numpy as np

TEST_FRACTION = 0.25


def speaker_rng(seed, speaker, stream=0):
    """A Generator for ``speaker`` that does not depend on the order speakers are visited in.

    ``stream`` 0 draws the split; other uses (e.g. picking stimuli from the test side) take their own.
    """
    return np.random.default_rng([int(seed), zlib.crc32(speaker.encode()), int(stream)])


def train_test_split(utterances, seed, speaker, test_fraction=TEST_FRACTION):
    """Split ``utterances`` (objects with an ``id``) into (train, test) lists, each sorted by id.

    The permutation is drawn over the ids sorted, so the split depends only on the set of ids,
    ``seed`` and ``speaker``. At least one utterance goes to each side when there are two or more.
    """
    ordered = sorted(utterances, key=lambda u: u.id)
    n = len(ordered)
    n_test = int(round(n * test_fraction))
    if n >= 2:
        n_test = min(max(n_test, 1), n - 1)
    order = speaker_rng(seed, speaker).permutation(n)
    test_idx = set(order[:n_test].tolist())
    train = [u for i, u in enumerate(ordered) if i not in test_idx]
    test = [u for i, u in enumerate(ordered) if i in test_idx]
    return train, test
