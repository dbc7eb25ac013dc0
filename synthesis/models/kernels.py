"""Compiled recursions for one ergodic chain (Eqs 3-7, 11-12) and for the factorial pair of jDBN-1.

Everything works on scaled probabilities: each frame's log observation densities are shifted by their
maximum before exponentiation (in numpy, whose exp is vectorised) and every alpha is renormalised
(Eqs 4 and 6), so sequences of any length stay finite; the log-likelihood is the sum of the shifts and
of the log normalisers.

Sequences are stacked along axis 0 and delimited by ``starts`` (L + 1,), as in hmmlearn's ``lengths``.
Factorial states are flattened as ``i * ne + j`` for head state i and eyebrow state j.

With at least ``LANES`` sequences, the chain's forward-backward advances all of them together, one per
SIMD lane (``LanePlan``): a single sequence's recursion is a chain of dependent K x K products too small
to fill the vector units, while the same step for many sequences is many independent ones. Each lane
does the scalar recursion's arithmetic in the same order, so the posteriors are those of one sequence
at a time. EM keeps its frames in the lanes' order for the whole fit.
"""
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


class LanePlan:
    """Many sequences as the lanes of one recursion, and that recursion's work array.

    The sequences, longest first, are the lanes: step t holds the n_t sequences longer than t, and the
    frames are laid out as columns, step after step: column ``offsets[t] + l`` is lane l's frame t, which
    is frame ``order[offsets[t] + l]`` of the stacked sequences. Per-state arrays are (K, N) in that order,
    so each state's row at step t is one contiguous run over the lanes (the inner loops vectorise) and no
    padding is computed. EM lays its features out in this order for the whole fit (``DBN.fit``), so the
    densities arrive in it and the posteriors leave in it, with no reordering per iteration; the alpha
    array is kept for the fit too (fresh N x K arrays every iteration cost ~10,000 page faults an
    iteration once the C allocator hands freed memory back to the system).
    """

    def __init__(self, starts: np.ndarray, n_states: int):
        lengths = np.diff(starts)
        lanes = np.argsort(-lengths, kind="stable")
        self.active = np.bincount(lengths, minlength=lengths.max() + 1)[::-1].cumsum()[::-1][1:]   # n_t
        self.offsets = np.concatenate([[0], np.cumsum(self.active)]).astype(np.int64)
        step = np.repeat(np.arange(len(self.active)), self.active)
        self.order = starts[:-1][lanes][np.arange(len(step)) - self.offsets[step]] + step
        self.alpha = np.empty((n_states, int(starts[-1])))

    def forward_backward(self, log_obs: np.ndarray, startprob: np.ndarray, transmat: np.ndarray,
                         want_stats: bool = True):
        """Smoothed gamma (Eq 3), the summed pairwise posteriors xi (Eq 12; zeros unless ``want_stats``) and
        gamma_1, for log_obs (K, N) in this plan's order, which is overwritten: it returns as gamma.

        Returns (loglik, gamma (K, N) in this plan's order: log_obs itself, xi_sum (K, K), first_sum (K,)).
        """
        if log_obs.shape != self.alpha.shape or not log_obs.flags.c_contiguous:
            # the kernels write through flat views, which a non-contiguous array would copy
            raise ValueError(f"log_obs must be a C-contiguous {self.alpha.shape} array, got {log_obs.shape}")
        shift = _shift_columns(log_obs)
        np.exp(log_obs, out=log_obs)
        scale, first, xi = _lanes_kernel(log_obs, self.alpha, self.active, self.offsets, startprob, transmat,
                                         want_stats)
        return float(np.log(scale).sum() + shift.sum()), log_obs, xi, first


