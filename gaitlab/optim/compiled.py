"""Compiled (numba) arithmetic of the differential-evolution optimisers' generations.

At a population of 30 on the gait a numpy call costs about as much as its arithmetic, so an
optimiser's numpy steps take 0.1-0.4 ms a generation: as long as the compiled objective
kernel needs to evaluate the population at dt = 0.001 s. The functions here do in one call
what an optimiser's ``_ask`` (mutation, crossover) or ``_tell`` (selection, bookkeeping)
does in many. The random numbers are not drawn here: the optimiser draws them with its
``numpy.random.Generator``, the same calls in the same order as its numpy steps, and passes
them in (SHADE and L-SHADE draw a generation's numbers in two calls, so their redraws
consume drawn numbers rather than make calls). The arithmetic is the same, in the same
order (no fast-math, so no fused multiply-adds; sums as numpy's pairwise ``add.reduce``).
A run is therefore bit-identical with either path (``tests/test_optimizers.py`` checks
every optimiser).

An optimiser uses these functions when numba is already loaded in the process (the
objective's kernel loads it, by default at dt <= 0.002 s): importing numba costs about
0.3 s, more than they save in a search at dt = 0.01 s. ``Optimizer.compiled`` overrides the
choice.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gaitlab.numba_cache import use_cache_dir

use_cache_dir()  # before the first @njit(cache=True)


@njit(cache=True)
def smallest_keys(keys, count):
    """``operators.distinct_indices`` from its keys: row k of ``keys`` (n x n - 1) gives the
    positions of its ``count`` smallest keys in increasing order (``argsort``'s first
    ``count``, found by insertion, a tenth of a sort at 5 of 29), skipping over k."""
    n = keys.shape[0]
    out = np.empty((n, count), dtype=np.int64)
    smallest = np.empty(count)
    for k in range(n):
        row, picks = keys[k], out[k]
        m = 0
        for j in range(row.size):
            v = row[j]
            if m == count and v >= smallest[count - 1]:
                continue
            i = m if m < count else count - 1
            while i > 0 and smallest[i - 1] > v:
                smallest[i], picks[i] = smallest[i - 1], picks[i - 1]
                i -= 1
            smallest[i], picks[i] = v, j
            m = min(m + 1, count)
        for c in range(count):
            if picks[c] >= k:
                picks[c] += 1
    return out


@njit(cache=True)
def crossover(targets, mutants, cr, u, forced, lower, upper):
    """Binomial crossover, eq. (31), into ``mutants`` in place: component q of row k stays
    the mutant's if u[k, q] <= cr[k] or q == forced[k], else the target's. Returns whether
    any component lies outside [lower, upper] (to be reset, ``reset``)."""
    n, d = targets.shape
    outside = False
    for k in range(n):
        for q in range(d):
            if not (u[k, q] <= cr[k] or q == forced[k]):
                mutants[k, q] = targets[k, q]
            v = mutants[k, q]
            outside |= v < lower[q] or v > upper[q]
    return outside


@njit(cache=True)
def reset(trials, lower, upper, sample):
    """``Optimizer.repair`` in place: components outside [lower, upper] take ``sample``'s."""
    n, d = trials.shape
    for k in range(n):
        for q in range(d):
            if trials[k, q] < lower[q] or trials[k, q] > upper[q]:
                trials[k, q] = sample[k, q]


@njit(cache=True)
def greedy_selection(population, scores, trials, trial_scores):
    """``operators.greedy_selection``, eq. (32), in place; returns the mask of replacements."""
    won = np.empty(trial_scores.size, dtype=np.bool_)
    for k in range(trial_scores.size):
        won[k] = trial_scores[k] <= scores[k]
        if won[k]:
            for j in range(population.shape[1]):  # not a row assignment: see _pairwise_sum
                population[k, j] = trials[k, j]
            scores[k] = trial_scores[k]
    return won


@njit(cache=True)
def incumbent_indices(scores, feasible):
    """``Incumbents.observe``'s search: (k, j, first), the first lowest score, the first
    lowest feasible one and the first feasible candidate (j = first = -1 if none is; every
    candidate is feasible if ``feasible`` is None); k = -1 if a score is NaN."""
    k, j, first = 0, -1, -1
    for i in range(scores.size):
        v = scores[i]
        if np.isnan(v):
            return -1, -1, -1
        if v < scores[k]:
            k = i
        if feasible is None or feasible[i]:
            if first < 0:
                first = j = i
            elif v < scores[j]:
                j = i
    return k, j, first


