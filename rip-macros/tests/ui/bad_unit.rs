rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot: adc { channel: "ADCINA0" },
        gate: tolerance_gate { input: pot, limit: "10 degs" },
        zero: constant { value: 0 },
        motor: hbridge { input: zero, enable: gate },
    }
}
fn main() {}
