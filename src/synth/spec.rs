//! Compact command-line specs for `synth`: modes, jumps and the jump force, e.g.
//!
//! - `--modes "1.6:0.02:1:30,2.2:0.015:1:120"`: `FREQ_HZ:DAMPING_RATIO:N:ORIENTATION_DEG`
//!   with an optional `:MODAL_MASS_KG`; `N` is the nodal diameter, or `t` for a torsion mode
//!   (`FREQ_HZ:DAMPING_RATIO:t[:MODAL_MASS_KG]`);
//! - `--jumps "288@5,126@30"`: `BOOM_ANGLE_DEG@TIME_S`, each with the same force;
//! - `--jump-force cmj:75:0.25` (countermovement jump: body mass kg, jump height m) or
//!   `--jump-force half-sine:2000:0.25` (peak force N, duration s).

use super::force::ForceShape;
use super::impulse_test::Jump;
use super::mode::Mode;
use crate::error::{Error, Result};

fn number(flag: &str, entry: &str, field: &str, text: &str) -> Result<f64> {
    text.trim().parse::<f64>().map_err(|_| {
        Error::parameter(
            flag,
            format!(
                "`{entry}`: {field} must be a number, found `{}`",
                text.trim()
            ),
        )
    })
}

/// Parses `--modes`.
pub fn parse_modes(spec: &str) -> Result<Vec<Mode>> {
    const FLAG: &str = "--modes";
    const FORM: &str = "expected FREQ_HZ:DAMPING_RATIO:NODAL_DIAMETER:ORIENTATION_DEG[:MODAL_MASS_KG] \
                        or FREQ_HZ:DAMPING_RATIO:t[:MODAL_MASS_KG] for torsion";
    let mut modes = Vec::new();
    for (i, entry) in spec.split(',').map(str::trim).enumerate() {
        if entry.is_empty() {
            continue;
        }
        let parts: Vec<&str> = entry.split(':').map(str::trim).collect();
        let name = format!("{FLAG} entry {}", i + 1);
        let torsion = parts.get(2).is_some_and(|p| p.eq_ignore_ascii_case("t"));
        let (lo, hi) = if torsion { (3, 4) } else { (4, 5) };
        if parts.len() < lo || parts.len() > hi {
            return Err(Error::parameter(&name, format!("`{entry}`: {FORM}")));
        }
        let f = number(&name, entry, "FREQ_HZ", parts[0])?;
        let zeta = number(&name, entry, "DAMPING_RATIO", parts[1])?;
        let mode = if torsion {
            Mode::torsion(f, zeta)
        } else {
            let n: u32 = parts[2].parse().map_err(|_| {
                Error::parameter(
                    &name,
                    format!(
                        "`{entry}`: NODAL_DIAMETER must be 0, 1, 2, ... or `t`, found `{}`",
                        parts[2]
                    ),
                )
            })?;
            let orientation = number(&name, entry, "ORIENTATION_DEG", parts[3])?;
            Mode::out_of_plane(f, zeta, n, orientation)
        }
        .map_err(|e| Error::parameter(&name, format!("`{entry}`: {e}")))?;
        let mode = match parts.get(lo) {
            Some(m) => mode
                .with_modal_mass_kg(number(&name, entry, "MODAL_MASS_KG", m)?)
                .map_err(|e| Error::parameter(&name, format!("`{entry}`: {e}")))?,
            None => mode,
        };
        modes.push(mode);
    }
    if modes.is_empty() {
        return Err(Error::parameter(FLAG, format!("no modes given; {FORM}")));
    }
    Ok(modes)
}