@njit(cache=True)
def strategies(p, u):
    """Strategy per trial with probabilities p (SaDE's Step 5) from uniforms u: the
    ``searchsorted`` of each in the normalised cumulative sum, capped at the last one."""
    n = p.size
    cum = np.empty(n)
    total = 0.0
    for i in range(n):
        total += p[i]
        cum[i] = total
    for i in range(n):
        cum[i] = cum[i] / total
    out = np.empty(u.size, dtype=np.int64)
    for k in range(u.size):
        i = 0
        while i < n - 1 and cum[i] <= u[k]:
            i += 1
        out[k] = i
    return out


@njit(cache=True)
def _split(uniforms, n, d, before):
    """The keys of ``operators.distinct_indices`` (n x n - 1, after ``before`` others) and
    the uniforms of ``operators.binomial_crossover`` (n x d, last) of
    ``Optimizer.crossover_draws``."""
    keys = uniforms[before : before + n * (n - 1)].reshape((n, n - 1))
    return keys, uniforms[uniforms.size - n * d :].reshape((n, d))


@njit(cache=True)
def _rand_1_trials(pop, f, cr, uniforms, forced, lower, upper, before):
    """``rand_1_trials`` with the keys ``before`` uniforms into ``uniforms``."""
    n, d = pop.shape
    keys, u = _split(uniforms, n, d, before)
    r = smallest_keys(keys, 3)
    mutants = np.empty_like(pop)
    for k in range(n):
        for q in range(d):
            mutants[k, q] = pop[r[k, 0], q] + f[k] * (pop[r[k, 1], q] - pop[r[k, 2], q])
    return mutants, crossover(pop, mutants, cr, u, forced, lower, upper)


@njit(cache=True)
def rand_1_trials(pop, f, cr, uniforms, forced, lower, upper):
    """DE/rand/1/bin (``DE``): mutants v = X_r1 + F (X_r2 - X_r3) (eq. 27), r from the keys
    in ``uniforms`` (``_split``), crossed over (eq. 31). Returns the trials and whether any
    component lies outside the bounds."""
    return _rand_1_trials(pop, f, cr, uniforms, forced, lower, upper, 0)


@njit(cache=True)
def jde_trials(pop, F, CR, tau1, tau2, F_l, F_u, uniforms, forced, lower, upper):
    """``JDE._ask``: each row's F and CR regenerated from the first 4 n uniforms (rows
    rand1..rand4 of Brest et al.), then DE/rand/1/bin with them. Returns the trials, whether
    any component is outside the bounds, and the trial F and CR."""
    n = pop.shape[0]
    f = np.empty(n)
    cr = np.empty(n)
    for k in range(n):
        f[k] = F_l + uniforms[k] * F_u if uniforms[n + k] < tau1 else F[k]
        cr[k] = uniforms[2 * n + k] if uniforms[3 * n + k] < tau2 else CR[k]
    trials, outside = _rand_1_trials(pop, f, cr, uniforms, forced, lower, upper, 4 * n)
    return trials, outside, f, cr


@njit(cache=True)
def _mutant(s, x, best, a, b, c, e, g, f):
    """One component of the mutant of SaDE's strategy s (eqs. 27-30), in the order of
    ``operators``' formulas; a..g are the components of X_r1..X_r5."""
    if s == 0:  # rand/1, eq. (27)
        return a + f * (b - c)
    if s == 1:  # rand/2, eq. (28)
        return a + f * (b - c + e - g)
    if s == 2:  # eq. (29): X_i + F (X_best - X_i + X_r1 - X_r2 + X_r3 - X_r4)
        return x + f * (best - x + a - b + c - e)
    return x + f * (a - x + b - c)  # current-to-rand, eq. (30)


