//! A small dense convex QP, solved each control tick:
//!
//! ```text
//! minimise    1/2 x^T G x + a^T x
//! subject to  c_i^T x >= b_i,   i = 1..m
//! ```
//!
//! with `G` symmetric positive definite, at most [`MAX_VARS`] variables and
//! [`MAX_CONSTRAINTS`] constraints, by the dual active-set method of Goldfarb and
//! Idnani (Math. Programming 27, 1983). Fixed-size storage: after
//! [`Solver::default`] nothing allocates.
//!
//! **Why our own solver.** The tick has at most 13 variables (12 joints and one
//! slack) and a few dozen inequalities whose rows change every tick. The general
//! crates we checked do not fit that: Clarabel (interior point) refactors a sparse
//! KKT system over 10 to 20 iterations, needs a fixed sparsity pattern to update the
//! data without rebuilding the solver, and allocates when it is built; OSQP (ADMM)
//! returns constraint violations of the order of its tolerance, so a hard
//! constraint is only met approximately. A dual active-set method starts from the
//! unconstrained optimum (the damped least-squares step itself), adds only the
//! constraints that the step violates, and is exact at termination; with the few
//! active constraints of a tick it takes a handful of iterations. `pursuit bench`
//! measures it against Clarabel on the same problems; `qp/tests.rs` checks it
//! against Clarabel and the KKT conditions on random problems.
//!
//! **Warm start.** Constraints carry a `key` (which pair or limit they come from).
//! Among the violated constraints, the solver first adds those that were active in
//! its previous solve: the dual method may add violated constraints in any order
//! and still converges, and taking last tick's active set first avoids adding a
//! constraint that will be dropped again.

mod gi;
mod problem;
#[cfg(any(test, feature = "reference"))]
pub mod reference;
#[cfg(test)]
mod tests;

pub use gi::Solver;
pub(crate) use problem::dot;
pub use problem::{MAX_CONSTRAINTS, MAX_VARS, Problem, QpError, SolveInfo};
