//! Binary C-SVC by sequential minimal optimisation (Platt 1998) with LIBSVM's
//! second-order working-set selection (Fan, Chen & Lin 2005, "WSS 2"), the same solver
//! scikit-learn's `SVC` runs, without shrinking. `Q` is either precomputed whole by one
//! GEMM (when it fits the cache budget: SMO ends up touching most rows of these problems)
//! or computed on demand, a few rows at a time, in a least-recently-used cache of tiles
//! that gives the same values bit for bit.
//!
//! Dual: `min ½αᵀQα − eᵀα` s.t. `yᵀα = 0`, `0 ≤ α_i ≤ C`, `Q_ij = y_i y_j K(x_i, x_j)`.

use super::kernel::{dot_rows_into, Kernel, MIN_TILE_ROWS};

/// Rows of `Q` on demand.
pub(crate) trait QMatrix {
    /// Makes row `i` available to [`QMatrix::get`]; the two most recently ensured rows
    /// stay available.
    fn ensure(&mut self, i: usize);
    /// Row `i` (after `ensure(i)`).
    fn get(&self, i: usize) -> &[f64];
    /// `Q_ii`.
    fn diag(&self) -> &[f64];
}

/// The whole `Q = (y yᵀ) ∘ K` in memory (when `m² · 8` bytes fit the cache budget).
pub(crate) struct DenseQ {
    n: usize,
    q: Vec<f64>,
    diag: Vec<f64>,
}

impl DenseQ {
    /// Folds the signs `y` into a Gram matrix of exactly the problem's rows.
    pub fn new(mut gram: Vec<f64>, y: &[i8]) -> Self {
        let n = y.len();
        fold_signs(&mut gram, 0, y);
        let diag = (0..n).map(|i| gram[i * n + i]).collect();
        Self { n, q: gram, diag }
    }
}

impl QMatrix for DenseQ {
    fn ensure(&mut self, _i: usize) {}
    fn get(&self, i: usize) -> &[f64] {
        &self.q[i * self.n..(i + 1) * self.n]
    }
    fn diag(&self) -> &[f64] {
        &self.diag
    }
}

/// Turns rows `first..` of a kernel block (row-major, `y.len()` columns) into rows of `Q`:
/// `Q_ij = y_i y_j K_ij`, the one place both matrices fold the signs in.
fn fold_signs(block: &mut [f64], first: usize, y: &[i8]) {
    for (a, row) in block.chunks_exact_mut(y.len().max(1)).enumerate() {
        for (v, &yb) in row.iter_mut().zip(y) {
            *v *= (y[first + a] * yb) as f64;
        }
    }
}

/// Rows of `Q` computed on demand, a tile of consecutive rows at a time, with a
/// least-recently-used cache of at most `max_tiles` tiles (>= 2, so the two most recently
/// ensured rows stay).
///
/// Every tile is one [`dot_rows_into`] product of at least [`MIN_TILE_ROWS`] rows (or all
/// of them), and the kernel is applied by the same [`Kernel::apply`] as the whole Gram,
/// with the norms taken from the tiles' own diagonals: every row equals the [`DenseQ`] row
/// bit for bit, so the cache size (and the memory budget that sets it) never changes a fit.
///
/// The cached tiles live in one slab of equal slots, allocated once: a tile evicted hands
/// its slot to the next. Tiles as separate allocations of a problem-dependent size left
/// the allocator's arenas holding freed caches of earlier problems that the next problem's
/// tiles did not fit; one slab is one mapping, returned to the system whole when the
/// problem ends.
pub(crate) struct CachedQ<'a> {
    x: &'a [f64],
    d: usize,
    y: &'a [i8],
    kernel: Kernel,
    tile_rows: usize,
    norms: Vec<f64>,
    /// The slots, one tile (`slot_len` values) each.
    slab: Vec<f64>,
    slot_len: usize,
    /// Slot of each tile ([`CachedQ::EMPTY`]: not cached).
    slot_of: Vec<u32>,
    /// Tile held by each slot.
    owner: Vec<usize>,
    /// When each tile was last ensured (a counter).
    used: Vec<u64>,
    clock: u64,
    diag: Vec<f64>,
}

