"""Compiled recursions for one ergodic chain (Eqs 3-7, 11-12) and for the factorial pair of jDBN-1.

Everything works on scaled probabilities: each frame's log observation densities are shifted by their
maximum before exponentiation (in numpy, whose exp is vectorised) and every alpha is renormalised
(Eqs 4 and 6), so sequences of any length stay finite; the log-likelihood is the sum of the shifts and
of the log normalisers.

Sequences are stacked along axis 0 and delimited by ``starts`` (L + 1,), as in hmmlearn's ``lengths``.
Factorial states are flattened as ``i * ne + j`` for head state i and eyebrow state j.

With at least ``LANES`` sequences, the chain's forward-backward advances ``LANES`` of them together, one
per SIMD lane: a single sequence's recursion is a chain of dependent K x K products too small to fill
the vector units, while the same step for eight sequences is eight independent ones. Each lane does the
scalar recursion's arithmetic in the same order, so the results are those of one sequence at a time.
"""
import contextlib
import threading
from collections.abc import Iterator

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _row_max(x):
    out = np.empty(x.shape[0])
    for t in range(x.shape[0]):
        m = x[t, 0]
        for k in range(1, x.shape[1]):
            if x[t, k] > m:
                m = x[t, k]
        out[t] = m
    return out


def scaled_observations(log_obs):
    """(exp(log_obs - rowmax) (N, K), the sum of the row maxima); numpy's exp is vectorised, numba's is not."""
    shift = _row_max(log_obs)
    obs = log_obs - shift[:, None]
    np.exp(obs, out=obs)
    return obs, float(shift.sum())


@njit(cache=True, nogil=True)
def quadratic_features(ZT, lo, hi, left, right, out):
    """out[f] = ZT[left[f], lo:hi] (times ZT[right[f], lo:hi] unless right[f] < 0); the last row is ones.
    Transposed, so each feature is one contiguous (vectorised) product of row views."""
    for f in range(len(left)):
        row = out[f]
        za = ZT[left[f], lo:hi]
        if right[f] < 0:
            row[:] = za
        else:
            zb = ZT[right[f], lo:hi]
            for t in range(hi - lo):
                row[t] = za[t] * zb[t]
    out[len(left)] = 1.0


@njit(cache=True, nogil=True, inline="always")
def _normalise(table, t):
    """Scale row t of table to sum to one; return the old sum. (Index, not a row view: views cost per frame.)"""
    c = 0.0
    for k in range(table.shape[1]):
        c += table[t, k]
    inv = 1.0 / c
    for k in range(table.shape[1]):
        table[t, k] *= inv
    return c


@njit(cache=True, nogil=True, inline="always")
def _clear(table, t):
    for k in range(table.shape[1]):
        table[t, k] = 0.0


@njit(cache=True, nogil=True, inline="always")
def _observe(alpha, obs, scale, t):
    """alpha_t *= O_t, then normalised (Eqs 4, 6); keeps the normaliser in scale[t] and returns its log."""
    for k in range(alpha.shape[1]):
        alpha[t, k] *= obs[t, k]
    scale[t] = _normalise(alpha, t)
    return np.log(scale[t])


@njit(cache=True, nogil=True, inline="always")
def _to_posterior(gamma, alpha, t):
    """Row t of gamma holds beta_t; turn it into gamma_t = alpha_t beta_t, normalised (Eq 3)."""
    for k in range(gamma.shape[1]):
        gamma[t, k] *= alpha[t, k]
    _normalise(gamma, t)


def chain_forward(log_obs, starts, startprob, transmat):
    """Filtered alpha_t(i) = P(H_t = i | y_1:t) (Eqs 4, 6) for log_obs (N, K). Returns (loglik, alpha (N, K))."""
    obs, shift = scaled_observations(log_obs)
    loglik, alpha, _ = _chain_forward(obs, starts, startprob, transmat)
    return loglik + shift, alpha


@njit(cache=True, nogil=True)
def _chain_forward(obs, starts, startprob, transmat):
    N, K = obs.shape
    alpha = np.empty((N, K))
    scale = np.empty(N)
    loglik = 0.0
    for s in range(len(starts) - 1):
        a, b = starts[s], starts[s + 1]
        for k in range(K):
            alpha[a, k] = startprob[k]
        loglik += _observe(alpha, obs, scale, a)
        for t in range(a + 1, b):
            # row-wise accumulation keeps the innermost loop contiguous (vectorised)
            _clear(alpha, t)
            for i in range(K):
                ai = alpha[t - 1, i]
                for j in range(K):
                    alpha[t, j] += ai * transmat[i, j]
            loglik += _observe(alpha, obs, scale, t)
    return loglik, alpha, scale


