"""The shared core: a hidden-chain engine, the EM loop (Eqs 10-14) and speech-driven synthesis (Eq 15).

A model is an engine (one chain here, the factorial pair in jdbn1.py) plus Gaussian emission blocks
(gaussian.py). Observations are stacked as [speech (6) | head (3) | eyebrow (6)] = 15 columns and
standardised with the training set's per-column mean and std before they reach the blocks; parameters are
kept in those units and motion is mapped back on the way out, so ``synthesize`` returns original units and
log-likelihoods are reported for the original units (the Jacobian of the standardisation is added back).
"""
import time
import warnings
from collections.abc import Iterable

import numpy as np
from sklearn.exceptions import ConvergenceWarning, NotFittedError
from threadpoolctl import threadpool_limits

from synthesis.streams import Streams

from . import kernels
from .gaussian import StackedFeatures
from .kmeans import kmeans
from .store import Stored

SPEECH = np.arange(0, 6)
HEAD = np.arange(6, 9)
EYEBROW = np.arange(9, 15)
N_COLUMNS = 15
STREAM_SHAPES = (("speech", 6), ("head", 3), ("eyebrow", 6))
INIT_SMOOTHING = 1e-3   # responsibility spread from each k-means label to every state, so no Gaussian starts empty
STOCHASTIC_ATOL = 1e-8  # how far from 1 a probability row loaded from a file may sum


