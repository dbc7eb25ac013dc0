"""Forward-backward, filtering and Viterbi against brute-force enumeration over every state path."""
import itertools

import numpy as np
import pytest
from hmmlearn.hmm import GaussianHMM
from scipy.linalg import block_diag
from scipy.special import logsumexp
from scipy.stats import multivariate_normal

from synthesis.models import kernels, make_model
from synthesis.models.hmm import EYEBROW, HEAD, SPEECH
from synthesis.models.jdbn1 import FactorialChain

from .conftest import TINY, random_sequences, randomise

ALL = np.arange(15)


def log_prior(model, paths):
    """log P(path) for paths (P, T), written out from the chain definitions."""
    eng = model.engine
    if isinstance(eng, FactorialChain):
        h, e = paths // eng.ne, paths % eng.ne
        return (np.log(eng.pi_h_[h[:, 0]]) + np.log(eng.pi_e_[e[:, 0]])
                + np.log(eng.a_h_[h[:, :-1], h[:, 1:]]).sum(1) + np.log(eng.a_e_[e[:, :-1], e[:, 1:]]).sum(1))
    return np.log(eng.startprob_[paths[:, 0]]) + np.log(eng.transmat_[paths[:, :-1], paths[:, 1:]]).sum(1)


def log_obs(model, X, columns):
    """log P(observed columns of x_t | state) (T, n_states) in original units, via scipy."""
    out = np.zeros((len(X), model.engine.n_states))
    for block in model.blocks:
        keep = np.isin(block.columns, columns)
        if not keep.any():
            continue
        c, s = model.center_[block.columns], model.scale_[block.columns]
        for state in range(model.engine.n_states):
            k = state if block.state_map is None else block.state_map[state]
            mean = c + s * block.means_[k]
            cov = block.covars_[k] * np.outer(s, s)
            out[:, state] += multivariate_normal(mean[keep], cov[np.ix_(keep, keep)]).logpdf(X[:, block.columns[keep]])
    return out


def enumerate_posteriors(model, X, columns):
    """(loglik, gamma (T, n), pairwise (T-1, n, n)) by summing over all n**T paths."""
    lo = log_obs(model, X, columns)
    T, n = lo.shape
    paths = np.array(list(itertools.product(range(n), repeat=T)))
    logp = log_prior(model, paths) + lo[np.arange(T), paths].sum(1)
    loglik = logsumexp(logp)
    w = np.exp(logp - loglik)
    gamma = np.zeros((T, n))
    pair = np.zeros((max(T - 1, 0), n, n))
    for t in range(T):
        np.add.at(gamma[t], paths[:, t], w)
        if t < T - 1:
            np.add.at(pair[t], (paths[:, t], paths[:, t + 1]), w)
    return loglik, gamma, pair, paths[np.argmax(logp)]


def sample_X(model, rng, T):
    return model.center_ + model.scale_ * rng.normal(size=(T, 15))


def as_tuple(X):
    return X[:, SPEECH], X[:, HEAD], X[:, EYEBROW]


def motion_means(model, name):
    """Per-state means of a motion stream in original units, (n_states, d)."""
    cols = HEAD if name == "head" else EYEBROW
    for block in model.blocks:
        keep = np.isin(block.columns, cols)
        if keep.any():
            k = np.arange(model.engine.n_states) if block.state_map is None else block.state_map
            return model.center_[cols] + model.scale_[cols] * block.means_[k][:, keep]


