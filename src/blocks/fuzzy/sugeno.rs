//! A generic zero-order Sugeno fuzzy inference system whose inputs, membership functions,
//! output singletons and rules all come from the diagram's YAML.

use indexmap::IndexMap;
use serde::Deserialize;

use crate::blocks::emit::{Binary, Emitter, Num};
use crate::blocks::params::tree::{Numeric, Ordered};
use crate::blocks::params::typed::Tree;
use crate::blocks::params::{BuildError, ParamValue, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{Block, BlockSpec, Context, Fault, Outputs, PortSpec};
use crate::suggest::did_you_mean;

use super::mf::{Membership, MfDecl};

/// The most inputs a FIS may have (its membership degrees live in a fixed stack array).
pub const MAX_INPUTS: usize = 8;
/// The most membership functions one input may have.
pub const MAX_MFS: usize = 8;

/// The paper's controller (MODEL.md §6), the catalogue's example.
const PAPER_INPUTS: &str = "[\
{name: X1, gain: 2, range: [-1, 1], mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}}, \
{name: X2, gain: 2, range: [-1, 1], mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}}, \
{name: X3, gain: 0.14285714285714285, range: [-1, 1], mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}}]";
const PAPER_OUTPUTS: &str = "{I1: 0, I2: 0.25, I3: 0.5, I4: 0.75, I5: 1}";
const PAPER_RULES: &str = "[\
[[I5, I4, I3], [I1, I1, I1], [I1, I1, I2]], \
[[I4, I1, I1], [I1, I1, I1], [I1, I1, I4]], \
[[I2, I1, I1], [I1, I1, I1], [I3, I4, I5]]]";

crate::param_choice! {
    /// The AND operator.
    enum And { Prod = "prod", Min = "min" }
}

crate::param_choice! {
    /// The defuzzification.
    enum Defuzz { WeightedAverage = "wtaver", WeightedSum = "wtsum" }
}

crate::param_choice! {
    /// How the FIS inputs arrive.
    enum InputPorts { Scalars = "scalars", Vector = "vector" }
}

crate::block_params! {
    /// The parameters of `fuzzy_sugeno`.
    struct SugenoParams {
        inputs: Tree<Vec<InputDecl>>, example_yaml PAPER_INPUTS, "", "the inputs: name, gain, range and membership functions [P: the paper's controller as example; MFs A]";
        outputs: Tree<Ordered<Numeric>>, example_yaml PAPER_OUTPUTS, "", "output singletons, name: value [P]";
        rules: Tree<ParamValue>, example_yaml PAPER_RULES, "", "rule list or nested rule table [P, Table 2]";
        and: And = prod, "", "AND operator of the antecedents [S, MATLAB default]";
        defuzz: Defuzz = wtaver, "", "defuzzification: weighted average or weighted sum [S, MATLAB default]";
        ports: InputPorts = scalars, "", "inputs as scalar ports in1…inN or one vector port `in`";
        default_output: f64 = 0, "1", "output when no rule fires [A]";
    }
}

/// `fuzzy_sugeno`: zero-order Sugeno inference.
pub const FUZZY_SUGENO: BlockType = BlockType {
    name: "fuzzy_sugeno",
    family: Family::Fuzzy,
    summary: "zero-order Sugeno fuzzy inference: inputs, MFs, singletons and rules from YAML",
    doc: "Each input k is multiplied by its gain and saturated to its range: \
x_k = clamp(gain_k u_k, range_k). Its membership functions give degrees μ_kj(x_k) \
(tri a b c, trap a b c d, gauss sigma c). Rule r fires with weight \
w_r = Π_k μ_k,j(r,k) (and: prod) or min_k μ_k,j(r,k) (and: min), don't-care inputs skipped, \
and proposes its output singleton z_r. The output is\n\
  wtaver: out = Σ w_r z_r / Σ w_r      wtsum: out = Σ w_r z_r\n\
and default_output when no rule fires (Σ w_r = 0).\n\
inputs: a list of {name, gain (default 1), range ([lo, hi], default none), mfs: {NAME: [shape, \
numbers…], …}}. outputs: a map NAME: value. rules: a list of strings \"A B C -> OUT\" (one MF \
name per input in input order, `*` or `any` = don't care), or a table nested one level per \
input, rules[i1][i2]…[iN] = OUT for the MFs in declaration order (`-` = no rule). At most 8 \
inputs of at most 8 MFs each. MATLAB's defaults (prod, wtaver) are the paper's.",
    params: SugenoParams::SPECS,
    build: build_fuzzy_sugeno,
};

/// A rule's marker for a don't-care input.
const ANY: u8 = u8::MAX;

/// One input: scaling, saturation and membership functions.
#[derive(Debug, Clone, PartialEq)]
struct FisInput {
    name: String,
    gain: f64,
    low: f64,
    high: f64,
    mf_names: Vec<String>,
    mfs: Vec<Membership>,
}

/// A zero-order Sugeno FIS (see [`FUZZY_SUGENO`]); rules stored flat, evaluated without
/// allocating.
#[derive(Debug, Clone, PartialEq)]
pub struct Sugeno {
    inputs: Vec<FisInput>,
    /// The membership degrees each rule combines, in input order (don't-care inputs left
    /// out), as indices into the degrees of all MFs of all inputs in declaration order; rule
    /// r's are `terms[term_ends[r − 1]..term_ends[r]]`.
    terms: Vec<u8>,
    term_ends: Vec<usize>,
    /// How many terms every rule has, when they all have the same number.
    arity: Option<usize>,
    /// Number of membership degrees (MFs of all inputs).
    n_degrees: usize,
    /// Rule r's singleton.
    consequents: Vec<f64>,
    and: And,
    weighted_average: bool,
    vector_port: bool,
    default_output: f64,
}

impl Sugeno {
    /// The FIS from the parameters `fuzzy_sugeno` takes.
    pub fn from_params(p: &Params) -> Result<Self, BuildError> {
        let SugenoParams {
            inputs: Tree(inputs),
            outputs: Tree(outputs),
            rules: Tree(rules),
            and,
            defuzz,
            ports,
            default_output,
        } = SugenoParams::read(p)?;
        // the numbers in the tables are evaluated in the block's scope
        let inputs = read_inputs(inputs, p)?;
        let outputs = read_outputs(outputs, p)?;
        let mut table = RuleTable {
            inputs: &inputs,
            outputs: &outputs,
            antecedents: Vec::new(),
            consequents: Vec::new(),
        };
        table.parse(&rules)?;
        let (antecedents, consequents) = (table.antecedents, table.consequents);
        let offsets: Vec<usize> = inputs
            .iter()
            .scan(0, |next, input| {
                let offset = *next;
                *next += input.mfs.len();
                Some(offset)
            })
            .collect();
        let (mut terms, mut term_ends) = (Vec::new(), Vec::new());
        for rule in antecedents.chunks_exact(inputs.len()) {
            terms.extend(
                rule.iter()
                    .zip(&offsets)
                    .filter(|(j, _)| **j != ANY)
                    .map(|(&j, &offset)| (offset + usize::from(j)) as u8),
            );
            term_ends.push(terms.len());
        }
        let arity = (terms.len() == inputs.len() * term_ends.len()).then_some(inputs.len());
        let n_degrees = inputs.iter().map(|i| i.mfs.len()).sum();
        if !default_output.is_finite() {
            return Err(BuildError::param(
                "default_output",
                "`default_output` must be a finite number",
            ));
        }
        Ok(Self {
            inputs,
            terms,
            term_ends,
            arity,
            n_degrees,
            consequents,
            and,
            weighted_average: defuzz == Defuzz::WeightedAverage,
            vector_port: ports == InputPorts::Vector,
            default_output,
        })
    }

    /// The output for the raw inputs `u(k)`, k = 0…N−1 (before gains and saturation).
    pub fn evaluate(&self, u: impl Fn(usize) -> f64) -> f64 {
        // The degrees live on the stack; a small FIS (the paper's has 9) gets a small array.
        if self.n_degrees <= 16 {
            self.evaluate_in::<16>(u)
        } else {
            self.evaluate_in::<{ MAX_INPUTS * MAX_MFS }>(u)
        }
    }

    /// [`Sugeno::evaluate`] with the membership degrees in an array of `N ≥ n_degrees`.
    #[inline]
    fn evaluate_in<const N: usize>(&self, u: impl Fn(usize) -> f64) -> f64 {
        let mut mu = [0.0; N];
        let mut degrees = mu.iter_mut();
        for (k, input) in self.inputs.iter().enumerate() {
            let x = (input.gain * u(k)).clamp(input.low, input.high);
            // The MFs first: `zip` stops on them without taking a slot from `degrees`.
            for (mf, degree) in input.mfs.iter().zip(degrees.by_ref()) {
                *degree = mf.degree(x);
            }
        }
        let (sum_w, sum_wz) = match self.and {
            And::Prod => self.fire(&mu, |w, m| w * m),
            And::Min => self.fire(&mu, f64::min),
        };
        if sum_w == 0.0 {
            self.default_output
        } else if self.weighted_average {
            sum_wz / sum_w
        } else {
            sum_wz
        }
    }

    /// Σ w_r and Σ w_r z_r over the rules, each weight folded from 1 by `and` over its
    /// membership degrees in input order.
    #[inline]
    fn fire<const N: usize>(&self, mu: &[f64; N], and: impl Fn(f64, f64) -> f64) -> (f64, f64) {
        // Every term index is below n_degrees ≤ N, so `% N` changes nothing (it spares the
        // bounds check).
        let weight = |rule: &[u8]| {
            rule.iter()
                .fold(1.0, |w, &i| and(w, mu[usize::from(i) % N]))
        };
        let sums = |(sum_w, sum_wz): (f64, f64), (rule, z): (&[u8], &f64)| {
            let w = weight(rule);
            (sum_w + w, sum_wz + w * z)
        };
        // Rules of one length (the usual full table) go by fixed-size chunks, which unroll.
        let uniform = |n: usize| {
            self.terms
                .chunks_exact(n)
                .zip(&self.consequents)
                .fold((0.0, 0.0), sums)
        };
        match self.arity {
            Some(2) => uniform(2),
            Some(3) => uniform(3),
            Some(n) => uniform(n),
            None => {
                let starts = std::iter::once(0).chain(self.term_ends.iter().copied());
                starts
                    .zip(&self.term_ends)
                    .map(|(start, &end)| &self.terms[start..end])
                    .zip(&self.consequents)
                    .fold((0.0, 0.0), sums)
            }
        }
    }
}

impl Block for Sugeno {
    fn spec(&self) -> BlockSpec {
        const DOC: &str = "FIS input (multiplied by its gain, then saturated to its range)";
        let inputs = if self.vector_port {
            vec![PortSpec::new(
                "in",
                self.inputs.len(),
                "-",
                "all FIS inputs, in declaration order",
            )]
        } else {
            (1..=self.inputs.len())
                .map(|k| PortSpec::scalar(format!("in{k}"), "-", DOC))
                .collect()
        };
        BlockSpec::function(
            inputs,
            vec![PortSpec::scalar("out", "-", "defuzzified output")],
        )
    }

    /// [`Sugeno::evaluate`] as arithmetic: the degrees, then the rules in order.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], inputs: &[Num]) -> Option<Vec<Num>> {
        let mut degrees = Vec::with_capacity(self.n_degrees);
        for (input, &u) in self.inputs.iter().zip(inputs) {
            let gain = e.constant(input.gain);
            let scaled = e.mul(gain, u);
            let x = e.clamp(scaled, input.low, input.high);
            degrees.extend(input.mfs.iter().map(|mf| mf.emit(e, x)));
        }
        let and = match self.and {
            And::Prod => Binary::Mul,
            And::Min => Binary::Min,
        };
        let zero = e.constant(0.0);
        let (mut sum_w, mut sum_wz) = (zero, zero);
        let starts = std::iter::once(0).chain(self.term_ends.iter().copied());
        for ((start, &end), &z) in starts.zip(&self.term_ends).zip(&self.consequents) {
            let mut w = e.constant(1.0);
            for &i in &self.terms[start..end] {
                w = e.binary(and, w, degrees[usize::from(i)]);
            }
            sum_w = e.binary(Binary::Add, sum_w, w);
            let z = e.constant(z);
            let wz = e.binary(Binary::Mul, w, z);
            sum_wz = e.binary(Binary::Add, sum_wz, wz);
        }
        let value = if self.weighted_average {
            e.binary(Binary::Div, sum_wz, sum_w)
        } else {
            sum_wz
        };
        let none_fired = e.binary(Binary::Eq, sum_w, zero);
        let default = e.constant(self.default_output);
        Some(vec![e.select(none_fired, default, value)])
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let u = &ctx.u;
        let out = if self.vector_port {
            let v = u.port(0);
            self.evaluate(|k| v[k])
        } else {
            self.evaluate(|k| u.scalar(k))
        };
        y.set(0, out);
        Ok(())
    }
}

