/*
 * rip_f281x_regs.h - register map of the TMS320F2812 peripherals used by the
 * firmware that rip generates for the eZdsp F2812.
 *
 * Written for the rip project from TI's published register descriptions.
 * Register and bit-field names are spelled as in TI's DSP281x header files, so
 * code written against those headers (AdcRegs.ADCTRL1.bit.ACQ_PS,
 * EvaRegs.T1CON.all, PieVectTable.TINT0, ...) reads the same here.
 *
 * References (TI literature numbers):
 *   SPRS174  TMS320F281x Data Manual: memory map, peripheral frames
 *   SPRU060  TMS320x281x Analog-to-Digital Converter (ADC) Reference Guide
 *   SPRU065  TMS320x281x Event Manager (EV) Reference Guide
 *   SPRU078  TMS320x281x System Control and Interrupts Reference Guide
 *            (clocking, watchdog, CPU timers, GPIO, PIE, flash registers)
 *   SPRU051  TMS320x281x Serial Communications Interface (SCI) Reference Guide
 *
 * Conventions
 *   - Every register is 16 bits (CpuTimer TIM/PRD are 32-bit pairs). Only the
 *     <stdint.h> types uint16_t and uint32_t are used: the C28x has a 16-bit
 *     char, so there is no uint8_t on the target.
 *   - A register with fields is `union { uint16_t all; struct ... bit; }`.
 *     Bit-fields are listed LSB first. TI's cl2000 and gcc on x86 both
 *     allocate bit-fields from the least significant bit, so one header serves
 *     both. (uint16_t bit-fields are an implementation-defined type that
 *     C99 allows; gcc accepts them silently under -std=c99 -Wpedantic.)
 *   - "rsvdN" members are reserved bits/words: write 0, never rely on them.
 *   - Each structure covers its peripheral frame word for word; the checks at
 *     the end of this file fail the build if a size or offset is wrong.
 *
 * Two modes
 *   Target (default): compile with TI cl2000 (C28x, COFF ABI) in Code Composer
 *     Studio. The register blocks are external objects that rip_f281x_regs.c
 *     places, with #pragma DATA_SECTION, into sections that F2812.cmd puts on
 *     the peripheral frames. `interrupt` is the cl2000 keyword; EALLOW and
 *     friends are single C28x instructions.
 *   Host (-DRIP_HOST): gcc/clang on the build machine. The register blocks are
 *     ordinary zero-initialised objects defined in rip_f281x_regs.c, so the
 *     whole firmware compiles and links, and a test harness can write inputs
 *     (AdcRegs.ADCRESULT0) and read outputs (EvaRegs.CMPR1). `interrupt`
 *     expands to nothing; EALLOW/EDIS/EINT/DINT/ERTM/DRTM/ESTOP0 are no-ops;
 *     PieVectTable holds plain `void (*)(void)` pointers the harness can call.
 *     Nothing changes by itself in host mode: a status bit the firmware polls
 *     (ADCST.INT_SEQ1, SCICTL2.TXRDY, ...) only changes when the harness
 *     writes it. rip_host_hw_reset() zeroes every block again.
 */
#ifndef RIP_F281X_REGS_H
#define RIP_F281X_REGS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ==========================================================================
 * Compiler glue: interrupt keyword, CPU status-bit instructions, IER/IFR
 * ========================================================================== */

#if defined(RIP_HOST)

#define interrupt             /* ISRs are ordinary functions on the host */
#define EALLOW  ((void)0)     /* allow writes to protected registers     */
#define EDIS    ((void)0)     /* protect them again                       */
#define EINT    ((void)0)     /* clear INTM: enable maskable interrupts  */
#define DINT    ((void)0)     /* set INTM: disable maskable interrupts   */
#define ERTM    ((void)0)     /* clear DBGM: enable real-time debug      */
#define DRTM    ((void)0)     /* set DBGM                                 */
#define ESTOP0  ((void)0)     /* emulation stop                           */

/* CPU interrupt enable / flag registers: plain variables on the host. */
extern volatile uint16_t IER;
extern volatile uint16_t IFR;

#else /* target: TI cl2000 */

#if !defined(__TI_COMPILER_VERSION__) && !defined(interrupt)
#error "rip_f281x_regs.h: target mode needs TI cl2000; for a host build define RIP_HOST"
#endif

#if defined(__TI_EABI__)
/* Under EABI (--abi=eabi) C symbols lose their leading underscore (rip_codestart.asm branches
 * to _c_int00), the run-time zero-initialises uninitialised globals, and with them these
 * register blocks unless every section is NOINIT: a 0 written to WDCR resets the chip. */
#error "rip_f281x_regs.h: build with the COFF ABI (--abi=coffabi); rip's F2812 start-up and linker file are COFF"
#endif

#if defined(__TI_STRICT_ANSI_MODE__) && __TI_STRICT_ANSI_MODE__
/* --strict_ansi drops the bare keywords; the double-underscore forms remain. */
#define interrupt __interrupt
#define cregister __cregister
#define asm       __asm
#endif

#define EALLOW  asm(" EALLOW")
#define EDIS    asm(" EDIS")
#define EINT    asm(" clrc INTM")
#define DINT    asm(" setc INTM")
#define ERTM    asm(" clrc DBGM")
#define DRTM    asm(" setc DBGM")
#define ESTOP0  asm(" ESTOP0")

/* CPU core registers, accessed by the compiler as control registers. */
extern cregister volatile uint16_t IER;
extern cregister volatile uint16_t IFR;

#endif /* RIP_HOST */

/* IER/IFR masks for the 14 maskable CPU interrupts (INT1..INT14). */
#define M_INT1   0x0001u   /* PIE group 1: ADCINT, TINT0, XINT1/2, PDPINTA/B */
#define M_INT2   0x0002u   /* PIE group 2: EVA compare / timer 1             */
#define M_INT3   0x0004u   /* PIE group 3: EVA timer 2 / capture             */
#define M_INT4   0x0008u
#define M_INT5   0x0010u
#define M_INT6   0x0020u
#define M_INT7   0x0040u
#define M_INT8   0x0080u
#define M_INT9   0x0100u   /* PIE group 9: SCI-A/B, eCAN                     */
#define M_INT10  0x0200u
#define M_INT11  0x0400u
#define M_INT12  0x0800u
#define M_INT13  0x1000u   /* CPU timer 1 / XINT13 (not through the PIE)     */
#define M_INT14  0x2000u   /* CPU timer 2 (not through the PIE)              */

/* PIEACK bit of each PIE group (write 1 to acknowledge the group). */
#define PIEACK_GROUP1   0x0001u
#define PIEACK_GROUP2   0x0002u
#define PIEACK_GROUP3   0x0004u
#define PIEACK_GROUP4   0x0008u
#define PIEACK_GROUP5   0x0010u
#define PIEACK_GROUP6   0x0020u
#define PIEACK_GROUP7   0x0040u
#define PIEACK_GROUP8   0x0080u
#define PIEACK_GROUP9   0x0100u
#define PIEACK_GROUP10  0x0200u
#define PIEACK_GROUP11  0x0400u
#define PIEACK_GROUP12  0x0800u

/* An interrupt service routine as stored in the PIE vector table. On the C28x
 * this is a 22-bit code address held in 32 bits (2 words). */
typedef interrupt void (*PINT)(void);

/* Entries of the PIE vector table (struct PIE_VECT_TABLE). */
#define RIP_PIE_VECTORS 128u


/* ==========================================================================
 * ADC - 0x007100..0x00711F (32 words), section AdcRegsFile
 * SPRU060, "ADC Registers" (register summary and bit descriptions).
 *
 * Reset values that matter:
 *   ADCTRL3 = 0x0000: bandgap, reference and ADC core are powered down. Power
 *     up with ADCBGRFDN = 3, wait about 7-8 ms, then ADCPWDN = 1 and wait about
 *     20 us before the first conversion. SysCtrlRegs.PCLKCR.ADCENCLK must be 1.
 *   ADCRESULTn: the 12-bit result is left-justified (bits 15:4): read >> 4.
 * ========================================================================== */

struct ADCTRL1_BITS {           /* bits  description                          */
    uint16_t rsvd1:4;           /* 3:0   reserved                             */
    uint16_t SEQ_CASC:1;        /* 4     1 = SEQ1+SEQ2 cascaded (16 states)   */
    uint16_t SEQ_OVRD:1;        /* 5     sequencer override (wrap mode)       */
    uint16_t CONT_RUN:1;        /* 6     1 = continuous run                   */
    uint16_t CPS:1;             /* 7     core clock prescaler: 1 = CLK/2      */
    uint16_t ACQ_PS:4;          /* 11:8  S/H window = (ACQ_PS + 1) ADCCLK     */
    uint16_t SUSMOD:2;          /* 13:12 emulation suspend mode               */
    uint16_t RESET:1;           /* 14    1 = reset the whole ADC module       */
    uint16_t rsvd2:1;           /* 15    reserved                             */
};
union ADCTRL1_REG {
    uint16_t            all;
    struct ADCTRL1_BITS bit;
};

struct ADCTRL2_BITS {           /* bits  description                          */
    uint16_t EVB_SOC_SEQ2:1;    /* 0     EVB SOC starts SEQ2                  */
    uint16_t rsvd1:1;           /* 1     reserved                             */
    uint16_t INT_MOD_SEQ2:1;    /* 2     SEQ2 interrupt every 2nd EOS         */
    uint16_t INT_ENA_SEQ2:1;    /* 3     SEQ2 interrupt enable                */
    uint16_t rsvd2:1;           /* 4     reserved                             */
    uint16_t SOC_SEQ2:1;        /* 5     software start of SEQ2               */
    uint16_t RST_SEQ2:1;        /* 6     reset SEQ2 to CONV08                 */
    uint16_t EXT_SOC_SEQ1:1;    /* 7     external (ADCSOC pin) starts SEQ1    */
    uint16_t EVA_SOC_SEQ1:1;    /* 8     EVA SOC starts SEQ1                  */
    uint16_t rsvd3:1;           /* 9     reserved                             */
    uint16_t INT_MOD_SEQ1:1;    /* 10    SEQ1 interrupt every 2nd EOS         */
    uint16_t INT_ENA_SEQ1:1;    /* 11    SEQ1 interrupt enable                */
    uint16_t rsvd4:1;           /* 12    reserved                             */
    uint16_t SOC_SEQ1:1;        /* 13    software start of SEQ1               */
    uint16_t RST_SEQ1:1;        /* 14    reset SEQ1 to CONV00                 */
    uint16_t EVB_SOC_SEQ:1;     /* 15    EVB SOC starts the cascaded SEQ      */
};
union ADCTRL2_REG {
    uint16_t            all;
    struct ADCTRL2_BITS bit;
};

struct ADCMAXCONV_BITS {        /* bits  description                          */
    uint16_t MAX_CONV1:4;       /* 3:0   conversions - 1, SEQ1 or cascaded    */
    uint16_t MAX_CONV2:3;       /* 6:4   conversions - 1, SEQ2                */
    uint16_t rsvd1:9;           /* 15:7  reserved                             */
};
union ADCMAXCONV_REG {
    uint16_t               all;
    struct ADCMAXCONV_BITS bit;
};

/* Channel select: each CONVnn holds a channel 0..15 (0..7 = ADCINA0..7,
 * 8..15 = ADCINB0..7) for sequencer state nn. */
