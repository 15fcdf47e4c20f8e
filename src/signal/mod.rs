//! Signal processing: detrending, filtering, decimation, and Welch auto- and cross-spectral
//! densities. Pure functions on sample slices; no I/O.
