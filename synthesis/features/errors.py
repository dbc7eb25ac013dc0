"""The documented reasons an utterance has no features; callers skip such utterances and count them."""


class SkippedUtterance(ValueError):
    """Features cannot be computed for a documented reason (a long marker gap, no voiced speech)."""


class SkippedUtteranceWarning(UserWarning):
    """Some utterances were left out because their features cannot be computed."""
