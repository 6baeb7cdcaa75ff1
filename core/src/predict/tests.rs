use super::*;
use proptest::prelude::*;

const K: usize = 20;

fn predict(mode: PredictMode, observed: &[Point], k: usize) -> Result<Vec<Point>, PredictError> {
    let params = PredictParams {
        mode,
        ..PredictParams::default()
    };
    let mut p = Predictor::new(params, observed.len().max(1)).expect("valid params");
    let mut out = vec![Point::zeros(); k];
    p.predict(observed, &mut out).map(|()| out)
}

fn max_error(pred: &[Point], truth: &[Point]) -> f64 {
    pred.iter()
        .zip(truth)
        .map(|(p, t)| (p - t).norm())
        .fold(0.0, f64::max)
}

/// Points `f(0) .. f(n-1)` and the truth `f(n) .. f(n+k-1)`.
fn split(f: impl Fn(f64) -> Point, n: usize, k: usize) -> (Vec<Point>, Vec<Point>) {
    let obs = (0..n).map(|j| f(j as f64)).collect();
    let truth = (n..n + k).map(|j| f(j as f64)).collect();
    (obs, truth)
}

fn circle(ccw: bool) -> impl Fn(f64) -> Point {
    move |j: f64| {
        let t = 0.03 * std::f64::consts::PI * j / 16.0;
        let t = if ccw { -t } else { t };
        Point::new(400.0 * t.sin(), 400.0 * t.cos())
    }
}

#[test]
fn exact_line_is_exact_in_all_modes() {
    let (obs, truth) = split(|j| Point::new(5.0 * j - 30.0, 5.0 * j + 12.0), 40, K);
    for mode in PredictMode::ALL {
        let pred = predict(mode, &obs, K).expect("predicts");
        let e = max_error(&pred, &truth);
        assert!(e < 1e-6, "{mode}: {e}");
    }
}

#[test]
fn exact_circle_is_near_exact_in_best_mode() {
    for ccw in [false, true] {
        let (obs, truth) = split(circle(ccw), 40, K);
        let e = max_error(
            &predict(PredictMode::Best, &obs, K).expect("predicts"),
            &truth,
        );
        assert!(e < 1.0, "ccw {ccw}: {e} mm");
    }
}

#[test]
fn signed_mode_is_direction_symmetric_but_suffers_the_end_effect() {
    let (obs_cw, truth_cw) = split(circle(false), 40, K);
    let (obs_ccw, truth_ccw) = split(circle(true), 40, K);
    let cw = predict(PredictMode::Signed, &obs_cw, K).expect("predicts");
    let ccw = predict(PredictMode::Signed, &obs_ccw, K).expect("predicts");
    // The two circles are mirror images (x -> -x); so are the predictions.
    for (a, b) in cw.iter().zip(&ccw) {
        assert!((a - Point::new(-b.x, b.y)).norm() < 1e-9);
    }
    // The filtered turning angles fall to 0 at the end and their quadratic fit
    // changes sign past it: the prediction turns the wrong way (see `paper`).
    let e = max_error(&cw, &truth_cw);
    assert!(e > 5.0 && e < 15.0, "{e} mm");
    assert!((max_error(&ccw, &truth_ccw) - e).abs() < 1e-9);
}

#[test]
fn paper_mode_handles_clockwise_but_not_counter_clockwise_circle() {
    let (obs, truth) = split(circle(false), 40, K);
    let cw = max_error(
        &predict(PredictMode::Paper, &obs, K).expect("predicts"),
        &truth,
    );
    assert!(cw < 3.0, "clockwise: {cw} mm");
    let (obs, truth) = split(circle(true), 40, K);
    let ccw = max_error(
        &predict(PredictMode::Paper, &obs, K).expect("predicts"),
        &truth,
    );
    // Turns the wrong way.
    assert!(ccw > 5.0, "counter-clockwise: {ccw} mm");
}

#[test]
fn best_mode_is_exact_on_quadratics_and_the_paper_mode_is_not() {
    // The combined curve of Fig. 9: quadratic in time.
    let (obs, truth) = split(|j| Point::new(0.05 * j * j + 2.0 * j, 5.0 * j), 40, K);
    let best = max_error(
        &predict(PredictMode::Best, &obs, K).expect("predicts"),
        &truth,
    );
    assert!(best < 1e-6, "best: {best} mm");
    let paper = max_error(
        &predict(PredictMode::Paper, &obs, K).expect("predicts"),
        &truth,
    );
    assert!(paper > 5.0, "paper: {paper} mm");
}

