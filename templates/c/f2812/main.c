/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include "rip_f281x_regs.h"
#include "rip_firmware.h"
#include "{{ name }}.h"

/* The controller and its last inputs and outputs (read them in the CCS watch window).
 * Under TI's COFF ABI the run-time start-up (c_int00) does not zero uninitialised statics:
 * they hold whatever the RAM held. Every static of this file is therefore set by code in
 * rip_firmware_init() before the first interrupt. */
static {{ name }}_state controller;
static {{ name }}_in    inputs;
static {{ name }}_out   outputs;
static const {{ name }}_in  rip_inputs_none = {0};
static const {{ name }}_out rip_outputs_none = {0};
{%- if has_params %}

/* The live parameters, in RAM for the debugger's watch window: set to their defaults at
 * start-up, handed to the controller every period through the bounds-checked setter (a value
 * outside its bounds is not used), and read back after the step. */
volatile {{ name }}_parameters {{ name }}_params;
{%- endif %}
{%- if has_qep %}

/* The QEP counter is 16 bits; its change each step is added to a 32-bit count. */
static uint16_t rip_qep_last;
static int32_t  rip_qep_count;
{%- endif %}
{%- if let Some(t) = telemetry %}

/* Telemetry: one line of decimal text every RIP_TELEMETRY_STEPS steps. */
#define RIP_TELEMETRY_STEPS {{ t.steps }}u
static uint16_t rip_telemetry_count;
{%- endif %}

#if !defined(RIP_HOST)
/* Linked to run from L0 SARAM (F2812.cmd): the flash set-up may not run from flash it is
 * changing (SPRU078), and the ISR's own code runs without wait states. What the ISR calls,
 * {{ name }}_step() (.text) and the run-time library's software floating point,
 * runs from flash at the wait states rip_init_flash() sets, with the flash pipeline on. */
#pragma CODE_SECTION(rip_init_flash, "ramfuncs");
#pragma CODE_SECTION(rip_timer0_isr, "ramfuncs");
#endif

static void rip_init_flash(void);

/* Busy-waits: each pass takes at least 4 CPU cycles (27 ns at 150 MHz). No wait on the host. */
static void rip_spin(uint32_t n)
{
#if defined(RIP_HOST)
    (void)n;
#else
    volatile uint32_t i;
    for (i = 0u; i < n; i++) {
    }
#endif
}

/* Watchdog off: WDDIS = 1 with the WDCHK check bits 101 (any other WDCHK resets the chip).
 * code_start (rip_codestart.asm) already did this before the C run-time; it is done again
 * here for a debugger that loads the program and starts it at _c_int00. */
static void rip_watchdog_off(void)
{
    EALLOW;
    SysCtrlRegs.WDCR = 0x0068u;
    EDIS;
}
{% if let Some(w) = watchdog %}
/* Watchdog on: a reset {{ w.timeout }} after the last service unless the control step services
 * it (every {{ w.period }}). The counter is cleared first, so the first step has the whole
 * timeout. SCSR keeps its reset value: WDENINT = 0, an overflow resets the chip. */
static void rip_watchdog_start(void)
{
    EALLOW;
    SysCtrlRegs.WDKEY = 0x0055u;
    SysCtrlRegs.WDKEY = 0x00AAu;
    /* WDDIS = 0, WDCHK = 101, WDPS = {{ w.wdps }}: OSCCLK / 512 / {{ w.divider }} */
    SysCtrlRegs.WDCR = {{ w.wdcr }};
    EDIS;
}

/* Clears the watchdog counter: 0x55 then 0xAA to WDKEY. */
static void rip_watchdog_service(void)
{
    EALLOW;
    SysCtrlRegs.WDKEY = 0x0055u;
    SysCtrlRegs.WDKEY = 0x00AAu;
    EDIS;
}
{% endif %}
/* PLL: OSCCLK x {{ pll_div }} / 2; peripheral clocks on. */
static void rip_init_clocks(void)
{
    EALLOW;
    if (SysCtrlRegs.PLLCR.bit.DIV != {{ pll_div }}u) {
        SysCtrlRegs.PLLCR.bit.DIV = {{ pll_div }}u;
        EDIS;
        rip_spin(40000u); /* lock time: 131072 OSCCLK cycles, 4.4 ms; longer at any clock */
        EALLOW;
    }
    SysCtrlRegs.HISPCP.all = {{ hispcp }}u; /* HSPCLK = SYSCLKOUT / 2 */
    SysCtrlRegs.LOSPCP.all = 2u; /* LSPCLK = SYSCLKOUT / 4 */
    SysCtrlRegs.PCLKCR.bit.EVAENCLK = 1u;
    SysCtrlRegs.PCLKCR.bit.ADCENCLK = 1u;
{%- if telemetry.is_some() %}
    SysCtrlRegs.PCLKCR.bit.SCIAENCLK = 1u;
{%- endif %}
    EDIS;
}

