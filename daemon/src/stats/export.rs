//! Files written on exit: an HdrHistogram interval log, classic percentile tables and
//! summary CSVs.
//!
//! * Interval log ([`StatsCollector::write_interval_log`]): the HdrHistogram interval
//!   log format (`#[StartTime: ...]`, `#[BaseTime: ...]`, then one line per histogram,
//!   V2 serialisation deflate-compressed (`V2DeflateSerializer`, what Java's
//!   `HistogramLogReader` expects), base64). The collector keeps whole-run histograms,
//!   not per-second ones, so the log holds **one interval per metric**, covering the
//!   whole run (timestamp 0 from BaseTime = collector start, length = run time),
//!   tagged with [`Metric::name`]. Values are ns; max column is ns (divisor 1).
//!   Readable by `HistogramLogProcessor -tag NAME` and the crate's
//!   `IntervalLogIterator`.
//! * Percentile tables ([`StatsCollector::write_percentile_tables`]): one
//!   `<metric>.hgrm` per metric in the classic `outputPercentileDistribution` text
//!   format (Value, Percentile, TotalCount, 1/(1-Percentile), then the
//!   `#[Mean ...]` footer), 5 ticks per half distance, values in **microseconds**
//!   with 3 decimals (ns resolution kept), as HdrHistogram's plotter expects; plus
//!   `summary.csv` (per metric, ns) and `counters.csv`.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use hdrhistogram::Histogram;
use hdrhistogram::serialization::V2DeflateSerializer;
use hdrhistogram::serialization::interval_log::{
    IntervalLogWriterBuilder, IntervalLogWriterError, Tag,
};

use super::StatsError;
use super::collector::StatsCollector;
use super::record::Metric;
use pursuit_rt::clock::monotonic_ns;

/// Ticks per half distance in the percentile tables (HdrHistogram's default).
pub const PERCENTILE_TICKS_PER_HALF_DISTANCE: u32 = 5;
/// Value scale of the percentile tables: ns per printed unit (us).
pub const PERCENTILE_UNIT_NS: f64 = 1000.0;
/// Decimals of the printed values.
pub const PERCENTILE_DECIMALS: usize = 3;

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> StatsError + '_ {
    move |source| StatsError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `h` in HdrHistogram's classic percentile distribution format, values
/// divided by `unit` and printed with `decimals` decimals.
pub fn write_percentile_distribution<W: Write>(
    h: &Histogram<u64>,
    out: &mut W,
    unit: f64,
    decimals: usize,
    ticks_per_half_distance: u32,
) -> io::Result<()> {
    writeln!(
        out,
        "{:>12} {:>14} {:>10} {:>14}\n",
        "Value", "Percentile", "TotalCount", "1/(1-Percentile)"
    )?;
    let mut total = 0u64;
    for v in h.iter_quantiles(ticks_per_half_distance) {
        total += v.count_since_last_iteration();
        let value = h.highest_equivalent(v.value_iterated_to()) as f64 / unit;
        let q = v.quantile_iterated_to();
        if q < 1.0 {
            writeln!(
                out,
                "{value:>12.decimals$} {q:>2.12} {total:>10} {:>14.2}",
                1.0 / (1.0 - q)
            )?;
        } else {
            writeln!(out, "{value:>12.decimals$} {q:>2.12} {total:>10}")?;
        }
    }
    let (mean, stdev) = if h.is_empty() {
        (0.0, 0.0)
    } else {
        (h.mean() / unit, h.stdev() / unit)
    };
    let max = h.highest_equivalent(h.max()) as f64 / unit;
    // SubBuckets as the Java implementation reports it: 2^ceil(log2(2 * 10^digits)).
    let sub_buckets = 1u64 << (2.0 * 10f64.powi(i32::from(h.sigfig()))).log2().ceil() as u32;
    writeln!(
        out,
        "#[Mean    = {mean:>12.decimals$}, StdDeviation   = {stdev:>12.decimals$}]"
    )?;
    writeln!(
        out,
        "#[Max     = {max:>12.decimals$}, Total count    = {:>12}]",
        h.len()
    )?;
    writeln!(
        out,
        "#[Buckets = {:>12}, SubBuckets     = {sub_buckets:>12}]",
        h.buckets()
    )?;
    Ok(())
}