struct ADCCHSELSEQ1_BITS {
    uint16_t CONV00:4;          /* 3:0   */
    uint16_t CONV01:4;          /* 7:4   */
    uint16_t CONV02:4;          /* 11:8  */
    uint16_t CONV03:4;          /* 15:12 */
};
union ADCCHSELSEQ1_REG {
    uint16_t                 all;
    struct ADCCHSELSEQ1_BITS bit;
};

struct ADCCHSELSEQ2_BITS {
    uint16_t CONV04:4;          /* 3:0   */
    uint16_t CONV05:4;          /* 7:4   */
    uint16_t CONV06:4;          /* 11:8  */
    uint16_t CONV07:4;          /* 15:12 */
};
union ADCCHSELSEQ2_REG {
    uint16_t                 all;
    struct ADCCHSELSEQ2_BITS bit;
};

struct ADCCHSELSEQ3_BITS {
    uint16_t CONV08:4;          /* 3:0   */
    uint16_t CONV09:4;          /* 7:4   */
    uint16_t CONV10:4;          /* 11:8  */
    uint16_t CONV11:4;          /* 15:12 */
};
union ADCCHSELSEQ3_REG {
    uint16_t                 all;
    struct ADCCHSELSEQ3_BITS bit;
};

struct ADCCHSELSEQ4_BITS {
    uint16_t CONV12:4;          /* 3:0   */
    uint16_t CONV13:4;          /* 7:4   */
    uint16_t CONV14:4;          /* 11:8  */
    uint16_t CONV15:4;          /* 15:12 */
};
union ADCCHSELSEQ4_REG {
    uint16_t                 all;
    struct ADCCHSELSEQ4_BITS bit;
};

struct ADCASEQSR_BITS {         /* bits  description (read only)              */
    uint16_t SEQ1_STATE:4;      /* 3:0   SEQ1 pointer                         */
    uint16_t SEQ2_STATE:3;      /* 6:4   SEQ2 pointer                         */
    uint16_t rsvd1:1;           /* 7     reserved                             */
    uint16_t SEQ_CNTR:4;        /* 11:8  conversions left in the sequence     */
    uint16_t rsvd2:4;           /* 15:12 reserved                             */
};
union ADCASEQSR_REG {
    uint16_t              all;
    struct ADCASEQSR_BITS bit;
};

struct ADCTRL3_BITS {           /* bits  description                          */
    uint16_t SMODE_SEL:1;       /* 0     1 = simultaneous sampling            */
    uint16_t ADCCLKPS:4;        /* 4:1   core clock divider, see below        */
    uint16_t ADCPWDN:1;         /* 5     1 = ADC core (except bandgap/ref) on */
    uint16_t ADCBGRFDN:2;       /* 7:6   3 = bandgap and reference on         */
    uint16_t rsvd1:8;           /* 15:8  reserved                             */
};
union ADCTRL3_REG {
    uint16_t            all;
    struct ADCTRL3_BITS bit;
};
/* ADCCLK = HSPCLK / (2 * ADCCLKPS) / (CPS + 1); ADCCLKPS = 0 gives
 * HSPCLK / (CPS + 1). The F2812 ADC is specified up to 25 MHz ADCCLK. */

struct ADCST_BITS {             /* bits  description                          */
    uint16_t INT_SEQ1:1;        /* 0     SEQ1 interrupt flag (read only)      */
    uint16_t INT_SEQ2:1;        /* 1     SEQ2 interrupt flag (read only)      */
    uint16_t SEQ1_BSY:1;        /* 2     SEQ1 busy                            */
    uint16_t SEQ2_BSY:1;        /* 3     SEQ2 busy                            */
    uint16_t INT_SEQ1_CLR:1;    /* 4     write 1: clear INT_SEQ1              */
    uint16_t INT_SEQ2_CLR:1;    /* 5     write 1: clear INT_SEQ2              */
    uint16_t EOS_BUF1:1;        /* 6     end-of-sequence buffer, SEQ1         */
    uint16_t EOS_BUF2:1;        /* 7     end-of-sequence buffer, SEQ2         */
    uint16_t rsvd1:8;           /* 15:8  reserved                             */
};
union ADCST_REG {
    uint16_t          all;
    struct ADCST_BITS bit;
};

struct ADC_REGS {                            /* address                      */
    union ADCTRL1_REG      ADCTRL1;          /* 0x7100 control 1             */
    union ADCTRL2_REG      ADCTRL2;          /* 0x7101 control 2             */
    union ADCMAXCONV_REG   ADCMAXCONV;       /* 0x7102 max conversions       */
    union ADCCHSELSEQ1_REG ADCCHSELSEQ1;     /* 0x7103 channel select 0-3    */
    union ADCCHSELSEQ2_REG ADCCHSELSEQ2;     /* 0x7104 channel select 4-7    */
    union ADCCHSELSEQ3_REG ADCCHSELSEQ3;     /* 0x7105 channel select 8-11   */
    union ADCCHSELSEQ4_REG ADCCHSELSEQ4;     /* 0x7106 channel select 12-15  */
    union ADCASEQSR_REG    ADCASEQSR;        /* 0x7107 sequencer status      */
    uint16_t               ADCRESULT0;       /* 0x7108 result 0 (bits 15:4)  */
    uint16_t               ADCRESULT1;       /* 0x7109                       */
    uint16_t               ADCRESULT2;       /* 0x710A                       */
    uint16_t               ADCRESULT3;       /* 0x710B                       */
    uint16_t               ADCRESULT4;       /* 0x710C                       */
    uint16_t               ADCRESULT5;       /* 0x710D                       */
    uint16_t               ADCRESULT6;       /* 0x710E                       */
    uint16_t               ADCRESULT7;       /* 0x710F                       */
    uint16_t               ADCRESULT8;       /* 0x7110                       */
    uint16_t               ADCRESULT9;       /* 0x7111                       */
    uint16_t               ADCRESULT10;      /* 0x7112                       */
    uint16_t               ADCRESULT11;      /* 0x7113                       */
    uint16_t               ADCRESULT12;      /* 0x7114                       */
    uint16_t               ADCRESULT13;      /* 0x7115                       */
    uint16_t               ADCRESULT14;      /* 0x7116                       */
    uint16_t               ADCRESULT15;      /* 0x7117                       */
    union ADCTRL3_REG      ADCTRL3;          /* 0x7118 control 3             */
    union ADCST_REG        ADCST;            /* 0x7119 status and flags      */
    uint16_t               rsvd1[6];         /* 0x711A-0x711F reserved       */
};


/* ==========================================================================
 * Event Manager A (EVA) - 0x007400..0x00743F (64 words), section EvaRegsFile
 * SPRU065, "Event Manager (EV) Registers" (register addresses and the
 * GP timer, compare unit, capture unit and interrupt register sections).
 *
 * Reset values that matter: every EVA register resets to 0x0000, so both GP
 * timers are stopped and ACTRA forces every compare output low. Until
 * GpioMuxRegs.GPAMUX selects PWM1..PWM6 and COMCONA.FCOMPOE = 1, the PWM pins
 * are GPIO inputs / high impedance: the H-bridge inputs need pull-downs.
 * SysCtrlRegs.PCLKCR.EVAENCLK must be 1 before EVA is written.
 * ========================================================================== */

struct GPTCONA_BITS {           /* bits  description                          */
    uint16_t T1PIN:2;           /* 1:0   T1PWM polarity (ACTRx coding)        */
    uint16_t T2PIN:2;           /* 3:2   T2PWM polarity                       */
    uint16_t T1CMPOE:1;         /* 4     timer 1 compare output enable        */
    uint16_t T2CMPOE:1;         /* 5     timer 2 compare output enable        */
    uint16_t TCMPOE:1;          /* 6     timer compare outputs enable         */
    uint16_t T1TOADC:2;         /* 8:7   timer 1 event that starts the ADC    */
    uint16_t T2TOADC:2;         /* 10:9  timer 2 event that starts the ADC    */
    uint16_t T1CTRIPE:1;        /* 11    T1CTRIP enable                       */
    uint16_t T2CTRIPE:1;        /* 12    T2CTRIP enable                       */
    uint16_t T1STAT:1;          /* 13    timer 1 direction (read only)        */
    uint16_t T2STAT:1;          /* 14    timer 2 direction (read only)        */
    uint16_t rsvd:1;            /* 15    reserved                             */
};
union GPTCONA_REG {
    uint16_t            all;
    struct GPTCONA_BITS bit;
};

/* GP timer control. TMODE: 0 stop/hold, 1 continuous up/down, 2 continuous
 * up, 3 directional up/down. TPS: clock = HSPCLK / 2^TPS. TCLKS10: 0 = HSPCLK.
 * TCLD10: T1CMPR reload 0 on underflow, 1 on underflow or period, 2 at once.
 * Bit 15 is FREE and bit 14 SOFT, as drawn in SPRU065 (TI's DSP281x_Ev.h
 * v1.00 lists them the other way round). */
struct T1CON_BITS {             /* bits  description                          */
    uint16_t rsvd1:1;           /* 0     reserved                             */
    uint16_t TECMPR:1;          /* 1     timer compare enable                 */
    uint16_t TCLD10:2;          /* 3:2   compare register reload condition    */
    uint16_t TCLKS10:2;         /* 5:4   clock source                         */
    uint16_t TENABLE:1;         /* 6     timer enable                         */
    uint16_t rsvd2:1;           /* 7     reserved                             */
    uint16_t TPS:3;             /* 10:8  input clock prescaler                */
    uint16_t TMODE:2;           /* 12:11 count mode                           */
    uint16_t rsvd:1;            /* 13    reserved                             */
    uint16_t SOFT:1;            /* 14    emulation: stop at period end        */
    uint16_t FREE:1;            /* 15    emulation: free run                  */
};
union T1CON_REG {
    uint16_t          all;
    struct T1CON_BITS bit;
};

struct T2CON_BITS {             /* bits  description                          */
    uint16_t SET1PR:1;          /* 0     use T1PR as period (SELT1PR in SPRU065) */
    uint16_t TECMPR:1;          /* 1     timer compare enable                 */
    uint16_t TCLD10:2;          /* 3:2   compare register reload condition    */
    uint16_t TCLKS10:2;         /* 5:4   clock source                         */
    uint16_t TENABLE:1;         /* 6     timer enable                         */
    uint16_t T2SWT1:1;          /* 7     start with timer 1's TENABLE         */
    uint16_t TPS:3;             /* 10:8  input clock prescaler                */
    uint16_t TMODE:2;           /* 12:11 count mode                           */
    uint16_t rsvd:1;            /* 13    reserved                             */
    uint16_t SOFT:1;            /* 14    emulation: stop at period end        */
    uint16_t FREE:1;            /* 15    emulation: free run                  */
};
union T2CON_REG {
    uint16_t          all;
    struct T2CON_BITS bit;
};

struct EXTCONA_BITS {           /* bits  description                          */
    uint16_t INDCOE:1;          /* 0     independent compare output enable    */
    uint16_t QEPIQUAL:1;        /* 1     QEP index qualification              */
    uint16_t QEPIE:1;           /* 2     QEP index enable                     */
    uint16_t EVSOCE:1;          /* 3     EVASOC output enable                 */
    uint16_t rsvd:12;           /* 15:4  reserved                             */
};
union EXTCONA_REG {
    uint16_t            all;
    struct EXTCONA_BITS bit;
};

/* Full compare control. CLD: CMPRx reload 0 on underflow, 1 on underflow or
 * period, 2 at once. FCOMPOE = 1 drives PWM1..PWM6 (0 = high impedance). */
