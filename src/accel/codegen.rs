//! Machine code for a [`Program`], by Cranelift.
//!
//! Each program becomes one function `fn(frame: *const Frame) -> u32` (0: fine, 1: the
//! evaluation failed and the interpreter's reference evaluation must find out why). A value
//! written in the function stays in a register for its later readers; only the buffer writes
//! remain. Every call (a block through the engine, a library function) goes through a pointer
//! in the frame's [`Helpers`], so the code holds no address: it is position-independent and
//! can be cached on disk and mapped again by another process (`super::cache`).

use cranelift_codegen::control::ControlPlane;
use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{
    AbiParam, Block as IrBlock, Function, InstBuilder, MemFlagsData, SigRef, Signature,
    UserFuncName, Value, types,
};
use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};

use super::program::{FormulaOp, Instr, Program};
use super::runtime::{Frame, Helpers};
use crate::blocks::FoldOp;
use crate::blocks::emit::{Binary, Unary};

/// The host's code generator, with the settings every program is compiled with (made once
/// per process).
pub fn host_isa() -> Result<&'static OwnedTargetIsa, String> {
    static ISA: std::sync::OnceLock<Result<OwnedTargetIsa, String>> = std::sync::OnceLock::new();
    ISA.get_or_init(make_host_isa)
        .as_ref()
        .map_err(Clone::clone)
}

fn make_host_isa() -> Result<OwnedTargetIsa, String> {
    let mut flags = settings::builder();
    for (name, value) in [
        ("opt_level", "speed"),
        ("enable_probestack", "true"),
        ("probestack_strategy", "inline"),
        ("unwind_info", "false"),
    ] {
        flags
            .set(name, value)
            .map_err(|e| format!("code generator setting {name}: {e}"))?;
    }
    let isa = cranelift_native::builder()
        .map_err(|e| format!("no code generator for this machine ({e})"))?;
    isa.finish(settings::Flags::new(flags))
        .map_err(|e| format!("code generator: {e}"))
}

/// What identifies the code generator: the part of the cache key that is not the program.
pub fn target_key(isa: &OwnedTargetIsa) -> String {
    let isa_flags: Vec<String> = isa.isa_flags().iter().map(|v| v.to_string()).collect();
    format!("{} {} [{}]", isa.triple(), isa.flags(), isa_flags.join(" "))
}

/// The machine code of `program`, which must need no relocation; with `constants`, the
/// numbers of the table are written into the code instead of read from the frame.
pub fn compile(
    program: &Program,
    constants: Option<&[f64]>,
    isa: &OwnedTargetIsa,
) -> Result<Vec<u8>, String> {
    let pointer = isa.pointer_type();
    let call_conv = isa.default_call_conv();
    let mut sig = Signature::new(call_conv);
    sig.params.push(AbiParam::new(pointer));
    sig.returns.push(AbiParam::new(types::I32));
    let mut func = Function::with_name_signature(UserFuncName::default(), sig);
    let mut fctx = FunctionBuilderContext::new();
    let builder = FunctionBuilder::new(&mut func, &mut fctx);
    FunctionWriter::new(builder, program, constants, pointer, call_conv)
        .emit(isa.frontend_config());
    let mut ctx = cranelift_codegen::Context::for_function(func);
    let code = ctx
        .compile(&**isa, &mut ControlPlane::default())
        .map_err(|e| {
            // the first line of Cranelift's report (a verifier's list can be long)
            let report = format!("{:?}", e.inner);
            let first: String = report.chars().take(300).collect();
            format!("code generation failed: {first}")
        })?;
    if !code.buffer.relocs().is_empty() {
        return Err("the generated code needs relocations".into());
    }
    Ok(code.code_buffer().to_vec())
}

/// Byte offset of a field of a `#[repr(C)]` struct, as Cranelift wants it.
macro_rules! offset {
    ($ty:ty, $field:ident) => {
        i32::try_from(std::mem::offset_of!($ty, $field)).expect("small struct")
    };
}

/// The pointers and numbers of the frame, loaded once at the function's entry.
struct FrameValues {
    signals: Value,
    x: Value,
    xd: Value,
    dx: Value,
    consts: Value,
    t: Value,
    t_step: Value,
    env: Value,
    helpers: Value,
}