@njit(cache=True)
def _strategy_trials(pop, best, strategy, f, cr, pool, k_rand, uniforms, forced, lower, upper):
    """Each row's mutant by its strategy, crossed over with its CR: ``pool[s]`` numbers
    strategy s as ``_mutant`` does (0-3), or is 4 for Qin et al.'s current-to-rand/1 with
    K = k_rand[k]; r1..r5 from the keys in ``uniforms``, X_best is row ``best``."""
    n, d = pop.shape
    keys, u = _split(uniforms, n, d, 0)
    r = smallest_keys(keys, 5)
    mutants = np.empty_like(pop)
    for k in range(n):
        s, rk = pool[strategy[k]], r[k]
        for q in range(d):
            x, a, b, c = pop[k, q], pop[rk[0], q], pop[rk[1], q], pop[rk[2], q]
            if s == 4:
                mutants[k, q] = x + k_rand[k] * (a - x) + f[k] * (b - c)
            else:
                e, g = pop[rk[3], q], pop[rk[4], q]
                mutants[k, q] = _mutant(s, x, pop[best, q], a, b, c, e, g, f[k])
    return mutants, crossover(pop, mutants, cr, u, forced, lower, upper)


@njit(cache=True)
def sade_trials(
    pop, best, p, cr_mean, f_mean, sigma, f_floor, u, normal, uniforms, forced, lower, upper
):
    """``SaDE._ask``: strategy, CR and F per trial (eq. 26) from the uniforms u and the
    standard normals (2 x n), CR clipped to [0, 1] and F raised to ``f_floor``; each row's
    mutant by its strategy (eqs. 27-30; X_best is row ``best``, r1..r5 from the keys in
    ``uniforms``), crossed over (eq. 31). Returns the trials, whether any component lies
    outside the bounds, and the strategy, CR and F of every trial."""
    strategy = strategies(p, u)
    n = u.size
    cr = np.empty(n)
    f = np.empty(n)
    for k in range(n):
        cr[k] = min(max(cr_mean[strategy[k]] + normal[0, k] * sigma, 0.0), 1.0)
        f[k] = max(f_mean[strategy[k]] + normal[1, k] * sigma, f_floor)
    pool = np.arange(4)
    args = (uniforms, forced, lower, upper)
    trials, outside = _strategy_trials(pop, best, strategy, f, cr, pool, f, *args)
    return trials, outside, strategy, cr, f


@njit(cache=True)
def qin_ask(
    pop, best, p, cr_m, cr_sigma, f_mean, f_sigma, normals, uniforms, lower, upper, low, span
):
    """``sade_qin2009.qin_trials``: strategy (rand/1, rand-to-best/2 in eq. 29's form,
    rand/2, current-to-rand/1 with K, no crossover), CR and F per trial, r1..r5 from the
    keys, crossover, resets. Returns (trials, strategy, CR, F, True), or False last if the
    normals for CR ran out."""
    n, d = pop.shape
    strategy = strategies(p, uniforms[:n])
    means = np.empty(n)
    f = np.empty(n)
    for k in range(n):
        means[k] = cr_m[strategy[k]]
        f[k] = f_mean + f_sigma * normals[k]
    cr, drawn = bounded_normal(means, cr_sigma, normals[n:])
    if not drawn:
        return pop, strategy, cr, f, False
    crossover_cr = np.empty(n)
    for k in range(n):
        crossover_cr[k] = 1.0 if strategy[k] == 3 else cr[k]
    start = n + n * (n - 1) + n + n * d  # the keys, K and the crossover's uniforms, in order
    forced = np.empty(n, dtype=np.int64)
    for k in range(n):
        forced[k] = int(uniforms[start + k] * d)
    pool = np.array([0, 2, 1, 4])
    k_rand = uniforms[n + n * (n - 1) : 2 * n + n * (n - 1)]
    args = (k_rand, uniforms[n:start], forced, lower, upper)
    trials, outside = _strategy_trials(pop, best, strategy, f, crossover_cr, pool, *args)
    if outside:
        reset(trials, lower, upper, low + span * uniforms[start + n :].reshape((n, d)))
    return trials, strategy, cr, f, True


