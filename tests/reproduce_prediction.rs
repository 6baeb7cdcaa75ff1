//! Simulation 4.1 / Table 3: the prediction reproduction meets its targets.
//! Run in release: `cargo test --release -p pursuit-system-tests --test reproduce_prediction`.

use serde_json::Value;

fn row<'a>(rows: &'a [Value], curve: &str, mode: &str, sigma: f64, runs: u64) -> &'a Value {
    let found: Vec<&Value> = rows
        .iter()
        .filter(|r| {
            r["curve"] == curve
                && r["mode"] == mode
                && r["sigma_mm"].as_f64() == Some(sigma)
                && r["runs"].as_u64() == Some(runs)
        })
        .collect();
    assert_eq!(found.len(), 1, "row {curve} {mode} {sigma} {runs}");
    found[0]
}

fn ssi(r: &Value) -> (f64, f64) {
    (
        r["ssi"].as_f64().expect("ssi is a number"),
        r["ssi_last"].as_f64().expect("ssi_last is a number"),
    )
}

#[test]
fn prediction_reproduces_table_3_and_best_mode_beats_it() {
    let section = pursuit_client::reproduction::prediction::run(None).expect("runs");
    assert_eq!(section.name, "prediction");
    assert!(section.figures.is_empty());
    let rows = section.rows.as_array().expect("rows are an array");

    // Every row present once, finite, within [0, 1].
    assert_eq!(rows.len(), 4 * 3 * 2 * 2);
    for curve in ["line", "circle", "circle_ccw", "combined"] {
        for mode in ["paper", "signed", "best"] {
            for sigma in [0.5, 1.0] {
                for runs in [200, 20] {
                    let (m, l) = ssi(row(rows, curve, mode, sigma, runs));
                    for v in [m, l] {
                        assert!(
                            v.is_finite() && (0.0..=1.0).contains(&v),
                            "{curve} {mode} {v}"
                        );
                    }
                }
            }
        }
    }

    // Paper mode at sigma 0.5 mm: no more than 0.005 below Table 3.
    for (curve, paper_mean, paper_last) in [("line", 0.9969, 0.9906), ("circle", 0.9891, 0.9814)] {
        let (m, l) = ssi(row(rows, curve, "paper", 0.5, 200));
        assert!(
            m >= paper_mean - 0.005,
            "{curve} paper mean {m} vs {paper_mean}"
        );
        assert!(
            l >= paper_last - 0.005,
            "{curve} paper last {l} vs {paper_last}"
        );
    }

    // Best mode at sigma 0.5 mm.
    let (combined, _) = ssi(row(rows, "combined", "best", 0.5, 200));
    assert!(combined >= 0.90, "combined best {combined}");
    for curve in ["line", "circle", "circle_ccw"] {
        let (m, _) = ssi(row(rows, curve, "best", 0.5, 200));
        assert!(m >= 0.99, "{curve} best {m}");
    }

    // The table quotes Table 3 and the closest noise level.
    assert!(section.table.contains("0.8043"));
    assert!(section.table.contains("closest to Table 3: sigma = "));
}

#[test]
fn closest_sigma_is_on_the_grid() {
    use pursuit_client::reproduction::prediction::{SIGMA_GRID_MM, closest_sigma};
    let c = closest_sigma().expect("runs");
    assert!(SIGMA_GRID_MM.contains(&c.sigma_mm));
    assert!(c.rms_gap.is_finite() && c.rms_gap < 0.01, "{c:?}");
}
