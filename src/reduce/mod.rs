//! Model order reduction: Guyan static condensation and Craig-Bampton onto boundary nodes,
//! reduction error checks and MatrixMarket export.
