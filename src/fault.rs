//! The fault that stops a run: a block's refusal or a non-finite value, found while the model
//! is evaluated. Its own module so that solvers report it without knowing the model.

/// A block's refusal, or a non-finite value, found while evaluating the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFault {
    /// The block at fault.
    pub block: usize,
    /// The signal or state that went bad (`chassis.velocity[2]`), when one did.
    pub signal: Option<String>,
    /// What happened.
    pub message: String,
    /// Stage time (s).
    pub t: f64,
}
