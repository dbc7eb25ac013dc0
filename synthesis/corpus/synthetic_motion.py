"""Head, eyebrow, eyelid, jaw and lip motion for the synthetic corpus.

The motion is continuous dynamics driven by the prosody that Praat measures in the generated audio:
linear filtered responses to the F0 and energy contours, plus damped responses to prosodic events
(F0 peaks), plus a shared "gesture" process that moves head and eyebrows together without being
explained by speech, plus private noise. Gains, lags, time constants and noise levels depend on the
speaker and the emotion. Nothing here is a discrete-state (HMM or DBN) process, so models that
assume one do not fit it by construction.
"""
from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks, lfilter

FPS = 120


def smooth(x, tau):
    """Zero-phase low-pass: a first-order filter run forward and backward, time constant ``tau`` s.

    Zero phase because a causal filter of this length would add its own lag of about 2 tau, which
    decorrelates motion from prosody far more than people do; lags are given explicitly instead.
    """
    a = np.exp(-1.0 / (FPS * max(tau, 1e-3)))
    y = lfilter([1 - a], [1, -a], x - x[0]) + x[0]
    return (lfilter([1 - a], [1, -a], (y - y[-1])[::-1]) + y[-1])[::-1]


def delay(x, frames):
    """Shift ``x`` later by ``frames`` (negative: earlier), holding the edge values."""
    if frames == 0:
        return x.copy()
    if frames > 0:
        return np.concatenate([np.full(frames, x[0]), x[:-frames]])
    return np.concatenate([x[-frames:], np.full(-frames, x[-1])])


def ou(rng, n, tau, size=()):
    """Stationary Ornstein-Uhlenbeck noise with unit variance and time constant ``tau`` s: (n, *size)."""
    a = np.exp(-1.0 / (FPS * tau))
    eps = rng.standard_normal((n,) + tuple(size))
    eps[0] /= np.sqrt(1 - a * a)
    return lfilter([np.sqrt(1 - a * a)], [1, -a], eps, axis=0)


def standardise(x):
    sd = x.std()
    return (x - x.mean()) / sd if sd > 1e-9 else np.zeros_like(x)


def event_train(fz, prominence, n):
    """Impulses at the F0 peaks (accents), weighted by their prominence in z units: (n,)."""
    peaks, props = find_peaks(smooth(fz, 0.03), prominence=prominence, distance=int(0.15 * FPS))
    train = np.zeros(n)
    train[peaks] = props["prominences"]
    return train


def kernel(rise, decay, length=1.2):
    """A gamma-like bump peaking near ``rise`` s and relaxing over ``decay`` s, unit peak."""
    t = np.arange(int(length * FPS)) / FPS
    k = (t / rise) * np.exp(1 - t / rise) * np.exp(-np.maximum(t - rise, 0) / decay)
    return k / k.max()


@dataclass(frozen=True)
class MotionStyle:
    """One speaker's way of moving (drawn once per speaker from the seed)."""

    head_gain: tuple        # deg per unit drive for pitch, roll, yaw
    head_tau: float         # s, smoothing of the head's response to prosody
    head_lag: int           # frames the head lags the prosody (negative: leads it)
    brow_gain: float        # mm per unit drive
    brow_tau: float
    brow_lag: int
    brow_shape: tuple       # relative raise of the 4 brow markers, inner to outer
    energy_weight: float    # share of energy (vs F0) in the drive
    event_weight: float     # weight of accent events in the drive
    speech: float           # weight of the prosody-driven response of the head
    brow_speech: float      # weight of the prosody-driven response of the eyebrows
    gesture: float          # weight of the speech-independent gesture process shared by head and brows
    noise: float            # weight of private noise
    blink_rate: float       # per second
    jaw_gain: float         # mm at peak energy