fn build_fuzzy_sugeno(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Sugeno::from_params(p)?))
}

/// A name usable as a rule token: non-empty, no whitespace, not a reserved word.
fn check_name(param: &str, what: &str, name: &str) -> Result<(), BuildError> {
    if name.is_empty() || name.chars().any(char::is_whitespace) || name.contains("->") {
        Err(BuildError::param(
            param,
            format!("{what} `{name}` must be one word (no spaces or `->`)"),
        ))
    } else if matches!(name, "*" | "any" | "-") {
        Err(BuildError::param(
            param,
            format!("{what} `{name}` is reserved (`*`, `any` and `-` mark don't-care and no-rule)"),
        ))
    } else {
        Ok(())
    }
}

/// One input as written under `inputs`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct InputDecl {
    name: String,
    gain: Option<Numeric>,
    range: Option<[Numeric; 2]>,
    mfs: Ordered<MfDecl>,
}

/// The inputs from `inputs`: names checked, numbers evaluated in `p`'s scope, MFs built.
fn read_inputs(decls: Vec<InputDecl>, p: &Params) -> Result<Vec<FisInput>, BuildError> {
    let err = |msg: String| BuildError::param("inputs", msg);
    if decls.is_empty() || decls.len() > MAX_INPUTS {
        return Err(err(format!(
            "`inputs` must list 1 to {MAX_INPUTS} inputs, found {}",
            decls.len()
        )));
    }
    let mut inputs: Vec<FisInput> = Vec::with_capacity(decls.len());
    for (k, decl) in decls.into_iter().enumerate() {
        let name = decl.name;
        check_name("inputs", "input name", &name)?;
        if inputs.iter().any(|i| i.name == name) {
            return Err(err(format!("inputs[{k}]: the name `{name}` is used twice")));
        }
        let number =
            |x: &Numeric, field: &str| x.value(p, &format!("inputs[{k}].{field}")).map_err(err);
        let gain = decl.gain.as_ref().map_or(Ok(1.0), |g| number(g, "gain"))?;
        let (low, high) = match &decl.range {
            None => (f64::NEG_INFINITY, f64::INFINITY),
            Some([lo, hi]) => {
                let (lo, hi) = (number(lo, "range[0]")?, number(hi, "range[1]")?);
                if lo >= hi {
                    return Err(err(format!(
                        "inputs[{k}] (`{name}`): `range` must be [lo, hi] with lo < hi, found [{lo}, {hi}]"
                    )));
                }
                (lo, hi)
            }
        };
        if decl.mfs.is_empty() || decl.mfs.len() > MAX_MFS {
            return Err(err(format!(
                "inputs[{k}] (`{name}`): `mfs` must hold 1 to {MAX_MFS} membership functions, found {}",
                decl.mfs.len()
            )));
        }
        let mut mfs = Vec::with_capacity(decl.mfs.len());
        for (mf_name, mf) in &decl.mfs {
            let at = format!("inputs[{k}].mfs.{mf_name}");
            check_name(
                "inputs",
                &format!("inputs[{k}] (`{name}`): MF name"),
                mf_name,
            )?;
            let points = (mf.points.iter().enumerate())
                .map(|(i, x)| number(x, &format!("mfs.{mf_name}[{}]", i + 1)))
                .collect::<Result<Vec<f64>, _>>()?;
            mfs.push(Membership::new(&mf.shape, &points).map_err(|e| err(format!("`{at}`: {e}")))?);
        }
        inputs.push(FisInput {
            name,
            gain,
            low,
            high,
            mf_names: decl.mfs.into_keys().collect(),
            mfs,
        });
    }
    Ok(inputs)
}