def chain_forward_backward(log_obs, starts, startprob, transmat, want_stats):
    """Smoothed gamma (Eq 3) and, if want_stats, the summed pairwise posteriors xi (Eq 12) and gamma_1.

    Returns (loglik, gamma (N, K), xi_sum (K, K), first_sum (K,)).
    """
    if len(starts) - 1 >= LANES:
        return _lanes_forward_backward(log_obs, starts, startprob, transmat, want_stats)
    obs, shift = scaled_observations(log_obs)
    loglik, alpha, scale = _chain_forward(obs, starts, startprob, transmat)
    gamma, weighted = _chain_backward(obs, scale, alpha, starts, transmat)
    first = gamma[starts[:-1]].sum(axis=0)
    # xi_t(i, j) = alpha_t(i) A_ij O_t+1(j) beta_t+1(j) / c_t+1, summed over t as one matrix product
    xi = (alpha[:-1].T @ weighted[1:]) * transmat if want_stats else np.zeros_like(transmat)
    return loglik + shift, gamma, xi, first


LANES = 8   # at least this many sequences: their recursions advance together


def _lanes_forward_backward(log_obs, starts, startprob, transmat, want_stats):
    """chain_forward_backward for many sequences at once. The sequences, longest first, are the lanes of
    one recursion: step t holds a (K, n_t) table for the n_t sequences longer than t, so the inner loops
    run over lanes (vectorised) and no padding is computed."""
    lengths = np.diff(starts)
    order = np.argsort(-lengths, kind="stable")
    lane_first = starts[:-1][order]
    active = np.bincount(lengths, minlength=lengths.max() + 1)[::-1].cumsum()[::-1][1:]   # n_t, t = 0..T-1
    offsets = np.concatenate([[0], np.cumsum(active * log_obs.shape[1])]).astype(np.int64)
    obs, alpha = _lanes_buffers(offsets[-1])
    shift = _lanes_gather(log_obs, lane_first, active, offsets, obs)
    np.exp(obs, out=obs)
    scale, gamma, xi, first = _lanes_kernel(obs, alpha, lane_first, active, offsets, startprob, transmat, want_stats)
    xi = xi * transmat if want_stats else np.zeros_like(transmat)
    return float(np.log(scale).sum() + shift.sum()), gamma, xi, first


_BUFFERS = threading.local()


@contextlib.contextmanager
def reuse_work_arrays() -> Iterator[None]:
    """Within this block (on this thread), the batched forward-backward keeps its two work arrays between
    calls of the same size and frees them at the end. EM runs it on the same frames every iteration, and
    two fresh N x K arrays each time cost ~10,000 page faults an iteration (89-91 against 70-76 ms on the
    bench's 178k frames) once the C allocator has started handing freed memory back to the system, as it
    does after numba compiles in the same process. Per thread, since the kernels release the GIL."""
    depth = getattr(_BUFFERS, "depth", 0)
    _BUFFERS.depth = depth + 1
    try:
        yield
    finally:
        _BUFFERS.depth = depth
        if not depth:
            _BUFFERS.arrays = None


def _lanes_buffers(size):
    """(obs, alpha) work arrays of ``size``: this thread's kept ones inside reuse_work_arrays, else fresh."""
    if not getattr(_BUFFERS, "depth", 0):
        return np.empty(size), np.empty(size)
    kept = getattr(_BUFFERS, "arrays", None)
    if kept is None or kept[0].size != size:
        kept = _BUFFERS.arrays = (np.empty(size), np.empty(size))
    return kept


