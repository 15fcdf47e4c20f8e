//! Streaming identification (two passes, bounded memory) against the in-memory analysis.

use std::io::Read;
use std::path::Path;

use enterprise_modal::identify::streaming::BUFFER_SAMPLES;
use enterprise_modal::identify::{
    IdentifyOptions, IdentifyResult, identify, identify_file_streaming, identify_stream,
};
use enterprise_modal::ingest::sensors::SensorLayout;
use enterprise_modal::ingest::stream::CsvStream;
use enterprise_modal::ingest::{IngestOptions, read_recording};

fn shipped(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("measurements")
        .join(name)
}

fn nodal(r: &IdentifyResult) -> Vec<Option<usize>> {
    r.modes
        .iter()
        .map(|m| m.nodal.as_ref().and_then(|n| n.nodal_diameter))
        .collect()
}

#[test]
fn streaming_matches_in_memory_on_the_shipped_examples() {
    for (csv, sensors) in [
        ("enterprise-synthetic-jump.csv", "enterprise-sensors.toml"),
        (
            "enterprise-synthetic-hard.csv",
            "enterprise-sensors-hard.toml",
        ),
    ] {
        let path = shipped(csv);
        let layout = SensorLayout::read(&shipped(sensors)).unwrap();
        let ingest = IngestOptions {
            min_channels: 2,
            ..IngestOptions::default()
        };
        let options = IdentifyOptions::new();
        let memory = identify(
            &read_recording(&path, &ingest).unwrap(),
            Some(&layout),
            &options,
        )
        .unwrap();
        let streamed = identify_file_streaming(&path, &ingest, Some(&layout), &options).unwrap();
        let info = streamed.streaming.as_ref().unwrap();
        assert!(
            info.buffer.whole_record && info.buffer.decimation == 1,
            "{info:?}"
        );
        assert_eq!(memory.streaming, None);
        assert_eq!(streamed.excitation, memory.excitation);
        assert_eq!(streamed.spectra.options, memory.spectra.options);
        assert_eq!(streamed.modes.len(), memory.modes.len(), "{csv}");
        assert_eq!(nodal(&streamed), nodal(&memory), "{csv}");
        let (mut worst_fdd, mut worst_ssi) = (0.0f64, 0.0f64);
        for (s, m) in streamed.modes.iter().zip(&memory.modes) {
            let (sf, mf) = (s.fdd.as_ref().unwrap(), m.fdd.as_ref().unwrap());
            let df = (sf.frequency_hz / mf.frequency_hz - 1.0).abs();
            assert!(
                df < 5e-4,
                "{csv}: FDD {} vs {}",
                sf.frequency_hz,
                mf.frequency_hz
            );
            let (ss, ms) = (s.ssi.as_ref().unwrap(), m.ssi.as_ref().unwrap());
            let ds = (ss.cluster.frequency_hz / ms.cluster.frequency_hz - 1.0).abs();
            assert!(
                ds < 5e-4,
                "{csv}: SSI {} vs {}",
                ss.cluster.frequency_hz,
                ms.cluster.frequency_hz
            );
            worst_fdd = worst_fdd.max(df);
            worst_ssi = worst_ssi.max(ds);
            for (a, b) in s.shape.iter().zip(&m.shape) {
                assert_eq!(a.relation, b.relation, "{csv}");
            }
        }
        eprintln!("{csv}: streamed vs in memory: FDD {worst_fdd:.2e}, SSI {worst_ssi:.2e}");
    }
}

/// A CSV generated on the fly: `channels` responses of four decaying modes started by one
/// impulse at `onset_s`, plus deterministic noise. Never written to disk.
struct GeneratedCsv {
    channels: usize,
    fs: f64,
    rows: usize,
    onset_s: f64,
    row: usize,
    pending: Vec<u8>,
    pos: usize,
    noise: u64,
}

impl GeneratedCsv {
    const MODES: [(f64, f64, usize); 4] = [
        (1.6, 0.02, 1),
        (2.2, 0.015, 0),
        (4.0, 0.01, 2),
        (4.35, 0.012, 2),
    ];

