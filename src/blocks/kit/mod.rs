//! The shared kit of the block families: element-wise wrappers, tables, breakpoint times and
//! numbered ports. Every family builds on it; no family imports another's internals.

mod element_wise;
mod ports;
mod table;
mod time;

pub(crate) use element_wise::{ElementWise, ScalarFn, element};
pub(crate) use ports::numbered;
pub(crate) use table::{Extrapolation, Rows, Table};
pub(crate) use time::{TIME_TOL, ahead, reached, reached_from};