impl<'a> CachedQ<'a> {
    /// Rows per tile: as few as faer's GEMM path allows (see [`dot_rows_into`]), so a miss
    /// computes little more than the row it needs.
    const TILE_ROWS: usize = MIN_TILE_ROWS;
    /// [`CachedQ::slot_of`] of a tile not in the cache.
    const EMPTY: u32 = u32::MAX;

    /// A cache of at most `budget_bytes` of tiles (but always two) over the rows `x`
    /// (`m × d`) with signs `y`. One pass over every tile at the start reads the diagonal
    /// (the RBF norms and `Q_ii`) off the products themselves, and keeps the first tiles
    /// that fit.
    pub fn new(x: &'a [f64], d: usize, y: &'a [i8], kernel: Kernel, budget_bytes: usize) -> Self {
        let m = y.len();
        let tile_rows = Self::TILE_ROWS.max(MIN_TILE_ROWS);
        let n_tiles = m.div_ceil(tile_rows).max(1);
        let mut q = Self {
            x,
            d,
            y,
            kernel,
            tile_rows,
            norms: vec![0.0; m],
            slab: Vec::new(),
            slot_len: 0,
            slot_of: vec![Self::EMPTY; n_tiles],
            owner: Vec::new(),
            used: vec![0; n_tiles],
            clock: 0,
            diag: vec![0.0; m],
        };
        // Every tile has `tile_rows` rows (the last one ends at `m` and overlaps its
        // neighbour), or all of them when there are fewer.
        q.slot_len = q.tile_range(0).len() * m;
        let max_tiles = (budget_bytes / (q.slot_len * 8).max(1)).max(2);
        let n_slots = n_tiles.min(max_tiles);
        q.slab = vec![0.0; n_slots * q.slot_len];
        let mut scratch = vec![0.0; q.slot_len];
        for t in 0..n_tiles {
            let rows = q.tile_range(t);
            let dots = if t < n_slots {
                let values = q.slot_range(t);
                &mut q.slab[values]
            } else {
                &mut scratch[..]
            };
            dot_rows_into(x, d, rows.clone(), dots);
            for (r, i) in rows.enumerate() {
                q.norms[i] = dots[r * m + i];
            }
        }
        drop(scratch);
        for (i, diag) in q.diag.iter_mut().enumerate() {
            let mut v = [q.norms[i]];
            kernel.apply(&mut v, &q.norms[i..=i], &q.norms[i..=i]);
            *diag = v[0];
        }
        for t in 0..n_slots {
            q.finish(t, t);
            q.slot_of[t] = t as u32;
            q.owner.push(t);
        }
        q
    }

    /// Rows of tile `t`: `tile_rows` each, so that every slot has one size; the last tile
    /// is the last `tile_rows` rows, overlapping the one before when `tile_rows` does not
    /// divide `m` (its rows there are served by that tile, [`CachedQ::tile_of`]; both hold
    /// the same bits). With fewer rows than `tile_rows`, one tile of all of them.
    fn tile_range(&self, t: usize) -> std::ops::Range<usize> {
        let m = self.y.len();
        if m <= self.tile_rows {
            return 0..m;
        }
        let start = if t + 1 == self.slot_of.len() {
            m - self.tile_rows
        } else {
            t * self.tile_rows
        };
        start..start + self.tile_rows
    }

    /// Where the values of `slot` lie in the slab.
    fn slot_range(&self, slot: usize) -> std::ops::Range<usize> {
        slot * self.slot_len..(slot + 1) * self.slot_len
    }

    /// The values in `slot`.
    fn slot(&self, slot: usize) -> &[f64] {
        &self.slab[self.slot_range(slot)]
    }

