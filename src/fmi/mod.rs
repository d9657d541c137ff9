//! The Functional Mock-up Interface (FMI 2.0 and 3.0, co-simulation): a diagram exported as an
//! FMU (`blocksim export-fmu`), and FMUs imported as blocks (`fmu`).
//!
//! - [`variables`]: the variables an exported diagram has, by value reference;
//! - [`description`]: its `modelDescription.xml`;
//! - [`slave`]: one co-simulation instance of a diagram;
//! - `export`: the C functions of FMI 2 and 3 that this library exports, for its FMU binary;
//! - [`package`]: writing an FMU, and reading one for the `fmu` block;
//! - [`import`]: calling an FMU's binary.

pub mod description;
mod export;
pub mod import;
pub mod package;
pub mod slave;
pub mod variables;

pub use export::{MANIFEST, Manifest};
