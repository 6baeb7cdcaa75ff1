//! The Goldfarb-Idnani dual active-set method (Math. Programming 27, 1983, pp. 1-33).
//!
//! Invariants, with `G = L L^T` and `N` the matrix whose columns are the `q` active
//! constraint rows: `J = L^-T Q` for an orthogonal `Q` such that
//! `J^T N = [R; 0]`, `R` upper triangular (`q x q`). Then, for a constraint `n+`
//! to add and `d = J^T n+`:
//! - the primal step direction is `z = J_2 d_2` (the columns of `J` past `q`),
//! - the dual step direction is `r = R^-1 d_1`.
//!
//! Each iteration takes the most violated constraint (last solve's active ones
//! first), moves `x` along `z` and the duals along `r` until either the constraint
//! is met (full step: add it) or an active dual reaches zero (partial step: drop
//! that constraint). Adding and dropping update `J` and `R` with Givens rotations.

use super::{MAX_CONSTRAINTS, MAX_VARS, Problem, QpError, SolveInfo, dot};

const N: usize = MAX_VARS;
/// A constraint counts as violated below this slack (rows are unit length).
const VIOLATION_TOL: f64 = 1e-9;
/// Directions shorter than this are zero.
const ZERO_TOL: f64 = 1e-14;

/// Workspace and result of the solver; reuse one across solves (warm start).
#[derive(Debug, Clone)]
pub struct Solver {
    n: usize,
    j: [[f64; N]; N],
    r: [[f64; N]; N],
    x: [f64; N],
    active: [usize; N],
    u: [f64; N],
    q: usize,
    is_active: [bool; MAX_CONSTRAINTS],
    prev_keys: [u32; N],
    prev_count: usize,
    d: [f64; N],
    z: [f64; N],
    dual: [f64; N],
}

impl Default for Solver {
    fn default() -> Self {
        Self {
            n: 0,
            j: [[0.0; N]; N],
            r: [[0.0; N]; N],
            x: [0.0; N],
            active: [0; N],
            u: [0.0; N],
            q: 0,
            is_active: [false; MAX_CONSTRAINTS],
            prev_keys: [0; N],
            prev_count: 0,
            d: [0.0; N],
            z: [0.0; N],
            dual: [0.0; N],
        }
    }
}

impl Solver {
    /// The solution of the last successful solve.
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// Indices of the constraints active at the last solution.
    pub fn active(&self) -> &[usize] {
        &self.active[..self.q]
    }

    /// Their multipliers (>= 0), in the order of [`Solver::active`].
    pub fn multipliers(&self) -> &[f64] {
        &self.u[..self.q]
    }

    /// Forgets the warm-start set.
    pub fn forget(&mut self) {
        self.prev_count = 0;
    }

    /// Solves `p`. On `Err`, [`Solver::x`] holds the last iterate (it meets the
    /// constraints added so far, not all).
    pub fn solve(&mut self, p: &Problem) -> Result<SolveInfo, QpError> {
        let (n, m) = (p.n, p.m);
        self.n = n;
        self.q = 0;
        self.is_active[..m].fill(false);
        if !finite(p) {
            return Err(QpError::NonFinite);
        }
        self.factor(p)?;
        // Unconstrained minimum: x = -G^-1 a = -J J^T a.
        for i in 0..n {
            self.d[i] = (0..n).map(|k| self.j[k][i] * p.a[k]).sum();
        }
        for i in 0..n {
            self.x[i] = -dot(&self.j[i][..n], &self.d[..n]);
        }
        let limit = 4 * (n + m) + 10;
        let mut iterations = 0;
        while let Some(add) = self.most_violated(p) {
            self.add_violated(p, add, &mut iterations, limit)?;
        }
        let warm = self.active[..self.q]
            .iter()
            .filter(|&&i| self.prev_keys[..self.prev_count].contains(&p.key[i]))
            .count();
        for k in 0..self.q {
            self.prev_keys[k] = p.key[self.active[k]];
        }
        self.prev_count = self.q;
        Ok(SolveInfo {
            active: self.q,
            iterations,
            warm,
        })
    }

    /// `G = L L^T`, then `J = L^-T` (upper triangular).
    fn factor(&mut self, p: &Problem) -> Result<(), QpError> {
        let n = p.n;
        let mut l = [[0.0; N]; N];
        for i in 0..n {
            for k in 0..=i {
                let s = p.g[i][k] - dot(&l[i][..k], &l[k][..k]);
                if i == k {
                    if s.is_nan() || s <= 0.0 {
                        return Err(QpError::NotPositiveDefinite { pivot: i, value: s });
                    }
                    l[i][i] = s.sqrt();
                } else {
                    l[i][k] = s / l[k][k];
                }
            }
        }
        // Linv = L^-1 (lower), column by column; J = Linv^T.
        for row in &mut self.j[..n] {
            row[..n].fill(0.0);
        }
        for c in 0..n {
            for i in c..n {
                let mut s = if i == c { 1.0 } else { 0.0 };
                for k in c..i {
                    s -= l[i][k] * self.j[c][k];
                }
                // self.j[c][i] holds Linv[i][c] (transposed store).
                self.j[c][i] = s / l[i][i];
            }
        }
        for row in &mut self.r[..n] {
            row[..n].fill(0.0);
        }
        Ok(())
    }

