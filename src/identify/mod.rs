//! Identification of natural frequencies, damping ratios and mode shapes from measured
//! responses: frequency-domain decomposition (FDD / enhanced FDD), covariance-driven stochastic
//! subspace identification (SSI-cov), and the phase-based mode shapes of the paper.
