//! Test signals: the periodic waves `square`, `sawtooth` and `triangle`, the frequency sweep
//! `chirp`, and sampled `noise`, reproducible bit for bit.
//!
//! The waves follow the left-limit rule of the other sources: a step takes the piece (the half
//! cycle) it starts in and extends it, and each piece's end is a breakpoint that a
//! variable-step method lands on. Their phase is in cycles (0…1), as bdsim's `WaveForm`.

use std::f64::consts::TAU;

use super::kit::{Extrapolation, Table, reached};
use super::params::typed::{NonNegative, ParamType, Positive};
use super::params::{BuildError, ParamKind, Params};
use super::sampled::{ClockParams, Discrete, Recurrence, SampleClock};
use super::sources::{Signal, source};
use super::{BlockType, Family, Feedthrough, Inputs, PortSpec};

/// The generator block types.
pub const TYPES: &[BlockType] = &[SQUARE, SAWTOOTH, TRIANGLE, CHIRP, NOISE, REPEATING_TABLE];

crate::block_params! {
    /// The parameters of the periodic waves.
    struct WaveParams {
        amplitude: f64 = 1.0, "-", "peak deviation from `bias`";
        frequency: Positive = 1.0, "Hz", "frequency f (> 0)";
        phase: f64 = 0.0, "1", "phase at t = 0, in cycles (0…1)";
        bias: f64 = 0.0, "-", "offset added to the wave";
    }
}

/// `square`: ±amplitude, switching every half period.
pub const SQUARE: BlockType = BlockType {
    name: "square",
    family: Family::Sources,
    summary: "A square wave: bias ± amplitude, switching every half period",
    doc: "out = bias + amplitude in the first half of every cycle (cycle position f·t + phase), \
          bias − amplitude in the second half; the level is chosen at the step's start and each \
          switch is a breakpoint.\n\
          Simulink: Signal Generator (square); bdsim: WaveForm(wave='square').",
    params: WaveParams::SPECS,
    build: |p| wave(p, Shape::Square),
};

/// `sawtooth`: a ramp from −amplitude to +amplitude every period.
pub const SAWTOOTH: BlockType = BlockType {
    name: "sawtooth",
    family: Family::Sources,
    summary: "A sawtooth wave: a ramp from bias − amplitude to bias + amplitude every period",
    doc: "out = bias + amplitude·(2·s − 1), s the fractional cycle position of f·t + phase; the \
          drop at each cycle's end is a breakpoint (the step that straddles it extends its \
          ramp).\n\
          Simulink: Signal Generator (sawtooth); bdsim: —.",
    params: WaveParams::SPECS,
    build: |p| wave(p, Shape::Sawtooth),
};

/// `triangle`: rising for half a period, falling for the other half.
pub const TRIANGLE: BlockType = BlockType {
    name: "triangle",
    family: Family::Sources,
    summary: "A triangle wave between bias − amplitude and bias + amplitude",
    doc: "out rises linearly from bias − amplitude at cycle position 0 to bias + amplitude at \
          0.5 and falls back by 1 (cycle position f·t + phase); its corners are breakpoints.\n\
          Simulink: Repeating Sequence (triangle); bdsim: WaveForm(wave='triangle').",
    params: WaveParams::SPECS,
    build: |p| wave(p, Shape::Triangle),
};

/// The waveform of a [`Wave`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Square,
    Sawtooth,
    Triangle,
}

fn wave(p: &Params, shape: Shape) -> Result<Box<dyn super::Block>, BuildError> {
    let WaveParams {
        amplitude,
        frequency: Positive(frequency),
        phase,
        bias,
    } = WaveParams::read(p)?;
    source(Wave {
        shape,
        amplitude,
        frequency,
        phase,
        bias,
    })
}

/// A periodic wave whose pieces are half cycles (square, triangle) or cycles (sawtooth).
#[derive(Debug)]
struct Wave {
    shape: Shape,
    amplitude: f64,
    frequency: f64,
    phase: f64,
    bias: f64,
}

impl Wave {
    /// Pieces per cycle.
    fn pieces(&self) -> f64 {
        if self.shape == Shape::Sawtooth {
            1.0
        } else {
            2.0
        }
    }

    /// The time piece `j` starts.
    fn start_of(&self, j: f64) -> f64 {
        (j / self.pieces() - self.phase) / self.frequency
    }

