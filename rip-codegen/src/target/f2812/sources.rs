//! The behaviour of the F2812 that the firmware's safety rests on, beyond the register layout:
//! each fact with the TI document and section it comes from, how well that source was seen, and
//! the line of the generated `main.c` that depends on it. The project's README prints this table,
//! and `rip-codegen`'s tests check that every dependent line is in the firmware and that the
//! values agree with the register table.

/// How a fact was established.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// Stated in TI's own C header or library source (file named in the source).
    TiSource,
    /// The reference guide's wording, as TI's own example code quotes it; the guide's page was
    /// not retrieved. The README gives the bench check.
    GuideAsQuoted,
    /// The firmware no longer depends on it: it writes the register whole.
    NotDependedOn,
}

impl Basis {
    /// As the README prints it.
    pub fn describe(self) -> &'static str {
        match self {
            Basis::TiSource => "TI source",
            Basis::GuideAsQuoted => "guide text as TI's examples quote it; check on the bench",
            Basis::NotDependedOn => "not depended on",
        }
    }
}

/// One fact.
#[derive(Debug, Clone, Copy)]
pub struct Fact {
    /// Short name.
    pub id: &'static str,
    /// What is true of the chip.
    pub claim: &'static str,
    /// TI document and section.
    pub source: &'static str,
    /// How it was established.
    pub basis: Basis,
    /// Text of the generated `main.c` (of a model with a bridge) that depends on it.
    pub used_by: &'static str,
}

/// The facts.
pub const FACTS: &[Fact] = &[
    Fact {
        id: "soft-stop",
        claim: "T1CON FREE = 0, SOFT = 1: on a debugger halt (emulation suspend) GP Timer 1 stops after the current timer period is complete",
        source: "SPRU065, GP Timer Control Register (TxCON) bits 15:14, '01 Stop after current timer period is complete on emulation suspend'",
        basis: Basis::GuideAsQuoted,
        used_by: "FREE = 0, SOFT = 1",
    },
    Fact {
        id: "period-ends-at-zero",
        claim: "in continuous up/down mode a period runs 0 -> T1PR -> 0 and ends at the underflow, T1CNT = 0, where TxPR reloads",
        source: "SPRU065, Continuous Up/Down Counting Mode, and TI's C28x workshop, Event Manager ('TxPR is automatically loaded ... on a counter underflow, which is defined as TxCNT = 0')",
        basis: Basis::GuideAsQuoted,
        used_by: "        : 1u;",
    },
    Fact {
        id: "active-high-compare",
        claim: "a full compare output set active high in ACTRA is high while T1CNT >= CMPRx in up/down mode, so CMPRx >= 1 holds it low at T1CNT = 0",
        source: "SPRU065, Compare Units, symmetric PWM waveform; ACTRA coding 00 forced low, 01 active low, 10 active high, 11 forced high (TI F281XBMSK.H)",
        basis: Basis::TiSource,
        used_by: "high while T1CNT >= CMPR",
    },
    Fact {
        id: "free-soft-bits",
        claim: "TxCON FREE is bit 15 and SOFT bit 14 (TI's DSP281x_Ev.h v1.00 declares them swapped)",
        source: "TI Digital Control Library F281XBMSK.H: FREE_RUN_FLAG 0x8000, SOFT_STOP_FLAG 0x4000; SPRU065, GP Timer Control Register (TxCON)",
        basis: Basis::TiSource,
        used_by: "EvaRegs.T1CON.all = 0x48",
    },
    Fact {
        id: "ev-flags",
        claim: "EVAIFRA flags are bits 3:0 (PDPINTA, CMP1..3INT) and 10:7 (T1P/C/UF/OFINT), bits 6:4 reserved: clear with 0x078F; EVAIFRB 3:0 (0x000F); EVAIFRC 2:0 (0x0007)",
        source: "TI DSP281x_Ev.h v1.00, struct EVAIFRA_BITS (rsvd1:3 at 6:4), EVAIFRB_BITS, EVAIFRC_BITS; SPRU065, EV interrupt flag registers",
        basis: Basis::TiSource,
        used_by: "EvaRegs.EVAIFRA.all = 0x078Fu;",
    },
    Fact {
        id: "pdpinta-reset",
        claim: "EVAIMRA.PDPINTA resets to 1 (the trip enabled)",
        source: "SPRU065, EVAIMRA; third-party code clears it ('Disable PDPINTA high-z')",
        basis: Basis::NotDependedOn,
        used_by: "EvaRegs.EVAIMRA.all = ",
    },
    Fact {
        id: "pdpinta-trip",
        claim: "with EVAIMRA.PDPINTA = 1 and the pin routed (GPDMUX bit 0 = 1), a low on PDPINTA puts PWM1..PWM6 in high impedance in hardware (it clears COMCONA.FCOMPOE) and flags PDPINTA (PIE group 1, INTx1)",
        source: "SPRU065, Power Drive Protection; SPRU078, PIE vector table (group 1: PDPINTA, PDPINTB, -, XINT1, XINT2, ADCINT, TINT0, WAKEINT)",
        basis: Basis::GuideAsQuoted,
        used_by: "PDPINTA",
    },
    Fact {
        id: "flash-wait-fields",
        claim: "FSTDBYWAIT and FACTIVEWAIT hold a 9-bit count (bits 8:0, reset 0x01FF); DSP281x_SysCtrl.h v1.00 declares 8 bits. The firmware writes the whole register (.all = 0x01FF), so the field width does not matter",
        source: "SPRU078, Flash registers; TI DSP281x_SysCtrl.c InitFlash() writes 0x01FF",
        basis: Basis::NotDependedOn,
        used_by: "FlashRegs.FSTDBYWAIT.all = 0x01FFu;",
    },
    Fact {
        id: "flash-wait-states",
        claim: "at 150 MHz the flash needs PAGEWAIT = RANDWAIT = 5 and OTPWAIT = 8",
        source: "SPRS174, Flash timing (wait states at 150 MHz); TI DSP281x_SysCtrl.c InitFlash()",
        basis: Basis::TiSource,
        used_by: "FlashRegs.FBANKWAIT.bit.PAGEWAIT = 5u;",
    },
    Fact {
        id: "gpio-reset",
        claim: "after reset every GPIO mux bit is 0 and every pin an input: until start-up selects the PWM functions the bridge inputs float, so the board needs pull-downs (the MC33887 pulls EN and D2 low itself)",
        source: "SPRU078, GPIO MUX registers (reset 0x0000), GPxDIR (reset 0: input); MC33887 data sheet, pin descriptions",
        basis: Basis::TiSource,
        used_by: "GpioMuxRegs.GPAMUX",
    },
];

/// The README's lines for the facts.
pub fn readme_lines() -> Vec<String> {
    FACTS
        .iter()
        .map(|f| format!("- **{}** ({}): {}. Source: {}.", f.id, f.basis.describe(), f.claim, f.source))
        .collect()
}
