//! Where a result came from, for `results.json`'s provenance: the code version, the
//! seeds, the machine and the backend.

use std::collections::BTreeMap;

use terrabench_leaderboards::results::{Hardware, Provenance};

/// CPU model, logical cores, memory, OS and architecture of this machine.
pub fn hardware() -> Hardware {
    let cpu = cpu_of(&std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default());
    let memory_gib = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            m.lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        })
        .map(|kib| (kib / (1024.0 * 1024.0) * 10.0).round() / 10.0);
    Hardware {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        memory_gib,
        os: std::env::consts::OS.into(),
        arch: std::env::consts::ARCH.into(),
    }
}

/// The CPU as `/proc/cpuinfo` describes its first processor: the model name, then the
/// family and model numbers and the widest x86 vector extension it has, when given
/// (`AMD EPYC (family 26, model 2, avx512f)`). Virtual machines often report a bare model
/// name; the numbers and the vector level are what decide which kernels burn's backend
/// runs, and so the last bits of a neural net's probabilities (`docs/trust.md`).
fn cpu_of(cpuinfo: &str) -> String {
    let first = cpuinfo.split("\n\n").next().unwrap_or("");
    let field = |key: &str| {
        first.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            (k.trim() == key).then(|| v.trim().to_string())
        })
    };
    let Some(name) = field("model name") else {
        return "unknown".into();
    };
    let flags = field("flags").unwrap_or_default();
    let has = |f: &str| flags.split_whitespace().any(|x| x == f);
    let vector = ["avx512f", "avx2", "avx", "sse2"]
        .into_iter()
        .find(|f| has(f));
    let details: Vec<String> = [
        field("cpu family").map(|f| format!("family {f}")),
        field("model").map(|m| format!("model {m}")),
        vector.map(str::to_string),
    ]
    .into_iter()
    .flatten()
    .collect();
    if details.is_empty() {
        name
    } else {
        format!("{name} ({})", details.join(", "))
    }
}

/// Provenance of a run on this machine: `producer` is `terrabench` (the runner) or
/// `external` (`score`); `neural` says whether to record the burn backend.
pub fn provenance(seeds: BTreeMap<String, u64>, neural: bool, producer: &str) -> Provenance {
    Provenance {
        terrabench_version: env!("CARGO_PKG_VERSION").into(),
        code_version: env!("TERRABENCH_CODE_VERSION").into(),
        seeds,
        hardware: crate::provenance::hardware(),
        threads: rayon::current_num_threads(),
        neural_backend: neural
            .then(|| terrabench_models::neural::backend::backend_name().to_string()),
        producer: producer.into(),
    }
}

/// Now, in UTC, as RFC 3339 (`2026-12-16T17:39:18Z`): the time stamp of board events.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Year, month, day of the `days`-th day after 1970-01-01 (Howard Hinnant's
/// `civil_from_days`, proleptic Gregorian calendar).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// `user@host` of this process (`USER` and the host name), for board history.
pub fn user_at_host() -> String {
    let user = std::env::var("USER").unwrap_or_else(|_| "unknown".into());
    let host = std::fs::read_to_string("/etc/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into());
    format!("{user}@{host}")
}

/// Who, when and with which code: stamped on board changes.
pub fn actor() -> terrabench_leaderboards::board::Actor {
    terrabench_leaderboards::board::Actor {
        at: utc_now(),
        by: user_at_host(),
        code_version: env!("TERRABENCH_CODE_VERSION").into(),
    }
}

pub use terrabench_core::budget::peak_rss_bytes;

#[cfg(test)]
mod tests {
    use super::{civil_from_days, cpu_of};

    #[test]
    fn days_to_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_803), (2026, 12, 16));
    }

    #[test]
    fn cpu_names_family_model_and_vector_level() {
        let info = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 26\nmodel\t\t: 2\n\
                    model name\t: AMD EPYC\nflags\t\t: fpu sse2 avx avx2 avx512f avx512bw\n\n\
                    processor\t: 1\nmodel name\t: other\n";
        assert_eq!(cpu_of(info), "AMD EPYC (family 26, model 2, avx512f)");
        assert_eq!(cpu_of("model name\t: ARM thing\n"), "ARM thing");
        assert_eq!(cpu_of(""), "unknown");
    }
}
