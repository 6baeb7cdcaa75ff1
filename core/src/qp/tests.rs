//! The solver against Clarabel (an interior-point solver we did not write) and the
//! KKT conditions, on random strictly convex problems.

use super::*;
use clarabel::solver::{DefaultSettingsBuilder, IPSolver, SolverStatus};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Clarabel's solution of `p` and whether it reached full accuracy; `None` if it
/// finds the problem infeasible.
fn reference(p: &Problem) -> Option<(Vec<f64>, bool)> {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_iter(500)
        .build()
        .expect("settings");
    let mut s = super::reference::clarabel(p, settings).expect("clarabel accepts the problem");
    s.solve();
    match s.solution.status {
        SolverStatus::Solved => Some((s.solution.x.clone(), true)),
        SolverStatus::AlmostSolved | SolverStatus::InsufficientProgress => {
            Some((s.solution.x.clone(), false))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => None,
        other => panic!("clarabel: {other:?}"),
    }
}

/// A random strictly convex problem with `n` variables and `m` constraints that a
/// random point meets (so it is feasible), with some constraints active there.
fn random_problem(rng: &mut ChaCha8Rng, n: usize, m: usize) -> Problem {
    let mut p = Problem::default();
    p.reset(n).expect("size");
    let k = n + 2;
    let rows: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let scale = 10f64.powf(rng.random_range(-1.0..3.0));
    for i in 0..n {
        for j in i..n {
            let v: f64 = rows.iter().map(|r| r[i] * r[j]).sum::<f64>() * scale;
            p.add_g(i, j, v + if i == j { 1e-3 * scale } else { 0.0 });
        }
        p.add_a(i, rng.random_range(-10.0..10.0) * scale);
    }
    let x0: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    for i in 0..m {
        let row: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let slack = if rng.random_bool(0.5) {
            0.0
        } else {
            rng.random_range(0.0..2.0)
        };
        let b = dot(&row, &x0) - slack;
        p.push(&row, b, i as u32).expect("room");
    }
    p
}

fn check_kkt(p: &Problem, s: &Solver) {
    let n = p.vars();
    let x = s.x();
    for i in 0..p.constraints() {
        assert!(
            p.slack(i, x) >= -1e-7,
            "constraint {i} violated by {}",
            p.slack(i, x)
        );
    }
    // Stationarity: G x + a = sum u_i c_i over the active set.
    let mut grad: Vec<f64> = (0..n)
        .map(|i| p.a(i) + (0..n).map(|j| p.g(i, j) * x[j]).sum::<f64>())
        .collect();
    let scale = grad.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (&i, &u) in s.active().iter().zip(s.multipliers()) {
        assert!(u >= -1e-9 * scale, "negative multiplier {u}");
        assert!(
            p.slack(i, x).abs() <= 1e-7,
            "active constraint {i} not tight"
        );
        let (c, _) = p.constraint(i);
        for k in 0..n {
            grad[k] -= u * c[k];
        }
    }
    let res = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        res <= 1e-7 * scale,
        "stationarity residual {res} (scale {scale})"
    );
}

#[test]
fn random_problems_match_clarabel_and_meet_kkt() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut solver = Solver::default();
    let mut active_seen = 0;
    let mut strict = 0;
    for case in 0..400 {
        let n = rng.random_range(1..=MAX_VARS);
        let m = rng.random_range(0..=40);
        let p = random_problem(&mut rng, n, m);
        let info = solver
            .solve(&p)
            .unwrap_or_else(|e| panic!("case {case} (n {n}, m {m}): {e}"));
        active_seen += info.active;
        check_kkt(&p, &solver);
        let (want, accurate) =
            reference(&p).unwrap_or_else(|| panic!("case {case}: clarabel found it infeasible"));
        let (fo, fr) = (p.objective(solver.x()), p.objective(&want));
        if !accurate {
            // Clarabel stopped short: ours (KKT-checked above) is at least as good.
            assert!(
                fo <= fr + 1e-6 * (1.0 + fr.abs()),
                "case {case}: {fo} vs {fr}"
            );
            continue;
        }
        strict += 1;
        assert!(
            (fo - fr).abs() <= 1e-6 * (1.0 + fr.abs()),
            "case {case}: objective {fo} vs clarabel {fr}"
        );
        // Strictly convex: the minimiser is unique.
        let dx = solver
            .x()
            .iter()
            .zip(&want)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(dx <= 1e-4, "case {case}: x differs from clarabel's by {dx}");
    }
    assert!(
        strict >= 360,
        "only {strict} of 400 compared at full accuracy"
    );
    assert!(
        active_seen > 400,
        "the cases must exercise active sets ({active_seen})"
    );
}

#[test]
fn infeasible_constraints_are_reported() {
    let mut p = Problem::default();
    p.reset(2).expect("size");
    p.add_g(0, 0, 1.0);
    p.add_g(1, 1, 1.0);
    p.push(&[1.0, 0.0], 1.0, 7).expect("room"); // x >= 1
    p.push(&[-1.0, 0.0], 0.0, 8).expect("room"); // x <= 0
    let err = Solver::default().solve(&p).expect_err("infeasible");
    assert!(matches!(err, QpError::Infeasible { .. }), "{err}");
    assert!(reference(&p).is_none(), "clarabel agrees it is infeasible");
}

#[test]
fn bad_problems_are_refused_not_solved() {
    let mut p = Problem::default();
    assert!(matches!(
        p.reset(MAX_VARS + 1),
        Err(QpError::TooManyVariables { .. })
    ));
    p.reset(2).expect("size");
    p.add_g(0, 0, 1.0);
    assert!(matches!(
        Solver::default().solve(&p),
        Err(QpError::NotPositiveDefinite { pivot: 1, .. })
    ));
    p.add_g(1, 1, 1.0);
    p.add_a(0, f64::NAN);
    assert_eq!(Solver::default().solve(&p), Err(QpError::NonFinite));
    let mut full = Problem::default();
    full.reset(1).expect("size");
    for i in 0..MAX_CONSTRAINTS {
        full.push(&[1.0], -1.0, i as u32).expect("room");
    }
    assert!(matches!(
        full.push(&[1.0], -1.0, 0),
        Err(QpError::TooManyConstraints { .. })
    ));
}

#[test]
fn the_second_solve_of_a_problem_starts_from_the_first_ones_active_set() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut solver = Solver::default();
    let mut warm_total = 0;
    for _ in 0..50 {
        let p = random_problem(&mut rng, 12, 30);
        let first = solver.solve(&p).expect("solves");
        let x1 = solver.x().to_vec();
        let second = solver.solve(&p).expect("solves");
        assert_eq!(
            second.warm, second.active,
            "every active constraint was active before"
        );
        assert!(second.iterations <= first.iterations);
        let dx = solver
            .x()
            .iter()
            .zip(&x1)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(dx < 1e-9, "same problem, another answer ({dx})");
        warm_total += second.warm;
    }
    assert!(warm_total > 0);
}