impl StatsCollector {
    /// Writes the interval log (see the module docs) to `path`.
    pub fn write_interval_log(&self, path: &Path) -> Result<(), StatsError> {
        let file = File::create(path).map_err(io_err(path))?;
        let mut out = BufWriter::new(file);
        let mut serializer = V2DeflateSerializer::new();
        let run =
            std::time::Duration::from_nanos(monotonic_ns().saturating_sub(self.started_mono_ns));
        {
            let mut log = IntervalLogWriterBuilder::new()
                .add_comment("[Histogram log format version 1.3]")
                .add_comment(
                    "pursuitd measured figures, values in ns; one interval per metric \
                     covering the whole run, tagged with the metric name",
                )
                .with_start_time(self.started_wall)
                .with_base_time(self.started_wall)
                .begin_log_with(&mut out, &mut serializer)
                .map_err(io_err(path))?;
            for m in Metric::ALL {
                let tag = Tag::new(m.name());
                log.write_histogram(self.histogram(m), std::time::Duration::ZERO, run, tag)
                    .map_err(|e| match e {
                        IntervalLogWriterError::IoError(source) => StatsError::Io {
                            path: path.to_path_buf(),
                            source,
                        },
                        IntervalLogWriterError::SerializeError(err) => StatsError::Serialize {
                            path: path.to_path_buf(),
                            metric: m.name(),
                            reason: format!("{err:?}"),
                        },
                    })?;
            }
        }
        out.flush().map_err(io_err(path))
    }

    /// Writes `<metric>.hgrm` for every metric, `summary.csv` and `counters.csv` into
    /// `dir` (created if missing). Returns the files written.
    pub fn write_percentile_tables(&self, dir: &Path) -> Result<Vec<PathBuf>, StatsError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let mut written = Vec::with_capacity(Metric::COUNT + 2);
        for m in Metric::ALL {
            let path = dir.join(format!("{}.hgrm", m.name()));
            write_file(&path, |out| {
                write_percentile_distribution(
                    self.histogram(m),
                    out,
                    PERCENTILE_UNIT_NS,
                    PERCENTILE_DECIMALS,
                    PERCENTILE_TICKS_PER_HALF_DISTANCE,
                )
            })?;
            written.push(path);
        }
        let s = self.summary();
        let path = dir.join("summary.csv");
        write_file(&path, |out| {
            writeln!(out, "metric,count,p50_ns,p99_ns,p999_ns,max_ns,mean_ns")?;
            for m in Metric::ALL {
                let x = s.metric(m);
                writeln!(
                    out,
                    "{},{},{},{},{},{},{:.1}",
                    m.name(),
                    x.count,
                    x.p50_ns,
                    x.p99_ns,
                    x.p999_ns,
                    x.max_ns,
                    x.mean_ns
                )?;
            }
            Ok(())
        })?;
        written.push(path);
        let path = dir.join("counters.csv");
        write_file(&path, |out| {
            writeln!(out, "counter,value")?;
            writeln!(out, "ticks,{}", s.ticks)?;
            writeln!(out, "missed_deadlines,{}", s.missed_deadlines)?;
            writeln!(out, "dropped_tick_records,{}", s.dropped_tick_records)?;
            writeln!(out, "planner_runs,{}", s.planner_runs)?;
            writeln!(out, "dropped_planner_records,{}", s.dropped_planner_records)?;
            writeln!(out, "saturated_values,{}", s.saturated_values)?;
            for (bit, n) in s.flag_counts.iter().enumerate() {
                writeln!(out, "flag_bit_{bit},{n}")?;
            }
            writeln!(out, "elapsed_s,{:.3}", s.elapsed_s)
        })?;
        written.push(path);
        Ok(written)
    }
}

fn write_file(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> Result<(), StatsError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut out = BufWriter::new(file);
    body(&mut out).map_err(io_err(path))?;
    out.flush().map_err(io_err(path))
}

#[cfg(test)]
mod tests {
    use super::super::{PlannerRecord, StatsConfig, TickRecord, stats_channels};
    use super::*;
    use hdrhistogram::serialization::Deserializer;
    use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pursuitd-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn filled() -> StatsCollector {
        let (mut t, mut p, mut c) = stats_channels(&StatsConfig::default()).expect("channels");
        for i in 0..1000u64 {
            let mut r = TickRecord::new(i);
            r.wake_lateness_ns = 10_000 + i * 37;
            r.tick_compute_ns = 20_000 + i;
            t.push(r);
        }
        p.push(PlannerRecord {
            run: 0,
            compute_ns: 4_000_000,
        });
        c.drain();
        c
    }