    /// Makes the dot products of tile `t` in `slot` into rows of `Q`: kernel, then signs.
    fn finish(&mut self, slot: usize, t: usize) {
        let rows = self.tile_range(t);
        let values = self.slot_range(slot);
        let dots = &mut self.slab[values];
        self.kernel
            .apply(dots, &self.norms[rows.clone()], &self.norms);
        fold_signs(dots, rows.start, self.y);
    }

    /// The tile serving row `i`.
    fn tile_of(&self, i: usize) -> usize {
        (i / self.tile_rows).min(self.slot_of.len() - 1)
    }
}

impl QMatrix for CachedQ<'_> {
    fn ensure(&mut self, i: usize) {
        let t = self.tile_of(i);
        self.clock += 1;
        self.used[t] = self.clock;
        if self.slot_of[t] != Self::EMPTY {
            return;
        }
        // Every slot is filled at construction: evict the least recently used tile.
        let slot = (0..self.owner.len())
            .min_by_key(|&s| self.used[self.owner[s]])
            .expect("at least one slot");
        self.slot_of[self.owner[slot]] = Self::EMPTY;
        self.owner[slot] = t;
        self.slot_of[t] = slot as u32;
        let (rows, values) = (self.tile_range(t), self.slot_range(slot));
        dot_rows_into(self.x, self.d, rows, &mut self.slab[values]);
        self.finish(slot, t);
    }
    fn get(&self, i: usize) -> &[f64] {
        let t = self.tile_of(i);
        let m = self.y.len();
        let r = i - self.tile_range(t).start;
        let slot = self.slot_of[t];
        assert!(slot != Self::EMPTY, "row ensured before get");
        &self.slot(slot as usize)[r * m..(r + 1) * m]
    }
    fn diag(&self) -> &[f64] {
        &self.diag
    }
}

/// Solver output.
pub(crate) struct Solution {
    pub alpha: Vec<f64>,
    pub rho: f64,
    pub iterations: usize,
    pub converged: bool,
}

const TAU: f64 = 1e-12;

/// `quad` where it is positive, else `TAU` (LIBSVM's guard against a non-positive
/// curvature along the working pair).
fn curvature(quad: f64) -> f64 {
    if quad > 0.0 {
        quad
    } else {
        TAU
    }
}

/// Solves the dual for labels `y ∈ {−1, +1}`, box `C` (per sign: `c_pos`, `c_neg`),
/// stopping tolerance `eps` on the maximal KKT violation (LIBSVM default 1e-3).
pub(crate) fn solve(
    q: &mut dyn QMatrix,
    y: &[i8],
    c_pos: f64,
    c_neg: f64,
    eps: f64,
    max_iter: usize,
) -> Solution {
    let mut s = Dual::new(y, c_pos, c_neg, q.diag());
    let mut iter = 0;
    let mut converged = false;
    while iter < max_iter {
        let Some((i, gmax)) = s.select_i() else {
            converged = true;
            break;
        };
        q.ensure(i);
        let (gmax2, j) = s.select_j(i, gmax, q.get(i));
        if gmax + gmax2 < eps {
            converged = true;
            break;
        }
        let Some(j) = j else {
            converged = true;
            break;
        };
        iter += 1;
        q.ensure(j);
        q.ensure(i);
        let (qi, qj) = (q.get(i), q.get(j));
        let (oi, oj) = (s.alpha[i], s.alpha[j]);
        s.update_pair(i, j, qi[j]);
        s.update_gradient(qi, qj, s.alpha[i] - oi, s.alpha[j] - oj);
    }
    Solution {
        rho: s.rho(),
        alpha: s.alpha,
        iterations: iter,
        converged,
    }
}

/// The state of one solve: dual variables `α` and the gradient `G = Qα − e`.
struct Dual<'a> {
    y: &'a [i8],
    c_pos: f64,
    c_neg: f64,
    alpha: Vec<f64>,
    g: Vec<f64>,
    /// `Q_ii`.
    qd: Vec<f64>,
}

