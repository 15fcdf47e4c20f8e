//! Synthetic example data: Enterprise-like impulse tests generated from a known modal model,
//! so that the identification can be checked against the parameters that made the data.
