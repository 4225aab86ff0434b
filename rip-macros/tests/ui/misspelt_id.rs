rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot: adc { channel: "ADCINA0" },
        error: gain { input: pott, k: 0.01, unit: "1" },
        motor: hbridge { input: error },
    }
}
fn main() {}