/* Copies `ramfuncs` from flash to L0 SARAM (nothing to copy on the host). */
static void rip_copy_ramfuncs(void)
{
    const uint16_t *src = &RamfuncsLoadStart;
    uint16_t *dst = &RamfuncsRunStart;
    while (src < &RamfuncsLoadEnd) {
        *dst++ = *src++;
    }
}

/* Flash wait states for 150 MHz (SPRS174); runs from RAM. */
static void rip_init_flash(void)
{
    EALLOW;
    FlashRegs.FOPT.bit.ENPIPE = 1u;
    FlashRegs.FBANKWAIT.bit.PAGEWAIT = 5u;
    FlashRegs.FBANKWAIT.bit.RANDWAIT = 5u;
    FlashRegs.FOTPWAIT.bit.OTPWAIT = 8u;
    /* Whole registers: the counts are 9 bits (SPRU078), while TI's v1.00 header declares 8 */
    FlashRegs.FSTDBYWAIT.all = 0x01FFu;
    FlashRegs.FACTIVEWAIT.all = 0x01FFu;
    EDIS;
#if !defined(RIP_HOST)
    asm(" RPT #7 || NOP"); /* let the pipeline settle before the next flash access */
#endif
}

{%- if has_pwm %}

/* The safe state at once, whatever EV-A is doing: the bridge pins ({{ bridge_pins }}) become
 * GPIO outputs driven low (data latch cleared first, then the direction, then the mux, so no
 * pin is ever driven high on the way; SPRU078, GPIO MUX and data registers). */
static void rip_bridge_off(void)
{
    EALLOW;
    GpioDataRegs.GPACLEAR.all = {{ bridge_mask }};
    GpioMuxRegs.GPADIR.all |= {{ bridge_mask }};
    GpioMuxRegs.GPAMUX.all &= (uint16_t)~{{ bridge_mask }};
    EDIS;
}
{%- endif %}
{%- if trip %}

/* Set by a trip: the bridge stays off until the next reset (read it in the watch window). */
static volatile uint16_t rip_tripped;

/* PDPINTA, the driver's fault output: EV-A has already put PWM1..PWM6 in high impedance in
 * hardware (SPRU065, Power Drive Protection); the bridge pins are then driven low as GPIO,
 * and the trip latches until reset. */
static interrupt void rip_pdpinta_isr(void)
{
    rip_bridge_off();
    rip_tripped = 1u;
    EvaRegs.EVAIFRA.all = 0x0001u; /* PDPINTA flag (write 1 to clear) */
    PieCtrlRegs.PIEACK.all = PIEACK_GROUP1;
}
{%- endif %}

/* Every vector the firmware does not use: an interrupt nobody asked for (an illegal
 * instruction among them). The bridge goes off first; then stop here in the debugger
 * (PieCtrlRegs.PIECRTL.bit.PIEVECT holds the address of the vector that was fetched). */
static interrupt void rip_unexpected_isr(void)
{
{%- if has_pwm %}
    rip_bridge_off();
{%- endif %}
    ESTOP0;
    for (;;) {
    }
}

/* PIE: all 128 vectors (SPRU078: 32 CPU vectors, then 12 groups of 8) first point at
 * rip_unexpected_isr, as TI's DSP281x_DefaultIsr.c does; then TINT0 (group 1, vector 7) at
 * the control step, the only interrupt enabled. */
