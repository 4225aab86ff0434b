//! Traceability: which generated lines come from which block, and back.
//!
//! Backends and templates put an invisible mark — `\u{1}` block indices `\u{2}` — on every line
//! they generate for a block. [`collect`] strips the marks and records, per file, the line ranges
//! of each block; the result is written as `trace.json`. Model text can never contain a mark:
//! everything taken from the model passes [`crate::backend::text`], which removes control
//! characters.

use crate::emit::GeneratedFile;
use rip_model::ir::Model;
use serde::Serialize;

const OPEN: char = '\u{1}';
const CLOSE: char = '\u{2}';

/// The mark for a line generated for `blocks`.
pub fn mark(blocks: &[usize]) -> String {
    let list: Vec<String> = blocks.iter().map(usize::to_string).collect();
    format!("{OPEN}{}{CLOSE}", list.join(","))
}

/// A generated file whose lines may still carry marks.
#[derive(Debug, Clone)]
pub struct Marked {
    /// Path inside the output folder, `/`-separated.
    pub path: String,
    /// Text with marks.
    pub text: String,
}

/// `trace.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Trace {
    /// Always `rip`: marks the folder as generated.
    pub generator: &'static str,
    /// rip's version.
    pub version: &'static str,
    /// Model name.
    pub model: String,
    /// Model file name.
    pub file: String,
    /// SHA-256 of the model file's bytes, hex.
    pub sha256: String,
    /// Target name.
    pub target: String,
    /// Generated file → line ranges → blocks.
    pub files: Vec<FileTrace>,
    /// Block → generated line ranges.
    pub blocks: Vec<BlockTrace>,
    /// The fixed-point format of every signal and state, with its proven range (only for
    /// `numeric = "fixed"`; absent otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fixed: Vec<FixedTrace>,
    /// The live parameters (`tunable` and calibrated constants), in the parameter block's order
    /// (absent when the model has none): what a debugger or a tuning link may write.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<ParamTrace>,
    /// The rip link's telemetry (absent without one): what a host decoder needs besides
    /// `params`, whose order is the parameter indices on the wire (docs/link.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkTrace>,
}

/// The rip link's telemetry frame.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LinkTrace {
    /// Protocol version.
    pub version: u8,
    /// Steps between telemetry frames.
    pub decimation: u16,
    /// Serial baud rate.
    pub baud: u32,
    /// The model id the hello frame carries (the first four bytes of `sha256`, little-endian).
    pub model_id: u32,
    /// The signals, in frame order: each block's id and its unit.
    pub signals: Vec<LinkSignalTrace>,
}

/// One telemetry signal.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LinkSignalTrace {
    /// The block id.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// The block's line in the model file.
    pub line: usize,
}

impl LinkTrace {
    /// The link of `program` generated from a model whose SHA-256 is `sha256`, if it has one.
    pub fn of(program: &crate::program::Program, sha256: &str) -> Option<LinkTrace> {
        program.link.as_ref().map(|l| LinkTrace {
            version: rip_model::link::VERSION,
            decimation: l.decimation,
            baud: l.baud,
            model_id: crate::target::link::model_id(sha256),
            signals: l
                .signals
                .iter()
                .map(|s| LinkSignalTrace { name: s.name.clone(), unit: s.unit.clone(), line: s.origin.line })
                .collect(),
        })
    }
}

/// One live parameter: a field of the parameter block.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ParamTrace {
    /// Its name in the parameter block: a constant's id, or `{block}_{param}` for a gain.
    pub name: String,
    /// For a block parameter (a pid's gain): the block.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub block: Option<String>,
    /// For a block parameter: which (`kp`, `ki`, `kd`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub param: Option<String>,
    /// That block's line in the model file.
    pub line: usize,
    /// Its unit: a constant's in SI (`counts` for ADC counts, `1` for dimensionless), a gain's as
    /// the model file writes it (`%/count`).
    pub unit: String,
    /// The compile-time default.
    pub default: f64,
    /// Smallest value used.
    pub min: f64,
    /// Largest value used.
    pub max: f64,
    /// The `adc` block whose power-up mean sets it, if calibrated.
    pub calibrate: Option<String>,
    /// The readings that calibration averages.
    pub samples: Option<u32>,
}

impl ParamTrace {
    /// The live parameters of `program`, in the parameter block's order: the tunable constants,
    /// then the live gains, each in declaration order.
    pub fn of(program: &crate::program::Program) -> Vec<ParamTrace> {
        program
            .tunables
            .iter()
            .map(|t| ParamTrace {
                name: t.name.clone(),
                block: t.param.map(|_| t.origin.id.clone()),
                param: t.param.map(str::to_string),
                line: t.origin.line,
                unit: t.unit.clone(),
                default: shortest(t.default),
                min: shortest(t.min),
                max: shortest(t.max),
                calibrate: t.calibration.as_ref().map(|(src, _)| src.clone()),
                samples: t.calibration.as_ref().map(|(_, n)| *n),
            })
            .collect()
    }
}

/// `x` as the shortest decimal that reads back as the same `f32` (0.05, not 0.0500000007).
fn shortest(x: f32) -> f64 {
    x.to_string().parse().expect("a float's display parses")
}

/// One signal's fixed-point format, as `rip gen --explain-fixed` prints it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FixedTrace {
    /// Its name in the generated code.
    pub signal: String,
    /// The block it belongs to.
    pub block: String,
    /// That block's line in the model file.
    pub line: usize,
    /// The proven range, in the signal's unit.
    pub range: [f64; 2],
    /// TI notation: `Q12.19`.
    pub format: String,
    /// The value of one least significant bit.
    pub resolution: f64,
    /// Worst-case quantisation error in one step against exact arithmetic on the same inputs.
    pub error: f64,
    /// Why stores saturate at the range, when interval arithmetic alone does not prove it.
    pub saturated: Option<String>,
    /// Why the range holds without a saturation, when it is such a bound and the block computes
    /// exactly in fixed point.
    pub bounded: Option<String>,
}