def draw_style(rng):
    return MotionStyle(
        head_gain=(rng.uniform(2.5, 4.0), rng.uniform(0.8, 1.5), rng.uniform(1.5, 3.0)),
        head_tau=rng.uniform(0.06, 0.12),
        head_lag=int(rng.integers(-4, 9)),
        brow_gain=rng.uniform(1.0, 1.8),
        brow_tau=rng.uniform(0.04, 0.08),
        brow_lag=int(rng.integers(-2, 6)),
        brow_shape=tuple(np.round(rng.uniform([0.9, 1.0, 0.8, 0.5], [1.2, 1.2, 1.0, 0.8]), 3)),
        energy_weight=rng.uniform(0.2, 0.4),
        event_weight=rng.uniform(0.3, 0.6),
        speech=rng.uniform(0.6, 0.8),
        brow_speech=rng.uniform(0.25, 0.38),
        gesture=rng.uniform(0.6, 0.8),
        noise=rng.uniform(0.4, 0.5),
        blink_rate=rng.uniform(0.2, 0.45),
        jaw_gain=rng.uniform(7.0, 11.0),
    )


# Per emotion: (motion amplitude, coupling to speech, smile mm, brow offset mm, blink rate factor).
EMOTION_MOTION = {
    "neu": (1.0, 1.0, 0.0, 0.0, 1.0),
    "hap": (1.3, 1.05, 3.0, 0.8, 1.0),
    "exc": (1.5, 1.1, 3.5, 1.2, 1.1),
    "ang": (1.4, 1.1, -0.5, -1.5, 0.8),
    "sad": (0.6, 0.85, -1.0, 0.6, 1.3),
    "fru": (1.2, 1.0, -0.5, -0.8, 1.1),
    "sur": (1.3, 1.05, 1.0, 2.0, 0.7),
    "fea": (1.0, 0.95, -0.5, 1.5, 1.4),
    "dis": (1.0, 0.95, -1.0, -1.0, 1.0),
    "oth": (1.0, 1.0, 0.0, 0.0, 1.0),
    "xxx": (1.0, 1.0, 0.0, 0.0, 1.0),
}


def blinks(rng, n, rate):
    """Eyelid closure in mm for both eyes (n, 2): Poisson blinks of 150-250 ms."""
    closure = np.zeros(n)
    t = rng.exponential(1.0 / rate)
    while t * FPS < n:
        width = rng.uniform(0.15, 0.25)
        span = np.arange(int(t * FPS), min(n, int((t + width) * FPS)))
        phase = (span / FPS - t) / width
        closure[span] = np.maximum(closure[span], rng.uniform(7, 9) * np.sin(np.pi * phase) ** 2)
        t += width + rng.exponential(1.0 / rate)
    return np.stack([closure, closure * rng.uniform(0.92, 1.0)], axis=1)


