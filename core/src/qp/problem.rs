//! The problem a [`super::Solver`] solves, its limits, its errors and what a solve
//! reports (see the parent module for the method).

/// Most variables.
pub const MAX_VARS: usize = 13;
/// Most inequality constraints.
pub const MAX_CONSTRAINTS: usize = 96;

/// Why a QP could not be solved.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum QpError {
    /// More variables than [`MAX_VARS`].
    #[error("{got} variables, at most {max}")]
    TooManyVariables {
        /// Asked for.
        got: usize,
        /// The limit.
        max: usize,
    },
    /// More constraints than [`MAX_CONSTRAINTS`].
    #[error("more than {max} constraints")]
    TooManyConstraints {
        /// The limit.
        max: usize,
    },
    /// `G` is not positive definite (a Cholesky pivot at or below zero).
    #[error("the Hessian is not positive definite: pivot {pivot} is {value}")]
    NotPositiveDefinite {
        /// The pivot's index.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// A NaN or infinite entry in the problem.
    #[error("the problem has a non-finite entry")]
    NonFinite,
    /// No `x` satisfies every constraint (the constraint that could not be met).
    #[error("infeasible: constraint {constraint} (key {key}) cannot be met with the others")]
    Infeasible {
        /// Index of the constraint.
        constraint: usize,
        /// Its key.
        key: u32,
    },
    /// The iteration limit was reached (numerical trouble).
    #[error("no solution after {iterations} iterations")]
    IterationLimit {
        /// Iterations run.
        iterations: usize,
    },
}

/// A QP with fixed-size storage. Build it with [`Problem::reset`], set `G` and `a`,
/// then [`Problem::push`] each constraint.
#[derive(Debug, Clone)]
pub struct Problem {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) g: [[f64; MAX_VARS]; MAX_VARS],
    pub(super) a: [f64; MAX_VARS],
    pub(super) c: [[f64; MAX_VARS]; MAX_CONSTRAINTS],
    pub(super) b: [f64; MAX_CONSTRAINTS],
    pub(super) key: [u32; MAX_CONSTRAINTS],
}

impl Default for Problem {
    fn default() -> Self {
        Self {
            n: 0,
            m: 0,
            g: [[0.0; MAX_VARS]; MAX_VARS],
            a: [0.0; MAX_VARS],
            c: [[0.0; MAX_VARS]; MAX_CONSTRAINTS],
            b: [0.0; MAX_CONSTRAINTS],
            key: [0; MAX_CONSTRAINTS],
        }
    }
}

impl Problem {
    /// Clears to `n` variables, `G = 0`, `a = 0`, no constraints.
    pub fn reset(&mut self, n: usize) -> Result<(), QpError> {
        if n > MAX_VARS {
            return Err(QpError::TooManyVariables {
                got: n,
                max: MAX_VARS,
            });
        }
        self.n = n;
        self.m = 0;
        for row in &mut self.g[..n] {
            row[..n].fill(0.0);
        }
        self.a[..n].fill(0.0);
        Ok(())
    }

    /// Variables.
    pub fn vars(&self) -> usize {
        self.n
    }

    /// Constraints pushed.
    pub fn constraints(&self) -> usize {
        self.m
    }

    /// Adds `v` to `G[i][j]` and, off the diagonal, to `G[j][i]` (keeps `G` symmetric).
    pub fn add_g(&mut self, i: usize, j: usize, v: f64) {
        self.g[i][j] += v;
        if i != j {
            self.g[j][i] += v;
        }
    }

    /// `G[i][j]`.
    pub fn g(&self, i: usize, j: usize) -> f64 {
        self.g[i][j]
    }

    /// Adds `v` to `a[i]`.
    pub fn add_a(&mut self, i: usize, v: f64) {
        self.a[i] += v;
    }

    /// `a[i]`.
    pub fn a(&self, i: usize) -> f64 {
        self.a[i]
    }

    /// Adds the constraint `row^T x >= b` (`row` has the problem's `n` entries),
    /// scaled to a unit row so that one tolerance fits every constraint. A zero row
    /// is kept as is (`0 >= b`). Returns its index.
    pub fn push(&mut self, row: &[f64], b: f64, key: u32) -> Result<usize, QpError> {
        if self.m >= MAX_CONSTRAINTS {
            return Err(QpError::TooManyConstraints {
                max: MAX_CONSTRAINTS,
            });
        }
        let n = self.n;
        let norm = row[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        let s = if norm > 0.0 { 1.0 / norm } else { 1.0 };
        let i = self.m;
        for (dst, src) in self.c[i][..n].iter_mut().zip(&row[..n]) {
            *dst = src * s;
        }
        self.b[i] = b * s;
        self.key[i] = key;
        self.m += 1;
        Ok(i)
    }

    /// Constraint `i`'s row (unit length) and bound.
    pub fn constraint(&self, i: usize) -> (&[f64], f64) {
        (&self.c[i][..self.n], self.b[i])
    }

    /// Constraint `i`'s key.
    pub fn key(&self, i: usize) -> u32 {
        self.key[i]
    }

    /// `c_i^T x - b_i` (>= 0 when met).
    pub fn slack(&self, i: usize, x: &[f64]) -> f64 {
        dot(&self.c[i][..self.n], &x[..self.n]) - self.b[i]
    }

    /// `1/2 x^T G x + a^T x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n;
        let mut f = 0.0;
        for i in 0..n {
            f += self.a[i] * x[i] + 0.5 * x[i] * dot(&self.g[i][..n], &x[..n]);
        }
        f
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// What a solve found (the solution is in [`Solver::x`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// Constraints active at the solution.
    pub active: usize,
    /// Constraints added or dropped on the way.
    pub iterations: usize,
    /// Of the active constraints, how many were active in the previous solve.
    pub warm: usize,
}