static void rip_init_pie(void)
{
    PINT *const vector = (PINT *)(void *)&PieVectTable;
    uint16_t i;
    DINT;
    IER = 0x0000u;
    IFR = 0x0000u;
    PieCtrlRegs.PIECRTL.all = 0x0000u; /* ENPIE = 0: vectors from the boot ROM while changing */
    PieCtrlRegs.PIEIER1.all = 0x0000u;
    PieCtrlRegs.PIEIFR1.all = 0x0000u;
    EALLOW;
    for (i = 0u; i < RIP_PIE_VECTORS; i++) {
        vector[i] = &rip_unexpected_isr;
    }
    PieVectTable.TINT0 = &rip_timer0_isr;
{%- if trip %}
    PieVectTable.PDPINTA = &rip_pdpinta_isr;
{%- endif %}
    EDIS;
    PieCtrlRegs.PIECRTL.all = 0x0001u; /* ENPIE = 1 */
{%- if trip %}
    PieCtrlRegs.PIEIER1.all = 0x0041u; /* INTx7: TINT0; INTx1: PDPINTA */
{%- else %}
    PieCtrlRegs.PIEIER1.all = 0x0040u; /* INTx7: TINT0 */
{%- endif %}
    PieCtrlRegs.PIEACK.all = PIEACK_GROUP1;
    IER |= M_INT1;
}
{% if has_adc %}
/* ADC: bandgap and reference, then the core; SEQ1 converts continuously, so ADCRESULTn always
 * holds a conversion at most one sequence (a few us) old. ADCCLK = HSPCLK / 6 = 12.5 MHz. */