impl<'a> Dual<'a> {
    /// `α = 0`, so `G = −e`.
    fn new(y: &'a [i8], c_pos: f64, c_neg: f64, qd: &[f64]) -> Self {
        let n = y.len();
        Dual {
            y,
            c_pos,
            c_neg,
            alpha: vec![0.0f64; n],
            g: vec![-1.0f64; n],
            qd: qd.to_vec(),
        }
    }

    /// The box bound of variable `i`.
    fn c(&self, i: usize) -> f64 {
        if self.y[i] > 0 {
            self.c_pos
        } else {
            self.c_neg
        }
    }

    fn at_upper(&self, t: usize) -> bool {
        self.alpha[t] >= self.c(t)
    }

    fn at_lower(&self, t: usize) -> bool {
        self.alpha[t] <= 0.0
    }

    /// First index of working set selection 2 (Fan et al. 2005, Algorithm 1 / LIBSVM
    /// `select_working_set`): the maximal violation `−y_t G_t` over the variables that may
    /// move up, with that value; `None` when none may.
    fn select_i(&self) -> Option<(usize, f64)> {
        let (y, g) = (self.y, &self.g);
        let mut gmax = f64::NEG_INFINITY;
        let mut imax = usize::MAX;
        for t in 0..y.len() {
            if y[t] > 0 {
                if !self.at_upper(t) && -g[t] >= gmax {
                    gmax = -g[t];
                    imax = t;
                }
            } else if !self.at_lower(t) && g[t] >= gmax {
                gmax = g[t];
                imax = t;
            }
        }
        (imax != usize::MAX).then_some((imax, gmax))
    }

    /// Second index of working set selection 2 for `i` (row `qi` of `Q`): the variable
    /// that most decreases the second-order model of the objective, and the largest
    /// violation on the other side (`gmax2`, for the stopping test).
    fn select_j(&self, i: usize, gmax: f64, qi: &[f64]) -> (f64, Option<usize>) {
        let (y, g, qd) = (self.y, &self.g, &self.qd);
        let yi = y[i] as f64;
        let mut gmax2 = f64::NEG_INFINITY;
        let mut jmin = usize::MAX;
        let mut obj_min = f64::INFINITY;
        for t in 0..y.len() {
            if y[t] > 0 {
                if !self.at_lower(t) {
                    let grad_diff = gmax + g[t];
                    if g[t] >= gmax2 {
                        gmax2 = g[t];
                    }
                    if grad_diff > 0.0 {
                        let quad = qd[i] + qd[t] - 2.0 * yi * qi[t];
                        let obj = -(grad_diff * grad_diff) / curvature(quad);
                        if obj <= obj_min {
                            jmin = t;
                            obj_min = obj;
                        }
                    }
                }
            } else if !self.at_upper(t) {
                let grad_diff = gmax - g[t];
                if -g[t] >= gmax2 {
                    gmax2 = -g[t];
                }
                if grad_diff > 0.0 {
                    let quad = qd[i] + qd[t] + 2.0 * yi * qi[t];
                    let obj = -(grad_diff * grad_diff) / curvature(quad);
                    if obj <= obj_min {
                        jmin = t;
                        obj_min = obj;
                    }
                }
            }
        }
        (gmax2, (jmin != usize::MAX).then_some(jmin))
    }

