rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot: adc { channel: "ADCINA0" },
        int: gain { input: pot, k: 0.001, unit: "1" },
        motor: hbridge { input: int },
    }
}
fn main() {}