@pytest.mark.parametrize("name", sorted(TINY))
def test_full_observation_posteriors_match_enumeration(name, tiny_model):
    model = tiny_model(name, seed=1)
    rng = np.random.default_rng(2)
    sequences = [sample_X(model, rng, 4), sample_X(model, rng, 3)]
    brute = [enumerate_posteriors(model, X, ALL) for X in sequences]
    X = np.concatenate(sequences)
    starts = np.array([0, 4, 7])
    loglik, gamma, stats = model.engine.posteriors(model.log_observations(model.standardise(X)), starts, True)
    assert model.score([as_tuple(s) for s in sequences]) == pytest.approx(sum(b[0] for b in brute), rel=1e-10)
    np.testing.assert_allclose(gamma, np.concatenate([b[1] for b in brute]), atol=1e-10)
    pair = sum(b[2].sum(0) for b in brute)
    first = sum(b[1][0] for b in brute)
    if isinstance(model.engine, FactorialChain):
        nh, ne = model.engine.nh, model.engine.ne
        xi_h, xi_e, first_joint = stats
        np.testing.assert_allclose(xi_h, pair.reshape(nh, ne, nh, ne).sum((1, 3)), atol=1e-10)
        np.testing.assert_allclose(xi_e, pair.reshape(nh, ne, nh, ne).sum((0, 2)), atol=1e-10)
        np.testing.assert_allclose(first_joint, first, atol=1e-10)
    else:
        xi, first_chain = stats
        np.testing.assert_allclose(xi, pair, atol=1e-10)
        np.testing.assert_allclose(first_chain, first, atol=1e-10)


@pytest.mark.parametrize("name", sorted(TINY))
def test_speech_only_synthesis_matches_enumeration(name, tiny_model):
    """O^P (Eq 9) observes speech only; the output is Eq 15 with the smoothed posteriors."""
    model = tiny_model(name, seed=3)
    X = sample_X(model, np.random.default_rng(4), 4)
    _, gamma, _, best = enumerate_posteriors(model, X, SPEECH)
    np.testing.assert_allclose(model.speech_posteriors(X[:, SPEECH]), gamma, atol=1e-10)
    soft = dict(zip(("head", "eyebrow"), model.synthesize(X[:, SPEECH])))
    hard = dict(zip(("head", "eyebrow"), model.synthesize(X[:, SPEECH], hard=True)))
    for stream in model.motion_streams:
        means = motion_means(model, stream)
        np.testing.assert_allclose(soft[stream], gamma @ means, atol=1e-9)
        np.testing.assert_allclose(hard[stream], means[best], atol=1e-12)


@pytest.mark.parametrize("name", sorted(TINY))
def test_causal_mode_is_normalised_forward_filtering(name, tiny_model):
    model = tiny_model(name, seed=5)
    X = sample_X(model, np.random.default_rng(6), 4)
    filtered = np.array([enumerate_posteriors(model, X[:t + 1], SPEECH)[1][t] for t in range(len(X))])
    alpha = model.speech_posteriors(X[:, SPEECH], causal=True)
    np.testing.assert_allclose(alpha, filtered, atol=1e-10)
    causal = dict(zip(("head", "eyebrow"), model.synthesize(X[:, SPEECH], causal=True)))
    causal_hard = dict(zip(("head", "eyebrow"), model.synthesize(X[:, SPEECH], causal=True, hard=True)))
    for stream in model.motion_streams:
        means = motion_means(model, stream)
        np.testing.assert_allclose(causal[stream], filtered @ means, atol=1e-9)
        np.testing.assert_allclose(causal_hard[stream], means[filtered.argmax(1)], atol=1e-12)


def test_factorial_engine_equals_single_chain_on_kronecker_product():
    rng = np.random.default_rng(7)
    engine = FactorialChain(8, 10)
    engine.pi_h_, engine.pi_e_ = rng.dirichlet(np.ones(8)), rng.dirichlet(np.ones(10))
    engine.a_h_, engine.a_e_ = rng.dirichlet(np.ones(8), size=8), rng.dirichlet(np.ones(10), size=10)
    log_obs_ = rng.normal(scale=3.0, size=(500, 80))
    starts = np.array([0, 120, 121, 500])
    startprob, transmat = engine.joint()
    ll, gamma, (xi_h, xi_e, first) = engine.posteriors(log_obs_, starts, want_stats=True)
    ll_ref, gamma_ref, xi_ref, first_ref = kernels.chain_forward_backward(log_obs_, starts, startprob, transmat, True)
    assert ll == pytest.approx(ll_ref, rel=1e-12)
    np.testing.assert_allclose(gamma, gamma_ref, atol=1e-10)
    np.testing.assert_allclose(xi_h, xi_ref.reshape(8, 10, 8, 10).sum((1, 3)), rtol=1e-9)
    np.testing.assert_allclose(xi_e, xi_ref.reshape(8, 10, 8, 10).sum((0, 2)), rtol=1e-9)
    np.testing.assert_allclose(first, first_ref, atol=1e-12)
    path = engine.viterbi(log_obs_)
    np.testing.assert_array_equal(path, kernels.chain_viterbi(log_obs_, np.log(startprob), np.log(transmat)))


