//! The run record `run.json`: which program made a run directory, how, when, and with what
//! resources. A resumed run appends a segment, so the record tells the whole history.

use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// Who is running: filled in by the caller (the CLI knows its command line and commit).
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// Program version, e.g. `icepd 0.1.0`.
    pub program: String,
    /// Git commit the program was built from, or "unknown".
    pub git_commit: String,
    /// The command line, as typed.
    pub command_line: String,
}

impl Default for RunInfo {
    /// For callers without a command line (tests, library use).
    fn default() -> Self {
        RunInfo {
            program: format!("icepd {}", env!("CARGO_PKG_VERSION")),
            git_commit: "unknown".into(),
            command_line: String::new(),
        }
    }
}

/// One invocation that worked on the run (the first, and one per resume).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Segment {
    pub program: String,
    pub git_commit: String,
    pub command_line: String,
    pub threads: usize,
    pub start_utc: String,
    pub end_utc: Option<String>,
    pub start_unix_s: f64,
    pub end_unix_s: Option<f64>,
    pub wall_s: f64,
    /// Step the segment started from and reached.
    pub first_step: u64,
    pub last_step: u64,
    /// Peak resident memory of the process (bytes; 0 where unknown).
    pub peak_memory_bytes: u64,
    /// The bond kernel that ran (`portable` or `avx512`, `bonds::Kernel`): the kernels have the
    /// same physics but round differently, so a run continued on a machine with the other
    /// kernel, or repeated there, agrees with this one statistically, not bit for bit. Absent
    /// from records written before session 21.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_kernel: Option<String>,
    /// The CPU (`model name` of /proc/cpuinfo; absent where unknown or before session 21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<String>,
    /// `running`, `completed`, `interrupted`, `blew up` or `failed`.
    pub status: String,
    /// Diagnostic of a failure or blow-up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

/// `run.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    /// Version and commit of the program that started the run.
    pub version: String,
    pub git_commit: String,
    pub command_line: String,
    pub threads: usize,
    pub start_utc: String,
    pub end_utc: Option<String>,
    /// Wall time over all segments (s).
    pub wall_s: f64,
    /// Highest peak memory of any segment (bytes).
    pub peak_memory_bytes: u64,
    /// Status of the last segment.
    pub status: String,
    pub scenario_hash: String,
    pub segments: Vec<Segment>,
}

impl RunRecord {
    /// A record with one new segment, or `previous` (a resumed run's) with one appended.
    pub fn begin(
        info: &RunInfo,
        scenario_hash: u64,
        step: u64,
        bond_kernel: &str,
        previous: Option<RunRecord>,
    ) -> Self {
        let now = SystemTime::now();
        let seg = Segment {
            program: info.program.clone(),
            git_commit: info.git_commit.clone(),
            command_line: info.command_line.clone(),
            threads: rayon::current_num_threads(),
            start_utc: utc_string(now),
            end_utc: None,
            start_unix_s: unix_s(now),
            end_unix_s: None,
            wall_s: 0.0,
            first_step: step,
            last_step: step,
            peak_memory_bytes: 0,
            bond_kernel: Some(bond_kernel.into()),
            cpu: cpu_model(),
            status: "running".into(),
            message: None,
        };
        let mut r = previous.unwrap_or_else(|| RunRecord {
            version: info.program.clone(),
            git_commit: info.git_commit.clone(),
            command_line: info.command_line.clone(),
            threads: seg.threads,
            start_utc: seg.start_utc.clone(),
            end_utc: None,
            wall_s: 0.0,
            peak_memory_bytes: 0,
            status: String::new(),
            scenario_hash: format!("{scenario_hash:016x}"),
            segments: Vec::new(),
        });
        r.status = seg.status.clone();
        r.end_utc = None;
        r.segments.push(seg);
        r
    }

    /// Closes the current segment with `status` at `step`.
    pub fn end(&mut self, status: &str, step: u64, wall_s: f64, message: Option<String>) {
        let now = SystemTime::now();
        let peak = peak_rss_bytes();
        if let Some(seg) = self.segments.last_mut() {
            seg.end_utc = Some(utc_string(now));
            seg.end_unix_s = Some(unix_s(now));
            seg.wall_s = wall_s;
            seg.last_step = step;
            seg.peak_memory_bytes = peak;
            seg.status = status.into();
            seg.message = message;
        }
        self.wall_s = self.segments.iter().map(|s| s.wall_s).sum();
        self.peak_memory_bytes = self
            .segments
            .iter()
            .map(|s| s.peak_memory_bytes)
            .max()
            .unwrap_or(0);
        self.status = status.into();
        self.end_utc = Some(utc_string(now));
    }

