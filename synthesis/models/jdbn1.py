"""jDBN-1 (Fig. 4(c)): a factorial HMM with chains H_h (nh states) and H_e (ne states).

Speech comes from one Gaussian per joint state (H_h, H_e), head from H_h only, eyebrow from H_e only.
Inference is exact over the nh*ne joint states; the joint transition kron(A_h, A_e) is applied as two small
products per frame (alpha_{t+1} = (A_h^T alpha_t A_e) .* O_{t+1}) and never formed. EM is exact as well:
each chain's initial and transition probabilities come from that chain's own pairwise marginals.
"""
import numpy as np

from . import kernels
from .gaussian import GaussianBlock
from .hmm import (DBN, EYEBROW, HEAD, SPEECH, FrameOrder, check_stochastic, frame_order_posteriors, label_transitions,
                  one_sequence, reestimate_transitions, sample_chain, state_count)
from .kmeans import kmeans


class FactorialChain:
    """Two independent ergodic chains; joint state i * ne + j. pi_h (nh,), A_h (nh, nh), pi_e (ne,), A_e (ne, ne)."""

    def __init__(self, n_head, n_eyebrow):
        self.nh, self.ne = state_count("n_head", n_head), state_count("n_eyebrow", n_eyebrow)
        self.pi_h_ = np.full(self.nh, 1.0 / self.nh)
        self.a_h_ = np.full((self.nh, self.nh), 1.0 / self.nh)
        self.pi_e_ = np.full(self.ne, 1.0 / self.ne)
        self.a_e_ = np.full((self.ne, self.ne), 1.0 / self.ne)

    @property
    def n_states(self):
        return self.nh * self.ne

    @property
    def n_parameters(self):
        return sum((n - 1) + n * (n - 1) for n in (self.nh, self.ne))

    @property
    def head_map(self):
        return np.arange(self.n_states) // self.ne

    @property
    def eyebrow_map(self):
        return np.arange(self.n_states) % self.ne

    def initialize(self, Z, starts, rng):
        """k-means on (speech, head) for H_h and on (speech, eyebrow) for H_e; returns joint labels (N,)."""
        head = kmeans(Z[:, np.concatenate([SPEECH, HEAD])], self.nh, rng)
        eyebrow = kmeans(Z[:, np.concatenate([SPEECH, EYEBROW])], self.ne, rng)
        self.pi_h_, self.a_h_ = label_transitions(head, starts, self.nh)
        self.pi_e_, self.a_e_ = label_transitions(eyebrow, starts, self.ne)
        return head * self.ne + eyebrow

    def posteriors(self, log_obs, starts, want_stats=False):
        loglik, gamma, xi_h, xi_e, first = kernels.factorial_forward_backward(
            log_obs, starts, self.pi_h_, self.a_h_, self.pi_e_, self.a_e_, want_stats)
        return loglik, gamma, (xi_h, xi_e, first)

    def em_plan(self, starts):
        return FrameOrder(starts)

    def em_posteriors(self, log_obs, plan):
        return frame_order_posteriors(self, log_obs, plan)

    def forward(self, log_obs):
        return kernels.factorial_forward(log_obs, one_sequence(log_obs), self.pi_h_, self.a_h_, self.pi_e_, self.a_e_)

    def viterbi(self, log_obs):
        with np.errstate(divide="ignore"):
            return kernels.factorial_viterbi(log_obs, np.log(self.pi_h_), np.log(self.a_h_),
                                             np.log(self.pi_e_), np.log(self.a_e_))

    def update(self, stats):
        xi_h, xi_e, first = stats
        first = first.reshape(self.nh, self.ne)
        self.pi_h_ = first.sum(axis=1) / first.sum()
        self.pi_e_ = first.sum(axis=0) / first.sum()
        self.a_h_ = reestimate_transitions(xi_h, self.a_h_)
        self.a_e_ = reestimate_transitions(xi_e, self.a_e_)

    def joint(self):
        """The equivalent single chain (startprob (nh*ne,), transmat (nh*ne, nh*ne)); for tests and benchmarks."""
        return np.kron(self.pi_h_, self.pi_e_), np.kron(self.a_h_, self.a_e_)

    def sample_states(self, T, rng):
        return sample_chain(self.pi_h_, self.a_h_, T, rng) * self.ne + sample_chain(self.pi_e_, self.a_e_, T, rng)

    def arrays(self):
        return {"pi_h": self.pi_h_, "a_h": self.a_h_, "pi_e": self.pi_e_, "a_e": self.a_e_}

    def set_arrays(self, arrays):
        nh, ne = self.nh, self.ne
        self.pi_h_, self.a_h_ = check_stochastic("pi_h", arrays["pi_h"], (nh,)), check_stochastic("a_h", arrays["a_h"], (nh, nh))
        self.pi_e_, self.a_e_ = check_stochastic("pi_e", arrays["pi_e"], (ne,)), check_stochastic("a_e", arrays["a_e"], (ne, ne))


class JDBN1(DBN):
    name = "jdbn1"

    def __init__(self, n_head=8, n_eyebrow=10, seed=0, **options):
        engine = FactorialChain(n_head, n_eyebrow)
        blocks = [GaussianBlock("speech", SPEECH, engine.n_states),
                  GaussianBlock("head", HEAD, engine.nh, state_map=engine.head_map),
                  GaussianBlock("eyebrow", EYEBROW, engine.ne, state_map=engine.eyebrow_map)]
        super().__init__(engine, blocks, seed=seed, **options)

    @property
    def states(self):
        return {"n_head": self.engine.nh, "n_eyebrow": self.engine.ne}
