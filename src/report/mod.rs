//! Reports: SVG figures (plotters) and machine-readable results (JSON, CSV), always written
//! atomically.

pub mod dmig;
pub mod fe;
pub mod identify;
pub mod index_page;
pub mod index_tables;
pub mod matrix_market;
pub mod output;
pub mod plot;
pub mod reduce;
pub mod ride;
pub mod ride_compare;
pub mod ride_frame;
pub mod svg;
pub mod uff;
pub mod update;