    /// Writes `dir/run.json` atomically.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).expect("run record serialises");
        crate::output::write_atomic(dir.join("run.json"), json.as_bytes())
    }

    /// Reads `dir/run.json` if it is there and readable.
    pub fn read(dir: &Path) -> Option<RunRecord> {
        let text = std::fs::read_to_string(dir.join("run.json")).ok()?;
        serde_json::from_str(&text).ok()
    }
}

/// The CPU's model name (Linux: the first `model name` of /proc/cpuinfo), if known.
pub fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
        .filter(|v| !v.is_empty())
}

fn unix_s(t: SystemTime) -> f64 {
    t.duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// ISO 8601 UTC, e.g. `2024-05-01T12:34:56Z`.
pub fn utc_string(t: SystemTime) -> String {
    let secs = t
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Days since 1970-01-01 to (year, month, day), proleptic Gregorian (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Peak resident memory of this process (bytes), from /proc/self/status; 0 where unknown.
pub fn peak_rss_bytes() -> u64 {
    proc_kb("/proc/self/status", "VmHWM:").unwrap_or(0)
}

/// Physical memory of the machine (bytes), from /proc/meminfo; `None` where unknown.
pub fn machine_memory_bytes() -> Option<u64> {
    proc_kb("/proc/meminfo", "MemTotal:")
}

fn proc_kb(path: &str, field: &str) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    parse_kb_field(&text, field)
}

/// The value in bytes of a `Field:   123 kB` line.
pub fn parse_kb_field(text: &str, field: &str) -> Option<u64> {
    text.lines()
        .find(|l| l.starts_with(field))?
        .split_whitespace()
        .nth(1)?
        .parse::<u64>()
        .ok()
        .map(|kb| kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn utc_dates() {
        assert_eq!(utc_string(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        let t = UNIX_EPOCH + Duration::from_secs(951_782_400 + 3_723); // 2000-02-29 01:02:03
        assert_eq!(utc_string(t), "2000-02-29T01:02:03Z");
        let t = UNIX_EPOCH + Duration::from_secs(1_735_689_599); // last second of 2024
        assert_eq!(utc_string(t), "2024-12-31T23:59:59Z");
    }

    /// A record written before segments named their kernel and CPU still reads, and a resumed
    /// run appends a segment that names them.
    #[test]
    fn records_without_kernel_read_and_resume() {
        let old = r#"{"version":"icepd 0.1.0","git_commit":"x","command_line":"icepd run",
            "threads":2,"start_utc":"2026-12-17T00:00:00Z","end_utc":null,"wall_s":1.0,
            "peak_memory_bytes":0,"status":"interrupted","scenario_hash":"00000000000000ff",
            "segments":[{"program":"icepd 0.1.0","git_commit":"x","command_line":"icepd run",
            "threads":2,"start_utc":"2026-12-17T00:00:00Z","end_utc":null,"start_unix_s":0.0,
            "end_unix_s":null,"wall_s":1.0,"first_step":0,"last_step":10,
            "peak_memory_bytes":0,"status":"interrupted"}]}"#;
        let rec: RunRecord = serde_json::from_str(old).expect("an old record reads");
        assert_eq!(rec.segments[0].bond_kernel, None);
        let rec = RunRecord::begin(&RunInfo::default(), 0xff, 10, "portable", Some(rec));
        assert_eq!(rec.segments.len(), 2);
        assert_eq!(rec.segments[1].bond_kernel.as_deref(), Some("portable"));
        let json = serde_json::to_string(&rec).unwrap();
        assert!(json.contains("\"bond_kernel\":\"portable\""), "{json}");
        assert_eq!(
            json.matches("bond_kernel").count(),
            1,
            "none written for the old segment"
        );
    }

    #[test]
    fn meminfo_field() {
        let text = "MemTotal:       24576000 kB\nMemFree:  100 kB\n";
        assert_eq!(parse_kb_field(text, "MemTotal:"), Some(24_576_000 * 1024));
        assert_eq!(parse_kb_field(text, "Nope:"), None);
    }
}
