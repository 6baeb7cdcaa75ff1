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
fn exact_circle_is_near_exact_in_poly_mode_and_exact_in_multi_mode() {
    for ccw in [false, true] {
        let (obs, truth) = split(circle(ccw), 40, K);
        let e = max_error(
            &predict(PredictMode::Poly, &obs, K).expect("predicts"),
            &truth,
        );
        assert!(e < 1.0, "ccw {ccw}: {e} mm");
        // The turn rate is searched to 1e-6 rad per half window.
        let e = max_error(
            &predict(PredictMode::Multi, &obs, K).expect("predicts"),
            &truth,
        );
        assert!(e < 1e-4, "ccw {ccw}: {e} mm");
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
fn poly_and_multi_modes_are_exact_on_quadratics_and_the_paper_mode_is_not() {
    // The combined curve of Fig. 9: quadratic in time.
    let (obs, truth) = split(|j| Point::new(0.05 * j * j + 2.0 * j, 5.0 * j), 40, K);
    for mode in [PredictMode::Poly, PredictMode::Multi] {
        let e = max_error(&predict(mode, &obs, K).expect("predicts"), &truth);
        assert!(e < 1e-6, "{mode}: {e} mm");
    }
    let paper = max_error(
        &predict(PredictMode::Paper, &obs, K).expect("predicts"),
        &truth,
    );
    assert!(paper > 5.0, "paper: {paper} mm");
}

#[test]
fn poly_and_multi_modes_are_rotation_and_translation_equivariant() {
    let (obs, _) = split(
        |j| Point::new(0.05 * j * j + 2.0 * j, 5.0 * j + (0.9 * j).sin()),
        40,
        K,
    );
    let (s, c) = 0.7f64.sin_cos();
    let shift = Point::new(1234.0, -567.0);
    let rot = |p: &Point| Point::new(c * p.x - s * p.y, s * p.x + c * p.y) + shift;
    let moved: Vec<Point> = obs.iter().map(rot).collect();
    for mode in [PredictMode::Poly, PredictMode::Multi] {
        let a = predict(mode, &obs, K).expect("predicts");
        let b = predict(mode, &moved, K).expect("predicts");
        for (pa, pb) in a.iter().zip(&b) {
            assert!((rot(pa) - pb).norm() < 1e-6, "{mode}");
        }
    }
}

#[test]
fn poly_mode_prefers_a_line_for_a_noisy_line() {
    // Over seeded Gaussian noise (sigma 0.5 mm) on a line, the significance test
    // keeps the error well below that of an always-quadratic fit.
    let (obs, truth) = split(|j| Point::new(5.0 * j, 5.0 * j), 40, K);
    let mse = |threshold: f64| {
        let params = PredictParams {
            mode: PredictMode::Poly,
            poly: poly::PolyParams {
                quadratic_threshold: threshold,
                ..poly::PolyParams::default()
            },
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
        mse(poly::PolyParams::default().quadratic_threshold),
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
fn two_points_give_a_line_in_poly_and_multi_modes() {
    let obs = [Point::new(0.0, 0.0), Point::new(1.0, 2.0)];
    for mode in [PredictMode::Poly, PredictMode::Multi] {
        let pred = predict(mode, &obs, 3).expect("predicts");
        assert!((pred[2] - Point::new(4.0, 8.0)).norm() < 1e-12, "{mode}");
    }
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
    for mode in PredictMode::ALL {
        assert!(matches!(
            predict(mode, &bad, 3),
            Err(PredictError::NonFinite { index: 1, .. })
        ));
    }
    let mut p = Predictor::new(PredictParams::default(), 2).expect("valid");
    let mut out = [Point::zeros(); 1];
    assert_eq!(
        p.predict(&[Point::zeros(); 3], &mut out),
        Err(PredictError::TooManyPoints { got: 3, max: 2 })
    );
    let params = PredictParams {
        mode: PredictMode::Poly,
        poly: poly::PolyParams {
            window: 1,
            ..poly::PolyParams::default()
        },
        ..PredictParams::default()
    };
    assert_eq!(
        Predictor::new(params, 5).err(),
        Some(PredictError::BadWindow {
            mode: PredictMode::Poly,
            window: 1
        })
    );
    let params = PredictParams {
        multi: multi::MultiParams {
            significance: 1.5,
            ..multi::MultiParams::default()
        },
        ..PredictParams::default()
    };
    assert!(matches!(
        Predictor::new(params, 5).err(),
        Some(PredictError::BadParameter {
            mode: PredictMode::Multi,
            name: "significance",
            ..
        })
    ));
    let mut p = Predictor::new(PredictParams::default(), 5).expect("valid");
    assert_eq!(
        p.predict_with_radius(
            &[Point::zeros(); 5],
            &mut [Point::zeros(); 3],
            &mut [0.0; 2]
        ),
        Err(PredictError::RadiusLength {
            points: 3,
            radius: 2
        })
    );
    let params = PredictParams {
        filter: FilterParams {
            cutoff_mm: 0.5,
            ..FilterParams::default()
        },
        ..PredictParams::default()
    };
    assert!(matches!(
        Predictor::new(params, 5),
        Err(PredictError::Filter(FilterError::BadCutoff { .. }))
    ));
    // A diverging extrapolation is an error, not a NaN.
    let huge: Vec<Point> = (0..5).map(|k| Point::new(1e307 * k as f64, 0.0)).collect();
    for mode in [PredictMode::Poly, PredictMode::Multi] {
        assert!(matches!(
            predict(mode, &huge, 1000),
            Err(PredictError::NonFiniteResult { .. })
        ));
    }
}

#[test]
fn mode_names_round_trip() {
    for mode in PredictMode::ALL {
        assert_eq!(mode.to_string().parse::<PredictMode>(), Ok(mode));
        let json = serde_json_like(mode);
        assert_eq!(json, mode.name());
    }
    assert_eq!(" Signed ".parse::<PredictMode>(), Ok(PredictMode::Signed));
    let e = "kalman".parse::<PredictMode>().expect_err("unknown");
    assert!(e.to_string().contains("paper, signed, poly, multi"), "{e}");
    assert_eq!(PredictParams::default().mode, PredictMode::Multi);
    // The former name of `poly` still parses, in the CLI and in TOML.
    assert_eq!("best".parse::<PredictMode>(), Ok(PredictMode::Poly));
    let old: PredictParams = toml::from_str("mode = \"best\"").expect("parses");
    assert_eq!(old.mode, PredictMode::Poly);
    assert_eq!(PredictMode::Poly.aliases(), &["best"]);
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
        mode in prop::sample::select(PredictMode::ALL.to_vec()),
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

/// A path as a function of the sample index.
type Path = Box<dyn Fn(f64) -> Point>;

/// The model the `multi` mode picks for a noise-free path, and its worst error.
fn multi_pick(f: impl Fn(f64) -> Point) -> (multi::models::Model, f64) {
    let (obs, truth) = split(f, 40, K);
    let xs: Vec<f64> = obs.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = obs.iter().map(|p| p.y).collect();
    let mut z = vec![multi::lsq::C::new(0.0, 0.0); 40];
    let a = multi::analyse(&xs, &ys, &multi::MultiParams::default(), &mut z);
    let pred: Vec<Point> = (1..=K).map(|l| a.point(l).expect("fits")).collect();
    (a.chosen, max_error(&pred, &truth))
}

#[test]
fn multi_mode_recognises_each_motion_and_continues_it_to_a_micrometre() {
    use multi::models::Model;
    let cases: [(&str, Path, Model); 5] = [
        (
            "line",
            Box::new(|j| Point::new(5.0 * j - 30.0, 2.0 * j)),
            Model::Cv,
        ),
        ("circle", Box::new(circle(true)), Model::Ct),
        (
            "accelerating",
            Box::new(|j| Point::new(0.05 * j * j + 2.0 * j, 5.0 * j)),
            Model::Ca,
        ),
        (
            "widening spiral",
            Box::new(|j| {
                let (s, c) = (0.05 * j).sin_cos();
                Point::new(c, s) * (100.0 + 2.0 * j)
            }),
            Model::Cta,
        ),
        (
            "cubic",
            Box::new(|j| Point::new(3.0 * j + 1e-3 * j * j * j, -0.02 * j * j)),
            Model::Cubic,
        ),
    ];
    for (name, f, want) in cases {
        let (got, e) = multi_pick(f);
        assert_eq!(got, want, "{name}");
        assert!(e < 1e-3, "{name}: {e} mm");
    }
}

#[test]
fn paper_modes_have_no_radius_and_the_others_a_growing_one() {
    let (obs, _) = split(|j| Point::new(5.0 * j, 5.0 * j), 40, K);
    let mut noise = crate::scene::Noise::new(3);
    let noisy: Vec<Point> = obs.iter().map(|q| q + noise.point(0.5)).collect();
    for mode in PredictMode::ALL {
        let params = PredictParams {
            mode,
            ..PredictParams::default()
        };
        let mut p = Predictor::new(params, 40).expect("valid");
        let (mut out, mut r) = (vec![Point::zeros(); K], vec![0.0; K]);
        p.predict_with_radius(&noisy, &mut out, &mut r)
            .expect("predicts");
        if matches!(mode, PredictMode::Paper | PredictMode::Signed) {
            assert!(r.iter().all(|v| v.is_nan()), "{mode}");
        } else {
            assert!(r.iter().all(|v| v.is_finite() && *v > 0.0), "{mode}: {r:?}");
            assert!(r.windows(2).all(|w| w[1] >= w[0]), "{mode}: {r:?}");
            // About the noise level at the start, several times it at the end.
            assert!(r[0] < 0.5 && r[K - 1] > r[0] * 1.5, "{mode}: {r:?}");
        }
    }
}

#[test]
fn multi_radius_is_calibrated_on_paths_the_models_hold() {
    // Fraction of true points within the 1-sigma radius over seeded runs: an
    // isotropic Gaussian promises 1 - e^{-1/2} = 39.3 %. (The full check, on
    // every curve, is `tests/reproduce_prediction.rs`.)
    let promise = 1.0 - (-0.5f64).exp();
    let spiral = |j: f64| {
        let (s, c) = (0.03 * j).sin_cos();
        Point::new(c, s) * (200.0 + 1.5 * j)
    };
    let paths: [(&str, Path); 3] = [
        ("line", Box::new(|j| Point::new(5.0 * j, 5.0 * j))),
        ("circle", Box::new(circle(false))),
        ("spiral", Box::new(spiral)),
    ];
    for (name, f) in paths {
        let (obs, truth) = split(f, 40, K);
        let mut p = Predictor::new(PredictParams::default(), 40).expect("valid");
        let (mut out, mut r) = (vec![Point::zeros(); K], vec![0.0; K]);
        let (mut inside, mut total) = (0, 0);
        for seed in 0..200 {
            let mut noise = crate::scene::Noise::new(7000 + seed);
            let noisy: Vec<Point> = obs.iter().map(|q| q + noise.point(0.5)).collect();
            p.predict_with_radius(&noisy, &mut out, &mut r)
                .expect("predicts");
            for j in 0..K {
                inside += usize::from((out[j] - truth[j]).norm() <= r[j]);
                total += 1;
            }
        }
        let frac = inside as f64 / total as f64;
        assert!((frac - promise).abs() < 0.1, "{name}: {frac}");
    }
}
