//! Release benchmark of the synthetic impulse-test generator: `cargo bench --bench synth`.
//!
//! Times the default Enterprise test (4 channels x 7680 samples, 4 modes, one
//! countermovement jump) and its CSV formatting, and a long record (10 min x 16 channels at
//! 1024 Hz, 9.8 million values). Prints the median of repeated runs.

use std::hint::black_box;
use std::time::Instant;

use enterprise_modal::ingest::sensors::SensorDirection;
use enterprise_modal::synth::csv::recording_to_csv;
use enterprise_modal::synth::{ImpulseTest, SynthSensor};

fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[runs / 2]
}

fn main() {
    let test = ImpulseTest::enterprise();
    let gen_ms = median_ms(51, || {
        black_box(test.generate().unwrap());
    });
    let rec = test.generate().unwrap();
    let csv_ms = median_ms(21, || {
        black_box(recording_to_csv(&rec));
    });
    let values = (rec.len() * rec.channels.len()) as f64;
    println!(
        "enterprise default (4 ch x {} samples): generate {gen_ms:.2} ms ({:.1} M values/s), \
         CSV text {csv_ms:.2} ms ({:.1} M values/s)",
        rec.len(),
        values / gen_ms / 1e3,
        values / csv_ms / 1e3
    );

    let sensors: Vec<SynthSensor> = (0..16)
        .map(|i| {
            SynthSensor::new(
                format!("c{i}"),
                22.5 * f64::from(i),
                SensorDirection::Normal,
            )
        })
        .collect();
    let long = ImpulseTest::enterprise()
        .with_sensors(sensors)
        .and_then(|t| t.with_sample_rate_hz(1024.0))
        .and_then(|t| t.with_duration_s(600.0))
        .expect("valid long test");
    let long_ms = median_ms(3, || {
        black_box(long.generate().unwrap());
    });
    let long_values = 16.0 * 1024.0 * 600.0;
    println!(
        "10 min x 16 ch x 1024 Hz: generate {long_ms:.0} ms ({:.1} M values/s)",
        long_values / long_ms / 1e3
    );
}
