//! The F2812 register layer as data: `templates/c/f2812/rip_f281x_regs.toml` names every
//! peripheral block, its address, its registers and their bit fields, with the document each
//! fact comes from. [`print`] turns it into the C of `rip_f281x_regs.h`; the tests compile that
//! header and hold every offset and bit position against the same table.

use serde::Deserialize;
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::sync::OnceLock;

/// The table's text.
pub const SOURCE: &str = include_str!("../../../../templates/c/f2812/rip_f281x_regs.toml");

/// The whole register layer.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Peripheral blocks, in the order the header prints them.
    pub peripheral: Vec<Peripheral>,
    /// Field lists shared by several registers, by name.
    #[serde(default)]
    pub fieldset: BTreeMap<String, FieldSet>,
    /// The PIE vector table.
    pub vectors: Vectors,
}

/// A named list of fields.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSet {
    /// The fields.
    pub fields: Vec<Field>,
}

/// One peripheral block: a C struct on a peripheral frame.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Peripheral {
    /// What it is, for the banner.
    pub title: String,
    /// The C struct's name (`ADC_REGS`).
    #[serde(rename = "struct")]
    pub struct_name: String,
    /// The object (`AdcRegs`).
    pub object: String,
    /// Its linker section (`AdcRegsFile`).
    pub section: String,
    /// Address of its first word.
    pub base: u32,
    /// Its size in 16-bit words.
    pub words: u32,
    /// The documents its facts come from.
    pub source: String,
    /// What a programmer should know, printed in the banner.
    pub doc: Option<String>,
    /// Its registers, by address.
    #[serde(rename = "register")]
    pub registers: Vec<Register>,
}

/// One register.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Register {
    /// TI's name.
    pub name: String,
    /// Its address.
    pub address: u32,
    /// What it is.
    pub doc: Option<String>,
    /// The type name (`PIEIER` for `union PIEIER_REG`), when it is not the register's name.
    #[serde(rename = "type")]
    pub ty: Option<String>,
    /// A comment printed above its type.
    pub note: Option<String>,
    /// Its bit fields, or the name of a field set; none for a plain 16-bit register.
    pub fields: Option<Fields>,
    /// A 32-bit register of two halves (`union TIM_GROUP { uint32_t all; struct TIM_REG half; }`).
    #[serde(default)]
    pub pair: bool,
}

/// A register's fields: listed, or named.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum Fields {
    /// Listed here.
    List(Vec<Field>),
    /// A `[fieldset.NAME]`.
    Set(String),
}

/// One bit field.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Field {
    /// TI's name.
    pub name: String,
    /// `"4"` or `"11:8"`, MSB first as the guides draw them.
    pub bits: String,
    /// What it does.
    pub doc: Option<String>,
    /// The document, when not the peripheral's (a disagreement between TI's documents).
    pub source: Option<String>,
}

impl Field {
    /// (least significant bit, width).
    ///
    /// # Panics
    /// If `bits` is not `N` or `M:N` with M ≥ N.
    pub fn span(&self) -> (u32, u32) {
        let num = |t: &str| t.trim().parse::<u32>().unwrap_or_else(|_| panic!("{}: bits `{}`", self.name, self.bits));
        match self.bits.split_once(':') {
            Some((hi, lo)) => {
                let (hi, lo) = (num(hi), num(lo));
                assert!(hi >= lo, "{}: bits `{}`", self.name, self.bits);
                (lo, hi - lo + 1)
            }
            None => (num(&self.bits), 1),
        }
    }

    /// The bits it covers, as a mask of the 16-bit register.
    pub fn mask(&self) -> u32 {
        let (lsb, width) = self.span();
        ((1u32 << width) - 1) << lsb
    }
}

/// The PIE vector table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vectors {
    /// What it is, for the banner.
    pub title: String,
    /// The C struct's name.
    #[serde(rename = "struct")]
    pub struct_name: String,
    /// The object.
    pub object: String,
    /// Its linker section.
    pub section: String,
    /// Address of vector 0.
    pub base: u32,
    /// The documents its facts come from.
    pub source: String,
    /// Printed in the banner.
    pub doc: Option<String>,
    /// The 32 CPU vectors.
    pub cpu: Vec<String>,
    /// The 12 PIE groups of 8.
    pub groups: Vec<Vec<String>>,
}

