rip_macros::controller! {
    model { name: m, period: "10 ms" }
    blocks {
        pot: adc { channel: "ADCINA0" },
        setpoint: constant { value: 2048 },
        error: sum { inputs: [setpoint, -pot] },
        motor: hbridge { input: error },
    }
}
fn main() {}