    /// The piece `t` lies in (a time within the breakpoint tolerance of a piece's start is
    /// in that piece).
    fn piece(&self, t: f64) -> f64 {
        let j = (self.pieces() * (self.frequency * t + self.phase)).floor();
        if reached(t, self.start_of(j + 1.0)) {
            j + 1.0
        } else {
            j
        }
    }
}

impl Signal for Wave {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "the wave";

    fn value(&self, t: f64, t_step: f64) -> f64 {
        let j = self.piece(t_step);
        // the cycle position relative to the piece's start, continued through the step
        let s = self.frequency * t + self.phase - j / self.pieces();
        let wave = match self.shape {
            Shape::Square => {
                if j.rem_euclid(2.0) == 0.0 {
                    1.0
                } else {
                    -1.0
                }
            }
            Shape::Sawtooth => 2.0 * s - 1.0,
            Shape::Triangle if j.rem_euclid(2.0) == 0.0 => -1.0 + 4.0 * s,
            Shape::Triangle => 1.0 - 4.0 * s,
        };
        self.bias + self.amplitude * wave
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        Some(self.start_of(self.piece(t) + 1.0))
    }
}

crate::param_choice! {
    /// How `chirp`'s frequency moves from f0 to f1.
    enum Sweep { Linear = "linear", Exponential = "exponential" }
}

crate::block_params! {
    /// The parameters of `chirp`.
    struct ChirpParams {
        amplitude: f64 = 1.0, "-", "peak deviation from `bias`";
        f0: Positive = 0.1, "Hz", "frequency at t = 0 (> 0)";
        f1: Positive = 10.0, "Hz", "frequency at t1 (> 0)";
        t1: Positive = 10.0, "s", "time the sweep reaches f1 (> 0)";
        sweep: Sweep = linear, "", "how the frequency moves from f0 to f1";
        phase: f64 = 0.0, "rad", "phase at t = 0";
        bias: f64 = 0.0, "-", "offset added to the sine";
    }
}

/// `chirp`: a sine whose frequency sweeps from f0 at t = 0 to f1 at t1.
pub const CHIRP: BlockType = BlockType {
    name: "chirp",
    family: Family::Sources,
    summary: "A swept sine: the frequency goes from f0 at t = 0 to f1 at t1, linearly or exponentially",
    doc: "out = bias + amplitude·sin(2π·φ(t) + phase) with the instantaneous frequency \
          φ'(t) = f0 + (f1 − f0)·t/t1 (linear) or f0·(f1/f0)^(t/t1) (exponential), continuing \
          past t1 (smooth).\n\
          Simulink: Chirp Signal (linear); bdsim: —.",
    params: ChirpParams::SPECS,
    build: |p| {
        let q = ChirpParams::read(p)?;
        source(Chirp {
            amplitude: q.amplitude,
            f0: q.f0.0,
            f1: q.f1.0,
            t1: q.t1.0,
            exponential: q.sweep == Sweep::Exponential,
            phase: q.phase,
            bias: q.bias,
        })
    },
};

#[derive(Debug)]
struct Chirp {
    amplitude: f64,
    f0: f64,
    f1: f64,
    t1: f64,
    exponential: bool,
    phase: f64,
    bias: f64,
}

impl Chirp {
    /// The cycles swept by time `t`: ∫₀ᵗ f(τ) dτ.
    fn cycles(&self, t: f64) -> f64 {
        if self.exponential && self.f1 != self.f0 {
            let rate = (self.f1 / self.f0).ln() / self.t1;
            self.f0 * (rate * t).exp_m1() / rate
        } else {
            self.f0 * t + (self.f1 - self.f0) * t * t / (2.0 * self.t1)
        }
    }
}

impl Signal for Chirp {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "the swept sine";

    fn value(&self, t: f64, _t_step: f64) -> f64 {
        self.bias + self.amplitude * (TAU * self.cycles(t) + self.phase).sin()
    }
}

crate::block_params! {
    /// The parameters of `repeating_table`.
    struct RepeatingTableParams {
        time: Vec<f64>, example [0, 1, 2], "s", "times in one cycle: 0 first, strictly increasing; the last is the period";
        values: Vec<f64>, example [0, 1, 0], "-", "value at each time";
    }
}

