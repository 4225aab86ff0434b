rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot adc { channel: "ADCINA0" },
    }
}
fn main() {}
