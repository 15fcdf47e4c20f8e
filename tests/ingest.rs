//! Integration tests of CSV ingest through the public API: files on disk, the streaming and
//! whole-file readers, and a round trip through the crate's own CSV writer. Every fixture is
//! generated here; none depends on files outside the repository.

use std::path::Path;

use enterprise_modal::ingest::{
    CsvStream, IngestOptions, STANDARD_GRAVITY_M_S2, Unit, parse_recording, read_recording,
};
use enterprise_modal::report::output::CsvTable;

/// Synthetic multi-channel vibration: channel `k` is `sin(2 pi (1.37 + k) t) + 0.1 k`. The
/// frequencies are incommensurate with the sample rates used, as in measured data (an exactly
/// periodic sine hits the very same peak value every period, which the clipping check
/// rightly flags).
fn synthetic(k: usize, t: f64) -> f64 {
    (std::f64::consts::TAU * (1.37 + k as f64) * t).sin() + 0.1 * k as f64
}

#[test]
fn round_trip_through_csv_table() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.csv");
    let rate_hz = 128.0;
    let mut table = CsvTable::new(["time_s", "s1 (m/s2)", "s2 [g]", "s3", "F (N)"]);
    let rows = 1000;
    for i in 0..rows {
        let t = i as f64 / rate_hz;
        table
            .push_row((0..4).fold(vec![t], |mut row, k| {
                row.push(synthetic(k, t));
                row
            }))
            .unwrap();
    }
    table.write(&path).unwrap();

    let r = read_recording(&path, &IngestOptions::default()).unwrap();
    assert_eq!(r.source, path);
    assert_eq!(r.channel_names(), ["s1", "s2", "s3", "F"]);
    assert_eq!(
        r.channels
            .iter()
            .map(|c| c.unit.clone())
            .collect::<Vec<_>>(),
        [
            Unit::MetersPerSecond2,
            Unit::MetersPerSecond2,
            Unit::Unknown,
            Unit::Newton
        ]
    );
    assert_eq!(r.len(), rows);
    assert!(
        (r.sample_rate_hz - rate_hz).abs() < 1e-9,
        "{}",
        r.sample_rate_hz
    );
    for i in 0..rows {
        let t = i as f64 / rate_hz;
        // CsvTable writes shortest round-trip decimals: values come back bit for bit (g
        // channels scaled by standard gravity).
        assert_eq!(r.channels[0].samples[i], synthetic(0, t));
        assert_eq!(
            r.channels[1].samples[i],
            synthetic(1, t) * STANDARD_GRAVITY_M_S2
        );
        assert_eq!(r.channels[3].samples[i], synthetic(3, t));
    }
    assert!(r.timing.from_time_column && r.timing.jitter_max_s < 1e-12);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);

    // --units g converts the unit-less and m/s2 channels; force stays in N.
    let options = IngestOptions {
        units_override: Some(Unit::g()),
        ..IngestOptions::default()
    };
    let g = read_recording(&path, &options).unwrap();
    assert_eq!(
        g.channels[2].samples[7],
        synthetic(2, 7.0 / rate_hz) * STANDARD_GRAVITY_M_S2
    );
    assert_eq!(g.channels[3].samples[7], synthetic(3, 7.0 / rate_hz));
    assert!(
        g.warnings.iter().any(|w| w.contains("s1 (m/s2)")),
        "{:?}",
        g.warnings
    );
}

#[test]
fn messy_european_export_from_disk() {
    // BOM, Excel `sep=` line, semicolons, decimal commas, quoted header, CRLF, trailing
    // delimiter, time in ms, blank lines at the end.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("messung.csv");
    let mut text =
        String::from("\u{feff}sep=;\r\n\"Zeit (ms)\";\"Boom 1 [g]\";\"Boom 2 [g]\";\r\n");
    for i in 0..256 {
        let t_ms = i as f64 * 1000.0 / 128.0;
        text.push_str(&format!(
            "{};{};{};\r\n",
            format!("{t_ms:.4}").replace('.', ","),
            format!("{:.6}", 0.01 * synthetic(0, t_ms / 1e3)).replace('.', ","),
            format!("{:.6}", 0.02 * synthetic(1, t_ms / 1e3)).replace('.', ","),
        ));
    }
    text.push_str("\r\n\r\n");
    std::fs::write(&path, &text).unwrap();
    let r = read_recording(&path, &IngestOptions::default()).unwrap();
    assert_eq!(r.channel_names(), ["Boom 1", "Boom 2"]);
    assert!((r.sample_rate_hz - 128.0).abs() < 1e-6);
    let expected = 0.02 * synthetic(1, 10.0 / 128.0) * STANDARD_GRAVITY_M_S2;
    assert!((r.channels[1].samples[10] - expected).abs() < 1e-6 * STANDARD_GRAVITY_M_S2);
}

