//! Compact one-line specs of `synth`'s modes, jumps and jump force (the options `modes`,
//! `jumps` and `jump_force`), e.g.
//!
//! - modes `1.6:0.02:1:30,2.2:0.015:1:120`: `FREQ_HZ:DAMPING_RATIO:N:ORIENTATION_DEG` with an
//!   optional `:MODAL_MASS_KG`; `N` is the nodal diameter, or `t` for a torsion mode
//!   (`FREQ_HZ:DAMPING_RATIO:t[:MODAL_MASS_KG]`);
//! - jumps `288@5,126@30`: `BOOM_ANGLE_DEG@TIME_S`, each with the same force;
//! - jump force `cmj:75:0.25` (countermovement jump: body mass kg, jump height m) or
//!   `half-sine:2000:0.25` (peak force N, duration s).
//!
//! Errors name the option (`modes`) and the entry; a value that the entry's type refuses
//! keeps that error as its source.

use super::force::ForceShape;
use super::impulse_test::Jump;
use super::mode::Mode;
use crate::error::{Error, Result};

/// The option the modes spec sets.
const MODES: &str = "modes";
/// The option the jumps spec sets.
const JUMPS: &str = "jumps";
/// The option the jump-force spec sets.
const JUMP_FORCE: &str = "jump_force";

/// Where in a spec: the `option`'s entry `index` (1-based, `None`: the spec has one entry),
/// whose text is `entry`.
#[derive(Clone, Copy)]
struct Entry<'a> {
    option: &'static str,
    index: Option<usize>,
    entry: &'a str,
}

impl Entry<'_> {
    /// `problem` with this entry: an invalid `option`.
    fn error(&self, problem: impl std::fmt::Display) -> Error {
        Error::parameter(self.option, format!("{}: {problem}", self.describe()))
    }

    /// An error of the value the entry gives, seen through the entry.
    fn refused(&self, e: Error) -> Error {
        e.context(format!("`{}` {}", self.option, self.describe()))
    }

    fn describe(&self) -> String {
        match self.index {
            Some(i) => format!("entry {i}, `{}`", self.entry),
            None => format!("`{}`", self.entry),
        }
    }

    /// The number `text` of the entry's field `field`.
    fn number(&self, field: &str, text: &str) -> Result<f64> {
        text.trim()
            .parse::<f64>()
            .map_err(|_| self.error(format!("{field} must be a number, found `{}`", text.trim())))
    }
}

/// Parses the `modes` spec.
pub fn parse_modes(spec: &str) -> Result<Vec<Mode>> {
    const FORM: &str = "expected FREQ_HZ:DAMPING_RATIO:NODAL_DIAMETER:ORIENTATION_DEG[:MODAL_MASS_KG] \
                        or FREQ_HZ:DAMPING_RATIO:t[:MODAL_MASS_KG] for torsion";
    let mut modes = Vec::new();
    for (i, entry) in spec.split(',').map(str::trim).enumerate() {
        if entry.is_empty() {
            continue;
        }
        let at = Entry {
            option: MODES,
            index: Some(i + 1),
            entry,
        };
        let parts: Vec<&str> = entry.split(':').map(str::trim).collect();
        let torsion = parts.get(2).is_some_and(|p| p.eq_ignore_ascii_case("t"));
        let (lo, hi) = if torsion { (3, 4) } else { (4, 5) };
        if parts.len() < lo || parts.len() > hi {
            return Err(at.error(FORM));
        }
        let f = at.number("FREQ_HZ", parts[0])?;
        let zeta = at.number("DAMPING_RATIO", parts[1])?;
        let mode = if torsion {
            Mode::torsion(f, zeta)
        } else {
            let n: u32 = parts[2].parse().map_err(|_| {
                at.error(format!(
                    "NODAL_DIAMETER must be 0, 1, 2, ... or `t`, found `{}`",
                    parts[2]
                ))
            })?;
            let orientation = at.number("ORIENTATION_DEG", parts[3])?;
            Mode::out_of_plane(f, zeta, n, orientation)
        }
        .map_err(|e| at.refused(e))?;
        let mode = match parts.get(lo) {
            Some(m) => mode
                .with_modal_mass_kg(at.number("MODAL_MASS_KG", m)?)
                .map_err(|e| at.refused(e))?,
            None => mode,
        };
        modes.push(mode);
    }
    if modes.is_empty() {
        return Err(Error::parameter(MODES, format!("no modes given; {FORM}")));
    }
    Ok(modes)
}

/// Parses the `jumps` spec, giving every jump the force `force`.
pub fn parse_jumps(spec: &str, force: &ForceShape) -> Result<Vec<Jump>> {
    let mut jumps = Vec::new();
    for (i, entry) in spec.split(',').map(str::trim).enumerate() {
        if entry.is_empty() {
            continue;
        }
        let at = Entry {
            option: JUMPS,
            index: Some(i + 1),
            entry,
        };
        let Some((angle, time)) = entry.split_once('@') else {
            return Err(at.error("expected BOOM_ANGLE_DEG@TIME_S, e.g. 288@5"));
        };
        let angle = at.number("BOOM_ANGLE_DEG", angle)?;
        let time = at.number("TIME_S", time)?;
        jumps.push(Jump::new(angle, time, force.clone()).map_err(|e| at.refused(e))?);
    }
    Ok(jumps)
}

/// Parses the `jump_force` spec.
pub fn parse_force(spec: &str) -> Result<ForceShape> {
    let at = Entry {
        option: JUMP_FORCE,
        index: None,
        entry: spec,
    };
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let kind = parts[0].to_ascii_lowercase().replace('_', "-");
    let shape = match (kind.as_str(), parts.len()) {
        ("cmj" | "countermovement-jump", 3) => ForceShape::countermovement_jump(
            at.number("BODY_MASS_KG", parts[1])?,
            at.number("JUMP_HEIGHT_M", parts[2])?,
        ),
        ("half-sine", 3) => ForceShape::HalfSine {
            peak_force_n: at.number("PEAK_FORCE_N", parts[1])?,
            duration_s: at.number("DURATION_S", parts[2])?,
        },
        _ => {
            return Err(at.error(
                "expected cmj:BODY_MASS_KG:JUMP_HEIGHT_M or half-sine:PEAK_FORCE_N:DURATION_S",
            ));
        }
    };
    shape.validate("force").map_err(|e| at.refused(e))?;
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
            assert!(e.to_string().contains("`modes`"), "{e}");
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
                .contains("invalid parameter `jump_force`")
        );
        let e = parse_jumps("54", &f).unwrap_err().to_string();
        assert!(
            e.contains("invalid parameter `jumps`") && e.contains("BOOM_ANGLE_DEG@TIME_S"),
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
