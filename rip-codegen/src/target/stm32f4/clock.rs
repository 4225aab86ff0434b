//! The STM32F407's clock tree, computed from the board's crystal (RM0090 §6, "Reset and clock
//! control"): HSE → PLL (÷M, ×N, ÷P; ÷Q for USB) → SYSCLK → AHB (HCLK) → APB1 (PCLK1), APB2
//! (PCLK2), and the timer clocks, which are the APB clock when its prescaler is 1 and twice it
//! otherwise (RM0090 §6.2, "the timer clock frequencies are automatically set").

/// RM0090 §6.3.2 (RCC_PLLCFGR) and the datasheet (DS8626 Table 17 and §6.3.11): VCO input
/// 1–2 MHz (2 MHz recommended against jitter), VCO output 100–432 MHz, PLLM 2..63, PLLN
/// 50..432, PLLP 2/4/6/8, PLLQ 2..15, USB clock 48 MHz.
const VCO_IN: (f64, f64) = (1e6, 2e6);
const VCO_OUT: (f64, f64) = (100e6, 432e6);
/// Highest HCLK, PCLK1 and PCLK2, Hz (DS8626 §6.3.1, scale 1, no over-drive on the F407).
pub const MAX_HCLK: f64 = 168e6;
/// Highest PCLK1 (APB1), Hz.
pub const MAX_PCLK1: f64 = 42e6;
/// Highest PCLK2 (APB2), Hz.
pub const MAX_PCLK2: f64 = 84e6;
/// HCLK per flash wait state at 2.7–3.6 V (RM0090 §3.5.1, Table 10: 0 WS up to 30 MHz, 5 WS up to 168 MHz).
const FLASH_HZ_PER_WS: f64 = 30e6;

/// A clock-tree setting and what it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockTree {
    /// Crystal, Hz.
    pub hse_hz: f64,
    /// PLL input divider.
    pub pllm: u32,
    /// PLL multiplier.
    pub plln: u32,
    /// PLL divider for SYSCLK (2, 4, 6, 8).
    pub pllp: u32,
    /// PLL divider for the USB/SDIO clock.
    pub pllq: u32,
    /// AHB prescaler (1, 2, 4, … 512).
    pub ahb_div: u32,
    /// APB1 prescaler (1, 2, 4, 8, 16).
    pub apb1_div: u32,
    /// APB2 prescaler (1, 2, 4, 8, 16).
    pub apb2_div: u32,
}

impl ClockTree {
    /// The setting for `sysclk_hz` from a `hse_hz` crystal: the exact SYSCLK if the PLL makes it,
    /// with a 48 MHz USB clock if it can, at the highest VCO input (RM0090: 2 MHz limits jitter);
    /// each bus at the smallest divider within its limit.
    pub fn new(hse_hz: f64, sysclk_hz: f64) -> Result<ClockTree, String> {
        if !(4e6..=26e6).contains(&hse_hz) {
            return Err(format!("the HSE oscillator runs from a 4-26 MHz crystal, not {hse_hz} Hz"));
        }
        if !(sysclk_hz > 0.0 && sysclk_hz <= MAX_HCLK) {
            return Err(format!("SYSCLK must be at most 168 MHz, not {sysclk_hz} Hz"));
        }
        let mut best: Option<(ClockTree, (f64, bool, f64))> = None;
        for pllm in 2..=63u32 {
            let vin = hse_hz / f64::from(pllm);
            if !(VCO_IN.0..=VCO_IN.1).contains(&vin) {
                continue;
            }
            for plln in 50..=432u32 {
                let vco = vin * f64::from(plln);
                if !(VCO_OUT.0..=VCO_OUT.1).contains(&vco) {
                    continue;
                }
                for pllp in [2u32, 4, 6, 8] {
                    let sys = vco / f64::from(pllp);
                    if sys > MAX_HCLK {
                        continue;
                    }
                    let Some(pllq) = (2..=15u32).find(|q| vco / f64::from(*q) <= 48e6) else { continue };
                    // Ordered: SYSCLK error, then a USB clock off 48 MHz, then a lower VCO input.
                    let key = ((sys - sysclk_hz).abs(), vco / f64::from(pllq) != 48e6, -vin);
                    let t = ClockTree { hse_hz, pllm, plln, pllp, pllq, ahb_div: 1, apb1_div: 1, apb2_div: 1 };
                    if best.as_ref().is_none_or(|(_, k)| key < *k) {
                        best = Some((t, key));
                    }
                }
            }
        }
        let (mut t, _) = best.ok_or("no PLL setting reaches that SYSCLK")?;
        if ((t.sysclk() - sysclk_hz) / sysclk_hz).abs() > 1e-9 {
            return Err(format!(
                "the PLL cannot make {sysclk_hz} Hz exactly from a {hse_hz} Hz crystal; the nearest is {} Hz",
                t.sysclk()
            ));
        }
        t.apb1_div = smallest_div(t.hclk(), MAX_PCLK1, 16);
        t.apb2_div = smallest_div(t.hclk(), MAX_PCLK2, 16);
        Ok(t)
    }

