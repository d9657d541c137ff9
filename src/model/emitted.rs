//! The forms a structure's blocks emitted when a first case of a sweep was lowered, kept for
//! its later cases: a block a case shares with an earlier one (the same built block, see
//! [`crate::diagram::resolve::Built`]) emits what it emitted then, numbers included, so its
//! formula is not emitted again.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::accel::program::Instr;
use crate::blocks::Block;

/// Which of a block's forms: a task's, or the block's derivatives alone.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(super) enum Form {
    /// The task of `block` that writes `ports` (and computes the derivatives).
    Task {
        block: usize,
        ports: std::ops::Range<usize>,
        derivatives: bool,
    },
    /// The derivatives of block `b`, in the plan's separate pass.
    Derivatives(usize),
}

/// The forms of one structure's blocks, by form and whether the run held modes.
#[derive(Debug, Default)]
pub struct EmittedForms(Mutex<HashMap<(Form, bool), Kept>>);

/// One block's form as emitted: by which block, its instructions (none: it has no form)
/// reading their numbers from place `at` of the table, and those numbers.
#[derive(Debug)]
struct Kept {
    block: Arc<dyn Block>,
    instrs: Option<Vec<Instr>>,
    at: usize,
    numbers: Vec<f64>,
}

impl EmittedForms {
    /// The form `form` of `block` (in a run that holds modes when `holds_modes`), its numbers
    /// appended to `consts` (none when it has no form): as kept when this same block emitted
    /// it, else as `emit` makes it, then kept.
    pub(super) fn form(
        &self,
        form: &Form,
        holds_modes: bool,
        block: &Arc<dyn Block>,
        consts: &mut Vec<f64>,
        emit: impl FnOnce(&mut Vec<f64>) -> Option<Vec<Instr>>,
    ) -> Option<Vec<Instr>> {
        let key = (form.clone(), holds_modes);
        let mark = consts.len();
        if let Ok(kept) = self.0.lock()
            && let Some(k) = kept.get(&key).filter(|k| Arc::ptr_eq(&k.block, block))
        {
            consts.extend_from_slice(&k.numbers);
            // the same place, unless an earlier form of this case has more or fewer numbers
            return k.instrs.as_ref().map(|instrs| {
                if mark == k.at {
                    instrs.clone()
                } else {
                    instrs
                        .iter()
                        .map(|i| i.with_numbers_at(k.at, mark))
                        .collect()
                }
            });
        }
        let instrs = emit(consts);
        if instrs.is_none() {
            consts.truncate(mark);
        }
        let kept = Kept {
            block: block.clone(),
            instrs: instrs.clone(),
            at: mark,
            numbers: consts[mark..].to_vec(),
        };
        if let Ok(mut all) = self.0.lock() {
            all.insert(key, kept);
        }
        instrs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::program::FormulaOp;
    use crate::blocks::testing::build;

    fn gain() -> Arc<dyn Block> {
        Arc::from(build(&crate::blocks::math::GAIN, vec![]))
    }

    /// A form reading two numbers from place `at` on.
    fn formula(at: usize) -> Vec<Instr> {
        let ops = vec![
            FormulaOp::Const(at),
            FormulaOp::Const(at + 1),
            FormulaOp::Binary(crate::blocks::emit::Binary::Add, 0, 1),
        ];
        vec![Instr::formula(ops, vec![(0, 2)], Vec::new())]
    }

    #[test]
    fn the_same_block_takes_its_form_and_numbers_over_wherever_its_numbers_start() {
        let forms = EmittedForms::default();
        let form = Form::Derivatives(3);
        let block = gain();
        let emit = |consts: &mut Vec<f64>| {
            let at = consts.len();
            consts.extend([2.0, 5.0]);
            Some(formula(at))
        };
        let mut first = vec![9.0];
        assert_eq!(
            forms.form(&form, false, &block, &mut first, emit),
            Some(formula(1))
        );
        assert_eq!(first, [9.0, 2.0, 5.0]);
        // taken over at another place of another table: the numbers move with it
        let mut later = vec![7.0, 8.0, 6.0];
        let never = |_: &mut Vec<f64>| -> Option<Vec<Instr>> { panic!("emitted again") };
        assert_eq!(
            forms.form(&form, false, &block, &mut later, never),
            Some(formula(3))
        );
        assert_eq!(later, [7.0, 8.0, 6.0, 2.0, 5.0]);
        // another block, or a run that holds modes, emits its own
        let mut other = Vec::new();
        let none = |consts: &mut Vec<f64>| {
            consts.push(1.0);
            None
        };
        assert_eq!(forms.form(&form, false, &gain(), &mut other, none), None);
        assert!(other.is_empty(), "a form that is none leaves no numbers");
        assert_eq!(
            forms.form(&form, true, &block, &mut other, emit),
            Some(formula(0))
        );
    }
}
