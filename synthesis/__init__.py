"""Speech-driven head and eyebrow motion: corpus, features, DBNs, smoothing, evaluation, rendering.

Plain Python; never imports Django.
"""
__version__ = "0.1.0"