impl FixedTrace {
    /// The entries of `choices`, in program order.
    pub fn of(choices: &[crate::program::FixedChoice]) -> Vec<FixedTrace> {
        choices
            .iter()
            .map(|c| FixedTrace {
                signal: c.signal.clone(),
                block: c.origin.id.clone(),
                line: c.origin.line,
                range: [c.lo, c.hi],
                format: c.q.to_string(),
                resolution: c.q.resolution(),
                error: c.error,
                saturated: c.saturated.clone(),
                bounded: c.bounded.clone(),
            })
            .collect()
    }
}

/// The traced ranges of one generated file.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FileTrace {
    /// Path inside the output folder.
    pub path: String,
    /// Ranges in file order.
    pub ranges: Vec<RangeTrace>,
}

/// Lines `first..=last` (1-based) generated for some blocks.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RangeTrace {
    /// `[first, last]`.
    pub lines: [usize; 2],
    /// Block ids.
    pub blocks: Vec<String>,
    /// `file:line` of each block in the model.
    pub model: Vec<String>,
}

/// Where one block went.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BlockTrace {
    /// Block id.
    pub id: String,
    /// Block kind.
    pub kind: &'static str,
    /// Line in the model file.
    pub line: usize,
    /// False for blocks that reach no actuator: they generate nothing.
    pub live: bool,
    /// Generated ranges.
    pub code: Vec<CodeRef>,
}

/// A range of lines in a generated file.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CodeRef {
    /// Path inside the output folder.
    pub file: String,
    /// `[first, last]`, 1-based.
    pub lines: [usize; 2],
}

/// The model facts a trace records.
#[derive(Debug, Clone)]
pub struct TraceHeader {
    /// Model file name (no folders).
    pub file: String,
    /// SHA-256 hex of the model bytes.
    pub sha256: String,
    /// Target name.
    pub target: String,
}

/// Strips the marks from `files` and builds the trace.
pub fn collect(
    model: &Model,
    header: &TraceHeader,
    files: Vec<Marked>,
    program: &crate::program::Program,
) -> (Vec<GeneratedFile>, Trace) {
    let mut out = Vec::with_capacity(files.len());
    let mut file_traces = Vec::new();
    let mut block_code: Vec<Vec<CodeRef>> = vec![Vec::new(); model.blocks.len()];
    for f in files {
        let mut text = String::with_capacity(f.text.len());
        let mut ranges: Vec<(usize, usize, Vec<usize>)> = Vec::new();
        for (n, line) in f.text.split_inclusive('\n').enumerate() {
            let (clean, blocks) = strip_line(line);
            text.push_str(&clean);
            if blocks.is_empty() {
                continue;
            }
            match ranges.last_mut() {
                Some((_, last, b)) if *last == n && *b == blocks => *last = n + 1,
                _ => ranges.push((n + 1, n + 1, blocks)),
            }
        }
        let mut traced = Vec::with_capacity(ranges.len());
        for (first, last, blocks) in ranges {
            for &b in &blocks {
                block_code[b].push(CodeRef { file: f.path.clone(), lines: [first, last] });
            }
            traced.push(RangeTrace {
                lines: [first, last],
                blocks: blocks.iter().map(|&b| model.blocks[b].id.clone()).collect(),
                model: blocks.iter().map(|&b| format!("{}:{}", header.file, model.blocks[b].line)).collect(),
            });
        }
        if !traced.is_empty() {
            file_traces.push(FileTrace { path: f.path.clone(), ranges: traced });
        }
        if !text.ends_with('\n') {
            text.push('\n');
        }
        out.push(GeneratedFile { path: f.path, contents: text.into_bytes() });
    }
    let blocks = model
        .blocks
        .iter()
        .zip(block_code)
        .map(|(b, code)| BlockTrace { id: b.id.clone(), kind: b.kind.name(), line: b.line, live: b.live, code })
        .collect();
    let trace = Trace {
        generator: "rip",
        version: env!("CARGO_PKG_VERSION"),
        model: model.name.clone(),
        file: header.file.clone(),
        sha256: header.sha256.clone(),
        target: header.target.clone(),
        files: file_traces,
        blocks,
        fixed: FixedTrace::of(&program.fixed),
        params: ParamTrace::of(program),
        link: LinkTrace::of(program, &header.sha256),
    };
    (out, trace)
}

/// The line without marks, and the blocks its marks name (sorted, deduplicated).
fn strip_line(line: &str) -> (String, Vec<usize>) {
    if !line.contains(OPEN) {
        return (line.to_string(), vec![]);
    }
    let mut clean = String::with_capacity(line.len());
    let mut blocks = Vec::new();
    let mut rest = line;
    while let Some(start) = rest.find(OPEN) {
        clean.push_str(&rest[..start]);
        let after = &rest[start + 1..];
        let end = after.find(CLOSE).expect("marks are closed");
        blocks.extend(
            after[..end].split(',').filter(|s| !s.is_empty()).map(|s| s.parse::<usize>().expect("a block index")),
        );
        rest = &after[end + 1..];
    }
    clean.push_str(rest);
    blocks.sort_unstable();
    blocks.dedup();
    (clean, blocks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_are_stripped_and_merged() {
        let (clean, b) = strip_line(&format!("{}    x = 1;\n", mark(&[3, 1])));
        assert_eq!(clean, "    x = 1;\n");
        assert_eq!(b, vec![1, 3]);
        assert_eq!(strip_line("plain\n"), ("plain\n".to_string(), vec![]));
    }
}