struct COMCONA_BITS {           /* bits  description                          */
    uint16_t C1TRIPE:1;         /* 0     C1TRIP enable                        */
    uint16_t C2TRIPE:1;         /* 1     C2TRIP enable                        */
    uint16_t C3TRIPE:1;         /* 2     C3TRIP enable                        */
    uint16_t rsvd:2;            /* 4:3   reserved                             */
    uint16_t FCMP1OE:1;         /* 5     full compare 1 output enable (INDCOE)*/
    uint16_t FCMP2OE:1;         /* 6     full compare 2 output enable (INDCOE)*/
    uint16_t FCMP3OE:1;         /* 7     full compare 3 output enable (INDCOE)*/
    uint16_t PDPINTASTATUS:1;   /* 8     PDPINTA pin level (read only)        */
    uint16_t FCOMPOE:1;         /* 9     full compare outputs enable          */
    uint16_t ACTRLD:2;          /* 11:10 ACTRA reload condition               */
    uint16_t SVENABLE:1;        /* 12    space-vector PWM mode                */
    uint16_t CLD:2;             /* 14:13 CMPRx reload condition               */
    uint16_t CENABLE:1;         /* 15    compare enable                       */
};
union COMCONA_REG {
    uint16_t            all;
    struct COMCONA_BITS bit;
};

/* Compare action: each CMPxACT is 0 forced low, 1 active low, 2 active high,
 * 3 forced high. CMP1..CMP6 are the pins PWM1..PWM6. */
struct ACTRA_BITS {             /* bits  description                          */
    uint16_t CMP1ACT:2;         /* 1:0   PWM1                                 */
    uint16_t CMP2ACT:2;         /* 3:2   PWM2                                 */
    uint16_t CMP3ACT:2;         /* 5:4   PWM3                                 */
    uint16_t CMP4ACT:2;         /* 7:6   PWM4                                 */
    uint16_t CMP5ACT:2;         /* 9:8   PWM5                                 */
    uint16_t CMP6ACT:2;         /* 11:10 PWM6                                 */
    uint16_t D:3;               /* 14:12 space-vector basic vector            */
    uint16_t SVRDIR:1;          /* 15    space-vector rotation direction      */
};
union ACTRA_REG {
    uint16_t          all;
    struct ACTRA_BITS bit;
};

struct DBTCON_BITS {            /* bits  description                          */
    uint16_t rsvd1:2;           /* 1:0   reserved                             */
    uint16_t DBTPS:3;           /* 4:2   dead-band prescaler                  */
    uint16_t EDBT1:1;           /* 5     dead band on PWM1/PWM2               */
    uint16_t EDBT2:1;           /* 6     dead band on PWM3/PWM4               */
    uint16_t EDBT3:1;           /* 7     dead band on PWM5/PWM6               */
    uint16_t DBT:4;             /* 11:8  dead-band period                     */
    uint16_t rsvd2:4;           /* 15:12 reserved                             */
};
union DBTCON_REG {
    uint16_t           all;
    struct DBTCON_BITS bit;
};

struct CAPCONA_BITS {           /* bits  description                          */
    uint16_t rsvd1:2;           /* 1:0   reserved                             */
    uint16_t CAP3EDGE:2;        /* 3:2   CAP3 edge                            */
    uint16_t CAP2EDGE:2;        /* 5:4   CAP2 edge                            */
    uint16_t CAP1EDGE:2;        /* 7:6   CAP1 edge                            */
    uint16_t CAP3TOADC:1;       /* 8     CAP3 event starts the ADC            */
    uint16_t CAP12TSEL:1;       /* 9     GP timer for CAP1/CAP2               */
    uint16_t CAP3TSEL:1;        /* 10    GP timer for CAP3                    */
    uint16_t rsvd2:1;           /* 11    reserved                             */
    uint16_t CAP3EN:1;          /* 12    CAP3 enable                          */
    uint16_t CAP12EN:2;         /* 14:13 CAP1/CAP2 enable, 3 = QEP            */
    uint16_t CAPRES:1;          /* 15    write 0: reset capture units         */
};
union CAPCONA_REG {
    uint16_t            all;
    struct CAPCONA_BITS bit;
};

struct CAPFIFOA_BITS {          /* bits  description                          */
    uint16_t rsvd1:8;           /* 7:0   reserved                             */
    uint16_t CAP1FIFO:2;        /* 9:8   CAP1 FIFO status                     */
    uint16_t CAP2FIFO:2;        /* 11:10 CAP2 FIFO status                     */
    uint16_t CAP3FIFO:2;        /* 13:12 CAP3 FIFO status                     */
    uint16_t rsvd2:2;           /* 15:14 reserved                             */
};
union CAPFIFOA_REG {
    uint16_t             all;
    struct CAPFIFOA_BITS bit;
};

/* Interrupt mask (EVAIMRx: 1 = enabled) and flag (EVAIFRx: write 1 to clear)
 * registers share one layout per letter. */
struct EVAINTA_BITS {           /* bits  description                          */
    uint16_t PDPINTA:1;         /* 0     power drive protection               */
    uint16_t CMP1INT:1;         /* 1     compare 1                            */
    uint16_t CMP2INT:1;         /* 2     compare 2                            */
    uint16_t CMP3INT:1;         /* 3     compare 3                            */
    uint16_t rsvd1:3;           /* 6:4   reserved                             */
    uint16_t T1PINT:1;          /* 7     timer 1 period                       */
    uint16_t T1CINT:1;          /* 8     timer 1 compare                      */
    uint16_t T1UFINT:1;         /* 9     timer 1 underflow                    */
    uint16_t T1OFINT:1;         /* 10    timer 1 overflow                     */
    uint16_t rsvd2:5;           /* 15:11 reserved                             */
};
union EVAIMRA_REG {
    uint16_t            all;
    struct EVAINTA_BITS bit;
};
union EVAIFRA_REG {
    uint16_t            all;
    struct EVAINTA_BITS bit;
};

struct EVAINTB_BITS {           /* bits  description                          */
    uint16_t T2PINT:1;          /* 0     timer 2 period                       */
    uint16_t T2CINT:1;          /* 1     timer 2 compare                      */
    uint16_t T2UFINT:1;         /* 2     timer 2 underflow                    */
    uint16_t T2OFINT:1;         /* 3     timer 2 overflow                     */
    uint16_t rsvd1:12;          /* 15:4  reserved                             */
};
union EVAIMRB_REG {
    uint16_t            all;
    struct EVAINTB_BITS bit;
};
union EVAIFRB_REG {
    uint16_t            all;
    struct EVAINTB_BITS bit;
};

struct EVAINTC_BITS {           /* bits  description                          */
    uint16_t CAP1INT:1;         /* 0     capture 1                            */
    uint16_t CAP2INT:1;         /* 1     capture 2                            */
    uint16_t CAP3INT:1;         /* 2     capture 3                            */
    uint16_t rsvd1:13;          /* 15:3  reserved                             */
};
union EVAIMRC_REG {
    uint16_t            all;
    struct EVAINTC_BITS bit;
};
union EVAIFRC_REG {
    uint16_t            all;
    struct EVAINTC_BITS bit;
};

struct EVA_REGS {                        /* address                          */
    union GPTCONA_REG  GPTCONA;          /* 0x7400 GP timer control A        */
    uint16_t           T1CNT;            /* 0x7401 timer 1 counter           */
    uint16_t           T1CMPR;           /* 0x7402 timer 1 compare           */
    uint16_t           T1PR;             /* 0x7403 timer 1 period            */
    union T1CON_REG    T1CON;            /* 0x7404 timer 1 control           */
    uint16_t           T2CNT;            /* 0x7405 timer 2 counter           */
    uint16_t           T2CMPR;           /* 0x7406 timer 2 compare           */
    uint16_t           T2PR;             /* 0x7407 timer 2 period            */
    union T2CON_REG    T2CON;            /* 0x7408 timer 2 control           */
    union EXTCONA_REG  EXTCONA;          /* 0x7409 extension control A       */
    uint16_t           rsvd1[7];         /* 0x740A-0x7410                    */
    union COMCONA_REG  COMCONA;          /* 0x7411 compare control A         */
    uint16_t           rsvd2;            /* 0x7412                           */
    union ACTRA_REG    ACTRA;            /* 0x7413 compare action control A  */
    uint16_t           rsvd3;            /* 0x7414                           */
    union DBTCON_REG   DBTCONA;          /* 0x7415 dead-band control A       */
    uint16_t           rsvd4;            /* 0x7416                           */
    uint16_t           CMPR1;            /* 0x7417 compare 1 (PWM1/PWM2)     */
    uint16_t           CMPR2;            /* 0x7418 compare 2 (PWM3/PWM4)     */
    uint16_t           CMPR3;            /* 0x7419 compare 3 (PWM5/PWM6)     */
    uint16_t           rsvd5[6];         /* 0x741A-0x741F                    */
    union CAPCONA_REG  CAPCONA;          /* 0x7420 capture control A         */
    uint16_t           rsvd6;            /* 0x7421                           */
    union CAPFIFOA_REG CAPFIFOA;         /* 0x7422 capture FIFO status A     */
    uint16_t           CAP1FIFO;         /* 0x7423 capture 1 FIFO top        */
    uint16_t           CAP2FIFO;         /* 0x7424 capture 2 FIFO top        */
    uint16_t           CAP3FIFO;         /* 0x7425 capture 3 FIFO top        */
    uint16_t           rsvd7;            /* 0x7426                           */
    uint16_t           CAP1FBOT;         /* 0x7427 capture 1 FIFO bottom     */
    uint16_t           CAP2FBOT;         /* 0x7428 capture 2 FIFO bottom     */
    uint16_t           CAP3FBOT;         /* 0x7429 capture 3 FIFO bottom     */
    uint16_t           rsvd8[2];         /* 0x742A-0x742B                    */
    union EVAIMRA_REG  EVAIMRA;          /* 0x742C interrupt mask A          */
    union EVAIMRB_REG  EVAIMRB;          /* 0x742D interrupt mask B          */
    union EVAIMRC_REG  EVAIMRC;          /* 0x742E interrupt mask C          */
    union EVAIFRA_REG  EVAIFRA;          /* 0x742F interrupt flag A          */
    union EVAIFRB_REG  EVAIFRB;          /* 0x7430 interrupt flag B          */
    union EVAIFRC_REG  EVAIFRC;          /* 0x7431 interrupt flag C          */
    uint16_t           rsvd9[14];        /* 0x7432-0x743F                    */
};

/* Note: TI's DSP281x_Ev.h names the union type of DBTCONA "DBTCON_REG" and
 * uses EVAIMRA_BITS etc.; only the member names matter to code, and they are
 * the same here. */


/* ==========================================================================
 * GPIO multiplexing - 0x0070C0..0x0070DF (32 words), section GpioMuxRegsFile
 * GPIO data         - 0x0070E0..0x0070FF (32 words), section GpioDataRegsFile
 * SPRU078, "General-Purpose Input/Output (GPIO)" (GPIO register tables).
 *
 * GpioMuxRegs is EALLOW protected. GPxMUX: 0 = GPIO, 1 = peripheral pin.
 * GPxDIR: 0 = input, 1 = output. Reset value 0x0000 everywhere: every pin is a
 * GPIO input. The F281x has ports A, B, D, E, F, G (no port C). GPxSET and
 * GPxCLEAR act on the bits written as 1; GPxTOGGLE inverts them.
 * ========================================================================== */

