"""Speech for the synthetic corpus: sentences from a word bank, SSML prosody per emotion and word,
espeak-ng synthesis resampled to the corpus rate, and the Praat prosody that drives the motion.

espeak-ng is deterministic for a given version, voice and input, so the same plan gives the same
bytes. Its native rate is 22050 Hz; the corpus keeps IEMOCAP's 16 kHz.
"""
import io
import re
import shutil
import subprocess
import wave
from dataclasses import dataclass
from fractions import Fraction
from xml.sax.saxutils import escape

import numpy as np
import parselmouth
from scipy.signal import resample_poly

FPS = 120

_SUBJECTS = ["I", "you", "we", "they", "she", "he", "my brother", "your mother", "the manager",
             "the driver", "our neighbour", "everyone", "nobody", "the doctor", "my friend"]
_VERBS = ["told", "asked", "found", "left", "bought", "called", "watched", "needed", "wanted",
          "forgot", "brought", "missed", "promised", "helped", "changed", "lost", "sold", "remembered"]
_OBJECTS = ["the tickets", "the letter", "the keys", "a new car", "the money", "my bag", "the house",
            "your phone", "the present", "a small dog", "the report", "the ring", "the photos",
            "the dinner", "an old map", "the contract", "our plans", "the answer"]
_PLACES = ["at the airport", "in the kitchen", "on the train", "at the office", "by the river",
           "in the garden", "at the station", "after the wedding", "before the meeting",
           "near the hotel", "at the party", "in the morning", "last night", "on the beach"]
_ADVERBS = ["really", "probably", "never", "always", "finally", "honestly", "just", "already",
            "actually", "clearly", "simply", "still"]
_OPENERS = ["well", "look", "okay", "oh", "you know", "listen", "so", "yeah", "no", "wait"]
_REMARKS = ["I can't believe it", "that is wonderful", "this is not fair", "I don't know",
            "it doesn't matter", "that's what I said", "are you serious", "I'm so sorry",
            "what were you thinking", "let me explain", "I love that idea", "stop it",
            "we have to go", "it was my fault", "that makes sense", "how could you"]


def sentence(rng):
    """One turn's text from the word bank: a few clauses, about 2 to 20 words. Returns str."""
    target = int(np.clip(round(rng.lognormal(np.log(5.5), 0.55)), 2, 20))
    clauses = []
    words = 0
    while words < target:
        kind = rng.random()
        if kind < 0.15:
            clause = str(rng.choice(_REMARKS))
        elif kind < 0.25 and not clauses:
            clause = str(rng.choice(_OPENERS))
        else:
            parts = [rng.choice(_SUBJECTS)]
            if rng.random() < 0.4:
                parts.append(rng.choice(_ADVERBS))
            parts += [rng.choice(_VERBS), rng.choice(_OBJECTS)]
            if rng.random() < 0.5:
                parts.append(rng.choice(_PLACES))
            clause = " ".join(str(p) for p in parts)
        clauses.append(clause)
        words += len(clause.split())
    text = clauses[0]
    for clause in clauses[1:]:
        text += str(rng.choice([",", ".", " and", ", but", "?", "."])) + " " + clause
    text += str(rng.choice([".", ".", ".", "?", "!"]))
    text = re.sub(r"([.?!] )(\w)", lambda m: m.group(1) + m.group(2).upper(), text)
    return text[:1].upper() + text[1:]


@dataclass(frozen=True)
class Prosody:
    """espeak-ng SSML prosody: pitch and volume in percent change, range and rate in percent."""

    pitch: float
    range: float
    rate: float
    volume: float

    def attributes(self):
        return (f'pitch="{self.pitch:+.0f}%" range="{self.range:.0f}%" '
                f'rate="{self.rate:.0f}%" volume="{self.volume:.0f}%"')


# Per emotion: (pitch %, range %, rate %, volume %), relative to the speaker's neutral voice.
EMOTION_PROSODY = {
    "neu": (0, 100, 100, 100),
    "hap": (14, 145, 104, 112),
    "exc": (20, 165, 112, 125),
    "ang": (8, 135, 108, 150),
    "sad": (-12, 60, 82, 72),
    "fru": (2, 115, 96, 115),
    "sur": (24, 175, 100, 115),
    "fea": (16, 85, 114, 90),
    "dis": (-6, 90, 90, 105),
    "oth": (0, 105, 100, 100),
    "xxx": (0, 105, 100, 100),
}


def utterance_prosody(rng, emotion, voice_pitch):
    """Outer SSML prosody for one utterance: the emotion's profile, the speaker's pitch offset
    (percent) and per-utterance variation."""
    pitch, rng_pct, rate, volume = EMOTION_PROSODY[emotion]
    return Prosody(pitch=pitch + voice_pitch + rng.normal(0, 5),
                   range=max(30.0, rng_pct * rng.lognormal(0, 0.15)),
                   rate=rate * rng.lognormal(0, 0.06),
                   volume=volume * rng.lognormal(0, 0.08))


