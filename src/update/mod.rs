//! Model updating: pairing measured and model modes (MAC), objective functions, eigenvalue
//! sensitivities, and the argmin-driven update jobs.