struct GPAMUX_BITS {            /* bits  peripheral function / GPIO           */
    uint16_t PWM1_GPIOA0:1;     /* 0     */
    uint16_t PWM2_GPIOA1:1;     /* 1     */
    uint16_t PWM3_GPIOA2:1;     /* 2     */
    uint16_t PWM4_GPIOA3:1;     /* 3     */
    uint16_t PWM5_GPIOA4:1;     /* 4     */
    uint16_t PWM6_GPIOA5:1;     /* 5     */
    uint16_t T1PWM_GPIOA6:1;    /* 6     */
    uint16_t T2PWM_GPIOA7:1;    /* 7     */
    uint16_t CAP1Q1_GPIOA8:1;   /* 8     */
    uint16_t CAP2Q2_GPIOA9:1;   /* 9     */
    uint16_t CAP3QI1_GPIOA10:1; /* 10    */
    uint16_t TDIRA_GPIOA11:1;   /* 11    */
    uint16_t TCLKINA_GPIOA12:1; /* 12    */
    uint16_t C1TRIP_GPIOA13:1;  /* 13    */
    uint16_t C2TRIP_GPIOA14:1;  /* 14    */
    uint16_t C3TRIP_GPIOA15:1;  /* 15    */
};
union GPAMUX_REG {
    uint16_t           all;
    struct GPAMUX_BITS bit;
};

struct GPBMUX_BITS {            /* bits  peripheral function / GPIO           */
    uint16_t PWM7_GPIOB0:1;     /* 0     */
    uint16_t PWM8_GPIOB1:1;     /* 1     */
    uint16_t PWM9_GPIOB2:1;     /* 2     */
    uint16_t PWM10_GPIOB3:1;    /* 3     */
    uint16_t PWM11_GPIOB4:1;    /* 4     */
    uint16_t PWM12_GPIOB5:1;    /* 5     */
    uint16_t T3PWM_GPIOB6:1;    /* 6     */
    uint16_t T4PWM_GPIOB7:1;    /* 7     */
    uint16_t CAP4Q1_GPIOB8:1;   /* 8     */
    uint16_t CAP5Q2_GPIOB9:1;   /* 9     */
    uint16_t CAP6QI2_GPIOB10:1; /* 10    */
    uint16_t TDIRB_GPIOB11:1;   /* 11    */
    uint16_t TCLKINB_GPIOB12:1; /* 12    */
    uint16_t C4TRIP_GPIOB13:1;  /* 13    */
    uint16_t C5TRIP_GPIOB14:1;  /* 14    */
    uint16_t C6TRIP_GPIOB15:1;  /* 15    */
};
union GPBMUX_REG {
    uint16_t           all;
    struct GPBMUX_BITS bit;
};

struct GPDMUX_BITS {                /* bits  peripheral function / GPIO       */
    uint16_t T1CTRIP_PDPA_GPIOD0:1; /* 0     */
    uint16_t T2CTRIP_SOCA_GPIOD1:1; /* 1     */
    uint16_t rsvd1:3;               /* 4:2   */
    uint16_t T3CTRIP_PDPB_GPIOD5:1; /* 5     */
    uint16_t T4CTRIP_SOCB_GPIOD6:1; /* 6     */
    uint16_t rsvd2:9;               /* 15:7  */
};
union GPDMUX_REG {
    uint16_t           all;
    struct GPDMUX_BITS bit;
};

struct GPEMUX_BITS {                /* bits  peripheral function / GPIO       */
    uint16_t XINT1_XBIO_GPIOE0:1;   /* 0     */
    uint16_t XINT2_ADCSOC_GPIOE1:1; /* 1     */
    uint16_t XNMI_XINT13_GPIOE2:1;  /* 2     */
    uint16_t rsvd1:13;              /* 15:3  */
};
union GPEMUX_REG {
    uint16_t           all;
    struct GPEMUX_BITS bit;
};

struct GPFMUX_BITS {            /* bits  peripheral function / GPIO           */
    uint16_t SPISIMOA_GPIOF0:1; /* 0     */
    uint16_t SPISOMIA_GPIOF1:1; /* 1     */
    uint16_t SPICLKA_GPIOF2:1;  /* 2     */
    uint16_t SPISTEA_GPIOF3:1;  /* 3     */
    uint16_t SCITXDA_GPIOF4:1;  /* 4     SCI-A transmit                       */
    uint16_t SCIRXDA_GPIOF5:1;  /* 5     SCI-A receive                        */
    uint16_t CANTXA_GPIOF6:1;   /* 6     */
    uint16_t CANRXA_GPIOF7:1;   /* 7     */
    uint16_t MCLKXA_GPIOF8:1;   /* 8     */
    uint16_t MCLKRA_GPIOF9:1;   /* 9     */
    uint16_t MFSXA_GPIOF10:1;   /* 10    */
    uint16_t MFSRA_GPIOF11:1;   /* 11    */
    uint16_t MDXA_GPIOF12:1;    /* 12    */
    uint16_t MDRA_GPIOF13:1;    /* 13    */
    uint16_t XF_GPIOF14:1;      /* 14    */
    uint16_t spare_GPIOF15:1;   /* 15    */
};
union GPFMUX_REG {
    uint16_t           all;
    struct GPFMUX_BITS bit;
};

struct GPGMUX_BITS {            /* bits  peripheral function / GPIO           */
    uint16_t rsvd1:4;           /* 3:0   */
    uint16_t SCITXDB_GPIOG4:1;  /* 4     */
    uint16_t SCIRXDB_GPIOG5:1;  /* 5     */
    uint16_t rsvd2:10;          /* 15:6  */
};
union GPGMUX_REG {
    uint16_t           all;
    struct GPGMUX_BITS bit;
};

/* Input qualification: samples every 2*QUALPRD SYSCLKOUT cycles (0: none). */
struct GPQUAL_BITS {
    uint16_t QUALPRD:8;         /* 7:0   */
    uint16_t rsvd1:8;           /* 15:8  */
};
union GPQUAL_REG {
    uint16_t           all;
    struct GPQUAL_BITS bit;
};

/* One bit per pin, shared by the DIR, DAT, SET, CLEAR and TOGGLE registers. */
struct GPA_BITS {
    uint16_t GPIOA0:1;  uint16_t GPIOA1:1;  uint16_t GPIOA2:1;  uint16_t GPIOA3:1;
    uint16_t GPIOA4:1;  uint16_t GPIOA5:1;  uint16_t GPIOA6:1;  uint16_t GPIOA7:1;
    uint16_t GPIOA8:1;  uint16_t GPIOA9:1;  uint16_t GPIOA10:1; uint16_t GPIOA11:1;
    uint16_t GPIOA12:1; uint16_t GPIOA13:1; uint16_t GPIOA14:1; uint16_t GPIOA15:1;
};
union GPA_REG {
    uint16_t        all;
    struct GPA_BITS bit;
};

struct GPB_BITS {
    uint16_t GPIOB0:1;  uint16_t GPIOB1:1;  uint16_t GPIOB2:1;  uint16_t GPIOB3:1;
    uint16_t GPIOB4:1;  uint16_t GPIOB5:1;  uint16_t GPIOB6:1;  uint16_t GPIOB7:1;
    uint16_t GPIOB8:1;  uint16_t GPIOB9:1;  uint16_t GPIOB10:1; uint16_t GPIOB11:1;
    uint16_t GPIOB12:1; uint16_t GPIOB13:1; uint16_t GPIOB14:1; uint16_t GPIOB15:1;
};
union GPB_REG {
    uint16_t        all;
    struct GPB_BITS bit;
};

struct GPD_BITS {
    uint16_t GPIOD0:1;          /* 0     */
    uint16_t GPIOD1:1;          /* 1     */
    uint16_t rsvd1:3;           /* 4:2   */
    uint16_t GPIOD5:1;          /* 5     */
    uint16_t GPIOD6:1;          /* 6     */
    uint16_t rsvd2:9;           /* 15:7  */
};
union GPD_REG {
    uint16_t        all;
    struct GPD_BITS bit;
};

struct GPE_BITS {
    uint16_t GPIOE0:1;          /* 0     */
    uint16_t GPIOE1:1;          /* 1     */
    uint16_t GPIOE2:1;          /* 2     */
    uint16_t rsvd1:13;          /* 15:3  */
};
union GPE_REG {
    uint16_t        all;
    struct GPE_BITS bit;
};

struct GPF_BITS {
    uint16_t GPIOF0:1;  uint16_t GPIOF1:1;  uint16_t GPIOF2:1;  uint16_t GPIOF3:1;
    uint16_t GPIOF4:1;  uint16_t GPIOF5:1;  uint16_t GPIOF6:1;  uint16_t GPIOF7:1;
    uint16_t GPIOF8:1;  uint16_t GPIOF9:1;  uint16_t GPIOF10:1; uint16_t GPIOF11:1;
    uint16_t GPIOF12:1; uint16_t GPIOF13:1; uint16_t GPIOF14:1; uint16_t GPIOF15:1;
};
union GPF_REG {
    uint16_t        all;
    struct GPF_BITS bit;
};

struct GPG_BITS {
    uint16_t rsvd1:4;           /* 3:0   */
    uint16_t GPIOG4:1;          /* 4     */
    uint16_t GPIOG5:1;          /* 5     */
    uint16_t rsvd2:10;          /* 15:6  */
};
union GPG_REG {
    uint16_t        all;
    struct GPG_BITS bit;
};

struct GPIO_MUX_REGS {                   /* address                          */
    union GPAMUX_REG GPAMUX;             /* 0x70C0 port A mux                */
    union GPA_REG    GPADIR;             /* 0x70C1 port A direction          */
    union GPQUAL_REG GPAQUAL;            /* 0x70C2 port A input qualifier    */
    uint16_t         rsvd1;              /* 0x70C3                           */
    union GPBMUX_REG GPBMUX;             /* 0x70C4 port B mux                */
    union GPB_REG    GPBDIR;             /* 0x70C5 port B direction          */
    union GPQUAL_REG GPBQUAL;            /* 0x70C6 port B input qualifier    */
    uint16_t         rsvd2[5];           /* 0x70C7-0x70CB (no port C)        */
    union GPDMUX_REG GPDMUX;             /* 0x70CC port D mux                */
    union GPD_REG    GPDDIR;             /* 0x70CD port D direction          */
    union GPQUAL_REG GPDQUAL;            /* 0x70CE port D input qualifier    */
    uint16_t         rsvd3;              /* 0x70CF                           */
    union GPEMUX_REG GPEMUX;             /* 0x70D0 port E mux                */
    union GPE_REG    GPEDIR;             /* 0x70D1 port E direction          */
    union GPQUAL_REG GPEQUAL;            /* 0x70D2 port E input qualifier    */
    uint16_t         rsvd4;              /* 0x70D3                           */
    union GPFMUX_REG GPFMUX;             /* 0x70D4 port F mux                */
    union GPF_REG    GPFDIR;             /* 0x70D5 port F direction          */
    uint16_t         rsvd5[2];           /* 0x70D6-0x70D7                    */
    union GPGMUX_REG GPGMUX;             /* 0x70D8 port G mux                */
    union GPG_REG    GPGDIR;             /* 0x70D9 port G direction          */
    uint16_t         rsvd6[6];           /* 0x70DA-0x70DF                    */
};