impl Vectors {
    /// Every vector in table order.
    pub fn all(&self) -> impl Iterator<Item = &str> {
        self.cpu.iter().chain(self.groups.iter().flatten()).map(String::as_str)
    }
}

/// How a register is declared.
#[derive(Debug, Clone, Copy)]
pub enum Kind<'t> {
    /// `uint16_t NAME`.
    Plain,
    /// `union NAME_GROUP` of two 16-bit halves.
    Pair,
    /// `union TYPE_REG` with these fields.
    Bits(&'t [Field]),
}

impl Register {
    /// The type name: `type`, else the register's name.
    pub fn type_name(&self) -> &str {
        self.ty.as_deref().unwrap_or(&self.name)
    }

    /// The C type of its member in the peripheral struct.
    pub fn c_type(&self, table: &Table) -> String {
        match self.kind(table) {
            Kind::Plain => "uint16_t".to_string(),
            Kind::Pair => format!("union {}_GROUP", self.name),
            Kind::Bits(_) => format!("union {}_REG", self.type_name()),
        }
    }

    /// Its declaration, with the fields resolved (from a field set, or from the register that
    /// defines a shared type).
    ///
    /// # Panics
    /// If it names a field set or a type the table does not have.
    pub fn kind<'t>(&'t self, table: &'t Table) -> Kind<'t> {
        if self.pair {
            return Kind::Pair;
        }
        match &self.fields {
            Some(Fields::List(f)) => Kind::Bits(f),
            Some(Fields::Set(s)) => {
                Kind::Bits(&table.fieldset.get(s).unwrap_or_else(|| panic!("{}: no field set `{s}`", self.name)).fields)
            }
            None if self.ty.is_some() => table
                .registers()
                .find(|(_, r)| r.type_name() == self.type_name() && r.fields.is_some())
                .map(|(_, r)| r.kind(table))
                .unwrap_or_else(|| panic!("{}: no register defines type `{}`", self.name, self.type_name())),
            None => Kind::Plain,
        }
    }

    /// Its size in words.
    pub fn words(&self) -> u32 {
        if self.pair { 2 } else { 1 }
    }
}

impl Table {
    /// Every register with its peripheral.
    pub fn registers(&self) -> impl Iterator<Item = (&Peripheral, &Register)> {
        self.peripheral.iter().flat_map(|p| p.registers.iter().map(move |r| (p, r)))
    }
}

/// The table, parsed once.
///
/// # Panics
/// If the table does not parse (a test parses it).
pub fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| toml::from_str(SOURCE).unwrap_or_else(|e| panic!("rip_f281x_regs.toml: {e}")))
}

/// What the header template takes from the table.
pub struct Printed {
    /// The types and structs of every block and the vector table.
    pub registers: String,
    /// The `extern` declarations of the register objects.
    pub externs: String,
    /// Compile-time checks of every size and offset.
    pub checks: String,
}

/// Prints the table as C.
pub fn print(table: &Table) -> Printed {
    let mut registers = String::new();
    for p in &table.peripheral {
        print_peripheral(&mut registers, table, p);
    }
    print_vectors(&mut registers, &table.vectors);
    let width = table.peripheral.iter().map(|p| p.struct_name.len()).max().unwrap_or(0);
    let mut externs = String::new();
    for p in &table.peripheral {
        let ty = format!("volatile struct {}", p.struct_name);
        let _ = writeln!(externs, "extern {ty:<w$} {};", p.object, w = width + 16);
    }
    let v = &table.vectors;
    let _ = writeln!(externs, "extern {:<w$} {};", format!("struct {}", v.struct_name), v.object, w = width + 16);
    Printed { registers, externs, checks: checks(table) }
}

