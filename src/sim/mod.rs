//! Ride simulation: the ride sequence, gondola swing (instantaneous equilibrium and the full
//! equation of motion), and passenger g-forces.
