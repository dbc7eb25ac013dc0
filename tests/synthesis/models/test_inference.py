"""Forward-backward, filtering and Viterbi against brute-force enumeration over every state path."""
import itertools

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import multivariate_normal

from synthesis.models import kernels
from synthesis.models.hmm import EYEBROW, HEAD, SPEECH
from synthesis.models.jdbn1 import FactorialChain

from .conftest import TINY

ALL = np.arange(15)


def log_prior(model, paths):
    """log P(path) for paths (P, T), written out from the chain definitions."""
    eng = model.engine
    if isinstance(eng, FactorialChain):
        h, e = paths // eng.ne, paths % eng.ne
        return (np.log(eng.pi_h[h[:, 0]]) + np.log(eng.pi_e[e[:, 0]])
                + np.log(eng.a_h[h[:, :-1], h[:, 1:]]).sum(1) + np.log(eng.a_e[e[:, :-1], e[:, 1:]]).sum(1))
    return np.log(eng.startprob[paths[:, 0]]) + np.log(eng.transmat[paths[:, :-1], paths[:, 1:]]).sum(1)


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
            mean = c + s * block.means[k]
            cov = block.covars[k] * np.outer(s, s)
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
            return model.center_[cols] + model.scale_[cols] * block.means[k][:, keep]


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
    engine.pi_h, engine.pi_e = rng.dirichlet(np.ones(8)), rng.dirichlet(np.ones(10))
    engine.a_h, engine.a_e = rng.dirichlet(np.ones(8), size=8), rng.dirichlet(np.ones(10), size=10)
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