static void rip_init_adc(void)
{
    AdcRegs.ADCTRL3.bit.ADCBGRFDN = 3u;
    rip_spin(300000u); /* 8 ms */
    AdcRegs.ADCTRL3.bit.ADCPWDN = 1u;
    rip_spin(1000u); /* 20 us */
    AdcRegs.ADCTRL3.bit.ADCCLKPS = 3u;
    AdcRegs.ADCTRL1.bit.CPS = 0u;
    AdcRegs.ADCTRL1.bit.ACQ_PS = 15u; /* sample-and-hold window: 16 ADCCLK */
    AdcRegs.ADCTRL1.bit.SEQ_CASC = 0u; /* SEQ1 on its own */
    AdcRegs.ADCTRL1.bit.CONT_RUN = 1u;
    AdcRegs.ADCMAXCONV.bit.MAX_CONV1 = {{ adc_max_conv }}u;
{%- for c in adc_channels %}
{{ c.mark }}    {{ c.text }}
{%- endfor %}
    AdcRegs.ADCTRL2.bit.SOC_SEQ1 = 1u;
}
{% endif %}
{%- if has_pwm %}
/* EV-A (SPRU065), every register written whole. GP Timer 1 counts up/down (symmetric PWM) from
 * HSPCLK / {{ 1u32 << pwm_prescale }}; the compare values and pin actions are reloaded when the count
 * passes zero, so each period gets one consistent set.
 *
 * Debugger halt: T1CON FREE = 0, SOFT = 1, so on a breakpoint Timer 1 finishes its period
 * (SPRU065, TxCON: "stop after current timer period is complete"), which in up/down mode ends
 * at T1CNT = 0. There every compare output set "active high" is low (it is high only while
 * T1CNT >= CMPRx, and the step never writes CMPRx below 1): {{ enable_pin }}, the bridge
 * enable, is low and the bridge is off. The enable is never a forced level, which no timer
 * stop would change; the direction pins are, and keep their level (harmless with the enable
 * low). README.md lists these facts with their sources and the bench check.
 *
{%- if trip %}
 * PDPINTA: enabled (EVAIMRA.PDPINTA = 1) and routed (GPDMUX bit 0): a low from the driver's
 * fault output puts PWM1..PWM6 in high impedance in hardware, and rip_pdpinta_isr() latches
 * the bridge off. */
{%- else %}
 * PDPINTA: masked (EVAIMRA written whole, PDPINTA = 0): the model wires no fault line to it
 * (the hbridge's `trip`); left enabled, a floating pin would put PWM1..6 in high impedance at
 * random. */
{%- endif %}
static void rip_init_pwm(void)
{
    /* FREE = 0, SOFT = 1, TMODE = 01 up/down, TPS = {{ pwm_prescale }}, TENABLE = 0, HSPCLK, TECMPR = 0 */
    EvaRegs.T1CON.all = {{ t1con_stopped }};
    EvaRegs.T1CNT = 0x0000u;
    EvaRegs.T1PR = {{ pwm_period }};
    /* INDCOE = 0: PWM1..6 enabled together (FCOMPOE), trip by PDPINTA; no QEP index, no EVASOC */
    EvaRegs.EXTCONA.all = 0x0000u;
    EvaRegs.COMCONA.all = 0x0000u; /* CENABLE = 0: CMPRx and ACTRA written directly (no shadow) */
    EvaRegs.CMPR1 = {{ pwm_period }};
    EvaRegs.CMPR2 = {{ pwm_period }};
    EvaRegs.CMPR3 = {{ pwm_period }};
    EvaRegs.ACTRA.all = 0x0000u; /* every PWM pin forced low: motor off */
    EvaRegs.DBTCONA.all = 0x0000u; /* no dead band: the direction pins are static levels */
    /* CENABLE = 1, CLD = 00 and ACTRLD = 00 (reload at T1CNT = 0), SVENABLE = 0, FCOMPOE = 1 */
    EvaRegs.COMCONA.all = 0x8200u;
    /* T1PWM/T2PWM unused: TCMPOE = 0, no ADC start from the timers, TxCTRIPE = 0 */
    EvaRegs.GPTCONA.all = 0x0000u;
{%- if trip %}
    /* PDPINTA enabled: the hardware trip (see above); no compare or Timer 1 interrupts */
    EvaRegs.EVAIMRA.all = 0x0001u;
{%- else %}
    /* PDPINTA masked (see above); no compare or Timer 1 interrupts */
    EvaRegs.EVAIMRA.all = 0x0000u;
{%- endif %}
    EvaRegs.EVAIMRB.all = 0x0000u; /* no Timer 2 interrupts */
    EvaRegs.EVAIMRC.all = 0x0000u; /* no capture interrupts */
    /* clear every flag (write 1): PDPINTA, CMP1..3INT, T1P/C/UF/OFINT; bits 6:4 reserved */
    EvaRegs.EVAIFRA.all = {{ evaifra_clear }};
    EvaRegs.EVAIFRB.all = 0x000Fu; /* T2P/C/UF/OFINT */
    EvaRegs.EVAIFRC.all = 0x0007u; /* CAP1..3INT */
    EALLOW;
{%- for g in gpamux %}
{{ g.mark }}    {{ g.text }}
{%- endfor %}
{%- if trip %}
    GpioMuxRegs.GPDMUX.bit.T1CTRIP_PDPA_GPIOD0 = 1u; /* the PDPINTA pin to EV-A */
{%- endif %}
    EDIS;
    EvaRegs.T1CON.all = {{ t1con_running }}; /* TENABLE = 1 */
}
{% endif %}
{%- if has_qep %}
/* EV-A QEP1/QEP2 on GP Timer 2 (x4 decoding, 16 bits); rip_timer0_isr() extends it to 32 bits. */
static void rip_init_qep(void)
{
    /* CAPRES = 0 (clear), CAP12EN = 11: CAP1/CAP2 pins feed the QEP decoder */
    EvaRegs.CAPCONA.all = 0x6000u;
    EvaRegs.T2PR = 0xFFFFu;
    EvaRegs.T2CNT = 0x0000u;
    /* FREE = 1: counts through a debugger halt; TMODE = 11 directional, TCLKS10 = 11 QEP,
     * TENABLE = 1 */
    EvaRegs.T2CON.all = 0x9870u;
    rip_qep_last = 0x0000u; /* the arm's position at start-up is its zero */
    rip_qep_count = 0;
    EALLOW;
    GpioMuxRegs.GPAMUX.bit.CAP1Q1_GPIOA8 = 1u;
    GpioMuxRegs.GPAMUX.bit.CAP2Q2_GPIOA9 = 1u;
    EDIS;
}
{% endif %}
{%- if let Some(t) = telemetry %}
/* SCI-A: 8N1, transmit FIFO on; BRR = LSPCLK / (8 x baud) - 1 = {{ t.brr }}. */
static void rip_init_sci(void)
{
    SciaRegs.SCICCR.all = 0x0007u; /* one stop bit, no parity, 8 data bits */
    SciaRegs.SCICTL1.all = 0x0003u; /* TX and RX on, held in reset */
    SciaRegs.SCICTL2.all = 0x0000u;
    SciaRegs.SCIHBAUD = {{ t.brr / 256 }}u;
    SciaRegs.SCILBAUD = {{ t.brr % 256 }}u;
    SciaRegs.SCIFFTX.all = 0xE040u; /* FIFO on, TX FIFO out of reset */
    SciaRegs.SCIFFCT.all = 0x0000u;
    SciaRegs.SCICTL1.all = 0x0023u; /* out of reset */
    rip_telemetry_count = 0u;
    EALLOW;
    GpioMuxRegs.GPFMUX.bit.SCITXDA_GPIOF4 = 1u;
    GpioMuxRegs.GPFMUX.bit.SCIRXDA_GPIOF5 = 1u;
    EDIS;
}

{%- if !t.status.is_empty() %}

/* Queues `v` as decimal text, then, when `status` is not 0, a space and `status` in decimal (the
 * rip link's flag bits of what stopped the bridge: 8 tripped, 16 a calibration failed), and
 * CR LF, if the 16-word transmit FIFO has room; else drops the line, so the control step never
 * waits for the serial line. */
static void rip_send(int32_t v, uint16_t status)
{
    uint16_t digits[12];
    uint16_t n = 0u;
    uint16_t s = 0u;
    uint16_t k = status;
    uint32_t m = v < 0 ? (uint32_t)0u - (uint32_t)v : (uint32_t)v;
    do {
        digits[n] = (uint16_t)('0' + (uint16_t)(m % 10u));
        n++;
        m /= 10u;
    } while (m != 0u);
    while (k != 0u) { /* the status digits after the reading's, lowest first */
        digits[n + s] = (uint16_t)('0' + k % 10u);
        s++;
        k /= 10u;
    }
    if (SciaRegs.SCIFFTX.bit.TXFFST > (uint16_t)(16u - 3u - n - (s == 0u ? 0u : s + 1u))) {
        return;
    }
    if (v < 0) {
        SciaRegs.SCITXBUF = (uint16_t)'-';
    }
    for (k = n; k > 0u; k--) {
        SciaRegs.SCITXBUF = digits[k - 1u];
    }
    if (s != 0u) {
        SciaRegs.SCITXBUF = (uint16_t)' ';
        for (k = n + s; k > n; k--) {
            SciaRegs.SCITXBUF = digits[k - 1u];
        }
    }
    SciaRegs.SCITXBUF = (uint16_t)'\r';
    SciaRegs.SCITXBUF = (uint16_t)'\n';
}
{%- else %}

/* Queues `v` as decimal text and CR LF if the 16-word transmit FIFO has room; else drops it, so
 * the control step never waits for the serial line. */
static void rip_send(int32_t v)
{
    uint16_t digits[12];
    uint16_t n = 0u;
    uint32_t m = v < 0 ? (uint32_t)0u - (uint32_t)v : (uint32_t)v;
    do {
        digits[n] = (uint16_t)('0' + (uint16_t)(m % 10u));
        n++;
        m /= 10u;
    } while (m != 0u);
    if (SciaRegs.SCIFFTX.bit.TXFFST > (uint16_t)(16u - 3u - n)) {
        return;
    }
    if (v < 0) {
        SciaRegs.SCITXBUF = (uint16_t)'-';
    }
    while (n > 0u) {
        n--;
        SciaRegs.SCITXBUF = digits[n];
    }
    SciaRegs.SCITXBUF = (uint16_t)'\r';
    SciaRegs.SCITXBUF = (uint16_t)'\n';
}
{%- endif %}
{% endif %}
/* CPU Timer 0: TINT0 every period. PRD + 1 = {{ timer_prd + 1 }} SYSCLKOUT cycles. */
static void rip_init_timer0(void)
{
    CpuTimer0Regs.TCR.all = 0x0010u; /* TSS = 1: stopped */
    CpuTimer0Regs.PRD.all = {{ timer_prd }}UL;
    CpuTimer0Regs.TPR.all = 0x0000u;
    CpuTimer0Regs.TPRH.all = 0x0000u;
    /* TIF = 1 (clear), TIE = 1, FREE = SOFT = 0 (stops at a breakpoint), TRB = 1 (reload),
     * TSS = 0 */
    CpuTimer0Regs.TCR.all = 0xC020u;
}
{%- if status_pin.is_some() %}

/* The calibration's status pin: XF as the GPIO output GPIOF14, low (SPRU078: GPFMUX bit 14
 * XF_GPIOF14 = 0 selects GPIO, GPFDIR bit 14 = 1 an output, GPFCLEAR bit 14 drives it low; the
 * latch is cleared before the pin becomes an output). The eZdsp F2812 lights its user LED DS2
 * from XF (Spectrum Digital's eZdsp F2812 technical reference; not checked on a board). */
static void rip_init_status_pin(void)
{
    EALLOW;
    GpioDataRegs.GPFCLEAR.bit.GPIOF14 = 1u;
    GpioMuxRegs.GPFMUX.bit.XF_GPIOF14 = 0u;
    GpioMuxRegs.GPFDIR.bit.GPIOF14 = 1u;
    EDIS;
}
{%- endif %}

void rip_firmware_init(void)
{
    rip_watchdog_off();
    rip_init_clocks();
    rip_copy_ramfuncs();
    rip_init_flash();
    rip_init_pie();
{%- if has_adc %}
    rip_init_adc();
{%- endif %}
{%- if has_pwm %}
    rip_init_pwm();
{%- endif %}
{%- if has_qep %}
    rip_init_qep();
{%- endif %}
{%- if telemetry.is_some() %}
    rip_init_sci();
{%- endif %}
{%- if status_pin.is_some() %}
    rip_init_status_pin();
{%- endif %}
    inputs = rip_inputs_none;
    outputs = rip_outputs_none;
{%- if trip %}
    rip_tripped = 0u;
{%- endif %}
    {{ name }}_init(&controller);
{%- if has_params %}
    {{ name }}_params_init(&{{ name }}_params);
{%- endif %}
{%- if watchdog.is_some() %}
    rip_watchdog_start();
{%- endif %}
    rip_init_timer0();
    EINT;
    ERTM;
}

/* Once per period: sensors -> {{ name }}_step() -> actuators. */
interrupt void rip_timer0_isr(void)
{
{%- for r in reads %}
{{ r.mark }}    {{ r.text }}
{%- endfor %}
{%- if has_params %}
    (void){{ name }}_set_params(&controller, &{{ name }}_params);
{%- endif %}
    {{ name }}_step(&controller, &inputs, &outputs);
{%- if has_params %}
    {{ name }}_get_params(&controller, &{{ name }}_params);
{%- endif %}
{%- if has_pwm %}
{%- if trip %}
    if (rip_tripped == 0u) { /* after a trip the pins stay GPIO low */
{%- else %}
    {
{%- endif %}
{%- for w in writes %}
{{ w.mark }}        {{ w.text }}
{%- endfor %}
    }
{%- endif %}
{%- if let Some(failed) = status_pin %}
    if ({{ failed }}) {
        /* XF high (the eZdsp's LED DS2): a calibration failed, the bridge is off */
        GpioDataRegs.GPFSET.bit.GPIOF14 = 1u;
    }
{%- endif %}
{%- if let Some(t) = telemetry %}
{{ t.mark }}    rip_telemetry_count++;
{{ t.mark }}    if (rip_telemetry_count >= RIP_TELEMETRY_STEPS) {
{{ t.mark }}        rip_telemetry_count = 0u;
{%- if !t.status.is_empty() %}
{{ t.mark }}        uint16_t status = 0u;
{%- for s in t.status %}
{{ t.mark }}        status = (uint16_t)(status | {{ s }});
{%- endfor %}
{{ t.mark }}        rip_send({{ t.value }}, status);
{%- else %}
{{ t.mark }}        rip_send({{ t.value }});
{%- endif %}
{{ t.mark }}    }
{%- endif %}
{%- if watchdog.is_some() %}
    rip_watchdog_service();
{%- endif %}
    PieCtrlRegs.PIEACK.all = PIEACK_GROUP1;
}

#if !defined(RIP_HOST)
int main(void)
{
    rip_firmware_init();
    for (;;) {
        /* everything happens in rip_timer0_isr() */
    }
}
#endif
