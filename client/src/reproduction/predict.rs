//! `pursuit predict`: observed points in (CSV), predicted points out (CSV).
//!
//! Input: one `x,y` pair per line (mm, oldest first, one line per sample). The
//! first line may be a header (it is taken as one when it is not numeric); blank
//! lines are ignored; fields are trimmed. Output: `x,y,radius` then one line per
//! predicted point: the point (mm) and its 1-sigma radius (mm; the true point is
//! inside it with probability 39.3 % under the predictor's error model; `NaN`
//! for the `paper` and `signed` modes, which have none).

use anyhow::{Context, bail};
use pursuit_core::Point;
use pursuit_core::predict::{FilterParams, PredictMode, PredictParams, Predictor};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Most points one call may predict.
pub const MAX_HORIZON: usize = 10_000;

/// `pursuit predict` flags.
#[derive(Debug, Clone, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PredictArgs {
    /// CSV file of observed points `x,y` (mm), oldest first; optional header line.
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// Points to predict (1 to 10000).
    #[arg(long, value_name = "K", default_value_t = 20)]
    pub horizon: usize,
    /// Predictor: multi, poly (formerly best), paper or signed.
    #[arg(long, value_name = "MODE", default_value_t = PredictMode::default())]
    pub mode: PredictMode,
    /// Spline filter sample interval, mm (paper and signed modes).
    #[arg(long, value_name = "MM", default_value_t = 1.0)]
    pub dx: f64,
    /// Spline filter cut-off length, mm (paper and signed modes; must exceed --dx).
    #[arg(long, value_name = "MM", default_value_t = 40.0)]
    pub cutoff: f64,
}

/// Runs `pursuit predict` with parsed flags.
pub fn execute(args: &PredictArgs) -> anyhow::Result<String> {
    run(&args.input, args.horizon, args.mode, args.dx, args.cutoff)
}

/// Reads `input`, predicts `horizon` points with `mode` (spline filter `dx`,
/// `cutoff` in mm) and returns the CSV text.
pub fn run(
    input: &Path,
    horizon: usize,
    mode: PredictMode,
    dx: f64,
    cutoff: f64,
) -> anyhow::Result<String> {
    if horizon == 0 || horizon > MAX_HORIZON {
        bail!("--horizon must be between 1 and {MAX_HORIZON}, got {horizon}");
    }
    if !(dx.is_finite() && dx > 0.0) {
        bail!("--dx must be a positive number of mm, got {dx}");
    }
    if !(cutoff.is_finite() && cutoff > dx) {
        bail!("--cutoff must be larger than --dx ({dx} mm), got {cutoff}");
    }
    let text = std::fs::read_to_string(input)
        .with_context(|| format!("cannot read {}", input.display()))?;
    let observed = parse_points(&text).with_context(|| format!("in {}", input.display()))?;
    let need = Predictor::min_points(mode);
    if observed.len() < need {
        bail!(
            "{}: too few points: {mode} mode needs at least {need}, the file has {}",
            input.display(),
            observed.len()
        );
    }
    let params = PredictParams {
        mode,
        filter: FilterParams {
            dx_mm: dx,
            cutoff_mm: cutoff,
        },
        ..PredictParams::default()
    };
    let mut predictor = Predictor::new(params, observed.len())?;
    let mut out = vec![Point::zeros(); horizon];
    let mut radius = vec![0.0; horizon];
    predictor
        .predict_with_radius(&observed, &mut out, &mut radius)
        .with_context(|| format!("cannot predict from {}", input.display()))?;
    let mut csv = String::from("x,y,radius\n");
    for (p, r) in out.iter().zip(&radius) {
        writeln!(csv, "{},{},{}", p.x, p.y, r)?;
    }
    Ok(csv)
}

/// Parses the CSV body; errors name the 1-based line.
pub fn parse_points(text: &str) -> anyhow::Result<Vec<Point>> {
    let mut points = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numeric = |s: &str| s.parse::<f64>().is_ok();
        if k == 0 && !fields.iter().any(|f| numeric(f)) {
            continue; // header
        }
        match fields.len() {
            2 => {}
            1 => bail!("line {line_no}: missing column: expected `x,y`, got `{line}`"),
            n => bail!("line {line_no}: {n} columns, expected 2 (`x,y`): `{line}`"),
        }
        let mut xy = [0.0; 2];
        for (v, (name, field)) in xy.iter_mut().zip(["x", "y"].into_iter().zip(&fields)) {
            if field.is_empty() {
                bail!("line {line_no}: missing column: {name} is empty");
            }
            *v = field
                .parse::<f64>()
                .map_err(|_| anyhow::anyhow!("line {line_no}: {name} `{field}` is not a number"))?;
            if !v.is_finite() {
                bail!("line {line_no}: {name} is {field}, expected a finite number");
            }
        }
        points.push(Point::new(xy[0], xy[1]));
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        format!("{:#}", parse_points(text).expect_err("bad input"))
    }

    #[test]
    fn flags_parse_with_defaults() {
        use clap::Parser;
        #[derive(Debug, Parser)]
        struct Cli {
            #[command(flatten)]
            args: PredictArgs,
        }
        let cli = Cli::try_parse_from(["predict", "--input", "p.csv"]).expect("parses");
        assert_eq!(cli.args.input, PathBuf::from("p.csv"));
        assert_eq!(
            (
                cli.args.horizon,
                cli.args.mode,
                cli.args.dx,
                cli.args.cutoff
            ),
            (20, PredictMode::Multi, 1.0, 40.0)
        );
        let cli = Cli::try_parse_from(["predict", "--input", "p.csv", "--mode", "paper"])
            .expect("parses");
        assert_eq!(cli.args.mode, PredictMode::Paper);
        // The former name of `poly`.
        let cli =
            Cli::try_parse_from(["predict", "--input", "p.csv", "--mode", "best"]).expect("parses");
        assert_eq!(cli.args.mode, PredictMode::Poly);
        let e = Cli::try_parse_from(["predict", "--input", "p", "--mode", "kalman"])
            .expect_err("bad mode");
        assert!(e.to_string().contains("kalman"));
        assert!(Cli::try_parse_from(["predict"]).is_err());
    }

    #[test]
    fn parses_header_blanks_and_whitespace() {
        let p = parse_points("x, y\n\n 1, 2 \n3,4\n\n").expect("parses");
        assert_eq!(p, vec![Point::new(1.0, 2.0), Point::new(3.0, 4.0)]);
        let p = parse_points("1,2\n3,4").expect("parses");
        assert_eq!(p.len(), 2);
    }

    #[test]
    fn reports_what_is_wrong_and_where() {
        assert!(err("x,y\n1,2\nfoo,3").contains("line 3: x `foo` is not a number"));
        assert!(err("1,2\n3").contains("line 2: missing column"));
        assert!(err("1,2\n3,").contains("line 2: missing column: y is empty"));
        assert!(err("1,2,3").contains("line 1: 3 columns"));
        assert!(err("1,2\nNaN,1").contains("line 2: x is NaN"));
        assert!(err("1,2\n1,inf").contains("line 2: y is inf"));
        // A header is only allowed on the first line.
        assert!(err("1,2\nx,y").contains("line 2: x `x` is not a number"));
    }
}