struct GPIO_DATA_REGS {                  /* address                          */
    union GPA_REG GPADAT;                /* 0x70E0 port A data               */
    union GPA_REG GPASET;                /* 0x70E1 port A set                */
    union GPA_REG GPACLEAR;              /* 0x70E2 port A clear              */
    union GPA_REG GPATOGGLE;             /* 0x70E3 port A toggle             */
    union GPB_REG GPBDAT;                /* 0x70E4 port B data               */
    union GPB_REG GPBSET;                /* 0x70E5                           */
    union GPB_REG GPBCLEAR;              /* 0x70E6                           */
    union GPB_REG GPBTOGGLE;             /* 0x70E7                           */
    uint16_t      rsvd1[4];              /* 0x70E8-0x70EB (no port C)        */
    union GPD_REG GPDDAT;                /* 0x70EC port D data               */
    union GPD_REG GPDSET;                /* 0x70ED                           */
    union GPD_REG GPDCLEAR;              /* 0x70EE                           */
    union GPD_REG GPDTOGGLE;             /* 0x70EF                           */
    union GPE_REG GPEDAT;                /* 0x70F0 port E data               */
    union GPE_REG GPESET;                /* 0x70F1                           */
    union GPE_REG GPECLEAR;              /* 0x70F2                           */
    union GPE_REG GPETOGGLE;             /* 0x70F3                           */
    union GPF_REG GPFDAT;                /* 0x70F4 port F data               */
    union GPF_REG GPFSET;                /* 0x70F5                           */
    union GPF_REG GPFCLEAR;              /* 0x70F6                           */
    union GPF_REG GPFTOGGLE;             /* 0x70F7                           */
    union GPG_REG GPGDAT;                /* 0x70F8 port G data               */
    union GPG_REG GPGSET;                /* 0x70F9                           */
    union GPG_REG GPGCLEAR;              /* 0x70FA                           */
    union GPG_REG GPGTOGGLE;             /* 0x70FB                           */
    uint16_t      rsvd2[4];              /* 0x70FC-0x70FF                    */
};


/* ==========================================================================
 * System control - 0x007010..0x00702F (32 words), section SysCtrlRegsFile
 * SPRU078, "Clocking" (peripheral clock control, low-power modes, PLL-based
 * clock module, watchdog block). All of it is EALLOW protected.
 *
 * Reset values that matter:
 *   PCLKCR = 0x0000: every peripheral clock is off. Enable EVA, ADC and SCI-A
 *     before touching their registers (writes to an unclocked module are lost).
 *   PLLCR  = 0x0000: PLL bypassed, SYSCLKOUT = OSCCLK/2 (15 MHz with the
 *     eZdsp's 30 MHz crystal). DIV = 10 gives OSCCLK*10/2 = 150 MHz; after a
 *     write wait for the PLL to lock (131072 OSCCLK cycles, about 4.4 ms).
 *   HISPCP = 0x0001: HSPCLK = SYSCLKOUT/2 (n: /2n, 0: /1).
 *   LOSPCP = 0x0002: LSPCLK = SYSCLKOUT/4 (n: /2n, 0: /1).
 *   WDCR   = 0x0000: watchdog running from OSCCLK/512/1; it resets the
 *     device about 4.4 ms after reset unless it is serviced (WDKEY = 0x55
 *     then 0xAA) or disabled (WDCR = 0x0068).
 *
 * WDCR bits: 7 WDFLAG (write 1 to clear), 6 WDDIS, 5:3 WDCHK (must be
 *   written as 101, anything else resets the device), 2:0 WDPS.
 * SCSR bits: 0 WDOVERRIDE (write 1 to clear: WDDIS can then no longer be
 *   set), 1 WDENINT (watchdog raises WAKEINT instead of a reset), 2 WDINTS.
 * WDCR and SCSR have no bit-fields on purpose: a read-modify-write of a field
 * would write WDCHK wrongly or clear WDOVERRIDE. Write whole values.
 * ========================================================================== */

struct HISPCP_BITS {            /* bits  description                          */
    uint16_t HSPCLK:3;          /* 2:0   HSPCLK = SYSCLKOUT/(2*HSPCLK), 0: /1 */
    uint16_t rsvd1:13;          /* 15:3  reserved                             */
};
union HISPCP_REG {
    uint16_t           all;
    struct HISPCP_BITS bit;
};

struct LOSPCP_BITS {            /* bits  description                          */
    uint16_t LSPCLK:3;          /* 2:0   LSPCLK = SYSCLKOUT/(2*LSPCLK), 0: /1 */
    uint16_t rsvd1:13;          /* 15:3  reserved                             */
};
union LOSPCP_REG {
    uint16_t           all;
    struct LOSPCP_BITS bit;
};

struct PCLKCR_BITS {            /* bits  description                          */
    uint16_t EVAENCLK:1;        /* 0     HSPCLK to EV-A                       */
    uint16_t EVBENCLK:1;        /* 1     HSPCLK to EV-B                       */
    uint16_t rsvd1:1;           /* 2     reserved                             */
    uint16_t ADCENCLK:1;        /* 3     HSPCLK to the ADC                    */
    uint16_t rsvd2:4;           /* 7:4   reserved                             */
    uint16_t SPIENCLK:1;        /* 8     LSPCLK to SPI-A                      */
    uint16_t rsvd3:1;           /* 9     reserved                             */
    uint16_t SCIAENCLK:1;       /* 10    LSPCLK to SCI-A                      */
    uint16_t SCIBENCLK:1;       /* 11    LSPCLK to SCI-B                      */
    uint16_t MCBSPENCLK:1;      /* 12    LSPCLK to McBSP                      */
    uint16_t rsvd4:1;           /* 13    reserved                             */
    uint16_t ECANENCLK:1;       /* 14    SYSCLKOUT to eCAN                    */
    uint16_t rsvd5:1;           /* 15    reserved                             */
};
union PCLKCR_REG {
    uint16_t           all;
    struct PCLKCR_BITS bit;
};

struct LPMCR0_BITS {            /* bits  description                          */
    uint16_t LPM:2;             /* 1:0   0 IDLE, 1 STANDBY, 2/3 HALT          */
    uint16_t QUALSTDBY:6;       /* 7:2   wake-up input qualification          */
    uint16_t rsvd1:7;           /* 14:8  reserved                             */
    uint16_t WDINTE:1;          /* 15    watchdog interrupt wakes STANDBY     */
};
union LPMCR0_REG {
    uint16_t           all;
    struct LPMCR0_BITS bit;
};

struct LPMCR1_BITS {            /* bits  wake-up source enables (STANDBY)     */
    uint16_t XINT1:1;           /* 0     */
    uint16_t XNMI:1;            /* 1     */
    uint16_t WDINT:1;           /* 2     */
    uint16_t T1CTRIP:1;         /* 3     */
    uint16_t T2CTRIP:1;         /* 4     */
    uint16_t T3CTRIP:1;         /* 5     */
    uint16_t T4CTRIP:1;         /* 6     */
    uint16_t C1TRIP:1;          /* 7     */
    uint16_t C2TRIP:1;          /* 8     */
    uint16_t C3TRIP:1;          /* 9     */
    uint16_t C4TRIP:1;          /* 10    */
    uint16_t C5TRIP:1;          /* 11    */
    uint16_t C6TRIP:1;          /* 12    */
    uint16_t SCIRXA:1;          /* 13    */
    uint16_t SCIRXB:1;          /* 14    */
    uint16_t CANRX:1;           /* 15    */
};
union LPMCR1_REG {
    uint16_t           all;
    struct LPMCR1_BITS bit;
};

struct PLLCR_BITS {             /* bits  description                          */
    uint16_t DIV:4;             /* 3:0   0: bypass, n: CLKIN = OSCCLK*n/2     */
    uint16_t rsvd1:12;          /* 15:4  reserved                             */
};
union PLLCR_REG {
    uint16_t          all;
    struct PLLCR_BITS bit;
};

struct SYS_CTRL_REGS {                   /* address                          */
    uint16_t         rsvd1[10];          /* 0x7010-0x7019                    */
    union HISPCP_REG HISPCP;             /* 0x701A high-speed clock prescale */
    union LOSPCP_REG LOSPCP;             /* 0x701B low-speed clock prescale  */
    union PCLKCR_REG PCLKCR;             /* 0x701C peripheral clock enables  */
    uint16_t         rsvd2;              /* 0x701D                           */
    union LPMCR0_REG LPMCR0;             /* 0x701E low-power mode control 0  */
    union LPMCR1_REG LPMCR1;             /* 0x701F low-power mode control 1  */
    uint16_t         rsvd3;              /* 0x7020                           */
    union PLLCR_REG  PLLCR;              /* 0x7021 PLL control               */
    uint16_t         SCSR;               /* 0x7022 system control and status */
    uint16_t         WDCNTR;             /* 0x7023 watchdog counter          */
    uint16_t         rsvd4;              /* 0x7024                           */
    uint16_t         WDKEY;              /* 0x7025 watchdog reset key        */
    uint16_t         rsvd5[3];           /* 0x7026-0x7028                    */
    uint16_t         WDCR;               /* 0x7029 watchdog control          */
    uint16_t         rsvd6[6];           /* 0x702A-0x702F                    */
};


/* ==========================================================================
 * Flash control - 0x000A80..0x000A87 (8 words), section FlashRegsFile
 * SPRU078, "Flash and OTP" (flash/OTP registers). EALLOW protected, and
 * only writable from code-security-module secure memory (L0/L1 SARAM, or
 * flash itself when the device is unsecured): run the flash set-up from the
 * `ramfuncs` section, which F2812.cmd copies to L0 SARAM.
 * Reset: FBANKWAIT = 0x0F0F and FOTPWAIT = 0x1F (slowest), FOPT = 0
 * (pipeline off). At 150 MHz the F2812 data manual allows PAGEWAIT =
 * RANDWAIT = 5 and OTPWAIT = 8 (check SPRS174 for the silicon revision).
 * ========================================================================== */

struct FOPT_BITS {
    uint16_t ENPIPE:1;          /* 0     flash pipeline enable                */
    uint16_t rsvd:15;           /* 15:1  reserved                             */
};
union FOPT_REG {
    uint16_t         all;
    struct FOPT_BITS bit;
};

struct FPWR_BITS {
    uint16_t PWR:2;             /* 1:0   0 sleep, 1 standby, 3 active         */
    uint16_t rsvd:14;           /* 15:2  reserved                             */
};
union FPWR_REG {
    uint16_t         all;
    struct FPWR_BITS bit;
};

struct FSTATUS_BITS {
    uint16_t PWRS:2;            /* 1:0   power mode status                    */
    uint16_t STDBYWAITS:1;      /* 2     sleep-to-standby counter running     */
    uint16_t ACTIVEWAITS:1;     /* 3     standby-to-active counter running    */
    uint16_t rsvd1:4;           /* 7:4   reserved                             */
    uint16_t V3STAT:1;          /* 8     VDD3V status latch (write 1: clear)  */
    uint16_t rsvd2:7;           /* 15:9  reserved                             */
};
union FSTATUS_REG {
    uint16_t            all;
    struct FSTATUS_BITS bit;
};

struct FSTDBYWAIT_BITS {
    uint16_t STDBYWAIT:9;       /* 8:0   sleep-to-standby wait (reset 0x1FF)  */
    uint16_t rsvd:7;            /* 15:9  reserved                             */
};
union FSTDBYWAIT_REG {
    uint16_t               all;
    struct FSTDBYWAIT_BITS bit;
};