def _lanes_forward_backward(log_obs, starts, startprob, transmat, want_stats):
    """chain_forward_backward for many sequences at once, through a LanePlan (frame order in and out)."""
    plan = LanePlan(starts, log_obs.shape[1])
    loglik, gamma_lanes, xi, first = plan.forward_backward(np.ascontiguousarray(log_obs[plan.order].T),
                                                           startprob, transmat, want_stats)
    gamma = np.empty_like(log_obs)
    gamma[plan.order] = gamma_lanes.T
    return loglik, gamma, xi, first


@njit(cache=True, nogil=True)
def _shift_columns(x):
    """Subtract each column's maximum from x (K, N) in place; returns the maxima (N,). A block of columns
    at a time, so the subtraction finds them still in cache (one pass through memory, not two): 64 columns,
    whose K rows stay in the first-level cache (1.05 ms on the bench's 12 x 183,212, against 1.9 ms with
    512 and 1.3 ms with 32)."""
    K, N = x.shape
    flat = x.ravel()
    shift = np.empty(N)
    for lo in range(0, N, 64):
        hi = min(lo + 64, N)
        top = shift[lo:hi]
        top[:] = flat[lo:hi]
        for k in range(1, K):
            row = flat[k * N + lo:k * N + hi]
            for c in range(hi - lo):
                if row[c] > top[c]:
                    top[c] = row[c]
        for k in range(K):
            row = flat[k * N + lo:k * N + hi]
            for c in range(hi - lo):
                row[c] -= top[c]
    return shift


@njit(cache=True, nogil=True, inline="always")
def _mix3(r0, r1, r2, flat, start, N, n, e0, e1, e2):
    """r0[l] = sum_k e0[k] flat[k N + start + l] for l < n, and r1, r2 likewise with e1, e2: three rows
    at once, so each source value loaded serves three sums (loads, not arithmetic, bound the recursion;
    one row at a time took 12% longer with 12 states). Each row adds its terms in the order k = 0, 1, ...,
    as the scalar kernels add (so the sums are theirs, bit for bit), four terms per pass over the rows:
    one pass per term spent most of the time loading and storing the rows and starting short loops."""
    K = len(e0)
    r0[:] = 0.0
    r1[:] = 0.0
    r2[:] = 0.0
    k = 0
    while k + 4 <= K:
        a0, a1, a2, a3 = e0[k], e0[k + 1], e0[k + 2], e0[k + 3]
        b0, b1, b2, b3 = e1[k], e1[k + 1], e1[k + 2], e1[k + 3]
        c0, c1, c2, c3 = e2[k], e2[k + 1], e2[k + 2], e2[k + 3]
        s0 = flat[k * N + start:k * N + start + n]
        s1 = flat[(k + 1) * N + start:(k + 1) * N + start + n]
        s2 = flat[(k + 2) * N + start:(k + 2) * N + start + n]
        s3 = flat[(k + 3) * N + start:(k + 3) * N + start + n]
        for l in range(n):
            x0, x1, x2, x3 = s0[l], s1[l], s2[l], s3[l]
            r0[l] = r0[l] + x0 * a0 + x1 * a1 + x2 * a2 + x3 * a3
            r1[l] = r1[l] + x0 * b0 + x1 * b1 + x2 * b2 + x3 * b3
            r2[l] = r2[l] + x0 * c0 + x1 * c1 + x2 * c2 + x3 * c3
        k += 4
    while k < K:
        a0, b0, c0, s0 = e0[k], e1[k], e2[k], flat[k * N + start:k * N + start + n]
        for l in range(n):
            x0 = s0[l]
            r0[l] += x0 * a0
            r1[l] += x0 * b0
            r2[l] += x0 * c0
        k += 1


