"""Benchmark of the DBN engines against named baselines measured in the same run (issue 3).

  1. jDBN-3 EM seconds per iteration vs hmmlearn GaussianHMM(covariance_type='full'), 12 states, 15-D,
     in its default log mode and in scaling mode; and vs the iteration's arithmetic floor: its flops
     (log-densities, forward-backward, M step) at this thread's measured GEMM rate.
  2. jDBN-3 inference (speech only, Eq 15) per 600-frame utterance vs hmmlearn predict_proba on the
     same model's speech marginal (6-D), plus the same Eq 15 product.
  3. jDBN-1 inference per 600 frames: the Kronecker factorial engine vs a naive single chain over the
     80 joint states with the 80x80 matrix kron(A_h, A_e) (the same compiled kernel otherwise).

The data are SYNTHETIC random sequences (313 sequences, about 188k frames, from a random 12-state
switching Gaussian process), not IEMOCAP. Everything runs under threadpool_limits(1); figures are medians
of per-thread CPU time (see median_time), both sides measured the same way.
Usage: python bench/bench_models.py [--quick]
"""
import argparse
import copy
import statistics
import time

import numpy as np
from hmmlearn.hmm import GaussianHMM
from threadpoolctl import threadpool_limits

from synthesis.models import kernels, make_model
from synthesis.models.gaussian import StackedFeatures
from synthesis.models.hmm import Chain, stack_sequences