def state_count(name, value):
    """``value`` as a state count: a positive integer, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not float(value).is_integer() or int(value) < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def check_stochastic(name, array, shape):
    """A probability vector or matrix loaded from a file: the expected shape, finite, nonnegative rows summing to 1."""
    array = np.asarray(array, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{name} has shape {array.shape}, expected {shape}")
    if not np.isfinite(array).all() or (array < 0).any():
        raise ValueError(f"{name} holds negative, NaN or infinite probabilities")
    sums = np.atleast_1d(array.sum(axis=-1))
    worst = int(np.argmax(np.abs(sums - 1.0)))
    if abs(sums[worst] - 1.0) > STOCHASTIC_ATOL:
        where = f"row {worst}" if array.ndim > 1 else "the vector"
        raise ValueError(f"{name}: {where} sums to {float(sums[worst])!r}, not 1")
    return array


def as_sequence(item, index=0):
    """(speech (T, 6), head (T, 3), eyebrow (T, 6)) from a Streams or a tuple, checked; returns (T, 15)."""
    if isinstance(item, Streams):
        label, arrays = f"sequence {index} ({item.utterance_id})", (item.speech, item.head, item.eyebrow)
    else:
        label, arrays = f"sequence {index}", tuple(item)
        if len(arrays) != 3:
            raise ValueError(f"{label}: expected (speech, head, eyebrow), got {len(arrays)} arrays")
    checked = []
    for (field, width), array in zip(STREAM_SHAPES, arrays):
        array = np.asarray(array, dtype=np.float64)
        if array.ndim != 2 or array.shape[1] != width or len(array) == 0:
            raise ValueError(f"{label}: {field} has shape {array.shape}, expected (T, {width}) with T >= 1")
        if not np.isfinite(array).all():
            raise ValueError(f"{label}: {field} contains NaN or infinite values")
        checked.append(array)
    if len({len(a) for a in checked}) != 1:
        raise ValueError(f"{label}: speech, head and eyebrow lengths differ: {[len(a) for a in checked]}")
    return np.concatenate(checked, axis=1)


def stack_sequences(data):
    """All sequences stacked, (N, 15), and their boundaries ``starts`` (L + 1,)."""
    sequences = [as_sequence(item, i) for i, item in enumerate(data)]
    if not sequences:
        raise ValueError("no training sequences given")
    starts = np.concatenate([[0], np.cumsum([len(s) for s in sequences])]).astype(np.int64)
    return np.concatenate(sequences), starts


def check_speech(speech):
    speech = np.asarray(speech, dtype=np.float64)
    if speech.ndim != 2 or speech.shape[1] != 6 or len(speech) == 0:
        raise ValueError(f"speech has shape {speech.shape}, expected (T, 6) with T >= 1")
    if not np.isfinite(speech).all():
        raise ValueError("speech contains NaN or infinite values")
    return speech


def check_log_observations(log_obs, what, values):
    """Finite input can still overflow the Gaussians' quadratic forms (a 1e160 frame squared is inf):
    a ValueError naming the first such frame, instead of NaN posteriors for the whole sequence."""
    bad = ~np.isfinite(log_obs).all(axis=1)
    if bad.any():
        t = int(np.argmax(bad))
        raise ValueError(f"{what} frame {t} (of {len(log_obs)}) is too far from the training data to evaluate: "
                         f"its log-density overflows (values {np.array2string(values[t], precision=3)})")
    return log_obs


def normalise_rows(counts):
    """Rows of a nonnegative matrix scaled to sum to one; all-zero rows become uniform."""
    counts = np.asarray(counts, dtype=np.float64)
    totals = counts.sum(axis=-1, keepdims=True)
    uniform = np.full_like(counts, 1.0 / counts.shape[-1])
    return np.where(totals > 0, counts / np.where(totals > 0, totals, 1.0), uniform)


def label_transitions(labels, starts, n):
    """Smoothed initial and transition probabilities counted from a hard labelling (N,)."""
    first = np.bincount(labels[starts[:-1]], minlength=n) + 1.0
    inside = np.ones(len(labels), dtype=bool)
    inside[starts[1:] - 1] = False
    counts = np.ones((n, n))
    np.add.at(counts, (labels[:-1][inside[:-1]], labels[1:][inside[:-1]]), 1.0)
    return normalise_rows(first), normalise_rows(counts)


def reestimate_transitions(xi, old):
    """Eq 11 from summed pairwise posteriors (n, n); a state never left keeps its old row."""
    rows = xi.sum(axis=1)
    return np.where(rows[:, None] > 0, xi / np.where(rows > 0, rows, 1.0)[:, None], old)


def sample_chain(startprob, transmat, T, rng):
    states = np.empty(T, dtype=np.int64)
    states[0] = rng.choice(len(startprob), p=startprob)
    for t in range(1, T):
        states[t] = rng.choice(len(startprob), p=transmat[states[t - 1]])
    return states


class FrameOrder:
    """EM on the stacked sequences in their own frame order (``order`` None): for engines whose recursions
    read (N, n_states) rows, which ``frame_order_posteriors`` turns around."""

    order = None

    def __init__(self, starts: np.ndarray):
        self.starts = starts


def frame_order_posteriors(engine, log_obs, plan):
    """An engine's EM posteriors on a FrameOrder plan: (loglik, gamma (n, N), stats) from log_obs (n, N)."""
    loglik, gamma, stats = engine.posteriors(np.ascontiguousarray(log_obs.T), plan.starts, want_stats=True)
    return loglik, gamma.T, stats