@njit(cache=True)
def pbest_mutants(pop, pbest, r1, union, r2, f, weighted, f_weight, lower, upper):
    """DE/current-to-pbest/1 (``operators.current_to_pbest_1``), or with ``weighted``
    current-to-pBest-w/1 (``operators.current_to_pbest_w_1``, F_w = f_weight F), with JADE's
    midpoint repair (``operators.midpoint_repair``): v = X_i + F (X_pbest - X_i + X_r1 -
    X~_r2), or v = X_i + F_w (X_pbest - X_i) + F (X_r1 - X~_r2)."""
    n, d = pop.shape
    mutants = np.empty_like(pop)
    for k in range(n):
        fw = f_weight * f[k]
        for q in range(d):
            x = pop[k, q]
            if weighted:
                v = x + fw * (pop[pbest[k], q] - x) + f[k] * (pop[r1[k], q] - union[r2[k], q])
            else:
                v = x + f[k] * (pop[pbest[k], q] - x + pop[r1[k], q] - union[r2[k], q])
            if v < lower[q]:
                v = 0.5 * (lower[q] + x)
            if v > upper[q]:
                v = 0.5 * (upper[q] + x)
            mutants[k, q] = v
    return mutants


@njit(cache=True)
def sade_tally(population, scores, trials, trial_scores, strategy, cr, f, tallies):
    """``SaDE._tell``'s selection (eq. 32) and bookkeeping in one pass: ``tallies`` rows are
    the successes, failures, and the sums of the successful CR and F per strategy (each
    generation's sums first on their own, then added, as ``np.bincount`` and ``+=`` do).
    Returns the mask of replacements."""
    won = greedy_selection(population, scores, trials, trial_scores)
    sums = np.zeros((2, tallies.shape[1]))
    for k in range(won.size):
        s = strategy[k]
        if won[k]:
            tallies[0, s] += 1.0
            sums[0, s] += cr[k]
            sums[1, s] += f[k]
        else:
            tallies[1, s] += 1.0
    for s in range(tallies.shape[1]):
        tallies[2, s] += sums[0, s]
        tallies[3, s] += sums[1, s]
    return won


@njit(cache=True)
def qin_tally(population, scores, trials, trial_scores, strategy, cr, slot, ns, nf, *rings):
    """``SaDEQin2009._tell``'s selection (eq. 32) and its rings' row ``slot``: successes
    ``ns`` and failures ``nf`` per strategy, and each trial's CR, strategy and outcome."""
    ring_cr, ring_strategy, ring_won = rings
    won = greedy_selection(population, scores, trials, trial_scores)
    ns[slot] = 0
    nf[slot] = 0
    for k in range(won.size):
        if won[k]:
            ns[slot, strategy[k]] += 1
        else:
            nf[slot, strategy[k]] += 1
    for k in range(won.size):  # element by element: see _pairwise_sum
        ring_cr[slot, k] = cr[k]
        ring_strategy[slot, k] = strategy[k]
        ring_won[slot, k] = won[k]


@njit(cache=True)
def qin_adapt(ns, nf, epsilon, p, ring_cr, ring_strategy, ring_won, cr_m):
    """``SaDEQin2009._adapt`` in place: p_k from the success rates in the rings (+ epsilon,
    normalised) and CRm_k the median CR of strategy k's successes (unchanged if none)."""
    strategies = p.size
    rate = np.zeros(strategies)
    for k in range(strategies):
        tries = ns[:, k].sum() + nf[:, k].sum()
        if tries > 0:
            rate[k] = ns[:, k].sum() / tries
        rate[k] += epsilon
    total = _pairwise_sum(rate)
    for k in range(strategies):
        p[k] = rate[k] / total
    values = np.empty((strategies, ring_cr.size))
    counts = np.zeros(strategies, dtype=np.int64)
    flat_cr, flat_s, flat_won = ring_cr.ravel(), ring_strategy.ravel(), ring_won.ravel()
    for i in range(flat_cr.size):
        if flat_won[i]:
            k = flat_s[i]
            values[k, counts[k]] = flat_cr[i]
            counts[k] += 1
    for k in range(strategies):
        if counts[k]:
            cr_m[k] = np.median(values[k, : counts[k]])