/// The singletons from `outputs`, in file order, evaluated in `p`'s scope.
fn read_outputs(decls: Ordered<Numeric>, p: &Params) -> Result<IndexMap<String, f64>, BuildError> {
    let err = |msg: String| BuildError::param("outputs", msg);
    if decls.is_empty() {
        return Err(err("`outputs` must be a non-empty map NAME: value".into()));
    }
    decls
        .into_iter()
        .map(|(name, x)| {
            check_name("outputs", "output name", &name)?;
            let z = x.value(p, &format!("outputs.{name}")).map_err(err)?;
            Ok((name, z))
        })
        .collect()
}

/// The rules being read, checked against the inputs and outputs.
struct RuleTable<'a> {
    inputs: &'a [FisInput],
    outputs: &'a IndexMap<String, f64>,
    antecedents: Vec<u8>,
    consequents: Vec<f64>,
}

impl RuleTable<'_> {
    fn parse(&mut self, value: &ParamValue) -> Result<(), BuildError> {
        let items = match value {
            ParamValue::List(items) if !items.is_empty() => items,
            other => {
                return Err(BuildError::param(
                    "rules",
                    format!(
                        "`rules` must be a non-empty list (rule strings or a nested table), found {}",
                        other.shape()
                    ),
                ));
            }
        };
        let is_rule_string = |v: &ParamValue| v.as_text().is_some_and(|s| s.contains("->"));
        if items.iter().any(is_rule_string) {
            for (r, item) in items.iter().enumerate() {
                match item.as_text() {
                    Some(s) if s.contains("->") => self.rule_string(r, s)?,
                    _ => {
                        return Err(BuildError::param(
                            "rules",
                            format!(
                                "rules[{r}] must be a rule string `MF MF … -> OUTPUT` like the others, found {}",
                                item.shape()
                            ),
                        ));
                    }
                }
            }
        } else {
            let mut path = Vec::new();
            self.nested(value, &mut path)?;
        }
        if self.consequents.is_empty() {
            return Err(BuildError::param("rules", "`rules` holds no rule"));
        }
        Ok(())
    }

    fn output(&self, at: &str, name: &str) -> Result<f64, BuildError> {
        self.outputs.get(name).copied().ok_or_else(|| {
            BuildError::param(
                "rules",
                format!(
                    "{at}: unknown output `{name}`{}; outputs are {}",
                    did_you_mean(name, self.outputs.keys().map(String::as_str)),
                    join(self.outputs.keys())
                ),
            )
        })
    }

    fn rule_string(&mut self, r: usize, text: &str) -> Result<(), BuildError> {
        let at = format!("rules[{r}] (`{text}`)");
        let (lhs, rhs) = text.split_once("->").unwrap_or((text, ""));
        let tokens: Vec<&str> = lhs.split_whitespace().collect();
        let n = self.inputs.len();
        if tokens.len() != n {
            return Err(BuildError::param(
                "rules",
                format!(
                    "{at} names {} MFs, the FIS has {n} inputs (one MF or `*` per input)",
                    tokens.len()
                ),
            ));
        }
        let rhs_tokens: Vec<&str> = rhs.split_whitespace().collect();
        let &[out] = rhs_tokens.as_slice() else {
            return Err(BuildError::param(
                "rules",
                format!("{at} must name exactly one output after `->`"),
            ));
        };
        let mut antecedent = Vec::with_capacity(n);
        for (input, token) in self.inputs.iter().zip(tokens) {
            if matches!(token, "*" | "any") {
                antecedent.push(ANY);
                continue;
            }
            let j = input
                .mf_names
                .iter()
                .position(|m| m == token)
                .ok_or_else(|| {
                    BuildError::param(
                        "rules",
                        format!(
                            "{at}: input `{}` has no MF `{token}`{}; its MFs are {}",
                            input.name,
                            did_you_mean(token, input.mf_names.iter().map(String::as_str)),
                            join(&input.mf_names)
                        ),
                    )
                })?;
            antecedent.push(j as u8);
        }
        if let Some(d) = self
            .antecedents
            .chunks_exact(n)
            .position(|rule| rule == antecedent.as_slice())
        {
            return Err(BuildError::param(
                "rules",
                format!("{at} repeats the antecedent of rules[{d}] (duplicate rule)"),
            ));
        }
        let z = self.output(&at, out)?;
        self.antecedents.extend(antecedent);
        self.consequents.push(z);
        Ok(())
    }

    fn nested(&mut self, value: &ParamValue, path: &mut Vec<usize>) -> Result<(), BuildError> {
        let at = || {
            format!(
                "rules{}",
                path.iter().map(|i| format!("[{i}]")).collect::<String>()
            )
        };
        let depth = path.len();
        if depth == self.inputs.len() {
            let name = value.as_text().ok_or_else(|| {
                BuildError::param("rules", format!("{} must be an output name (the table nests one level per input, {} levels), found {}", at(), self.inputs.len(), value.shape()))
            })?;
            if name != "-" {
                let z = self.output(&at(), name)?;
                self.antecedents.extend(path.iter().map(|&j| j as u8));
                self.consequents.push(z);
            }
            return Ok(());
        }
        let input = &self.inputs[depth];
        match value {
            ParamValue::List(items) if items.len() == input.mfs.len() => {
                for (j, item) in items.iter().enumerate() {
                    path.push(j);
                    self.nested(item, path)?;
                    path.pop();
                }
                Ok(())
            }
            ParamValue::List(items) => Err(BuildError::param(
                "rules",
                format!(
                    "{} has {} entries; input {} (`{}`) has {} MFs ({})",
                    at(),
                    items.len(),
                    depth + 1,
                    input.name,
                    input.mfs.len(),
                    join(&input.mf_names)
                ),
            )),
            other => Err(BuildError::param(
                "rules",
                format!(
                    "{} must be a list over the MFs of input {} (`{}`), found {} (the table nests one level per input)",
                    at(),
                    depth + 1,
                    input.name,
                    other.shape()
                ),
            )),
        }
    }
}