    /// The PLL's VCO input, Hz.
    pub fn vco_in(&self) -> f64 {
        self.hse_hz / f64::from(self.pllm)
    }
    /// The PLL's VCO output, Hz.
    pub fn vco_out(&self) -> f64 {
        self.vco_in() * f64::from(self.plln)
    }
    /// SYSCLK, Hz.
    pub fn sysclk(&self) -> f64 {
        self.vco_out() / f64::from(self.pllp)
    }
    /// The USB OTG FS / SDIO / RNG clock, Hz.
    pub fn usb(&self) -> f64 {
        self.vco_out() / f64::from(self.pllq)
    }
    /// HCLK (AHB, the core and SysTick), Hz.
    pub fn hclk(&self) -> f64 {
        self.sysclk() / f64::from(self.ahb_div)
    }
    /// PCLK1 (APB1), Hz.
    pub fn pclk1(&self) -> f64 {
        self.hclk() / f64::from(self.apb1_div)
    }
    /// PCLK2 (APB2: TIM1, ADC1, USART1), Hz.
    pub fn pclk2(&self) -> f64 {
        self.hclk() / f64::from(self.apb2_div)
    }
    /// The clock of the APB1 timers (TIM2..7, TIM12..14), Hz.
    pub fn tim_apb1(&self) -> f64 {
        timer_clock(self.pclk1(), self.apb1_div)
    }
    /// The clock of the APB2 timers (TIM1, TIM8..11), Hz.
    pub fn tim_apb2(&self) -> f64 {
        timer_clock(self.pclk2(), self.apb2_div)
    }
    /// Flash wait states for HCLK at 2.7–3.6 V (FLASH_ACR.LATENCY).
    pub fn flash_wait_states(&self) -> u32 {
        ((self.hclk() / FLASH_HZ_PER_WS).ceil() as u32).saturating_sub(1)
    }

    /// RCC_PLLCFGR: PLLSRC = HSE and the four dividers (PLLP encoded as P/2 - 1).
    pub fn pllcfgr(&self) -> u32 {
        self.pllm | (self.plln << 6) | ((self.pllp / 2 - 1) << 16) | (1 << 22) | (self.pllq << 24)
    }
    /// RCC_CFGR.HPRE: 0 for /1, else 0b1000 | log2(div) - 1.
    pub fn hpre(&self) -> u32 {
        if self.ahb_div == 1 { 0 } else { 0b1000 | (self.ahb_div.trailing_zeros() - 1) }
    }
    /// RCC_CFGR.PPRE1.
    pub fn ppre1(&self) -> u32 {
        ppre(self.apb1_div)
    }
    /// RCC_CFGR.PPRE2.
    pub fn ppre2(&self) -> u32 {
        ppre(self.apb2_div)
    }
}

/// PPREx: 0 for /1, else 0b100 | log2(div) - 1.
fn ppre(div: u32) -> u32 {
    if div == 1 { 0 } else { 0b100 | (div.trailing_zeros() - 1) }
}

fn timer_clock(pclk: f64, div: u32) -> f64 {
    if div == 1 { pclk } else { 2.0 * pclk }
}

fn smallest_div(clock: f64, max: f64, largest: u32) -> u32 {
    let mut d = 1;
    while clock / f64::from(d) > max && d < largest {
        d *= 2;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_discovery_tree_is_the_one_rm0090_describes() {
        let t = ClockTree::new(8e6, 168e6).unwrap();
        assert_eq!((t.pllm, t.plln, t.pllp, t.pllq), (4, 168, 2, 7));
        assert_eq!((t.ahb_div, t.apb1_div, t.apb2_div), (1, 4, 2));
        assert_eq!((t.hclk(), t.pclk1(), t.pclk2()), (168e6, 42e6, 84e6));
        assert_eq!((t.tim_apb1(), t.tim_apb2(), t.usb()), (84e6, 168e6, 48e6));
        assert_eq!(t.flash_wait_states(), 5);
        // RCC_PLLCFGR: M = 4, N = 168 << 6, P = 2 -> 00, HSE, Q = 7 << 24.
        assert_eq!(t.pllcfgr(), 4 | (168 << 6) | (1 << 22) | (7 << 24));
        assert_eq!((t.hpre(), t.ppre1(), t.ppre2()), (0, 0b101, 0b100));
    }

    #[test]
    fn slower_trees_keep_their_buses_and_wait_states_in_step() {
        let t = ClockTree::new(8e6, 84e6).unwrap();
        assert_eq!((t.apb1_div, t.apb2_div), (2, 1));
        assert_eq!((t.tim_apb1(), t.tim_apb2()), (84e6, 84e6));
        assert_eq!(t.flash_wait_states(), 2);
        assert_eq!(ClockTree::new(25e6, 30e6).unwrap().flash_wait_states(), 0);
        assert!(ClockTree::new(8e6, 180e6).is_err());
        assert!(ClockTree::new(30e6, 168e6).is_err());
    }
}