def synthetic_sequences(rng, n_sequences, mean_length, n_states=12):
    """Sequences switching between random full-covariance Gaussians; list of (speech, head, eyebrow)."""
    means = rng.normal(scale=2.0, size=(n_states, 15))
    chols = np.linalg.cholesky(np.stack([w @ w.T / 15 + 0.2 * np.eye(15)
                                         for w in rng.normal(size=(n_states, 15, 15))]))
    data = []
    for T in rng.integers(mean_length // 2, 3 * mean_length // 2 + 1, size=n_sequences):
        durations = rng.geometric(1 / 40, size=T)
        states = np.repeat(rng.integers(n_states, size=T), durations)[:T]
        X = means[states] + np.einsum("tij,tj->ti", chols[states], rng.standard_normal((T, 15)))
        data.append((X[:, :6], X[:, 6:9], X[:, 9:]))
    return data


def median_time(fn, repeats):
    """Median CPU seconds of this thread per call. Everything here is single-threaded, so on an idle machine
    this equals wall time, and on a shared one it leaves out the time other processes held the core."""
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        fn()
        times.append(time.thread_time() - start)
    return statistics.median(times)


def gemm_flops_per_second(repeats, n=1000):
    """The machine's double-precision GEMM rate on this thread (n x n times n x n, 2 n^3 flops): the
    fastest of ``repeats`` products, since a floor is what the machine can do (the median of five varied
    from 56 to 69 GFLOP/s between runs on a shared machine, and the floor with it)."""
    a, b = np.random.default_rng(3).random((2, n, n))
    a @ b
    best = min(median_time(lambda: a @ b, 1) for _ in range(repeats))
    return 2.0 * n ** 3 / best


def em_flops(model, features, n_frames):
    """Arithmetic of one jDBN-3 EM iteration: {part: flops}. Log-densities and M step are one product of the
    quadratic features with the weights (resp. the posteriors) per block group; forward, backward and the
    pairwise sums are K^2 multiply-adds per frame each."""
    n_states = model.engine.n_states
    per_frame = sum(int(offsets[-1]) * len(group[0].means_) for group, offsets in features.layout())
    return {"log-densities": 2.0 * n_frames * per_frame,
            "forward-backward": 3 * 2.0 * n_frames * n_states ** 2,
            "M step": 2.0 * n_frames * per_frame + n_frames * n_states}


def hmmlearn_seconds_per_iteration(warm, X, lengths, iterations, repeats, implementation):
    """A fresh GaussianHMM with n_iter set (set_params on a fitted one leaves monitor_.n_iter behind, so fit
    stopped after one iteration), started from warm's parameters; checks it ran every iteration asked for."""
    def run():
        model = GaussianHMM(warm.n_components, covariance_type="full", n_iter=iterations, tol=-np.inf,
                            init_params="", implementation=implementation)
        model.startprob_, model.transmat_ = warm.startprob_, warm.transmat_
        model.means_, model.covars_ = warm.means_, warm.covars_
        model.fit(X, lengths)
        assert model.monitor_.iter == iterations == len(model.monitor_.history), \
            f"hmmlearn ({implementation}) ran {model.monitor_.iter} of {iterations} EM iterations"
    return median_time(run, repeats) / iterations


def em_seconds_per_iteration(data, iterations, repeats):
    """jDBN-3 EM vs hmmlearn (log and scaling modes), each started from fitted parameters so only EM is timed.

    Returns {"ours", "parts" (seconds per part of our EM step), "flops", "hmmlearn log", "hmmlearn scaling"}."""
    model = make_model("jdbn3", seed=0, n_iter=1).fit(data)
    X, starts = stack_sequences(data)
    plan = model.engine.em_plan(starts)   # as fit lays out the frames, for all its iterations
    assert isinstance(plan, kernels.LanePlan)
    features = StackedFeatures(model.blocks, model.standardise(X)[plan.order])
    model.em_step(features, plan)   # compile and warm caches
    out = {"ours": median_time(lambda: model.em_step(features, plan), repeats * iterations)}
    engine = model.engine
    # the forward-backward overwrites the densities it is given: one copy per timed call, made beforehand
    copies = [features.log_observations().copy() for _ in range(repeats + 1)]
    gamma = plan.forward_backward(copies.pop(), engine.startprob_, engine.transmat_)[1].copy()
    out["parts"] = {
        "log-densities": median_time(features.log_observations, repeats),
        "forward-backward": median_time(lambda: plan.forward_backward(copies.pop(), engine.startprob_,
                                                                      engine.transmat_), repeats),
        # (the M step's result replaces the model's parameters; EM is timed already)
        "M step": median_time(lambda: features.m_step(gamma, model.covariance_floor), repeats)}
    out["flops"] = em_flops(model, features, len(X))

    lengths = np.diff(starts)
    warm = GaussianHMM(12, covariance_type="full", n_iter=1, random_state=0).fit(X, lengths)
    for implementation in ("log", "scaling"):
        out[f"hmmlearn {implementation}"] = hmmlearn_seconds_per_iteration(
            warm, X, lengths, iterations, repeats, implementation)
    return out


def jdbn3_inference_ms(model, speech, repeats):
    means_z = model.blocks[1].means_
    marginal = GaussianHMM(model.engine.n_states, covariance_type="full")
    marginal.startprob_, marginal.transmat_ = model.engine.startprob_, model.engine.transmat_
    marginal.means_, marginal.covars_ = model.gaussian("speech")
    marginal.n_features = 6
    center, scale = model.center_[6:], model.scale_[6:]

    def theirs():
        return center + scale * (marginal.predict_proba(speech) @ means_z)

    np.testing.assert_allclose(theirs(), np.hstack(model.synthesize(speech)), atol=1e-6)
    return (1e3 * median_time(lambda: model.synthesize(speech), repeats),
            1e3 * median_time(theirs, repeats))


def jdbn1_inference_ms(model, speech, repeats):
    """((synthesis, engine only) Kronecker, (synthesis, engine only) naive 80x80), ms per call."""
    naive = copy.deepcopy(model)
    naive.engine = Chain(model.engine.n_states, [])
    naive.engine.startprob_, naive.engine.transmat_ = model.engine.joint()
    for a, b in zip(model.synthesize(speech), naive.synthesize(speech)):
        np.testing.assert_allclose(a, b, atol=1e-8)
    Z = np.zeros((len(speech), 15))
    Z[:, :6] = model.standardise(np.hstack([speech, np.zeros((len(speech), 9))]))[:, :6]
    log_obs = model.log_observations(Z, model.speech_blocks())
    starts = np.array([0, len(speech)])
    return tuple((1e3 * median_time(lambda: m.synthesize(speech), repeats),
                  1e3 * median_time(lambda: m.engine.posteriors(log_obs, starts), repeats)) for m in (model, naive))


def factorial_engine_ms(n_head, n_eyebrow, frames, repeats):
    """(Kronecker, naive) forward-backward ms on random parameters, to show how the gap grows with the grid."""
    rng = np.random.default_rng(2)
    engine = make_model("jdbn1", n_head=n_head, n_eyebrow=n_eyebrow).engine
    engine.set_arrays({"pi_h": rng.dirichlet(np.ones(n_head)), "a_h": rng.dirichlet(np.ones(n_head), n_head),
                       "pi_e": rng.dirichlet(np.ones(n_eyebrow)), "a_e": rng.dirichlet(np.ones(n_eyebrow), n_eyebrow)})
    naive = Chain(engine.n_states, [])
    naive.startprob_, naive.transmat_ = engine.joint()
    log_obs = rng.normal(scale=3.0, size=(frames, engine.n_states))
    starts = np.array([0, frames])
    return tuple(1e3 * median_time(lambda: e.posteriors(log_obs, starts), repeats) for e in (engine, naive))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="40 sequences and fewer repeats (smoke run)")
    args = parser.parse_args(argv)
    n_sequences, iterations, repeats = (40, 2, 2) if args.quick else (313, 3, 3)
    rng = np.random.default_rng(0)
    data = synthetic_sequences(rng, n_sequences, 600)
    frames = sum(len(seq[0]) for seq in data)
    print(f"synthetic random data: {n_sequences} sequences, {frames} frames, 15-D; threadpool_limits(1); "
          "medians of thread CPU time")
    with threadpool_limits(1):
        # The GEMM rate before and after EM, the faster taken: on a shared machine one reading can fall in
        # a slow stretch (32.9 against 46.6 GFLOP/s in two runs with the same EM time) and flatter the ratio.
        before = gemm_flops_per_second(9)
        em = em_seconds_per_iteration(data, iterations, repeats)
        after = gemm_flops_per_second(9)
        rate = max(before, after)
        ours = em["ours"]
        floor = sum(em["flops"].values()) / rate
        print(f"jDBN-3 EM (12 states): {ours:.3f} s/iter; hmmlearn GaussianHMM(full, 15-D): "
              f"{em['hmmlearn log']:.3f} s/iter in log mode (speed-up {em['hmmlearn log'] / ours:.1f}x), "
              f"{em['hmmlearn scaling']:.3f} s/iter in scaling mode ({em['hmmlearn scaling'] / ours:.1f}x)")
        print(f"arithmetic floor at this thread's GEMM rate ({rate / 1e9:.1f} GFLOP/s, 1000^3; the faster of "
              f"{before / 1e9:.1f} before and {after / 1e9:.1f} after EM): "
              f"{1e3 * floor:.1f} ms/iter; jDBN-3 EM is {ours / floor:.2f}x the floor (target < 2.5x)")
        for part, flops in em["flops"].items():
            print(f"  {part}: {1e3 * em['parts'][part]:.1f} ms, {flops / 1e6:.0f} Mflop, "
                  f"{em['parts'][part] * rate / flops:.1f}x its floor")

        speech = synthetic_sequences(np.random.default_rng(1), 1, 600)[0][0][:600]
        speech = np.resize(speech, (600, 6))
        jdbn3 = make_model("jdbn3", seed=0, n_iter=5).fit(data[:40])
        ours, theirs = jdbn3_inference_ms(jdbn3, speech, 50 if args.quick else 200)
        print(f"jDBN-3 inference: {ours:.3f} ms/600 frames; hmmlearn predict_proba + Eq 15: {theirs:.3f} ms; "
              f"speed-up {theirs / ours:.1f}x (target <= 0.5 ms)")

        jdbn1 = make_model("jdbn1", seed=0, n_iter=3).fit(data[:20])
        ours, naive = jdbn1_inference_ms(jdbn1, speech, 20 if args.quick else 100)
        print(f"jDBN-1 inference (8x10 states): Kronecker engine {ours[0]:.3f} ms/600 frames; naive 80x80 engine "
              f"{naive[0]:.3f} ms; speed-up {naive[0] / ours[0]:.1f}x (target <= 3 ms)")
        print(f"jDBN-1 forward-backward alone: Kronecker {ours[1]:.3f} ms; naive 80x80 {naive[1]:.3f} ms; "
              f"speed-up {naive[1] / ours[1]:.1f}x")
        ours, naive = factorial_engine_ms(16, 16, 600, 10 if args.quick else 30)
        print(f"jDBN-1 forward-backward at 16x16 states (random parameters): Kronecker {ours:.3f} ms; "
              f"naive 256x256 {naive:.3f} ms; speed-up {naive / ours:.1f}x")


if __name__ == "__main__":
    main()
