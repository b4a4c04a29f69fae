//! Banded LU factorisation of `I - gamma * P` for sparse state-to-state matrices, with a
//! bandwidth-reducing (reverse Cuthill-McKee) ordering chosen once per sparsity pattern.
//!
//! `I - gamma P` with P row-stochastic is strictly row diagonally dominant (the diagonal exceeds
//! the off-diagonal row sum by at least 1 - gamma), so elimination without pivoting is stable
//! and keeps the band. A 20x20 gridworld factors with bandwidth 20 in ~160k multiply-adds.

use super::simd::multiversion;

/// A symmetric permutation of the states that keeps the nonzeros of a pattern near the diagonal.
#[derive(Debug, Clone)]
pub struct BandOrdering {
    /// `perm[new] = old`.
    perm: Vec<usize>,
    /// `inv[old] = new`.
    inv: Vec<usize>,
    kl: usize,
    ku: usize,
}

impl BandOrdering {
    /// The better (smaller `kl + ku`) of the natural order and reverse Cuthill-McKee, for the
    /// CSR pattern `(row_start, cols)` of an `n x n` matrix (the diagonal is implied).
    pub fn for_pattern(n: usize, row_start: &[usize], cols: &[usize]) -> BandOrdering {
        let natural: Vec<usize> = (0..n).collect();
        let a = Self::with_perm(natural, row_start, cols);
        let b = Self::with_perm(reverse_cuthill_mckee(n, row_start, cols), row_start, cols);
        if b.kl + b.ku < a.kl + a.ku { b } else { a }
    }

    fn with_perm(perm: Vec<usize>, row_start: &[usize], cols: &[usize]) -> BandOrdering {
        let n = perm.len();
        let mut inv = vec![0; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old] = new;
        }
        let (mut kl, mut ku) = (0, 0);
        for s in 0..n {
            let i = inv[s];
            for &c in &cols[row_start[s]..row_start[s + 1]] {
                let j = inv[c];
                if i > j {
                    kl = kl.max(i - j);
                } else {
                    ku = ku.max(j - i);
                }
            }
        }
        BandOrdering { perm, inv, kl, ku }
    }

    pub fn bandwidths(&self) -> (usize, usize) {
        (self.kl, self.ku)
    }

    /// The bandwidths [`BandLu`] stores: `kl` and `ku` rounded up to whole vectors, at least
    /// one vector each (a zero bandwidth, as in a pattern of self-loops or a one-way chain,
    /// is stored as one vector of zeros so that every column has rows above and below it).
    pub fn padded_bandwidths(&self) -> (usize, usize) {
        (padded(self.kl), padded(self.ku))
    }

    /// Bytes of the factors [`BandLu::new`] allocates: `n * (pl + 1 + pu)` doubles, saturating
    /// (the estimate is made before anything is allocated).
    pub fn lu_bytes(&self) -> u64 {
        let (pl, pu) = self.padded_bandwidths();
        let width = (pl as u64).saturating_add(pu as u64).saturating_add(1);
        (self.perm.len() as u64)
            .saturating_mul(width)
            .saturating_mul(std::mem::size_of::<f64>() as u64)
    }

    /// Multiply-adds of one factorisation, at most `n * pl * pu` (saturating).
    pub fn factor_work(&self) -> u64 {
        let (pl, pu) = self.padded_bandwidths();
        (self.perm.len() as u64)
            .saturating_mul(pl as u64)
            .saturating_mul(pu as u64)
    }

    /// Whether a [`BandLu`] of this ordering is worth making in place of an iteration that
    /// costs about `iterative_work` multiply-adds (the caller's estimate: passes times work per
    /// pass). The factors must fit [`BAND_MEMORY_BUDGET_BYTES`] (estimated here, before
    /// anything is allocated), and one factorisation must cost at most
    /// [`BAND_WORK_FLOOR`] or at most [`BAND_WORK_RATIO`] times the iteration. A band as wide
    /// as the matrix (random successors) fails this long before the machine runs out of
    /// memory; a gridworld's or a chain's band always passes.
    pub fn worth_factoring(&self, iterative_work: u64) -> bool {
        let work = self.factor_work();
        self.lu_bytes() <= BAND_MEMORY_BUDGET_BYTES
            && (work <= BAND_WORK_FLOOR || work <= iterative_work.saturating_mul(BAND_WORK_RATIO))
    }
}

