//! Finite-element model: cross-sections, materials, 3D beam, bar, spring and point-mass
//! elements, sparse assembly, boundary conditions, model files and the Enterprise wheel-frame
//! generator.
