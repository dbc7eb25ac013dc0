"""Seeded k-means (k-means++ seeding, Lloyd iterations) used to initialise the hidden states."""
import numpy as np


def _sq_distances(X, centers):
    return (X * X).sum(1)[:, None] - 2.0 * X @ centers.T + (centers * centers).sum(1)[None, :]


def kmeans(X, k, rng, max_iter=50, fit_frames=20000):
    """Cluster labels (N,) for X (N, d); the centres are fitted on at most ``fit_frames`` random frames."""
    if len(X) < k:
        raise ValueError(f"k-means needs at least {k} frames to form {k} clusters, got {len(X)}")
    sample = X if len(X) <= fit_frames else X[rng.choice(len(X), fit_frames, replace=False)]
    centers = np.empty((k, X.shape[1]))
    centers[0] = sample[rng.integers(len(sample))]
    closest = _sq_distances(sample, centers[:1])[:, 0]
    for c in range(1, k):
        weights = np.maximum(closest, 0.0)
        total = weights.sum()
        pick = rng.choice(len(sample), p=weights / total) if total > 0 else rng.integers(len(sample))
        centers[c] = sample[pick]
        closest = np.minimum(closest, _sq_distances(sample, centers[c:c + 1])[:, 0])
    labels = None
    for _ in range(max_iter):
        dist = _sq_distances(sample, centers)
        new = dist.argmin(1)
        if labels is not None and np.array_equal(new, labels):
            break
        labels = new
        for c in range(k):
            members = sample[labels == c]
            # An emptied cluster restarts at the frame worst served by its centre, so k clusters survive.
            centers[c] = members.mean(0) if len(members) else sample[dist.min(1).argmax()]
    return _sq_distances(X, centers).argmin(1)