/// Most bytes a banded LU may take (256 MiB): a 20k-state MDP with local successors needs
/// ~30 MiB, the same MDP with random successors ~6 GiB.
pub const BAND_MEMORY_BUDGET_BYTES: u64 = 256 << 20;

/// Factorisations of at most 2^24 multiply-adds (a few milliseconds: every paper environment,
/// any band up to ~60 wide at 4000 states) are always made.
pub const BAND_WORK_FLOOR: u64 = 1 << 24;

/// Above the floor, a factorisation may cost this many times the iteration it replaces
/// (Newton makes a few per cold solve; its multiply-adds run in whole vectors).
pub const BAND_WORK_RATIO: u64 = 8;

/// A bandwidth rounded up to whole vectors, at least one.
fn padded(k: usize) -> usize {
    k.max(1).next_multiple_of(LANES)
}

fn reverse_cuthill_mckee(n: usize, row_start: &[usize], cols: &[usize]) -> Vec<usize> {
    // Symmetrised adjacency without self loops.
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for s in 0..n {
        for &c in &cols[row_start[s]..row_start[s + 1]] {
            if c != s {
                adj[s].push(c);
                adj[c].push(s);
            }
        }
    }
    for a in adj.iter_mut() {
        a.sort_unstable();
        a.dedup();
    }
    let degree: Vec<usize> = adj.iter().map(Vec::len).collect();
    let mut order = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    while order.len() < n {
        // Start each component at its lowest-degree unvisited node (lowest index on ties).
        let root = (0..n)
            .filter(|&s| !seen[s])
            .min_by_key(|&s| (degree[s], s))
            .expect("a node is left");
        seen[root] = true;
        let mut head = order.len();
        order.push(root);
        while head < order.len() {
            let s = order[head];
            head += 1;
            let mut next: Vec<usize> = adj[s].iter().copied().filter(|&c| !seen[c]).collect();
            next.sort_by_key(|&c| (degree[c], c));
            for c in next {
                seen[c] = true;
                order.push(c);
            }
        }
    }
    order.reverse();
    order
}

/// Vector lanes the band's storage is padded to (8 doubles: one AVX-512 register).
const LANES: usize = 8;

/// LU factors of a banded matrix, stored column by column (LAPACK's band layout): column `j`
/// holds rows `j - pu ..= j + pl`, where `pu >= ku` and `pl >= kl` are the bandwidths rounded
/// up to whole vectors, at least one each ([`BandOrdering::padded_bandwidths`]; the extra
/// rows, and rows outside `0..n`, hold zeros). Elimination and
/// both triangular solves then run down contiguous columns in whole vectors, and each solve's
/// serial dependency is one multiply-subtract per state (column-oriented substitution) instead
/// of a dot product per state.
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    ku: usize,
    pl: usize,
    pu: usize,
    width: usize,
    data: Vec<f64>,
    /// 1 / U(j, j).
    inv_pivot: Vec<f64>,
    perm: Vec<usize>,
    inv: Vec<usize>,
}

impl BandLu {
    pub fn new(ordering: &BandOrdering) -> BandLu {
        let n = ordering.perm.len();
        let (pl, pu) = ordering.padded_bandwidths();
        let width = pu + 1 + pl;
        BandLu {
            n,
            ku: ordering.ku,
            pl,
            pu,
            width,
            data: vec![0.0; n * width],
            inv_pivot: vec![0.0; n],
            perm: ordering.perm.clone(),
            inv: ordering.inv.clone(),
        }
    }

    /// Index of entry (i, j), `j - pu <= i <= j + pl`.
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> usize {
        j * self.width + i + self.pu - j
    }

    /// Factor `I - gamma * P`, P given by its values on the pattern the ordering was made for.
    pub fn factor_i_minus_gamma_p(
        &mut self,
        gamma: f64,
        row_start: &[usize],
        cols: &[usize],
        values: &[f64],
    ) {
        self.data.fill(0.0);
        for s in 0..self.n {
            let i = self.inv[s];
            let d = self.at(i, i);
            self.data[d] += 1.0;
            for e in row_start[s]..row_start[s + 1] {
                let j = self.inv[cols[e]];
                let k = self.at(i, j);
                self.data[k] -= gamma * values[e];
            }
        }
        factor_in_place(self);
    }