#[test]
fn best_mode_is_rotation_and_translation_equivariant() {
    let (obs, _) = split(
        |j| Point::new(0.05 * j * j + 2.0 * j, 5.0 * j + (0.9 * j).sin()),
        40,
        K,
    );
    let (s, c) = 0.7f64.sin_cos();
    let shift = Point::new(1234.0, -567.0);
    let rot = |p: &Point| Point::new(c * p.x - s * p.y, s * p.x + c * p.y) + shift;
    let moved: Vec<Point> = obs.iter().map(rot).collect();
    let a = predict(PredictMode::Best, &obs, K).expect("predicts");
    let b = predict(PredictMode::Best, &moved, K).expect("predicts");
    for (pa, pb) in a.iter().zip(&b) {
        assert!((rot(pa) - pb).norm() < 1e-8);
    }
}

#[test]
fn best_mode_prefers_a_line_for_a_noisy_line() {
    // Over seeded Gaussian noise (sigma 0.5 mm) on a line, the significance test
    // keeps the error well below that of an always-quadratic fit.
    let (obs, truth) = split(|j| Point::new(5.0 * j, 5.0 * j), 40, K);
    let mse = |threshold: f64| {
        let params = PredictParams {
            best_quadratic_threshold: threshold,
            ..PredictParams::default()
        };
        let mut p = Predictor::new(params, 40).expect("valid");
        let mut out = vec![Point::zeros(); K];
        let mut sum = 0.0;
        for seed in 0..50 {
            let mut noise = crate::scene::Noise::new(seed);
            let noisy: Vec<Point> = obs.iter().map(|q| q + noise.point(0.5)).collect();
            p.predict(&noisy, &mut out).expect("predicts");
            sum += (out[K - 1] - truth[K - 1]).norm_squared();
        }
        sum / 50.0
    };
    let (tested, quadratic) = (
        mse(PredictParams::default().best_quadratic_threshold),
        mse(0.0),
    );
    assert!(tested < 0.5 * quadratic, "{tested} vs {quadratic} mm^2");
}

#[test]
fn repeated_points_predict_standing_still() {
    let obs = [Point::new(3.0, -4.0); 10];
    for mode in PredictMode::ALL {
        for n in [Predictor::min_points(mode), 10] {
            let pred = predict(mode, &obs[..n], 5).expect("predicts");
            assert!(
                pred.iter().all(|p| (p - obs[0]).norm() < 1e-9),
                "{mode} {n}"
            );
        }
    }
}

#[test]
fn two_points_give_a_line_in_best_mode() {
    let obs = [Point::new(0.0, 0.0), Point::new(1.0, 2.0)];
    let pred = predict(PredictMode::Best, &obs, 3).expect("predicts");
    assert!((pred[2] - Point::new(4.0, 8.0)).norm() < 1e-12);
}

#[test]
fn errors_carry_numbers() {
    let obs = [Point::new(0.0, 0.0), Point::new(1.0, 2.0)];
    assert_eq!(
        predict(PredictMode::Paper, &obs, 3),
        Err(PredictError::TooFewPoints {
            mode: PredictMode::Paper,
            need: 3,
            got: 2
        })
    );
    let bad = [
        Point::new(0.0, 0.0),
        Point::new(1.0, f64::INFINITY),
        Point::new(2.0, 2.0),
    ];
    assert!(matches!(
        predict(PredictMode::Best, &bad, 3),
        Err(PredictError::NonFinite { index: 1, .. })
    ));
    let mut p = Predictor::new(PredictParams::default(), 2).expect("valid");
    let mut out = [Point::zeros(); 1];
    assert_eq!(
        p.predict(&[Point::zeros(); 3], &mut out),
        Err(PredictError::TooManyPoints { got: 3, max: 2 })
    );
    let params = PredictParams {
        best_window: 1,
        ..PredictParams::default()
    };
    assert_eq!(
        Predictor::new(params, 5).err(),
        Some(PredictError::BadWindow { window: 1 })
    );
    let params = PredictParams {
        cutoff_mm: 0.5,
        ..PredictParams::default()
    };
    assert!(matches!(
        Predictor::new(params, 5),
        Err(PredictError::Filter(FilterError::BadCutoff { .. }))
    ));
    // A diverging extrapolation is an error, not a NaN.
    let huge: Vec<Point> = (0..5).map(|k| Point::new(1e307 * k as f64, 0.0)).collect();
    assert!(matches!(
        predict(PredictMode::Best, &huge, 1000),
        Err(PredictError::NonFiniteResult { .. })
    ));
}

