//! Mutation fuzzing of every parser: CSV recordings, model TOML, update jobs, ride sequence
//! and parameter TOML, sensor layouts, synth configurations (TOML and `.synth.json`).
//!
//! A deterministic mutation generator (a seeded xorshift; the same seed gives the same cases)
//! starts from the shipped files in `measurements/` and `models/` and applies byte flips,
//! insertions of tokens that parsers find hard (quotes, line ends, `1e308`, `nan`, huge
//! numbers, invalid UTF-8, NUL), deletions, duplications, truncations and line swaps. Every
//! case must end in `Ok` or in an `Err` with a message: a panic fails the test (the input is
//! saved under `target/fuzz-failures/`), a case running longer than [`CASE_LIMIT`] aborts the
//! process as a hang, and the peak memory of the process is reported and bounded.
//!
//! CI runs it for a bounded time (`cargo test --release -- --ignored`, about 50 s in all).
//! A longer campaign: `FUZZ_SECONDS=1800 FUZZ_SEED=7 cargo test --release --test fuzz_parsers
//! -- --ignored --nocapture`. For coverage-guided fuzzing see `fuzz/` (`cargo fuzz`).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use enterprise_modal::ingest::sensors::SensorLayout;
use enterprise_modal::ingest::{IngestOptions, read_recording_from};
use enterprise_modal::sim::{RideParameters, RideSequence};
use enterprise_modal::synth::ImpulseTest;

/// Longest a single case may take before it counts as a hang.
const CASE_LIMIT: Duration = Duration::from_secs(20);

/// Largest peak resident memory accepted for the whole campaign.
const PEAK_LIMIT_BYTES: u64 = 2 << 30;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const TOKENS: &[&[u8]] = &[
    b"\"",
    b"\"\"",
    b",",
    b";",
    b"\t",
    b"\n",
    b"\r\n",
    b"\r",
    b"=",
    b"[",
    b"]",
    b"{",
    b"}",
    b"[[",
    b"]]",
    b"#",
    b"1e308",
    b"1.7e308",
    b"-1e308",
    b"9e307",
    b"nan",
    b"inf",
    b"-inf",
    b"NaN",
    b"0",
    b"-0",
    b"1e-320",
    b"-1",
    b"4294967296",
    b"18446744073709551616",
    b"\xff",
    b"\xc3",
    b"\x00",
    b"\xef\xbb\xbf",
    b"true",
    b"'''",
    b"\"\"\"",
    b"\\u0000",
    b"time",
    b"t_ms",
    b"(g)",
    b"[m/s2]",
    b"1e154",
    b"sep=;",
    b" ",
    b".",
    b"e",
    b"+",
];

fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut s = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = s.len().max(1);
        match rng.below(9) {
            0 => {
                if !s.is_empty() {
                    let i = rng.below(s.len());
                    s[i] ^= 1 << rng.below(8);
                }
            }
            1 | 2 => {
                let i = rng.below(len);
                let t = TOKENS[rng.below(TOKENS.len())];
                s.splice(i.min(s.len())..i.min(s.len()), t.iter().copied());
            }
            3 => {
                let i = rng.below(len).min(s.len());
                let n = rng.below(64).min(s.len() - i);
                s.drain(i..i + n);
            }
            4 => {
                let i = rng.below(len).min(s.len());
                let n = rng.below(256).min(s.len() - i);
                let chunk: Vec<u8> = s[i..i + n].to_vec();
                let j = rng.below(len).min(s.len());
                s.splice(j..j, chunk);
            }
            5 => {
                let i = rng.below(len).min(s.len());
                s.truncate(i);
            }
            6 => {
                // A huge number (a long digit run).
                let i = rng.below(len).min(s.len());
                let digits = vec![b'9'; 1 + rng.below(500)];
                s.splice(i..i, digits);
            }
            7 => {
                // Swap two lines.
                let lines: Vec<&[u8]> = s.split(|&b| b == b'\n').collect();
                if lines.len() > 2 {
                    let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
                    let mut v: Vec<Vec<u8>> = lines.iter().map(|l| l.to_vec()).collect();
                    v.swap(a, b);
                    s = v.join(&b'\n');
                }
            }
            _ => {
                // Replace a number-looking byte with a random digit or sign.
                if !s.is_empty() {
                    let i = rng.below(s.len());
                    s[i] = b"0123456789-+.eE"[rng.below(15)];
                }
            }
        }
    }
    s
}

type Parser = fn(&[u8], &Path) -> Result<(), String>;