@pytest.mark.parametrize("name", ["jdbn3", "jdbn1"])
def test_long_sequences_stay_finite(name, tiny_model):
    model = tiny_model(name, seed=8)
    rng = np.random.default_rng(9)
    speech = model.center_[SPEECH] + model.scale_[SPEECH] * rng.normal(scale=30.0, size=(12000, 6))
    for causal in (False, True):
        post = model.speech_posteriors(speech, causal=causal)
        assert np.isfinite(post).all()
        np.testing.assert_allclose(post.sum(1), 1.0)
        head, eyebrow = model.synthesize(speech, causal=causal)
        assert np.isfinite(head).all() and np.isfinite(eyebrow).all()
    X = sample_X(model, rng, 12000)
    assert np.isfinite(model.score([as_tuple(X)]))


def test_many_sequences_match_enumeration():
    """Eight or more sequences take the kernel that advances them together (kernels.LANES); lengths 1 to 4,
    so sequences end at different steps of the shared recursion."""
    model = randomise(make_model("jdbn3", seed=10, **TINY["jdbn3"]), np.random.default_rng(10))
    rng = np.random.default_rng(11)
    sequences = [sample_X(model, rng, T) for T in (4, 1, 3, 2, 4, 1, 2, 3, 4)]
    assert len(sequences) >= kernels.LANES
    brute = [enumerate_posteriors(model, X, ALL) for X in sequences]
    X = np.concatenate(sequences)
    starts = np.concatenate([[0], np.cumsum([len(s) for s in sequences])])
    loglik, gamma, (xi, first) = model.engine.posteriors(model.log_observations(model.standardise(X)), starts, True)
    assert model.score([as_tuple(s) for s in sequences]) == pytest.approx(sum(b[0] for b in brute), rel=1e-10)
    np.testing.assert_allclose(gamma, np.concatenate([b[1] for b in brute]), atol=1e-10)
    np.testing.assert_allclose(xi, sum(b[2].sum(0) for b in brute), atol=1e-10)
    np.testing.assert_allclose(first, sum(b[1][0] for b in brute), atol=1e-10)


@pytest.mark.parametrize("n_states", [1, 2, 4, 5, 6, 7])
def test_many_sequences_equal_one_at_a_time(n_states):
    """The batched recursion does each sequence's arithmetic in the scalar kernel's order. (It mixes three
    states' rows at a time and pairs two rows of the pairwise sums: counts of states that leave one or two
    rows over take the remaining paths.)"""
    rng = np.random.default_rng(12)
    lengths = np.array([300, 1, 57, 300, 2, 129, 88, 17, 250, 5, 300, 64])
    starts = np.concatenate([[0], np.cumsum(lengths)])
    log_obs_ = rng.normal(scale=4.0, size=(starts[-1], n_states))
    startprob, transmat = rng.dirichlet(np.ones(n_states)), rng.dirichlet(np.ones(n_states), size=n_states)
    ll, gamma, xi, first = kernels.chain_forward_backward(log_obs_, starts, startprob, transmat, True)
    parts = [kernels.chain_forward_backward(log_obs_[a:b], np.array([0, b - a]), startprob, transmat, True)
             for a, b in zip(starts[:-1], starts[1:])]
    assert ll == pytest.approx(sum(p[0] for p in parts), rel=1e-14)
    np.testing.assert_array_equal(gamma, np.concatenate([p[1] for p in parts]))
    np.testing.assert_allclose(xi, sum(p[2] for p in parts), rtol=1e-13)
    np.testing.assert_allclose(first, sum(p[3] for p in parts), rtol=1e-14)
    # the pairwise sums are taken inside the recursion (kernels._pair_sums), only when asked for
    ll_, gamma_, xi_, first_ = kernels.chain_forward_backward(log_obs_, starts, startprob, transmat, False)
    assert ll_ == ll and not xi_.any()
    np.testing.assert_array_equal(gamma_, gamma)
    np.testing.assert_array_equal(first_, first)


