//! The generated core behind its C ABI: `NAME_init(state*)` and `NAME_step(state*, in*, out*)`,
//! over structs laid out by the C rules ([`Layout`]). The C core and the Rust core's `extern "C"`
//! shim export the same two functions over the same layout, so one loader serves both.

use crate::program::{Field, Program, Scalar};
use libloading::Library;
use std::path::Path;

/// Where each field of a struct lies, by the C layout rules (each field at the next multiple of
/// its alignment, the size rounded up to the largest alignment). An empty struct is the C core's
/// `uint16_t reserved;`.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Byte offset and type of each field, in declaration order.
    pub fields: Vec<(usize, Scalar)>,
    /// Size in bytes.
    pub size: usize,
}

fn size_align(t: Scalar) -> usize {
    match t {
        Scalar::Bool => 1,
        Scalar::U16 => 2,
        Scalar::I32 | Scalar::F32 | Scalar::Fixed(_) => 4,
    }
}

impl Layout {
    /// The layout of a struct with `fields`.
    pub fn of(fields: &[Field]) -> Layout {
        let types: Vec<Scalar> =
            if fields.is_empty() { vec![Scalar::U16] } else { fields.iter().map(|f| f.ty).collect() };
        let (mut at, mut align) = (0usize, 1usize);
        let mut out = Vec::new();
        for t in types {
            let a = size_align(t);
            at = at.next_multiple_of(a);
            out.push((at, t));
            at += a;
            align = align.max(a);
        }
        Layout { fields: if fields.is_empty() { Vec::new() } else { out }, size: at.next_multiple_of(align) }
    }
}

/// A value read from a struct, as its raw bits (floats compare bit for bit).
pub fn read(buf: &[u8], at: usize, t: Scalar) -> u32 {
    match t {
        Scalar::Bool => u32::from(buf[at]),
        Scalar::U16 => u32::from(u16::from_ne_bytes([buf[at], buf[at + 1]])),
        Scalar::I32 | Scalar::F32 | Scalar::Fixed(_) => {
            u32::from_ne_bytes([buf[at], buf[at + 1], buf[at + 2], buf[at + 3]])
        }
    }
}

fn write(buf: &mut [u8], at: usize, t: Scalar, v: i64) {
    match t {
        Scalar::Bool => buf[at] = u8::from(v != 0),
        Scalar::U16 => buf[at..at + 2].copy_from_slice(&(v.clamp(0, 0xFFFF) as u16).to_ne_bytes()),
        Scalar::I32 | Scalar::Fixed(_) => {
            buf[at..at + 4].copy_from_slice(&(v.clamp(i32::MIN.into(), i32::MAX.into()) as i32).to_ne_bytes())
        }
        Scalar::F32 => buf[at..at + 4].copy_from_slice(&(v as f32).to_ne_bytes()),
    }
}

type InitFn = unsafe extern "C" fn(*mut u8);
type StepFn = unsafe extern "C" fn(*mut u8, *const u8, *mut u8);

/// A loaded core: its library, entry points and the state, input and output buffers.
pub struct Core {
    init: InitFn,
    step: StepFn,
    inputs: Layout,
    outputs: Layout,
    state_layout: Layout,
    // u64 words: aligned for every field type.
    state: Vec<u64>,
    input: Vec<u64>,
    output: Vec<u64>,
    _lib: Library,
}

impl std::fmt::Debug for Core {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Core").field("state", &self.state_layout).finish_non_exhaustive()
    }
}

fn words(n: usize) -> Vec<u64> {
    vec![0; n.div_ceil(8).max(1)]
}

fn bytes(w: &[u64]) -> &[u8] {
    // SAFETY: u64 has no padding and every byte pattern is a valid u8.
    unsafe { std::slice::from_raw_parts(w.as_ptr().cast(), w.len() * 8) }
}

fn bytes_mut(w: &mut [u64]) -> &mut [u8] {
    // SAFETY: as `bytes`; the borrow is unique.
    unsafe { std::slice::from_raw_parts_mut(w.as_mut_ptr().cast(), w.len() * 8) }
}

