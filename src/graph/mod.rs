//! The diagram as a graph: wiring checks and width inference ([`build`]), the evaluation order
//! and algebraic-loop detection ([`schedule`](mod@schedule)), and Graphviz output ([`dot`]).

pub mod build;
pub mod dot;
pub mod schedule;

pub use build::{Driver, Wiring, wire};
pub use schedule::{Step, schedule};
