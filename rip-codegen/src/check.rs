//! The one check that needs the generator: a `numeric = "fixed"` model's overflow proof.
//!
//! The range analysis runs on the lowered step program ([`crate::lower::fixed`]), which
//! `rip-model` cannot see. [`fixed_ranges`] lowers such a model for its own target, as
//! `rip gen` would, and turns a refusal into a diagnostic at the block's declaration, so that
//! `rip check` refuses what `rip gen` refuses.

use crate::target::Plan;
use rip_model::ir::{Model, Numeric};
use rip_model::{Checked, Diagnostic};

/// Adds the fixed-point refusal of `checked`'s model, if any, to its diagnostics and drops the
/// model. A float model, or one that fails to check, is left as it is.
pub fn fixed_ranges(checked: &mut Checked) {
    let Some(model) = &checked.model else { return };
    if model.numeric != Some(Numeric::Fixed) {
        return;
    }
    if let Some(d) = refusal(model) {
        checked.diagnostics.push(d);
        checked.diagnostics.sort_by_key(|d| d.span.map(|s| s.start));
        checked.model = None;
    }
}

/// Why the generator would refuse `model` for its target (`c` when it names none), as a
/// diagnostic at the block concerned.
fn refusal(model: &Model) -> Option<Diagnostic> {
    let name = model.target.as_ref().map_or("c", |t| t.name.as_str());
    let target = rip_model::target::find(name)?;
    let plan = Plan::for_target(target).ok()?;
    let e = crate::lower::lower(model, plan.info().as_ref()).err()?;
    let block = e.block.as_ref().and_then(|id| model.blocks.iter().find(|b| &b.id == id));
    let d = match block {
        Some(b) => Diagnostic::error("fixed-point", b.span, e.message.clone()).with_label("this block computes it"),
        None => Diagnostic::file_error("fixed-point", e.message.clone()),
    };
    Some(
        d.with_help_opt(e.help.clone())
            .with_note(format!("the overflow proof of `numeric = \"fixed\"`, for target `{name}`")),
    )
}
