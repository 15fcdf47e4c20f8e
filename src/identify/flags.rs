//! The remarks `identify` attaches to a mode, with what each means: the glossary in
//! docs/identify.md is written from [`ModeFlag::ALL`] and [`ModeFlag::meaning`]
//! (`tests/docs.rs` checks that every flag has its row there).

use serde::Serialize;

/// A remark about one identified mode (`flags` in `modes.json`, the summary table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeFlag {
    /// Only SSI-cov found the mode; its shape is the SSI mode vector.
    SsiOnly,
    /// An SSI-only mode inside the FDD peak of a neighbour with the same sensor shape.
    SharesFddPeak,
    /// An SSI-only mode whose shape is orthogonal to every reported neighbour.
    DistinctShape,
    /// FDD picked the mode but SSI-cov has no stable cluster near it.
    NoSsiMatch,
    /// FDD and SSI frequencies differ by more than the agreement tolerance.
    SsiFrequencyDisagrees,
    /// FDD and SSI damping ratios differ by more than the agreement tolerance.
    SsiDampingDisagrees,
    /// Another mode lies within the FDD resolution or has the same sensor shape.
    ClosePair,
    /// The shape is not a standing mode (MPC below 0.5).
    ComplexShape,
    /// The reference channel barely moves in this mode.
    ReferenceNearNode,
    /// The nodal diameter comes from the FDD singular vector.
    NodalFromFddShape,
    /// The damping is the half-power bandwidth, not enhanced FDD.
    HalfPowerDamping,
    /// The enhanced-FDD frequency left the peak by more than two lines.
    EfddFrequencyOffPeak,
    /// A pick asked for by the mode guide (a count or frequencies) that fails the automatic
    /// peak rule.
    WeakPeak,
    /// A harmonic (forced) component rather than a free mode.
    Harmonic,
    /// With a measured force: the coherence at the mode is below 0.8.
    LowCoherence,
    /// The sensors see both orientations of this mode's nodal-diameter pair as one shape and
    /// no partner is reported.
    UnresolvedPartner,
    /// Found by the second SSI-cov run with longer lags that looks for an unresolved partner.
    LongLagSsi,
    /// Found in the free decays as the partner of a lone pair mode.
    DecayPartner,
}

impl ModeFlag {
    /// Every flag, in the glossary's order.
    pub const ALL: [ModeFlag; 18] = [
        ModeFlag::SsiOnly,
        ModeFlag::SharesFddPeak,
        ModeFlag::DistinctShape,
        ModeFlag::NoSsiMatch,
        ModeFlag::SsiFrequencyDisagrees,
        ModeFlag::SsiDampingDisagrees,
        ModeFlag::ClosePair,
        ModeFlag::ComplexShape,
        ModeFlag::ReferenceNearNode,
        ModeFlag::NodalFromFddShape,
        ModeFlag::HalfPowerDamping,
        ModeFlag::EfddFrequencyOffPeak,
        ModeFlag::WeakPeak,
        ModeFlag::Harmonic,
        ModeFlag::LowCoherence,
        ModeFlag::UnresolvedPartner,
        ModeFlag::LongLagSsi,
        ModeFlag::DecayPartner,
    ];