/// A compile-time check of every type's size, every block's size, every register's offset and
/// every vector's place.
fn checks(table: &Table) -> String {
    let mut c = String::new();
    let mut types = HashSet::new();
    for (_, r) in table.registers() {
        let t = r.c_type(table);
        if t != "uint16_t" && types.insert(t.clone()) {
            let id = t.trim_start_matches("union ");
            let _ = writeln!(c, "RIP_F281X_CHECK(words_{id}, sizeof({t}) == RIP_F281X_WORDS({}));", r.words());
        }
    }
    for p in &table.peripheral {
        let _ = writeln!(c, "\nRIP_F281X_SIZE({}, 0x{:02X});", p.struct_name, p.words);
        for r in &p.registers {
            let _ = writeln!(c, "RIP_F281X_AT({}, {}, 0x{:04X}, 0x{:04X});", p.struct_name, r.name, p.base, r.address);
        }
    }
    let v = &table.vectors;
    let n = v.all().count();
    let _ = writeln!(
        c,
        "\n/* PIE vectors: {n} entries of 2 words; vector k at 0x{:04X} + 2k. */\n\
             RIP_F281X_CHECK(vect_table_size, sizeof(struct {s}) == RIP_PIE_VECTORS * sizeof(PINT));\n\
             RIP_F281X_CHECK(vect_count, RIP_PIE_VECTORS == {n}u);",
        v.base,
        s = v.struct_name
    );
    for (k, name) in v.all().enumerate() {
        let _ = writeln!(
            c,
            "RIP_F281X_CHECK(vect_{name},\n                offsetof(struct {}, {name}) == {k}u * sizeof(PINT));",
            v.struct_name
        );
    }
    c
}

fn banner(out: &mut String, title: &str, from: u32, words: u32, section: &str, source: &str, doc: Option<&str>) {
    let rule = "=".repeat(74);
    let _ = writeln!(out, "\n/* {rule}");
    let _ = writeln!(out, " * {title} - 0x{from:06X}..0x{:06X} ({words} words), section {section}", from + words - 1);
    let _ = writeln!(out, " * Source: {source}");
    if let Some(doc) = doc {
        let _ = writeln!(out, " *");
        for l in doc.trim_end().lines() {
            let _ = writeln!(out, "{}", format!(" * {l}").trim_end());
        }
    }
    let _ = writeln!(out, " * {rule} */");
}

fn print_peripheral(out: &mut String, table: &Table, p: &Peripheral) {
    banner(out, &p.title, p.base, p.words, &p.section, &p.source, p.doc.as_deref());
    let mut defined = HashSet::new();
    for r in &p.registers {
        print_type(out, table, r, &mut defined);
    }
    // The struct, word for word, with the gaps reserved.
    let decls: Vec<(String, String, String)> = {
        let mut d = Vec::new();
        let mut at = p.base;
        let mut gap = 0;
        let mut reserve = |d: &mut Vec<(String, String, String)>, from: u32, to: u32| {
            gap += 1;
            let n = to - from;
            let name = if n == 1 { format!("rsvd{gap};") } else { format!("rsvd{gap}[{n}];") };
            let addr = if n == 1 { format!("0x{from:04X}") } else { format!("0x{from:04X}-0x{:04X}", to - 1) };
            d.push(("uint16_t".to_string(), name, format!("{addr} reserved")));
        };
        for r in &p.registers {
            assert!(r.address >= at, "{}: {} overlaps the register before it", p.struct_name, r.name);
            if r.address > at {
                reserve(&mut d, at, r.address);
            }
            let addr = if r.words() == 2 {
                format!("0x{:04X}-0x{:04X}", r.address, r.address + 1)
            } else {
                format!("0x{:04X}", r.address)
            };
            let text = match r.doc.as_deref() {
                Some(doc) if !doc.is_empty() => format!("{addr} {doc}"),
                _ => addr,
            };
            d.push((r.c_type(table), format!("{};", r.name), text));
            at = r.address + r.words();
        }
        let end = p.base + p.words;
        assert!(at <= end, "{}: registers beyond its {} words", p.struct_name, p.words);
        if at < end {
            reserve(&mut d, at, end);
        }
        d
    };
    let tw = decls.iter().map(|d| d.0.len()).max().unwrap_or(0);
    let nw = decls.iter().map(|d| d.1.len()).max().unwrap_or(0);
    let _ = writeln!(out, "\nstruct {} {{", p.struct_name);
    for (t, n, c) in &decls {
        let _ = writeln!(out, "    {t:<tw$} {n:<nw$} /* {c} */");
    }
    let _ = writeln!(out, "}};");
}

