//! Beam cross-sections: geometric properties from dimensions.
//!
//! Local axes follow the beam element: the section lies in the local y-z plane; a section's
//! "width" runs along local y and its "height" along local z, so `iy` (bending about local y,
//! deflection along z) uses the height cubed. All sections here are doubly symmetric, so the
//! shear centre is the centroid and the polar moment is `Ip = Iy + Iz`.
//!
//! Torsion constants:
//! - closed thin-walled tubes (rectangular hollow): Bredt-Batho, `J = 4 Am^2 t / pm` with the
//!   area `Am` and perimeter `pm` enclosed by the wall mid-line (Roark, table 10.7 case 16);
//! - solid and flat rectangles: Saint-Venant's series (Timoshenko & Goodier, Theory of
//!   Elasticity, sec. 109), `J = a b^3 / 3 (1 - 192 b / (pi^5 a) sum tanh(n pi a / 2b) / n^5)`
//!   over odd n, with `a >= b`;
//! - round bars and tubes: the exact `J = Ip`.
//!
//! Shear areas (used by the Timoshenko option only): 5/6 A for solid rectangles, 9/10 A for
//! solid circles, A/2 for thin circular tubes, and for rectangular tubes the area of the walls
//! parallel to the shear force, `A b / (b + h)` along y and `A h / (b + h)` along z. These are
//! the conventional engineering values; for members as slender as the Enterprise's the shear
//! correction changes frequencies by well under 0.1 %.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A cross-section shape with its dimensions in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum SectionShape {
    /// Rectangular hollow section (RHS) b x h x t.
    RectangularHollow {
        /// Outside width b along local y, m.
        width_m: f64,
        /// Outside height h along local z, m.
        height_m: f64,
        /// Wall thickness t, m.
        thickness_m: f64,
    },
    /// Solid rectangle b x t (flat bar); width along local y, thickness along local z.
    FlatBar {
        /// Width b along local y, m.
        width_m: f64,
        /// Thickness t along local z, m.
        thickness_m: f64,
    },
    /// Solid round bar of diameter d.
    SolidRound {
        /// Diameter d, m.
        diameter_m: f64,
    },
    /// Circular hollow section d x t.
    HollowRound {
        /// Outside diameter d, m.
        diameter_m: f64,
        /// Wall thickness t, m.
        thickness_m: f64,
    },
    /// Properties given directly.
    General {
        /// Area A, m^2.
        area_m2: f64,
        /// Second moment about local y, m^4.
        iy_m4: f64,
        /// Second moment about local z, m^4.
        iz_m4: f64,
        /// Saint-Venant torsion constant J, m^4.
        torsion_constant_m4: f64,
        /// Polar moment Ip about the centroid, m^4 (default Iy + Iz).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        polar_moment_m4: Option<f64>,
        /// Shear area along local y, m^2 (default: no shear deformation).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shear_area_y_m2: Option<f64>,
        /// Shear area along local z, m^2 (default: no shear deformation).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shear_area_z_m2: Option<f64>,
    },
}

/// A named cross-section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Name other items use to refer to it.
    pub name: String,
    /// Shape and dimensions.
    #[serde(flatten)]
    pub shape: SectionShape,
}

/// Geometric properties of a cross-section (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionProperties {
    /// Area A, m^2.
    pub area_m2: f64,
    /// Second moment of area about local y (resists bending in the x-z plane), m^4.
    pub iy_m4: f64,
    /// Second moment of area about local z (resists bending in the x-y plane), m^4.
    pub iz_m4: f64,
    /// Saint-Venant torsion constant J (stiffness G J), m^4.
    pub torsion_constant_m4: f64,
    /// Polar second moment Ip about the centroid (torsional inertia rho Ip), m^4.
    pub polar_moment_m4: f64,
    /// Shear area along local y, m^2; `None` means rigid in shear.
    pub shear_area_y_m2: Option<f64>,
    /// Shear area along local z, m^2; `None` means rigid in shear.
    pub shear_area_z_m2: Option<f64>,
}

fn positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::parameter(
            name,
            format!("must be finite and > 0, got {value}"),
        ))
    }
}

