"""Full-covariance Gaussian emission blocks and their sufficient statistics.

A block models some columns of the stacked observation [speech | head | eyebrow] with one Gaussian per
component; ``state_map`` says which component each hidden state uses (the identity for one chain, the head
or eyebrow index for jDBN-1). A block's log-densities for all frames are one matrix product of the
quadratic features phi(z) = [z, z_a z_b (a <= b)] with per-component weights, and its M step (Eqs 13-14) is
the product of the responsibilities with the same features, so EM touches each frame through BLAS only.
Data reaching a block is standardised (see ``DBN``), which keeps the expanded quadratic form well conditioned.
"""
import numpy as np

from . import kernels

LOG_2PI = np.log(2.0 * np.pi)


def n_gaussian_parameters(dim):
    """d means plus d(d+1)/2 covariance entries."""
    return dim + dim * (dim + 1) // 2


class GaussianBlock:
    """Gaussians over ``columns`` of the observation; means (K, d), covars (K, d, d)."""

    def __init__(self, name, columns, n_components, state_map=None):
        self.name = name
        self.columns = np.asarray(columns, dtype=np.int64)
        self.n_components = int(n_components)
        self.state_map = None if state_map is None else np.asarray(state_map, dtype=np.int64)
        d = len(self.columns)
        self.means_ = np.zeros((self.n_components, d))
        self.covars_ = np.tile(np.eye(d), (self.n_components, 1, 1))
        self._upper = np.triu_indices(d)
        self._cache = None
        if self.state_map is not None:
            self._onehot = np.zeros((len(self.state_map), self.n_components))
            self._onehot[np.arange(len(self.state_map)), self.state_map] = 1.0

    @property
    def dim(self):
        return len(self.columns)

    @property
    def n_parameters(self):
        return self.n_components * n_gaussian_parameters(self.dim)

    def features(self, Z):
        """phi (N, d + d(d+1)/2) from the full standardised observation Z (N, D)."""
        z = Z[:, self.columns]
        a, b = self._upper
        return np.concatenate([z, z[:, a] * z[:, b]], axis=1)

    def weights(self):
        """(weights (K, p), const (K,)) with log N = phi @ weights.T + const; cached per parameter arrays
        (parameters are always replaced, never edited in place, so identity tells when to recompute)."""
        if self._cache is None or self._cache[0] is not self.means_ or self._cache[1] is not self.covars_:
            chol = np.linalg.cholesky(self.covars_)
            inv_chol = np.linalg.inv(chol)
            precision = np.einsum("kji,kjl->kil", inv_chol, inv_chol)
            a, b = self._upper
            quad = -0.5 * precision[:, a, b] * np.where(a == b, 1.0, 2.0)
            lin = np.einsum("kij,kj->ki", precision, self.means_)
            log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
            const = -0.5 * (np.einsum("ki,ki->k", lin, self.means_) + log_det + self.dim * LOG_2PI)
            self._cache = (self.means_, self.covars_, np.concatenate([lin, quad], axis=1), const)
        return self._cache[2], self._cache[3]

    def log_density(self, phi):
        """log N(z_t | mu_k, Sigma_k) for every frame and component, (N, K)."""
        weights, const = self.weights()
        return phi @ weights.T + const

    def state_log_density(self, phi):
        """(N, n_states): the block's log-density of each hidden state's component."""
        log_dens = self.log_density(phi)
        return log_dens if self.state_map is None else log_dens[:, self.state_map]

    def component_responsibilities(self, gamma):
        """Sum the state posteriors gamma (N, n_states) onto this block's components, (N, K)."""
        return gamma if self.state_map is None else gamma @ self._onehot

    def update(self, totals, moments, floor):
        """Eqs 13-14 from the responsibility totals (K,) and moments resp^T phi (K, p); ``floor`` is added
        to every covariance's diagonal. A component no frame supports keeps its parameters."""
        d = self.dim
        alive = totals > 1e-10 * max(totals.sum(), 1e-300)
        weight = np.where(alive, totals, 1.0)[:, None]
        means = moments[:, :d] / weight
        second = np.zeros((self.n_components, d, d))
        a, b = self._upper
        second[:, a, b] = moments[:, d:] / weight
        second[:, b, a] = second[:, a, b]
        covars = second - means[:, :, None] * means[:, None, :]
        covars += floor * np.eye(d)
        self.means_ = np.where(alive[:, None], means, self.means_)
        self.covars_ = np.where(alive[:, None, None], covars, self.covars_)

    def set_parameters(self, means, covars):
        """Replace means (K, d) and covars (K, d, d), checked: shapes, finite, symmetric positive-definite."""
        K, d = self.n_components, self.dim
        means, covars = np.asarray(means, dtype=np.float64), np.asarray(covars, dtype=np.float64)
        for label, array, shape in (("means", means, (K, d)), ("covars", covars, (K, d, d))):
            if array.shape != shape:
                raise ValueError(f"{self.name}.{label} has shape {array.shape}, expected {shape}")
            if not np.isfinite(array).all():
                raise ValueError(f"{self.name}.{label} holds NaN or infinite values")
        for k in range(K):
            if not np.allclose(covars[k], covars[k].T, rtol=1e-10, atol=0):
                raise ValueError(f"{self.name}.covars[{k}] is not symmetric")
            try:
                np.linalg.cholesky(covars[k])
            except np.linalg.LinAlgError:
                raise ValueError(f"{self.name}.covars[{k}] is not positive-definite") from None
        self.means_, self.covars_ = means, covars

    def marginal(self, columns):
        """The block's Gaussians restricted to the given observation columns (marginalising the rest out)."""
        keep = np.flatnonzero(np.isin(self.columns, columns))
        block = GaussianBlock(self.name, self.columns[keep], self.n_components, self.state_map)
        block.means_ = self.means_[:, keep]
        block.covars_ = self.covars_[:, keep][:, :, keep]
        return block

    def sample(self, components, rng):
        """One draw per frame from the given components (T,), (T, d)."""
        chol = np.linalg.cholesky(self.covars_)
        noise = rng.standard_normal((len(components), self.dim))
        return self.means_[components] + np.einsum("tij,tj->ti", chol[components], noise)


