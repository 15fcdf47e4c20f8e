//! Linear solvers for the FE model: sparse factorisation of K - sigma M, the shift-invert
//! Lanczos eigen solver with a Sturm check, a dense solver for small models, and static solves.
