//! Vehicle-dynamics blocks of the seed paper's 10-DOF model (see `docs/model.md`).
//!
//! Every port is SI (m, m/s, N, rad, A); only the Pacejka tire formula works internally in kN and
//! degrees, as the paper's coefficients expect. Each parameter's description carries its source
//! tag: \[P\] the paper, \[S\] a cited public source, \[A\] our assumption.

pub mod chassis;
pub mod course;
pub mod driver;
pub mod steering;
pub mod suspension;
pub mod tire;
pub mod track;
pub mod wheel;

use super::BlockType;
use super::params::typed::ParamType;
use super::params::{BuildError, ParamKind, Params};

/// The vehicle block types.
pub const TYPES: &[BlockType] = &[
    tire::PACEJKA89,
    tire::TIRE_VERTICAL,
    tire::SLIP_ANGLE,
    suspension::SPRING_POLY,
    suspension::DAMPER_LINEAR,
    suspension::DAMPER_MR_TANH,
    suspension::ANTI_ROLL_BAR,
    wheel::WHEEL_VERTICAL,
    chassis::CHASSIS_6DOF,
    steering::ACKERMANN,
    steering::STEER_LANE_CHANGE,
    driver::DRIVER_PREVIEW,
    track::ISO3888_TRACK,
];

/// A number that must be finite (positions, offsets, coefficients of any sign).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finite(pub f64);

impl ParamType for Finite {
    const KIND: ParamKind = ParamKind::Number;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        let x = p.number(name)?;
        if x.is_finite() {
            Ok(Finite(x))
        } else {
            Err(BuildError::param(
                name,
                format!("`{name}` must be a finite number, found {x}"),
            ))
        }
    }
}
