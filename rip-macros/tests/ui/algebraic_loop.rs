rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot: adc { channel: "ADCINA0" },
        x: gain { input: pot, k: 0.001, unit: "1" },
        a: sum { inputs: [x, -b] },
        b: gain { input: a, k: 0.5 },
        motor: hbridge { input: b },
    }
}
fn main() {}