    /// Analytic two-variable update of `α_i`, `α_j` with clipping to the box (LIBSVM
    /// `Solver::Solve`, written as there); `qij = Q_ij`.
    fn update_pair(&mut self, i: usize, j: usize, qij: f64) {
        let (ci, cj) = (self.c(i), self.c(j));
        let (qd, g, alpha) = (&self.qd, &self.g, &mut self.alpha);
        let (oi, oj) = (alpha[i], alpha[j]);
        if self.y[i] != self.y[j] {
            let quad = qd[i] + qd[j] + 2.0 * qij;
            let delta = (-g[i] - g[j]) / curvature(quad);
            let diff = oi - oj;
            alpha[i] += delta;
            alpha[j] += delta;
            if diff > 0.0 {
                if alpha[j] < 0.0 {
                    alpha[j] = 0.0;
                    alpha[i] = diff;
                }
            } else if alpha[i] < 0.0 {
                alpha[i] = 0.0;
                alpha[j] = -diff;
            }
            if diff > ci - cj {
                if alpha[i] > ci {
                    alpha[i] = ci;
                    alpha[j] = ci - diff;
                }
            } else if alpha[j] > cj {
                alpha[j] = cj;
                alpha[i] = cj + diff;
            }
        } else {
            let quad = qd[i] + qd[j] - 2.0 * qij;
            let delta = (g[i] - g[j]) / curvature(quad);
            let sum = oi + oj;
            alpha[i] -= delta;
            alpha[j] += delta;
            if sum > ci {
                if alpha[i] > ci {
                    alpha[i] = ci;
                    alpha[j] = sum - ci;
                }
            } else if alpha[j] < 0.0 {
                alpha[j] = 0.0;
                alpha[i] = sum;
            }
            if sum > cj {
                if alpha[j] > cj {
                    alpha[j] = cj;
                    alpha[i] = sum - cj;
                }
            } else if alpha[i] < 0.0 {
                alpha[i] = 0.0;
                alpha[j] = sum;
            }
        }
    }

    /// `G += Q_i Δα_i + Q_j Δα_j` (rows `qi`, `qj` of `Q`).
    fn update_gradient(&mut self, qi: &[f64], qj: &[f64], dai: f64, daj: f64) {
        for ((gk, a), b) in self.g.iter_mut().zip(qi).zip(qj) {
            *gk += a * dai + b * daj;
        }
    }

    /// Bias ρ: average of `y·G` over free vectors, else the midpoint of the feasible
    /// interval.
    fn rho(&self) -> f64 {
        let (mut ub, mut lb, mut sum_free, mut nr_free) =
            (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
        for t in 0..self.y.len() {
            let yg = self.y[t] as f64 * self.g[t];
            if self.at_upper(t) {
                if self.y[t] < 0 {
                    ub = ub.min(yg);
                } else {
                    lb = lb.max(yg);
                }
            } else if self.at_lower(t) {
                if self.y[t] > 0 {
                    ub = ub.min(yg);
                } else {
                    lb = lb.max(yg);
                }
            } else {
                nr_free += 1;
                sum_free += yg;
            }
        }
        if nr_free > 0 {
            sum_free / nr_free as f64
        } else if ub.is_finite() && lb.is_finite() {
            (ub + lb) / 2.0
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use crate::svm::kernel::every_kind;

    /// Every row the slab cache serves equals the whole `Q`'s row bit for bit, for caches
    /// of two slots (constant eviction), a few, and all, with fewer rows than a tile, a whole
    /// number of tiles and a last tile that overlaps its neighbour, after rows
    /// were ensured in a scattered order.
    #[test]
    fn cached_rows_equal_the_dense_rows_whatever_the_cache_holds() {
        let d = 6;
        let mut rng = SplitMix64::new(11);
        for (m, kind) in [3, 8, 37]
            .into_iter()
            .flat_map(|m| every_kind(3).map(|k| (m, k)))
        {
            let x: Vec<f64> = (0..m * d).map(|_| rng.next_f64() * 2.0 - 1.0).collect();
            let y: Vec<i8> = (0..m).map(|i| if i % 3 == 0 { 1 } else { -1 }).collect();
            let kernel = Kernel {
                kind,
                gamma: 0.4,
                coef0: 1.0,
            };
            let dense = DenseQ::new(kernel.gram(&x, d), &y);
            let slot_bytes = MIN_TILE_ROWS * m * 8;
            for budget in [0, 3 * slot_bytes, m * m * 8] {
                let mut q = CachedQ::new(&x, d, &y, kernel, budget);
                assert_eq!(q.diag(), dense.diag());
                for step in 0..4 * m {
                    let i = (step * 17 + step / m) % m;
                    q.ensure(i);
                    let same = q
                        .get(i)
                        .iter()
                        .zip(dense.get(i))
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(same, "m {m} {kind:?} budget {budget} row {i}");
                }
            }
        }
    }
}