/// Writes one program's function.
struct FunctionWriter<'a> {
    b: FunctionBuilder<'a>,
    program: &'a Program,
    /// The table's numbers, when they are written into the code.
    constants: Option<&'a [f64]>,
    frame: FrameValues,
    /// Each signal's value where this function computed it.
    known: Vec<Option<Value>>,
    /// The sum of `v − v` over the checked values: 0 while they are all finite.
    check: Value,
    fail: IrBlock,
    sig_task: SigRef,
    sig_unary: SigRef,
    sig_binary: SigRef,
}

/// Memory that only this evaluation touches, in bounds and aligned.
fn flags() -> MemFlagsData {
    MemFlagsData::trusted()
}

impl<'a> FunctionWriter<'a> {
    fn new(
        mut b: FunctionBuilder<'a>,
        program: &'a Program,
        constants: Option<&'a [f64]>,
        pointer: types::Type,
        call_conv: cranelift_codegen::isa::CallConv,
    ) -> Self {
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let frame_ptr = b.block_params(entry)[0];
        let mut load = |ty, offset| b.ins().load(ty, flags(), frame_ptr, offset);
        let frame = FrameValues {
            signals: load(pointer, offset!(Frame, signals)),
            x: load(pointer, offset!(Frame, x)),
            xd: load(pointer, offset!(Frame, xd)),
            dx: load(pointer, offset!(Frame, dx)),
            consts: load(pointer, offset!(Frame, consts)),
            t: load(types::F64, offset!(Frame, t)),
            t_step: load(types::F64, offset!(Frame, t_step)),
            env: load(pointer, offset!(Frame, env)),
            helpers: load(pointer, offset!(Frame, helpers)),
        };
        let signature = |params: &[types::Type], ret: types::Type| {
            let mut sig = Signature::new(call_conv);
            sig.params.extend(params.iter().map(|&t| AbiParam::new(t)));
            sig.returns.push(AbiParam::new(ret));
            sig
        };
        let sig_task = b.import_signature(signature(&[pointer, types::I64], types::I32));
        let sig_unary = b.import_signature(signature(&[types::F64], types::F64));
        let sig_binary = b.import_signature(signature(&[types::F64, types::F64], types::F64));
        let check = b.ins().f64const(0.0);
        let fail = b.create_block();
        Self {
            b,
            program,
            constants,
            frame,
            known: vec![None; program.checked.len()],
            check,
            fail,
            sig_task,
            sig_unary,
            sig_binary,
        }
    }

    fn emit(mut self, config: cranelift_codegen::isa::TargetFrontendConfig) {
        for instr in &self.program.instrs {
            self.instr(instr);
        }
        let zero = self.b.ins().f64const(0.0);
        let fine = self.b.ins().fcmp(FloatCC::Equal, self.check, zero);
        let done = self.b.create_block();
        self.b.ins().brif(fine, done, &[], self.fail, &[]);
        self.b.switch_to_block(done);
        let ok = self.b.ins().iconst(types::I32, 0);
        self.b.ins().return_(&[ok]);
        self.b.switch_to_block(self.fail);
        let failed = self.b.ins().iconst(types::I32, 1);
        self.b.ins().return_(&[failed]);
        self.b.seal_all_blocks();
        self.b.finalize(config);
    }