    /// The violated constraint to add next: last solve's active ones first, each
    /// group by the most negative slack.
    fn most_violated(&self, p: &Problem) -> Option<usize> {
        let mut best: Option<(bool, f64, usize)> = None;
        for i in 0..p.m {
            if self.is_active[i] {
                continue;
            }
            let s = p.slack(i, &self.x);
            if s >= -VIOLATION_TOL {
                continue;
            }
            let warm = self.prev_keys[..self.prev_count].contains(&p.key[i]);
            let better = match best {
                None => true,
                Some((bw, bs, _)) => (warm && !bw) || (warm == bw && s < bs),
            };
            if better {
                best = Some((warm, s, i));
            }
        }
        best.map(|(_, _, i)| i)
    }

    /// Steps until constraint `k` (violated) is met and added.
    fn add_violated(
        &mut self,
        p: &Problem,
        k: usize,
        iterations: &mut usize,
        limit: usize,
    ) -> Result<(), QpError> {
        let n = self.n;
        let np = &p.c[k];
        let mut u_new = 0.0;
        loop {
            *iterations += 1;
            if *iterations > limit {
                return Err(QpError::IterationLimit {
                    iterations: *iterations,
                });
            }
            let q = self.q;
            // d = J^T n+, z = J_2 d_2, dual = R^-1 d_1.
            for i in 0..n {
                self.d[i] = (0..n).map(|row| self.j[row][i] * np[row]).sum();
            }
            for row in 0..n {
                self.z[row] = (q..n).map(|c| self.j[row][c] * self.d[c]).sum();
            }
            for i in (0..q).rev() {
                let s: f64 = (i + 1..q).map(|c| self.r[i][c] * self.dual[c]).sum();
                self.dual[i] = (self.d[i] - s) / self.r[i][i];
            }
            // Partial step: the first active multiplier to reach zero.
            let mut t1 = f64::INFINITY;
            let mut drop = None;
            for i in 0..q {
                if self.dual[i] > ZERO_TOL {
                    let t = self.u[i] / self.dual[i];
                    if t < t1 {
                        t1 = t;
                        drop = Some(i);
                    }
                }
            }
            // Full step: the constraint met.
            let zn = dot(&self.z[..n], &np[..n]);
            let znorm = dot(&self.z[..n], &self.z[..n]).sqrt();
            let t2 = if znorm > ZERO_TOL && zn > ZERO_TOL {
                -p.slack(k, &self.x) / zn
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if !t.is_finite() {
                return Err(QpError::Infeasible {
                    constraint: k,
                    key: p.key[k],
                });
            }
            for i in 0..q {
                self.u[i] -= t * self.dual[i];
            }
            u_new += t;
            if t2.is_finite() {
                for i in 0..n {
                    self.x[i] += t * self.z[i];
                }
            }
            if t == t2 {
                if self.add_constraint(k) {
                    self.u[self.q - 1] = u_new;
                    return Ok(());
                }
                // Numerically dependent on the active set: treat it as met.
                self.is_active[k] = false;
                return Ok(());
            }
            if let Some(l) = drop {
                self.drop_constraint(l);
            }
        }
    }

    /// Rotates `J` so `d = J^T n+` has zeros past `q`, and appends `d_1..q+1` to `R`.
    fn add_constraint(&mut self, k: usize) -> bool {
        let (n, q) = (self.n, self.q);
        for c in (q + 1..n).rev() {
            let (a, b) = (self.d[c - 1], self.d[c]);
            let h = a.hypot(b);
            if h <= ZERO_TOL {
                continue;
            }
            let (cc, ss) = (a / h, b / h);
            self.d[c - 1] = h;
            self.d[c] = 0.0;
            for row in 0..n {
                let (x, y) = (self.j[row][c - 1], self.j[row][c]);
                self.j[row][c - 1] = cc * x + ss * y;
                self.j[row][c] = -ss * x + cc * y;
            }
        }
        let scale = self.d[..=q].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if self.d[q].abs() <= 1e-12 * scale.max(1.0) {
            return false;
        }
        for i in 0..=q {
            self.r[i][q] = self.d[i];
        }
        self.active[q] = k;
        self.is_active[k] = true;
        self.q += 1;
        true
    }

    /// Removes the `l`-th active constraint and restores `R` to triangular form.
    fn drop_constraint(&mut self, l: usize) {
        let (n, q) = (self.n, self.q);
        self.is_active[self.active[l]] = false;
        for c in l..q - 1 {
            self.active[c] = self.active[c + 1];
            self.u[c] = self.u[c + 1];
            for i in 0..q {
                self.r[i][c] = self.r[i][c + 1];
            }
        }
        for i in 0..q {
            self.r[i][q - 1] = 0.0;
        }
        for c in l..q - 1 {
            let (a, b) = (self.r[c][c], self.r[c + 1][c]);
            let h = a.hypot(b);
            if h <= ZERO_TOL {
                continue;
            }
            let (cc, ss) = (a / h, b / h);
            for col in c..q - 1 {
                let (x, y) = (self.r[c][col], self.r[c + 1][col]);
                self.r[c][col] = cc * x + ss * y;
                self.r[c + 1][col] = -ss * x + cc * y;
            }
            for row in 0..n {
                let (x, y) = (self.j[row][c], self.j[row][c + 1]);
                self.j[row][c] = cc * x + ss * y;
                self.j[row][c + 1] = -ss * x + cc * y;
            }
        }
        self.q -= 1;
    }
}

fn finite(p: &Problem) -> bool {
    let n = p.n;
    p.g[..n]
        .iter()
        .all(|r| r[..n].iter().all(|v| v.is_finite()))
        && p.a[..n].iter().all(|v| v.is_finite())
        && (0..p.m).all(|i| p.b[i].is_finite() && p.c[i][..n].iter().all(|v| v.is_finite()))
}
