//! Arduino Uno pin names (`D7`, `D9`, `A0`) are aliases of the ATmega328P's pins: the AVR example
//! written with them generates the same firmware as with `PD7`, `OC1A`, `ADC0`, byte for byte once
//! the model's hash (which differs with its text) is masked, and its comments give both names.

use rip_model::{SourceFile, check_source};

/// The example's pins, as the chip and as the Uno name them.
const SPELLINGS: &[(&str, &str)] = &[
    ("channel = \"ADC0\", bits = 10", "channel = \"A0\", bits = 10"),
    ("pin_a = \"PD7\"", "pin_a = \"D7\""),
    ("pin_b = \"PB0\"", "pin_b = \"D8\""),
    ("pin_enable = \"OC1A\"", "pin_enable = \"D9\""),
    ("channel = \"ADC0\"               #", "channel = \"A0\"                 #"),
];

fn model_of(text: &str) -> rip_model::ir::Model {
    let checked = check_source(SourceFile::new("examples/paper-rip-avr.toml", text));
    checked.model.unwrap_or_else(|| panic!("does not check: {:?}", checked.diagnostics))
}

fn generate(text: &str) -> Vec<(String, String)> {
    let model = model_of(text);
    let target = rip_model::target::find("atmega328p").unwrap();
    let sha = rip_codegen::sha256_hex(text.as_bytes());
    rip_codegen::generate(&model, text.as_bytes(), target)
        .expect("generates")
        .files
        .into_iter()
        .map(|f| (f.path, String::from_utf8(f.contents).unwrap().replace(&sha, "<sha256>")))
        .collect()
}

#[test]
fn uno_names_generate_the_same_firmware_as_port_pins() {
    let chip = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip-avr.toml")).unwrap();
    let mut uno = chip.clone();
    for (from, to) in SPELLINGS {
        assert_eq!(uno.matches(from).count(), 1, "the example no longer has `{from}` once");
        uno = uno.replacen(from, to, 1);
    }
    // A fault on the sensor, named both ways too.
    let fault = |ch: &str| {
        format!("\n[[scenario.fault]]\nkind = \"adc_jump\"\nchannel = \"{ch}\"\nat = \"1 s\"\ncounts = 20\n")
    };
    let (chip, uno) = (chip + &fault("ADC0"), uno + &fault("A0"));
    assert_ne!(uno, chip);
    let (a, b) = (generate(&chip), generate(&uno));
    assert_eq!(a.iter().map(|f| &f.0).collect::<Vec<_>>(), b.iter().map(|f| &f.0).collect::<Vec<_>>());
    for ((path, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{path} differs between the chip's and the Uno's pin names");
    }
    let (ma, mb) = (model_of(&chip), model_of(&uno));
    assert_eq!(ma.scenarios, mb.scenarios, "the fault on A0 is the fault on ADC0");
    assert_eq!(ma.scenarios.last().unwrap().faults.len(), 1);
    let main = &b.iter().find(|f| f.0 == "main.c").expect("main.c").1;
    for both in ["PD7 (Uno D7)", "PB0 (Uno D8)", "OC1A (Uno D9)", "ADC0 (Uno A0)"] {
        assert!(main.contains(both), "main.c does not name `{both}`");
    }
}