    fn instr(&mut self, instr: &Instr) {
        match *instr {
            Instr::Fold {
                init,
                ref terms,
                out,
            } => {
                let mut acc = self.constant(init);
                for &(op, i) in terms {
                    let u = self.signal(i);
                    acc = match op {
                        FoldOp::Add => self.b.ins().fadd(acc, u),
                        FoldOp::Sub => self.b.ins().fsub(acc, u),
                        FoldOp::Mul => self.b.ins().fmul(acc, u),
                        FoldOp::Div => {
                            self.fail_if_zero(u);
                            self.b.ins().fdiv(acc, u)
                        }
                        FoldOp::Min => self.binary(Binary::Min, acc, u),
                        FoldOp::Max => self.binary(Binary::Max, acc, u),
                    };
                }
                self.write(out, acc);
            }
            Instr::Scale {
                gain,
                from,
                to,
                len,
            } => {
                for k in 0..len {
                    // u · gain: the same product as gain · u, the interpreter's
                    let u = self.signal(from + k);
                    let g = self.constant(gain);
                    let v = self.b.ins().fmul(u, g);
                    self.write(to + k, v);
                }
            }
            Instr::Copy { from, to, len } => {
                for k in 0..len {
                    let v = self.signal(from + k);
                    self.write(to + k, v);
                }
            }
            Instr::Values { from, to, len } => {
                for k in 0..len {
                    let v = self.constant(from + k);
                    self.write(to + k, v);
                }
            }
            Instr::Discrete { from, to, len } => {
                for k in 0..len {
                    let v = self.load(self.frame.xd, from + k);
                    self.write(to + k, v);
                }
            }
            Instr::State { from, to, len } => {
                for k in 0..len {
                    let v = self.load(self.frame.x, from + k);
                    self.write(to + k, v);
                }
            }
            Instr::Formula {
                ref ops,
                ref outputs,
                ref derivatives,
            } => {
                let values = self.formula(ops);
                for &(i, v) in outputs {
                    self.add_check(values[v]);
                    self.write(i, values[v]);
                }
                for &(i, v) in derivatives {
                    self.add_check(values[v]);
                    self.store(self.frame.dx, i, values[v]);
                }
            }
            Instr::Call { task, ref writes } => {
                self.call_engine(offset!(Helpers, task), task);
                for &(start, len) in writes {
                    for i in start..start + len {
                        self.known[i] = None;
                        if self.program.checked[i] {
                            let v = self.signal(i);
                            self.add_check(v);
                            self.known[i] = Some(v);
                        }
                    }
                }
            }
            Instr::CallDerivatives { block } => {
                self.call_engine(offset!(Helpers, derivatives), block);
            }
        }
    }

    /// The values of an emitted formula, in order.
    fn formula(&mut self, ops: &[FormulaOp]) -> Vec<Value> {
        let mut values: Vec<Value> = Vec::with_capacity(ops.len());
        for op in ops {
            let v = match *op {
                FormulaOp::Const(i) => self.constant(i),
                FormulaOp::Signal(i) => self.signal(i),
                FormulaOp::State(i) => self.load(self.frame.x, i),
                FormulaOp::Time => self.frame.t,
                FormulaOp::StepTime => self.frame.t_step,
                FormulaOp::Binary(op, a, b) => self.binary(op, values[a], values[b]),
                FormulaOp::Unary(f, a) => self.unary(f, values[a]),
                FormulaOp::Select(c, a, b) => {
                    let zero = self.b.ins().f64const(0.0);
                    let c = self.b.ins().fcmp(FloatCC::NotEqual, values[c], zero);
                    self.b.ins().select(c, values[a], values[b])
                }
            };
            values.push(v);
        }
        values
    }

    /// A function of the expressions: the machine's where it computes the same bits, else
    /// the Rust one through the helper.
    fn unary(&mut self, f: Unary, x: Value) -> Value {
        match f {
            Unary::Abs => self.b.ins().fabs(x),
            Unary::Sqrt => self.b.ins().sqrt(x),
            Unary::Neg => self.b.ins().fneg(x),
            _ => {
                let callee = self.helper(offset!(Helpers, unary) + 8 * f as i32);
                let inst = self.b.ins().call_indirect(self.sig_unary, callee, &[x]);
                self.b.inst_results(inst)[0]
            }
        }
    }