    fn new(channels: usize, fs: f64, seconds: f64, onset_s: f64) -> Self {
        let mut header = "time (s)".to_string();
        for c in 0..channels {
            header.push_str(&format!(",s{} (m/s2)", c + 1));
        }
        header.push('\n');
        Self {
            channels,
            fs,
            rows: (seconds * fs) as usize,
            onset_s,
            row: 0,
            pending: header.into_bytes(),
            pos: 0,
            noise: 0x9E37_79B9_7F4A_7C15,
        }
    }

    fn next_row(&mut self) {
        let t = self.row as f64 / self.fs;
        let mut line = format!("{t}");
        let tau = t - self.onset_s;
        for c in 0..self.channels {
            let angle = 2.0 * std::f64::consts::PI * c as f64 / self.channels as f64;
            let mut v = 0.0;
            if tau >= 0.0 {
                for (f, z, n) in Self::MODES {
                    let w = 2.0 * std::f64::consts::PI * f;
                    v += (n as f64 * angle).cos() * (-z * w * tau).exp() * (w * tau).sin();
                }
            }
            self.noise ^= self.noise << 13;
            self.noise ^= self.noise >> 7;
            self.noise ^= self.noise << 17;
            v += 1e-3 * ((self.noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            line.push_str(&format!(",{v:.6e}"));
        }
        line.push('\n');
        self.pending = line.into_bytes();
        self.pos = 0;
        self.row += 1;
    }
}

impl Read for GeneratedCsv {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut written = 0;
        while written < buf.len() {
            if self.pos == self.pending.len() {
                if self.row == self.rows {
                    break;
                }
                self.next_row();
            }
            let k = (self.pending.len() - self.pos).min(buf.len() - written);
            buf[written..written + k].copy_from_slice(&self.pending[self.pos..self.pos + k]);
            self.pos += k;
            written += k;
        }
        Ok(written)
    }
}

#[test]
#[ignore = "heavy: run with --release -- --ignored"]
fn a_long_record_streams_with_the_shape_buffer_capped_around_the_event() {
    // 16 channels, 64 Hz, 1 h: 3.7 million values, far more than the buffer holds even at
    // the SSI rate (32 Hz here: 1024 s cap).
    let (channels, fs, seconds, onset) = (16, 64.0, 3600.0, 2500.0);
    let ingest = IngestOptions {
        min_channels: 2,
        ..IngestOptions::default()
    };
    let source = Path::new("generated-long.csv");
    let rows = (seconds * fs) as usize;
    let r = identify_stream(
        || {
            CsvStream::from_reader(
                GeneratedCsv::new(channels, fs, seconds, onset),
                source,
                &ingest,
            )
        },
        rows,
        None,
        &IdentifyOptions::new(),
    )
    .unwrap();
    let info = r.streaming.as_ref().unwrap();
    let b = &info.buffer;
    assert_eq!(info.rows, rows);
    assert!(!b.whole_record, "{b:?}");
    assert_eq!(b.channels, channels);
    assert!(
        b.samples_per_channel * b.channels <= BUFFER_SAMPLES,
        "{b:?}"
    );
    assert_eq!(b.samples_per_channel, r.signals.samples[0].len());
    assert!(b.decimation > 1, "{b:?}");
    // The window holds the event, one eighth of the cap before it.
    assert!(
        b.start_s < onset && b.start_s + b.duration_s > onset + 60.0,
        "{b:?}"
    );
    assert!((b.strongest_event_s - onset).abs() < 5.0, "{b:?}");
    assert!(
        r.warnings.iter().any(|w| w.contains("capped")),
        "{:?}",
        r.warnings
    );
    // The correlation accumulator keeps only lag products, not the record (3.7 million
    // values, 29 MB): the sums of the 12 blocks the SSI covariance is estimated from (16
    // channels, up to 2 x 15 lags: 0.74 MB) and the work buffers of one pushed block of rows.
    assert!(info.correlation_buffer_bytes < 2 << 20, "{info:?}");
    // And the modes come back.
    for (f, _, _) in GeneratedCsv::MODES {
        let m = r
            .modes
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .unwrap();
        assert!(
            (m.frequency_hz / f - 1.0).abs() < 0.005,
            "{f}: {}",
            m.frequency_hz
        );
    }
}