class StackedFeatures:
    """The training set's features for all blocks. Blocks that share their responsibilities (every block
    whose components are the states themselves) form one group, so each E step and each M step is one
    matrix product per group. The features are never stored whole: (N, p) of them would be read from
    memory twice per iteration, which costs about four times the arithmetic. They are rebuilt from the
    group's columns of Z in chunks of ``CHUNK`` frames that stay in cache. Each group's features end with
    a column of ones, which carries the densities' constants in the E step and the responsibility totals
    in the M step."""

    CHUNK = 512

    def __init__(self, blocks, Z):
        shared = [block for block in blocks if block.state_map is None]
        groups = ([shared] if shared else []) + [[block] for block in blocks if block.state_map is not None]
        self.n_frames = len(Z)
        self._log_obs = None
        self.groups = []
        for group in groups:
            columns = np.unique(np.concatenate([block.columns for block in group]))
            left, right = [], []
            for block in group:
                local = np.searchsorted(columns, block.columns)
                a, b = block._upper
                left += list(local) + list(local[a])
                right += [-1] * len(local) + list(local[b])
            offsets = np.cumsum([0] + [n_gaussian_parameters(block.dim) for block in group])
            spec = (np.ascontiguousarray(Z[:, columns].T), np.array(left, dtype=np.int64),
                    np.array(right, dtype=np.int64))
            self.groups.append((group, spec, offsets))

    def layout(self):
        """[(blocks of a group, feature offsets of each block in the group)]."""
        return [(group, offsets) for group, _, offsets in self.groups]

    def _chunks(self, spec):
        """(first frame, last frame + 1, the features of those frames transposed (p + 1, n))."""
        ZT, left, right = spec
        buffer = np.empty((len(left) + 1) * self.CHUNK)
        for lo in range(0, self.n_frames, self.CHUNK):
            hi = min(lo + self.CHUNK, self.n_frames)
            phi_t = buffer[:(len(left) + 1) * (hi - lo)].reshape(len(left) + 1, hi - lo)
            kernels.quadratic_features(ZT, lo, hi, left, right, phi_t)
            yield lo, hi, phi_t

    def log_observations(self):
        """Sum over blocks of each state's log-density, (n_states, N) in the features' frame order: states as
        rows, as the batched recursion reads them (kernels.LanePlan). Where the first group is the shared one
        (every chain model), its array is the result, kept and overwritten by the next call (a fresh one
        every EM iteration costs page faults, see LanePlan)."""
        total = None
        for group, spec, _ in self.groups:
            weights = [block.weights() for block in group]
            w = np.concatenate([np.concatenate([w for w, _ in weights], axis=1),
                                sum(c for _, c in weights)[:, None]], axis=1)
            if group[0].state_map is None and total is None:
                if self._log_obs is None or self._log_obs.shape[0] != len(w):
                    self._log_obs = np.empty((len(w), self.n_frames))
                log_dens = self._log_obs
            else:
                log_dens = np.empty((len(w), self.n_frames))
            for lo, hi, phi_t in self._chunks(spec):
                np.matmul(w, phi_t, out=log_dens[:, lo:hi])
            if group[0].state_map is not None:
                log_dens = log_dens[group[0].state_map]
            if total is None:
                total = log_dens
            else:
                total += log_dens
        return total

    def m_step(self, gamma, floor):
        """Every block's Eqs 13-14 from the state posteriors gamma (n_states, N), in the features' frame order."""
        for group, spec, offsets in self.groups:
            resp = group[0].component_responsibilities(gamma.T).T
            moments = np.zeros((resp.shape[0], offsets[-1] + 1))
            for lo, hi, phi_t in self._chunks(spec):
                moments += resp[:, lo:hi] @ phi_t.T
            totals = moments[:, -1]
            for block, lo, hi in zip(group, offsets[:-1], offsets[1:]):
                block.update(totals, moments[:, lo:hi], floor)