def ssml(text, outer, rng, emphasis=0.22):
    """SSML for ``text`` inside ``outer`` prosody; a share ``emphasis`` of the words get a pitch
    accent (higher, louder, slower), a few others are reduced. Returns str."""
    words = []
    for word in text.split():
        draw = rng.random()
        if draw < emphasis:
            accent = Prosody(pitch=rng.uniform(15, 45), range=rng.uniform(130, 200),
                             rate=rng.uniform(80, 95), volume=rng.uniform(115, 150))
            words.append(f"<prosody {accent.attributes()}>{escape(word)}</prosody>")
        elif draw < emphasis + 0.1:
            words.append(f'<prosody pitch="-{rng.uniform(5, 15):.0f}%" volume="85%">{escape(word)}</prosody>')
        else:
            words.append(escape(word))
    return f"<speak><prosody {outer.attributes()}>{' '.join(words)}</prosody></speak>"


def espeak_version():
    """The espeak-ng version string; the audio (and so the corpus bytes) depend on it."""
    out = subprocess.run(["espeak-ng", "--version"], capture_output=True, text=True, check=True).stdout
    return out.split("Data at")[0].replace("eSpeak NG text-to-speech:", "").strip()


def _espeak(ssml_text, voice):
    proc = subprocess.run(["espeak-ng", "-v", voice, "-m", "--stdout"], input=ssml_text.encode(),
                          capture_output=True)
    if proc.returncode != 0 or not proc.stdout:
        raise RuntimeError(f"espeak-ng failed for voice {voice}: {proc.stderr.decode(errors='replace')}")
    with wave.open(io.BytesIO(proc.stdout)) as w:
        return w.getframerate(), np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(float)


def without_word_prosody(ssml_text):
    """The SSML with the per-word prosody tags removed (the utterance-level one stays)."""
    return re.sub(r"<prosody [^>]*>([^<]*)</prosody>", r"\1", ssml_text)


def speak(ssml_text, voice, sample_rate, min_peak=1000.0):
    """Synthesise SSML with espeak-ng and resample. Returns float samples (N,) in int16 scale.

    espeak-ng 1.51 sometimes cuts an utterance short, or renders silence, for some combinations of
    nested prosody tags (about one utterance in 150 here). The text is therefore also spoken with
    the utterance-level prosody alone, and that rendering is used whenever the full one is silent
    or under 80% of its length; both are deterministic.
    """
    if shutil.which("espeak-ng") is None:
        raise RuntimeError("espeak-ng is not installed (Debian package espeak-ng)")
    native, x = _espeak(ssml_text, voice)
    plain_rate, plain = _espeak(without_word_prosody(ssml_text), voice)
    if np.abs(x).max(initial=0) < min_peak or len(x) < 0.8 * len(plain):
        native, x = plain_rate, plain
    if np.abs(x).max(initial=0) < min_peak:
        raise RuntimeError(f"espeak-ng rendered silence for voice {voice}: {ssml_text}")
    ratio = Fraction(sample_rate, native)
    return resample_poly(x, ratio.numerator, ratio.denominator)


def finish_audio(x, rng, sample_rate, lead, tail, noise_rms=25.0):
    """Pad with ``lead``/``tail`` seconds of silence and add a seeded room-noise floor.
    x float samples (N,) in int16 scale. Returns int16 (M,)."""
    y = np.concatenate([np.zeros(int(lead * sample_rate)), x, np.zeros(int(tail * sample_rate))])
    y = y + rng.normal(0.0, noise_rms, size=len(y))
    return np.clip(np.round(y), -32768, 32767).astype(np.int16)


def write_wav(path, samples, sample_rate):
    """Write mono 16-bit PCM; the wave module writes no timestamps, so bytes are reproducible."""
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(sample_rate)
        w.writeframes(samples.astype("<i2").tobytes())


def pitch_range(gender):
    """Praat pitch floor and ceiling (Hz) for a speaker's gender: a 75 Hz floor halves low voices."""
    return (100.0, 500.0) if gender == "F" else (55.0, 300.0)


def frame_prosody(samples, sample_rate, n_frames, gender):
    """Praat F0 and frame RMS at the motion frames (120 fps).

    Returns f0 (T,) Hz with unvoiced frames linearly interpolated, voiced (T,) bool, and
    rms (T,) over a 25 ms window, in int16 units.
    """
    sound = parselmouth.Sound(samples.astype(float) / 32768.0, sampling_frequency=sample_rate)
    floor, ceiling = pitch_range(gender)
    pitch = sound.to_pitch(time_step=1.0 / FPS, pitch_floor=floor, pitch_ceiling=ceiling)
    times = np.arange(n_frames) / FPS
    f0 = np.array([pitch.get_value_at_time(t) for t in times])
    voiced = np.isfinite(f0) & (f0 > 0)
    if voiced.sum() >= 2:
        f0 = np.interp(times, times[voiced], f0[voiced])
    else:
        f0 = np.full(n_frames, np.mean(floor + ceiling) / 2)
    half = int(0.0125 * sample_rate)
    centres = np.minimum((times * sample_rate).astype(int), len(samples) - 1)
    power = np.concatenate([[0.0], np.cumsum(samples.astype(float) ** 2)])
    lo, hi = np.maximum(centres - half, 0), np.minimum(centres + half, len(samples))
    rms = np.sqrt((power[hi] - power[lo]) / np.maximum(hi - lo, 1))
    return f0, voiced, rms