class Chain:
    """One ergodic chain: startprob (n,), transmat (n, n) with A[i, j] = P(H_t = j | H_t-1 = i)."""

    def __init__(self, n_states, cluster_columns):
        self.n_states = state_count("n_states", n_states)
        self.cluster_columns = np.asarray(cluster_columns)
        self.startprob_ = np.full(self.n_states, 1.0 / self.n_states)
        self.transmat_ = np.full((self.n_states, self.n_states), 1.0 / self.n_states)

    @property
    def n_parameters(self):
        n = self.n_states
        return (n - 1) + n * (n - 1)

    def initialize(self, Z, starts, rng):
        """k-means on the chain's columns; sets the chain from label counts and returns the labels (N,)."""
        labels = kmeans(Z[:, self.cluster_columns], self.n_states, rng)
        self.startprob_, self.transmat_ = label_transitions(labels, starts, self.n_states)
        return labels

    def posteriors(self, log_obs, starts, want_stats=False):
        """(loglik, gamma (N, n), stats) for the stacked sequences."""
        loglik, gamma, xi, first = kernels.chain_forward_backward(
            log_obs, starts, self.startprob_, self.transmat_, want_stats)
        return loglik, gamma, (xi, first)

    def em_plan(self, starts):
        """The frame order EM keeps for the whole fit (``DBN.fit``): many sequences as the lanes of one
        recursion (kernels.LanePlan), fewer in their own order."""
        return kernels.LanePlan(starts, self.n_states) if len(starts) - 1 >= kernels.LANES else FrameOrder(starts)

    def em_posteriors(self, log_obs, plan):
        """(loglik, gamma (n, N), (xi, first)) in plan's frame order, from log_obs (n, N) in it (overwritten)."""
        if isinstance(plan, FrameOrder):
            return frame_order_posteriors(self, log_obs, plan)
        loglik, gamma, xi, first = plan.forward_backward(log_obs, self.startprob_, self.transmat_)
        return loglik, gamma, (xi, first)

    def forward(self, log_obs, prior=None):
        """(loglik, alpha (T, n)) for one sequence: forward filtering only.

        ``prior`` (n,) replaces ``startprob_`` as P(H_1): the predicted distribution ``alpha_T A`` of an
        earlier chunk continues the filter exactly across chunks (see ``streaming``).
        """
        start = self.startprob_ if prior is None else np.asarray(prior, float)
        return kernels.chain_forward(log_obs, one_sequence(log_obs), start, self.transmat_)

    def predict(self, alpha_last):
        """P(H_t+1 | y_1:t) (n,) from the filtered posterior of the last frame."""
        return np.asarray(alpha_last, float) @ self.transmat_

    def viterbi(self, log_obs):
        with np.errstate(divide="ignore"):
            return kernels.chain_viterbi(log_obs, np.log(self.startprob_), np.log(self.transmat_))

    def update(self, stats):
        """Eqs 10-11."""
        xi, first = stats
        self.startprob_ = first / first.sum()
        self.transmat_ = reestimate_transitions(xi, self.transmat_)

    def sample_states(self, T, rng):
        return sample_chain(self.startprob_, self.transmat_, T, rng)

    def arrays(self):
        return {"startprob": self.startprob_, "transmat": self.transmat_}

    def set_arrays(self, arrays):
        n = self.n_states
        self.startprob_ = check_stochastic("startprob", arrays["startprob"], (n,))
        self.transmat_ = check_stochastic("transmat", arrays["transmat"], (n, n))


def _check_standardisable(X, starts, center, std):
    """Finite training values so large that their squares overflow (|x| > ~1e154) make the per-column
    standard deviation infinite and every later number NaN: name the first such frame instead."""
    if np.isfinite(center).all() and np.isfinite(std).all():
        return
    column = int(np.flatnonzero(~(np.isfinite(center) & np.isfinite(std)))[0])
    frame = int(np.argmax(np.abs(X[:, column])))
    sequence = int(np.searchsorted(starts, frame, side="right") - 1)
    (field, width), offset = next(((f, w), o) for (f, w), o in zip(STREAM_SHAPES, (0, 6, 9)) if column < o + w)
    raise ValueError(f"sequence {sequence}: {field} column {column - offset} frame {frame - starts[sequence]} holds "
                     f"{X[frame, column]:g}, too large to standardise (its square overflows)")


def _monitor(name, iteration, previous, current):
    """EM never lowers the log-likelihood; when it does (beyond rounding), something is wrong: say so."""
    if current < previous - 1e-9 * abs(previous):
        warnings.warn(f"{name}: EM log-likelihood went down at iteration {iteration}: {previous:.6f} -> "
                      f"{current:.6f} (delta {current - previous:.3g})", ConvergenceWarning, stacklevel=4)