/// Parses `--jumps`, giving every jump the force `force`.
pub fn parse_jumps(spec: &str, force: &ForceShape) -> Result<Vec<Jump>> {
    const FLAG: &str = "--jumps";
    let mut jumps = Vec::new();
    for (i, entry) in spec.split(',').map(str::trim).enumerate() {
        if entry.is_empty() {
            continue;
        }
        let name = format!("{FLAG} entry {}", i + 1);
        let Some((angle, time)) = entry.split_once('@') else {
            return Err(Error::parameter(
                &name,
                format!("`{entry}`: expected BOOM_ANGLE_DEG@TIME_S, e.g. 288@5"),
            ));
        };
        let angle = number(&name, entry, "BOOM_ANGLE_DEG", angle)?;
        let time = number(&name, entry, "TIME_S", time)?;
        jumps.push(
            Jump::new(angle, time, force.clone())
                .map_err(|e| Error::parameter(&name, format!("`{entry}`: {e}")))?,
        );
    }
    Ok(jumps)
}

/// Parses `--jump-force`.
pub fn parse_force(spec: &str) -> Result<ForceShape> {
    const FLAG: &str = "--jump-force";
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let kind = parts[0].to_ascii_lowercase().replace('_', "-");
    let shape = match (kind.as_str(), parts.len()) {
        ("cmj" | "countermovement-jump", 3) => ForceShape::countermovement_jump(
            number(FLAG, spec, "BODY_MASS_KG", parts[1])?,
            number(FLAG, spec, "JUMP_HEIGHT_M", parts[2])?,
        ),
        ("half-sine", 3) => ForceShape::HalfSine {
            peak_force_n: number(FLAG, spec, "PEAK_FORCE_N", parts[1])?,
            duration_s: number(FLAG, spec, "DURATION_S", parts[2])?,
        },
        _ => {
            return Err(Error::parameter(
                FLAG,
                format!(
                    "`{spec}`: expected cmj:BODY_MASS_KG:JUMP_HEIGHT_M or \
                     half-sine:PEAK_FORCE_N:DURATION_S"
                ),
            ));
        }
    };
    shape
        .validate("force")
        .map_err(|e| Error::parameter(FLAG, format!("`{spec}`: {e}")))?;
    Ok(shape)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::ModeKind;

    #[test]
    fn modes_spec_parses_out_of_plane_torsion_and_masses() {
        let m = parse_modes("1.6:0.02:1:30, 4.35:0.012:2:75:3500,3.1:0.01:t").unwrap();
        assert_eq!(m.len(), 3);
        assert_eq!(m[0].nodal_diameter, 1);
        assert_eq!(m[0].orientation_deg, 30.0);
        assert_eq!(m[1].modal_mass_kg, 3500.0);
        assert_eq!(m[2].kind, ModeKind::Torsion);
    }

    #[test]
    fn bad_mode_specs_say_which_entry_and_what_is_expected() {
        for (spec, needle) in [
            ("1.6:0.02:1", "entry 1"),
            ("1.6:0.02:1:0,2.2:x:1:90", "DAMPING_RATIO"),
            ("1.6:0.02:one:0", "NODAL_DIAMETER"),
            ("1.6:0.9:1:0", "damping_ratio"),
            ("", "no modes"),
        ] {
            let e = parse_modes(spec).unwrap_err();
            assert!(e.to_string().contains(needle), "{spec}: {e}");
            assert!(e.to_string().contains("--modes"), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
    }

    #[test]
    fn jumps_and_force_specs() {
        let f = parse_force("half-sine:2000:0.25").unwrap();
        let j = parse_jumps("54@5, 198@30.5", &f).unwrap();
        assert_eq!(j.len(), 2);
        assert_eq!(j[1].boom_angle_deg, 198.0);
        assert_eq!(j[1].time_s, 30.5);
        assert_eq!(j[1].force, f);
        assert!(parse_force("cmj:75:0.25").is_ok());
        assert!(
            parse_force("cmj:-75:0.25")
                .unwrap_err()
                .to_string()
                .contains("body_mass_kg")
        );
        assert!(
            parse_force("square:1:2")
                .unwrap_err()
                .to_string()
                .contains("--jump-force")
        );
        let e = parse_jumps("54", &f).unwrap_err().to_string();
        assert!(
            e.contains("--jumps") && e.contains("BOOM_ANGLE_DEG@TIME_S"),
            "{e}"
        );
        assert!(
            parse_jumps("54@-1", &f)
                .unwrap_err()
                .to_string()
                .contains("time_s")
        );
    }
}