def test_a_lane_plans_work_arrays_carry_nothing_between_calls():
    """EM keeps one LanePlan, and so its work arrays, for the whole fit: a call after calls on other values
    gives exactly what a fresh plan gives."""
    rng = np.random.default_rng(14)
    lengths = np.array([40, 3, 40, 17, 25, 1, 40, 9, 33])
    starts = np.concatenate([[0], np.cumsum(lengths)])
    cases = [(rng.normal(scale=4.0, size=(starts[-1], 5)), rng.dirichlet(np.ones(5)), rng.dirichlet(np.ones(5), size=5))
             for _ in range(4)]

    def run(plan, case):
        return plan.forward_backward(np.ascontiguousarray(case[0][plan.order].T), case[1], case[2])

    expected = [run(kernels.LanePlan(starts, 5), case) for case in cases]
    kept = kernels.LanePlan(starts, 5)
    for case, want in zip(cases + cases[::-1], expected + expected[::-1]):
        got = run(kept, case)
        assert got[0] == want[0]
        for a, b in zip(got[1:], want[1:]):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="C-contiguous"):   # its kernels write through flat views
        kept.forward_backward(np.asfortranarray(cases[0][0][kept.order].T), cases[0][1], cases[0][2])


def test_em_in_the_lanes_order_equals_em_in_the_sequences_order(monkeypatch):
    """With LANES or more sequences EM keeps the features, densities and posteriors in the lanes' order
    (kernels.LanePlan) for the whole fit; made to keep the sequences' own order, it fits the same model."""
    from synthesis.models.hmm import FrameOrder

    rng = np.random.default_rng(15)
    data = random_sequences(rng, rng.integers(20, 120, size=12))
    lanes = make_model("jdbn3", n_states=4, n_iter=6, tol=0, seed=0)
    assert isinstance(lanes.engine.em_plan(np.cumsum([0] + [len(d[0]) for d in data])), kernels.LanePlan)
    lanes.fit(data)
    frames = make_model("jdbn3", n_states=4, n_iter=6, tol=0, seed=0)
    monkeypatch.setattr(frames.engine, "em_plan", FrameOrder)
    frames.fit(data)
    assert len(lanes.history_) == len(frames.history_) == 6
    np.testing.assert_allclose(lanes.history_, frames.history_, rtol=1e-12)
    np.testing.assert_allclose(lanes.engine.transmat_, frames.engine.transmat_, rtol=1e-9, atol=1e-12)
    for a, b in zip(lanes.blocks, frames.blocks):
        np.testing.assert_allclose(a.means_, b.means_, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(a.covars_, b.covars_, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("implementation", ["log", "scaling"])
@pytest.mark.parametrize("n_sequences", [1, 12])
def test_jdbn3_likelihood_equals_hmmlearn(implementation, n_sequences):
    """jDBN-3 is a GaussianHMM whose covariances are block-diagonal (speech | head and eyebrow)."""
    rng = np.random.default_rng(13)
    data = random_sequences(rng, rng.integers(50, 200, size=n_sequences))
    model = make_model("jdbn3", n_states=4, n_iter=5, seed=0).fit(data)
    reference = GaussianHMM(4, covariance_type="full", init_params="", implementation=implementation)
    reference.startprob_, reference.transmat_ = model.engine.startprob_, model.engine.transmat_
    (mean_s, cov_s), (mean_m, cov_m) = model.gaussian("speech"), model.gaussian("head_eyebrow")
    reference.means_ = np.hstack([mean_s, mean_m])
    reference.covars_ = np.stack([block_diag(a, b) for a, b in zip(cov_s, cov_m)])
    reference.n_features = 15
    X = np.concatenate([np.hstack(item) for item in data])
    expected = reference.score(X, [len(item[0]) for item in data])
    assert model.score(data) == pytest.approx(expected, rel=2e-15, abs=0)