    /// An operator of the expressions (and a fold's min and max).
    fn binary(&mut self, op: Binary, l: Value, r: Value) -> Value {
        let compare = |cc| Some(cc);
        let cc = match op {
            Binary::Add => return self.b.ins().fadd(l, r),
            Binary::Sub => return self.b.ins().fsub(l, r),
            Binary::Mul => return self.b.ins().fmul(l, r),
            Binary::Div => return self.b.ins().fdiv(l, r),
            Binary::Eq => compare(FloatCC::Equal),
            Binary::Ne => compare(FloatCC::NotEqual),
            Binary::Gt => compare(FloatCC::GreaterThan),
            Binary::Lt => compare(FloatCC::LessThan),
            Binary::Ge => compare(FloatCC::GreaterThanOrEqual),
            Binary::Le => compare(FloatCC::LessThanOrEqual),
            Binary::And | Binary::Or => {
                let zero = self.b.ins().f64const(0.0);
                let a = self.b.ins().fcmp(FloatCC::NotEqual, l, zero);
                let c = self.b.ins().fcmp(FloatCC::NotEqual, r, zero);
                let both = if op == Binary::And {
                    self.b.ins().band(a, c)
                } else {
                    self.b.ins().bor(a, c)
                };
                return self.truth(both);
            }
            // library functions, and Rust's min and max (NaN-ignoring, unlike the machine's)
            Binary::Rem
            | Binary::Pow
            | Binary::Atan2
            | Binary::Hypot
            | Binary::Min
            | Binary::Max => None,
        };
        match cc {
            Some(cc) => {
                let c = self.b.ins().fcmp(cc, l, r);
                self.truth(c)
            }
            None => {
                let callee = self.helper(offset!(Helpers, binary) + 8 * op as i32);
                let inst = self.b.ins().call_indirect(self.sig_binary, callee, &[l, r]);
                self.b.inst_results(inst)[0]
            }
        }
    }

    /// 1.0 where the condition holds, else 0.0.
    fn truth(&mut self, condition: Value) -> Value {
        let one = self.b.ins().f64const(1.0);
        let zero = self.b.ins().f64const(0.0);
        self.b.ins().select(condition, one, zero)
    }

    /// Calls the engine's helper at `offset` for item `index`; a non-zero answer fails.
    fn call_engine(&mut self, offset: i32, index: usize) {
        let callee = self.helper(offset);
        let index = self.b.ins().iconst(types::I64, index as i64);
        let inst = self
            .b
            .ins()
            .call_indirect(self.sig_task, callee, &[self.frame.env, index]);
        let status = self.b.inst_results(inst)[0];
        let next = self.b.create_block();
        self.b.ins().brif(status, self.fail, &[], next, &[]);
        self.b.switch_to_block(next);
    }

    /// Goes to the failure exit when `u` is zero (a fold's division).
    fn fail_if_zero(&mut self, u: Value) {
        let zero = self.b.ins().f64const(0.0);
        let is_zero = self.b.ins().fcmp(FloatCC::Equal, u, zero);
        let next = self.b.create_block();
        self.b.ins().brif(is_zero, self.fail, &[], next, &[]);
        self.b.switch_to_block(next);
    }

    fn helper(&mut self, offset: i32) -> Value {
        let pointer = self.b.func.dfg.value_type(self.frame.helpers);
        self.b
            .ins()
            .load(pointer, flags(), self.frame.helpers, offset)
    }

    fn constant(&mut self, i: usize) -> Value {
        match self.constants {
            Some(values) => self.b.ins().f64const(values[i]),
            None => self.load(self.frame.consts, i),
        }
    }

    fn signal(&mut self, i: usize) -> Value {
        match self.known[i] {
            Some(v) => v,
            None => self.load(self.frame.signals, i),
        }
    }

    /// Writes signal `i`, checking it when the program says so.
    fn write(&mut self, i: usize, v: Value) {
        if self.program.checked[i] {
            self.add_check(v);
        }
        self.store(self.frame.signals, i, v);
        self.known[i] = Some(v);
    }

    fn add_check(&mut self, v: Value) {
        let zero_if_finite = self.b.ins().fsub(v, v);
        self.check = self.b.ins().fadd(self.check, zero_if_finite);
    }

    fn load(&mut self, base: Value, i: usize) -> Value {
        let offset = element_offset(i);
        self.b.ins().load(types::F64, flags(), base, offset)
    }

    fn store(&mut self, base: Value, i: usize, v: Value) {
        let offset = element_offset(i);
        self.b.ins().store(flags(), v, base, offset);
    }
}

/// The byte offset of element `i` of an `f64` array (programs are limited so that it fits).
fn element_offset(i: usize) -> i32 {
    i32::try_from(i * 8).expect("programs index fewer than 2^28 elements")
}