#[test]
fn mode_names_round_trip() {
    for mode in PredictMode::ALL {
        assert_eq!(mode.to_string().parse::<PredictMode>(), Ok(mode));
        let json = serde_json_like(mode);
        assert_eq!(json, mode.name());
    }
    assert_eq!(" Signed ".parse::<PredictMode>(), Ok(PredictMode::Signed));
    assert!("kalman".parse::<PredictMode>().is_err());
    assert_eq!(PredictParams::default().mode, PredictMode::Best);
}

/// The serde name of a mode, through the TOML serializer the config uses.
fn serde_json_like(mode: PredictMode) -> String {
    #[derive(Serialize)]
    struct Wrap {
        mode: PredictMode,
    }
    let text = toml::to_string(&Wrap { mode }).expect("serializes");
    let back: PredictParams = toml::from_str(&text).expect("parses back");
    assert_eq!(back.mode, mode);
    text.trim()
        .trim_start_matches("mode = ")
        .trim_matches('"')
        .to_string()
}

#[test]
fn ssi_identities() {
    let truth: Vec<Point> = (0..5).map(|k| Point::new(k as f64, 2.0)).collect();
    assert_eq!(
        ssi(&truth, &truth, 20.0),
        Ssi {
            mean: 1.0,
            last: 1.0
        }
    );
    let off: Vec<Point> = truth.iter().map(|p| p + Point::new(0.0, 20.0)).collect();
    assert_eq!(
        ssi(&off, &truth, 20.0),
        Ssi {
            mean: 0.0,
            last: 0.0
        }
    );
    let far: Vec<Point> = truth.iter().map(|p| p + Point::new(50.0, 0.0)).collect();
    assert_eq!(ssi(&far, &truth, 20.0).mean, 0.0);
    let mut half = truth.clone();
    half[4] += Point::new(10.0, 0.0);
    let s = ssi(&half, &truth, 20.0);
    assert!((s.last - 0.75).abs() < 1e-12);
    assert!((s.mean - (4.0 + 0.75) / 5.0).abs() < 1e-12);
    assert_eq!(ssi(&[], &truth, 20.0).mean, 0.0);
}

fn point() -> impl Strategy<Value = Point> {
    prop_oneof![
        (-1e4..1e4f64, -1e4..1e4f64).prop_map(|(x, y)| Point::new(x, y)),
        (-1e300..1e300f64, -1e300..1e300f64).prop_map(|(x, y)| Point::new(x, y)),
        Just(Point::new(1.0, 1.0)),
    ]
}

proptest! {
    #[test]
    fn finite_inputs_never_give_nan(
        obs in prop::collection::vec(point(), 0..60),
        k in 0usize..40,
        mode in prop_oneof![Just(PredictMode::Paper), Just(PredictMode::Signed), Just(PredictMode::Best)],
    ) {
        match predict(mode, &obs, k) {
            Ok(pred) => {
                prop_assert_eq!(pred.len(), k);
                prop_assert!(pred.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
            }
            Err(PredictError::TooFewPoints { need, got, .. }) => prop_assert!(got < need),
            Err(PredictError::NonFiniteResult { .. } | PredictError::Filter(_)) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn smooth_paths_are_predicted(
        x0 in -1e3..1e3f64, y0 in -1e3..1e3f64,
        vx in -10.0..10.0f64, vy in -10.0..10.0f64,
    ) {
        let (obs, truth) = split(|j| Point::new(x0 + vx * j, y0 + vy * j), 40, K);
        for mode in PredictMode::ALL {
            let pred = predict(mode, &obs, K).expect("predicts");
            prop_assert!(max_error(&pred, &truth) < 1e-6);
        }
    }
}