impl Core {
    /// Loads `lib` and finds `NAME_init` and `NAME_step` for `prog`.
    ///
    /// # Errors
    /// The loader's message when the library or a symbol is missing.
    pub fn load(lib: &Path, prog: &Program) -> Result<Core, String> {
        // Checked first: a private file in a private folder, with the bytes it was built with.
        let library = super::cache::load(lib)?;
        let sym = |name: String| -> Result<*const (), String> {
            // SAFETY: the symbol is a function of the signature the C header declares.
            unsafe { library.get::<*const ()>(name.as_bytes()) }
                .map(|s| *s)
                .map_err(|e| format!("{}: no `{name}`: {e}", lib.display()))
        };
        let init = sym(format!("{}_init", prog.name))?;
        let step = sym(format!("{}_step", prog.name))?;
        let (inputs, outputs, state_layout) =
            (Layout::of(&prog.inputs), Layout::of(&prog.outputs), Layout::of(&prog.state));
        let mut core = Core {
            // SAFETY: the symbols are `void NAME_init(NAME_state*)` and `void NAME_step(NAME_state*,
            // const NAME_in*, NAME_out*)`, and the buffers are at least as large as those structs.
            init: unsafe { std::mem::transmute::<*const (), InitFn>(init) },
            step: unsafe { std::mem::transmute::<*const (), StepFn>(step) },
            state: words(state_layout.size),
            input: words(inputs.size),
            output: words(outputs.size),
            inputs,
            outputs,
            state_layout,
            _lib: library,
        };
        core.reset();
        Ok(core)
    }

    /// `NAME_init`.
    pub fn reset(&mut self) {
        self.state.fill(0);
        self.output.fill(0);
        // SAFETY: see `load`.
        unsafe { (self.init)(self.state.as_mut_ptr().cast()) }
    }

    /// `NAME_step` with raw readings in `Program::inputs` order; returns the output struct's bytes.
    pub fn step(&mut self, raw: &[i64]) -> &[u8] {
        let buf = bytes_mut(&mut self.input);
        for (&(at, t), &v) in self.inputs.fields.iter().zip(raw) {
            write(buf, at, t, v);
        }
        // SAFETY: see `load`.
        unsafe {
            (self.step)(self.state.as_mut_ptr().cast(), self.input.as_ptr().cast(), self.output.as_mut_ptr().cast())
        }
        &bytes(&self.output)[..self.outputs.size]
    }

    /// Output field `i` as raw bits.
    pub fn output(&self, i: usize) -> u32 {
        let (at, t) = self.outputs.fields[i];
        read(bytes(&self.output), at, t)
    }

    /// Every state field as raw bits, in `Program::state` order.
    pub fn state_bits(&self) -> Vec<u32> {
        self.state_layout.fields.iter().map(|&(at, t)| read(bytes(&self.state), at, t)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Origin;

    fn field(ty: Scalar) -> Field {
        let origin = Origin { block: 0, id: "b".into(), kind: "pid", line: 1, description: None };
        Field { name: "f".into(), ty, doc: String::new(), origin, init: None }
    }

    #[test]
    fn c_layout_rules() {
        // bool, float, float, bool → offsets 0, 4, 8, 12; size 16 (as gcc lays out paper_rip_state).
        let l = Layout::of(&[field(Scalar::Bool), field(Scalar::F32), field(Scalar::F32), field(Scalar::Bool)]);
        assert_eq!(l.fields.iter().map(|f| f.0).collect::<Vec<_>>(), [0, 4, 8, 12]);
        assert_eq!(l.size, 16);
        // uint16_t, bool, bool → 0, 2, 3; size 4.
        let l = Layout::of(&[field(Scalar::U16), field(Scalar::Bool), field(Scalar::Bool)]);
        assert_eq!((l.fields.iter().map(|f| f.0).collect::<Vec<_>>(), l.size), (vec![0, 2, 3], 4));
        // Empty: the core's `uint16_t reserved;`.
        assert_eq!(Layout::of(&[]).size, 2);
    }
}