    /// Solve `A x = b` in place (`b` in the original state order).
    pub fn solve(&self, b: &mut [f64], scratch: &mut Vec<f64>) {
        solve(self, b, scratch)
    }

    /// `b` permuted into `scratch`, with `pu` zeros before and `pl` after.
    fn load(&self, b: &[f64], scratch: &mut Vec<f64>) {
        scratch.clear();
        scratch.resize(self.pu, 0.0);
        scratch.extend(self.perm.iter().map(|&old| b[old]));
        scratch.resize(self.pu + self.n + self.pl, 0.0);
    }

    fn store(&self, scratch: &[f64], b: &mut [f64]) {
        for (&old, &x) in self.perm.iter().zip(&scratch[self.pu..self.pu + self.n]) {
            b[old] = x;
        }
    }

    /// Solve `A^T x = b` in place (`b` in the original state order).
    pub fn solve_transpose(&self, b: &mut [f64], scratch: &mut Vec<f64>) {
        let (n, pl, pu, w) = (self.n, self.pl, self.pu, self.width);
        self.load(b, scratch);
        let z = scratch.as_mut_slice();
        // U^T z = b: row j of U^T is column j of U above the diagonal (rows j - pu .. j).
        for j in 0..n {
            let col = &self.data[j * w..j * w + pu];
            z[pu + j] = (z[pu + j] - dot(col, &z[j..j + pu])) * self.inv_pivot[j];
        }
        // L^T x = z, unit diagonal: row j of L^T is column j of L (rows j + 1 ..= j + pl).
        for j in (0..n).rev() {
            let col = &self.data[j * w + pu + 1..j * w + pu + 1 + pl];
            z[pu + j] -= dot(col, &z[pu + j + 1..pu + j + 1 + pl]);
        }
        self.store(z, b);
    }
}

multiversion! {
/// Gaussian elimination without pivoting inside the band, column by column, in whole vectors.
fn factor_in_place / factor_in_place_with(lu: &mut BandLu) {
    match lu.pl {
        8 => eliminate::<8>(lu),
        16 => eliminate::<16>(lu),
        24 => eliminate::<24>(lu),
        32 => eliminate::<32>(lu),
        40 => eliminate::<40>(lu),
        48 => eliminate::<48>(lu),
        _ => eliminate_any(lu),
    }
}
}

/// Elimination with the padded lower bandwidth `PL` known at compile time: column k's
/// multipliers stay in registers and each column update is `PL / 8` full vectors.
#[inline(always)]
fn eliminate<const PL: usize>(lu: &mut BandLu) {
    let (n, ku, pu, w) = (lu.n, lu.ku, lu.pu, lu.width);
    debug_assert_eq!(lu.pl, PL);
    for k in 0..n {
        let inv = 1.0 / lu.data[k * w + pu];
        lu.inv_pivot[k] = inv;
        let jend = (k + ku).min(n - 1);
        let (head, tail) = lu.data.split_at_mut((k + 1) * w);
        let l: &mut [f64; PL] = (&mut head[k * w + pu + 1..k * w + pu + 1 + PL])
            .try_into()
            .expect("PL rows below the diagonal");
        for x in l.iter_mut() {
            *x *= inv;
        }
        let l = *l;
        for j in k + 1..=jend {
            let base = (j - k - 1) * w;
            let ukj = tail[base + k + pu - j];
            if ukj == 0.0 {
                continue;
            }
            let lo = base + k + 1 + pu - j;
            let col: &mut [f64; PL] = (&mut tail[lo..lo + PL])
                .try_into()
                .expect("PL rows in the column");
            for r in 0..PL {
                col[r] -= ukj * l[r];
            }
        }
    }
}