/// `repeating_table`: a piecewise-linear cycle through (time, value) points, repeated.
pub const REPEATING_TABLE: BlockType = BlockType {
    name: "repeating_table",
    family: Family::Sources,
    summary: "A piecewise-linear cycle through (time, value) points, repeated every last time",
    doc: "out = the linear interpolation of `values` over `time` (from 0, strictly increasing) \
          at t modulo the period, the last time; every point of every cycle is a breakpoint \
          and the left-limit rule picks the segment. A cycle that should join up ends with \
          the first value.\n\
          Simulink: Repeating Sequence; bdsim: —.",
    params: RepeatingTableParams::SPECS,
    build: |p| {
        let RepeatingTableParams { time, values } = RepeatingTableParams::read(p)?;
        if time.first() != Some(&0.0) {
            return Err(BuildError::param(
                "time",
                "`time` must start at 0 (the cycle's start)",
            ));
        }
        let values = values.into_iter().map(|v| vec![v]).collect();
        let table = Table::checked(time, "time", "values", values, Extrapolation::Hold)?;
        source(Repeating {
            period: table.span().1,
            table,
        })
    },
};

#[derive(Debug)]
struct Repeating {
    table: Table,
    period: f64,
}

impl Repeating {
    /// The cycle `t` lies in (a time within the tolerance of a cycle's start is in it).
    fn cycle(&self, t: f64) -> f64 {
        let c = (t / self.period).floor();
        if reached(t, (c + 1.0) * self.period) {
            c + 1.0
        } else {
            c
        }
    }
}

impl Signal for Repeating {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "the table's value in the current cycle";

    fn value(&self, t: f64, t_step: f64) -> f64 {
        let start = self.cycle(t_step) * self.period;
        self.table.value(t_step - start, t - start, 0)
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let start = self.cycle(t) * self.period;
        Some(match self.table.next_breakpoint(t - start) {
            Some(b) if b < self.period => start + b,
            _ => start + self.period,
        })
    }
}

crate::param_choice! {
    /// The distribution of `noise`'s samples.
    enum Distribution { Gaussian = "gaussian", Uniform = "uniform" }
}

/// A random generator's seed: a whole number from 0 to 2⁵³ (exact as a YAML number).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Seed(u64);

impl ParamType for Seed {
    const KIND: ParamKind = ParamKind::Integer;
    fn read(p: &Params, name: &str) -> Result<Self, BuildError> {
        let seed = p.number(name)?;
        if (0.0..=9.007_199_254_740_992e15).contains(&seed) {
            Ok(Seed(seed as u64))
        } else {
            Err(BuildError::param(
                name,
                format!("`{name}` must be a whole number from 0 to 2⁵³, found {seed}"),
            ))
        }
    }
}

crate::block_params! {
    /// The parameters of `noise`.
    struct NoiseParams {
        distribution: Distribution = gaussian, "", "the samples' distribution";
        mean: f64 = 0.0, "-", "mean of the samples";
        std: NonNegative = 1.0, "-", "standard deviation of the samples (≥ 0)";
        power: Option<NonNegative>, "-²·s", "noise power (PSD, ≥ 0): std = √(power/Ts), band-limited white noise";
        seed: Seed = 0, "", "seed (0 … 2⁵³): the same seed gives the same samples";
        ..clock: ClockParams;
    }
}

/// `noise`: a new random sample at every hit, held between hits.
pub const NOISE: BlockType = BlockType {
    name: "noise",
    family: Family::Sources,
    summary: "Random samples (Gaussian or uniform) every sample time, reproducible from a seed",
    doc: "At each hit offset + k·Ts a sample of mean `mean` and standard deviation `std` \
          (Gaussian, or uniform over mean ± √3·std), held until the next hit. With `power` (a \
          power spectral density) the standard deviation is √(power/Ts): Simulink's \
          Band-Limited White Noise. Sample k is a function of the seed and k alone (a \
          counter-based generator: SplitMix64's mixer, Box–Muller with libm's portable log and \
          cos), so a run, a re-run and any shard of a sweep give the same bits on every \
          machine; derive the seed from a swept parameter for independent cases.\n\
          Simulink: Random Number, Uniform Random Number, Band-Limited White Noise; bdsim: —.",
    params: NoiseParams::SPECS,
    build: |p| {
        let q = NoiseParams::read(p)?;
        let clock = SampleClock::from(q.clock);
        let std = match q.power {
            Some(NonNegative(power)) => (power / clock.ts).sqrt(),
            None => q.std.0,
        };
        Discrete::boxed(
            clock,
            Noise {
                gaussian: q.distribution == Distribution::Gaussian,
                mean: q.mean,
                std,
                seed: q.seed.0,
            },
        )
    },
};