/// The case being run: target name and input.
type Case = (String, Vec<u8>);

fn text(bytes: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(bytes).map_err(|e| e.to_string())
}

fn parse_csv(bytes: &[u8], path: &Path) -> Result<(), String> {
    let options = IngestOptions {
        min_channels: 1,
        ..IngestOptions::default()
    };
    read_recording_from(bytes, path, &options)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn parse_model(bytes: &[u8], path: &Path) -> Result<(), String> {
    let (model, _) = enterprise_modal::fe::model_file::parse_model(text(bytes)?, path)
        .map_err(|e| e.to_string())?;
    if model.nodes.len() <= 20_000 {
        enterprise_modal::fe::System::build(&model, &Default::default())
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn parse_job(bytes: &[u8], path: &Path) -> Result<(), String> {
    enterprise_modal::update::parse_job(text(bytes)?, path)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn parse_ride(bytes: &[u8], path: &Path) -> Result<(), String> {
    let t = text(bytes)?;
    let a = RideSequence::from_toml_str(t, path)
        .map(|_| ())
        .map_err(|e| e.to_string());
    let b = RideParameters::from_toml_str(t, path)
        .map(|_| ())
        .map_err(|e| e.to_string());
    a.or(b)
}

fn parse_sensors(bytes: &[u8], path: &Path) -> Result<(), String> {
    SensorLayout::from_toml_str(text(bytes)?, path)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn parse_synth(bytes: &[u8], path: &Path) -> Result<(), String> {
    let t = text(bytes)?;
    let test = if path.extension().is_some_and(|e| e == "json") {
        ImpulseTest::from_sidecar_json_str(t, path)
    } else {
        ImpulseTest::from_toml_str(t, path)
    }
    .map_err(|e| e.to_string())?;
    // Generating is the synth parser's consumer; bounded records only.
    if test.duration_s() * test.sample_rate_hz() * test.sensors().len() as f64 <= 2e5 {
        test.generate().map(|_| ()).map_err(|e| e.to_string())?;
    }
    Ok(())
}

struct Target {
    name: &'static str,
    parser: Parser,
    seeds: Vec<(PathBuf, Vec<u8>)>,
    /// Share of the time budget.
    weight: f64,
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn seeds(paths: &[&str]) -> Vec<(PathBuf, Vec<u8>)> {
    paths
        .iter()
        .map(|p| (repo(p), std::fs::read(repo(p)).unwrap()))
        .collect()
}

fn targets() -> Vec<Target> {
    // A short CSV seed as well as the shipped ones (mutations of a short file reach the
    // header and first-block logic more often).
    let mut csv = seeds(&[
        "measurements/enterprise-synthetic-jump.csv",
        "measurements/enterprise-synthetic-hard.csv",
    ]);
    let short: Vec<u8> = csv[0]
        .1
        .split(|&b| b == b'\n')
        .take(40)
        .collect::<Vec<_>>()
        .join(&b'\n');
    csv.push((repo("measurements/short.csv"), short));
    // A small model (the wheel's first nodes and elements would not be a valid model), so that
    // mutations are cheap to assemble.
    let small_model = enterprise_modal::fe::model_file::model_to_toml(
        &enterprise_modal::fe::enterprise::generate(
            &enterprise_modal::fe::enterprise::EnterpriseConfig {
                booms: 4,
                panels: 1,
                lower_rings: vec![1],
                upper_rings: vec![1],
                lower_bracing_panels: vec![],
                upper_bracing_panels: vec![],
                arm_rest_booms: vec![],
                mesh: 1,
                ..Default::default()
            },
        )
        .unwrap(),
    );
    let mut models = seeds(&["models/enterprise-wheel.toml"]);
    models.push((repo("models/small.toml"), small_model.into_bytes()));
    let jobs = seeds(&[
        "models/update-main-beam.toml",
        "models/update-synthetic.toml",
    ]);
    vec![
        Target {
            name: "csv",
            parser: parse_csv,
            seeds: csv,
            weight: 0.3,
        },
        Target {
            name: "model",
            parser: parse_model,
            seeds: models,
            weight: 0.2,
        },
        Target {
            name: "job",
            parser: parse_job,
            seeds: jobs,
            weight: 0.2,
        },
        Target {
            name: "ride",
            parser: parse_ride,
            seeds: seeds(&[
                "models/ride/paper.toml",
                "models/ride/consistent.toml",
                "models/ride/enterprise.toml",
            ]),
            weight: 0.1,
        },
        Target {
            name: "sensors",
            parser: parse_sensors,
            seeds: seeds(&[
                "measurements/enterprise-sensors.toml",
                "measurements/enterprise-sensors-hard.toml",
            ]),
            weight: 0.1,
        },
        Target {
            name: "synth",
            parser: parse_synth,
            seeds: seeds(&[
                "measurements/enterprise-synthetic-hard.synth.toml",
                "measurements/enterprise-synthetic-jump.synth.json",
            ]),
            weight: 0.1,
        },
    ]
}

fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: u64 = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb * 1024)
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
#[ignore = "bounded fuzz campaign (about 50 s); CI runs the ignored tests"]
fn parsers_survive_mutated_inputs() {
    let budget = env_f64("FUZZ_SECONDS", 48.0);
    let seed = env_f64("FUZZ_SEED", 1.0) as u64;
    let failures_dir = repo("target/fuzz-failures");
    // The watchdog: a case that runs past CASE_LIMIT is a hang; report it and abort.
    let current: Arc<Mutex<Option<Case>>> = Arc::new(Mutex::new(None));
    let started_ms = Arc::new(AtomicU64::new(u64::MAX));
    let epoch = Instant::now();
    {
        let current = Arc::clone(&current);
        let started_ms = Arc::clone(&started_ms);
        let failures_dir = failures_dir.clone();
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(200));
                let s = started_ms.load(Ordering::Relaxed);
                if s != u64::MAX
                    && epoch.elapsed().as_millis() as u64 > s + CASE_LIMIT.as_millis() as u64
                {
                    if let Some((name, input)) = current.lock().unwrap().clone() {
                        let _ = std::fs::create_dir_all(&failures_dir);
                        let p = failures_dir.join(format!("hang-{name}"));
                        let _ = std::fs::write(&p, input);
                        eprintln!(
                            "HANG: a {name} case ran over {CASE_LIMIT:?}; input saved to {}",
                            p.display()
                        );
                    }
                    std::process::abort();
                }
            }
        });
    }
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ seed.wrapping_mul(0x2545_f491_4f6c_dd1d));
    let mut panics = Vec::new();
    let mut report = Vec::new();
    let mut total = 0usize;
    for target in targets() {
        let t0 = Instant::now();
        let limit = Duration::from_secs_f64(budget * target.weight);
        let (mut cases, mut ok, mut slowest) = (0usize, 0usize, Duration::ZERO);
        // The seeds themselves first, then mutations, round robin.
        while cases < target.seeds.len() || t0.elapsed() < limit {
            let (path, seed) = &target.seeds[cases % target.seeds.len()];
            let input = if cases < target.seeds.len() {
                seed.clone()
            } else {
                mutate(seed, &mut rng)
            };
            *current.lock().unwrap() = Some((target.name.to_string(), input.clone()));
            started_ms.store(epoch.elapsed().as_millis() as u64, Ordering::Relaxed);
            let c0 = Instant::now();
            let result = std::panic::catch_unwind(|| (target.parser)(&input, path));
            slowest = slowest.max(c0.elapsed());
            started_ms.store(u64::MAX, Ordering::Relaxed);
            match result {
                Ok(Ok(())) => ok += 1,
                Ok(Err(message)) => {
                    assert!(!message.trim().is_empty(), "an error without a message")
                }
                Err(_) => {
                    std::fs::create_dir_all(&failures_dir).unwrap();
                    let p = failures_dir.join(format!("panic-{}-{}", target.name, panics.len()));
                    std::fs::write(&p, &input).unwrap();
                    panics.push(p.display().to_string());
                }
            }
            cases += 1;
        }
        total += cases;
        report.push(format!(
            "{:<8} {cases:>7} cases ({ok} accepted) in {:>6.1} s, slowest {:.3} s",
            target.name,
            t0.elapsed().as_secs_f64(),
            slowest.as_secs_f64()
        ));
    }
    let _ = std::panic::take_hook();
    let peak = peak_rss_bytes();
    eprintln!("fuzz (seed {seed}): {total} cases");
    for line in &report {
        eprintln!("  {line}");
    }
    if let Some(p) = peak {
        eprintln!(
            "  peak resident memory {:.0} MiB",
            p as f64 / (1 << 20) as f64
        );
        assert!(p < PEAK_LIMIT_BYTES, "peak memory {p} bytes");
    }
    assert!(panics.is_empty(), "panics on inputs saved as {panics:?}");
}