@njit(cache=True, nogil=True)
def _lanes_gather(log_obs, lane_first, active, offsets, obs):
    """obs[offsets[t] + k * n_t + l] = log_obs of lane l's frame t minus that frame's maximum; returns
    the maxima (N,) in frame order."""
    K = log_obs.shape[1]
    shift = np.empty(log_obs.shape[0])
    for t in range(len(active)):
        n, o = active[t], offsets[t]
        for l in range(n):
            f = lane_first[l] + t
            m = log_obs[f, 0]
            for k in range(1, K):
                if log_obs[f, k] > m:
                    m = log_obs[f, k]
            shift[f] = m
            for k in range(K):
                obs[o + k * n + l] = log_obs[f, k] - m
    return shift


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_kernel(obs, alpha, lane_first, active, offsets, startprob, transmat, want_stats):
    """Forward (Eqs 4, 6) and backward with the lanes innermost, each lane in the scalar kernels' order of
    operations; ``alpha`` is a work array of obs's size, overwritten. Returns (the normalisers c_t (N,), gamma (N, K) in frame order, xi / A (K, K), first (K,)).
    Inner loops run over 1-D row views: the compiler vectorises those, not offsets into one flat array."""
    K = len(startprob)
    L = active[0]
    N = len(obs) // K
    scale = np.empty(N)
    gamma = np.empty((N, K))
    xi = np.zeros((K, K, L))
    first = np.zeros(K)
    beta = np.empty((K, L))
    new = np.empty((K, L))
    w = np.empty((K, L))
    g = np.empty((K, L))
    c = np.empty(L)
    for t in range(len(active)):
        n, o = active[t], offsets[t]
        cur = alpha[o:o + K * n]
        ob = obs[o:o + K * n]
        if t == 0:
            for k in range(K):
                row, orow, p0 = cur[k * n:(k + 1) * n], ob[k * n:(k + 1) * n], startprob[k]
                for l in range(n):
                    row[l] = p0 * orow[l]
        else:
            m = active[t - 1]
            prev = alpha[offsets[t - 1]:offsets[t - 1] + K * m]
            for j in range(K):
                row = cur[j * n:(j + 1) * n]
                row[:] = 0.0
                for i in range(K):
                    a = transmat[i, j]
                    src = prev[i * m:i * m + n]
                    for l in range(n):
                        row[l] += src[l] * a
                orow = ob[j * n:(j + 1) * n]
                for l in range(n):
                    row[l] *= orow[l]
        _normalise_lanes(cur, K, n, c, scale[o // K:o // K + n])
    for t in range(len(active) - 1, -1, -1):
        n, o = active[t], offsets[t]
        at = alpha[o:o + K * n]
        n1 = active[t + 1] if t + 1 < len(active) else 0
        if n1 > 0:
            o1 = offsets[t + 1]
            ob1, s1 = obs[o1:o1 + K * n1], scale[o1 // K:o1 // K + n1]
            inv = c[:n1]
            for l in range(n1):
                inv[l] = 1.0 / s1[l]
            for j in range(K):
                wj, oj, bj = w[j, :n1], ob1[j * n1:(j + 1) * n1], beta[j, :n1]
                for l in range(n1):
                    wj[l] = oj[l] * bj[l] * inv[l]
            for i in range(K):
                row = new[i, :n1]
                row[:] = 0.0
                for j in range(K):
                    a = transmat[i, j]
                    wj = w[j, :n1]
                    for l in range(n1):
                        row[l] += a * wj[l]
            if want_stats:
                for i in range(K):
                    ai = at[i * n:i * n + n1]
                    for j in range(K):
                        acc, wj = xi[i, j, :n1], w[j, :n1]
                        for l in range(n1):
                            acc[l] += ai[l] * wj[l]
        # the sequences that end at t start from beta = 1
        new[:, n1:n] = 1.0
        beta[:, :n] = new[:, :n]
        for k in range(K):
            gk, bk, ak = g[k, :n], beta[k, :n], at[k * n:(k + 1) * n]
            for l in range(n):
                gk[l] = bk[l] * ak[l]
        tot = c[:n]
        tot[:] = 0.0
        for k in range(K):
            gk = g[k, :n]
            for l in range(n):
                tot[l] += gk[l]
        for l in range(n):
            tot[l] = 1.0 / tot[l]
        for k in range(K):
            gk = g[k, :n]
            for l in range(n):
                gk[l] *= tot[l]
        for l in range(n):
            f = lane_first[l] + t
            for k in range(K):
                gamma[f, k] = g[k, l]
        if t == 0:
            for k in range(K):
                first[k] += g[k, :n].sum()
    return scale, gamma, xi.sum(axis=2), first


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _normalise_lanes(table, K, n, c, scale):
    """Scale each lane of table (K rows of n) to sum to one (as _normalise); the sums go to scale."""
    c[:n] = 0.0
    for k in range(K):
        row = table[k * n:(k + 1) * n]
        for l in range(n):
            c[l] += row[l]
    for l in range(n):
        scale[l] = c[l]
        c[l] = 1.0 / c[l]
    for k in range(K):
        row = table[k * n:(k + 1) * n]
        for l in range(n):
            row[l] *= c[l]


@njit(cache=True, nogil=True)
def _chain_backward(obs, scale, alpha, starts, transmat):
    """(gamma (N, K), weighted (N, K) = O_t beta_t / c_t, zero on each sequence's first frame)."""
    N, K = obs.shape
    gamma = np.empty((N, K))   # holds beta until it is multiplied by alpha
    weighted = np.empty((N, K))
    transmat_t = np.ascontiguousarray(transmat.T)
    for s in range(len(starts) - 1):
        a, b = starts[s], starts[s + 1]
        for k in range(K):
            gamma[b - 1, k] = 1.0
        for t in range(b - 2, a - 1, -1):
            inv = 1.0 / scale[t + 1]
            for j in range(K):
                weighted[t + 1, j] = obs[t + 1, j] * gamma[t + 1, j] * inv
            _clear(gamma, t)
            for j in range(K):
                nj = weighted[t + 1, j]
                for i in range(K):
                    gamma[t, i] += transmat_t[j, i] * nj
            _to_posterior(gamma, alpha, t + 1)
        _to_posterior(gamma, alpha, a)
        _clear(weighted, a)
    return gamma, weighted


@njit(cache=True, nogil=True)
def chain_viterbi(log_obs, log_startprob, log_transmat):
    """Most likely state path of one sequence, (T,) int64."""
    T, K = log_obs.shape
    delta = np.empty((T, K))
    back = np.empty((T, K), dtype=np.int64)
    for k in range(K):
        delta[0, k] = log_startprob[k] + log_obs[0, k]
    for t in range(1, T):
        for j in range(K):
            best, arg = -np.inf, 0
            for i in range(K):
                v = delta[t - 1, i] + log_transmat[i, j]
                if v > best:
                    best, arg = v, i
            delta[t, j] = best + log_obs[t, j]
            back[t, j] = arg
    path = np.empty(T, dtype=np.int64)
    path[T - 1] = np.argmax(delta[T - 1])
    for t in range(T - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    return path


# --- jDBN-1: two chains, the joint transition is kron(A_h, A_e) but never formed --------------------


@njit(cache=True, nogil=True, inline="always")
def _times_ae(alpha_t, ae, nh, ne, out):
    """out[i, j'] = sum_j alpha_t[i * ne + j] * ae[j, j']."""
    out.fill(0.0)
    for i in range(nh):
        for j in range(ne):
            a = alpha_t[i * ne + j]
            for jp in range(ne):
                out[i, jp] += a * ae[j, jp]


def factorial_forward(log_obs, starts, pi_h, ah, pi_e, ae):
    """alpha_{t+1} = (A_h^T alpha_t A_e) .* O_{t+1}, alpha as an (nh, ne) table. Same returns as chain_forward."""
    obs, shift = scaled_observations(log_obs)
    loglik, alpha, _ = _factorial_forward(obs, starts, pi_h, ah, pi_e, ae)
    return loglik + shift, alpha


@njit(cache=True, nogil=True)
def _factorial_forward(obs, starts, pi_h, ah, pi_e, ae):
    nh, ne = ah.shape[0], ae.shape[0]
    N, K = obs.shape
    loglik = 0.0
    alpha = np.empty((N, K))
    scale = np.empty(N)
    tmp = np.empty((nh, ne))
    for s in range(len(starts) - 1):
        a, b = starts[s], starts[s + 1]
        for i in range(nh):
            for j in range(ne):
                alpha[a, i * ne + j] = pi_h[i] * pi_e[j]
        loglik += _observe(alpha, obs, scale, a)
        for t in range(a + 1, b):
            _times_ae(alpha[t - 1], ae, nh, ne, tmp)
            _clear(alpha, t)
            for ip in range(nh):
                for i in range(nh):
                    h = ah[i, ip]
                    for jp in range(ne):
                        alpha[t, ip * ne + jp] += h * tmp[i, jp]
            loglik += _observe(alpha, obs, scale, t)
    return loglik, alpha, scale


def factorial_forward_backward(log_obs, starts, pi_h, ah, pi_e, ae, want_stats):
    """Exact smoothing over the nh*ne joint states, plus each chain's summed pairwise posteriors.

    Returns (loglik, gamma (N, nh*ne), xi_h (nh, nh), xi_e (ne, ne), first (nh*ne,)).
    """
    obs, shift = scaled_observations(log_obs)
    loglik, alpha, scale = _factorial_forward(obs, starts, pi_h, ah, pi_e, ae)
    gamma, xi_h, xi_e, first = _factorial_backward(obs, scale, alpha, starts, ah, ae, want_stats)
    return loglik + shift, gamma, xi_h, xi_e, first


@njit(cache=True, nogil=True)
def _factorial_backward(obs, scale, alpha, starts, ah, ae, want_stats):
    nh, ne = ah.shape[0], ae.shape[0]
    N, K = obs.shape
    gamma = np.empty((N, K))   # holds beta until it is multiplied by alpha
    xi_h = np.zeros((nh, nh))
    xi_e = np.zeros((ne, ne))
    first = np.zeros(K)
    m = np.empty((nh, ne))
    ah_m = np.empty((nh, ne))
    alpha_ae = np.empty((nh, ne))
    ae_t = np.ascontiguousarray(ae.T)
    for s in range(len(starts) - 1):
        a, b = starts[s], starts[s + 1]
        for k in range(K):
            gamma[b - 1, k] = 1.0
        for t in range(b - 2, a - 1, -1):
            inv = 1.0 / scale[t + 1]
            for ip in range(nh):
                for jp in range(ne):
                    k = ip * ne + jp
                    m[ip, jp] = obs[t + 1, k] * gamma[t + 1, k] * inv
            # beta_t = A_h M A_e^T, done as (A_h M) then times A_e^T
            ah_m.fill(0.0)
            for i in range(nh):
                for ip in range(nh):
                    h = ah[i, ip]
                    for jp in range(ne):
                        ah_m[i, jp] += h * m[ip, jp]
            _clear(gamma, t)
            for i in range(nh):
                for jp in range(ne):
                    v = ah_m[i, jp]
                    for j in range(ne):
                        gamma[t, i * ne + j] += v * ae_t[jp, j]
            if want_stats:
                # xi_h[i, i'] / A_h[i, i'] = sum_j' (alpha_t A_e)[i, j'] M[i', j']
                _times_ae(alpha[t], ae, nh, ne, alpha_ae)
                for i in range(nh):
                    for ip in range(nh):
                        acc = 0.0
                        for jp in range(ne):
                            acc += alpha_ae[i, jp] * m[ip, jp]
                        xi_h[i, ip] += acc
                # xi_e[j, j'] / A_e[j, j'] = sum_i alpha_t[i, j] (A_h M)[i, j']
                for i in range(nh):
                    for j in range(ne):
                        w = alpha[t, i * ne + j]
                        for jp in range(ne):
                            xi_e[j, jp] += w * ah_m[i, jp]
            _to_posterior(gamma, alpha, t + 1)
        _to_posterior(gamma, alpha, a)
        for k in range(K):
            first[k] += gamma[a, k]
    xi_h *= ah
    xi_e *= ae
    return gamma, xi_h, xi_e, first


@njit(cache=True, nogil=True)
def factorial_viterbi(log_obs, log_pi_h, log_ah, log_pi_e, log_ae):
    """Most likely joint path; the max over (i, j) separates like the sum does. Returns (T,) flat states."""
    nh, ne = log_ah.shape[0], log_ae.shape[0]
    T, K = log_obs.shape
    delta = np.empty(K)
    new = np.empty(K)
    tmp = np.empty((nh, ne))
    back_e = np.empty((T, nh, ne), dtype=np.int64)   # best previous j for (i, j')
    back_h = np.empty((T, nh, ne), dtype=np.int64)   # best previous i for (i', j')
    for i in range(nh):
        for j in range(ne):
            delta[i * ne + j] = log_pi_h[i] + log_pi_e[j] + log_obs[0, i * ne + j]
    for t in range(1, T):
        for i in range(nh):
            for jp in range(ne):
                best, arg = -np.inf, 0
                for j in range(ne):
                    v = delta[i * ne + j] + log_ae[j, jp]
                    if v > best:
                        best, arg = v, j
                tmp[i, jp] = best
                back_e[t, i, jp] = arg
        for ip in range(nh):
            for jp in range(ne):
                best, arg = -np.inf, 0
                for i in range(nh):
                    v = tmp[i, jp] + log_ah[i, ip]
                    if v > best:
                        best, arg = v, i
                new[ip * ne + jp] = best + log_obs[t, ip * ne + jp]
                back_h[t, ip, jp] = arg
        delta[:] = new
    path = np.empty(T, dtype=np.int64)
    path[T - 1] = np.argmax(delta)
    for t in range(T - 1, 0, -1):
        ip, jp = path[t] // ne, path[t] % ne
        i = back_h[t, ip, jp]
        path[t - 1] = i * ne + back_e[t, i, jp]
    return path