@njit(cache=True)
def bounded_normal(means, sigma, normals):
    """``sade_qin2009.bounded_normal``: means + sigma N, the rows outside [0, 1] redrawn from
    the next ``normals`` in index order, round after round; (values, False) if they run
    out."""
    n = means.size
    values = np.empty(n)
    if normals.size < n:
        return values, False
    for k in range(n):
        values[k] = means[k] + sigma * normals[k]
    used = n
    out = np.empty(n, dtype=np.int64)
    while True:
        m = 0
        for k in range(n):
            if values[k] < 0 or values[k] > 1:
                out[m] = k
                m += 1
        if m == 0:
            return values, True
        if used + m > normals.size:
            return values, False
        for i in range(m):
            values[out[i]] = means[out[i]] + sigma * normals[used + i]
        used += m


@njit(cache=True)
def _block_sum(a, lo, n):
    """numpy's pairwise sum of a[lo:lo + n] for n <= 128: below 8 values in order, else 8
    interleaved partial sums combined as a tree, then the rest in order."""
    if n < 8:
        res = -0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        j = lo + i
        r0, r1, r2, r3 = r0 + a[j], r1 + a[j + 1], r2 + a[j + 2], r3 + a[j + 3]
        r4, r5, r6, r7 = r4 + a[j + 4], r5 + a[j + 5], r6 + a[j + 6], r7 + a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for j in range(lo + i, lo + n):
        res += a[j]
    return res


@njit(cache=True)
def _pairwise_sum(a):
    """numpy's sum of a float64 array (``np.add.reduce``): blocks of at most 128 values
    (``_block_sum``), larger ranges split in halves rounded down to a multiple of 8 and
    added as a tree. Without recursion (numba's cache does not hold recursive functions)."""
    if a.size <= 128:
        return _block_sum(a, 0, a.size)
    # post-order walk of the split tree: start, length and children done of each pending
    # node, element by element (a row assigned or unpacked as a tuple compiles numba's
    # shape checks and their messages, seconds of compilation)
    starts = np.empty(128, dtype=np.int64)
    lengths = np.empty(128, dtype=np.int64)
    done = np.zeros(128, dtype=np.bool_)
    values = np.empty(128)
    starts[0], lengths[0] = 0, a.size
    top, count = 1, 0
    while top:
        top -= 1
        lo, n = starts[top], lengths[top]
        if n <= 128:
            values[count] = _block_sum(a, lo, n)
            count += 1
            continue
        if done[top]:
            count -= 1
            values[count - 1] += values[count]
            continue
        half = n // 2 - (n // 2) % 8
        done[top] = True
        starts[top + 1], lengths[top + 1], done[top + 1] = lo + half, n - half, False
        starts[top + 2], lengths[top + 2], done[top + 2] = lo, half, False
        top += 3
    return values[0]


@njit(cache=True)
def finite_mean_std(scores):
    """``base.finite_mean_std`` with numpy's very sums: mean and population standard
    deviation of the finite scores (NaN, NaN if none)."""
    finite = np.empty(scores.size)
    n = 0
    for v in scores:
        if np.isfinite(v):
            finite[n] = v
            n += 1
    if n == 0:
        return np.nan, np.nan
    finite = finite[:n]
    mean = _pairwise_sum(finite) / n
    squares = np.empty(n)
    for i in range(n):
        squares[i] = (finite[i] - mean) ** 2
    return mean, np.sqrt(_pairwise_sum(squares) / n)


@njit(cache=True, error_model="numpy")
def _before(x, y):
    """x sorts strictly before y: smaller, or a number before a NaN (numpy's order)."""
    return x < y or (np.isnan(y) and not np.isnan(x))