/// Prints the type of `r` unless a register before it did.
fn print_type(out: &mut String, table: &Table, r: &Register, defined: &mut HashSet<String>) {
    match r.kind(table) {
        Kind::Plain => {}
        Kind::Pair => {
            if defined.insert(r.name.clone()) {
                let _ = write!(
                    out,
                    "\nstruct {n}_REG {{\n    uint16_t LSW; /* low word */\n    uint16_t MSW; /* high word */\n}};\n\
                     union {n}_GROUP {{\n    uint32_t       all;\n    struct {n}_REG half;\n}};\n",
                    n = r.name
                );
            }
        }
        Kind::Bits(fields) => {
            let ty = r.type_name().to_string();
            if !defined.insert(ty.clone()) {
                return;
            }
            let _ = writeln!(out);
            if let Some(note) = &r.note {
                print_comment(out, note);
            }
            let mut sources: Vec<(Vec<&str>, &str)> = Vec::new();
            for f in fields {
                if let Some(s) = &f.source {
                    match sources.iter_mut().find(|(_, t)| *t == s.as_str()) {
                        Some((names, _)) => names.push(&f.name),
                        None => sources.push((vec![&f.name], s)),
                    }
                }
            }
            for (names, s) in sources {
                print_comment(out, &format!("{}: {s}", names.join(", ")));
            }
            let lines = bit_lines(&r.name, fields);
            let dw = lines.iter().map(|l| l.0.len()).max().unwrap_or(0).max(24);
            let _ = writeln!(out, "struct {ty}_BITS {{");
            for (decl, bits, doc) in &lines {
                let comment = if doc.is_empty() { bits.clone() } else { format!("{bits:<5} {doc}") };
                let _ = writeln!(out, "    {decl:<dw$} /* {comment} */");
            }
            let _ = write!(
                out,
                "}};\nunion {ty}_REG {{\n    uint16_t {pad}all;\n    struct {ty}_BITS bit;\n}};\n",
                pad = " ".repeat(ty.len() + 4)
            );
        }
    }
}

/// The declarations of `fields`, LSB first, with the gaps as reserved fields.
fn bit_lines(reg: &str, fields: &[Field]) -> Vec<(String, String, String)> {
    let mut sorted: Vec<&Field> = fields.iter().collect();
    sorted.sort_by_key(|f| f.span().0);
    let mut lines = Vec::new();
    let mut at = 0;
    let mut gap = 0;
    let bits = |lsb: u32, w: u32| if w == 1 { lsb.to_string() } else { format!("{}:{lsb}", lsb + w - 1) };
    let mut reserve = |lines: &mut Vec<(String, String, String)>, from: u32, to: u32| {
        gap += 1;
        lines.push((format!("uint16_t rsvd{gap}:{};", to - from), bits(from, to - from), "reserved".to_string()));
    };
    for f in sorted {
        let (lsb, w) = f.span();
        assert!(lsb >= at, "{reg}.{} overlaps the field before it", f.name);
        assert!(lsb + w <= 16, "{reg}.{} goes beyond bit 15", f.name);
        if lsb > at {
            reserve(&mut lines, at, lsb);
        }
        lines.push((format!("uint16_t {}:{w};", f.name), bits(lsb, w), f.doc.clone().unwrap_or_default()));
        at = lsb + w;
    }
    if at < 16 {
        reserve(&mut lines, at, 16);
    }
    lines
}

fn print_comment(out: &mut String, text: &str) {
    let words: Vec<&str> = text.split_whitespace().collect();
    let mut lines = vec![String::new()];
    for w in words {
        let last = lines.last_mut().expect("a line");
        if !last.is_empty() && last.len() + 1 + w.len() > 90 {
            lines.push(w.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(w);
        }
    }
    for (i, l) in lines.iter().enumerate() {
        let open = if i == 0 { "/*" } else { " *" };
        let close = if i + 1 == lines.len() { " */" } else { "" };
        let _ = writeln!(out, "{open} {l}{close}");
    }
}

fn print_vectors(out: &mut String, v: &Vectors) {
    let n = u32::try_from(v.all().count()).expect("a few vectors");
    banner(out, &v.title, v.base, 2 * n, &v.section, &v.source, v.doc.as_deref());
    let _ = writeln!(out, "\nstruct {} {{", v.struct_name);
    let w = v.all().map(str::len).max().unwrap_or(0) + 1;
    let mut k = 0;
    let mut entry = |out: &mut String, name: &str| {
        let _ = writeln!(out, "    PINT {:<w$} /* 0x{:04X} */", format!("{name};"), v.base + 2 * k);
        k += 1;
    };
    let _ = writeln!(out, "    /* CPU vectors */");
    for name in &v.cpu {
        entry(out, name);
    }
    for (g, names) in v.groups.iter().enumerate() {
        let _ = writeln!(out, "    /* PIE group {} (CPU INT{}) */", g + 1, g + 1);
        for name in names {
            entry(out, name);
        }
    }
    let _ = writeln!(out, "}};");
}