/// Counter-based random samples. State: the index of the next sample.
#[derive(Debug)]
struct Noise {
    gaussian: bool,
    mean: f64,
    std: f64,
    seed: u64,
}

/// SplitMix64's finaliser: a bijective mix of 64 bits (Steele, Lea & Flood 2014).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Noise {
    /// The `i`-th uniform number of this seed, in (0, 1).
    fn uniform(&self, i: u64) -> f64 {
        let bits = mix(mix(self.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)) ^ i);
        ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// Sample `k`: standardised, then scaled.
    fn sample(&self, k: u64) -> f64 {
        let z = if self.gaussian {
            // Box–Muller from the uniforms 2k and 2k + 1
            let (u1, u2) = (self.uniform(2 * k), self.uniform(2 * k + 1));
            libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(TAU * u2)
        } else {
            // uniform over ±√3 has unit variance
            3f64.sqrt() * (2.0 * self.uniform(k) - 1.0)
        };
        self.mean + self.std * z
    }
}

impl Recurrence for Noise {
    fn inputs(&self) -> Vec<PortSpec> {
        Vec::new()
    }

    fn output(&self) -> PortSpec {
        PortSpec::scalar("out", "-", "the latest sample")
    }

    fn width(&self) -> usize {
        1
    }

    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::None
    }

    fn n_states(&self) -> usize {
        1
    }

    fn initial(&self, state: &mut [f64], held: &mut [f64]) {
        state[0] = 0.0;
        held[0] = self.sample(0);
    }

    fn at_hit(&self, state: &[f64], _u: &Inputs, y: &mut [f64]) {
        y[0] = self.sample(state[0] as u64);
    }

    fn advance(&self, state: &mut [f64], _u: &Inputs, _y: &[f64]) {
        state[0] += 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{num, text};
    use crate::blocks::testing::{build, drive, outputs, refuses};

    #[test]
    fn the_waves_by_hand_and_their_pieces() {
        let sq = build(
            &SQUARE,
            vec![("amplitude", num(2.0)), ("frequency", num(2.0))],
        );
        assert_eq!(outputs(&*sq, &[], (0.1, 0.1))[0], [2.0]);
        assert_eq!(outputs(&*sq, &[], (0.3, 0.3))[0], [-2.0]);
        // a stage past the switch of a step that began before it keeps the earlier level
        assert_eq!(outputs(&*sq, &[], (0.26, 0.24))[0], [2.0]);
        // a grid point a rounding error short of the switch is on it
        assert_eq!(outputs(&*sq, &[], (0.25 - 1e-15, 0.25 - 1e-15))[0], [-2.0]);
        assert_eq!(sq.next_breakpoint(0.1), Some(0.25));
        assert_eq!(sq.next_breakpoint(0.25), Some(0.5));
        let saw = build(&SAWTOOTH, vec![("frequency", num(1.0)), ("bias", num(1.0))]);
        assert_eq!(outputs(&*saw, &[], (0.25, 0.25))[0], [0.5]);
        // the ramp extended past its drop, within the step that straddles it
        assert!((outputs(&*saw, &[], (1.1, 0.9))[0][0] - 2.2).abs() < 1e-12);
        assert!((outputs(&*saw, &[], (1.1, 1.1))[0][0] - 0.2).abs() < 1e-12);
        let tri = build(
            &TRIANGLE,
            vec![("frequency", num(1.0)), ("phase", num(0.25))],
        );
        // cycle position 0.25 at t = 0: halfway up
        assert_eq!(outputs(&*tri, &[], (0.0, 0.0))[0], [0.0]);
        assert_eq!(outputs(&*tri, &[], (0.25, 0.25))[0], [1.0]);
        assert!((outputs(&*tri, &[], (0.5, 0.5))[0][0] - 0.0).abs() < 1e-12);
        assert_eq!(tri.next_breakpoint(0.0), Some(0.25));
        refuses(
            &SQUARE,
            vec![("frequency", num(0.0))],
            "frequency",
            "positive",
        );
    }

    #[test]
    fn the_repeating_table_cycles() {
        let b = build(
            &REPEATING_TABLE,
            vec![
                ("time", crate::blocks::params::list(&[0.0, 1.0, 2.0])),
                ("values", crate::blocks::params::list(&[0.0, 2.0, 0.0])),
            ],
        );
        assert_eq!(outputs(&*b, &[], (0.5, 0.5))[0], [1.0]);
        assert_eq!(outputs(&*b, &[], (2.5, 2.5))[0], [1.0]);
        assert_eq!(outputs(&*b, &[], (5.5, 5.5))[0], [1.0]);
        // the segment of the step's start, extended past the cycle's end
        assert!((outputs(&*b, &[], (4.1, 3.9))[0][0] - (-0.2)).abs() < 1e-12);
        assert_eq!(b.next_breakpoint(2.5), Some(3.0));
        assert_eq!(b.next_breakpoint(3.5), Some(4.0));
        refuses(
            &REPEATING_TABLE,
            vec![
                ("time", crate::blocks::params::list(&[1.0, 2.0])),
                ("values", crate::blocks::params::list(&[0.0, 1.0])),
            ],
            "time",
            "start at 0",
        );
    }

    #[test]
    fn the_chirp_sweeps_its_frequency() {
        // linear: φ = f0 t + (f1 − f0) t²/(2 t1); at t1 = 2 from 1 Hz to 3 Hz: φ(2) = 2 + 2 = 4
        let lin = build(
            &CHIRP,
            vec![
                ("f0", num(1.0)),
                ("f1", num(3.0)),
                ("t1", num(2.0)),
                ("phase", num(0.5)),
            ],
        );
        let want = (TAU * 4.0 + 0.5).sin();
        assert!((outputs(&*lin, &[], (2.0, 2.0))[0][0] - want).abs() < 1e-12);
        // exponential from 1 to 4 Hz over 2 s: φ(t) = t1/ln 4·(4^(t/t1) − 1); φ(1) = 2/ln 4
        let exp = build(
            &CHIRP,
            vec![
                ("f0", num(1.0)),
                ("f1", num(4.0)),
                ("t1", num(2.0)),
                ("sweep", text("exponential")),
            ],
        );
        let cycles = 2.0 / 4f64.ln();
        assert!((outputs(&*exp, &[], (1.0, 1.0))[0][0] - (TAU * cycles).sin()).abs() < 1e-12);
    }

    #[test]
    fn noise_is_reproducible_bit_for_bit_and_has_its_moments() {
        let noise = |seed: f64, distribution: &str| {
            build(
                &NOISE,
                vec![
                    ("seed", num(seed)),
                    ("distribution", text(distribution)),
                    ("mean", num(1.0)),
                    ("std", num(2.0)),
                    ("sample_time", num(0.1)),
                ],
            )
        };
        let samples = |b: &dyn crate::blocks::Block, n: usize| -> Vec<f64> {
            drive(b, 0.1, n, |_| vec![])
                .into_iter()
                .map(|v| v[0])
                .collect()
        };
        // the first samples of seed 7, fixed once: the same bits on every machine
        let first = samples(&*noise(7.0, "gaussian"), 3);
        let bits: Vec<u64> = first.iter().map(|x| x.to_bits()).collect();
        assert_eq!(bits, GOLDEN, "{first:?}");
        assert_eq!(samples(&*noise(7.0, "gaussian"), 3), first);
        assert_ne!(samples(&*noise(8.0, "gaussian"), 3), first);
        for distribution in ["gaussian", "uniform"] {
            let x = samples(&*noise(3.0, distribution), 100_000);
            let n = x.len() as f64;
            let mean = x.iter().sum::<f64>() / n;
            let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
            // 5 standard errors: 2/√n = 0.0063 for the mean, ≈ 0.02 for the variance
            assert!((mean - 1.0).abs() < 0.032, "{distribution}: mean {mean}");
            assert!((var - 4.0).abs() < 0.12, "{distribution}: variance {var}");
        }
        // band-limited white noise: std = √(power/Ts)
        let bl = build(&NOISE, vec![("power", num(0.4)), ("sample_time", num(0.1))]);
        let x = samples(&*bl, 50_000);
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        assert!((var - 4.0).abs() < 0.15, "{var}");
        refuses(
            &NOISE,
            vec![("seed", num(-1.0)), ("sample_time", num(0.1))],
            "seed",
            "whole number",
        );
    }

    /// The bits of the first three samples of `noise` with seed 7, mean 1, std 2 (2.969294255150793,
    /// 0.5601007523025491, −0.35548193200956035; the same from an independent Python rendering
    /// of the algorithm).
    const GOLDEN: [u64; 3] = [
        4613868675050542641,
        4603220158623995805,
        13823447449958822528,
    ];
}