struct FACTIVEWAIT_BITS {
    uint16_t ACTIVEWAIT:9;      /* 8:0   standby-to-active wait (reset 0x1FF) */
    uint16_t rsvd:7;            /* 15:9  reserved                             */
};
union FACTIVEWAIT_REG {
    uint16_t                all;
    struct FACTIVEWAIT_BITS bit;
};

struct FBANKWAIT_BITS {
    uint16_t RANDWAIT:4;        /* 3:0   random-access wait states            */
    uint16_t rsvd1:4;           /* 7:4   reserved                             */
    uint16_t PAGEWAIT:4;        /* 11:8  paged-access wait states             */
    uint16_t rsvd2:4;           /* 15:12 reserved                             */
};
union FBANKWAIT_REG {
    uint16_t              all;
    struct FBANKWAIT_BITS bit;
};

struct FOTPWAIT_BITS {
    uint16_t OTPWAIT:5;         /* 4:0   OTP wait states                      */
    uint16_t rsvd:11;           /* 15:5  reserved                             */
};
union FOTPWAIT_REG {
    uint16_t             all;
    struct FOTPWAIT_BITS bit;
};

struct FLASH_REGS {                      /* address                          */
    union FOPT_REG        FOPT;          /* 0x0A80 option                    */
    uint16_t              rsvd1;         /* 0x0A81                           */
    union FPWR_REG        FPWR;          /* 0x0A82 power mode                */
    union FSTATUS_REG     FSTATUS;       /* 0x0A83 status                    */
    union FSTDBYWAIT_REG  FSTDBYWAIT;    /* 0x0A84 sleep-to-standby wait     */
    union FACTIVEWAIT_REG FACTIVEWAIT;   /* 0x0A85 standby-to-active wait    */
    union FBANKWAIT_REG   FBANKWAIT;     /* 0x0A86 bank read wait states     */
    union FOTPWAIT_REG    FOTPWAIT;      /* 0x0A87 OTP read wait states      */
};


/* ==========================================================================
 * CPU timer 0 - 0x000C00..0x000C07 (8 words), section CpuTimer0RegsFile
 * SPRU078, "CPU Timers" (timer register descriptions).
 *
 * The 32-bit counter TIM counts SYSCLKOUT/(TDDRH:TDDR + 1) down from PRD and
 * interrupts (TINT0, PIE group 1 vector 7) on reaching zero; the period is
 * (PRD + 1) * (TDDRH:TDDR + 1) / SYSCLKOUT.
 * Reset values that matter: PRD = TIM = 0xFFFFFFFF, TPR = TPRH = 0 and
 * TCR.TSS = 0, so timer 0 is already running after reset with TIE = 0. Stop
 * it (TSS = 1), load PRD/TPR/TPRH, reload (TRB = 1), then set TIE, start.
 * TCR.TIF: write 1 to clear. Not EALLOW protected.
 * ========================================================================== */

struct TIM_REG {
    uint16_t LSW;               /* low word                                   */
    uint16_t MSW;               /* high word                                  */
};
union TIM_GROUP {
    uint32_t       all;
    struct TIM_REG half;
};

struct PRD_REG {
    uint16_t LSW;               /* low word                                   */
    uint16_t MSW;               /* high word                                  */
};
union PRD_GROUP {
    uint32_t       all;
    struct PRD_REG half;
};

struct TCR_BITS {               /* bits  description                          */
    uint16_t rsvd1:4;           /* 3:0   reserved                             */
    uint16_t TSS:1;             /* 4     1 = timer stopped                    */
    uint16_t TRB:1;             /* 5     write 1: reload TIM and prescaler    */
    uint16_t rsvd2:4;           /* 9:6   reserved                             */
    uint16_t SOFT:1;            /* 10    emulation: stop at zero              */
    uint16_t FREE:1;            /* 11    emulation: free run                  */
    uint16_t rsvd3:2;           /* 13:12 reserved                             */
    uint16_t TIE:1;             /* 14    interrupt enable                     */
    uint16_t TIF:1;             /* 15    interrupt flag (write 1: clear)      */
};
union TCR_REG {
    uint16_t        all;
    struct TCR_BITS bit;
};

struct TPR_BITS {               /* bits  description                          */
    uint16_t TDDR:8;            /* 7:0   divide-down, low byte                */
    uint16_t PSC:8;             /* 15:8  prescale counter, low byte (r/o)     */
};
union TPR_REG {
    uint16_t        all;
    struct TPR_BITS bit;
};

struct TPRH_BITS {              /* bits  description                          */
    uint16_t TDDRH:8;           /* 7:0   divide-down, high byte               */
    uint16_t PSCH:8;            /* 15:8  prescale counter, high byte (r/o)    */
};
union TPRH_REG {
    uint16_t         all;
    struct TPRH_BITS bit;
};

struct CPUTIMER_REGS {                   /* address (timer 0)                */
    union TIM_GROUP TIM;                 /* 0x0C00-0x0C01 counter            */
    union PRD_GROUP PRD;                 /* 0x0C02-0x0C03 period             */
    union TCR_REG   TCR;                 /* 0x0C04 control                   */
    uint16_t        rsvd1;               /* 0x0C05                           */
    union TPR_REG   TPR;                 /* 0x0C06 prescale, low             */
    union TPRH_REG  TPRH;                /* 0x0C07 prescale, high            */
};


/* ==========================================================================
 * PIE control - 0x000CE0..0x000CFF (32 words), section PieCtrlRegsFile
 * PIE vectors - 0x000D00..0x000DFF (256 words), section PieVectTableFile
 * SPRU078, "Peripheral Interrupt Expansion (PIE)" (PIE registers and the
 * PIE vector table mapping).
 *
 * Reset values that matter: PIECTRL.ENPIE = 0, so vectors are fetched from
 * the boot ROM table; fill PieVectTable (EALLOW protected) first, then set
 * ENPIE = 1. Vector RAM is not initialised by reset. All PIEIERx/PIEIFRx are
 * 0. After servicing a PIE interrupt write the group's bit to PIEACK
 * (PIEACK_GROUPn, writing 1 acknowledges) or the group stays blocked.
 * TINT0 is group 1 vector 7: PieCtrlRegs.PIEIER1.bit.INTx7 and IER |= M_INT1.
 * ========================================================================== */

struct PIECTRL_BITS {           /* bits  description                          */
    uint16_t ENPIE:1;           /* 0     1 = vectors come from the PIE table  */
    uint16_t PIEVECT:15;        /* 15:1  address of the last fetched vector   */
};
union PIECTRL_REG {
    uint16_t            all;
    struct PIECTRL_BITS bit;
};

struct PIEACK_BITS {            /* bits  write 1 to acknowledge the group     */
    uint16_t ACK1:1;            /* 0     */
    uint16_t ACK2:1;            /* 1     */
    uint16_t ACK3:1;            /* 2     */
    uint16_t ACK4:1;            /* 3     */
    uint16_t ACK5:1;            /* 4     */
    uint16_t ACK6:1;            /* 5     */
    uint16_t ACK7:1;            /* 6     */
    uint16_t ACK8:1;            /* 7     */
    uint16_t ACK9:1;            /* 8     */
    uint16_t ACK10:1;           /* 9     */
    uint16_t ACK11:1;           /* 10    */
    uint16_t ACK12:1;           /* 11    */
    uint16_t rsvd:4;            /* 15:12 */
};
union PIEACK_REG {
    uint16_t           all;
    struct PIEACK_BITS bit;
};

/* Enable (PIEIERx) and flag (PIEIFRx) bits for the 8 vectors of a group. */
struct PIEIER_BITS {
    uint16_t INTx1:1;           /* 0     */
    uint16_t INTx2:1;           /* 1     */
    uint16_t INTx3:1;           /* 2     */
    uint16_t INTx4:1;           /* 3     */
    uint16_t INTx5:1;           /* 4     */
    uint16_t INTx6:1;           /* 5     */
    uint16_t INTx7:1;           /* 6     */
    uint16_t INTx8:1;           /* 7     */
    uint16_t rsvd:8;            /* 15:8  */
};
union PIEIER_REG {
    uint16_t           all;
    struct PIEIER_BITS bit;
};
union PIEIFR_REG {
    uint16_t           all;
    struct PIEIER_BITS bit;
};

struct PIE_CTRL_REGS {                   /* address                          */
    union PIECTRL_REG PIECRTL;           /* 0x0CE0 PIE control (TI's spelling) */
    union PIEACK_REG  PIEACK;            /* 0x0CE1 acknowledge               */
    union PIEIER_REG  PIEIER1;           /* 0x0CE2 group 1 enable            */
    union PIEIFR_REG  PIEIFR1;           /* 0x0CE3 group 1 flags             */
    union PIEIER_REG  PIEIER2;           /* 0x0CE4                           */
    union PIEIFR_REG  PIEIFR2;           /* 0x0CE5                           */
    union PIEIER_REG  PIEIER3;           /* 0x0CE6                           */
    union PIEIFR_REG  PIEIFR3;           /* 0x0CE7                           */
    union PIEIER_REG  PIEIER4;           /* 0x0CE8                           */
    union PIEIFR_REG  PIEIFR4;           /* 0x0CE9                           */
    union PIEIER_REG  PIEIER5;           /* 0x0CEA                           */
    union PIEIFR_REG  PIEIFR5;           /* 0x0CEB                           */
    union PIEIER_REG  PIEIER6;           /* 0x0CEC                           */
    union PIEIFR_REG  PIEIFR6;           /* 0x0CED                           */
    union PIEIER_REG  PIEIER7;           /* 0x0CEE                           */
    union PIEIFR_REG  PIEIFR7;           /* 0x0CEF                           */
    union PIEIER_REG  PIEIER8;           /* 0x0CF0                           */
    union PIEIFR_REG  PIEIFR8;           /* 0x0CF1                           */
    union PIEIER_REG  PIEIER9;           /* 0x0CF2 group 9 enable (SCI)      */
    union PIEIFR_REG  PIEIFR9;           /* 0x0CF3                           */
    union PIEIER_REG  PIEIER10;          /* 0x0CF4                           */
    union PIEIFR_REG  PIEIFR10;          /* 0x0CF5                           */
    union PIEIER_REG  PIEIER11;          /* 0x0CF6                           */
    union PIEIFR_REG  PIEIFR11;          /* 0x0CF7                           */
    union PIEIER_REG  PIEIER12;          /* 0x0CF8                           */
    union PIEIFR_REG  PIEIFR12;          /* 0x0CF9                           */
    uint16_t          rsvd1[6];          /* 0x0CFA-0x0CFF                    */
};

/* PIE vector table: 32 CPU vectors, then 12 groups of 8 peripheral vectors.
 * Each entry is 2 words; group n vector m sits at 0x0D40 + 0x10*(n-1) + 2*(m-1). */