/// Saint-Venant torsion constant of a solid rectangle with sides `a` and `b` (any order).
pub fn rectangle_torsion_constant(a: f64, b: f64) -> f64 {
    let (a, b) = if a >= b { (a, b) } else { (b, a) };
    let mut sum = 0.0;
    // The terms fall off as n^-5; 50 odd terms are far below f64 resolution.
    for k in 0..50 {
        let n = (2 * k + 1) as f64;
        sum += (n * std::f64::consts::PI * a / (2.0 * b)).tanh() / n.powi(5);
    }
    a * b.powi(3) / 3.0 * (1.0 - 192.0 * b / (std::f64::consts::PI.powi(5) * a) * sum)
}

impl SectionShape {
    /// Computes the properties, checking the dimensions (the error names the field).
    pub fn properties(&self) -> Result<SectionProperties> {
        match *self {
            Self::RectangularHollow {
                width_m,
                height_m,
                thickness_m,
            } => rectangular_hollow(width_m, height_m, thickness_m),
            Self::FlatBar {
                width_m,
                thickness_m,
            } => flat_bar(width_m, thickness_m),
            Self::SolidRound { diameter_m } => solid_round(diameter_m),
            Self::HollowRound {
                diameter_m,
                thickness_m,
            } => hollow_round(diameter_m, thickness_m),
            Self::General {
                area_m2,
                iy_m4,
                iz_m4,
                torsion_constant_m4,
                polar_moment_m4,
                shear_area_y_m2,
                shear_area_z_m2,
            } => {
                let area = positive("area_m2", area_m2)?;
                let iy = positive("iy_m4", iy_m4)?;
                let iz = positive("iz_m4", iz_m4)?;
                let j = positive("torsion_constant_m4", torsion_constant_m4)?;
                let ip = match polar_moment_m4 {
                    Some(v) => positive("polar_moment_m4", v)?,
                    None => iy + iz,
                };
                let sy = shear_area_y_m2
                    .map(|v| positive("shear_area_y_m2", v))
                    .transpose()?;
                let sz = shear_area_z_m2
                    .map(|v| positive("shear_area_z_m2", v))
                    .transpose()?;
                Ok(SectionProperties {
                    area_m2: area,
                    iy_m4: iy,
                    iz_m4: iz,
                    torsion_constant_m4: j,
                    polar_moment_m4: ip,
                    shear_area_y_m2: sy,
                    shear_area_z_m2: sz,
                })
            }
        }
    }

    /// A short human label such as `RHS 50x30x2.9` (dimensions in mm).
    pub fn label(&self) -> String {
        let mm = |v: f64| {
            let x = v * 1000.0;
            if (x - x.round()).abs() < 1e-9 {
                format!("{}", x.round())
            } else {
                format!("{}", (x * 1000.0).round() / 1000.0)
            }
        };
        match *self {
            Self::RectangularHollow {
                width_m,
                height_m,
                thickness_m,
            } => format!("RHS {}x{}x{}", mm(height_m), mm(width_m), mm(thickness_m)),
            Self::FlatBar {
                width_m,
                thickness_m,
            } => format!("flat {}x{}", mm(width_m), mm(thickness_m)),
            Self::SolidRound { diameter_m } => format!("round {}", mm(diameter_m)),
            Self::HollowRound {
                diameter_m,
                thickness_m,
            } => format!("CHS {}x{}", mm(diameter_m), mm(thickness_m)),
            Self::General { .. } => "general".to_string(),
        }
    }
}

impl Section {
    /// Properties of this section; errors name the section.
    pub fn properties(&self) -> Result<SectionProperties> {
        self.shape.properties().map_err(|e| match e {
            Error::InvalidParameter { name, message } => {
                Error::parameter(format!("sections.{}.{name}", self.name), message)
            }
            other => other,
        })
    }
}