/// [`eliminate`] for any padded bandwidth. (Written out again rather than sharing a body with
/// runtime lengths: with the multipliers in a `[f64; PL]` the factorisation takes 30 us on
/// grid 1, with slices of constant length 79 us.)
#[inline(always)]
fn eliminate_any(lu: &mut BandLu) {
    let (n, ku, pl, pu, w) = (lu.n, lu.ku, lu.pl, lu.pu, lu.width);
    for k in 0..n {
        let inv = 1.0 / lu.data[k * w + pu];
        lu.inv_pivot[k] = inv;
        let jend = (k + ku).min(n - 1);
        let (head, tail) = lu.data.split_at_mut((k + 1) * w);
        let l = &mut head[k * w + pu + 1..k * w + pu + 1 + pl];
        for x in l.iter_mut() {
            *x *= inv;
        }
        for j in k + 1..=jend {
            let base = (j - k - 1) * w;
            let ukj = tail[base + k + pu - j];
            if ukj == 0.0 {
                continue;
            }
            let lo = base + k + 1 + pu - j;
            for (x, &y) in tail[lo..lo + pl].iter_mut().zip(l.iter()) {
                *x -= ukj * y;
            }
        }
    }
}

multiversion! {
/// `A x = b` by forward then backward column-oriented substitution, in whole vectors.
fn solve / solve_with(lu: &BandLu, b: &mut [f64], scratch: &mut Vec<f64>) {
    lu.load(b, scratch);
    // As in `factor_in_place`: the common bandwidths as literals.
    match (lu.pl, lu.pu) {
        (8, 8) => substitute(lu, scratch, 8, 8),
        (16, 16) => substitute(lu, scratch, 16, 16),
        (24, 24) => substitute(lu, scratch, 24, 24),
        (32, 32) => substitute(lu, scratch, 32, 32),
        (40, 40) => substitute(lu, scratch, 40, 40),
        (48, 48) => substitute(lu, scratch, 48, 48),
        (pl, pu) => substitute(lu, scratch, pl, pu),
    }
    lu.store(scratch, b);
}
}

/// The substitutions with padded bandwidths `pl`, `pu` (= `lu.pl`, `lu.pu`). Row i of the
/// system is `y[pu + i]`.
#[inline(always)]
fn substitute(lu: &BandLu, y: &mut [f64], pl: usize, pu: usize) {
    let (n, w) = (lu.n, lu.width);
    debug_assert_eq!((lu.pl, lu.pu), (pl, pu));
    // L y = b, unit diagonal: y[j] is final, then leaves column j of L * y[j] below it. The
    // next y[j + 1] is also computed in a register (the same operation as its vector lane), so
    // the serial chain does not wait for the vector store to reach memory.
    let mut carry = y[pu];
    for j in 0..n {
        let yj = carry;
        let col = &lu.data[j * w + pu + 1..j * w + pu + 1 + pl];
        let below = &mut y[pu + j + 1..pu + j + 1 + pl];
        carry = below[0] - col[0] * yj;
        for (t, &c) in below.iter_mut().zip(col) {
            *t -= c * yj;
        }
    }
    // U x = y: x[j] = y[j] / U(j, j), then column j of U above the diagonal (rows j - pu ..),
    // the next y[j - 1] again carried in a register.
    let mut carry = y[pu + n - 1];
    for j in (0..n).rev() {
        let xj = carry * lu.inv_pivot[j];
        y[pu + j] = xj;
        let col = &lu.data[j * w..j * w + pu];
        let above = &mut y[j..j + pu];
        carry = above[pu - 1] - col[pu - 1] * xj;
        for (t, &c) in above.iter_mut().zip(col) {
            *t -= c * xj;
        }
    }
}