struct PIE_VECT_TABLE {
    /* CPU vectors 0..31 (0x0D00-0x0D3F). Entries 0-12 (reset, INT1-INT12)
     * are never fetched from here: reset comes from 0x3FFFC0 and INT1-INT12
     * are expanded into the groups below. */
    PINT PIE1_RESERVED;   PINT PIE2_RESERVED;   PINT PIE3_RESERVED;
    PINT PIE4_RESERVED;   PINT PIE5_RESERVED;   PINT PIE6_RESERVED;
    PINT PIE7_RESERVED;   PINT PIE8_RESERVED;   PINT PIE9_RESERVED;
    PINT PIE10_RESERVED;  PINT PIE11_RESERVED;  PINT PIE12_RESERVED;
    PINT PIE13_RESERVED;
    PINT XINT13;          /* INT13: XINT13 / CPU timer 1   0x0D1A             */
    PINT TINT2;           /* INT14: CPU timer 2            0x0D1C             */
    PINT DATALOG;         /* data logging                  0x0D1E             */
    PINT RTOSINT;         /* RTOS interrupt                0x0D20             */
    PINT EMUINT;          /* emulation interrupt           0x0D22             */
    PINT XNMI;            /* non-maskable interrupt        0x0D24             */
    PINT ILLEGAL;         /* illegal instruction trap      0x0D26             */
    PINT USER1;  PINT USER2;  PINT USER3;  PINT USER4;   /* 0x0D28-0x0D2E     */
    PINT USER5;  PINT USER6;  PINT USER7;  PINT USER8;   /* 0x0D30-0x0D36     */
    PINT USER9;  PINT USER10; PINT USER11; PINT USER12;  /* 0x0D38-0x0D3E     */

    /* Group 1 (CPU INT1), 0x0D40 */
    PINT PDPINTA;   PINT PDPINTB;   PINT rsvd1_3;   PINT XINT1;
    PINT XINT2;     PINT ADCINT;    PINT TINT0;     PINT WAKEINT;
    /* Group 2 (INT2), 0x0D50: EVA compare units and timer 1 */
    PINT CMP1INT;   PINT CMP2INT;   PINT CMP3INT;   PINT T1PINT;
    PINT T1CINT;    PINT T1UFINT;   PINT T1OFINT;   PINT rsvd2_8;
    /* Group 3 (INT3), 0x0D60: EVA timer 2 and capture units */
    PINT T2PINT;    PINT T2CINT;    PINT T2UFINT;   PINT T2OFINT;
    PINT CAPINT1;   PINT CAPINT2;   PINT CAPINT3;   PINT rsvd3_8;
    /* Group 4 (INT4), 0x0D70: EVB compare units and timer 3 */
    PINT CMP4INT;   PINT CMP5INT;   PINT CMP6INT;   PINT T3PINT;
    PINT T3CINT;    PINT T3UFINT;   PINT T3OFINT;   PINT rsvd4_8;
    /* Group 5 (INT5), 0x0D80: EVB timer 4 and capture units */
    PINT T4PINT;    PINT T4CINT;    PINT T4UFINT;   PINT T4OFINT;
    PINT CAPINT4;   PINT CAPINT5;   PINT CAPINT6;   PINT rsvd5_8;
    /* Group 6 (INT6), 0x0D90: SPI-A, McBSP */
    PINT SPIRXINTA; PINT SPITXINTA; PINT rsvd6_3;   PINT rsvd6_4;
    PINT MRINTA;    PINT MXINTA;    PINT rsvd6_7;   PINT rsvd6_8;
    /* Group 7 (INT7), 0x0DA0: reserved */
    PINT rsvd7_1;   PINT rsvd7_2;   PINT rsvd7_3;   PINT rsvd7_4;
    PINT rsvd7_5;   PINT rsvd7_6;   PINT rsvd7_7;   PINT rsvd7_8;
    /* Group 8 (INT8), 0x0DB0: reserved */
    PINT rsvd8_1;   PINT rsvd8_2;   PINT rsvd8_3;   PINT rsvd8_4;
    PINT rsvd8_5;   PINT rsvd8_6;   PINT rsvd8_7;   PINT rsvd8_8;
    /* Group 9 (INT9), 0x0DC0: SCI-A, SCI-B, eCAN */
    PINT RXAINT;    PINT TXAINT;    PINT RXBINT;    PINT TXBINT;
    PINT ECAN0INTA; PINT ECAN1INTA; PINT rsvd9_7;   PINT rsvd9_8;
    /* Groups 10-12 (INT10-INT12), 0x0DD0-0x0DFF: reserved */
    PINT rsvd10_1;  PINT rsvd10_2;  PINT rsvd10_3;  PINT rsvd10_4;
    PINT rsvd10_5;  PINT rsvd10_6;  PINT rsvd10_7;  PINT rsvd10_8;
    PINT rsvd11_1;  PINT rsvd11_2;  PINT rsvd11_3;  PINT rsvd11_4;
    PINT rsvd11_5;  PINT rsvd11_6;  PINT rsvd11_7;  PINT rsvd11_8;
    PINT rsvd12_1;  PINT rsvd12_2;  PINT rsvd12_3;  PINT rsvd12_4;
    PINT rsvd12_5;  PINT rsvd12_6;  PINT rsvd12_7;  PINT rsvd12_8;
};


/* ==========================================================================
 * SCI-A - 0x007050..0x00705F (16 words), section SciaRegsFile
 * SPRU051, "SCI Registers" (register summary and bit descriptions).
 *
 * Reset values that matter: SCICTL1.SWRESET = 0 holds the SCI in reset
 * (write 1 after configuring); SCICTL2.TXRDY = TXEMPTY = 1. Baud rate:
 * SCIHBAUD:SCILBAUD = LSPCLK / (baud * 8) - 1. Needs PCLKCR.SCIAENCLK = 1
 * and GPFMUX.SCITXDA_GPIOF4 (and SCIRXDA_GPIOF5) = 1. Not EALLOW protected.
 * ========================================================================== */

struct SCICCR_BITS {            /* bits  description                          */
    uint16_t SCICHAR:3;         /* 2:0   character length - 1 (7 = 8 bits)    */
    uint16_t ADDRIDLE_MODE:1;   /* 3     1 = address-bit multiprocessor mode  */
    uint16_t LOOPBKENA:1;       /* 4     loop-back test mode                  */
    uint16_t PARITYENA:1;       /* 5     parity enable                        */
    uint16_t PARITY:1;          /* 6     1 = even parity                      */
    uint16_t STOPBITS:1;        /* 7     1 = two stop bits                    */
    uint16_t rsvd1:8;           /* 15:8  reserved                             */
};
union SCICCR_REG {
    uint16_t           all;
    struct SCICCR_BITS bit;
};

struct SCICTL1_BITS {           /* bits  description                          */
    uint16_t RXENA:1;           /* 0     receiver enable                      */
    uint16_t TXENA:1;           /* 1     transmitter enable                   */
    uint16_t SLEEP:1;           /* 2     sleep mode                           */
    uint16_t TXWAKE:1;          /* 3     transmitter wake-up                  */
    uint16_t rsvd:1;            /* 4     reserved                             */
    uint16_t SWRESET:1;         /* 5     0 = held in software reset           */
    uint16_t RXERRINTENA:1;     /* 6     receive error interrupt enable       */
    uint16_t rsvd1:9;           /* 15:7  reserved                             */
};
union SCICTL1_REG {
    uint16_t            all;
    struct SCICTL1_BITS bit;
};

struct SCICTL2_BITS {           /* bits  description                          */
    uint16_t TXINTENA:1;        /* 0     TXRDY interrupt enable               */
    uint16_t RXBKINTENA:1;      /* 1     RXRDY/BRKDT interrupt enable         */
    uint16_t rsvd:4;            /* 5:2   reserved                             */
    uint16_t TXEMPTY:1;         /* 6     transmitter empty (read only)        */
    uint16_t TXRDY:1;           /* 7     SCITXBUF ready for a character (r/o) */
    uint16_t rsvd1:8;           /* 15:8  reserved                             */
};
union SCICTL2_REG {
    uint16_t            all;
    struct SCICTL2_BITS bit;
};

struct SCIRXST_BITS {           /* bits  description (read only)              */
    uint16_t rsvd:1;            /* 0     reserved                             */
    uint16_t RXWAKE:1;          /* 1     receiver wake-up detected            */
    uint16_t PE:1;              /* 2     parity error                         */
    uint16_t OE:1;              /* 3     overrun error                        */
    uint16_t FE:1;              /* 4     framing error                        */
    uint16_t BRKDT:1;           /* 5     break detected                       */
    uint16_t RXRDY:1;           /* 6     character in SCIRXBUF                */
    uint16_t RXERROR:1;         /* 7     any receive error                    */
    uint16_t rsvd1:8;           /* 15:8  reserved                             */
};
union SCIRXST_REG {
    uint16_t            all;
    struct SCIRXST_BITS bit;
};

struct SCIRXBUF_BITS {          /* bits  description                          */
    uint16_t RXDT:8;            /* 7:0   received character                   */
    uint16_t rsvd:6;            /* 13:8  reserved                             */
    uint16_t SCIFFFE:1;         /* 14    FIFO framing error                   */
    uint16_t SCIFFPE:1;         /* 15    FIFO parity error                    */
};
union SCIRXBUF_REG {
    uint16_t             all;
    struct SCIRXBUF_BITS bit;
};

struct SCIFFTX_BITS {           /* bits  description                          */
    uint16_t TXFFIL:5;          /* 4:0   TX FIFO interrupt level              */
    uint16_t TXFFIENA:1;        /* 5     TX FIFO interrupt enable             */
    uint16_t TXFFINTCLR:1;      /* 6     write 1: clear TXFFINT               */
    uint16_t TXFFINT:1;         /* 7     TX FIFO interrupt flag (r/o)         */
    uint16_t TXFFST:5;          /* 12:8  words in the TX FIFO (r/o)           */
    uint16_t TXFIFOXRESET:1;    /* 13    0 = hold the TX FIFO in reset        */
    uint16_t SCIFFENA:1;        /* 14    FIFO enhancements enable             */
    uint16_t SCIRST:1;          /* 15    0 = reset the SCI channels           */
};
union SCIFFTX_REG {
    uint16_t            all;
    struct SCIFFTX_BITS bit;
};

struct SCIFFRX_BITS {           /* bits  description                          */
    uint16_t RXFFIL:5;          /* 4:0   RX FIFO interrupt level              */
    uint16_t RXFFIENA:1;        /* 5     RX FIFO interrupt enable             */
    uint16_t RXFFINTCLR:1;      /* 6     write 1: clear RXFFINT               */
    uint16_t RXFFINT:1;         /* 7     RX FIFO interrupt flag (r/o)         */
    uint16_t RXFFST:5;          /* 12:8  words in the RX FIFO (r/o)           */
    uint16_t RXFIFORESET:1;     /* 13    0 = hold the RX FIFO in reset        */
    uint16_t RXFFOVRCLR:1;      /* 14    write 1: clear RXFFOVF               */
    uint16_t RXFFOVF:1;         /* 15    RX FIFO overflow (r/o)               */
};
union SCIFFRX_REG {
    uint16_t            all;
    struct SCIFFRX_BITS bit;
};

struct SCIFFCT_BITS {           /* bits  description                          */
    uint16_t FFTXDLY:8;         /* 7:0   FIFO transfer delay (baud clocks)    */
    uint16_t rsvd:5;            /* 12:8  reserved                             */
    uint16_t CDC:1;             /* 13    auto-baud calibration enable         */
    uint16_t ABDCLR:1;          /* 14    write 1: clear ABD                   */
    uint16_t ABD:1;             /* 15    auto-baud detected (r/o)             */
};
union SCIFFCT_REG {
    uint16_t            all;
    struct SCIFFCT_BITS bit;
};

struct SCIPRI_BITS {            /* bits  description                          */
    uint16_t rsvd:3;            /* 2:0   reserved                             */
    uint16_t FREE:1;            /* 3     emulation: free run                  */
    uint16_t SOFT:1;            /* 4     emulation: finish current frame      */
    uint16_t rsvd1:11;          /* 15:5  reserved                             */
};
union SCIPRI_REG {
    uint16_t           all;
    struct SCIPRI_BITS bit;
};