/// Thin-walled rectangular hollow section `width_m` x `height_m` x `thickness_m`: Bredt's
/// torsion constant on the wall's mid-line, shear areas by the webs' share of the area.
fn rectangular_hollow(width_m: f64, height_m: f64, thickness_m: f64) -> Result<SectionProperties> {
    let b = positive("width_m", width_m)?;
    let h = positive("height_m", height_m)?;
    let t = positive("thickness_m", thickness_m)?;
    if 2.0 * t >= b.min(h) {
        return Err(Error::parameter(
            "thickness_m",
            format!("must be less than half the smaller side ({b} x {h}), got {t}"),
        ));
    }
    let (bi, hi) = (b - 2.0 * t, h - 2.0 * t);
    let area = b * h - bi * hi;
    let iy = (b * h.powi(3) - bi * hi.powi(3)) / 12.0;
    let iz = (h * b.powi(3) - hi * bi.powi(3)) / 12.0;
    let (bm, hm) = (b - t, h - t);
    let j = 4.0 * (bm * hm).powi(2) * t / (2.0 * (bm + hm));
    Ok(SectionProperties {
        area_m2: area,
        iy_m4: iy,
        iz_m4: iz,
        torsion_constant_m4: j,
        polar_moment_m4: iy + iz,
        shear_area_y_m2: Some(area * b / (b + h)),
        shear_area_z_m2: Some(area * h / (b + h)),
    })
}

/// Solid rectangle `width_m` x `thickness_m` (a flat bar): shear coefficient 5/6.
fn flat_bar(width_m: f64, thickness_m: f64) -> Result<SectionProperties> {
    let b = positive("width_m", width_m)?;
    let t = positive("thickness_m", thickness_m)?;
    let area = b * t;
    let iy = b * t.powi(3) / 12.0;
    let iz = t * b.powi(3) / 12.0;
    Ok(SectionProperties {
        area_m2: area,
        iy_m4: iy,
        iz_m4: iz,
        torsion_constant_m4: rectangle_torsion_constant(b, t),
        polar_moment_m4: iy + iz,
        shear_area_y_m2: Some(area * 5.0 / 6.0),
        shear_area_z_m2: Some(area * 5.0 / 6.0),
    })
}

/// Solid circle of diameter `diameter_m`: shear coefficient 0.9.
fn solid_round(diameter_m: f64) -> Result<SectionProperties> {
    use std::f64::consts::PI;
    let d = positive("diameter_m", diameter_m)?;
    let area = PI * d * d / 4.0;
    let i = PI * d.powi(4) / 64.0;
    Ok(round(area, i, 0.9))
}

/// Circular tube of outer diameter `diameter_m` and wall `thickness_m`: shear coefficient 0.5.
fn hollow_round(diameter_m: f64, thickness_m: f64) -> Result<SectionProperties> {
    use std::f64::consts::PI;
    let d = positive("diameter_m", diameter_m)?;
    let t = positive("thickness_m", thickness_m)?;
    if 2.0 * t > d {
        return Err(Error::parameter(
            "thickness_m",
            format!("must be at most half the diameter {d}, got {t}"),
        ));
    }
    let di = d - 2.0 * t;
    let area = PI * (d * d - di * di) / 4.0;
    let i = PI * (d.powi(4) - di.powi(4)) / 64.0;
    Ok(round(area, i, 0.5))
}

