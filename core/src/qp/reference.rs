//! A problem handed to Clarabel (an interior-point solver we did not write), the
//! reference our solver is checked against (`qp/tests.rs`) and timed against
//! (`pursuit bench`, `client/src/measurement/qp.rs`). It allocates: never in a tick.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, NonnegativeConeT, SolverError};

use super::Problem;

/// Clarabel's solver for `p` with `settings`, not yet solved: `c^T x >= b` is posed
/// as `-c^T x + s = -b`, `s >= 0`.
pub fn clarabel(p: &Problem, settings: DefaultSettings<f64>) -> Result<DefaultSolver, SolverError> {
    let (n, m) = (p.vars(), p.constraints());
    let upper: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { p.g(i, j) } else { 0.0 })
                .collect()
        })
        .collect();
    let q: Vec<f64> = (0..n).map(|i| p.a(i)).collect();
    let a: Vec<Vec<f64>> = (0..m)
        .map(|i| p.constraint(i).0.iter().map(|v| -v).collect())
        .collect();
    let b: Vec<f64> = (0..m).map(|i| -p.constraint(i).1).collect();
    let a = if m == 0 {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(&a)
    };
    let cones = [NonnegativeConeT(m)];
    DefaultSolver::new(&CscMatrix::from(&upper), &q, &a, &b, &cones, settings)
}
