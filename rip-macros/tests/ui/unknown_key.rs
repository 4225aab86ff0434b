rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot: adc { channel: "ADCINA0" },
        pid: pid { input: pot, kpp: 1.0 },
        motor: hbridge { input: pid },
    }
}
fn main() {}