/// Dot product with four independent partial sums (a short dependency chain; the summation
/// order is fixed, so results are reproducible).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let split = a.len() / 4 * 4;
    let mut acc = [0.0f64; 4];
    for (x, y) in a[..split].chunks_exact(4).zip(b[..split].chunks_exact(4)) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (&x, &y) in a[split..].iter().zip(&b[split..]) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sparse row-stochastic patterns with small, grid-like (padded to 24, the compiled sizes)
    /// and wide (the general path) bandwidths, checked against dense products.
    #[test]
    fn solves_match_dense_products() {
        // (states, neighbours of s, the padded bandwidths that must come out)
        type Neighbours = fn(usize, usize) -> [usize; 4];
        let cases: [(usize, Neighbours, (usize, usize)); 3] = [
            (12, |s, n| [(s + 1) % n, (s * 5 + 3) % n, s, s], (8, 8)),
            (
                120,
                |s, n| {
                    [
                        (s + 1).min(n - 1),
                        s.saturating_sub(1),
                        (s + 20).min(n - 1),
                        s.saturating_sub(20),
                    ]
                },
                (24, 24),
            ),
            (
                120,
                |s, n| [(s + 1) % n, (s * 20 + 3) % n, (s + 20) % n, s],
                (80, 96),
            ),
        ];
        for (n, neighbours, padded) in cases {
            check(n, neighbours, padded);
        }
    }

    /// Zero lower or upper bandwidth (one state, self-loops, one-way chains up or down, a
    /// triangular pattern): each stored as one vector of zeros on that side.
    #[test]
    fn zero_bandwidths_solve() {
        type Neighbours = fn(usize, usize) -> [usize; 4];
        // (states, neighbours of s, bandwidths, padded bandwidths)
        type Case = (usize, Neighbours, (usize, usize), (usize, usize));
        let cases: [Case; 7] = [
            (1, |s, _| [s; 4], (0, 0), (8, 8)),
            (2, |s, _| [s; 4], (0, 0), (8, 8)),
            (3, |s, n| [s, (s + 1).min(n - 1), s, s], (0, 1), (8, 8)),
            (3, |s, _| [s, s.saturating_sub(1), s, s], (1, 0), (8, 8)),
            (17, |s, n| [s, (s + 1).min(n - 1), s, s], (0, 1), (8, 8)),
            (17, |s, _| [s, s.saturating_sub(1), s, s], (1, 0), (8, 8)),
            (
                30,
                |s, n| [s, (s + 1).min(n - 1), (s + 9).min(n - 1), s],
                (0, 9),
                (8, 16),
            ),
        ];
        for (n, neighbours, bandwidths, padded) in cases {
            let (row_start, cols, _) = pattern(n, neighbours);
            let ord = BandOrdering::for_pattern(n, &row_start, &cols);
            assert_eq!(ord.bandwidths(), bandwidths, "{n} states");
            check(n, neighbours, padded);
        }
    }

    type Pattern = (Vec<usize>, Vec<usize>, Vec<f64>);

    /// The row-stochastic CSR pattern of `neighbours` (the first neighbour weighted double).
    fn pattern(n: usize, neighbours: fn(usize, usize) -> [usize; 4]) -> Pattern {
        let mut row_start = vec![0];
        let mut cols = Vec::new();
        let mut vals = Vec::new();
        for s in 0..n {
            let nb = neighbours(s, n);
            let mut c: Vec<usize> = nb.to_vec();
            c.sort_unstable();
            c.dedup();
            let k = c.len() as f64;
            for (i, &x) in c.iter().enumerate() {
                cols.push(x);
                vals.push(if i == 0 {
                    2.0 / (k + 1.0)
                } else {
                    1.0 / (k + 1.0)
                });
            }
            row_start.push(cols.len());
        }
        (row_start, cols, vals)
    }

    fn check(n: usize, neighbours: fn(usize, usize) -> [usize; 4], padded: (usize, usize)) {
        let (row_start, cols, vals) = pattern(n, neighbours);
        let ord = BandOrdering::for_pattern(n, &row_start, &cols);
        let mut lu = BandLu::new(&ord);
        assert_eq!((lu.pl, lu.pu), padded, "bandwidths {:?}", ord.bandwidths());
        let gamma = 0.9;
        lu.factor_i_minus_gamma_p(gamma, &row_start, &cols, &vals);
        let apply = |x: &[f64], transpose: bool| {
            let mut out = x.to_vec();
            for s in 0..n {
                for e in row_start[s]..row_start[s + 1] {
                    if transpose {
                        out[cols[e]] -= gamma * vals[e] * x[s];
                    } else {
                        out[s] -= gamma * vals[e] * x[cols[e]];
                    }
                }
            }
            out
        };
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut scratch = Vec::new();
        for transpose in [false, true] {
            let mut x = b.clone();
            if transpose {
                lu.solve_transpose(&mut x, &mut scratch);
            } else {
                lu.solve(&mut x, &mut scratch);
            }
            let back = apply(&x, transpose);
            for (u, v) in back.iter().zip(&b) {
                assert!((u - v).abs() < 1e-12, "transpose={transpose}: {u} vs {v}");
            }
        }
    }
}