#[test]
fn errors_give_exit_code_two_and_name_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "time,s1,s2\r\n0,1,2\r\n\r\n0.01,1,n/a\r\n").unwrap();
    let e = read_recording(&path, &IngestOptions::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}, line 4, column 3 (s2):", path.display()))
            && msg.contains("\"n/a\""),
        "{msg}"
    );
}

/// A phone-style recording like the public slab test: header with units in parentheses,
/// a trailing comma on every data row, time stamps jittered by `jitter` of a step.
fn phone_text(rows: usize, jitter: f64) -> String {
    let rate_hz = 425.0;
    let mut text = String::from("Time (s),X-Axis (m/s2),Y- Axis (m/s2),Z-Axis (m/s2)\n");
    for i in 0..rows {
        let wobble = jitter * (((i * 7919) % 101) as f64 / 50.0 - 1.0);
        let t = (i as f64 + wobble) / rate_hz;
        text.push_str(&format!(
            "{t:.9},{},{},{},\n",
            0.01 * synthetic(0, t),
            0.01 * synthetic(1, t),
            synthetic(2, t)
        ));
    }
    text
}

#[test]
fn phone_recording_with_slight_jitter_is_accepted_and_strong_jitter_needs_resample() {
    let source = Path::new("phone.csv");
    let r = parse_recording(&phone_text(5000, 0.001), source, &IngestOptions::default()).unwrap();
    assert_eq!(r.channel_names(), ["X-Axis", "Y- Axis", "Z-Axis"]);
    assert!(
        (r.sample_rate_hz - 425.0).abs() < 0.01,
        "{}",
        r.sample_rate_hz
    );
    assert!(r.timing.relative_jitter_max() < 0.0025);

    let e = parse_recording(&phone_text(5000, 0.05), source, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("phone.csv, line ") && e.contains("column 1 (Time (s)): irregular sampling"),
        "{e}"
    );
    assert!(
        e.contains("or resample it (`resample` interpolates all channels"),
        "{e}"
    );

    let options = IngestOptions {
        resample: true,
        ..IngestOptions::default()
    };
    let r = parse_recording(&phone_text(5000, 0.05), source, &options).unwrap();
    assert!(r.timing.resampled && r.timing.irregular_steps > 0);
    // Interpolated values follow the underlying signal to within the linear-interpolation
    // error of a 3.37 Hz sine at 425 Hz over steps up to 1.1 nominal: (2 pi 3.37 1.1 / 425)^2 / 8
    // = 3.8e-4.
    let h = 1.0 / r.sample_rate_hz;
    for (i, v) in r.channels[2].samples.iter().enumerate() {
        let t = r.start_time_s + i as f64 * h;
        assert!((v - synthetic(2, t)).abs() < 3.8e-4, "{i}: {v}");
    }
}

#[test]
fn streaming_a_file_gives_the_same_samples_as_reading_it_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.csv");
    std::fs::write(&path, phone_text(20_000, 0.001)).unwrap();
    let whole = read_recording(&path, &IngestOptions::default()).unwrap();
    let mut stream = CsvStream::open(&path, &IngestOptions::default()).unwrap();
    assert_eq!(stream.channel_names(), whole.channel_names());
    let mut z = Vec::new();
    while let Some(block) = stream.next_block(1500).unwrap() {
        z.extend_from_slice(&block.channels[2]);
    }
    assert_eq!(z, whole.channels[2].samples);
    let summary = stream.finish().unwrap();
    assert_eq!(summary.sample_rate_hz, whole.sample_rate_hz);
    assert_eq!(summary.warnings, whole.warnings);
}

#[test]
fn file_without_time_column_needs_a_sample_rate() {
    let text = "s1;s2\n1,5;2\n2;1\n3;3,25\n";
    let e = parse_recording(text, Path::new("r.csv"), &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("r.csv, line 1:") && e.contains("`sample_rate_hz = HZ`"),
        "{e}"
    );
    let options = IngestOptions {
        sample_rate_hz: Some(12.0),
        min_channels: 2,
        ..IngestOptions::default()
    };
    let r = parse_recording(text, Path::new("r.csv"), &options).unwrap();
    assert_eq!(r.channels[1].samples, [2.0, 1.0, 3.25]);
    assert_eq!(r.sample_rate_hz, 12.0);
}