    #[test]
    fn interval_log_round_trips_every_metric_by_tag() {
        let c = filled();
        let dir = temp_dir("ilog");
        std::fs::create_dir_all(&dir).expect("mkdir");
        let path = dir.join("stats.hlog");
        c.write_interval_log(&path).expect("write");
        let bytes = std::fs::read(&path).expect("read back");
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("#[StartTime: ") && text.contains("#[BaseTime: "));
        let mut seen = Vec::new();
        let mut de = Deserializer::new();
        for entry in IntervalLogIterator::new(&bytes) {
            if let Ok(LogEntry::Interval(ilh)) = entry {
                let tag = ilh.tag().expect("tagged").as_str().to_owned();
                let m = Metric::ALL
                    .into_iter()
                    .find(|m| m.name() == tag)
                    .expect("known tag");
                let raw = base64_decode(ilh.encoded_histogram());
                let h: Histogram<u64> = de.deserialize(&mut &raw[..]).expect("V2 decode");
                assert_eq!(h.len(), c.histogram(m).len(), "{tag}");
                assert_eq!(h.max(), c.histogram(m).max(), "{tag}");
                seen.push(tag);
            }
        }
        assert_eq!(seen.len(), Metric::COUNT);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Minimal standard base64 decoder (test only; avoids another dependency).
    fn base64_decode(s: &str) -> Vec<u8> {
        let val = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("bad base64 {c}"),
        };
        let mut out = Vec::new();
        let bytes: Vec<u8> = s.bytes().filter(|&b| b != b'=').collect();
        for chunk in bytes.chunks(4) {
            let mut acc = 0u32;
            for (i, &b) in chunk.iter().enumerate() {
                acc |= u32::from(val(b)) << (18 - 6 * i);
            }
            let n = chunk.len() * 6 / 8;
            out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
        }
        out
    }

    #[test]
    fn percentile_tables_have_the_classic_shape() {
        let c = filled();
        let dir = temp_dir("hgrm");
        let files = c.write_percentile_tables(&dir).expect("write");
        assert_eq!(files.len(), Metric::COUNT + 2);
        let text = std::fs::read_to_string(dir.join("wake_lateness.hgrm")).expect("wake_lateness");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split_whitespace().collect();
        assert_eq!(
            header,
            ["Value", "Percentile", "TotalCount", "1/(1-Percentile)"]
        );
        assert_eq!(lines.next(), Some(""));
        let mut last_total = 0;
        let mut last_value = 0.0;
        let mut rows = 0;
        for line in lines.by_ref().take_while(|l| !l.starts_with('#')) {
            let f: Vec<&str> = line.split_whitespace().collect();
            assert!(f.len() == 4 || f.len() == 3, "{line}");
            let value: f64 = f[0].parse().expect("value");
            let q: f64 = f[1].parse().expect("percentile");
            let total: u64 = f[2].parse().expect("total");
            assert!(value >= last_value && total >= last_total && (0.0..=1.0).contains(&q));
            if f.len() == 4 {
                let inv: f64 = f[3].parse().expect("1/(1-p)");
                assert!((inv - 1.0 / (1.0 - q)).abs() < 0.01 * inv.max(1.0));
            }
            (last_value, last_total) = (value, total);
            rows += 1;
        }
        assert!(rows > 10, "{rows} rows");
        assert_eq!(last_total, 1000, "cumulative count ends at the total");
        // Values in us: the largest lateness was 10 + 999 * 0.037 = 46.963 us.
        assert!((last_value - 46.963).abs() < 0.05, "{last_value}");
        assert!(text.contains("#[Mean    =") && text.contains("Total count    =         1000]"));
        assert!(text.contains("SubBuckets     =         2048]"), "{text}");

        let csv = std::fs::read_to_string(dir.join("summary.csv")).expect("summary");
        assert!(csv.starts_with("metric,count,p50_ns"));
        assert!(csv.contains("\nplanner_compute,1,"), "{csv}");
        let counters = std::fs::read_to_string(dir.join("counters.csv")).expect("counters");
        assert!(counters.contains("ticks,1000\n"), "{counters}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn errors_name_the_file() {
        let c = filled();
        let bad = Path::new("/proc/definitely/not/here/stats.hlog");
        let e = c.write_interval_log(bad).expect_err("unwritable");
        assert!(
            e.to_string()
                .contains("/proc/definitely/not/here/stats.hlog"),
            "{e}"
        );
        let e = c
            .write_percentile_tables(Path::new("/proc/no-such-dir"))
            .expect_err("unwritable dir");
        assert!(e.to_string().contains("/proc/no-such-dir"), "{e}");
    }

    #[test]
    fn empty_histogram_table_is_header_and_footer() {
        let h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).expect("hist");
        let mut out = Vec::new();
        write_percentile_distribution(&h, &mut out, 1000.0, 3, 5).expect("write");
        let text = String::from_utf8(out).expect("utf8");
        assert!(text.starts_with("       Value"));
        assert!(text.contains("Total count    =            0]"), "{text}");
    }
}