fn join<'a>(names: impl IntoIterator<Item = &'a String>) -> String {
    names
        .into_iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{num, parse_literal, text};
    use crate::blocks::testing::{build, build_error, outputs};

    const MF3: &str = "{N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [tri, 0, 1, 2]}";
    const GAINS: [f64; 3] = [2.0, 2.0, 1.0 / 7.0];
    /// MODEL.md §6 as RULE[X1][X2][X3], singleton indices 1…5.
    const TABLE: [[[usize; 3]; 3]; 3] = [
        [[5, 4, 3], [1, 1, 1], [1, 1, 2]],
        [[4, 1, 1], [1, 1, 1], [1, 1, 4]],
        [[2, 1, 1], [1, 1, 1], [3, 4, 5]],
    ];

    fn yaml(s: &str) -> ParamValue {
        parse_literal(s).unwrap()
    }

    fn paper_inputs() -> ParamValue {
        let inputs: Vec<String> = GAINS
            .iter()
            .enumerate()
            .map(|(k, g)| {
                format!(
                    "{{name: X{}, gain: {g:?}, range: [-1, 1], mfs: {MF3}}}",
                    k + 1
                )
            })
            .collect();
        yaml(&format!("[{}]", inputs.join(", ")))
    }

    fn string_rules() -> ParamValue {
        let names = ["N", "Z", "P"];
        let mut rules = Vec::new();
        for (i, plane) in TABLE.iter().enumerate() {
            for (j, row) in plane.iter().enumerate() {
                for (k, out) in row.iter().enumerate() {
                    rules.push(text(&format!(
                        "{} {} {} -> I{out}",
                        names[i], names[j], names[k]
                    )));
                }
            }
        }
        ParamValue::List(rules)
    }

    fn paper(rules: ParamValue) -> Vec<(&'static str, ParamValue)> {
        vec![
            ("inputs", paper_inputs()),
            ("outputs", yaml(PAPER_OUTPUTS)),
            ("rules", rules),
        ]
    }

    fn sugeno(given: Vec<(&str, ParamValue)>) -> Sugeno {
        Sugeno::from_params(&FUZZY_SUGENO.params_with(given, false).unwrap()).unwrap()
    }

    /// The FIS output for raw inputs, through the block's ports.
    fn run(block: &dyn Block, u: [f64; 3]) -> f64 {
        outputs(block, &[&[u[0]], &[u[1]], &[u[2]]], (0.0, 0.0))[0][0]
    }

    /// Raw inputs giving the scaled values `s`.
    fn raw(s: [f64; 3]) -> [f64; 3] {
        [s[0] / GAINS[0], s[1] / GAINS[1], s[2] / GAINS[2]]
    }

    #[test]
    fn each_rule_fires_alone_at_its_peaks() {
        let block = build(&FUZZY_SUGENO, paper(yaml(PAPER_RULES)));
        let peaks = [-1.0, 0.0, 1.0];
        for (i, plane) in TABLE.iter().enumerate() {
            for (j, row) in plane.iter().enumerate() {
                for (k, &out) in row.iter().enumerate() {
                    let u = run(&*block, raw([peaks[i], peaks[j], peaks[k]]));
                    assert!(
                        (u - 0.25 * (out - 1) as f64).abs() < 1e-15,
                        "rule [{i}][{j}][{k}]: {u}"
                    );
                }
            }
        }
    }

    #[test]
    fn paper_check_values() {
        let block = build(&FUZZY_SUGENO, paper(yaml(PAPER_RULES)));
        assert!((run(&*block, [-0.5, -0.5, -7.0]) - 1.0).abs() < 1e-15);
        let u = run(&*block, raw([-0.5, -0.5, -0.5]));
        assert!(
            (u - 0.3125).abs() < 1e-15 && (1.8 * u - 0.5625).abs() < 1e-15,
            "{u}"
        );
        let u = run(&*block, raw([0.0, -1.0, -1.0]));
        assert!(
            (u - 0.75).abs() < 1e-15 && (1.8 * u - 1.35).abs() < 1e-15,
            "{u}"
        );
        // The catalogue example is the same controller.
        let example = FUZZY_SUGENO.example().unwrap();
        assert!((run(&*example, [-0.5, -0.5, -7.0]) - 1.0).abs() < 1e-15);
        assert!((run(&*example, raw([-0.5, -0.5, -0.5])) - 0.3125).abs() < 1e-15);
    }

    #[test]
    fn inputs_saturate_at_their_range() {
        let block = build(&FUZZY_SUGENO, paper(yaml(PAPER_RULES)));
        for s in [
            [-3.0, -1.7, -40.0],
            [2.0, 5.0, 1.5],
            [-1.2, 0.3, 9.0],
            [0.6, -8.0, -0.4],
        ] {
            let clamped = s.map(|v: f64| v.clamp(-1.0, 1.0));
            assert_eq!(run(&*block, raw(s)), run(&*block, raw(clamped)), "{s:?}");
        }
        // Without a range the input runs off every MF and no rule fires.
        let free = yaml(&format!("[{{name: X, mfs: {MF3}}}]"));
        let block = build(
            &FUZZY_SUGENO,
            vec![
                ("inputs", free),
                ("outputs", yaml(PAPER_OUTPUTS)),
                ("rules", yaml("[I1, I3, I5]")),
                ("default_output", num(-1.0)),
            ],
        );
        assert_eq!(outputs(&*block, &[&[0.5]], (0.0, 0.0))[0][0], 0.75);
        assert_eq!(outputs(&*block, &[&[3.0]], (0.0, 0.0))[0][0], -1.0);
    }

    #[test]
    fn both_rule_formats_give_the_same_fis() {
        let nested = sugeno(paper(yaml(PAPER_RULES)));
        let listed = sugeno(paper(string_rules()));
        assert_eq!(nested, listed);
        let (a, b) = (
            build(&FUZZY_SUGENO, paper(yaml(PAPER_RULES))),
            build(&FUZZY_SUGENO, paper(string_rules())),
        );
        let mut rng = crate::blocks::testing::Rng::new(11);
        for _ in 0..200 {
            let u = [
                rng.uniform(-0.7, 0.7),
                rng.uniform(-0.7, 0.7),
                rng.uniform(-9.0, 9.0),
            ];
            assert_eq!(run(&*a, u), run(&*b, u));
        }
    }

    #[test]
    fn the_emitted_arithmetic_is_the_evaluation_bit_for_bit() {
        let two = "[{name: A, gain: 0.7, range: [-1, 1], mfs: {N: [trap, -3, -2, -1, 0], Z: [gauss, 0.4, 0.1], P: [tri, 0, 1, 2]}}, \
                   {name: B, mfs: {N: [tri, -2, -1, 0], Z: [tri, -1, 0, 1], P: [trap, 0, 0.5, 1, 3]}}]";
        let systems = [
            paper(yaml(PAPER_RULES)),
            vec![
                ("inputs", yaml(two)),
                ("outputs", yaml("{lo: -1, mid: 0.3, hi: 10}")),
                ("rules", yaml("['N * -> lo', 'Z P -> mid', 'P any -> hi']")),
                ("and", text("min")),
                ("default_output", num(0.125)),
            ],
            vec![
                ("inputs", yaml(two)),
                ("outputs", yaml("{lo: -1, hi: 10}")),
                ("rules", yaml("['N N -> lo', 'P Z -> hi']")),
                ("defuzz", text("wtsum")),
            ],
        ];
        let grid = [
            -9.0,
            -1.5,
            -1.0,
            -0.7,
            -0.2,
            0.0,
            0.1,
            0.45,
            1.0,
            1.3,
            2.5,
            f64::NAN,
        ];
        for given in systems {
            let fis = sugeno(given);
            let n = fis.inputs.len();
            for (i, &a) in grid.iter().enumerate() {
                for &b in &grid[i % 3..] {
                    let u = [a, b, a - b][..n].to_vec();
                    let (mut e, handles) = crate::blocks::emit::Evaluate::new(0.0, 0.0, &u);
                    let out = fis.emit(&mut e, &[], &handles).unwrap();
                    let emitted = e.value(out[0]);
                    let evaluated = fis.evaluate(|k| u[k]);
                    assert_eq!(
                        emitted.to_bits(),
                        evaluated.to_bits(),
                        "{u:?}: {emitted} against {evaluated}"
                    );
                }
            }
        }
    }

    #[test]
    fn operators_wildcards_and_the_vector_port() {
        let one = yaml(&format!(
            "[{{name: A, mfs: {MF3}}}, {{name: B, mfs: {MF3}}}]"
        ));
        let outs = yaml("{lo: 0, hi: 10}");
        let rules = yaml("['N * -> lo', 'P any -> hi']");
        let block = build(
            &FUZZY_SUGENO,
            vec![
                ("inputs", one.clone()),
                ("outputs", outs.clone()),
                ("rules", rules.clone()),
            ],
        );
        // A = −0.5: N 0.5, B ignored → only the first rule, weight 0.5 → wtaver 0.
        assert_eq!(outputs(&*block, &[&[-0.5], &[7.0]], (0.0, 0.0))[0][0], 0.0);
        let sum = build(
            &FUZZY_SUGENO,
            vec![
                ("inputs", one.clone()),
                ("outputs", outs.clone()),
                ("rules", rules.clone()),
                ("defuzz", text("wtsum")),
            ],
        );
        assert_eq!(outputs(&*sum, &[&[0.25], &[0.0]], (0.0, 0.0))[0][0], 2.5);
        let min_rules = yaml("['P P -> hi', 'Z Z -> lo']");
        let prod = build(
            &FUZZY_SUGENO,
            vec![
                ("inputs", one.clone()),
                ("outputs", outs.clone()),
                ("rules", min_rules.clone()),
                ("defuzz", text("wtsum")),
            ],
        );
        let min = build(
            &FUZZY_SUGENO,
            vec![
                ("inputs", one.clone()),
                ("outputs", outs.clone()),
                ("rules", min_rules),
                ("defuzz", text("wtsum")),
                ("and", text("min")),
            ],
        );
        assert!((outputs(&*prod, &[&[0.5], &[0.8]], (0.0, 0.0))[0][0] - 4.0).abs() < 1e-12);
        assert!((outputs(&*min, &[&[0.5], &[0.8]], (0.0, 0.0))[0][0] - 5.0).abs() < 1e-12);
        let vector = build(
            &FUZZY_SUGENO,
            vec![
                ("inputs", one),
                ("outputs", outs),
                ("rules", rules),
                ("ports", text("vector")),
            ],
        );
        let spec = vector.spec();
        assert_eq!((spec.inputs.len(), spec.inputs[0].name.as_str()), (1, "in"));
        assert_eq!(outputs(&*vector, &[&[0.25, 0.0]], (0.0, 0.0))[0][0], 10.0);
        assert_eq!(
            block
                .spec()
                .inputs
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>(),
            ["in1", "in2"]
        );
    }

    /// Parameters, the parameter blamed, a phrase the message must hold.
    type BadCase = (Vec<(&'static str, ParamValue)>, &'static str, &'static str);

    #[test]
    fn bad_tables_are_refused_naming_the_entry() {
        let cases: Vec<BadCase> = vec![
            (
                paper(yaml("['N N Q -> I5']")),
                "rules",
                "input `X3` has no MF `Q`",
            ),
            (
                paper(yaml("['N N -> I5']")),
                "rules",
                "rules[0] (`N N -> I5`) names 2 MFs",
            ),
            (
                paper(yaml("['N N N -> I5', 'Z Z Z -> I1', 'N N N -> I4']")),
                "rules",
                "rules[2] (`N N N -> I4`) repeats the antecedent of rules[0]",
            ),
            (
                paper(yaml("['N N N -> I9']")),
                "rules",
                "unknown output `I9`",
            ),
            (
                paper(yaml("['N N N -> I5', 'Z Z Z']")),
                "rules",
                "rules[1] must be a rule string",
            ),
            (
                paper(yaml(
                    "[[[I5, I4, I3], [I1, I1], [I1, I1, I2]], [[I4, I1, I1], [I1, I1, I1], [I1, I1, I4]], [[I2, I1, I1], [I1, I1, I1], [I3, I4, I5]]]",
                )),
                "rules",
                "rules[0][1] has 2 entries",
            ),
            (
                paper(yaml(
                    "[[[I5, I4, I3], [I1, I1, I1], [I1, I1, I2]], [[I4, I1, I1], [I1, I6, I1], [I1, I1, I4]], [[I2, I1, I1], [I1, I1, I1], [I3, I4, I5]]]",
                )),
                "rules",
                "rules[1][1][1]: unknown output `I6`",
            ),
            (
                paper(yaml("[I1, I2, I3]")),
                "rules",
                "rules[0] must be a list over the MFs of input 2",
            ),
            (
                vec![
                    ("inputs", yaml("[{name: X, mfs: {N: [tri, 0, -1, 1]}}]")),
                    ("outputs", yaml(PAPER_OUTPUTS)),
                    ("rules", yaml("[I1]")),
                ],
                "inputs",
                "`inputs[0].mfs.N`: `tri` points must be sorted",
            ),
            (
                vec![
                    ("inputs", yaml("[{name: X, mfs: {N: [tri, a, 0, 1]}}]")),
                    ("outputs", yaml(PAPER_OUTPUTS)),
                    ("rules", yaml("[I1]")),
                ],
                "inputs",
                "`inputs[0].mfs.N[1]`: unknown name `a`",
            ),
            (
                vec![
                    (
                        "inputs",
                        yaml("[{name: X, gian: 2, mfs: {N: [tri, -1, 0, 1]}}]"),
                    ),
                    ("outputs", yaml(PAPER_OUTPUTS)),
                    ("rules", yaml("[I1]")),
                ],
                "inputs",
                "`inputs[0].gian`: unknown field `gian`, expected one of `name`, `gain`, `range`, `mfs`",
            ),
            (
                vec![
                    (
                        "inputs",
                        yaml("[{name: X, range: [1, -1], mfs: {N: [tri, -1, 0, 1]}}]"),
                    ),
                    ("outputs", yaml(PAPER_OUTPUTS)),
                    ("rules", yaml("[I1]")),
                ],
                "inputs",
                "lo < hi",
            ),
            (
                vec![
                    ("inputs", paper_inputs()),
                    ("outputs", yaml("{I1: 0, I2: x}")),
                    ("rules", yaml(PAPER_RULES)),
                ],
                "outputs",
                "`outputs.I2`: unknown name `x`",
            ),
        ];
        for (given, param, needle) in cases {
            let err = build_error(&FUZZY_SUGENO, given);
            assert_eq!(err.param.as_deref(), Some(param), "{}", err.message);
            assert!(
                err.message.contains(needle),
                "expected `{needle}` in: {}",
                err.message
            );
        }
    }

    #[test]
    fn oversized_systems_are_refused() {
        let nine: Vec<String> = (0..9)
            .map(|k| format!("{{name: X{k}, mfs: {{A: [tri, 0, 1, 2]}}}}"))
            .collect();
        let err = build_error(
            &FUZZY_SUGENO,
            vec![
                ("inputs", yaml(&format!("[{}]", nine.join(", ")))),
                ("outputs", yaml(PAPER_OUTPUTS)),
                ("rules", yaml("['A A A A A A A A A -> I1']")),
            ],
        );
        assert!(err.message.contains("1 to 8 inputs"), "{}", err.message);
        let mfs: Vec<String> = (0..9)
            .map(|k| format!("M{k}: [tri, {k}, {}, {}]", k + 1, k + 2))
            .collect();
        let err = build_error(
            &FUZZY_SUGENO,
            vec![
                (
                    "inputs",
                    yaml(&format!("[{{name: X, mfs: {{{}}}}}]", mfs.join(", "))),
                ),
                ("outputs", yaml(PAPER_OUTPUTS)),
                ("rules", yaml("['M0 -> I1']")),
            ],
        );
        assert!(
            err.message.contains("1 to 8 membership functions"),
            "{}",
            err.message
        );
    }
}