@njit(cache=True, error_model="numpy")
def stable_argsort(values):
    """``np.argsort(values, kind="mergesort")``: positions by increasing value, ties and
    NaNs (last) in position order. A bottom-up merge sort: numba's own ``argsort``
    compiles for seconds."""
    n = values.size
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[i] = i
    merged = np.empty(n, dtype=np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid, hi = min(lo + width, n), min(lo + 2 * width, n)
            i, j = lo, mid
            for k in range(lo, hi):
                if j < hi and (i >= mid or _before(values[order[j]], values[order[i]])):
                    merged[k] = order[j]
                    j += 1
                else:
                    merged[k] = order[i]
                    i += 1
        order, merged = merged, order
        width *= 2
    return order


@njit(cache=True, error_model="numpy")
def _truncated_cauchy(loc, normals, cap):
    """``shade.truncated_cauchy``: F = loc + 0.1 Cauchy, each Cauchy the ratio of a pair of
    ``normals``, the rows with F <= 0 redrawn from the next pairs in index order, then cut
    to ``cap``. Returns (F, False) if the pairs run out."""
    n, pairs = loc.size, normals.size // 2
    f = np.empty(n)
    if pairs < n:
        return f, False
    for k in range(n):
        f[k] = loc[k] + 0.1 * (normals[2 * k] / normals[2 * k + 1])
    used = n
    low = np.empty(n, dtype=np.int64)
    while True:
        m = 0
        for k in range(n):
            if f[k] <= 0:
                low[m] = k
                m += 1
        if m == 0:
            for k in range(n):
                if f[k] > cap:  # np.minimum(f, cap): NaN stays NaN
                    f[k] = cap
            return f, True
        if used + m > pairs:
            return f, False
        for i in range(m):
            j = used + i
            f[low[i]] = loc[low[i]] + 0.1 * (normals[2 * j] / normals[2 * j + 1])
        used += m


@njit(cache=True, error_model="numpy")
def shade_trials(
    pop, scores, archive, M_F, M_CR, p_low, p_high, random_p, stage, uniforms, normals, lower, upper
):
    """``shade.pbest_trials``: SHADE's, L-SHADE's and jSO's trials from one generation's
    uniforms and normals, ``stage`` = (CR floor, F cap, weighted, F_w / F) (see there).
    Returns (trials, CR, F, True), or False last if the normals for F ran out."""
    n, d = pop.shape
    cr_floor, f_cap, weighted, f_weight = stage
    memory = M_F.size
    cr = np.empty(n)
    loc = np.empty(n)
    for k in range(n):
        slot = int(uniforms[k] * memory)
        m = M_CR[slot]  # NaN: an L-SHADE slot that has reached its terminal value
        cr[k] = 0.0 if np.isnan(m) else min(max(m + 0.1 * normals[k], 0.0), 1.0)
        cr[k] = max(cr[k], cr_floor)
        loc[k] = M_F[slot]
    f, drawn = _truncated_cauchy(loc, normals[n:], f_cap)
    if not drawn:
        return pop, cr, f, False
    order = stable_argsort(scores)
    union = np.concatenate((pop, archive)) if archive.shape[0] else pop
    size = union.shape[0]
    pbest = np.empty(n, dtype=np.int64)
    r1 = np.empty(n, dtype=np.int64)
    r2 = np.empty(n, dtype=np.int64)
    forced = np.empty(n, dtype=np.int64)
    for k in range(n):
        p = p_low + (p_high - p_low) * uniforms[n + k] if random_p else p_high
        pbest[k] = order[int(uniforms[2 * n + k] * max(int(np.rint(p * n)), 2))]
        a = int(uniforms[3 * n + k] * (n - 1))
        if a >= k:
            a += 1
        b = int(uniforms[4 * n + k] * (size - 2))
        if b >= min(k, a):
            b += 1
        if b >= max(k, a):
            b += 1
        r1[k], r2[k] = a, b
        forced[k] = int(uniforms[5 * n + k] * d)
    mutants = pbest_mutants(pop, pbest, r1, union, r2, f, weighted, f_weight, lower, upper)
    u = uniforms[6 * n : 6 * n + n * d].reshape((n, d))
    crossover(pop, mutants, cr, u, forced, lower, upper)
    return mutants, cr, f, True


@njit(cache=True, error_model="numpy")
def _product(a, b):
    """a * b element by element (an array expression compiles numba's broadcasting, seconds
    of compilation)."""
    out = np.empty(a.size)
    for i in range(a.size):
        out[i] = a[i] * b[i]
    return out


@njit(cache=True, error_model="numpy")
def _take(a, index):
    """a[index] for vectors, element by element."""
    out = np.empty(index.size, dtype=a.dtype)
    for i in range(index.size):
        out[i] = a[index[i]]
    return out


@njit(cache=True, error_model="numpy")
def _rows(a, index):
    """a[index] for a matrix ``a`` and an index vector, element by element (a row
    assignment compiles numba's shape checks: see ``_pairwise_sum``)."""
    out = np.empty((index.size, a.shape[1]), dtype=a.dtype)
    for i in range(index.size):
        for j in range(a.shape[1]):
            out[i, j] = a[index[i], j]
    return out


@njit(cache=True, error_model="numpy")
def _smallest_in_order(values, count):
    """The positions of the ``count`` smallest of ``values`` (stable: ties by position),
    in increasing position: ``np.sort(np.argsort(values, kind="mergesort")[:count])``."""
    chosen = np.zeros(values.size, dtype=np.bool_)
    order = stable_argsort(values)
    for i in range(count):
        chosen[order[i]] = True
    out = np.empty(count, dtype=np.int64)
    m = 0
    for i in range(values.size):
        if chosen[i]:
            out[m] = i
            m += 1
    return out


@njit(cache=True, error_model="numpy")
def _lehmer_mean(s, w):
    """``operators.weighted_lehmer_mean`` with numpy's sums."""
    ws = _product(w, s)
    den = _pairwise_sum(ws)
    return _pairwise_sum(_product(ws, s)) / den if den > 0 else 0.0


@njit(cache=True, error_model="numpy")
def _memory_means(M_F, M_CR):
    """``SHADE.memory_means`` for ``shade_tell``: the means of M_F and M_CR, terminal
    (NaN) slots as 0."""
    cr = np.empty(M_CR.size)
    for k in range(M_CR.size):
        cr[k] = 0.0 if np.isnan(M_CR[k]) else M_CR[k]
    return _pairwise_sum(M_F) / M_F.size, _pairwise_sum(cr) / cr.size


@njit(cache=True, error_model="numpy")
def shade_tell(
    population,
    scores,
    trials,
    trial_scores,
    cr,
    f,
    M_F,
    M_CR,
    slot,
    slots,
    lehmer_cr,
    averaged,
    archive,
    keys,
    n_after,
    size,
):
    """``SHADE._tell`` (and L-SHADE's and jSO's): selection, the success-history update of
    M_F and M_CR (in place; slot ``slot`` of the first ``slots``, averaged with its old
    value if ``averaged``), the archive, the population reduced to its ``n_after`` best and the
    archive trimmed to ``size`` rows by ``keys``. Returns (population, scores, archive,
    slot, F_mean, CR_mean)."""
    m = trials.shape[0]
    better = np.empty(m, dtype=np.int64)
    count = 0
    for k in range(m):
        if trial_scores[k] < scores[k]:
            better[count] = k
            count += 1
    better = better[:count]
    gain = np.empty(count)
    for i in range(count):
        gain[i] = scores[better[i]] - trial_scores[better[i]]
    parents = _rows(population, better)
    for k in range(m):
        if trial_scores[k] <= scores[k]:
            for j in range(population.shape[1]):  # not a row assignment: see _pairwise_sum
                population[k, j] = trials[k, j]
            scores[k] = trial_scores[k]
    if count:
        s_cr, s_f = _take(cr, better), _take(f, better)
        weights = gain
        if np.isinf(gain).any():
            weights = np.empty(count)
            for i in range(count):
                weights[i] = 1.0 if np.isinf(gain[i]) else 0.0
        total = _pairwise_sum(weights)
        w = np.empty(count)
        for i in range(count):
            w[i] = weights[i] / total
        old_f, old_cr = M_F[slot], M_CR[slot]
        if not lehmer_cr:
            M_CR[slot] = _pairwise_sum(_product(w, s_cr))
        elif np.isnan(old_cr) or s_cr.max() == 0:
            M_CR[slot] = np.nan
        else:
            M_CR[slot] = _lehmer_mean(s_cr, w)
        M_F[slot] = _lehmer_mean(s_f, w)
        if averaged:
            M_F[slot], M_CR[slot] = (M_F[slot] + old_f) / 2, (M_CR[slot] + old_cr) / 2
        slot = (slot + 1) % slots
        archive = np.concatenate((archive, parents))
    if n_after < population.shape[0]:
        keep = _smallest_in_order(scores, n_after)
        population, scores = _rows(population, keep), _take(scores, keep)
    if archive.shape[0] > size:
        archive = _rows(archive, _smallest_in_order(keys[: archive.shape[0]], size))
    f_mean, cr_mean = _memory_means(M_F, M_CR)
    return population, scores, archive, slot, f_mean, cr_mean
