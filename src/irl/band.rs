//! Banded LU factorisation of `I - gamma * P` for sparse state-to-state matrices, with a
//! bandwidth-reducing (reverse Cuthill-McKee) ordering chosen once per sparsity pattern.
//!
//! `I - gamma P` with P row-stochastic is strictly row diagonally dominant (the diagonal exceeds
//! the off-diagonal row sum by at least 1 - gamma), so elimination without pivoting is stable
//! and keeps the band. A 20x20 gridworld factors with bandwidth 20 in ~160k multiply-adds.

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

/// LU factors of a banded matrix, stored row by row: row `i` holds columns `i - kl ..= i + ku`.
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    width: usize,
    data: Vec<f64>,
    perm: Vec<usize>,
    inv: Vec<usize>,
}

impl BandLu {
    pub fn new(ordering: &BandOrdering) -> BandLu {
        let n = ordering.perm.len();
        let width = ordering.kl + ordering.ku + 1;
        BandLu {
            n,
            kl: ordering.kl,
            ku: ordering.ku,
            width,
            data: vec![0.0; n * width],
            perm: ordering.perm.clone(),
            inv: ordering.inv.clone(),
        }
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        i * self.width + j + self.kl - i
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
        self.factor_in_place();
    }

    fn factor_in_place(&mut self) {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width);
        for k in 0..n {
            let pivot = self.data[k * w + kl];
            let jend = (k + ku).min(n - 1);
            let iend = (k + kl).min(n - 1);
            for i in k + 1..=iend {
                let ik = i * w + k + kl - i;
                let l = self.data[ik] / pivot;
                self.data[ik] = l;
                if l == 0.0 {
                    continue;
                }
                // Row k, columns k+1..=jend, and the same columns of row i: both contiguous.
                let (head, tail) = self.data.split_at_mut(i * w);
                let rk = &head[k * w + kl + 1..k * w + kl + 1 + (jend - k)];
                let ri0 = k + 1 + kl - i;
                let ri = &mut tail[ri0..ri0 + (jend - k)];
                for (x, y) in ri.iter_mut().zip(rk) {
                    *x -= l * y;
                }
            }
        }
    }

    /// Solve `A x = b` in place (`b` in the original state order).
    pub fn solve(&self, b: &mut [f64], scratch: &mut Vec<f64>) {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width);
        scratch.clear();
        scratch.extend(self.perm.iter().map(|&old| b[old]));
        let y = scratch.as_mut_slice();
        for i in 0..n {
            let j0 = i.saturating_sub(kl);
            let row = &self.data[i * w + j0 + kl - i..i * w + kl];
            let acc = dot(row, &y[j0..i]);
            y[i] -= acc;
        }
        for i in (0..n).rev() {
            let jend = (i + ku).min(n - 1);
            let row = &self.data[i * w + kl + 1..i * w + kl + 1 + (jend - i)];
            let acc = dot(row, &y[i + 1..=jend]);
            y[i] = (y[i] - acc) / self.data[i * w + kl];
        }
        for (new, &old) in self.perm.iter().enumerate() {
            b[old] = y[new];
        }
    }

    /// Solve `A^T x = b` in place (`b` in the original state order).
    pub fn solve_transpose(&self, b: &mut [f64], scratch: &mut Vec<f64>) {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width);
        scratch.clear();
        scratch.extend(self.perm.iter().map(|&old| b[old]));
        let z = scratch.as_mut_slice();
        // U^T z = b: column-oriented forward substitution over the rows of U.
        for j in 0..n {
            z[j] /= self.data[j * w + kl];
            let zj = z[j];
            let iend = (j + ku).min(n - 1);
            for i in j + 1..=iend {
                z[i] -= self.data[j * w + i + kl - j] * zj;
            }
        }
        // L^T x = z, unit diagonal: backward over the rows of L.
        for j in (0..n).rev() {
            let xj = z[j];
            for i in j.saturating_sub(kl)..j {
                z[i] -= self.data[j * w + i + kl - j] * xj;
            }
        }
        for (new, &old) in self.perm.iter().enumerate() {
            b[old] = z[new];
        }
    }
}

/// Dot product with four independent partial sums (a short dependency chain; the summation
/// order is fixed, so results are reproducible).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let split = a.len() / 4 * 4;
    let mut acc = [0.0f64; 4];
    for (x, y) in a[..split].chunks_exact(4).zip(b[..split].chunks_exact(4)) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in a[split..].iter().zip(&b[split..]) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random sparse row-stochastic pattern, dense-checked.
    #[test]
    fn solves_match_dense_products() {
        let n = 12;
        let mut row_start = vec![0];
        let mut cols = Vec::new();
        let mut vals = Vec::new();
        for s in 0..n {
            let nb = [(s + 1) % n, (s * 5 + 3) % n, s];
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
        let ord = BandOrdering::for_pattern(n, &row_start, &cols);
        let mut lu = BandLu::new(&ord);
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