def speaking_motion(rng, style, emotion, f0, rms, posture):
    """Motion while speaking, driven by the prosody.

    f0 (T,) Hz interpolated; rms (T,) frame RMS; posture (6,) the head's resting pitch, roll, yaw
    (deg) and translation (mm). Returns head (T, 6) as in MOCAP_head and the deformation inputs of
    ``face_geometry.deform``: brow (T, 8), blink (T, 2), jaw (T,), smile (T,), pucker (T,).
    """
    n = len(f0)
    amp, coupling, smile_mm, brow_mm, blink_factor = EMOTION_MOTION[emotion]
    # Per-utterance variation in how tightly motion follows speech (spreads the per-utterance CCA).
    coupling = coupling * rng.lognormal(0.0, 0.5)
    fz = standardise(12 * np.log2(f0 / np.median(f0)))
    level = 20 * np.log10(rms + 1.0)
    ez = standardise(np.maximum(level, np.percentile(level, 95) - 40))
    events = np.convolve(event_train(fz, 0.8, n), kernel(0.12, 0.25), mode="full")[:n]
    w_e, w_v = style.energy_weight, style.event_weight
    drive = standardise((1 - w_e) * fz + w_e * ez + w_v * standardise(events))
    gesture = ou(rng, n, rng.uniform(0.5, 1.0))
    speech_w = style.speech * coupling
    noise_w = style.noise / coupling

    head_speech = standardise(smooth(delay(drive, style.head_lag), style.head_tau))
    slow_speech = standardise(smooth(delay(drive, style.head_lag + 6), 0.3))
    head = np.zeros((n, 6))
    signs = (1.0, rng.choice([-1.0, 1.0]), rng.choice([-1.0, 1.0]))
    # Pitch (nodding) follows prosody most; roll and yaw partly, and yaw also wanders (gaze).
    shares = ((1.0, 0.0, 1.0), (0.5, 0.4, 0.8), (0.4, 0.5, 1.2))
    for axis, (fast, slow, private) in enumerate(shares):
        speech = fast * head_speech + slow * slow_speech
        value = speech_w * speech + style.gesture * gesture + private * noise_w * ou(rng, n, 0.6)
        head[:, axis] = posture[axis] + amp * style.head_gain[axis] * signs[axis] * value
    sway = ou(rng, n, 1.5, size=(3,)) * np.array([3.0, 2.0, 4.0])
    head[:, 3:6] = posture[3:6] + sway
    head[:, 5] += 0.4 * (head[:, 0] - posture[0])        # leaning in with the nod

    brow_speech = standardise(smooth(delay(drive, style.brow_lag), style.brow_tau))
    brow_coupling = coupling * rng.lognormal(0.0, 0.45)
    value = (style.brow_speech * brow_coupling * brow_speech + style.gesture * gesture
             + 0.65 * noise_w * ou(rng, n, 0.35))
    raise_ = amp * style.brow_gain * value
    shape = np.array(style.brow_shape * 2)
    asym = 1 + 0.05 * ou(rng, n, 1.0, size=(8,))
    brow = (brow_mm + raise_[:, None]) * shape * asym + 0.08 * ou(rng, n, 0.1, size=(8,))

    envelope = smooth(np.clip((level - (np.percentile(level, 95) - 30)) / 30, 0, 1), 0.02)
    jaw = style.jaw_gain * amp ** 0.3 * envelope ** 0.8 + 0.3 * ou(rng, n, 0.2)
    smile = smile_mm + 0.4 * ou(rng, n, 0.8) + 0.5 * envelope * (smile_mm > 0)
    pucker = 0.8 * smooth(ou(rng, n, 0.08), 0.03) * envelope
    blink = blinks(rng, n, style.blink_rate * blink_factor)
    return head, brow, blink, jaw, smile, pucker


def listening_motion(rng, style, n, posture):
    """The marker wearer's motion while the partner speaks: gesture process, backchannel nods
    and blinks, no speech coupling. Same returns as ``speaking_motion``."""
    gesture = ou(rng, n, 0.8)
    nods = np.zeros(n)
    nods[rng.random(n) < 0.4 / FPS] = 1.0
    nods = np.convolve(nods, kernel(0.2, 0.3), mode="full")[:n]
    head = np.zeros((n, 6))
    head[:, 0] = posture[0] + 0.6 * style.head_gain[0] * (0.5 * gesture + nods + 0.3 * ou(rng, n, 0.6))
    head[:, 1] = posture[1] + 0.5 * style.head_gain[1] * ou(rng, n, 0.8)
    head[:, 2] = posture[2] + style.head_gain[2] * ou(rng, n, 1.0)
    head[:, 3:6] = posture[3:6] + ou(rng, n, 1.5, size=(3,)) * np.array([3.0, 2.0, 4.0])
    raise_ = 0.5 * style.brow_gain * (0.6 * gesture + 0.4 * ou(rng, n, 0.4))
    brow = raise_[:, None] * np.array(style.brow_shape * 2)
    jaw = np.maximum(0.0, 0.5 * ou(rng, n, 0.5))
    return head, brow, blinks(rng, n, style.blink_rate), jaw, 0.3 * ou(rng, n, 1.0), np.zeros(n)
