/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include "rip_f281x_regs.h"
#include "rip_firmware.h"
#include "{{ name }}.h"

/* The controller and its last inputs and outputs (read them in the CCS watch window). */
static {{ name }}_state controller;
static {{ name }}_in    inputs;
static {{ name }}_out   outputs;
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
/* Linked to run from L0 SARAM (F2812.cmd): the flash set-up may not run from flash, and the
 * control ISR runs without flash wait states. */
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
{% if watchdog_serviced %}
/* Watchdog: OSCCLK / 512 / 64, reset when the 8-bit counter overflows; serviced every step. */
static void rip_watchdog_start(void)
{
    EALLOW;
    SysCtrlRegs.WDCR = 0x002Fu; /* WDCHK = 101, WDPS = 111: /64 */
    EDIS;
}

static void rip_watchdog_service(void)
{
    EALLOW;
    SysCtrlRegs.WDKEY = 0x0055u;
    SysCtrlRegs.WDKEY = 0x00AAu;
    EDIS;
}
{% else %}
/* Watchdog off: write WDDIS with the WDCHK check bits 101. */
static void rip_watchdog_off(void)
{
    EALLOW;
    SysCtrlRegs.WDCR = 0x0068u;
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
    FlashRegs.FSTDBYWAIT.bit.STDBYWAIT = 0x01FFu;
    FlashRegs.FACTIVEWAIT.bit.ACTIVEWAIT = 0x01FFu;
    EDIS;
#if !defined(RIP_HOST)
    asm(" RPT #7 || NOP"); /* let the pipeline settle before the next flash access */
#endif
}

/* An interrupt nobody asked for: stop here in the debugger. */
static interrupt void rip_unexpected_isr(void)
{
    ESTOP0;
    for (;;) {
    }
}

/* PIE: vectors from the PIE table; only TINT0 (group 1, vector 7) enabled. */
static void rip_init_pie(void)
{
    DINT;
    IER = 0x0000u;
    IFR = 0x0000u;
    PieCtrlRegs.PIECTRL.bit.ENPIE = 0u;
    PieCtrlRegs.PIEIER1.all = 0x0000u;
    PieCtrlRegs.PIEIFR1.all = 0x0000u;
    EALLOW;
    PieVectTable.ILLEGAL = &rip_unexpected_isr;
    PieVectTable.XNMI = &rip_unexpected_isr;
    PieVectTable.TINT0 = &rip_timer0_isr;
    EDIS;
    PieCtrlRegs.PIECTRL.bit.ENPIE = 1u;
    PieCtrlRegs.PIEIER1.bit.INTx7 = 1u;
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
/* EV-A: GP Timer 1 counts up/down (symmetric PWM) from HSPCLK / {{ 1u32 << pwm_prescale }}; compare values and
 * pin actions are reloaded when the count passes zero, so each period gets one consistent set. */
static void rip_init_pwm(void)
{
    EvaRegs.T1CON.all = 0x0000u;
    EvaRegs.T1PR = {{ pwm_period }};
    EvaRegs.T1CNT = 0x0000u;
    EvaRegs.CMPR1 = {{ pwm_period }};
    EvaRegs.CMPR2 = {{ pwm_period }};
    EvaRegs.CMPR3 = {{ pwm_period }};
    EvaRegs.ACTRA.all = 0x0000u; /* every PWM pin forced low: motor off */
    EvaRegs.DBTCONA.all = 0x0000u;
    EvaRegs.COMCONA.bit.CLD = 0u;
    EvaRegs.COMCONA.bit.ACTRLD = 0u;
    EvaRegs.COMCONA.bit.SVENABLE = 0u;
    EvaRegs.COMCONA.bit.FCOMPOE = 1u;
    EvaRegs.COMCONA.bit.CENABLE = 1u;
    EvaRegs.T1CON.bit.TMODE = 1u; /* continuous up/down */
    EvaRegs.T1CON.bit.TPS = {{ pwm_prescale }}u;
    EvaRegs.T1CON.bit.TCLKS10 = 0u; /* HSPCLK */
    EvaRegs.T1CON.bit.TECMPR = 1u;
{%- if has_qep %}
    EvaRegs.CAPCONA.all = 0x0000u;
    EvaRegs.CAPCONA.bit.CAP12EN = 3u; /* CAP1/CAP2 pins feed the QEP decoder */
    EvaRegs.T2PR = 0xFFFFu;
    EvaRegs.T2CNT = 0x0000u;
    EvaRegs.T2CON.all = 0x0000u;
    EvaRegs.T2CON.bit.TMODE = 3u; /* directional up/down, from the QEP circuit */
    EvaRegs.T2CON.bit.TCLKS10 = 3u;
    EvaRegs.T2CON.bit.TENABLE = 1u;
{%- endif %}
    EALLOW;
{%- for g in gpamux %}
{{ g.mark }}    {{ g.text }}
{%- endfor %}
{%- if has_qep %}
    GpioMuxRegs.GPAMUX.bit.CAP1Q1_GPIOA8 = 1u;
    GpioMuxRegs.GPAMUX.bit.CAP2Q2_GPIOA9 = 1u;
{%- endif %}
    EDIS;
    EvaRegs.T1CON.bit.TENABLE = 1u;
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
    EALLOW;
    GpioMuxRegs.GPFMUX.bit.SCITXDA_GPIOF4 = 1u;
    GpioMuxRegs.GPFMUX.bit.SCIRXDA_GPIOF5 = 1u;
    EDIS;
}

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
{% endif %}
/* CPU Timer 0: TINT0 every period. PRD + 1 = {{ timer_prd + 1 }} SYSCLKOUT cycles. */
static void rip_init_timer0(void)
{
    CpuTimer0Regs.TCR.bit.TSS = 1u;
    CpuTimer0Regs.PRD.all = {{ timer_prd }}UL;
    CpuTimer0Regs.TPR.all = 0x0000u;
    CpuTimer0Regs.TPRH.all = 0x0000u;
    CpuTimer0Regs.TCR.bit.TRB = 1u;
    CpuTimer0Regs.TCR.bit.SOFT = 0u;
    CpuTimer0Regs.TCR.bit.FREE = 0u; /* stop at a breakpoint */
    CpuTimer0Regs.TCR.bit.TIF = 1u;
    CpuTimer0Regs.TCR.bit.TIE = 1u;
    CpuTimer0Regs.TCR.bit.TSS = 0u;
}

void rip_firmware_init(void)
{
{%- if watchdog_serviced %}
    rip_watchdog_start();
{%- else %}
    rip_watchdog_off();
{%- endif %}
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
{%- if telemetry.is_some() %}
    rip_init_sci();
{%- endif %}
    {{ name }}_init(&controller);
{%- if has_params %}
    {{ name }}_params_init(&{{ name }}_params);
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
    {
{%- for w in writes %}
{{ w.mark }}        {{ w.text }}
{%- endfor %}
    }
{%- endif %}
{%- if let Some(t) = telemetry %}
{{ t.mark }}    rip_telemetry_count++;
{{ t.mark }}    if (rip_telemetry_count >= RIP_TELEMETRY_STEPS) {
{{ t.mark }}        rip_telemetry_count = 0u;
{{ t.mark }}        rip_send({{ t.value }});
{{ t.mark }}    }
{%- endif %}
{%- if watchdog_serviced %}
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