@njit(cache=True, nogil=True, inline="always")
def _mix_rows(out, start_out, N_out, flat, start, N, n, coefs, spare):
    """out[r N_out + start_out + l] = sum_k coefs[r, k] flat[k N + start + l] for every row r and l < n:
    one step of the recursion, three rows at a time (_mix3). One or two rows left over go through _mix3
    too, its other rows written to ``spare`` (2 n values at least, apart from both arrays)."""
    K = coefs.shape[0]
    r = 0
    while r < K:
        r1, r2 = min(r + 1, K - 1), min(r + 2, K - 1)
        a, b, c = r * N_out + start_out, r1 * N_out + start_out, r2 * N_out + start_out
        _mix3(out[a:a + n], out[b:b + n] if r + 1 < K else spare[:n], out[c:c + n] if r + 2 < K else spare[n:2 * n],
              flat, start, N, n, coefs[r], coefs[r1], coefs[r2])
        r += 3


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _pair_sums(xi, alpha, start, N, w, L, n):
    """xi[i, j] += sum_l alpha[i N + start + l] w[j L + l] for l < n: step t's share of Eq 12 (before the
    factor A_ij), from alpha_t and w = O_t+1 beta_t+1 / c_t+1 while both are in cache. Three i and four j
    at a time, so each value loaded serves three or four sums (rows i1, i2 past the last one repeat row i
    and their sums are dropped); reassociation lets the compiler split the sums across SIMD lanes (xi is a
    sum over every frame, in no order the scalar kernels share: a matrix product there)."""
    K = xi.shape[0]
    for i in range(0, K, 3):
        i1 = i + 1 if i + 1 < K else i
        i2 = i + 2 if i + 2 < K else i
        a = alpha[i * N + start:i * N + start + n]
        a1 = alpha[i1 * N + start:i1 * N + start + n]
        a2 = alpha[i2 * N + start:i2 * N + start + n]
        j = 0
        while j + 4 <= K:
            b0, b1 = w[j * L:j * L + n], w[(j + 1) * L:(j + 1) * L + n]
            b2, b3 = w[(j + 2) * L:(j + 2) * L + n], w[(j + 3) * L:(j + 3) * L + n]
            s0 = s1 = s2 = s3 = u0 = u1 = u2 = u3 = v0 = v1 = v2 = v3 = 0.0
            for l in range(n):
                x, y, z = a[l], a1[l], a2[l]
                c0, c1, c2, c3 = b0[l], b1[l], b2[l], b3[l]
                s0 += x * c0
                s1 += x * c1
                s2 += x * c2
                s3 += x * c3
                u0 += y * c0
                u1 += y * c1
                u2 += y * c2
                u3 += y * c3
                v0 += z * c0
                v1 += z * c1
                v2 += z * c2
                v3 += z * c3
            xi[i, j] += s0
            xi[i, j + 1] += s1
            xi[i, j + 2] += s2
            xi[i, j + 3] += s3
            if i1 != i:
                xi[i1, j] += u0
                xi[i1, j + 1] += u1
                xi[i1, j + 2] += u2
                xi[i1, j + 3] += u3
            if i2 != i:
                xi[i2, j] += v0
                xi[i2, j + 1] += v1
                xi[i2, j + 2] += v2
                xi[i2, j + 3] += v3
            j += 4
        while j < K:
            b = w[j * L:j * L + n]
            s0 = u0 = v0 = 0.0
            for l in range(n):
                s0 += a[l] * b[l]
                u0 += a1[l] * b[l]
                v0 += a2[l] * b[l]
            xi[i, j] += s0
            if i1 != i:
                xi[i1, j] += u0
            if i2 != i:
                xi[i2, j] += v0
            j += 1


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_kernel(obs2, alpha2, active, offsets, startprob, transmat, want_stats):
    """Forward (Eqs 4, 6) and backward over the lanes of a LanePlan, each lane in the scalar kernels'
    order of operations. obs (K, N) holds the scaled densities and is overwritten with gamma (Eq 3): step
    t's densities are last read by step t - 1's backward pass, which makes O_t beta_t / c_t from them
    first, so gamma_t takes their place. alpha (K, N) is written with the normalised alpha. The pairwise
    sums (Eq 12) are taken step by step (_pair_sums) while alpha_t and O_t+1 beta_t+1 / c_t+1 are in cache,
    so neither the latter nor gamma needs an N x K array of its own, nor a pass through memory after the
    recursion. Returns (the normalisers c_t (N,), first (K,), xi (K, K); zeros unless want_stats).
    The arrays are read through flat 1-D views, state k's run at step t being [k N + o_t, k N + o_t + n_t):
    the compiler vectorises loops over such views, not over slices of 2-D arrays."""
    K, N = obs2.shape
    obs, alpha = obs2.ravel(), alpha2.ravel()
    transmat_t = np.ascontiguousarray(transmat.T)
    L = active[0]
    T = len(active)
    scale = np.empty(N)
    first = np.zeros(K)
    xi = np.zeros((K, K))
    beta = np.empty(K * L)
    new = np.empty(K * L)
    w = np.empty(K * L)   # O_t+1 beta_t+1 / c_t+1, lane by lane, made at step t + 1 for step t
    c = np.empty(L)
    spare = np.empty(2 * L)   # _mix_rows's rows past the last state
    for t in range(T):
        n, o = active[t], offsets[t]
        # each lane is normalised to sum to one (as _normalise); the sums, the normalisers, are taken
        # state by state as each state's row is finished (the order _normalise adds them in)
        sums = c[:n]
        sums[:] = 0.0
        if t == 0:
            for k in range(K):
                row, orow, p0 = alpha[k * N + o:k * N + o + n], obs[k * N + o:k * N + o + n], startprob[k]
                for l in range(n):
                    row[l] = p0 * orow[l]
                    sums[l] += row[l]
        else:
            _mix_rows(alpha, o, N, alpha, offsets[t - 1], N, n, transmat_t, spare)
            for j in range(K):
                row, orow = alpha[j * N + o:j * N + o + n], obs[j * N + o:j * N + o + n]
                for l in range(n):
                    row[l] *= orow[l]
                    sums[l] += row[l]
        st = scale[o:o + n]
        for l in range(n):
            st[l] = sums[l]
            sums[l] = 1.0 / sums[l]
        for k in range(K):
            row = alpha[k * N + o:k * N + o + n]
            for l in range(n):
                row[l] *= sums[l]
    for t in range(T - 1, -1, -1):
        n, o = active[t], offsets[t]
        n1 = active[t + 1] if t + 1 < T else 0
        if n1 > 0:
            _mix_rows(new, 0, L, w, 0, L, n1, transmat, spare)
            if want_stats:
                _pair_sums(xi, alpha, o, N, w, L, n1)
        # the sequences that end at t start from beta = 1 and have no next frame
        if n1 < n:
            for k in range(K):
                new[k * L + n1:k * L + n] = 1.0
        beta, new = new, beta
        if t > 0:
            inv, st = c[:n], scale[o:o + n]
            for l in range(n):
                inv[l] = 1.0 / st[l]
            for j in range(K):
                wj, oj, bj = w[j * L:j * L + n], obs[j * N + o:j * N + o + n], beta[j * L:j * L + n]
                for l in range(n):
                    wj[l] = oj[l] * bj[l] * inv[l]
        tot = c[:n]
        tot[:] = 0.0
        for k in range(K):
            gk, bk, ak = obs[k * N + o:k * N + o + n], beta[k * L:k * L + n], alpha[k * N + o:k * N + o + n]
            for l in range(n):
                gk[l] = bk[l] * ak[l]
                tot[l] += gk[l]
        for l in range(n):
            tot[l] = 1.0 / tot[l]
        for k in range(K):
            gk = obs[k * N + o:k * N + o + n]
            for l in range(n):
                gk[l] *= tot[l]
        if t == 0:
            for k in range(K):
                first[k] += obs[k * N + o:k * N + o + n].sum()
    if want_stats:
        xi *= transmat
    return scale, first, xi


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