    /// The name written in `modes.json` and printed.
    pub fn name(self) -> &'static str {
        match self {
            ModeFlag::SsiOnly => "ssi_only",
            ModeFlag::SharesFddPeak => "shares_fdd_peak",
            ModeFlag::DistinctShape => "distinct_shape",
            ModeFlag::NoSsiMatch => "no_ssi_match",
            ModeFlag::SsiFrequencyDisagrees => "ssi_frequency_disagrees",
            ModeFlag::SsiDampingDisagrees => "ssi_damping_disagrees",
            ModeFlag::ClosePair => "close_pair",
            ModeFlag::ComplexShape => "complex_shape",
            ModeFlag::ReferenceNearNode => "reference_near_node",
            ModeFlag::NodalFromFddShape => "nodal_from_fdd_shape",
            ModeFlag::HalfPowerDamping => "half_power_damping",
            ModeFlag::EfddFrequencyOffPeak => "efdd_frequency_off_peak",
            ModeFlag::WeakPeak => "weak_peak",
            ModeFlag::Harmonic => "harmonic",
            ModeFlag::LowCoherence => "low_coherence",
            ModeFlag::UnresolvedPartner => "unresolved_partner",
            ModeFlag::LongLagSsi => "long_lag_ssi",
            ModeFlag::DecayPartner => "decay_partner",
        }
    }

    /// What the flag means, for people (the README glossary).
    pub fn meaning(self) -> &'static str {
        match self {
            ModeFlag::SsiOnly => {
                "only SSI-cov found this mode (a stable cluster over many model orders); FDD saw \
                 at most a shoulder, typically the weaker of two modes with the same sensor \
                 shape. Frequency, damping and shape come from SSI; the shape is the SSI mode \
                 vector"
            }
            ModeFlag::SharesFddPeak => {
                "an ssi_only mode inside the FDD peak of a neighbouring mode (named in the \
                 warnings): its SSI shape equals that mode's FDD singular vector (MAC >= 0.95), \
                 so the first singular value holds both in one bell and FDD cannot pick it. \
                 Reported because its SSI cluster is stable (a pole in a quarter of the model \
                 orders or more, frequency spread under 0.5 %, damping spread under half the \
                 damping, MPC >= 0.95) and at least three spectral lines from every reported \
                 mode of the same shape"
            }
            ModeFlag::DistinctShape => {
                "an ssi_only mode beside a stronger mode of another shape (named in the \
                 warnings): its SSI shape is orthogonal (MAC < 0.2) to every reported mode \
                 within a factor 1.5 in frequency, and it lies under the stronger mode's tail \
                 in the first singular value, too small a bump for the peak rule. Reported \
                 because its SSI cluster is stable (as for shares_fdd_peak) and a standing \
                 mode (MPC >= 0.99)"
            }
            ModeFlag::NoSsiMatch => {
                "FDD picked this peak but SSI-cov has no stable cluster within 5 %; frequency \
                 and damping come from (enhanced) FDD and are less certain. Reported only when \
                 the peak passes the FDD-only rule (prominence at least 0.5 decade, s1 at \
                 least 1.5 decades above s2, the same singular vector one line either side) or \
                 was asked for (a mode count or frequencies in `guide`); other such peaks are \
                 listed in fdd_candidates"
            }
            ModeFlag::SsiFrequencyDisagrees => {
                "the FDD and SSI frequencies differ by more than 1 %; the reported (SSI) value \
                 is the better estimate only if the FDD peak is not distorted by a neighbour"
            }
            ModeFlag::SsiDampingDisagrees => {
                "the FDD and SSI damping ratios differ by more than 50 % of the FDD value \
                 (short Welch segments and close modes bias FDD damping upwards)"
            }
            ModeFlag::ClosePair => {
                "another reported mode lies within four spectral lines or has the same sensor \
                 shape (MAC > 0.9); the two were separated by SSI and are never merged, but \
                 their FDD values and band-passed shapes influence each other"
            }
            ModeFlag::ComplexShape => {
                "the shape's modal phase collinearity is below 0.5: the channels are neither \
                 in phase nor in anti-phase, so it is not a standing mode shape (on the \
                 Enterprise: the gondolas' swing travelling round the wheel, or two modes in \
                 one band)"
            }
            ModeFlag::ReferenceNearNode => {
                "the reference channel moves more than 5 times less than the largest channel \
                 in this mode; relative amplitudes are uncertain (choose another `reference`)"
            }
            ModeFlag::NodalFromFddShape => {
                "the band-passed shape fits no nodal diameter (mixed with a neighbouring mode), \
                 the FDD singular vector at the peak does: the nodal diameter is classified \
                 from that vector"
            }
            ModeFlag::HalfPowerDamping => {
                "enhanced FDD found too few extrema in the mode's correlation function; the FDD \
                 damping is the half-power bandwidth, biased upwards by the window"
            }
            ModeFlag::EfddFrequencyOffPeak => {
                "the enhanced-FDD frequency fell more than two spectral lines from the peak; \
                 the FDD frequency is the peak's"
            }
            ModeFlag::WeakPeak => {
                "picked because a mode count or frequencies were asked for (`guide`) although \
                 the peak fails the automatic rule (height, prominence); treat with care"
            }
            ModeFlag::Harmonic => {
                "a harmonic (forced, e.g. machinery) component, not a free vibration mode: the \
                 band-passed signal has the kurtosis of a sinusoid (near 1.5 instead of 3), near-zero \
                 damping, a steady envelope and the same level before the strongest onset"
            }
            ModeFlag::LowCoherence => {
                "with a measured force: the coherence at the mode's frequency is below 0.8, so \
                 the FRF there is dominated by noise or by excitation the force does not explain"
            }
            ModeFlag::UnresolvedPartner => {
                "the sensors sample both orientations of this mode's nodal-diameter pair (cos \
                 and sin of n theta; four sensors 90 deg apart and n = 2) as one vector, and no \
                 other mode of that nodal diameter is reported within 20 %: a partner split \
                 from it in frequency would have the same sensor shape and may be hidden in its \
                 peak. The warning names the boom angle where one more sensor would see the \
                 other orientation. It says what the layout cannot show, not that a partner \
                 exists"
            }
            ModeFlag::LongLagSsi => {
                "the partner of a mode whose nodal-diameter pair the sensors see as one shape, \
                 found by a second SSI-cov run with a larger Hankel matrix (400 rows instead of \
                 at most 240, so longer lags) that runs only when such a partner is missing: \
                 its frequency, damping and shape come from that run's stable cluster, reported \
                 under the same rules as any mode, within 20 % of the first mode and at least \
                 three spectral lines from every other"
            }
            ModeFlag::DecayPartner => {
                "the partner of a lone pair mode (a standing mode with n >= 1 nodal diameters \
                 and no other mode of that n within 40 %), found in the free decays after the \
                 record's impulsive events: one more damped sinusoid in the fit of the decays, \
                 kept when a Wald test of its amplitudes against the noise outside the decays \
                 rejects 'no partner' at 1 % false alarms, counting every frequency the search \
                 tried. Frequency, damping and their standard deviations come from that fit, \
                 the shape from its amplitudes (free_decay_amplitudes)"
            }
        }
    }
}

impl std::fmt::Display for ModeFlag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_serialised_names_and_unique() {
        let mut seen = std::collections::HashSet::new();
        for f in ModeFlag::ALL {
            let json = serde_json::to_string(&f).unwrap();
            assert_eq!(json, format!("\"{}\"", f.name()));
            assert!(seen.insert(f.name()));
            assert!(f.meaning().len() > 40);
        }
    }
}