def one_sequence(log_obs):
    """``starts`` for a single sequence of len(log_obs) frames."""
    return np.array([0, len(log_obs)], dtype=np.int64)


class DBN(Stored):
    """A hidden-state engine with Gaussian emission blocks, trained by EM with every stream observed.

    Subclasses set ``name``, build ``engine`` and ``blocks`` and report their state counts in ``states``.
    Options: ``n_iter`` EM iterations at most; stop once the log-likelihood changes by at most ``tol`` times
    its magnitude; ``covariance_floor`` is added to every covariance's diagonal in standardised units
    (a fraction of each column's training variance). The seed drives the k-means initialisation.
    """

    name: str = ""  # set by each model class

    def __init__(self, engine, blocks, seed=0, n_iter=100, tol=1e-4, covariance_floor=1e-3):
        self.engine = engine
        self.blocks = blocks
        self.seed = int(seed)
        self.n_iter = int(n_iter)
        self.tol = float(tol)
        self.covariance_floor = float(covariance_floor)
        self.center_ = np.zeros(N_COLUMNS)
        self.scale_ = np.ones(N_COLUMNS)
        self.history_ = []
        self.converged_ = False
        self.fit_seconds_ = 0.0
        self.metadata = {}
        self._speech_cache = None
        self._fitted = False  # set by fit and by loading fitted arrays; synthesize refuses an unfitted model

    # --- structure -----------------------------------------------------------------------------------
    @property
    def states(self):
        raise NotImplementedError

    @property
    def options(self):
        return {"n_iter": self.n_iter, "tol": self.tol, "covariance_floor": self.covariance_floor}

    @property
    def n_parameters(self):
        return self.engine.n_parameters + sum(block.n_parameters for block in self.blocks)

    @property
    def motion_streams(self):
        """Which of ("head", "eyebrow") this model generates."""
        covered = np.concatenate([block.columns for block in self.blocks])
        return tuple(name for name, cols in (("head", HEAD), ("eyebrow", EYEBROW)) if np.isin(cols, covered).all())

    def gaussian(self, block_name):
        """A block's (means (K, d), covars (K, d, d)) in original units."""
        block = next(b for b in self.blocks if b.name == block_name)
        center, scale = self.center_[block.columns], self.scale_[block.columns]
        return center + scale * block.means_, block.covars_ * scale[:, None] * scale[None, :]

    def _log_jacobian(self, blocks, n_frames):
        columns = np.concatenate([block.columns for block in blocks])
        return -n_frames * np.log(self.scale_[columns]).sum()

    def standardise(self, X):
        return (X - self.center_) / self.scale_

    def log_observations(self, Z, blocks=None):
        """log O_t(state) (N, n_states) for standardised data Z (N, 15): Eq 8 with all blocks, Eq 9 with speech ones."""
        blocks = self.blocks if blocks is None else blocks
        return sum(block.state_log_density(block.features(Z)) for block in blocks)

    # --- training ------------------------------------------------------------------------------------
    def fit(self, data: Iterable[Streams | tuple], metadata: dict | None = None) -> "DBN":
        """EM on a list of Streams or (speech (T, 6), head (T, 3), eyebrow (T, 6)) tuples; returns self.

        ``metadata`` (corpus id, speaker, split, ...) is kept and saved with the model.
        """
        # EM's products are tall and thin: a second BLAS thread gains little and, on a shared or busy
        # machine, stalls them (several times slower), while parallel work runs one process per model.
        with threadpool_limits(1, user_api="blas"):
            return self._fit(data, metadata)

    def _fit(self, data, metadata):
        started = time.perf_counter()
        X, starts = stack_sequences(data)
        with np.errstate(over="ignore", invalid="ignore"):
            center, std = X.mean(axis=0), X.std(axis=0)
        _check_standardisable(X, starts, center, std)
        self.center_ = center
        self.scale_ = np.where(std > 0, std, 1.0)
        Z = self.standardise(X)
        plan = self.engine.em_plan(starts)
        # the features, so the densities and posteriors too, stay in the plan's frame order for the whole fit
        order = slice(None) if plan.order is None else plan.order
        features = StackedFeatures(self.blocks, Z[order])
        rng = np.random.default_rng(self.seed)
        labels = self.engine.initialize(Z, starts, rng)
        resp = np.full((len(Z), self.engine.n_states), INIT_SMOOTHING / self.engine.n_states)
        resp[np.arange(len(Z)), labels] += 1.0 - INIT_SMOOTHING
        features.m_step(resp[order].T, self.covariance_floor)
        jacobian = self._log_jacobian(self.blocks, len(Z))
        self.history_, self.converged_ = [], False
        for _ in range(self.n_iter):
            self.history_.append(self.em_step(features, plan) + jacobian)
            if len(self.history_) > 1:
                previous, current = self.history_[-2:]
                _monitor(self.name, len(self.history_) - 1, previous, current)
                if abs(current - previous) <= self.tol * abs(previous):
                    self.converged_ = True
                    break
        self.fit_seconds_ = time.perf_counter() - started
        self._fitted = True
        self.metadata = dict(metadata or {}, n_sequences=len(starts) - 1, n_frames=int(len(Z)))
        return self

    def em_step(self, features, plan):
        """One EM iteration on StackedFeatures of standardised data in the frame order of ``plan`` (the
        engine's ``em_plan``); returns the log-likelihood before it."""
        loglik, gamma, stats = self.engine.em_posteriors(features.log_observations(), plan)
        self.engine.update(stats)
        features.m_step(gamma, self.covariance_floor)
        return float(loglik)

    def score(self, data: Iterable[Streams | tuple]) -> float:
        """Total log-likelihood of fully observed sequences (same input as ``fit``)."""
        X, starts = stack_sequences(data)
        loglik, _, _ = self.engine.posteriors(self.log_observations(self.standardise(X)), starts)
        return float(loglik + self._log_jacobian(self.blocks, len(X)))

    log_likelihood = score

    # --- synthesis -----------------------------------------------------------------------------------
    def speech_blocks(self):
        """The blocks' marginals on the speech columns (O^P, Eq 9): head and eyebrow integrated out."""
        key = [(block.means_, block.covars_) for block in self.blocks]
        cached = self._speech_cache
        if cached is None or any(a is not b or c is not d for (a, c), (b, d) in zip(cached[0], key)):
            marginals = [block.marginal(SPEECH) for block in self.blocks if np.isin(block.columns, SPEECH).any()]
            self._speech_cache = (key, marginals)
        return self._speech_cache[1]

    def speech_log_observations(self, speech: np.ndarray) -> np.ndarray:
        """log O^P_t(state) (T, n_states) of speech (T, 6) in original units (Eq 9)."""
        if not self._fitted:
            raise NotFittedError(f"this {self.name} model is not fitted yet: call fit() or load_model() first")
        speech = check_speech(speech)
        Z = np.zeros((len(speech), N_COLUMNS))
        Z[:, SPEECH] = (speech - self.center_[SPEECH]) / self.scale_[SPEECH]
        with np.errstate(over="ignore", invalid="ignore"):
            log_obs = self.log_observations(Z, self.speech_blocks())
        check_log_observations(log_obs, "speech", speech)
        return log_obs

    def speech_posteriors(self, speech: np.ndarray, causal: bool = False, hard: bool = False) -> np.ndarray:
        """State posteriors (T, n_states) given speech only: smoothed gamma, filtered alpha (causal), or
        the one-hot Viterbi path (hard; with causal, the arg max of the filtered posterior)."""
        log_obs = self.speech_log_observations(speech)
        if hard and not causal:
            path = self.engine.viterbi(log_obs)
        else:
            if causal:
                _, post = self.engine.forward(log_obs)
            else:
                _, post, _ = self.engine.posteriors(log_obs, one_sequence(log_obs))
            if not hard:
                return post
            path = post.argmax(axis=1)
        post = np.zeros((len(speech), self.engine.n_states))
        post[np.arange(len(speech)), path] = 1.0
        return post

    def expected_motion(self, gamma):
        """Eq 15 for each generated stream: sum_i gamma_t(i) mu_i, in original units. dict name -> (T, d)."""
        motion = {}
        for name, cols in (("head", HEAD), ("eyebrow", EYEBROW)):
            for block in self.blocks:
                inside = np.isin(block.columns, cols)
                if inside.any():
                    z = block.component_responsibilities(gamma) @ block.means_[:, inside]
                    motion[name] = self.center_[cols] + self.scale_[cols] * z
        return motion

    def synthesize(self, speech: np.ndarray, causal: bool = False,
                   hard: bool = False) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Head (T, 3) and eyebrow (T, 6) motion from speech (T, 6); a stream the model lacks is None."""
        motion = self.expected_motion(self.speech_posteriors(speech, causal=causal, hard=hard))
        return motion.get("head"), motion.get("eyebrow")

    def sample(self, lengths, rng):
        """Draw sequences from the model: list of (speech (T, 6), head (T, 3), eyebrow (T, 6)), original units."""
        out = []
        for T in lengths:
            states = self.engine.sample_states(int(T), rng)
            Z = np.zeros((int(T), N_COLUMNS))
            for block in self.blocks:
                comps = states if block.state_map is None else block.state_map[states]
                Z[:, block.columns] = block.sample(comps, rng)
            X = self.center_ + self.scale_ * Z
            out.append((X[:, SPEECH], X[:, HEAD], X[:, EYEBROW]))
        return out

    # --- storage -------------------------------------------------------------------------------------
    def arrays(self):
        """Every fitted array, by name (for store.py)."""
        arrays = {f"engine.{k}": v for k, v in self.engine.arrays().items()}
        for block in self.blocks:
            arrays[f"{block.name}.means"] = block.means_
            arrays[f"{block.name}.covars"] = block.covars_
        arrays["center"], arrays["scale"] = self.center_, self.scale_
        arrays["history"] = np.asarray(self.history_, dtype=np.float64)
        return arrays

    def set_arrays(self, arrays):
        """Fitted arrays by name (as ``arrays`` gives them), each checked: shapes, stochastic rows,
        positive-definite covariances. A ValueError names the array that is wrong."""
        missing = sorted(set(self.arrays()) - set(arrays))
        if missing:
            raise ValueError(f"missing array(s) {', '.join(missing)}")
        self.engine.set_arrays({k[len("engine."):]: v for k, v in arrays.items() if k.startswith("engine.")})
        for block in self.blocks:
            block.set_parameters(arrays[f"{block.name}.means"], arrays[f"{block.name}.covars"])
        for name in ("center", "scale"):
            value = np.asarray(arrays[name], dtype=np.float64)
            if value.shape != (N_COLUMNS,) or not np.isfinite(value).all():
                raise ValueError(f"{name} must be {N_COLUMNS} finite numbers, got shape {value.shape}")
        if (np.asarray(arrays["scale"]) <= 0).any():
            raise ValueError("scale must be positive")
        self.center_, self.scale_ = np.asarray(arrays["center"], float), np.asarray(arrays["scale"], float)
        self.history_ = [float(v) for v in arrays["history"]]
        self._fitted = True

    def config(self):
        return {"model": self.name, "states": self.states, "seed": self.seed, "options": self.options,
                "converged": self.converged_, "fit_seconds": self.fit_seconds_, "metadata": self.metadata}

    def set_fit_state(self, config):
        self.converged_, self.fit_seconds_ = config["converged"], config["fit_seconds"]
        self.metadata = config["metadata"]