struct SCI_REGS {                        /* address (SCI-A)                  */
    union SCICCR_REG   SCICCR;           /* 0x7050 communications control    */
    union SCICTL1_REG  SCICTL1;          /* 0x7051 control 1                 */
    uint16_t           SCIHBAUD;         /* 0x7052 baud rate, high byte      */
    uint16_t           SCILBAUD;         /* 0x7053 baud rate, low byte       */
    union SCICTL2_REG  SCICTL2;          /* 0x7054 control 2                 */
    union SCIRXST_REG  SCIRXST;          /* 0x7055 receive status            */
    uint16_t           SCIRXEMU;         /* 0x7056 receive emulation buffer  */
    union SCIRXBUF_REG SCIRXBUF;         /* 0x7057 receive data buffer       */
    uint16_t           rsvd1;            /* 0x7058                           */
    uint16_t           SCITXBUF;         /* 0x7059 transmit data buffer      */
    union SCIFFTX_REG  SCIFFTX;          /* 0x705A FIFO transmit             */
    union SCIFFRX_REG  SCIFFRX;          /* 0x705B FIFO receive              */
    union SCIFFCT_REG  SCIFFCT;          /* 0x705C FIFO control              */
    uint16_t           rsvd2;            /* 0x705D                           */
    uint16_t           rsvd3;            /* 0x705E                           */
    union SCIPRI_REG   SCIPRI;           /* 0x705F priority control          */
};


/* ==========================================================================
 * The register blocks (placed by rip_f281x_regs.c and F2812.cmd)
 * ========================================================================== */

extern volatile struct ADC_REGS       AdcRegs;
extern volatile struct EVA_REGS       EvaRegs;
extern volatile struct GPIO_MUX_REGS  GpioMuxRegs;
extern volatile struct GPIO_DATA_REGS GpioDataRegs;
extern volatile struct SYS_CTRL_REGS  SysCtrlRegs;
extern volatile struct FLASH_REGS     FlashRegs;
extern volatile struct CPUTIMER_REGS  CpuTimer0Regs;
extern volatile struct PIE_CTRL_REGS  PieCtrlRegs;
extern struct PIE_VECT_TABLE          PieVectTable;
extern volatile struct SCI_REGS       SciaRegs;


/* ==========================================================================
 * Linker symbols of the `ramfuncs` section (F2812.cmd): code linked to run
 * from L0 SARAM but loaded into flash, copied by the firmware at start-up:
 *     copy words from &RamfuncsLoadStart up to &RamfuncsLoadEnd
 *     to &RamfuncsRunStart.
 * On the host all three name the same one-word array, so that copy moves
 * nothing and the same start-up code compiles and runs.
 * ========================================================================== */

#if defined(RIP_HOST)
extern uint16_t rip_host_ramfuncs[1];
#define RamfuncsLoadStart (rip_host_ramfuncs[0])
#define RamfuncsLoadEnd   (rip_host_ramfuncs[0])
#define RamfuncsRunStart  (rip_host_ramfuncs[0])

/* Zero every register block, IER, IFR and the PIE vector table (all vectors
 * become null pointers). The harness calls this before each run. Note that
 * on hardware some registers do not reset to zero (see the blocks above). */
void rip_host_hw_reset(void);
#else
extern uint16_t RamfuncsLoadStart;
extern uint16_t RamfuncsLoadEnd;
extern uint16_t RamfuncsRunStart;
#endif


/* ==========================================================================
 * Layout checks: a wrong size or offset makes an array of negative size and
 * stops the build (C99 has no _Static_assert). Sizes are counted in 16-bit
 * words, so the checks hold on the host (2 bytes a word) and on the C28x
 * (sizeof(uint16_t) == 1); PIE vectors are counted in PINT entries.
 * ========================================================================== */

#define RIP_F281X_CHECK(name, cond) \
    typedef uint16_t rip_f281x_check_##name[(cond) ? 1 : -1]
#define RIP_F281X_WORDS(n) ((size_t)(n) * sizeof(uint16_t))
#define RIP_F281X_SIZE(type, words) \
    RIP_F281X_CHECK(size_##type, sizeof(struct type) == RIP_F281X_WORDS(words))
#define RIP_F281X_AT(type, member, base, addr) \
    RIP_F281X_CHECK(at_##type##_##member, \
        offsetof(struct type, member) == RIP_F281X_WORDS((addr) - (base)))

RIP_F281X_CHECK(reg_is_one_word, sizeof(union ADCTRL1_REG) == RIP_F281X_WORDS(1));
RIP_F281X_CHECK(timer_pair_is_two_words, sizeof(union TIM_GROUP) == RIP_F281X_WORDS(2));

RIP_F281X_SIZE(ADC_REGS, 0x20);
RIP_F281X_AT(ADC_REGS, ADCASEQSR,   0x7100, 0x7107);
RIP_F281X_AT(ADC_REGS, ADCRESULT0,  0x7100, 0x7108);
RIP_F281X_AT(ADC_REGS, ADCRESULT15, 0x7100, 0x7117);
RIP_F281X_AT(ADC_REGS, ADCTRL3,     0x7100, 0x7118);
RIP_F281X_AT(ADC_REGS, ADCST,       0x7100, 0x7119);

RIP_F281X_SIZE(EVA_REGS, 0x40);
RIP_F281X_AT(EVA_REGS, T1PR,     0x7400, 0x7403);
RIP_F281X_AT(EVA_REGS, T1CON,    0x7400, 0x7404);
RIP_F281X_AT(EVA_REGS, T2CON,    0x7400, 0x7408);
RIP_F281X_AT(EVA_REGS, EXTCONA,  0x7400, 0x7409);
RIP_F281X_AT(EVA_REGS, COMCONA,  0x7400, 0x7411);
RIP_F281X_AT(EVA_REGS, ACTRA,    0x7400, 0x7413);
RIP_F281X_AT(EVA_REGS, DBTCONA,  0x7400, 0x7415);
RIP_F281X_AT(EVA_REGS, CMPR1,    0x7400, 0x7417);
RIP_F281X_AT(EVA_REGS, CMPR3,    0x7400, 0x7419);
RIP_F281X_AT(EVA_REGS, CAPCONA,  0x7400, 0x7420);
RIP_F281X_AT(EVA_REGS, CAP1FBOT, 0x7400, 0x7427);
RIP_F281X_AT(EVA_REGS, EVAIMRA,  0x7400, 0x742C);
RIP_F281X_AT(EVA_REGS, EVAIFRC,  0x7400, 0x7431);

RIP_F281X_SIZE(GPIO_MUX_REGS, 0x20);
RIP_F281X_AT(GPIO_MUX_REGS, GPBMUX, 0x70C0, 0x70C4);
RIP_F281X_AT(GPIO_MUX_REGS, GPDMUX, 0x70C0, 0x70CC);
RIP_F281X_AT(GPIO_MUX_REGS, GPEMUX, 0x70C0, 0x70D0);
RIP_F281X_AT(GPIO_MUX_REGS, GPFMUX, 0x70C0, 0x70D4);
RIP_F281X_AT(GPIO_MUX_REGS, GPGMUX, 0x70C0, 0x70D8);
RIP_F281X_AT(GPIO_MUX_REGS, GPGDIR, 0x70C0, 0x70D9);

RIP_F281X_SIZE(GPIO_DATA_REGS, 0x20);
RIP_F281X_AT(GPIO_DATA_REGS, GPBDAT,    0x70E0, 0x70E4);
RIP_F281X_AT(GPIO_DATA_REGS, GPDDAT,    0x70E0, 0x70EC);
RIP_F281X_AT(GPIO_DATA_REGS, GPFDAT,    0x70E0, 0x70F4);
RIP_F281X_AT(GPIO_DATA_REGS, GPGTOGGLE, 0x70E0, 0x70FB);

RIP_F281X_SIZE(SYS_CTRL_REGS, 0x20);
RIP_F281X_AT(SYS_CTRL_REGS, HISPCP, 0x7010, 0x701A);
RIP_F281X_AT(SYS_CTRL_REGS, PCLKCR, 0x7010, 0x701C);
RIP_F281X_AT(SYS_CTRL_REGS, LPMCR0, 0x7010, 0x701E);
RIP_F281X_AT(SYS_CTRL_REGS, PLLCR,  0x7010, 0x7021);
RIP_F281X_AT(SYS_CTRL_REGS, SCSR,   0x7010, 0x7022);
RIP_F281X_AT(SYS_CTRL_REGS, WDKEY,  0x7010, 0x7025);
RIP_F281X_AT(SYS_CTRL_REGS, WDCR,   0x7010, 0x7029);

RIP_F281X_SIZE(FLASH_REGS, 0x08);
RIP_F281X_AT(FLASH_REGS, FBANKWAIT, 0x0A80, 0x0A86);

RIP_F281X_SIZE(CPUTIMER_REGS, 0x08);
RIP_F281X_AT(CPUTIMER_REGS, PRD,  0x0C00, 0x0C02);
RIP_F281X_AT(CPUTIMER_REGS, TCR,  0x0C00, 0x0C04);
RIP_F281X_AT(CPUTIMER_REGS, TPR,  0x0C00, 0x0C06);
RIP_F281X_AT(CPUTIMER_REGS, TPRH, 0x0C00, 0x0C07);

RIP_F281X_SIZE(PIE_CTRL_REGS, 0x20);
RIP_F281X_AT(PIE_CTRL_REGS, PIEIER1,  0x0CE0, 0x0CE2);
RIP_F281X_AT(PIE_CTRL_REGS, PIEIER9,  0x0CE0, 0x0CF2);
RIP_F281X_AT(PIE_CTRL_REGS, PIEIFR12, 0x0CE0, 0x0CF9);

RIP_F281X_SIZE(SCI_REGS, 0x10);
RIP_F281X_AT(SCI_REGS, SCICTL2,  0x7050, 0x7054);
RIP_F281X_AT(SCI_REGS, SCIRXBUF, 0x7050, 0x7057);
RIP_F281X_AT(SCI_REGS, SCITXBUF, 0x7050, 0x7059);
RIP_F281X_AT(SCI_REGS, SCIPRI,   0x7050, 0x705F);

/* PIE vector table: 128 entries of 2 words; vector index = (address - 0x0D00)/2 */
#define RIP_F281X_VECTOR(member, addr) \
    RIP_F281X_CHECK(vect_##member, \
        offsetof(struct PIE_VECT_TABLE, member) == ((addr) - 0x0D00) / 2 * sizeof(PINT))
RIP_F281X_CHECK(vect_table_size, sizeof(struct PIE_VECT_TABLE) == 128u * sizeof(PINT));
RIP_F281X_VECTOR(XINT13,  0x0D1A);
RIP_F281X_VECTOR(USER12,  0x0D3E);
RIP_F281X_VECTOR(PDPINTA, 0x0D40);
RIP_F281X_VECTOR(ADCINT,  0x0D4A);
RIP_F281X_VECTOR(TINT0,   0x0D4C);
RIP_F281X_VECTOR(T1PINT,  0x0D56);
RIP_F281X_VECTOR(T2PINT,  0x0D60);
RIP_F281X_VECTOR(RXAINT,  0x0DC0);
RIP_F281X_VECTOR(TXAINT,  0x0DC2);
RIP_F281X_VECTOR(rsvd12_8, 0x0DFE);

#ifdef __cplusplus
}
#endif

#endif /* RIP_F281X_REGS_H */