/// An axisymmetric section of `area` and second moment `i` about any diameter: torsion
/// constant and polar moment `2 i`, shear area `shear_coefficient * area` in both directions.
fn round(area: f64, i: f64, shear_coefficient: f64) -> SectionProperties {
    SectionProperties {
        area_m2: area,
        iy_m4: i,
        iz_m4: i,
        torsion_constant_m4: 2.0 * i,
        polar_moment_m4: 2.0 * i,
        shear_area_y_m2: Some(shear_coefficient * area),
        shear_area_z_m2: Some(shear_coefficient * area),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn rhs_50x30x2_9_matches_hand_calculation() {
        // Hand calculation (verification-benchmarks.md): A = 4.304e-4, I = 6.030e-8 / 1.384e-7,
        // Bredt J = 4 (47.1 * 27.1)^2 * 2.9 / (2 (47.1 + 27.1)) mm^4 = 1.2735e-7 m^4.
        let p = SectionShape::RectangularHollow {
            width_m: 0.050,
            height_m: 0.030,
            thickness_m: 0.0029,
        }
        .properties()
        .unwrap();
        assert!(close(p.area_m2, 4.3036e-4, 1e-4), "{p:?}");
        assert!(close(p.iy_m4, 6.0298e-8, 1e-4), "{p:?}");
        assert!(close(p.iz_m4, 1.38359e-7, 1e-4), "{p:?}");
        assert!(close(p.torsion_constant_m4, 1.27352e-7, 1e-4), "{p:?}");
        assert!(close(p.polar_moment_m4, p.iy_m4 + p.iz_m4, 1e-12));
    }

    #[test]
    fn rhs_80x40x4_matches_hand_calculation() {
        // A = 80*40 - 72*32 = 896 mm^2; Iy (80 along z) = (40*80^3 - 32*72^3)/12 = 711,339 mm^4;
        // Iz = (80*40^3 - 72*32^3)/12 = 230,059 mm^4; J = 4 (76*36)^2 * 4 / (2*112) = 534,693 mm^4.
        let p = SectionShape::RectangularHollow {
            width_m: 0.040,
            height_m: 0.080,
            thickness_m: 0.004,
        }
        .properties()
        .unwrap();
        assert!(close(p.area_m2, 896e-6, 1e-9));
        assert!(close(p.iy_m4, 711_338.67e-12, 1e-6));
        assert!(close(p.iz_m4, 230_058.67e-12, 1e-6));
        assert!(close(p.torsion_constant_m4, 534_692.57e-12, 1e-6));
    }

    #[test]
    fn square_torsion_constant_is_0_1406_a4() {
        // Saint-Venant: J = 0.140577 a^4 for a square (Timoshenko & Goodier table 6).
        assert!(close(rectangle_torsion_constant(1.0, 1.0), 0.140577, 1e-5));
        // Thin strip limit a b^3 / 3 (1 - 0.630 b / a).
        let j = rectangle_torsion_constant(0.05, 0.005);
        let approx = 0.05 * 0.005f64.powi(3) / 3.0 * (1.0 - 0.630 * 0.1);
        assert!(close(j, approx, 1e-3), "{j} vs {approx}");
        assert_eq!(
            rectangle_torsion_constant(0.05, 0.005),
            rectangle_torsion_constant(0.005, 0.05)
        );
    }

    #[test]
    fn flat_bar_50x5() {
        let p = SectionShape::FlatBar {
            width_m: 0.05,
            thickness_m: 0.005,
        }
        .properties()
        .unwrap();
        assert!(close(p.area_m2, 2.5e-4, 1e-12));
        assert!(close(p.iy_m4, 0.05 * 0.005f64.powi(3) / 12.0, 1e-12));
        assert!(close(p.iz_m4, 0.005 * 0.05f64.powi(3) / 12.0, 1e-12));
        // J = 1.953e-9 m^4 by the series (b/a = 0.1: coefficient 0.3123).
        assert!(close(
            p.torsion_constant_m4,
            0.3123 * 0.05 * 0.005f64.powi(3),
            1e-3
        ));
    }

    #[test]
    fn round_bars() {
        let p = SectionShape::SolidRound { diameter_m: 0.038 }
            .properties()
            .unwrap();
        assert!(close(p.area_m2, 1.134115e-3, 1e-6));
        assert!(close(p.iy_m4, 1.0235387e-7, 1e-6));
        assert!(close(p.torsion_constant_m4, 2.0 * p.iy_m4, 1e-12));
        let t = SectionShape::HollowRound {
            diameter_m: 0.1,
            thickness_m: 0.05,
        }
        .properties()
        .unwrap();
        let s = SectionShape::SolidRound { diameter_m: 0.1 }
            .properties()
            .unwrap();
        assert!(close(t.iy_m4, s.iy_m4, 1e-12));
    }

    #[test]
    fn bad_dimensions_name_the_field() {
        let e = SectionShape::RectangularHollow {
            width_m: 0.03,
            height_m: 0.05,
            thickness_m: 0.02,
        }
        .properties()
        .unwrap_err()
        .to_string();
        assert!(e.contains("thickness_m"), "{e}");
        let s = Section {
            name: "bad".into(),
            shape: SectionShape::SolidRound { diameter_m: -1.0 },
        };
        let e = s.properties().unwrap_err().to_string();
        assert!(e.contains("sections.bad.diameter_m"), "{e}");
    }
}
