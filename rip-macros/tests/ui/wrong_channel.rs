rip_macros::controller! {
    model { name: m, period: "10 ms" }
    target { name: "f2812" }
    blocks {
        pot: adc { channel: "ADCINA9" },
        g: gain { input: pot, k: 0.001, unit: "1" },
        motor: hbridge { input: g },
    }
}
fn main() {}
